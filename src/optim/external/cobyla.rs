//! Powell's COBYLA through the pure-Rust `cobyla` crate (NLopt's version,
//! transpiled): derivative-free, from linear interpolation of the
//! objective and constraints on a simplex whose size ρ shrinks from
//! `max_step` to the finite-difference step (scaled variables).
//!
//! Each COBYLA iteration evaluates one point, so one evaluation is one
//! iteration here: every point is logged (without an optimality measure:
//! there are no derivatives) and `max_iterations` caps the simulations.
//! The crate takes inequalities only (`g ≥ 0` in its sign): an equality
//! is its band (see [`super::EQUALITY_BAND`]), as NLopt's COBYLA itself
//! turns an equality into two inequalities. A point that cannot be
//! simulated reads as worse than every point seen so far (the objective
//! and each constraint row beyond the largest value met, by the spread of
//! the values met), which COBYLA's merit function steps away from without
//! an infinity entering its linear models.

use std::cell::RefCell;

use super::super::driver::State;
use super::super::nlp::Eval;
use super::super::{Settings, Solution, Status};
use super::{Ending, Evaluator, Row, inequality_rows, stop, stoppable};

/// Smallest and largest of the values met.
#[derive(Clone, Copy)]
struct Range(f64, f64);

impl Range {
    const EMPTY: Range = Range(f64::INFINITY, f64::NEG_INFINITY);

    fn add(&mut self, v: f64) {
        self.0 = self.0.min(v);
        self.1 = self.1.max(v);
    }

    /// A value worse (larger) than any met.
    fn worse(&self) -> f64 {
        if self.1.is_finite() {
            self.1 + (self.1 - self.0) + 1.0
        } else {
            1.0
        }
    }
}

/// The adapter's state between callbacks.
struct Adapter<'s, 'a> {
    ev: Evaluator<'s, 'a>,
    rows: Vec<Row>,
    /// The objective and the rows (`g ≤ 0` sign) over the points met.
    f_range: Range,
    row_ranges: Vec<Range>,
    /// The last point evaluated and its row values (`g ≤ 0` sign).
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// Why the adapter ended the solve.
    stop: Option<(Status, String)>,
}

impl Adapter<'_, '_> {
    /// The objective at `x`: the evaluation, one iteration (a point asked
    /// for again is not another).
    fn objective(&mut self, x: &[f64]) -> f64 {
        let again = self.ev.iterations > 0 && self.ev.known(x);
        match self.ev.eval(x) {
            Some(e) => {
                let f = self.ev.objective(x, &e);
                let g: Vec<f64> = self
                    .rows
                    .iter()
                    .map(|r| r.sign * e.c[r.index] - r.shift)
                    .collect();
                self.f_range.add(f);
                for (range, v) in self.row_ranges.iter_mut().zip(&g) {
                    range.add(*v);
                }
                self.last = Some((x.to_vec(), g));
                if again {
                    return f;
                }
                if let Some(ending) = self.ev.iterate(x, &e, None) {
                    self.stop = Some(ending);
                    stop();
                }
                f
            }
            None => {
                let g = self.row_ranges.iter().map(Range::worse).collect();
                self.last = Some((x.to_vec(), g));
                self.f_range.worse()
            }
        }
    }

    /// Constraint row `r` at `x` in COBYLA's sign (`≥ 0` when met).
    fn constraint(&mut self, r: usize, x: &[f64]) -> f64 {
        if self.last.as_ref().is_none_or(|(xl, _)| xl != x) {
            self.objective(x);
        }
        self.last.as_ref().map_or(f64::NEG_INFINITY, |(_, g)| -g[r])
    }
}

/// COBYLA from the driver's evaluated start.
pub(crate) fn solve(mut st: State, start: (Vec<f64>, Eval), settings: &Settings) -> Solution {
    let x0 = start.0.clone();
    let n = x0.len();
    let bounds: Vec<(f64, f64)> = st
        .sc
        .lower
        .iter()
        .copied()
        .zip(st.sc.upper.iter().copied())
        .collect();
    let rows = inequality_rows(&st.sc.eq);
    let rho_end = settings.step();
    let (outcome, stopped, iterations) = {
        let adapter = RefCell::new(Adapter {
            ev: Evaluator::new(&mut st, settings, start),
            row_ranges: vec![Range::EMPTY; rows.len()],
            rows: rows.clone(),
            f_range: Range::EMPTY,
            last: None,
            stop: None,
        });
        let objective = |x: &[f64], _: &mut ()| adapter.borrow_mut().objective(x);
        let constraints: Vec<_> = (0..rows.len())
            .map(|r| {
                let adapter = &adapter;
                move |x: &[f64], _: &mut ()| adapter.borrow_mut().constraint(r, x)
            })
            .collect();
        let tols = cobyla::StopTols {
            xtol_abs: vec![rho_end; n],
            ..cobyla::StopTols::default()
        };
        let outcome = stoppable(|| {
            cobyla::minimize(
                objective,
                &x0,
                &bounds,
                &constraints,
                (),
                settings.max_iterations + 1,
                cobyla::RhoBeg::All(settings.max_step),
                Some(tols),
            )
        });
        drop(constraints);
        let adapter = adapter.into_inner();
        let judged = outcome.map(|o| ending(&adapter.ev, o, rho_end));
        (judged, adapter.stop, adapter.ev.iterations_taken())
    };
    let (status, message) = stopped.or(outcome).unwrap_or((
        Status::LineSearchFailed,
        "COBYLA stopped without a reason".into(),
    ));
    st.finish(status, message, iterations)
}

type Outcome = Result<(cobyla::SuccessStatus, Vec<f64>, f64), (cobyla::FailStatus, Vec<f64>, f64)>;

/// COBYLA's own ending as a status, in words.
fn ending(ev: &Evaluator, outcome: Outcome, rho_end: f64) -> (Status, String) {
    use cobyla::{FailStatus as F, SuccessStatus as S};
    let (ending, what) = match outcome {
        Ok((S::MaxEvalReached, ..)) => (Ending::Limit, "iteration limit reached".to_string()),
        Ok((S::XtolReached, ..)) => (
            Ending::Converged,
            format!("the simplex shrank to ρ = {rho_end:e} (its convergence test)"),
        ),
        Ok((s, ..)) => (Ending::Converged, format!("converged ({s:?})")),
        Err((F::RoundoffLimited, ..)) => (
            Ending::Stuck(Status::LineSearchFailed),
            "no further progress (roundoff limited)".to_string(),
        ),
        Err((f, ..)) => (
            Ending::Stuck(Status::LineSearchFailed),
            format!("ended with {f:?}"),
        ),
    };
    ev.judge("COBYLA", ending, &what)
}
