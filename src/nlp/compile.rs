//! From `[optimize]` to a [`SimNlp`]: the settings, the variables (problem
//! paths with bounds and typical sizes), the objective and the constraints,
//! each checked against the problem file with errors that name the key.

use super::SimNlp;
use super::cache::{Prebuilt, ReuseCache};
use super::outputs::{At, ConForm, Output};
use super::paths::Slot;
use super::spec::{ConstraintFile, ObjectiveFile, OptimizeFile, Sense, VariableFile};
use crate::optim::{ConInfo, ConKind, ObjInfo, Settings, VarInfo};
use crate::problem::InputError;
use crate::problem::error::{KeyPath, Locator, unknown_state_variable};
use crate::problem::file::ProblemFile;
use crate::state::Var;

fn root() -> KeyPath {
    KeyPath::default().key("optimize")
}

impl SimNlp {
    /// Reads `[optimize]` of a parsed problem file; `text` (may be empty)
    /// locates errors.
    pub fn new(name: &str, text: &str, file: &ProblemFile) -> Result<SimNlp, InputError> {
        let loc = Locator { name, text };
        let Some(value) = &file.optimize else {
            return Err(InputError::Missing {
                path: name.to_string(),
                message: "no [optimize] section: add variables and an objective or constraints to solve this problem".into(),
            });
        };
        let opt: OptimizeFile = value
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| loc.invalid(&root(), e.message()))?;
        let settings = settings(&loc, &opt)?;
        if opt.variables.is_empty() {
            return Err(loc.invalid(&root(), "needs at least one [[optimize.variable]]"));
        }
        let mut slots = Vec::new();
        let mut vars = Vec::new();
        for (i, v) in opt.variables.iter().enumerate() {
            let p = root().key("variable").index(i);
            let (slot, info) = variable(&loc, file, v, &p)?;
            if slots.contains(&slot) {
                return Err(loc.invalid(
                    &p.key("path"),
                    format!("'{}' is already a variable", v.path),
                ));
            }
            slots.push(slot);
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
        let record = cons.iter().any(|(o, _)| o.needs_trajectory());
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
            reuse: ReuseCache::default(),
        };
        nlp.prebuilt = Prebuilt::of(&nlp);
        Ok(nlp)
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
    settings.validate().map_err(|m| loc.invalid(&root(), m))?;
    Ok(settings)
}

/// One `[[optimize.variable]]`: where it writes, and its bounds and scale.
fn variable(
    loc: &Locator,
    file: &ProblemFile,
    v: &VariableFile,
    p: &KeyPath,
) -> Result<(Slot, VarInfo), InputError> {
    let slot = Slot::resolve(file, &v.path)
        .map_err(|m| loc.invalid(&p.key("path"), format!("'{}': {m}", v.path)))?;
    let initial = slot.get(file).unwrap_or(0.0);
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
            format!("'{}': lower ({lower}) exceeds upper ({upper})", v.path),
        ));
    }
    if initial < lower || initial > upper {
        return Err(loc.invalid(
            &p.key(if initial < lower { "lower" } else { "upper" }),
            format!(
                "'{}': the initial value {initial} is outside the bounds [{lower}, {upper}]",
                v.path
            ),
        ));
    }
    let typical = v
        .typical
        .unwrap_or(if initial != 0.0 { initial.abs() } else { 1.0 });
    if !(typical > 0.0 && typical.is_finite()) {
        return Err(loc.invalid(&p.key("typical"), "must be positive"));
    }
    Ok((
        slot,
        VarInfo {
            name: v.path.clone(),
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
fn known_phase(
    loc: &Locator,
    file: &ProblemFile,
    ph: &Option<String>,
    p: &KeyPath,
) -> Result<(), InputError> {
    match ph {
        Some(ph) if file.phase_index(ph).is_none() && ph != "flight" => {
            Err(loc.invalid(p, format!("no phase is named '{ph}'")))
        }
        _ => Ok(()),
    }
}

fn objective(
    loc: &Locator,
    file: &ProblemFile,
    o: &ObjectiveFile,
    p: &KeyPath,
) -> Result<(Output, ObjInfo), InputError> {
    let var = state_variable(loc, &o.variable, p.key("variable"))?;
    known_phase(loc, file, &o.phase, &p.key("phase"))?;
    let at = o.phase.clone().map_or(At::Final, At::PhaseEnd);
    let name = match &o.phase {
        Some(ph) => format!("{} at {ph}", var.key()),
        None => format!("{} (final)", var.key()),
    };
    if o.scale.is_some_and(|s| s.is_nan() || s <= 0.0) {
        return Err(loc.invalid(&p.key("scale"), "must be positive"));
    }
    Ok((
        Output { var, at },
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
    known_phase(loc, file, &c.phase, &p.key("phase"))?;
    known_phase(loc, file, &c.over, &p.key("over"))?;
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
                At::Path(phase, !matches!(form, ConForm::Min(_)))
            }
            (None, Some(ph)) => At::PhaseEnd(ph.clone()),
            (None, None) => At::Final,
        };
        let tol = c.tolerance.unwrap_or(1e-6 * bound.abs().max(1.0));
        if tol.is_nan() || tol <= 0.0 {
            return Err(loc.invalid(&p.key("tolerance"), "must be positive"));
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
