//! The one iteration loop every method runs in. The driver owns the
//! iteration count and its limit, the evaluation count, the best point
//! found, the history and the observer, POST's stall counter and the final
//! [`Status`]; a method ([`Solver`]) is made from the start point and
//! supplies one iteration at a time.

use super::fd::{self, Sensitivities};
use super::nlp::{Eval, Scaled};
use super::{Iteration, Nlp, Reported, Settings, Solution, Status};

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
    /// The current point's evaluation and the step that led to it (logged
    /// when the iteration limit ends the solve before the next iteration
    /// would log it).
    fn current(&self) -> Option<(&Eval, f64)> {
        None
    }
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
    /// The iteration whose logged point is the best, if it was logged;
    /// else the iteration during which the best was flown as a trial.
    best_logged: Option<usize>,
    best_trial_in: usize,
    /// The evaluation last logged.
    last_logged: Option<Eval>,
    /// Trial points that could not be evaluated, and the last one's
    /// iteration and reason: a solve that ends without converging soon
    /// after says why its steps were refused, when it was that.
    failed_trials: usize,
    last_failure: Option<(usize, String)>,
}

/// A failed trial point this many iterations before a solve ends without
/// converging is named in its message.
const FAILURE_RECENT: usize = 5;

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
    // The point the last iteration moved to has not been logged yet.
    if let Some((e, step)) = solver.current()
        && st.last_logged.as_ref() != Some(e)
    {
        let e = e.clone();
        st.log(k, &e, f64::NAN, step);
    }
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
            reported: Reported::LastIterate(0),
        })?;
        let mut sc = Scaled::new(nlp, e0.f);
        let xh: Vec<f64> = x0.iter().zip(&sc.typ).map(|(x, t)| x / t).collect();
        let targeting = nlp.objective().is_none();
        if targeting {
            sc.origin = Some(xh.clone());
        }
        let e = Eval {
            // Targeting: the change from the start, 0 there.
            f: if targeting { 0.0 } else { e0.f / sc.fs },
            c: e0.c.iter().zip(&sc.cs).map(|(c, s)| c / s).collect(),
        };
        let st = State {
            sc,
            evaluations: 1,
            history: Vec::new(),
            best: (xh.clone(), e.clone()),
            observer,
            stall: 0,
            best_logged: None,
            best_trial_in: 0,
            last_logged: None,
            failed_trials: 0,
            last_failure: None,
        };
        Ok((st, (xh, e)))
    }

    /// User-facing objective of a scaled evaluation (targeting: the
    /// scaled change ½‖Δu‖²).
    pub fn objective(&self, e: &Eval) -> f64 {
        match self.sc.nlp.objective() {
            None => e.f,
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
            self.best_logged = None;
            self.best_trial_in = self.history.len().saturating_sub(1);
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
        let e = match self.sc.eval(xh) {
            Ok(e) => e,
            Err(err) => {
                self.failed_trials += 1;
                let k = self.history.last().map_or(0, |it| it.iteration);
                self.last_failure = Some((k, err.to_string()));
                return None;
            }
        };
        self.offer(xh, &e);
        Some(e)
    }

    /// Derivatives at `xh` with `fd_step` (or the ones given), counted; the
    /// gradient of the targeting objective is exact, x̂ − x̂₀. `Err` (the
    /// iteration logged) carries the reason.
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
        let mut sens = sens;
        if let Some(o) = &self.sc.origin {
            sens.grad = xh.iter().zip(o).map(|(a, b)| a - b).collect();
        }
        let g = sens.grad.clone();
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
        if *e == self.best.1 {
            self.best_logged = Some(iteration);
        }
        self.last_logged = Some(e.clone());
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
        let mut message = message.into();
        // Steps refused because their points could not be flown (a table
        // left, the ground hit) end a solve for a reason the user can act on.
        let last_k = self.history.last().map_or(0, |it| it.iteration);
        if status != Status::Converged
            && let Some((k, why)) = &self.last_failure
            && last_k.saturating_sub(*k) < FAILURE_RECENT
        {
            let n = self.failed_trials;
            let points = if n == 1 { "point" } else { "points" };
            message += &format!(
                "; {n} trial {points} could not be flown, the last in iteration {k}: {why}"
            );
        }
        let (xh, e) = &self.best;
        let last = self.history.last().map_or(0, |it| it.iteration);
        let reported = match self.best_logged {
            Some(k) if k == last => Reported::LastIterate(k),
            Some(k) => Reported::Iterate(k),
            None => Reported::Trial(self.best_trial_in),
        };
        Solution {
            reported,
            status,
            message,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::{ConInfo, ConKind, EvalError, ObjInfo, VarInfo};

    /// min x² s.t. x ≥ 1 (as 1 − x ≤ 0, tolerance 0.01).
    struct Parabola {
        vars: Vec<VarInfo>,
        cons: Vec<ConInfo>,
        obj: ObjInfo,
    }

    impl Parabola {
        fn new() -> Self {
            Parabola {
                vars: vec![VarInfo {
                    name: "x".into(),
                    initial: 3.0,
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    typical: 1.0,
                }],
                cons: vec![ConInfo {
                    name: "x >= 1".into(),
                    kind: ConKind::Ineq,
                    scale: 0.01,
                }],
                obj: ObjInfo {
                    name: "x²".into(),
                    maximize: false,
                    scale: Some(1.0),
                },
            }
        }
    }

    impl Nlp for Parabola {
        fn variables(&self) -> &[VarInfo] {
            &self.vars
        }
        fn constraints(&self) -> &[ConInfo] {
            &self.cons
        }
        fn objective(&self) -> Option<&ObjInfo> {
            Some(&self.obj)
        }
        fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
            if x[0] > 10.0 {
                return Err(EvalError(format!("x = {} lies beyond 10", x[0])));
            }
            Ok(Eval {
                f: x[0] * x[0],
                c: vec![1.0 - x[0]],
            })
        }
    }

    /// Walks a script of points: at each iteration it logs its point,
    /// flies the trials, then moves to the next point of the script.
    struct Script {
        at: (Vec<f64>, Eval),
        steps: Vec<(Vec<f64>, Vec<f64>)>,
    }

    impl Solver for Script {
        fn iterate(&mut self, st: &mut State, k: usize) -> Progress {
            st.log(k, &self.at.1.clone(), 0.0, 0.0);
            if k >= self.steps.len() {
                return Progress::stop(Status::Converged, "script done", k);
            }
            let (trials, next) = self.steps[k].clone();
            if !trials.is_empty() {
                st.trial(&trials);
            }
            let e = st.trial(&next).unwrap();
            self.at = (next, e);
            Progress::Continue
        }
        fn current(&self) -> Option<(&Eval, f64)> {
            Some((&self.at.1, 0.0))
        }
    }

    fn run(steps: Vec<(Vec<f64>, Vec<f64>)>, max_iterations: usize) -> Solution {
        let nlp = Parabola::new();
        let mut quiet = |_: &Iteration| {};
        let (st, start) = State::start(&nlp, &mut quiet).unwrap();
        let settings = Settings {
            max_iterations,
            ..Settings::default()
        };
        drive(st, |_, x, e| Script { at: (x, e), steps }, start, &settings)
    }

    #[test]
    fn the_reported_point_says_which_point_it_is() {
        // 3 → 1 (feasible, f = 1) → 0.5 (violated): iteration 1's point.
        let sol = run(vec![(vec![], vec![1.0]), (vec![], vec![0.5])], 10);
        assert_eq!(sol.reported, Reported::Iterate(1));
        assert_eq!(sol.x, vec![1.0]);
        // 3 → 2 → 1.5: the last.
        let sol = run(vec![(vec![], vec![2.0]), (vec![], vec![1.5])], 10);
        assert_eq!(sol.reported, Reported::LastIterate(2));
        // A trial of iteration 0 (x = 1.0) beats the points taken: a trial.
        let sol = run(vec![(vec![1.0], vec![2.0]), (vec![], vec![1.5])], 10);
        assert_eq!(sol.reported, Reported::Trial(0));
        assert_eq!(sol.x, vec![1.0]);
    }

    #[test]
    fn the_iteration_limit_logs_the_point_it_stopped_at() {
        let sol = run(vec![(vec![], vec![2.0]), (vec![], vec![1.5])], 2);
        assert_eq!(sol.status, Status::MaxIterations);
        // Iterations 0 and 1 logged by the method, 2 by the driver.
        assert_eq!(sol.history.len(), 3, "{:?}", sol.history);
        let last = &sol.history[2];
        assert_eq!((last.iteration, last.objective), (2, 2.25));
        assert!(last.optimality.is_nan());
        assert_eq!(sol.reported, Reported::LastIterate(2));
    }

    /// Iteration 0 flies one trial beyond the function's domain, then each
    /// iteration ends as `ends` says at iteration `at`.
    struct Refused {
        at: usize,
        ends: Status,
    }

    impl Solver for Refused {
        fn iterate(&mut self, st: &mut State, k: usize) -> Progress {
            st.log(
                k,
                &Eval {
                    f: 9.0,
                    c: vec![-2.0],
                },
                0.0,
                0.0,
            );
            if k == 0 {
                assert!(st.trial(&[11.0]).is_none());
                assert!(st.trial(&[12.0]).is_none());
            }
            if k == self.at {
                return Progress::stop(self.ends, "stopped", k);
            }
            Progress::Continue
        }
    }

    fn refused(at: usize, ends: Status) -> Solution {
        let nlp = Parabola::new();
        let mut quiet = |_: &Iteration| {};
        let (st, start) = State::start(&nlp, &mut quiet).unwrap();
        let settings = Settings::default();
        drive(st, |_, _, _| Refused { at, ends }, start, &settings)
    }

    #[test]
    fn a_solve_that_fails_soon_after_refused_trials_says_why_they_were() {
        let sol = refused(2, Status::LineSearchFailed);
        assert_eq!(
            sol.message,
            "stopped; 2 trial points could not be flown, the last in iteration 0: x = 12 lies beyond 10"
        );
        // Not when it converged, nor long after the failures.
        assert_eq!(refused(2, Status::Converged).message, "stopped");
        assert_eq!(refused(5, Status::LineSearchFailed).message, "stopped");
        assert!(refused(4, Status::Infeasible).message.contains("beyond 10"));
    }
}
