//! One typed result record: what `solve --json` prints, what each batch
//! line holds (with its case around it), what `merge` joins, what the CSV
//! table lists and what `plot` draws from. Each key is defined here once.
//! Numbers that are not finite are written as `null` and read back as NaN.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{Map, Value};

use super::state_json;
use crate::nlp::Flown;
use crate::optim::{self, Method, Nlp, Solution};
use crate::state::Var;

/// How a solve, or a batch case, ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ResultStatus {
    /// Constraints met and first-order optimality within tolerance.
    Converged,
    /// The iteration limit came first.
    MaxIterations,
    /// The constraint violation cannot be reduced further.
    Infeasible,
    /// No step improved the merit, or the steps stalled.
    LineSearchFailed,
    /// The start, or every finite-difference point, could not be flown.
    SimulationFailed,
    /// A batch case whose values make the problem invalid (nothing was solved).
    InputError,
    /// A Monte Carlo sample flown open-loop to the end of its last phase.
    Completed,
    /// A Monte Carlo sample flown open-loop that hit the ground or a
    /// phase's time limit before its last phase ended.
    EndedEarly,
}

impl ResultStatus {
    /// Every status, in the order of the guide's table.
    pub const ALL: [ResultStatus; 8] = [
        ResultStatus::Converged,
        ResultStatus::MaxIterations,
        ResultStatus::Infeasible,
        ResultStatus::LineSearchFailed,
        ResultStatus::SimulationFailed,
        ResultStatus::InputError,
        ResultStatus::Completed,
        ResultStatus::EndedEarly,
    ];

    /// The name written in records.
    pub fn name(self) -> &'static str {
        match self {
            ResultStatus::Converged => "converged",
            ResultStatus::MaxIterations => "max_iterations",
            ResultStatus::Infeasible => "infeasible",
            ResultStatus::LineSearchFailed => "line_search_failed",
            ResultStatus::SimulationFailed => "simulation_failed",
            ResultStatus::InputError => "input_error",
            ResultStatus::Completed => "completed",
            ResultStatus::EndedEarly => "ended_early",
        }
    }

    /// Whether a case gave what it was run for: a solve converged, an
    /// open-loop flight completed.
    pub fn succeeded(self) -> bool {
        matches!(self, ResultStatus::Converged | ResultStatus::Completed)
    }
}

impl From<optim::Status> for ResultStatus {
    fn from(s: optim::Status) -> Self {
        match s {
            optim::Status::Converged => ResultStatus::Converged,
            optim::Status::MaxIterations => ResultStatus::MaxIterations,
            optim::Status::Infeasible => ResultStatus::Infeasible,
            optim::Status::LineSearchFailed => ResultStatus::LineSearchFailed,
            optim::Status::SimulationFailed => ResultStatus::SimulationFailed,
        }
    }
}

/// What the objective asks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sense {
    /// Smaller is better.
    Minimize,
    /// Larger is better.
    Maximize,
    /// No objective: meet the constraints (targeting).
    Target,
}

/// The constraints' records of a flown point: each one's value in the
/// flight (NaN where it could not be read).
fn constraint_records(cons: &[crate::optim::ConInfo], flown: &Flown) -> Vec<ConstraintRecord> {
    let values = flown.values.as_deref();
    cons.iter()
        .enumerate()
        .map(|(i, c)| ConstraintRecord {
            name: c.name.clone(),
            kind: c.kind.name().to_string(),
            target: flown.targets.get(i).copied().unwrap_or(f64::NAN),
            value: values.map_or(f64::NAN, |v| v[i]),
            tolerance: c.scale,
        })
        .collect()
}

/// f64 written as null when not finite, read back from null as NaN.
pub(crate) mod nullable {
    use super::*;

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// An independent variable: where it started and where it ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VariableRecord {
    /// Its problem path.
    pub name: String,
    /// Its value at the start.
    #[serde(with = "nullable")]
    pub initial: f64,
    /// Its value at the reported point.
    #[serde(rename = "final", with = "nullable")]
    pub final_value: f64,
}

/// A constraint: its target or bound and its value at the reported point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConstraintRecord {
    /// Its name (variable, where, relation, bound).
    pub name: String,
    /// `eq` or `ineq`.
    pub kind: String,
    /// The target or bound.
    #[serde(with = "nullable")]
    pub target: f64,
    /// Its value at the reported point (null when it could not be read).
    #[serde(with = "nullable")]
    pub value: f64,
    /// Met when within this of the target or bound.
    #[serde(with = "nullable")]
    pub tolerance: f64,
}

/// One iteration of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iteration number (0 = the start).
    pub iteration: usize,
    /// Objective in the user's sense and units.
    #[serde(with = "nullable")]
    pub objective: f64,
    /// Largest violation in units of each constraint's tolerance.
    #[serde(with = "nullable")]
    pub max_violation: f64,
    /// Scaled first-order optimality.
    #[serde(with = "nullable")]
    pub optimality: f64,
    /// Largest scaled change of a variable in the step just taken.
    #[serde(with = "nullable")]
    pub step: f64,
    /// Simulations so far.
    pub simulations: usize,
}

impl From<&optim::Iteration> for IterationRecord {
    fn from(it: &optim::Iteration) -> Self {
        IterationRecord {
            iteration: it.iteration,
            objective: it.objective,
            max_violation: it.max_violation,
            optimality: it.optimality,
            step: it.step,
            simulations: it.evaluations,
        }
    }
}

/// Which end-state values a record carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FinalState {
    /// Every catalogue key and the state vectors (`solve --json`).
    All,
    /// The summary keys of [`SUMMARY_KEYS`] (batch lines).
    Summary,
}

/// The end-state values every batch line carries (besides the objective
/// and the constrained variables).
pub const SUMMARY_KEYS: [Var; 12] = [
    Var::Time,
    Var::Altitude,
    Var::VelocityInertialNorm,
    Var::FlightPathInertial,
    Var::Mass,
    Var::PropellantMass,
    Var::Latitude,
    Var::Longitude,
    Var::Downrange,
    Var::Inclination,
    Var::ApogeeAltitude,
    Var::PerigeeAltitude,
];

/// The summary keys of an end state, in their units.
fn summary_state(s: &crate::sim::Snapshot) -> Map<String, Value> {
    SUMMARY_KEYS
        .iter()
        .map(|v| (v.key().to_string(), super::json_number(s.display(*v))))
        .collect()
}

/// What a Monte Carlo line keeps of each phase's end: when and where it
/// ended, and where the vehicle would fall from there (a spent stage's
/// impact point; null in orbit).
pub const PHASE_END_KEYS: [Var; 6] = [
    Var::Time,
    Var::Altitude,
    Var::VelocityInertialNorm,
    Var::ImpactLatitude,
    Var::ImpactLongitude,
    Var::ImpactDownrange,
];

/// One phase's end in a Monte Carlo line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhaseEndRecord {
    /// The phase.
    pub name: String,
    /// The vehicle it flew.
    pub vehicle: String,
    /// The values of [`PHASE_END_KEYS`] at its end.
    pub end: Map<String, Value>,
}

/// Each phase's end of a run of `problem`, as a Monte Carlo line keeps it.
pub fn phase_ends(run: &crate::sim::Run, problem: &crate::problem::Problem) -> Vec<PhaseEndRecord> {
    run.phases
        .iter()
        .enumerate()
        .map(|(i, p)| PhaseEndRecord {
            name: p.name.clone(),
            vehicle: problem
                .phases
                .get(i)
                .and_then(|ph| problem.vehicles.get(ph.vehicle))
                .map_or_else(String::new, |v| v.name.clone()),
            end: PHASE_END_KEYS
                .iter()
                .map(|v| (v.key().to_string(), super::json_number(p.end.display(*v))))
                .collect(),
        })
        .collect()
}

/// Which point a solve reports: `kind` is `last_iterate`, `iterate` (an
/// earlier iterate, better than every later point) or `trial` (a point
/// flown during the iteration and not taken as the next iterate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReportedPoint {
    /// `last_iterate`, `iterate` or `trial`.
    pub kind: String,
    /// The iteration it belongs to.
    pub iteration: usize,
}

impl ReportedPoint {
    /// In words, for the summary.
    pub fn describe(&self) -> String {
        match self.kind.as_str() {
            "last_iterate" => format!("the last iterate (iteration {})", self.iteration),
            "iterate" => format!(
                "iteration {}'s, the best point flown (the later iterates were worse)",
                self.iteration
            ),
            _ => format!(
                "a trial point of iteration {}, the best point flown (not taken as an iterate)",
                self.iteration
            ),
        }
    }

    /// Short, for tables: `last`, `it 9`, `trial 9`.
    pub fn short(&self) -> String {
        match self.kind.as_str() {
            "last_iterate" => "last".to_string(),
            "iterate" => format!("it {}", self.iteration),
            _ => format!("trial {}", self.iteration),
        }
    }
}

/// The result of one solve.
///
/// The reported point is the best one found (the least violated beyond
/// tolerance, then the lowest objective), not necessarily the last iterate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveRecord {
    /// How it ended.
    pub status: ResultStatus,
    /// Why, in words.
    pub message: String,
    /// `sqp` or `pgm`.
    pub method: String,
    /// The objective variable and where it is read (null when targeting).
    pub objective_name: Option<String>,
    /// What the objective asks.
    pub sense: Sense,
    /// The objective at the reported point, in its own sense (targeting:
    /// the scaled change ½‖Δu‖², Δu the variables' changes in units of
    /// their `typical`; null when not known).
    pub objective: Option<f64>,
    /// Iterations taken.
    pub iterations: usize,
    /// Simulations used.
    pub simulations: usize,
    /// Which point is reported (none for a case never solved).
    #[serde(default)]
    pub reported_point: Option<ReportedPoint>,
    /// Largest constraint violation at the reported point, in tolerances.
    #[serde(with = "nullable")]
    pub max_constraint_violation: f64,
    /// The variables.
    pub variables: Vec<VariableRecord>,
    /// The constraints.
    pub constraints: Vec<ConstraintRecord>,
    /// The iteration log (left out of batch lines).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<Vec<IterationRecord>>,
    /// The end state at the reported point, keys in their units.
    #[serde(rename = "final")]
    pub final_state: Option<Map<String, Value>>,
    /// Why the reported point could not be flown again, if it could not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub run_error: Option<String>,
    /// What the flight at the reported point says besides its states:
    /// warnings, and table lookups that left their tables.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Each phase's end (Monte Carlo lines): the keys of [`PHASE_END_KEYS`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub phase_ends: Vec<PhaseEndRecord>,
    /// Wall-clock time of the solve.
    #[serde(with = "nullable")]
    pub wall_time_s: f64,
}

impl SolveRecord {
    /// The record of `sol` (solved by `method`), with what its point flew
    /// to (`flown`).
    pub fn new(
        nlp: &dyn Nlp,
        sol: &Solution,
        method: Method,
        flown: &Flown,
        final_state: FinalState,
        with_history: bool,
        wall_time_s: f64,
    ) -> SolveRecord {
        let run = flown.run.as_ref().ok();
        let state = run
            .and_then(|r| r.final_state())
            .map(|s| match final_state {
                FinalState::All => match state_json(s) {
                    Value::Object(m) => m,
                    _ => Map::new(),
                },
                FinalState::Summary => summary_state(s),
            });
        SolveRecord {
            status: sol.status.into(),
            message: sol.message.clone(),
            method: method.name().to_string(),
            objective_name: nlp.objective().map(|o| o.name.clone()),
            sense: match nlp.objective() {
                None => Sense::Target,
                Some(o) if o.maximize => Sense::Maximize,
                Some(_) => Sense::Minimize,
            },
            objective: sol.objective.is_finite().then_some(sol.objective),
            iterations: sol.iterations,
            simulations: sol.evaluations,
            reported_point: Some(ReportedPoint {
                kind: sol.reported.kind().to_string(),
                iteration: sol.reported.iteration(),
            }),
            max_constraint_violation: sol.max_violation,
            variables: nlp
                .variables()
                .iter()
                .zip(&sol.x)
                .map(|(v, x)| VariableRecord {
                    name: v.name.clone(),
                    initial: v.initial,
                    final_value: *x,
                })
                .collect(),
            constraints: constraint_records(nlp.constraints(), flown),
            history: with_history.then(|| sol.history.iter().map(Into::into).collect()),
            final_state: state,
            run_error: flown.run.as_ref().err().map(|e| e.to_string()),
            notes: run.map(super::notes).unwrap_or_default(),
            phase_ends: Vec::new(),
            wall_time_s,
        }
    }

    /// The record of a flight of the file's own values, no solve (a Monte
    /// Carlo sample in `simulate` mode): the objective and constraints read
    /// from the flight when the problem has them (`nlp`), the end state,
    /// and each phase's end.
    pub fn open_loop(
        nlp: Option<&dyn Nlp>,
        problem: &crate::problem::Problem,
        flown: &Flown,
        objective: Option<f64>,
        c: Option<&[f64]>,
        wall_time_s: f64,
    ) -> SolveRecord {
        let run = flown.run.as_ref().ok();
        let (status, message) = match &flown.run {
            Ok(r) if r.status == crate::sim::RunStatus::Completed => (
                ResultStatus::Completed,
                "flown open-loop to its end".to_string(),
            ),
            Ok(r) => (
                ResultStatus::EndedEarly,
                format!("flown open-loop: {}", r.status.name().replace('_', " ")),
            ),
            Err(e) => (ResultStatus::SimulationFailed, e.to_string()),
        };
        let constraints =
            constraint_records(nlp.map(|n| n.constraints()).unwrap_or_default(), flown);
        // In tolerances, as a solve reports it (c in the ≤ 0 form of each kind).
        let max_constraint_violation = match (nlp, c) {
            (Some(n), Some(c)) => n
                .constraints()
                .iter()
                .zip(c)
                .map(|(info, c)| match info.kind {
                    optim::ConKind::Eq => c.abs() / info.scale,
                    optim::ConKind::Ineq => c.max(0.0) / info.scale,
                })
                .fold(0.0, f64::max),
            _ => f64::NAN,
        };
        SolveRecord {
            status,
            message,
            method: "open_loop".to_string(),
            objective_name: nlp.and_then(|n| n.objective()).map(|o| o.name.clone()),
            sense: match nlp.and_then(|n| n.objective()) {
                None => Sense::Target,
                Some(o) if o.maximize => Sense::Maximize,
                Some(_) => Sense::Minimize,
            },
            objective: objective.filter(|x| x.is_finite()),
            iterations: 0,
            simulations: 1,
            reported_point: None,
            max_constraint_violation,
            variables: nlp
                .map(|n| n.variables())
                .unwrap_or_default()
                .iter()
                .map(|v| VariableRecord {
                    name: v.name.clone(),
                    initial: v.initial,
                    final_value: v.initial,
                })
                .collect(),
            constraints,
            history: None,
            final_state: run.and_then(|r| r.final_state()).map(summary_state),
            run_error: None,
            notes: run.map(super::notes).unwrap_or_default(),
            phase_ends: run.map(|r| phase_ends(r, problem)).unwrap_or_default(),
            wall_time_s,
        }
    }

    /// The record of a case that could not even be set up (an invalid row).
    pub fn input_error(message: String, wall_time_s: f64) -> SolveRecord {
        SolveRecord {
            status: ResultStatus::InputError,
            message,
            method: String::new(),
            objective_name: None,
            sense: Sense::Target,
            objective: None,
            iterations: 0,
            simulations: 0,
            reported_point: None,
            max_constraint_violation: f64::NAN,
            variables: Vec::new(),
            constraints: Vec::new(),
            history: None,
            final_state: None,
            run_error: None,
            notes: Vec::new(),
            phase_ends: Vec::new(),
            wall_time_s,
        }
    }

    /// A value of the end state (`final.KEY`).
    pub fn final_value(&self, key: &str) -> Option<f64> {
        self.final_state.as_ref()?.get(key)?.as_f64()
    }
}

/// The inputs of a batch case: problem path → value, in column order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Inputs(pub Vec<(String, f64)>);

impl Inputs {
    /// The value of the input `path`.
    pub fn get(&self, path: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == path).map(|(_, v)| *v)
    }
}

impl Serialize for Inputs {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for Inputs {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Inputs, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Inputs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table of problem paths and numbers")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut a: A) -> Result<Inputs, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = a.next_entry::<String, f64>()? {
                    out.push((k, v));
                }
                Ok(Inputs(out))
            }
        }
        d.deserialize_map(Visit)
    }
}

/// What a Monte Carlo line says of its run (the sample is the line's
/// `inputs`, drawn from `seed` and the case number alone).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MonteCarloRecord {
    /// `simulate` (open-loop) or `solve` (re-optimized from the nominal).
    pub mode: String,
    /// The seed the samples were drawn from.
    pub seed: u64,
    /// The outputs its statistics summarize (empty: the defaults).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<String>,
}

/// One batch line: the case and its result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseRecord {
    /// Fingerprint of the batch (problem text, cases, method, warm start).
    pub batch: String,
    /// Case number (0-based, in the order of the cases).
    pub case: usize,
    /// Number of cases in the whole batch.
    pub total_cases: usize,
    /// The case's values of the problem paths.
    pub inputs: Inputs,
    /// The case whose solution this one started from.
    pub warm_start_from: Option<usize>,
    /// A Monte Carlo sample: how it was drawn and flown.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub monte_carlo: Option<MonteCarloRecord>,
    /// The result.
    #[serde(flatten)]
    pub result: SolveRecord,
}

impl CaseRecord {
    /// A number of the line by key: an input path (`inputs.PATH` or
    /// `PATH`), a top-level count (`objective`, `iterations`,
    /// `simulations`, `max_constraint_violation`, `wall_time_s`), an
    /// end-state key (`final.KEY` or `KEY`), a variable's final value (its
    /// path) or a constraint's value (its name).
    pub fn value(&self, key: &str) -> Option<f64> {
        let r = &self.result;
        if let Some(k) = key.strip_prefix("inputs.") {
            return self.inputs.get(k);
        }
        if let Some(k) = key.strip_prefix("final.") {
            return r.final_value(k);
        }
        // An input first: a dispersed or swept path may start with phase.NAME.
        if let Some(v) = self.inputs.get(key) {
            return Some(v);
        }
        // phase.NAME.KEY: a phase's end (phase names have no dots).
        if let Some((name, k)) = key.strip_prefix("phase.").and_then(|k| k.split_once('.'))
            && let Some(p) = r.phase_ends.iter().find(|p| p.name == name)
        {
            return p.end.get(k).and_then(Value::as_f64);
        }
        let finite = |x: f64| x.is_finite().then_some(x);
        let scalar = match key {
            "objective" => r.objective,
            "iterations" => Some(r.iterations as f64),
            "simulations" => Some(r.simulations as f64),
            "max_constraint_violation" => finite(r.max_constraint_violation),
            "wall_time_s" => finite(r.wall_time_s),
            _ => None,
        };
        self.inputs
            .get(key)
            .or(scalar)
            .or_else(|| r.final_value(key))
            .or_else(|| {
                r.variables
                    .iter()
                    .find(|v| v.name == key)
                    .and_then(|v| finite(v.final_value))
            })
            .or_else(|| {
                r.constraints
                    .iter()
                    .find(|c| c.name == key)
                    .and_then(|c| finite(c.value))
            })
    }

    /// Where a warm-started neighbour starts: the solution when the case
    /// converged, else the point it started from.
    pub fn start_for_neighbours(&self) -> Option<Vec<f64>> {
        let vars = &self.result.variables;
        if vars.is_empty() {
            return None;
        }
        let converged = self.result.status == ResultStatus::Converged;
        vars.iter()
            .map(|v| {
                let x = if converged { v.final_value } else { v.initial };
                x.is_finite().then_some(x)
            })
            .collect()
    }
}

/// Values of a longitude (`key` ending in `longitude_deg`) made contiguous
/// in case order: each is taken within ±180° of the first finite one, so a
/// spread across the antimeridian (impacts at 179.9° and −179.9°) stays one
/// spread (then 179.9° and 180.1°) and its mean, σ and percentiles mean
/// something; values may then pass ±180°. Other keys are left alone.
pub fn contiguous_longitudes(key: &str, values: &mut [f64]) {
    if !key.ends_with("longitude_deg") {
        return;
    }
    let Some(reference) = values.iter().copied().find(|x| x.is_finite()) else {
        return;
    };
    // Whole turns only: a value already within ±180° keeps its bits.
    for x in values.iter_mut().filter(|x| x.is_finite()) {
        *x -= 360.0 * ((*x - reference) / 360.0).round();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> CaseRecord {
        CaseRecord {
            batch: "b".into(),
            case: 3,
            total_cases: 9,
            inputs: Inputs(vec![("z.first".into(), 2.0), ("a.second".into(), 1.0)]),
            warm_start_from: Some(2),
            monte_carlo: None,
            result: SolveRecord {
                status: ResultStatus::Converged,
                message: "ok".into(),
                method: "sqp".into(),
                objective_name: Some("mass_kg (final)".into()),
                sense: Sense::Maximize,
                objective: Some(7.0),
                iterations: 4,
                simulations: 40,
                reported_point: Some(ReportedPoint {
                    kind: "iterate".into(),
                    iteration: 3,
                }),
                max_constraint_violation: 0.5,
                variables: vec![VariableRecord {
                    name: "phase.a.steering.pitch.c1".into(),
                    initial: 1.0,
                    final_value: 2.0,
                }],
                constraints: vec![ConstraintRecord {
                    name: "altitude_m = 5".into(),
                    kind: "eq".into(),
                    target: 5.0,
                    value: f64::NAN,
                    tolerance: 1.0,
                }],
                history: None,
                final_state: Some(
                    [("altitude_m".to_string(), serde_json::json!(5.0))]
                        .into_iter()
                        .collect(),
                ),
                run_error: None,
                notes: Vec::new(),
                phase_ends: Vec::new(),
                wall_time_s: 0.1,
            },
        }
    }

    #[test]
    fn a_line_reads_back_as_written_with_null_for_nan_and_inputs_in_column_order() {
        let l = line();
        let text = serde_json::to_string(&l).unwrap();
        assert!(
            text.starts_with(
                r#"{"batch":"b","case":3,"total_cases":9,"inputs":{"z.first":2.0,"a.second":1.0}"#
            ),
            "{text}"
        );
        assert!(text.contains(r#""value":null"#), "{text}");
        assert!(!text.contains("history"), "{text}");
        let back: CaseRecord = serde_json::from_str(&text).unwrap();
        assert!(back.result.constraints[0].value.is_nan());
        let mut l2 = l.clone();
        l2.result.constraints[0].value = 0.0;
        let mut b2 = back.clone();
        b2.result.constraints[0].value = 0.0;
        assert_eq!(b2, l2);
    }

    #[test]
    fn values_are_found_by_the_keys_a_plot_uses() {
        let l = line();
        assert_eq!(l.value("z.first"), Some(2.0));
        assert_eq!(l.value("inputs.a.second"), Some(1.0));
        assert_eq!(l.value("objective"), Some(7.0));
        assert_eq!(l.value("iterations"), Some(4.0));
        assert_eq!(l.value("final.altitude_m"), Some(5.0));
        assert_eq!(l.value("altitude_m"), Some(5.0));
        assert_eq!(l.value("phase.a.steering.pitch.c1"), Some(2.0));
        assert_eq!(l.value("altitude_m = 5"), None, "a NaN value is no value");
        assert_eq!(l.value("nothing"), None);
        assert_eq!(l.start_for_neighbours(), Some(vec![2.0]));
    }

    #[test]
    fn statuses_are_written_as_the_guide_names_them() {
        for s in ResultStatus::ALL {
            let text = serde_json::to_string(&s).unwrap();
            assert_eq!(text, format!("\"{}\"", s.name()));
        }
        let e: Result<ResultStatus, _> = serde_json::from_str("\"invalid_case\"");
        assert!(e.is_err());
    }
}
