//! IPOPT, the interior-point filter line-search solver, through the
//! `ipopt` crate on the system's library (cargo feature `ipopt`).
//!
//! IPOPT takes equalities and inequalities as they are (ĉ = 0, ĉ ≤ 0) and
//! the bounds in x̂; its Hessian is its limited-memory (L-BFGS)
//! approximation, its gradient and dense Jacobian our finite differences,
//! taken once per point for both. Its tolerances are set from ours:
//! `tol`, `dual_inf_tol` and `compl_inf_tol` to `optimality_tolerance`
//! (IPOPT's unscaled problem is our scaled one), `constr_viol_tol` to the
//! equality band of the other backends (a tenth of each tolerance), the
//! acceptable level to ten optimality tolerances. IPOPT calls back once per
//! iteration at the iterate whose derivatives it took last: the adapter
//! logs it there and stops IPOPT (a user stop) when the built-in tests say
//! converged or the iteration limit is reached. A point that cannot be
//! simulated is an evaluation error for IPOPT, which cuts its line-search
//! step back from it; failed finite differences at an iterate end the solve
//! (`simulation_failed`), as in SQP. IPOPT moves the start inside the
//! bounds (its `bound_push`) before evaluating it, and does not relax the
//! bounds (`bound_relax_factor` 0): every point it asks for is inside them.
//! Solves in one process take turns (sequential MUMPS is not reentrant).

use std::cell::RefCell;
use std::sync::Mutex;

use ipopt::{BasicProblem, ConstrainedProblem, Index, IntermediateCallbackData, Ipopt, Number};

use super::super::driver::State;
use super::super::nlp::Eval;
use super::super::{Settings, Solution, Status};
use super::{EQUALITY_BAND, Ending, Evaluator};

/// IPOPT's infinite bound.
const INFINITE: f64 = 1e20;

/// One IPOPT solve at a time in the process: Debian's IPOPT solves its
/// linear systems with sequential MUMPS, whose state is global (two
/// solves at once abort in MUMPS's allocator).
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The problem as IPOPT sees it.
struct Problem<'s, 'a> {
    ev: RefCell<Evaluator<'s, 'a>>,
    n: usize,
    eq: Vec<bool>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// The last point whose derivatives were taken: the iterate when IPOPT
    /// calls back.
    current: RefCell<Option<Vec<f64>>>,
    /// Why the adapter stopped IPOPT.
    stop: Option<(Status, String)>,
}

impl Problem<'_, '_> {
    fn derivatives(&self, x: &[Number]) -> Option<(Eval, super::super::fd::Sensitivities)> {
        let d = self.ev.borrow_mut().derivatives(x);
        if d.is_some() {
            *self.current.borrow_mut() = Some(x.to_vec());
        }
        d
    }
}

impl BasicProblem for Problem<'_, '_> {
    fn num_variables(&self) -> usize {
        self.n
    }

    fn bounds(&self, x_l: &mut [Number], x_u: &mut [Number]) -> bool {
        x_l.copy_from_slice(&self.lower);
        x_u.copy_from_slice(&self.upper);
        true
    }

    fn initial_point(&self, x: &mut [Number]) -> bool {
        x.copy_from_slice(&self.ev.borrow().x0);
        true
    }

    fn objective(&self, x: &[Number], _new_x: bool, obj: &mut Number) -> bool {
        let mut ev = self.ev.borrow_mut();
        match ev.eval(x) {
            Some(e) => {
                *obj = ev.objective(x, &e);
                true
            }
            None => false,
        }
    }

    fn objective_grad(&self, x: &[Number], _new_x: bool, grad_f: &mut [Number]) -> bool {
        match self.derivatives(x) {
            Some((_, sens)) => {
                grad_f.copy_from_slice(&self.ev.borrow().objective_gradient(x, &sens));
                true
            }
            None => false,
        }
    }
}

impl ConstrainedProblem for Problem<'_, '_> {
    fn num_constraints(&self) -> usize {
        self.eq.len()
    }

    fn num_constraint_jacobian_non_zeros(&self) -> usize {
        self.eq.len() * self.n
    }

    fn constraint(&self, x: &[Number], _new_x: bool, g: &mut [Number]) -> bool {
        match self.ev.borrow_mut().eval(x) {
            Some(e) => {
                g.copy_from_slice(&e.c);
                true
            }
            None => false,
        }
    }

    fn constraint_bounds(&self, g_l: &mut [Number], g_u: &mut [Number]) -> bool {
        for (i, &eq) in self.eq.iter().enumerate() {
            g_l[i] = if eq { 0.0 } else { -INFINITE };
            g_u[i] = 0.0;
        }
        true
    }

    fn constraint_jacobian_indices(&self, rows: &mut [Index], cols: &mut [Index]) -> bool {
        let n = self.n;
        for k in 0..rows.len() {
            rows[k] = (k / n) as Index;
            cols[k] = (k % n) as Index;
        }
        true
    }

    fn constraint_jacobian_values(&self, x: &[Number], _new_x: bool, vals: &mut [Number]) -> bool {
        match self.derivatives(x) {
            Some((_, sens)) => {
                for (k, v) in vals.iter_mut().enumerate() {
                    *v = sens.jac[k / self.n][k % self.n];
                }
                true
            }
            None => false,
        }
    }

    // The Hessian is IPOPT's limited-memory approximation.
    fn num_hessian_non_zeros(&self) -> usize {
        0
    }

    fn hessian_indices(&self, _rows: &mut [Index], _cols: &mut [Index]) -> bool {
        false
    }

    fn hessian_values(
        &self,
        _x: &[Number],
        _new_x: bool,
        _obj_factor: Number,
        _lambda: &[Number],
        _vals: &mut [Number],
    ) -> bool {
        false
    }
}

/// IPOPT's call at each iteration: logs the iterate and tells IPOPT to go
/// on unless the built-in tests end the solve there.
fn intermediate(p: &mut Problem, _data: IntermediateCallbackData) -> bool {
    let Some(x) = p.current.get_mut().clone() else {
        return true;
    };
    let ev = p.ev.get_mut();
    let Some((e, sens)) = ev.derivatives(&x) else {
        return true;
    };
    match ev.iterate(&x, &e, Some(&sens)) {
        Some(stop) => {
            p.stop = Some(stop);
            false
        }
        None => true,
    }
}

/// IPOPT from the driver's evaluated start.
pub(crate) fn solve(mut st: State, start: (Vec<f64>, Eval), settings: &Settings) -> Solution {
    let n = start.0.len();
    let finite = |b: f64| b.clamp(-INFINITE, INFINITE);
    let lower: Vec<f64> = st.sc.lower.iter().map(|&b| finite(b)).collect();
    let upper: Vec<f64> = st.sc.upper.iter().map(|&b| finite(b)).collect();
    let eq = st.sc.eq.clone();
    let run = || -> Result<(Status, String, usize), String> {
        // Held until IPOPT and its MUMPS instance are freed.
        let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let problem = Problem {
            ev: RefCell::new(Evaluator::new(&mut st, settings, start)),
            n,
            eq,
            lower,
            upper,
            current: RefCell::new(None),
            stop: None,
        };
        let mut solver =
            Ipopt::new(problem).map_err(|e| format!("IPOPT refused the problem: {e}"))?;
        let tol = settings.optimality_tolerance;
        let options: [(&str, ipopt::IpoptOption); 12] = [
            ("print_level", 0.into()),
            ("sb", "yes".into()),
            ("hessian_approximation", "limited-memory".into()),
            (
                "max_iter",
                i32::try_from(settings.max_iterations)
                    .unwrap_or(i32::MAX)
                    .into(),
            ),
            ("tol", tol.into()),
            ("dual_inf_tol", tol.into()),
            ("compl_inf_tol", tol.into()),
            ("constr_viol_tol", EQUALITY_BAND.into()),
            ("acceptable_tol", (10.0 * tol).into()),
            ("acceptable_constr_viol_tol", EQUALITY_BAND.into()),
            ("nlp_lower_bound_inf", (-INFINITE).into()),
            // Only points inside the bounds are simulated.
            ("bound_relax_factor", 0.0.into()),
        ];
        let refused: Vec<&str> = options
            .into_iter()
            .filter_map(|(name, value)| solver.set_option(name, value).is_none().then_some(name))
            .collect();
        if !refused.is_empty() {
            return Err(format!("IPOPT refused the options {}", refused.join(", ")));
        }
        solver.set_intermediate_callback(Some(intermediate));
        let result = solver.solve();
        let ipopt_status = result.status;
        let problem = result.solver_data.problem;
        let stop = problem.stop.take();
        let ev = problem.ev.get_mut();
        let (status, message) = stop.unwrap_or_else(|| ending(ev, ipopt_status));
        Ok((status, message, ev.iterations_taken()))
    };
    match run() {
        Ok((status, message, iterations)) => st.finish(status, message, iterations),
        // Before IPOPT ran.
        Err(message) => st.finish(Status::LineSearchFailed, message, 0),
    }
}

/// IPOPT's own ending as a status, in words.
fn ending(ev: &Evaluator, status: ipopt::SolveStatus) -> (Status, String) {
    use ipopt::SolveStatus as S;
    if ev.iterations == 0 {
        return (
            Status::SimulationFailed,
            format!(
                "IPOPT: its first point (the start moved inside the bounds) cannot be evaluated ({status:?}){}",
                ev.fd_error
                    .as_ref()
                    .map_or(String::new(), |e| format!(": {e}"))
            ),
        );
    }
    let (ending, what) = match status {
        S::SolveSucceeded => (Ending::Converged, "optimal solution found".to_string()),
        S::SolvedToAcceptableLevel => (
            Ending::Converged,
            "solved to its acceptable level (ten optimality tolerances)".to_string(),
        ),
        S::FeasiblePointFound => (
            Ending::Converged,
            "feasible point found (a square problem)".to_string(),
        ),
        S::MaximumIterationsExceeded => (Ending::Limit, "iteration limit reached".to_string()),
        S::InfeasibleProblemDetected => (
            Ending::Stuck(Status::Infeasible),
            "converged to a point of local infeasibility".to_string(),
        ),
        S::RestorationFailed => (
            Ending::Stuck(Status::LineSearchFailed),
            "the restoration phase failed".to_string(),
        ),
        S::SearchDirectionBecomesTooSmall => (
            Ending::Stuck(Status::LineSearchFailed),
            "the search direction became too small".to_string(),
        ),
        S::ErrorInStepComputation => (
            Ending::Stuck(Status::LineSearchFailed),
            "error in the step computation".to_string(),
        ),
        S::InvalidNumberDetected if ev.fd_error.is_some() => (
            Ending::Stuck(Status::SimulationFailed),
            ev.fd_error.clone().unwrap_or_default(),
        ),
        other => (
            Ending::Stuck(Status::LineSearchFailed),
            format!("ended with {other:?}"),
        ),
    };
    ev.judge("IPOPT", ending, &what)
}
