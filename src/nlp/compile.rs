//! From `[optimize]` to a [`SimNlp`]: the settings, the variables (problem
//! paths with bounds and typical sizes), the objective and the constraints,
//! each checked against the problem file with errors that name the key; a
//! path limit with several humps split into one row per hump.

use super::SimNlp;
use super::cache::{Prebuilt, ReuseCache};
use super::outputs::{At, ConForm, ObjectiveOutput, Output, Window, hump_dips};
use super::spec::{ConstraintFile, Extreme, ObjectiveFile, OptimizeFile, Sense, VariableFile};
use crate::optim::{ConInfo, ConKind, ObjInfo, Settings, VarInfo};
use crate::problem::InputError;
use crate::problem::error::{
    KeyPath, Locator, deserialize_at, did_you_mean, unknown_state_variable,
};
use crate::problem::file::ProblemFile;
use crate::problem::paths::Slot;
use crate::state::Var;

fn root() -> KeyPath {
    KeyPath::default().key("optimize")
}

impl SimNlp {
    /// Reads `[optimize]` of a parsed problem file; `text` (may be empty)
    /// locates errors. A path limit's humps are found by flying the start.
    pub fn new(name: &str, text: &str, file: &ProblemFile) -> Result<SimNlp, InputError> {
        let mut nlp = SimNlp::compiled(name, text, file)?;
        nlp.split_humps();
        Ok(nlp)
    }

    /// Checks `[optimize]` as [`SimNlp::new`] does, without flying.
    pub fn check(name: &str, text: &str, file: &ProblemFile) -> Result<(), InputError> {
        SimNlp::compiled(name, text, file).map(|_| ())
    }

    fn compiled(name: &str, text: &str, file: &ProblemFile) -> Result<SimNlp, InputError> {
        let loc = Locator { name, text };
        let Some(value) = &file.optimize else {
            return Err(InputError::Missing {
                path: name.to_string(),
                message: "no [optimize] section: add variables and an objective or constraints to solve this problem".into(),
            });
        };
        let opt: OptimizeFile = deserialize_at(&loc, &root(), value.clone())?;
        let settings = settings(&loc, &opt)?;
        let method_unavailable = settings.method.unavailable().map(|why| {
            loc.invalid(
                &root().key("method"),
                format!("{why}; --method chooses another"),
            )
        });
        if opt.variables.is_empty() {
            return Err(loc.invalid(&root(), "needs at least one [[optimize.variable]]"));
        }
        let mut slots = Vec::new();
        let mut vars = Vec::new();
        for (i, v) in opt.variables.iter().enumerate() {
            let p = root().key("variable").index(i);
            let (linked, info) = variable(&loc, file, v, &p)?;
            let used = |s: &Slot| {
                slots
                    .iter()
                    .any(|l: &Vec<(Slot, f64)>| l.iter().any(|(o, _)| o == s))
            };
            if let Some(j) = linked.iter().position(|(s, _)| used(s)) {
                let at = if v.paths.is_some() {
                    p.key("paths").index(j)
                } else {
                    p.key("path")
                };
                return Err(loc.invalid(&at, format!("'{}' is already a variable", info.name)));
            }
            slots.push(linked);
            vars.push(info);
        }
        let objective = match &opt.objective {
            None => None,
            Some(o) => Some(objective(&loc, file, o, &root().key("objective"))?),
        };
        let mut cons = Vec::new();
        let mut con_info = Vec::new();
        for (i, c) in opt.constraints.iter().enumerate() {
            for (output, form, info) in
                constraint(&loc, file, c, &root().key("constraint").index(i))?
            {
                cons.push((output, form));
                con_info.push(info);
            }
        }
        if objective.is_none() && cons.is_empty() {
            return Err(loc.invalid(&root(), "needs an objective or at least one constraint"));
        }
        let record = cons.iter().any(|(o, _)| o.needs_trajectory())
            || objective.as_ref().is_some_and(
                |(o, _)| matches!(o, ObjectiveOutput::State(s) if s.needs_trajectory()),
            );
        let mut nlp = SimNlp {
            name: name.to_string(),
            base: file.clone(),
            slots,
            vars,
            objective,
            cons,
            con_info,
            record,
            prebuilt: None,
            settings,
            method_unavailable,
            reuse: ReuseCache::default(),
            step_limit: std::sync::OnceLock::new(),
        };
        nlp.prebuilt = Prebuilt::of(&nlp);
        Ok(nlp)
    }

    /// A limit along a path with several humps (the two q peaks around a
    /// throttle bucket) becomes one row per hump: the maximum of all of
    /// them has a kink where two trade places, on which SQP and PGM
    /// oscillate, while each hump's own maximum is smooth. The humps are
    /// those of the start's flight, each in the window of flight time
    /// between the dips that separate it from the next (a dip counts when
    /// it is below both humps by ten tolerances and 2 % of the limit), at
    /// most four; a hump that only appears later is caught by the maximum
    /// of its window.
    fn split_humps(&mut self) {
        let splittable = |(o, form): &(Output, ConForm)| {
            matches!(o.at, At::Path(_, _, w) if w == Window::ALL) && !matches!(form, ConForm::Eq(_))
        };
        if !self.cons.iter().any(splittable) {
            return;
        }
        let Ok(run) = self.run_at(&self.start_point(), true) else {
            return;
        };
        let (mut cons, mut info) = (Vec::new(), Vec::new());
        for (row, ci) in self.cons.drain(..).zip(self.con_info.drain(..)) {
            let pts = splittable(&row).then(|| row.0.samples(&run).ok()).flatten();
            let At::Path(phase, max, _) = row.0.at.clone() else {
                cons.push(row);
                info.push(ci);
                continue;
            };
            let prominence = (10.0 * ci.scale).max(0.02 * row.1.bound().abs());
            let dips = pts.map_or_else(Vec::new, |pts| hump_dips(&pts, max, prominence));
            if dips.is_empty() {
                cons.push(row);
                info.push(ci);
                continue;
            }
            let k = dips.len() + 1;
            let bounds: Vec<f64> = std::iter::once(f64::NEG_INFINITY)
                .chain(dips)
                .chain(std::iter::once(f64::INFINITY))
                .collect();
            for (j, b) in bounds.windows(2).enumerate() {
                let window = Window {
                    after_s: b[0],
                    before_s: b[1],
                };
                let span = match (b[0].is_finite(), b[1].is_finite()) {
                    (false, _) => format!("t < {:.1} s", b[1]),
                    (_, false) => format!("t ≥ {:.1} s", b[0]),
                    _ => format!("{:.1} s ≤ t < {:.1} s", b[0], b[1]),
                };
                cons.push((
                    Output {
                        var: row.0.var,
                        at: At::Path(phase.clone(), max, window),
                    },
                    row.1.clone(),
                ));
                info.push(ConInfo {
                    name: format!("{} (hump {} of {k}: {span})", ci.name, j + 1),
                    ..ci.clone()
                });
            }
        }
        self.cons = cons;
        self.con_info = info;
    }
}

/// "must be positive", saying so when the value is not a number at all.
fn positive(x: f64) -> String {
    if x.is_nan() {
        "must be a positive number, not nan".into()
    } else if x.is_infinite() {
        format!("must be a positive finite number, not {x}")
    } else {
        format!("must be positive, not {x}")
    }
}

/// The solver settings `[optimize]` gives, over the defaults.
fn settings(loc: &Locator, opt: &OptimizeFile) -> Result<Settings, InputError> {
    let mut settings = Settings::default();
    settings.method = opt.method.unwrap_or(settings.method);
    settings.max_iterations = opt.max_iterations.unwrap_or(settings.max_iterations);
    settings.optimality_tolerance = opt
        .optimality_tolerance
        .unwrap_or(settings.optimality_tolerance);
    settings.fd = opt.fd.unwrap_or(settings.fd);
    settings.fd_step = opt.fd_step.or(settings.fd_step);
    settings.max_step = opt.max_step.unwrap_or(settings.max_step);
    // The message starts with the setting it is about: point at that key.
    settings.validate_values().map_err(|m| {
        let key = m.split_whitespace().next().unwrap_or_default();
        if !key.is_empty() && key.chars().all(|c| c == '_' || c.is_ascii_lowercase()) {
            loc.invalid(&root().key(key), m)
        } else {
            loc.invalid(&root(), m)
        }
    })?;
    Ok(settings)
}

/// One `[[optimize.variable]]`: where it writes, and its bounds and scale.
fn variable(
    loc: &Locator,
    file: &ProblemFile,
    v: &VariableFile,
    p: &KeyPath,
) -> Result<(Vec<(Slot, f64)>, VarInfo), InputError> {
    let (paths, key): (Vec<String>, &str) = match (&v.path, &v.paths) {
        (Some(one), None) => (vec![one.clone()], "path"),
        (None, Some(many)) if !many.is_empty() => (many.clone(), "paths"),
        (None, Some(_)) => return Err(loc.invalid(&p.key("paths"), "needs at least one path")),
        (Some(_), Some(_)) => {
            return Err(loc.invalid(
                &p.key("paths"),
                "give path (one field) or paths (linked fields), not both",
            ));
        }
        (None, None) => return Err(loc.invalid(p, "needs a path (or paths, for linked fields)")),
    };
    let factors = match &v.factors {
        None => vec![1.0; paths.len()],
        Some(_) if v.paths.is_none() => {
            return Err(loc.invalid(&p.key("factors"), "factors go with paths (linked fields)"));
        }
        Some(f) if f.len() != paths.len() => {
            return Err(loc.invalid(
                &p.key("factors"),
                format!(
                    "needs one factor per path ({} paths, {} factors)",
                    paths.len(),
                    f.len()
                ),
            ));
        }
        Some(f) => {
            for (j, x) in f.iter().enumerate() {
                if !(x.is_finite() && *x != 0.0) {
                    return Err(loc.invalid(
                        &p.key("factors").index(j),
                        "must be a finite number other than 0",
                    ));
                }
            }
            f.clone()
        }
    };
    let mut linked = Vec::with_capacity(paths.len());
    for (j, path) in paths.iter().enumerate() {
        let at = if key == "path" {
            p.key("path")
        } else {
            p.key("paths").index(j)
        };
        let slot =
            Slot::resolve(file, path).map_err(|m| loc.invalid(&at, format!("'{path}': {m}")))?;
        if linked.iter().any(|(s, _)| *s == slot) {
            return Err(loc.invalid(&at, format!("'{path}' is linked twice")));
        }
        linked.push((slot, factors[j]));
    }
    let initial = linked[0].0.get(file).unwrap_or(0.0) / factors[0];
    // The file's own values must be the ones the variable gives, or its
    // first evaluation would fly a different problem than `simulate`.
    for (j, (slot, f)) in linked.iter().enumerate().skip(1) {
        let given = slot.get(file).unwrap_or(0.0);
        let implied = f * initial;
        if (given - implied).abs() > 1e-12 * given.abs().max(implied.abs()) {
            return Err(loc.invalid(
                &p.key("paths").index(j),
                format!(
                    "'{}' is {given} in the file, but linked it is {f} × {initial} = {implied} (from '{}'): make the file agree",
                    paths[j], paths[0]
                ),
            ));
        }
    }
    // "a, b (×0.8)": the variable goes into each path, times its factor.
    let name = paths
        .iter()
        .zip(&factors)
        .map(|(path, f)| {
            if *f == 1.0 {
                path.clone()
            } else {
                format!("{path} (×{f})")
            }
        })
        .collect::<Vec<_>>()
        .join(", ");
    let v_path = &name;
    let lower = v.lower.unwrap_or(f64::NEG_INFINITY);
    let upper = v.upper.unwrap_or(f64::INFINITY);
    for (key, b) in [("lower", lower), ("upper", upper)] {
        if b.is_nan() {
            return Err(loc.invalid(&p.key(key), "must be a number"));
        }
    }
    if lower > upper {
        return Err(loc.invalid(
            &p.key("lower"),
            format!("'{v_path}': lower ({lower}) exceeds upper ({upper})"),
        ));
    }
    if initial < lower || initial > upper {
        return Err(loc.invalid(
            &p.key(if initial < lower { "lower" } else { "upper" }),
            format!(
                "'{v_path}': the initial value {initial} is outside the bounds [{lower}, {upper}]"
            ),
        ));
    }
    let typical = v
        .typical
        .unwrap_or(if initial != 0.0 { initial.abs() } else { 1.0 });
    if !(typical > 0.0 && typical.is_finite()) {
        return Err(loc.invalid(&p.key("typical"), positive(typical)));
    }
    Ok((
        linked,
        VarInfo {
            name,
            initial,
            lower,
            upper,
            typical,
        },
    ))
}

/// A catalogue variable named at `p`.
fn state_variable(loc: &Locator, key: &str, p: KeyPath) -> Result<Var, InputError> {
    Var::from_key(key).ok_or_else(|| loc.invalid(&p, unknown_state_variable(key)))
}

/// A phase name (or `flight`, where a path constraint may say so) at `p`.
/// Checks that `ph`, if given, names a phase (or, for `over`, the whole
/// `"flight"`), suggesting the nearest name otherwise.
fn known_phase(
    loc: &Locator,
    file: &ProblemFile,
    ph: &Option<String>,
    p: &KeyPath,
    flight: bool,
) -> Result<(), InputError> {
    match ph {
        Some(ph) if file.phase_index(ph).is_none() && !(flight && ph == "flight") => {
            let names: Vec<String> = (0..file.phases.len()).map(|i| file.phase_name(i)).collect();
            let mut candidates: Vec<&str> = names.iter().map(String::as_str).collect();
            if flight {
                candidates.push("flight");
            }
            let hint = match did_you_mean(ph, candidates.iter().copied()) {
                h if !h.is_empty() => h,
                _ => format!(
                    " (the phases are {}{})",
                    names
                        .iter()
                        .map(|n| format!("'{n}'"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if flight { "; or \"flight\"" } else { "" }
                ),
            };
            Err(loc.invalid(p, format!("no phase is named '{ph}'{hint}")))
        }
        _ => Ok(()),
    }
}

fn objective(
    loc: &Locator,
    file: &ProblemFile,
    o: &ObjectiveFile,
    p: &KeyPath,
) -> Result<(ObjectiveOutput, ObjInfo), InputError> {
    let variable = match (&o.variable, &o.path) {
        (Some(v), None) => v,
        (None, Some(path)) => {
            let at = p.key("path");
            if o.phase.is_some() || o.over.is_some() || o.extreme.is_some() {
                return Err(loc.invalid(
                    &at,
                    "a path's value is the point's, not a phase's: phase, over and extreme go with a state variable",
                ));
            }
            let slot = Slot::address(file, path)
                .map_err(|m| loc.invalid(&at, format!("'{path}': {m}")))?;
            if let Some(s) = o.scale.filter(|s| s.is_nan() || *s <= 0.0) {
                return Err(loc.invalid(&p.key("scale"), positive(s)));
            }
            return Ok((
                ObjectiveOutput::Path(slot, path.clone()),
                ObjInfo {
                    name: path.clone(),
                    maximize: o.sense == Sense::Maximize,
                    scale: o.scale,
                },
            ));
        }
        (Some(_), Some(_)) => {
            return Err(loc.invalid(
                &p.key("path"),
                "give variable (a state variable) or path (a problem path's value), not both",
            ));
        }
        (None, None) => {
            return Err(loc.invalid(
                &p.key("variable"),
                "required: a state variable (or a problem path as path = \"...\")",
            ));
        }
    };
    let var = state_variable(loc, variable, p.key("variable"))?;
    known_phase(loc, file, &o.phase, &p.key("phase"), false)?;
    known_phase(loc, file, &o.over, &p.key("over"), true)?;
    let (at, name) = match (&o.phase, &o.over, o.extreme) {
        (Some(_), Some(_), _) => {
            return Err(loc.invalid(
                &p.key("over"),
                "give phase (a value at its end) or over (an extreme along it), not both",
            ));
        }
        (_, None, Some(_)) => {
            return Err(loc.invalid(
                &p.key("extreme"),
                "an extreme goes with over (a phase or \"flight\")",
            ));
        }
        (_, Some(_), None) => {
            return Err(loc.invalid(
                &p.key("extreme"),
                "say which extreme along the path: \"max\" or \"min\"",
            ));
        }
        (_, Some(over), Some(e)) => {
            let phase = (over != "flight").then(|| over.clone());
            let word = if e == Extreme::Max { "max" } else { "min" };
            (
                At::Path(phase, e == Extreme::Max, Window::ALL),
                format!("{} {word} over {over}", var.key()),
            )
        }
        (Some(ph), None, None) => (At::PhaseEnd(ph.clone()), format!("{} at {ph}", var.key())),
        (None, None, None) => (At::Final, format!("{} (final)", var.key())),
    };
    if let Some(s) = o.scale.filter(|s| s.is_nan() || *s <= 0.0) {
        return Err(loc.invalid(&p.key("scale"), positive(s)));
    }
    Ok((
        ObjectiveOutput::State(Output { var, at }),
        ObjInfo {
            name,
            maximize: o.sense == Sense::Maximize,
            scale: o.scale,
        },
    ))
}

/// One `[[optimize.constraint]]`: one row for a target, one or two for limits.
fn constraint(
    loc: &Locator,
    file: &ProblemFile,
    c: &ConstraintFile,
    p: &KeyPath,
) -> Result<Vec<(Output, ConForm, ConInfo)>, InputError> {
    let var = state_variable(loc, &c.variable, p.key("variable"))?;
    known_phase(loc, file, &c.phase, &p.key("phase"), false)?;
    known_phase(loc, file, &c.over, &p.key("over"), true)?;
    if c.phase.is_some() && c.over.is_some() {
        return Err(loc.invalid(
            &p.key("over"),
            "give phase (a value at its end) or over (an extreme along it), not both",
        ));
    }
    let forms: Vec<(ConForm, &str, f64)> = match (c.target, c.min, c.max) {
        (Some(t), None, None) => vec![(ConForm::Eq(t), "=", t)],
        (None, lo, hi) if lo.is_some() || hi.is_some() => {
            let mut v = Vec::new();
            if let Some(lo) = lo {
                v.push((ConForm::Min(lo), ">=", lo));
            }
            if let Some(hi) = hi {
                v.push((ConForm::Max(hi), "<=", hi));
            }
            v
        }
        (Some(_), _, _) => {
            return Err(loc.invalid(
                &p.key("target"),
                "give a target, or min and/or max, not both",
            ));
        }
        _ => return Err(loc.invalid(p, "give target, or min and/or max")),
    };
    for (key, v) in [("target", c.target), ("min", c.min), ("max", c.max)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(loc.invalid(&p.key(key), "must be a finite number"));
        }
    }
    if let (Some(lo), Some(hi)) = (c.min, c.max)
        && lo > hi
    {
        return Err(loc.invalid(
            &p.key("min"),
            format!("min ({lo}) exceeds max ({hi}): no value meets both"),
        ));
    }
    let where_ = match (&c.phase, &c.over) {
        (Some(ph), None) => format!(" at {ph}"),
        (None, Some(o)) => format!(" over {o}"),
        _ => String::new(),
    };
    let mut rows = Vec::with_capacity(forms.len());
    for (form, op, bound) in forms {
        let at = match (&c.over, &c.phase) {
            (Some(o), _) => {
                let phase = if o == "flight" { None } else { Some(o.clone()) };
                At::Path(phase, !matches!(form, ConForm::Min(_)), Window::ALL)
            }
            (None, Some(ph)) => At::PhaseEnd(ph.clone()),
            (None, None) => At::Final,
        };
        let tol = c.tolerance.unwrap_or(1e-6 * bound.abs().max(1.0));
        if tol.is_nan() || tol <= 0.0 {
            return Err(loc.invalid(&p.key("tolerance"), positive(tol)));
        }
        let kind = if matches!(form, ConForm::Eq(_)) {
            ConKind::Eq
        } else {
            ConKind::Ineq
        };
        let info = ConInfo {
            name: format!("{}{where_} {op} {bound}", var.key()),
            kind,
            scale: tol,
        };
        rows.push((Output { var, at }, form, info));
    }
    Ok(rows)
}
