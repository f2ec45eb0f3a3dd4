//! The `[optimize]` section and the simulator as an [`Nlp`]: independent
//! variables are numeric fields of the problem file addressed by paths
//! (`phase.pitch_over_1.steering.pitch.c1`, `vehicle.orbiter.propellant_mass_kg`,
//! `launch.azimuth_deg`, `phase.coast.end.value`); the objective and the
//! constraints are state variables at phase ends, or their extremes over a
//! phase or the flight. Each evaluation edits a copy of the file struct,
//! rebuilds the problem (inheritance applies) and flies it.

use serde::{Deserialize, Serialize};

use super::error::{InputError, KeyPath, Location, locate_toml};
use super::file::{EndsFile, PolyFile, ProblemFile};
use super::{Problem, build};
use crate::optim::{
    ConInfo, ConKind, Eval, EvalError, FdKind, Method, Nlp, ObjInfo, Settings, VarInfo,
};
use crate::sim::vars::Var;
use crate::sim::{Kept, Run, RunOptions, RunStatus, SimError, Simulator};

/// `[optimize]`.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizeFile {
    /// `sqp` (default) or `pgm`.
    pub method: Option<Method>,
    /// Iteration limit.
    pub max_iterations: Option<usize>,
    /// Scaled first-order optimality for convergence.
    pub optimality_tolerance: Option<f64>,
    /// Forward or central differences.
    pub fd: Option<FdKind>,
    /// Scaled finite-difference step.
    pub fd_step: Option<f64>,
    /// Largest scaled change of a variable per iteration.
    pub max_step: Option<f64>,
    /// `[[optimize.variable]]` entries.
    #[serde(default, rename = "variable")]
    pub variables: Vec<VariableFile>,
    /// `[optimize.objective]`; absent for targeting.
    pub objective: Option<ObjectiveFile>,
    /// `[[optimize.constraint]]` entries.
    #[serde(default, rename = "constraint")]
    pub constraints: Vec<ConstraintFile>,
}

/// `[[optimize.variable]]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VariableFile {
    /// Problem path of the field varied.
    pub path: String,
    /// Lower bound.
    pub lower: Option<f64>,
    /// Upper bound.
    pub upper: Option<f64>,
    /// Typical size (scaling and finite-difference steps); default |initial| or 1.
    pub typical: Option<f64>,
}

/// Minimize or maximize.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    /// Smaller is better.
    #[default]
    Minimize,
    /// Larger is better.
    Maximize,
}

/// `[optimize.objective]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveFile {
    /// State-variable key.
    pub variable: String,
    /// Phase at whose end it is taken (default: the final state).
    pub phase: Option<String>,
    /// Minimize or maximize.
    #[serde(default)]
    pub sense: Sense,
    /// Typical size of its changes (default: its initial value).
    pub scale: Option<f64>,
}

/// `[[optimize.constraint]]`: `target` (equality) or `min`/`max`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintFile {
    /// State-variable key.
    pub variable: String,
    /// Phase at whose end it is taken (default: the final state).
    pub phase: Option<String>,
    /// Path constraint: the extreme over this phase, or `"flight"` for all phases.
    pub over: Option<String>,
    /// Equality target.
    pub target: Option<f64>,
    /// Lower limit.
    pub min: Option<f64>,
    /// Upper limit.
    pub max: Option<f64>,
    /// Met when within this of the target/bound (default 1e-6·max(1, |value|)).
    pub tolerance: Option<f64>,
}

/// Where an output is read.
#[derive(Clone, Debug, PartialEq)]
enum At {
    Final,
    PhaseEnd(String),
    /// Extreme over a phase (None = whole flight); true = maximum.
    Path(Option<String>, bool),
}

#[derive(Clone, Debug, PartialEq)]
struct Output {
    var: Var,
    at: At,
}

#[derive(Clone, Debug, PartialEq)]
enum ConForm {
    /// value − target
    Eq(f64),
    /// bound − value ≤ 0
    Min(f64),
    /// value − bound ≤ 0
    Max(f64),
}

/// Numeric fields of the problem file an independent variable can address.
#[derive(Clone, Debug, PartialEq)]
enum Slot {
    Launch(&'static str),
    Planet(&'static str),
    Vehicle(usize, &'static str),
    Engine(usize, usize, &'static str),
    Phase(usize, &'static str),
    Steering(usize, &'static str, usize),
    EndValue(usize, usize),
}

const LAUNCH_FIELDS: [&str; 7] = [
    "latitude_deg",
    "longitude_deg",
    "altitude_m",
    "azimuth_deg",
    "speed_inertial_mps",
    "flight_path_angle_deg",
    "heading_deg",
];
const PLANET_FIELDS: [&str; 9] = [
    "radius_m",
    "equatorial_radius_m",
    "polar_radius_m",
    "mu_m3ps2",
    "j2",
    "j3",
    "j4",
    "rotation_rate_radps",
    "uniform_gravity_mps2",
];
const VEHICLE_FIELDS: [&str; 4] = [
    "structure_mass_kg",
    "propellant_mass_kg",
    "payload_mass_kg",
    "reference_area_m2",
];
const ENGINE_FIELDS: [&str; 5] = [
    "thrust_vac_n",
    "isp_vac_s",
    "exit_area_m2",
    "incidence_pitch_deg",
    "incidence_yaw_deg",
];
const PHASE_FIELDS: [&str; 6] = [
    "step_s",
    "throttle",
    "max_sensed_acceleration_mps2",
    "max_duration_s",
    "tolerance",
    "max_step_s",
];
const ANGLES: [&str; 6] = ["roll", "yaw", "pitch", "alpha", "sideslip", "bank"];

fn field(list: &[&'static str], name: &str) -> Option<&'static str> {
    list.iter().find(|f| **f == name).copied()
}

/// Splits `engine[2]` into ("engine", Some(2)).
fn indexed(seg: &str) -> (&str, Option<usize>) {
    match seg.split_once('[') {
        Some((name, rest)) => (name, rest.strip_suffix(']').and_then(|i| i.parse().ok())),
        None => (seg, None),
    }
}

impl Slot {
    /// The field `path` addresses (it may be unset in the file).
    fn address(file: &ProblemFile, path: &str) -> Result<Slot, String> {
        let segs: Vec<&str> = path.split('.').collect();
        let phase_idx = |name: &str| {
            file.phases
                .iter()
                .enumerate()
                .position(|(i, p)| {
                    p.name.clone().unwrap_or_else(|| format!("phase_{}", i + 1)) == name
                })
                .ok_or_else(|| format!("no phase is named '{name}'"))
        };
        let vehicle_idx = |name: &str| {
            file.vehicles
                .iter()
                .position(|v| v.name == name)
                .ok_or_else(|| format!("no vehicle is named '{name}'"))
        };
        let slot = match segs.as_slice() {
            ["launch", f] => Slot::Launch(
                field(&LAUNCH_FIELDS, f)
                    .ok_or_else(|| format!("launch has no numeric field '{f}'"))?,
            ),
            ["planet", f] => Slot::Planet(
                field(&PLANET_FIELDS, f)
                    .ok_or_else(|| format!("planet has no numeric field '{f}'"))?,
            ),
            ["vehicle", v, f] => Slot::Vehicle(
                vehicle_idx(v)?,
                field(&VEHICLE_FIELDS, f)
                    .ok_or_else(|| format!("vehicle has no numeric field '{f}'"))?,
            ),
            ["vehicle", v, e, f] => {
                let vi = vehicle_idx(v)?;
                let (name, idx) = indexed(e);
                if name != "engine" {
                    return Err(format!("vehicle has no part '{e}' (engine[i])"));
                }
                let n = file.vehicles[vi].engines.len();
                let ei = match idx {
                    Some(i) => i,
                    None if n == 1 => 0,
                    None => return Err(format!("vehicle '{v}' has {n} engines: say engine[i]")),
                };
                if ei >= n {
                    return Err(format!("vehicle '{v}' has no engine[{ei}]"));
                }
                Slot::Engine(
                    vi,
                    ei,
                    field(&ENGINE_FIELDS, f)
                        .ok_or_else(|| format!("engine has no numeric field '{f}'"))?,
                )
            }
            ["phase", p, "steering", a, c] => {
                let pi = phase_idx(p)?;
                let angle =
                    field(&ANGLES, a).ok_or_else(|| format!("steering has no angle '{a}'"))?;
                let k = match *c {
                    "c0" => 0,
                    "c1" => 1,
                    "c2" => 2,
                    "c3" => 3,
                    _ => return Err(format!("steering coefficients are c0..c3, not '{c}'")),
                };
                if poly(file, pi, angle).is_none() {
                    return Err(format!(
                        "phase '{p}' does not set steering.{angle} (it inherits it); set it in that phase first"
                    ));
                }
                if k == 0 && poly(file, pi, angle).is_some_and(|pf| pf.c0.is_none()) {
                    return Err(format!(
                        "phase '{p}' continues steering.{angle} from the previous phase (no c0); give c0 to optimize it"
                    ));
                }
                Slot::Steering(pi, angle, k)
            }
            ["phase", p, e, "value"] => {
                let pi = phase_idx(p)?;
                let (name, idx) = indexed(e);
                if name != "end" {
                    return Err(format!("phase has no part '{e}'"));
                }
                let n = match &file.phases[pi].end {
                    Some(EndsFile::One(_)) => 1,
                    Some(EndsFile::Many(v)) => v.len(),
                    None => 0,
                };
                let i = idx.unwrap_or(0);
                if i >= n {
                    return Err(format!("phase '{p}' has no end[{i}]"));
                }
                Slot::EndValue(pi, i)
            }
            ["phase", p, f] => Slot::Phase(
                phase_idx(p)?,
                field(&PHASE_FIELDS, f)
                    .ok_or_else(|| format!("phase has no numeric field '{f}'"))?,
            ),
            _ => {
                return Err("expected launch.FIELD, planet.FIELD, vehicle.NAME.FIELD, vehicle.NAME.engine[i].FIELD, \
                            phase.NAME.FIELD, phase.NAME.steering.ANGLE.cK or phase.NAME.end[i].value"
                    .into());
            }
        };
        Ok(slot)
    }

    /// Like [`Slot::address`], and the file must give it a value to start from.
    fn resolve(file: &ProblemFile, path: &str) -> Result<Slot, String> {
        let slot = Slot::address(file, path)?;
        slot.get(file)
            .ok_or_else(|| format!("'{path}' has no value in the file to start from"))?;
        Ok(slot)
    }

    fn get(&self, f: &ProblemFile) -> Option<f64> {
        let mut copy = f.clone();
        self.access(&mut copy, None)
    }

    fn set(&self, f: &mut ProblemFile, v: f64) {
        self.access(f, Some(v));
    }

    /// Reads the slot and, with `value`, writes it.
    fn access(&self, f: &mut ProblemFile, value: Option<f64>) -> Option<f64> {
        fn rw(x: &mut f64, v: Option<f64>) -> Option<f64> {
            if let Some(v) = v {
                *x = v;
            }
            Some(*x)
        }
        fn rwo(x: &mut Option<f64>, v: Option<f64>) -> Option<f64> {
            if let Some(v) = v {
                *x = Some(v);
            }
            *x
        }
        match *self {
            Slot::Launch(n) => {
                let l = &mut f.launch;
                match n {
                    "latitude_deg" => rw(&mut l.latitude_deg, value),
                    "longitude_deg" => rw(&mut l.longitude_deg, value),
                    "altitude_m" => rw(&mut l.altitude_m, value),
                    "azimuth_deg" => rw(&mut l.azimuth_deg, value),
                    "speed_inertial_mps" => rwo(&mut l.speed_inertial_mps, value),
                    "flight_path_angle_deg" => rw(&mut l.flight_path_angle_deg, value),
                    _ => rwo(&mut l.heading_deg, value),
                }
            }
            Slot::Planet(n) => {
                let p = &mut f.planet;
                let slot = match n {
                    "radius_m" => &mut p.radius_m,
                    "equatorial_radius_m" => &mut p.equatorial_radius_m,
                    "polar_radius_m" => &mut p.polar_radius_m,
                    "mu_m3ps2" => &mut p.mu_m3ps2,
                    "j2" => &mut p.j2,
                    "j3" => &mut p.j3,
                    "j4" => &mut p.j4,
                    "rotation_rate_radps" => &mut p.rotation_rate_radps,
                    _ => &mut p.uniform_gravity_mps2,
                };
                rwo(slot, value)
            }
            Slot::Vehicle(i, n) => {
                let v = &mut f.vehicles[i];
                match n {
                    "structure_mass_kg" => rw(&mut v.structure_mass_kg, value),
                    "propellant_mass_kg" => rw(&mut v.propellant_mass_kg, value),
                    "payload_mass_kg" => rw(&mut v.payload_mass_kg, value),
                    _ => rw(&mut v.reference_area_m2, value),
                }
            }
            Slot::Engine(i, j, n) => {
                let e = &mut f.vehicles[i].engines[j];
                match n {
                    "thrust_vac_n" => rw(&mut e.thrust_vac_n, value),
                    "isp_vac_s" => rw(&mut e.isp_vac_s, value),
                    "exit_area_m2" => rw(&mut e.exit_area_m2, value),
                    "incidence_pitch_deg" => rw(&mut e.incidence_pitch_deg, value),
                    _ => rw(&mut e.incidence_yaw_deg, value),
                }
            }
            Slot::Phase(i, n) => {
                let p = &mut f.phases[i];
                let slot = match n {
                    "step_s" => &mut p.step_s,
                    "throttle" => &mut p.throttle,
                    "max_sensed_acceleration_mps2" => &mut p.max_sensed_acceleration_mps2,
                    "max_duration_s" => &mut p.max_duration_s,
                    "tolerance" => &mut p.tolerance,
                    _ => &mut p.max_step_s,
                };
                rwo(slot, value)
            }
            Slot::Steering(i, angle, k) => {
                let pf = poly_mut(f, i, angle)?;
                match k {
                    0 => rwo(&mut pf.c0, value),
                    1 => rw(&mut pf.c1, value),
                    2 => rw(&mut pf.c2, value),
                    _ => rw(&mut pf.c3, value),
                }
            }
            Slot::EndValue(i, j) => match f.phases[i].end.as_mut()? {
                EndsFile::One(e) => rw(&mut e.value, value),
                EndsFile::Many(v) => rw(&mut v.get_mut(j)?.value, value),
            },
        }
    }
}

/// Sets the numeric field `path` of a problem file: any path an independent
/// variable may use, or a setting of `[optimize]`: `optimize.max_iterations`,
/// `optimize.optimality_tolerance`, `optimize.fd_step`, `optimize.max_step`,
/// `optimize.objective.scale`, `optimize.variable[i].lower|upper|typical`,
/// `optimize.constraint[i].target|min|max|tolerance` or, when one constraint is
/// on that state variable, `optimize.constraint.VARIABLE.FIELD`.
pub fn set_path(file: &mut ProblemFile, path: &str, value: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!("{value} is not a finite number"));
    }
    if let Some(rest) = path.strip_prefix("optimize.") {
        return set_optimize(file, rest, value);
    }
    Slot::address(file, path)?.set(file, value);
    Ok(())
}

fn set_optimize(file: &mut ProblemFile, rest: &str, value: f64) -> Result<(), String> {
    let Some(section) = &file.optimize else {
        return Err("the problem has no [optimize] section".into());
    };
    let mut opt: OptimizeFile = section
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| format!("[optimize]: {}", e.message()))?;
    let segs: Vec<&str> = rest.split('.').collect();
    let constraint_field = |c: &mut ConstraintFile, name: &str, f: &str| -> Result<(), String> {
        let equality = c.target.is_some();
        match f {
            "target" if equality => c.target = Some(value),
            "min" | "max" if equality => {
                return Err(format!("{name} is an equality (target); set its target"));
            }
            "target" => return Err(format!("{name} is an inequality; set its min or max")),
            "min" => c.min = Some(value),
            "max" => c.max = Some(value),
            "tolerance" => c.tolerance = Some(value),
            _ => {
                return Err(format!(
                    "a constraint has target, min, max and tolerance, not '{f}'"
                ));
            }
        }
        Ok(())
    };
    match segs.as_slice() {
        ["max_iterations"] => {
            if !(value >= 1.0 && value.fract() == 0.0 && value < 1e9) {
                return Err(format!(
                    "max_iterations must be a whole number >= 1, not {value}"
                ));
            }
            opt.max_iterations = Some(value as usize);
        }
        ["optimality_tolerance"] => opt.optimality_tolerance = Some(value),
        ["fd_step"] => opt.fd_step = Some(value),
        ["max_step"] => opt.max_step = Some(value),
        ["objective", "scale"] => {
            opt.objective
                .as_mut()
                .ok_or("the problem has no [optimize.objective]")?
                .scale = Some(value);
        }
        [c, f] if indexed(c).0 == "constraint" => {
            let n = opt.constraints.len();
            let i = indexed(c)
                .1
                .filter(|i| *i < n)
                .ok_or_else(|| format!("there are {n} constraints: constraint[0..{n}]"))?;
            constraint_field(&mut opt.constraints[i], &format!("constraint[{i}]"), f)?;
        }
        ["constraint", var, f] => {
            let on: Vec<usize> = (0..opt.constraints.len())
                .filter(|i| opt.constraints[*i].variable == *var)
                .collect();
            match on.as_slice() {
                [i] => constraint_field(&mut opt.constraints[*i], &format!("constraint.{var}"), f)?,
                [] => return Err(format!("no constraint is on '{var}'")),
                _ => {
                    return Err(format!(
                        "{} constraints are on '{var}': say constraint[i] (i in {on:?})",
                        on.len()
                    ));
                }
            }
        }
        [v, f] if indexed(v).0 == "variable" => {
            let n = opt.variables.len();
            let i = indexed(v)
                .1
                .filter(|i| *i < n)
                .ok_or_else(|| format!("there are {n} variables: variable[0..{n}]"))?;
            let var = &mut opt.variables[i];
            match *f {
                "lower" => var.lower = Some(value),
                "upper" => var.upper = Some(value),
                "typical" => var.typical = Some(value),
                _ => {
                    return Err(format!(
                        "a variable has lower, upper and typical, not '{f}'"
                    ));
                }
            }
        }
        _ => {
            return Err("expected optimize.max_iterations, optimality_tolerance, fd_step, max_step, \
                        objective.scale, variable[i].FIELD, constraint[i].FIELD or constraint.VARIABLE.FIELD"
                .into());
        }
    }
    file.optimize = Some(toml::Value::try_from(&opt).map_err(|e| e.to_string())?);
    Ok(())
}

fn poly<'a>(f: &'a ProblemFile, i: usize, angle: &str) -> Option<&'a PolyFile> {
    let s = f.phases[i].steering.as_ref()?;
    match angle {
        "roll" => s.roll.as_ref(),
        "yaw" => s.yaw.as_ref(),
        "pitch" => s.pitch.as_ref(),
        "alpha" => s.alpha.as_ref(),
        "sideslip" => s.sideslip.as_ref(),
        _ => s.bank.as_ref(),
    }
}

fn poly_mut<'a>(f: &'a mut ProblemFile, i: usize, angle: &str) -> Option<&'a mut PolyFile> {
    let s = f.phases[i].steering.as_mut()?;
    match angle {
        "roll" => s.roll.as_mut(),
        "yaw" => s.yaw.as_mut(),
        "pitch" => s.pitch.as_mut(),
        "alpha" => s.alpha.as_mut(),
        "sideslip" => s.sideslip.as_mut(),
        _ => s.bank.as_mut(),
    }
}

/// The simulator as a nonlinear program.
#[derive(Clone, Debug)]
pub struct SimNlp {
    name: String,
    base: ProblemFile,
    slots: Vec<Slot>,
    vars: Vec<VarInfo>,
    objective: Option<(Output, ObjInfo)>,
    cons: Vec<(Output, ConForm)>,
    con_info: Vec<ConInfo>,
    record: bool,
    /// The built problem and where each variable lands in it, when every
    /// variable can be put there directly (see [`Prebuilt`]).
    prebuilt: Option<Prebuilt>,
    /// Solver settings from the file.
    pub settings: Settings,
    /// The runs last flown, to fly nearby points from.
    reuse: ReuseCache,
}

/// The runs a [`SimNlp`] last flew through [`SimNlp::run_at`] (the newest
/// first, a line search's worth), with their simulators, by point. Read by
/// the threads of a finite-difference batch; what it holds decides only how
/// much is flown, never the result. A clone starts empty.
#[derive(Default)]
struct ReuseCache(std::sync::Mutex<Vec<KeptPoint>>);

type KeptRun = std::sync::Arc<(Simulator, Kept)>;
type KeptPoint = (Vec<f64>, KeptRun);

impl ReuseCache {
    const CAPACITY: usize = 8;

    /// The kept run sharing the most phases with `sim` (the newest of equals).
    fn best_for(&self, sim: &Simulator) -> Option<KeptRun> {
        // Compared outside the lock: the threads of a batch do this at once.
        let runs: Vec<KeptRun> = self.0.lock().ok()?.iter().map(|(_, k)| k.clone()).collect();
        let mut best: Option<(usize, &KeptRun)> = None;
        for k in &runs {
            let shared = sim.shared_phases(&k.0, &k.1);
            if shared > 0 && best.is_none_or(|(s, _)| shared > s) {
                best = Some((shared, k));
            }
        }
        best.map(|(_, k)| k.clone())
    }
    fn set(&self, x: Vec<f64>, v: KeptRun) {
        if let Ok(mut g) = self.0.lock() {
            g.retain(|(k, _)| *k != x);
            g.insert(0, (x, v));
            g.truncate(Self::CAPACITY);
        }
    }
}

impl Clone for ReuseCache {
    fn clone(&self) -> Self {
        ReuseCache::default()
    }
}

impl std::fmt::Debug for ReuseCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ReuseCache")
    }
}

/// A problem built once, for variables that are copied verbatim into it:
/// steering coefficients, which land in their phase's polynomial and in the
/// phases that inherit it. An evaluation then patches a clone instead of
/// rebuilding from the file (a sixth of a shuttle evaluation, mostly
/// allocation). The places are found by building with probe values and
/// checked: patching the base with a probe must give the built problem.
#[derive(Clone, Debug)]
struct Prebuilt {
    problem: Problem,
    /// Per variable: (phase, angle, coefficient 0..=3) it sets.
    places: Vec<Vec<(usize, usize, usize)>>,
}

impl Prebuilt {
    fn put(problem: &mut Problem, places: &[(usize, usize, usize)], v: f64) {
        for &(pi, ai, k) in places {
            let poly = &mut problem.phases[pi].steering.angles[ai];
            match k {
                0 => poly.c0 = Some(v),
                _ => poly.c[k - 1] = v,
            }
        }
    }

    /// The patchable form of `nlp`, if every variable is a steering
    /// coefficient found verbatim in the built problem.
    fn of(nlp: &SimNlp) -> Option<Prebuilt> {
        if !nlp.slots.iter().all(|s| matches!(s, Slot::Steering(..))) {
            return None;
        }
        let x0: Vec<f64> = nlp.vars.iter().map(|v| v.initial).collect();
        let base = nlp.problem_at(&x0).ok()?;
        let mut places = Vec::with_capacity(x0.len());
        for j in 0..x0.len() {
            let mut found: Option<Vec<(usize, usize, usize)>> = None;
            for probe in [x0[j] + 1.25, 2.0 * x0[j] - 3.5] {
                let mut x = x0.clone();
                x[j] = probe;
                let built = nlp.problem_at(&x).ok()?;
                let mut at = Vec::new();
                for (pi, (a, b)) in base.phases.iter().zip(&built.phases).enumerate() {
                    for (ai, (pa, pb)) in
                        a.steering.angles.iter().zip(&b.steering.angles).enumerate()
                    {
                        if pa.c0 != pb.c0 {
                            at.push((pi, ai, 0));
                        }
                        for k in 0..3 {
                            if pa.c[k] != pb.c[k] {
                                at.push((pi, ai, k + 1));
                            }
                        }
                    }
                }
                let mut patched = base.clone();
                Prebuilt::put(&mut patched, &at, probe);
                if patched != built || found.as_ref().is_some_and(|f| *f != at) {
                    return None;
                }
                found = Some(at);
            }
            places.push(found?);
        }
        Some(Prebuilt {
            problem: base,
            places,
        })
    }
}

impl SimNlp {
    /// Reads `[optimize]` of a parsed problem file; `text` locates errors.
    pub fn new(name: &str, text: &str, file: &ProblemFile) -> Result<SimNlp, InputError> {
        let err = |path: KeyPath, message: String| InputError::Invalid {
            path: name.to_string(),
            at: if text.is_empty() {
                Location::default()
            } else {
                locate_toml(text, &path)
            },
            key: path.to_string(),
            message,
        };
        let root = KeyPath::default().key("optimize");
        let Some(value) = &file.optimize else {
            return Err(InputError::Missing {
                path: name.to_string(),
                message: "no [optimize] section: add variables and an objective or constraints to solve this problem".into(),
            });
        };
        let opt: OptimizeFile = value
            .clone()
            .try_into()
            .map_err(|e: toml::de::Error| err(root.clone(), e.message().to_string()))?;
        let mut settings = Settings::default();
        settings.method = opt.method.unwrap_or(settings.method);
        settings.max_iterations = opt.max_iterations.unwrap_or(settings.max_iterations);
        settings.optimality_tolerance = opt
            .optimality_tolerance
            .unwrap_or(settings.optimality_tolerance);
        settings.fd = opt.fd.unwrap_or(settings.fd);
        settings.fd_step = opt.fd_step.or(settings.fd_step);
        settings.max_step = opt.max_step.unwrap_or(settings.max_step);
        settings.validate().map_err(|m| err(root.clone(), m))?;
        if opt.variables.is_empty() {
            return Err(err(
                root.clone(),
                "needs at least one [[optimize.variable]]".into(),
            ));
        }
        let mut slots = Vec::new();
        let mut vars = Vec::new();
        for (i, v) in opt.variables.iter().enumerate() {
            let p = root.key("variable").index(i);
            let slot = Slot::resolve(file, &v.path)
                .map_err(|m| err(p.key("path"), format!("'{}': {m}", v.path)))?;
            let initial = slot.get(file).unwrap_or(0.0);
            let lower = v.lower.unwrap_or(f64::NEG_INFINITY);
            let upper = v.upper.unwrap_or(f64::INFINITY);
            for (key, b) in [("lower", lower), ("upper", upper)] {
                if b.is_nan() {
                    return Err(err(p.key(key), "must be a number".into()));
                }
            }
            if lower > upper {
                return Err(err(
                    p.key("lower"),
                    format!("'{}': lower ({lower}) exceeds upper ({upper})", v.path),
                ));
            }
            if initial < lower || initial > upper {
                return Err(err(
                    p.key(if initial < lower { "lower" } else { "upper" }),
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
                return Err(err(p.key("typical"), "must be positive".into()));
            }
            if slots.contains(&slot) {
                return Err(err(
                    p.key("path"),
                    format!("'{}' is already a variable", v.path),
                ));
            }
            slots.push(slot);
            vars.push(VarInfo {
                name: v.path.clone(),
                initial,
                lower,
                upper,
                typical,
            });
        }
        let phase_ok = |ph: &Option<String>, p: &KeyPath| -> Result<(), InputError> {
            if let Some(ph) = ph {
                let known = file.phases.iter().enumerate().any(|(i, f)| {
                    f.name.clone().unwrap_or_else(|| format!("phase_{}", i + 1)) == *ph
                });
                if !known && ph != "flight" {
                    return Err(err(p.clone(), format!("no phase is named '{ph}'")));
                }
            }
            Ok(())
        };
        let var_of = |key: &str, p: KeyPath| {
            Var::from_key(key).ok_or_else(|| {
                let hint = super::error::suggest(key, Var::ALL.iter().map(|v| v.key()))
                    .map(|s| format!(" (did you mean '{s}'?)"))
                    .unwrap_or_default();
                err(p, format!("unknown state variable '{key}'{hint}"))
            })
        };
        let mut record = false;
        let objective = match &opt.objective {
            None => None,
            Some(o) => {
                let p = root.key("objective");
                let var = var_of(&o.variable, p.key("variable"))?;
                phase_ok(&o.phase, &p.key("phase"))?;
                let at = o.phase.clone().map_or(At::Final, At::PhaseEnd);
                let name = match &o.phase {
                    Some(ph) => format!("{} at {ph}", var.key()),
                    None => format!("{} (final)", var.key()),
                };
                if o.scale.is_some_and(|s| s.is_nan() || s <= 0.0) {
                    return Err(err(p.key("scale"), "must be positive".into()));
                }
                Some((
                    Output { var, at },
                    ObjInfo {
                        name,
                        maximize: o.sense == Sense::Maximize,
                        scale: o.scale,
                    },
                ))
            }
        };
        let mut cons = Vec::new();
        let mut con_info = Vec::new();
        for (i, c) in opt.constraints.iter().enumerate() {
            let p = root.key("constraint").index(i);
            let var = var_of(&c.variable, p.key("variable"))?;
            phase_ok(&c.phase, &p.key("phase"))?;
            phase_ok(&c.over, &p.key("over"))?;
            if c.phase.is_some() && c.over.is_some() {
                return Err(err(
                    p.key("over"),
                    "give phase (a value at its end) or over (an extreme along it), not both"
                        .into(),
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
                _ => return Err(err(p.clone(), "give target, or min and/or max".into())),
            };
            for (key, v) in [("target", c.target), ("min", c.min), ("max", c.max)] {
                if v.is_some_and(|v| !v.is_finite()) {
                    return Err(err(p.key(key), "must be a finite number".into()));
                }
            }
            if let (Some(lo), Some(hi)) = (c.min, c.max)
                && lo > hi
            {
                return Err(err(
                    p.key("min"),
                    format!("min ({lo}) exceeds max ({hi}): no value meets both"),
                ));
            }
            let where_ = match (&c.phase, &c.over) {
                (Some(ph), None) => format!(" at {ph}"),
                (None, Some(o)) => format!(" over {o}"),
                _ => String::new(),
            };
            for (form, op, bound) in forms {
                let at = match (&c.over, &c.phase, &form) {
                    (Some(o), _, f) => {
                        record = true;
                        let phase = if o == "flight" { None } else { Some(o.clone()) };
                        At::Path(phase, !matches!(f, ConForm::Min(_)))
                    }
                    (None, Some(ph), _) => At::PhaseEnd(ph.clone()),
                    (None, None, _) => At::Final,
                };
                let tol = c.tolerance.unwrap_or(1e-6 * bound.abs().max(1.0));
                if tol.is_nan() || tol <= 0.0 {
                    return Err(err(p.key("tolerance"), "must be positive".into()));
                }
                let kind = if matches!(form, ConForm::Eq(_)) {
                    ConKind::Eq
                } else {
                    ConKind::Ineq
                };
                con_info.push(ConInfo {
                    name: format!("{}{where_} {op} {bound}", var.key()),
                    kind,
                    scale: tol,
                });
                cons.push((
                    Output {
                        var,
                        at: at.clone(),
                    },
                    form,
                ));
            }
        }
        if objective.is_none() && cons.is_empty() {
            return Err(err(
                root,
                "needs an objective or at least one constraint".into(),
            ));
        }
        Ok(SimNlp {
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
        })
        .map(|mut nlp| {
            nlp.prebuilt = Prebuilt::of(&nlp);
            nlp
        })
    }

    /// Starts the optimization from `x` (clamped to the bounds) instead of the
    /// file's values; scaling (typical sizes) stays as the file gives it.
    pub fn start_from(&mut self, x: &[f64]) {
        for (v, x) in self.vars.iter_mut().zip(x) {
            v.initial = x.clamp(v.lower, v.upper);
        }
    }

    /// The problem file with `x` put in.
    pub fn file_at(&self, x: &[f64]) -> ProblemFile {
        let mut f = self.base.clone();
        for (s, v) in self.slots.iter().zip(x) {
            s.set(&mut f, *v);
        }
        f
    }

    /// The problem with `x` put in.
    pub fn problem_at(&self, x: &[f64]) -> Result<Problem, InputError> {
        build::build(&self.name, "", &self.file_at(x))
    }

    /// [`SimNlp::problem_at`], patching the prebuilt problem where it can
    /// (a value that is not finite is rebuilt, so it gets the build's error).
    fn problem_for_run(&self, x: &[f64]) -> Result<Problem, InputError> {
        match &self.prebuilt {
            Some(pre) if x.iter().all(|v| v.is_finite()) => {
                let mut p = pre.problem.clone();
                for (places, v) in pre.places.iter().zip(x) {
                    Prebuilt::put(&mut p, places, *v);
                }
                Ok(p)
            }
            _ => self.problem_at(x),
        }
    }

    /// The simulator of the problem at `x`.
    fn simulator_at(&self, x: &[f64]) -> Result<Simulator, EvalError> {
        self.problem_for_run(x)
            .map(Simulator::new)
            .map_err(|e| EvalError(e.to_string()))
    }

    /// Flies the problem at `x`, recording the trajectory when asked or when
    /// a path constraint needs it (so reports of the run can evaluate them).
    pub fn run_at(&self, x: &[f64], record: bool) -> Result<Run, EvalError> {
        let sim = self.simulator_at(x)?;
        let fail = |e: SimError| EvalError(e.to_string());
        if record || self.record {
            return sim.run(RunOptions { record: true }).map_err(fail);
        }
        let base = self.reuse.best_for(&sim);
        let (run, kept) = sim
            .run_kept(base.as_ref().map(|b| (&b.0, &b.1)))
            .map_err(fail)?;
        self.reuse.set(x.to_vec(), std::sync::Arc::new((sim, kept)));
        Ok(run)
    }

    /// [`SimNlp::run_at`] for a point near one run before (a
    /// finite-difference perturbation), keeping nothing: perturbations do
    /// not push the points they are taken about out of the kept runs.
    fn run_near(&self, x: &[f64]) -> Result<Run, EvalError> {
        let sim = self.simulator_at(x)?;
        match self.reuse.best_for(&sim) {
            Some(b) if !self.record => sim.run_reusing(&b.0, &b.1).map(|(run, _)| run),
            _ => sim.run(RunOptions {
                record: self.record,
            }),
        }
        .map_err(|e| EvalError(e.to_string()))
    }

    /// The objective (minimization form) and constraint values of a run.
    fn eval_run(&self, run: &Run) -> Result<Eval, EvalError> {
        let (obj, vals) = self.outputs(run)?;
        let f = match (&self.objective, obj) {
            (Some((_, info)), Some(v)) => {
                if info.maximize {
                    -v
                } else {
                    v
                }
            }
            _ => 0.0,
        };
        let c = self
            .cons
            .iter()
            .zip(vals)
            .map(|((_, form), v)| match form {
                ConForm::Eq(t) => v - t,
                ConForm::Min(lo) => lo - v,
                ConForm::Max(hi) => v - hi,
            })
            .collect();
        Ok(Eval { f, c })
    }

    /// Display value of an output in a run.
    fn output(&self, run: &Run, o: &Output) -> Result<f64, EvalError> {
        let idx = o.var.index();
        let scale = o.var.display_scale();
        match &o.at {
            At::Final => {
                if run.status != RunStatus::Completed {
                    return Err(EvalError(format!(
                        "the flight ended early ({})",
                        run.status.name()
                    )));
                }
                Ok(run.final_state().map_or(f64::NAN, |s| s.values[idx]) * scale)
            }
            At::PhaseEnd(ph) => {
                let s = run.phase_end(ph).ok_or_else(|| {
                    EvalError(format!(
                        "phase '{ph}' was not reached ({})",
                        run.status.name()
                    ))
                })?;
                Ok(s.values[idx] * scale)
            }
            At::Path(ph, max) => {
                let phase_index = match ph {
                    None => None,
                    Some(name) => Some(
                        run.phases
                            .iter()
                            .position(|p| &p.name == name)
                            .ok_or_else(|| EvalError(format!("phase '{name}' was not reached")))?,
                    ),
                };
                let pts: Vec<(f64, f64)> = run
                    .trajectory
                    .iter()
                    .filter(|p| phase_index.is_none_or(|i| p.phase == i))
                    .map(|p| (p.values[Var::Time.index()], p.values[idx] * scale))
                    .collect();
                Ok(path_extreme(&pts, *max))
            }
        }
    }

    /// Named output values at `x`: the objective (user sense) and each constraint's value.
    pub fn outputs(&self, run: &Run) -> Result<(Option<f64>, Vec<f64>), EvalError> {
        let obj = match &self.objective {
            None => None,
            Some((o, _)) => Some(self.output(run, o)?),
        };
        let cons = self
            .cons
            .iter()
            .map(|(o, _)| self.output(run, o))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((obj, cons))
    }

    /// Target or bound of each constraint.
    pub fn constraint_targets(&self) -> Vec<f64> {
        self.cons
            .iter()
            .map(|(_, f)| match f {
                ConForm::Eq(t) | ConForm::Min(t) | ConForm::Max(t) => *t,
            })
            .collect()
    }
}

impl Nlp for SimNlp {
    fn variables(&self) -> &[VarInfo] {
        &self.vars
    }
    fn constraints(&self) -> &[ConInfo] {
        &self.con_info
    }
    fn objective(&self) -> Option<&ObjInfo> {
        self.objective.as_ref().map(|(_, i)| i)
    }
    fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
        self.eval_run(&self.run_at(x, self.record)?)
    }
    fn eval_near(&self, _base: &[f64], x: &[f64]) -> Result<Eval, EvalError> {
        self.eval_run(&self.run_near(x)?)
    }
}

/// The largest (or smallest) value of sampled points `(t, v)` on the
/// piecewise-cubic Hermite curve through them (slopes from the three-point
/// parabola at each sample, one-sided at the ends and at repeated times).
/// The largest sample jumps from step to step as the inputs change (and
/// optimizers are drawn to those kinks); the curve's extreme is the maximum
/// of functions continuous in the samples, so it moves continuously, which
/// finite-difference gradients need.
fn path_extreme(pts: &[(f64, f64)], max: bool) -> f64 {
    let sign = if max { 1.0 } else { -1.0 };
    let n = pts.len();
    // Work on sign·v, so the extreme is a maximum.
    let v = |i: usize| sign * pts[i].1;
    let usable =
        |a: usize| a + 1 < n && v(a).is_finite() && v(a + 1).is_finite() && pts[a + 1].0 > pts[a].0;
    let slope = |a: usize| (v(a + 1) - v(a)) / (pts[a + 1].0 - pts[a].0);
    let derivative = |c: usize| -> f64 {
        let left = c > 0 && usable(c - 1);
        let right = usable(c);
        match (left, right) {
            (true, true) => {
                let (h0, h1) = (pts[c].0 - pts[c - 1].0, pts[c + 1].0 - pts[c].0);
                (h1 * slope(c - 1) + h0 * slope(c)) / (h0 + h1)
            }
            (true, false) => slope(c - 1),
            (false, true) => slope(c),
            (false, false) => 0.0,
        }
    };
    let mut best = f64::NEG_INFINITY;
    for i in 0..n {
        if v(i).is_finite() {
            best = best.max(v(i));
        }
    }
    if !best.is_finite() {
        return -sign * f64::INFINITY;
    }
    for a in 0..n.saturating_sub(1) {
        if !usable(a) {
            continue;
        }
        let h = pts[a + 1].0 - pts[a].0;
        let (v0, v1) = (v(a), v(a + 1));
        let (m0, m1) = (h * derivative(a), h * derivative(a + 1));
        // p(s) = c3 s³ + c2 s² + m0 s + v0 on s in [0, 1].
        let c3 = 2.0 * (v0 - v1) + m0 + m1;
        let c2 = 3.0 * (v1 - v0) - 2.0 * m0 - m1;
        let p = |s: f64| ((c3 * s + c2) * s + m0) * s + v0;
        // Roots of p'(s) = 3 c3 s² + 2 c2 s + m0 inside (0, 1).
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, m0);
        let mut roots = [f64::NAN; 2];
        if qa.abs() <= 1e-14 * (qb.abs() + qc.abs()) {
            if qb != 0.0 {
                roots[0] = -qc / qb;
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let r = disc.sqrt();
                // Stable form of the two roots.
                let q = -0.5 * (qb + qb.signum() * r);
                roots[0] = q / qa;
                if q != 0.0 {
                    roots[1] = qc / q;
                }
            }
        }
        for s in roots {
            if s > 0.0 && s < 1.0 {
                best = best.max(p(s));
            }
        }
    }
    sign * best
}

#[cfg(test)]
mod tests {
    use super::{SimNlp, path_extreme};
    use crate::optim::Nlp;

    fn nlp_of(file: &str) -> SimNlp {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let (_, f) = crate::problem::build::parse_toml(file, &text).unwrap();
        SimNlp::new(file, &text, &f).unwrap()
    }

    #[test]
    fn patched_problems_equal_rebuilt_ones() {
        // The shuttle's variables are all pitch rates (patched); the others
        // mix in masses, times and the azimuth (rebuilt).
        for (file, patched) in [
            ("problems/shuttle_ascent.toml", true),
            ("problems/two_burn_transfer.toml", false),
            ("problems/vls_alfa.toml", false),
        ] {
            let nlp = nlp_of(file);
            assert_eq!(nlp.prebuilt.is_some(), patched, "{file}");
            let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
            for k in 0..5 {
                let x: Vec<f64> = x0
                    .iter()
                    .enumerate()
                    .map(|(j, v)| v * (1.0 + 0.01 * ((j + 3 * k) % 7) as f64 - 0.03))
                    .collect();
                assert_eq!(
                    nlp.problem_for_run(&x).unwrap(),
                    nlp.problem_at(&x).unwrap(),
                    "{file}"
                );
            }
        }
    }

    #[test]
    fn a_phase_inheriting_a_polynomial_gets_its_patched_coefficient() {
        // The shuttle's "insertion" phase gives no steering: it flies
        // second_stage_2's pitch rate (its c0 continues).
        let nlp = nlp_of("problems/shuttle_ascent.toml");
        let pre = nlp.prebuilt.as_ref().unwrap();
        let last = nlp.vars.len() - 1;
        let phases: Vec<usize> = pre.places[last].iter().map(|p| p.0).collect();
        let names: Vec<&str> = phases
            .iter()
            .map(|&i| pre.problem.phases[i].name.as_str())
            .collect();
        assert_eq!(names, ["second_stage_2", "insertion"]);
    }

    #[test]
    fn path_extremes_are_refined_between_samples() {
        let par = |t: f64| 5.0 - (t - 1.3) * (t - 1.3);
        let pts: Vec<(f64, f64)> = [0.0, 1.0, 2.0, 3.0].iter().map(|&t| (t, par(t))).collect();
        assert!(
            (path_extreme(&pts, true) - 5.0).abs() < 1e-12,
            "{}",
            path_extreme(&pts, true)
        );
        // Unequal steps still give the exact vertex of a parabola (away from the ends).
        let pts: Vec<(f64, f64)> = [0.0, 0.5, 1.0, 2.5, 2.7]
            .iter()
            .map(|&t| (t, par(t)))
            .collect();
        assert!((path_extreme(&pts, true) - 5.0).abs() < 1e-12);
        // Minimum of the mirrored samples.
        let neg: Vec<(f64, f64)> = pts.iter().map(|&(t, v)| (t, -v)).collect();
        assert!((path_extreme(&neg, false) + 5.0).abs() < 1e-12);
        // Extreme at an end (monotonic): the sample itself.
        let mono = [(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)];
        assert_eq!(path_extreme(&mono, true), 4.0);
        assert_eq!(path_extreme(&mono, false), 1.0);
        assert_eq!(path_extreme(&[], true), f64::NEG_INFINITY);
    }

    #[test]
    fn a_path_extreme_is_continuous_as_the_samples_slide_past_the_peak() {
        // An asymmetric peak sampled every 1 s on a grid shifted by `off`: a
        // parabola through the largest sample and its neighbours jumps where
        // that sample changes; the Hermite curve's maximum does not.
        let f = |t: f64| 5.0 + (1.1 * (t - 2.3)).cos() + 0.3 * (0.8 * t).sin();
        let peak = |off: f64| {
            let pts: Vec<(f64, f64)> = (0..6).map(|k| k as f64 + off).map(|t| (t, f(t))).collect();
            path_extreme(&pts, true)
        };
        let vals: Vec<f64> = (0..=1000).map(|k| peak(k as f64 / 1000.0)).collect();
        let worst = vals
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        // The peak's own motion is ~1e-4 per shift; a jump would be ~1e-2.
        assert!(
            worst < 1e-3,
            "largest change between neighbouring shifts: {worst}"
        );
        let true_peak = (0..=400_000)
            .map(|k| f(0.5 + k as f64 * 1e-5))
            .fold(f64::NEG_INFINITY, f64::max);
        let (mut err, mut err_raw) = (0.0, 0.0);
        for (k, v) in vals.iter().enumerate() {
            let off = k as f64 / 1000.0;
            let raw = (0..6)
                .map(|j| f(j as f64 + off))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                *v >= raw - 1e-12 && (v - true_peak).abs() < 0.05,
                "{v} vs {true_peak}"
            );
            err += (v - true_peak).abs();
            err_raw += (raw - true_peak).abs();
        }
        assert!(
            err < 0.3 * err_raw,
            "mean error {err} vs sampled {err_raw} (×1000)"
        );
    }
}
