//! Kraft's SLSQP through the pure-Rust `slsqp` crate (NLopt's version,
//! transpiled): a sequential least-squares QP method with a BFGS Hessian,
//! an ℓ1 merit line search and the bounds in the subproblem.
//!
//! The crate takes inequalities `g ≤ 0` only: an equality is its band
//! (see [`super::EQUALITY_BAND`]). Objective and constraints are asked for
//! one by one at each point; the evaluator simulates a point once. SLSQP
//! asks for the gradient at the first point of each line search, before
//! it knows whether it takes the full step: a point with a gradient is an
//! iterate when the next request also wants a gradient (the next QP's
//! first step) or is the same point again (the line search ended there),
//! and a point the line search left is none. Each iterate is logged and
//! tested as the built-in methods are. The crate has no stop request: the
//! adapter ends a solve from a callback by unwinding with a private token
//! that this module catches (the crate's callbacks are plain Rust; the
//! unwind does not run the panic hook). A point that cannot be simulated
//! reads as f = +∞, which SLSQP's line search halves its step from; the
//! same from finite differences at a trial point, while failed differences
//! at an iterate stop the solve (`simulation_failed`), as in SQP.

use std::cell::RefCell;

use super::super::driver::State;
use super::super::nlp::Eval;
use super::super::{Settings, Solution, Status};
use super::{Ending, Evaluator, Row, inequality_rows, stop, stoppable};

/// The adapter's state between callbacks.
struct Adapter<'s, 'a> {
    ev: Evaluator<'s, 'a>,
    /// A point with derivatives not yet known to be an iterate.
    pending: Option<Vec<f64>>,
    /// The last point evaluated without a gradient.
    last_value_only: Option<Vec<f64>>,
    /// Why the adapter ended the solve.
    stop: Option<(Status, String)>,
}

impl Adapter<'_, '_> {
    /// Ends the solve with `status`.
    fn end(&mut self, status: Status, message: String) -> ! {
        self.stop = Some((status, message));
        stop()
    }

    /// Logs `x` as an iterate (its derivatives are at hand) and ends the
    /// solve if it converged or reached the iteration limit.
    fn iterate_at(&mut self, x: &[f64]) {
        let Some((e, sens)) = self.ev.derivatives(x) else {
            return;
        };
        if let Some((status, message)) = self.ev.iterate(x, &e, Some(&sens)) {
            self.end(status, message);
        }
    }

    /// The objective at `x`, with its gradient into `grad` when asked.
    fn objective(&mut self, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let Some(grad) = grad else {
            self.last_value_only = Some(x.to_vec());
            return match self.ev.eval(x) {
                Some(e) => self.ev.objective(x, &e),
                None => f64::INFINITY,
            };
        };
        // A gradient after one taken at `pending`, with no line search
        // between: `pending` was the step taken. The line search ended at
        // a point it evaluated, or this is the start: an iterate.
        // Otherwise this is the first point of a line search.
        let line_searched = self.last_value_only.is_some();
        let accepted = (self.ev.iterations == 0 && self.pending.is_none())
            || self.last_value_only.as_deref() == Some(x)
            || self.pending.as_deref() == Some(x);
        if let Some(p) = self.pending.take()
            && p != x
            && !line_searched
        {
            self.iterate_at(&p);
        }
        self.last_value_only = None;
        match self.ev.derivatives(x) {
            Some((e, sens)) => {
                grad.copy_from_slice(&self.ev.objective_gradient(x, &sens));
                let f = self.ev.objective(x, &e);
                if accepted {
                    self.iterate_at(x);
                } else if self.ev.optimality(x, &e, &sens) <= self.ev.settings.optimality_tolerance
                    && self.ev.st.sc.violation(&e.c) <= 1.0
                {
                    // Converged already, wherever the line search goes.
                    self.iterate_at(x);
                } else {
                    self.pending = Some(x.to_vec());
                }
                f
            }
            None if accepted => {
                let message = self.ev.fd_error.clone().unwrap_or_default();
                if let Some(e) = self.ev.eval(x) {
                    let k = self.ev.iterations;
                    self.ev.st.log(k, &e, f64::NAN, 0.0);
                }
                self.end(Status::SimulationFailed, message)
            }
            None => {
                grad.fill(0.0);
                f64::INFINITY
            }
        }
    }

    /// Constraint row `row` at `x` (`g ≤ 0`), with its gradient when asked.
    fn constraint(&mut self, row: Row, x: &[f64], grad: Option<&mut [f64]>) -> f64 {
        let value = |e: &Eval| row.sign * e.c[row.index] - row.shift;
        match grad {
            None => self.ev.eval(x).map_or(f64::INFINITY, |e| value(&e)),
            Some(grad) => match self.ev.derivatives(x) {
                Some((e, sens)) => {
                    for (g, d) in grad.iter_mut().zip(&sens.jac[row.index]) {
                        *g = row.sign * d;
                    }
                    value(&e)
                }
                None => {
                    grad.fill(0.0);
                    f64::INFINITY
                }
            },
        }
    }
}

/// SLSQP from the driver's evaluated start.
pub(crate) fn solve(mut st: State, start: (Vec<f64>, Eval), settings: &Settings) -> Solution {
    let x0 = start.0.clone();
    let bounds: Vec<(f64, f64)> = st
        .sc
        .lower
        .iter()
        .copied()
        .zip(st.sc.upper.iter().copied())
        .collect();
    let rows = inequality_rows(&st.sc.eq);
    // Objective calls: one with the gradient per iteration, another at
    // the end of a line search that did not take the full step, and the
    // line search's own; the iteration limit is ours and comes first.
    let maxeval = 20 * settings.max_iterations + 20;
    let (outcome, stopped, iterations) = {
        let adapter = RefCell::new(Adapter {
            ev: Evaluator::new(&mut st, settings, start),
            pending: None,
            last_value_only: None,
            stop: None,
        });
        let objective =
            |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| adapter.borrow_mut().objective(x, g);
        let constraints: Vec<_> = rows
            .iter()
            .map(|&row| {
                let adapter = &adapter;
                move |x: &[f64], g: Option<&mut [f64]>, _: &mut ()| {
                    adapter.borrow_mut().constraint(row, x, g)
                }
            })
            .collect();
        let outcome =
            stoppable(|| slsqp::minimize(objective, &x0, &bounds, &constraints, (), maxeval, None));
        drop(constraints);
        let mut adapter = adapter.into_inner();
        // A last point with derivatives that no line search left.
        let pending = adapter
            .pending
            .take()
            .filter(|_| adapter.last_value_only.is_none());
        if outcome.is_some()
            && let Some(p) = &pending
            && let Some((e, sens)) = adapter.ev.derivatives(p)
            && let Some(stop) = adapter.ev.iterate(p, &e, Some(&sens))
        {
            adapter.stop = Some(stop);
        }
        let judged = outcome.map(|o| ending(&adapter.ev, o, maxeval));
        (judged, adapter.stop, adapter.ev.iterations_taken())
    };
    let (status, message) = stopped.or(outcome).unwrap_or((
        Status::LineSearchFailed,
        "SLSQP stopped without a reason".into(),
    ));
    st.finish(status, message, iterations)
}

type Outcome = Result<(slsqp::SuccessStatus, Vec<f64>, f64), (slsqp::FailStatus, Vec<f64>, f64)>;

/// SLSQP's own ending as a status, in words.
fn ending(ev: &Evaluator, outcome: Outcome, maxeval: usize) -> (Status, String) {
    use slsqp::{FailStatus as F, SuccessStatus as S};
    let (ending, what) = match outcome {
        Ok((S::MaxEvalReached, ..)) => (
            Ending::Limit,
            format!("its limit of {maxeval} function calls was reached"),
        ),
        Ok((s, ..)) => (Ending::Converged, format!("converged ({s:?})")),
        Err((F::RoundoffLimited, ..)) => (
            Ending::Stuck(Status::LineSearchFailed),
            "no further progress (roundoff limited: the line search or the QP subproblem failed)"
                .to_string(),
        ),
        Err((F::Failure, ..)) => (
            Ending::Stuck(Status::LineSearchFailed),
            "failed (incompatible linearized constraints, or the QP subproblem's iteration limit)"
                .to_string(),
        ),
        Err((f, ..)) => (
            Ending::Stuck(Status::LineSearchFailed),
            format!("ended with {f:?}"),
        ),
    };
    ev.judge("SLSQP", ending, &what)
}
