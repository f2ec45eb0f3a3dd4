//! Established solvers as backends: Kraft's SLSQP (`slsqp`), Powell's
//! derivative-free COBYLA (`cobyla`) and, in a build with the cargo
//! feature `ipopt`, the interior-point solver IPOPT (`ipopt`). Each sees
//! the scaled problem the built-in methods see (x̂ = x/typical, ĉ = c/tol,
//! f̂ = f/f_scale, the bounds in x̂), minimizes f̂, or ½‖x̂ − x̂₀‖² when
//! targeting, and gets its derivatives from our finite differences
//! ([`super::fd`]: in parallel, with phase reuse, the same steps).
//!
//! [`Evaluator`] stands between a solver's callbacks and the driver's
//! [`State`]: every point is evaluated through it, so it is counted and
//! offered as the best point, and a point asked for again (a solver asks
//! for f and each c, or the value and then the gradient, separately) is
//! not simulated again. It logs the iterations, one history line per outer
//! iteration of the solver, and applies the built-in methods' tests there:
//! a feasible point whose scaled KKT measure is within the tolerance, or
//! within ten tolerances with the objective stationary for three
//! iterations (POST's rule), is converged, and the iteration limit is
//! `max_iterations`. The solver's own ending is mapped to a [`Status`] when
//! it stops first. A point that cannot be simulated is never a panic: each
//! adapter tells its solver in the way that solver backs off from it.

pub(crate) mod cobyla;
#[cfg(feature = "ipopt")]
mod ipopt;
pub(crate) mod slsqp;

use super::driver::State;
use super::fd::{self, Sensitivities};
use super::kkt;
use super::nlp::Eval;
use super::{Settings, Solution, Status};

/// IPOPT, with the cargo feature `ipopt`.
#[cfg(feature = "ipopt")]
pub(crate) fn ipopt(st: State, start: (Vec<f64>, Eval), settings: &Settings) -> Solution {
    ipopt::solve(st, start, settings)
}

/// Without the cargo feature `ipopt`, settings naming it are refused
/// before a solve ([`super::Method::unavailable`]); this is not reached.
#[cfg(not(feature = "ipopt"))]
pub(crate) fn ipopt(st: State, _start: (Vec<f64>, Eval), settings: &Settings) -> Solution {
    let why = settings.method.unavailable().unwrap_or_default();
    st.finish(Status::SimulationFailed, why, 0)
}

/// An equality ĉ = 0 is given to a solver that takes only inequalities
/// (SLSQP and COBYLA as their crates offer them) as the band
/// −δ ≤ ĉ ≤ δ, δ this fraction of its tolerance: met when the solver
/// meets it, and wide enough that its two sides are never both active in
/// a linearization (NLopt's COBYLA makes the same pair, without a band).
pub(crate) const EQUALITY_BAND: f64 = 0.1;

/// A constraint row as a solver that takes only `g ≤ 0` sees it:
/// `sign·ĉ_i − shift`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Row {
    pub index: usize,
    pub sign: f64,
    pub shift: f64,
}

/// The rows for the constraints: an inequality as it is, an equality as
/// its band (two rows).
pub(crate) fn inequality_rows(eq: &[bool]) -> Vec<Row> {
    let mut rows = Vec::new();
    for (index, &is_eq) in eq.iter().enumerate() {
        if is_eq {
            rows.push(Row {
                index,
                sign: 1.0,
                shift: EQUALITY_BAND,
            });
            rows.push(Row {
                index,
                sign: -1.0,
                shift: EQUALITY_BAND,
            });
        } else {
            rows.push(Row {
                index,
                sign: 1.0,
                shift: 0.0,
            });
        }
    }
    rows
}

/// The token a callback unwinds with to end a solve: the SLSQP and
/// COBYLA crates have no stop request, and their callbacks are plain Rust
/// (no foreign frames to unwind through).
struct Stop;

/// Ends the solve from inside a callback run by [`stoppable`] (without
/// the panic hook: `resume_unwind` does not run it).
pub(crate) fn stop() -> ! {
    std::panic::resume_unwind(Box::new(Stop))
}

/// Runs a solver: its result, or None when a callback ended it with
/// [`stop`]. Any other panic goes on unwinding.
pub(crate) fn stoppable<T>(solver: impl FnOnce() -> T) -> Option<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(solver)) {
        Ok(result) => Some(result),
        Err(payload) if payload.is::<Stop>() => None,
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

/// How many recently asked points are kept.
const RECENT: usize = 4;

/// A point asked for: its evaluation (None when it cannot be simulated)
/// and, once taken, its derivatives.
struct Point {
    x: Vec<f64>,
    e: Option<Eval>,
    sens: Option<Sensitivities>,
}

/// What the last logged iteration found.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Logged {
    pub violation: f64,
    pub optimality: f64,
}

impl Logged {
    /// Feasible and within ten optimality tolerances (the built-in
    /// methods' "acceptable").
    pub fn acceptable(&self, settings: &Settings) -> bool {
        self.violation <= 1.0 && self.optimality <= 10.0 * settings.optimality_tolerance
    }
}

/// Between a solver's callbacks and the driver's state (see the module).
pub(crate) struct Evaluator<'s, 'a> {
    pub st: &'s mut State<'a>,
    pub settings: &'s Settings,
    /// The scaled start (the reference of the targeting objective).
    pub x0: Vec<f64>,
    targeting: bool,
    recent: Vec<Point>,
    /// Iterations logged so far.
    pub iterations: usize,
    /// The iteration whose point the built-in tests called converged.
    converged_at: Option<usize>,
    /// The last logged iterate and what was found there.
    last: Option<(Vec<f64>, Logged)>,
    f_prev: f64,
    /// Why the derivatives could not be taken, the last time they could not.
    pub fd_error: Option<String>,
}

impl<'s, 'a> Evaluator<'s, 'a> {
    /// The evaluator from the driver's evaluated start.
    pub fn new(st: &'s mut State<'a>, settings: &'s Settings, start: (Vec<f64>, Eval)) -> Self {
        let targeting = st.targeting();
        let (x0, e0) = start;
        Evaluator {
            st,
            settings,
            recent: vec![Point {
                x: x0.clone(),
                e: Some(e0),
                sens: None,
            }],
            x0,
            targeting,
            iterations: 0,
            converged_at: None,
            last: None,
            f_prev: f64::NAN,
            fd_error: None,
        }
    }

    fn find(&self, x: &[f64]) -> Option<usize> {
        self.recent.iter().position(|p| p.x == x)
    }

    /// Whether `x` was asked for lately (whether or not it could be simulated).
    pub fn known(&self, x: &[f64]) -> bool {
        self.find(x).is_some()
    }

    /// The evaluation at `x` (simulated, counted and offered as the best
    /// unless asked lately), or None when it cannot be simulated.
    pub fn eval(&mut self, x: &[f64]) -> Option<Eval> {
        if let Some(i) = self.find(x) {
            return self.recent[i].e.clone();
        }
        // (Targeting, f̂ is the change from the start: the best point is
        // the feasible one of least change.)
        let e = self.st.trial(x);
        if self.recent.len() == RECENT {
            self.recent.remove(0);
        }
        self.recent.push(Point {
            x: x.to_vec(),
            e: e.clone(),
            sens: None,
        });
        e
    }

    /// The objective the solver minimizes: f̂ (½‖x̂ − x̂₀‖² when targeting,
    /// as the scaled view evaluates it).
    pub fn objective(&self, _x: &[f64], e: &Eval) -> f64 {
        e.f
    }

    /// The gradient of [`Evaluator::objective`] (exact when targeting).
    pub fn objective_gradient(&self, x: &[f64], sens: &Sensitivities) -> Vec<f64> {
        if self.targeting {
            x.iter().zip(&self.x0).map(|(a, b)| a - b).collect()
        } else {
            sens.grad.clone()
        }
    }

    /// The evaluation and finite-difference derivatives at `x` (taken
    /// once per point, counted), or None when either cannot be had (the
    /// reason of a failed difference in `fd_error`).
    pub fn derivatives(&mut self, x: &[f64]) -> Option<(Eval, Sensitivities)> {
        let e = self.eval(x)?;
        let i = self.find(x)?;
        if let Some(s) = &self.recent[i].sens {
            return Some((e, s.clone()));
        }
        let settings = self.settings;
        match fd::sensitivities(&self.st.sc, x, &e, settings.fd, settings.step()) {
            Ok(s) => {
                self.st.evaluations += s.evaluations;
                self.recent[i].sens = Some(s.clone());
                Some((e, s))
            }
            Err(err) => {
                self.fd_error = Some(format!("finite differences failed: {err}"));
                None
            }
        }
    }

    /// The scaled KKT measure at `x` (see [`kkt::optimality`]).
    pub fn optimality(&self, x: &[f64], e: &Eval, sens: &Sensitivities) -> f64 {
        let g = self.objective_gradient(x, sens);
        kkt::optimality(&self.st.sc, x, &g, &sens.jac, &e.c)
    }

    /// Logs iterate `x` (NaN optimality when its derivatives are not at
    /// hand) and says whether the solve ends there: converged by the
    /// built-in methods' tests, or at the iteration limit.
    pub fn iterate(
        &mut self,
        x: &[f64],
        e: &Eval,
        sens: Option<&Sensitivities>,
    ) -> Option<(Status, String)> {
        let optimality = sens.map_or(f64::NAN, |s| self.optimality(x, e, s));
        let step = self.last.as_ref().map_or(0.0, |(xl, _)| {
            x.iter()
                .zip(xl)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        });
        let k = self.iterations;
        self.st.log(k, e, optimality, step);
        self.iterations += 1;
        let violation = self.st.sc.violation(&e.c);
        let logged = Logged {
            violation,
            optimality,
        };
        self.last = Some((x.to_vec(), logged));
        let f = self.objective(x, e);
        if (f - self.f_prev).abs() < 1e-7 * f.abs().max(1.0) {
            self.st.stalled_once_more();
        } else {
            self.st.moving();
        }
        self.f_prev = f;
        if violation <= 1.0 && optimality <= self.settings.optimality_tolerance {
            self.converged_at = Some(k);
            return Some((Status::Converged, "KKT conditions met".into()));
        }
        if logged.acceptable(self.settings) && self.st.stalled() {
            self.converged_at = Some(k);
            return Some((
                Status::Converged,
                "constraints met, optimality within ten tolerances and the objective stationary for three iterations (POST's rule)".into(),
            ));
        }
        if self.iterations >= self.settings.max_iterations {
            return Some((Status::MaxIterations, "iteration limit reached".into()));
        }
        None
    }

    /// Iterations taken, as the built-in methods count them: the steps to
    /// the iterate the tests called converged, otherwise every iteration
    /// logged.
    pub fn iterations_taken(&self) -> usize {
        self.converged_at.unwrap_or(self.iterations)
    }

    /// What the last logged iteration found.
    pub fn last_logged(&self) -> Option<Logged> {
        self.last.as_ref().map(|(_, l)| *l)
    }

    /// A solver's own ending in words, judged by where it stopped: a
    /// convergence the solver claims at a point that violates the
    /// constraints is `infeasible`; a failure to go on from a point whose
    /// last iteration was acceptable (feasible, within ten optimality
    /// tolerances) is converged as the built-in SQP would call it, and
    /// otherwise `infeasible` or `failed` by the best point's violation.
    pub fn judge(&self, solver: &str, ending: Ending, what: &str) -> (Status, String) {
        let infeasible = self.st.best_violation() > 1.0;
        match ending {
            Ending::Converged if infeasible => (
                Status::Infeasible,
                format!("{solver}: {what}, but the constraints are not met"),
            ),
            Ending::Converged => (Status::Converged, format!("{solver}: {what}")),
            Ending::Limit => (Status::MaxIterations, format!("{solver}: {what}")),
            Ending::Stuck(_) if infeasible => (
                Status::Infeasible,
                format!("{solver}: {what}, with the constraints not met"),
            ),
            Ending::Stuck(_)
                if self
                    .last_logged()
                    .is_some_and(|l| l.acceptable(self.settings)) =>
            {
                (
                    Status::Converged,
                    format!(
                        "{solver}: {what}; constraints met and optimality within ten tolerances"
                    ),
                )
            }
            Ending::Stuck(status) => (status, format!("{solver}: {what}")),
        }
    }
}

/// A solver's own ending, before [`Evaluator::judge`].
#[derive(Clone, Copy, Debug)]
pub(crate) enum Ending {
    /// The solver's convergence test.
    Converged,
    /// The solver's iteration or evaluation limit.
    Limit,
    /// The solver could not go on; the status if the point does not say
    /// otherwise.
    Stuck(Status),
}
