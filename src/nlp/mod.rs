//! The simulator as a nonlinear program ([`SimNlp`], an [`Nlp`]): the
//! independent variables are numeric fields of the problem file addressed
//! by problem paths ([`paths`]); the objective and the constraints are
//! state variables at phase ends, or their extremes over a phase or the
//! flight (`outputs`). Each evaluation puts x into the file (or patches a
//! problem built once), builds the problem and flies it, reusing the phases
//! it shares with a run kept from before (`cache`).
//!
//! Uses the problem schema and builder, the simulator, and from [`crate::optim`]
//! only what an NLP is (the [`Nlp`] trait, its descriptions, the settings).

mod cache;
mod compile;
mod outputs;
pub mod paths;
pub mod spec;

use std::path::Path;
use std::sync::{Arc, OnceLock};

use crate::optim::{ConInfo, Eval, EvalError, Nlp, ObjInfo, Settings, VarInfo};
use crate::problem::file::{DesignFile, ProblemFile};
use crate::problem::paths::Slot;
use crate::problem::{InputError, Problem, build};
use crate::sim::{RUN_STEP_LIMIT, Run, RunOptions, SimError, Simulator};
use cache::{Prebuilt, ReuseCache};
use outputs::{ConForm, ObjectiveOutput, Output};

pub use paths::{path_value, set_path};

/// A TOML problem file as read: its name (for messages), its text (to
/// locate errors) and the parsed struct.
#[derive(Clone, Debug)]
pub struct Source {
    /// The file name, as given.
    pub name: String,
    /// The file's text.
    pub text: String,
    /// The parsed file.
    pub file: ProblemFile,
}

impl Source {
    /// Reads and parses a TOML problem file (the JSON format has no
    /// `[optimize]` section, so it is refused with a message saying so).
    pub fn read(path: &Path) -> Result<Source, InputError> {
        let name = path.display().to_string();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            return Err(InputError::Missing {
                path: name,
                message: "optimization needs a TOML problem file with an [optimize] section (the JSON format has none)".into(),
            });
        }
        let text = std::fs::read_to_string(path).map_err(|e| InputError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        let (_, file) = build::parse_toml(&name, &text)?;
        Ok(Source { name, text, file })
    }
}

/// What a point flies to: the run (its error when it cannot be flown) and
/// each constraint's target and value read from it (None when they cannot
/// be read, as from a flight that ended early).
#[derive(Clone, Debug)]
pub struct Flown {
    /// The run.
    pub run: Result<Run, EvalError>,
    /// Each constraint's value, in the unit of its key.
    pub values: Option<Vec<f64>>,
    /// Each constraint's target or bound.
    pub targets: Vec<f64>,
}

/// The simulator as a nonlinear program.
#[derive(Clone, Debug)]
pub struct SimNlp {
    name: String,
    base: ProblemFile,
    /// Per variable: the fields it writes, each with its factor.
    slots: Vec<Vec<(Slot, f64)>>,
    vars: Vec<VarInfo>,
    objective: Option<(ObjectiveOutput, ObjInfo)>,
    cons: Vec<(Output, ConForm)>,
    con_info: Vec<ConInfo>,
    /// A path constraint reads the recorded trajectory.
    record: bool,
    /// The built problem and where each variable lands in it, when every
    /// variable can be put there directly (see [`Prebuilt`]).
    prebuilt: Option<Prebuilt>,
    /// Solver settings from the file.
    pub settings: Settings,
    /// The file's `method` when this build cannot run it (IPOPT without
    /// the feature), located: refused by what would solve with it, so the
    /// file still flies, evaluates and solves by another `--method`.
    pub method_unavailable: Option<InputError>,
    /// The runs last flown, to fly nearby points from.
    reuse: ReuseCache,
    /// Integration steps a point may fly: [`TRIAL_STEP_FACTOR`] times the
    /// start's (set when first needed).
    step_limit: OnceLock<usize>,
}

/// A point that needs this many times the start's integration steps is
/// refused (a failed point): a trial that wanders into a long coast would
/// otherwise cost the step limit's second, over and over in a line search.
const TRIAL_STEP_FACTOR: usize = 1000;
/// The least step limit of a point, however short the start's flight.
const TRIAL_STEP_FLOOR: usize = 10_000;

impl SimNlp {
    /// Reads a TOML problem file with an `[optimize]` section.
    pub fn from_path(path: &Path) -> Result<SimNlp, InputError> {
        SimNlp::from_source(&Source::read(path)?)
    }

    /// The NLP of a problem file read before.
    pub fn from_source(src: &Source) -> Result<SimNlp, InputError> {
        SimNlp::new(&src.name, &src.text, &src.file)
    }

    /// Starts the optimization from `x` (clamped to the bounds) instead of the
    /// file's values; scaling (typical sizes) stays as the file gives it.
    pub fn start_from(&mut self, x: &[f64]) {
        for (v, x) in self.vars.iter_mut().zip(x) {
            v.initial = x.clamp(v.lower, v.upper);
        }
        self.step_limit = OnceLock::new();
    }

    /// The integration steps a point may fly (see [`TRIAL_STEP_FACTOR`]);
    /// the whole run's limit when the start itself cannot be flown.
    fn step_limit(&self) -> usize {
        *self.step_limit.get_or_init(|| {
            let x0: Vec<f64> = self.vars.iter().map(|v| v.initial).collect();
            self.problem_for_run(&x0)
                .ok()
                .and_then(|p| Simulator::new(p).run(RunOptions::default()).ok())
                .map_or(RUN_STEP_LIMIT, |run| {
                    let steps: usize = run.phases.iter().map(|p| p.steps).sum();
                    TRIAL_STEP_FACTOR
                        .saturating_mul(steps)
                        .clamp(TRIAL_STEP_FLOOR, RUN_STEP_LIMIT)
                })
        })
    }

    /// A simulation error as an evaluation error; a point cut off by its
    /// step limit says where the limit comes from.
    fn failed(&self, e: SimError) -> EvalError {
        let limit = self.step_limit();
        match e {
            SimError::TooManySteps { .. } if limit < RUN_STEP_LIMIT => EvalError(format!(
                "{e} (a point may fly {TRIAL_STEP_FACTOR} times the start's steps)"
            )),
            e => EvalError(e.to_string()),
        }
    }

    /// The problem file with `x` put in.
    pub fn file_at(&self, x: &[f64]) -> ProblemFile {
        let mut f = self.base.clone();
        for (linked, v) in self.slots.iter().zip(x) {
            for (s, factor) in linked {
                s.set(&mut f, factor * v);
            }
        }
        f
    }

    /// The problem file with `x` put in as TOML text (comments are not
    /// kept), headed by a comment naming the file it came from and how the
    /// solve ended (`status`): what `solve --write-solved` writes, so that
    /// simulating it flies `x`.
    pub fn solved_toml(&self, x: &[f64], status: &str) -> Result<String, String> {
        let text = self.file_at(x).to_toml()?;
        Ok(format!(
            "# Written by post-opt solve from {} ({status}).\n{text}",
            self.name
        ))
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
        let limit = self.step_limit();
        self.problem_for_run(x)
            .map(|p| Simulator::new(p).with_step_limit(limit))
            .map_err(|e| EvalError(e.to_string()))
    }

    /// Flies the problem at `x`, recording the trajectory when asked or when
    /// a path constraint needs it (so reports of the run can evaluate them).
    pub fn run_at(&self, x: &[f64], record: bool) -> Result<Run, EvalError> {
        let sim = self.simulator_at(x)?;
        let fail = |e: SimError| self.failed(e);
        if record || self.record {
            return sim.run(RunOptions { record: true }).map_err(fail);
        }
        let base = self.reuse.best_for(&sim);
        let (run, kept) = sim
            .run_kept(base.as_ref().map(|b| (&b.0, &b.1)))
            .map_err(fail)?;
        self.reuse.set(x.to_vec(), Arc::new((sim, kept)));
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
        .map_err(|e| self.failed(e))
    }

    /// The objective (minimization form) and constraint values of a run.
    pub fn eval_run(&self, x: &[f64], run: &Run) -> Result<Eval, EvalError> {
        let (obj, vals) = self.outputs(x, run)?;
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
            .map(|((_, form), v)| form.c(v))
            .collect();
        Ok(Eval { f, c })
    }

    /// Named output values of the run of `x`: the objective (user sense)
    /// and each constraint's value, in the units of their keys.
    pub fn outputs(&self, x: &[f64], run: &Run) -> Result<(Option<f64>, Vec<f64>), EvalError> {
        self.outputs_by(run, |slot, path| self.path_value(x, slot, path))
    }

    /// The outputs of `run`, an objective on a problem path read by `path`.
    fn outputs_by(
        &self,
        run: &Run,
        path: impl Fn(&Slot, &str) -> Result<f64, EvalError>,
    ) -> Result<(Option<f64>, Vec<f64>), EvalError> {
        let obj = match &self.objective {
            None => None,
            Some((ObjectiveOutput::State(o), _)) => Some(o.value(run)?),
            Some((ObjectiveOutput::Path(slot, p), _)) => Some(path(slot, p)?),
        };
        let cons = self
            .cons
            .iter()
            .map(|(o, _)| o.value(run))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((obj, cons))
    }

    /// The start: each variable's initial value within its bounds.
    pub(crate) fn start_point(&self) -> Vec<f64> {
        self.vars
            .iter()
            .map(|v| v.initial.clamp(v.lower, v.upper))
            .collect()
    }

    /// Whether reading the outputs needs the recorded trajectory (a path
    /// constraint).
    pub fn records_trajectory(&self) -> bool {
        self.record
    }

    /// The value of a problem path at `x`: a variable's own, or the field's
    /// in the file at `x` (an expression evaluated).
    fn path_value(&self, x: &[f64], slot: &Slot, path: &str) -> Result<f64, EvalError> {
        for (linked, v) in self.slots.iter().zip(x) {
            if let Some((_, factor)) = linked.iter().find(|(s, _)| s == slot) {
                return Ok(factor * v);
            }
        }
        path_value_in(&self.file_at(x), slot, path)
    }

    /// [`SimNlp::outputs`] of a run flown from `file` (an open-loop sample:
    /// the file's own values, dispersed or not, for an objective on a path).
    pub fn outputs_in(
        &self,
        file: &ProblemFile,
        run: &Run,
    ) -> Result<(Option<f64>, Vec<f64>), EvalError> {
        self.outputs_by(run, |slot, path| path_value_in(file, slot, path))
    }

    /// Whether `path` names a field some variable sets (however it is spelled).
    pub fn sets(&self, path: &str) -> bool {
        Slot::address(&self.base, path)
            .is_ok_and(|s| self.slots.iter().any(|l| l.iter().any(|(o, _)| *o == s)))
    }

    /// Notes on the phases that end otherwise at `run` (the reported
    /// point's) than at the start: a phase with several end conditions
    /// that switched (a burn ending at burnout instead of at orbital
    /// speed) changes what an objective or a constraint read at its end
    /// means, and a solve can converge on that (a burnout mass is constant).
    /// Flies the start once (nothing when it cannot be flown).
    pub fn ending_changes(&self, run: &Run) -> Vec<String> {
        let Ok(start) = self.run_at(&self.start_point(), false) else {
            return Vec::new();
        };
        // A flight that fell back or ran out of time says so already.
        let condition = |r: &crate::sim::EndReason| match r {
            crate::sim::EndReason::Event { index, .. } => Some(*index),
            _ => None,
        };
        run.phases
            .iter()
            .filter_map(|p| {
                let s = start.phases.iter().find(|s| s.name == p.name)?;
                let (now, then) = (condition(&p.reason)?, condition(&s.reason)?);
                (now != then).then(|| {
                    format!(
                        "phase '{}' ends by {} at the reported point but by {} at the start: what is read at its end may mean something else now",
                        p.name, p.reason, s.reason
                    )
                })
            })
            .collect()
    }

    /// Target or bound of each constraint.
    pub fn constraint_targets(&self) -> Vec<f64> {
        self.cons.iter().map(|(_, f)| f.bound()).collect()
    }

    /// Flies `x` again (recording the trajectory when asked) and reads the
    /// constraints from the run: what a report of the point shows.
    pub fn fly(&self, x: &[f64], record: bool) -> Flown {
        let run = self.run_at(x, record);
        let values = run
            .as_ref()
            .ok()
            .and_then(|r| self.outputs(x, r).ok())
            .map(|o| o.1);
        Flown {
            run,
            values,
            targets: self.constraint_targets(),
        }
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
        self.eval_run(x, &self.run_at(x, self.record)?)
    }
    fn eval_near(&self, _base: &[f64], x: &[f64]) -> Result<Eval, EvalError> {
        self.eval_run(x, &self.run_near(x)?)
    }
}

/// The value of a problem path in `file` (an expression evaluated).
fn path_value_in(file: &ProblemFile, slot: &Slot, path: &str) -> Result<f64, EvalError> {
    if file.expressions.iter().any(|e| e.slot == *slot)
        || matches!(slot, Slot::Design(n) if !matches!(file.design.get(n), Some(DesignFile::Value(_))))
    {
        let (_, values) = crate::problem::design::evaluate(file)
            .map_err(|(_, m)| EvalError(format!("{path}: {m}")))?;
        let key = match slot {
            Slot::Design(n) => format!("design.{n}"),
            _ => file
                .expressions
                .iter()
                .find(|e| e.slot == *slot)
                .map_or_else(|| path.to_string(), |e| e.path.clone()),
        };
        if let Some(d) = values.iter().find(|d| d.path == key) {
            return Ok(d.value);
        }
    }
    slot.get(file)
        .ok_or_else(|| EvalError(format!("'{path}' has no value")))
}
