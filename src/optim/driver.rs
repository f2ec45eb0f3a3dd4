//! The one iteration loop every method runs in. The driver owns the
//! iteration count and its limit, the evaluation count, the best point
//! found, the history and the observer, POST's stall counter and the final
//! [`Status`]; a method ([`Solver`]) is made from the start point and
//! supplies one iteration at a time.

use super::fd::{self, Sensitivities};
use super::nlp::{Eval, Scaled};
use super::{Iteration, Nlp, Settings, Solution, Status};

/// What an iteration ended with.
pub(crate) enum Progress {
    /// Go on with the next iteration.
    Continue,
    /// The solve ends: status, message, and the iterations to report.
    Stop(Status, String, usize),
}

impl Progress {
    pub fn stop(status: Status, message: impl Into<String>, iterations: usize) -> Progress {
        Progress::Stop(status, message.into(), iterations)
    }
}

/// A method: made from the evaluated start, then iterated.
pub(crate) trait Solver {
    /// Iteration `k` from the method's current point.
    fn iterate(&mut self, st: &mut State, k: usize) -> Progress;
}

/// Iterations in a row without a change of the objective beyond its
/// tolerance after which POST's rule may call a feasible point converged.
pub(crate) const STALL_ITERATIONS: usize = 3;

/// What the driver keeps for every method.
pub(crate) struct State<'a> {
    /// The scaled view of the problem.
    pub sc: Scaled<'a>,
    /// Simulations so far.
    pub evaluations: usize,
    history: Vec<Iteration>,
    best: (Vec<f64>, Eval),
    observer: &'a mut dyn FnMut(&Iteration),
    /// Iterations in a row the method judged the objective unchanged.
    stall: usize,
}

/// Runs `solver` from the driver's start until it stops or the iteration
/// limit is reached.
pub(crate) fn drive<S: Solver>(
    mut st: State,
    make: impl FnOnce(&mut State, Vec<f64>, Eval) -> S,
    start: (Vec<f64>, Eval),
    settings: &Settings,
) -> Solution {
    let mut solver = make(&mut st, start.0, start.1);
    for k in 0..settings.max_iterations {
        if let Progress::Stop(status, message, iterations) = solver.iterate(&mut st, k) {
            return st.finish(status, message, iterations);
        }
    }
    let k = settings.max_iterations;
    st.finish(Status::MaxIterations, "iteration limit reached", k)
}

impl<'a> State<'a> {
    /// Evaluates the start (the initial values clamped to the bounds):
    /// the driver's state and the scaled start, or, when the start cannot
    /// be evaluated, the failed solution.
    #[allow(clippy::result_large_err)] // the failed solution is the result
    pub fn start(
        nlp: &'a dyn Nlp,
        observer: &'a mut dyn FnMut(&Iteration),
    ) -> Result<(Self, (Vec<f64>, Eval)), Solution> {
        let x0: Vec<f64> = nlp
            .variables()
            .iter()
            .map(|v| v.initial.clamp(v.lower, v.upper))
            .collect();
        let e0 = nlp.eval(&x0).map_err(|e| Solution {
            status: Status::SimulationFailed,
            message: format!("the starting point cannot be evaluated: {e}"),
            x: x0.clone(),
            objective: f64::NAN,
            c: vec![f64::NAN; nlp.constraints().len()],
            max_violation: f64::INFINITY,
            iterations: 0,
            evaluations: 1,
            history: Vec::new(),
        })?;
        let sc = Scaled::new(nlp, e0.f);
        let xh: Vec<f64> = x0.iter().zip(&sc.typ).map(|(x, t)| x / t).collect();
        let e = Eval {
            f: e0.f / sc.fs,
            c: e0.c.iter().zip(&sc.cs).map(|(c, s)| c / s).collect(),
        };
        let st = State {
            sc,
            evaluations: 1,
            history: Vec::new(),
            best: (xh.clone(), e.clone()),
            observer,
            stall: 0,
        };
        Ok((st, (xh, e)))
    }

    /// User-facing objective of a scaled evaluation.
    pub fn objective(&self, e: &Eval) -> f64 {
        match self.sc.nlp.objective() {
            None => 0.0,
            Some(o) => {
                let f = e.f * self.sc.fs;
                if o.maximize { -f } else { f }
            }
        }
    }

    /// Whether the problem has no objective (targeting).
    pub fn targeting(&self) -> bool {
        self.sc.nlp.objective().is_none()
    }

    /// Keeps the best point: least violation above tolerance, then lowest f.
    pub fn offer(&mut self, xh: &[f64], e: &Eval) {
        let v = self.sc.violation(&e.c).max(1.0);
        let vb = self.sc.violation(&self.best.1.c).max(1.0);
        if v < vb || (v == vb && e.f < self.best.1.f) {
            self.best = (xh.to_vec(), e.clone());
        }
    }

    /// Largest scaled violation at the best point so far (≤ 1 = feasible).
    pub fn best_violation(&self) -> f64 {
        self.sc.violation(&self.best.1.c)
    }

    /// A trial point, counted and offered as the best: its evaluation, or
    /// None when it cannot be evaluated (a rejected step).
    pub fn trial(&mut self, xh: &[f64]) -> Option<Eval> {
        self.evaluations += 1;
        let e = self.sc.eval(xh).ok()?;
        self.offer(xh, &e);
        Some(e)
    }

    /// Derivatives at `xh` with `fd_step` (or the ones given), counted; the
    /// gradient is zero when targeting. `Err` (the iteration logged)
    /// carries the reason.
    pub fn derivatives(
        &mut self,
        k: usize,
        xh: &[f64],
        e: &Eval,
        settings: &Settings,
        last_step: f64,
        given: Option<Sensitivities>,
    ) -> Result<(Sensitivities, Vec<f64>), String> {
        let sens = match given.map_or_else(
            || fd::sensitivities(&self.sc, xh, e, settings.fd, settings.step()),
            Ok,
        ) {
            Ok(s) => s,
            Err(err) => {
                self.log(k, e, f64::NAN, last_step);
                return Err(format!("finite differences failed: {err}"));
            }
        };
        self.evaluations += sens.evaluations;
        let g = if self.targeting() {
            vec![0.0; xh.len()]
        } else {
            sens.grad.clone()
        };
        Ok((sens, g))
    }

    /// Records iteration `iteration` at `e` and tells the observer.
    pub fn log(&mut self, iteration: usize, e: &Eval, optimality: f64, step: f64) {
        let it = Iteration {
            iteration,
            objective: self.objective(e),
            max_violation: self.sc.violation(&e.c),
            optimality,
            step,
            evaluations: self.evaluations,
        };
        (self.observer)(&it);
        self.history.push(it);
    }

    /// Counts an iteration whose objective change the method judged
    /// negligible.
    pub fn stalled_once_more(&mut self) {
        self.stall += 1;
    }

    /// Starts the stall count over (the objective moved).
    pub fn moving(&mut self) {
        self.stall = 0;
    }

    /// Whether the objective has not moved for [`STALL_ITERATIONS`].
    pub fn stalled(&self) -> bool {
        self.stall >= STALL_ITERATIONS
    }

    /// The solution: the best point found, and how the solve ended.
    pub fn finish(self, status: Status, message: impl Into<String>, iterations: usize) -> Solution {
        let (xh, e) = &self.best;
        Solution {
            status,
            message: message.into(),
            x: self.sc.unscale(xh),
            objective: self.objective(e),
            c: e.c.iter().zip(&self.sc.cs).map(|(c, s)| c * s).collect(),
            max_violation: self.sc.violation(&e.c),
            iterations,
            evaluations: self.evaluations,
            history: self.history,
        }
    }
}
