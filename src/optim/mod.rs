//! Optimizers over a black-box [`Nlp`]: SQP with Clarabel QP subproblems
//! ([`sqp`]) and POST's projected-gradient method ([`pgm`]). Both share the
//! settings, the iteration log, finite differences ([`fd`]) and the result
//! type. Not converging is a status, never an error.

pub mod fd;
pub mod nlp;
pub mod pgm;
pub mod qp;
pub mod sqp;

pub use fd::FdKind;
pub use nlp::{ConInfo, ConKind, Eval, EvalError, Nlp, ObjInfo, VarInfo};

/// Optimization method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Sequential quadratic programming (default).
    Sqp,
    /// POST's projected-gradient method.
    Pgm,
}

impl Method {
    /// `sqp` or `pgm`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sqp => "sqp",
            Method::Pgm => "pgm",
        }
    }
}

/// Solver settings (flat, with defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// SQP or PGM.
    pub method: Method,
    /// Iteration limit.
    pub max_iterations: usize,
    /// First-order optimality (scaled KKT residual) for convergence.
    pub optimality_tolerance: f64,
    /// Finite-difference kind and step (scaled variables; default 1e-6 forward, 1e-4 central).
    pub fd: FdKind,
    /// Scaled finite-difference step (default per kind).
    pub fd_step: Option<f64>,
    /// Largest step of a scaled variable in one iteration (trust radius / PGM cap).
    pub max_step: f64,
    /// SQP starts from a finite-difference Hessian when there are at most this many variables.
    pub fd_hessian_max_variables: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::Sqp,
            max_iterations: 50,
            optimality_tolerance: 1e-4,
            fd: FdKind::Forward,
            fd_step: None,
            max_step: 0.3,
            fd_hessian_max_variables: 12,
        }
    }
}

impl Settings {
    pub(crate) fn step(&self) -> f64 {
        self.fd_step.unwrap_or(match self.fd {
            FdKind::Forward => 1e-6,
            FdKind::Central => 1e-4,
        })
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), String> {
        if self.max_iterations == 0 {
            return Err("max_iterations must be at least 1".into());
        }
        if self.optimality_tolerance.is_nan() || self.optimality_tolerance <= 0.0 {
            return Err("optimality_tolerance must be positive".into());
        }
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err("max_step must be positive".into());
        }
        if self.fd_step.is_some_and(|h| !(h > 0.0 && h < 0.1)) {
            return Err("fd_step must be in (0, 0.1)".into());
        }
        Ok(())
    }
}

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Constraints met and first-order optimality within tolerance.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The constraints could not be met (a stationary point of the violation).
    Infeasible,
    /// No step improved the merit function.
    LineSearchFailed,
    /// The starting point (or every finite-difference step) could not be simulated.
    SimulationFailed,
}

impl Status {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::MaxIterations => "max_iterations",
            Status::Infeasible => "infeasible",
            Status::LineSearchFailed => "line_search_failed",
            Status::SimulationFailed => "simulation_failed",
        }
    }
}

/// One line of the iteration log.
#[derive(Clone, Debug, PartialEq)]
pub struct Iteration {
    /// Iteration number (0 = the start).
    pub iteration: usize,
    /// Objective in the user's sense and units (0 when targeting).
    pub objective: f64,
    /// Largest violation in units of each constraint's tolerance (≤ 1 = met).
    pub max_violation: f64,
    /// Scaled first-order optimality measure.
    pub optimality: f64,
    /// Largest scaled change of a variable in the step just taken.
    pub step: f64,
    /// Simulations (evaluations) so far.
    pub evaluations: usize,
}

/// Result of a solve: the best point found and how the solve ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// Why, in words.
    pub message: String,
    /// The best point found, in the problem's variables.
    pub x: Vec<f64>,
    /// Objective in the user's sense (0 when targeting).
    pub objective: f64,
    /// Raw constraint values at `x` (eq: value − target; ineq: ≤ 0 form).
    pub c: Vec<f64>,
    /// Largest constraint violation there, in tolerances.
    pub max_violation: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Evaluations (simulations) used.
    pub evaluations: usize,
    /// One record per iteration.
    pub history: Vec<Iteration>,
}

/// Solves with the method in `settings`, reporting each iteration to `observer`.
pub fn solve(nlp: &dyn Nlp, settings: &Settings, observer: &mut dyn FnMut(&Iteration)) -> Solution {
    match settings.method {
        Method::Sqp => sqp::solve(nlp, settings, observer),
        Method::Pgm => pgm::solve(nlp, settings, observer),
    }
}

/// Shared bookkeeping of both methods.
pub(crate) struct Tracker<'a> {
    pub sc: nlp::Scaled<'a>,
    pub evaluations: usize,
    pub history: Vec<Iteration>,
    pub best: (Vec<f64>, Eval),
}

impl<'a> Tracker<'a> {
    /// Evaluates the start; `Err` is the failed solution.
    #[allow(clippy::result_large_err)] // the failed solution is the result
    pub fn start(nlp: &'a dyn Nlp) -> Result<(Self, Vec<f64>, Eval), Solution> {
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
        let sc = nlp::Scaled::new(nlp, e0.f);
        let xh: Vec<f64> = x0.iter().zip(&sc.typ).map(|(x, t)| x / t).collect();
        let e = Eval {
            f: e0.f / sc.fs,
            c: e0.c.iter().zip(&sc.cs).map(|(c, s)| c / s).collect(),
        };
        let t = Tracker {
            sc,
            evaluations: 1,
            history: Vec::new(),
            best: (xh.clone(), e.clone()),
        };
        Ok((t, xh, e))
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

    /// Keeps the best point: least violation above tolerance, then lowest f.
    pub fn offer(&mut self, xh: &[f64], e: &Eval) {
        let v = self.sc.violation(&e.c).max(1.0);
        let vb = self.sc.violation(&self.best.1.c).max(1.0);
        if v < vb || (v == vb && e.f < self.best.1.f) {
            self.best = (xh.to_vec(), e.clone());
        }
    }

    /// Derivatives at `xh` (or the ones given), counted; the gradient is zero
    /// when targeting. `Err` (the iteration logged) carries the reason.
    #[allow(clippy::too_many_arguments)]
    pub fn derivatives(
        &mut self,
        observer: &mut dyn FnMut(&Iteration),
        k: usize,
        xh: &[f64],
        e: &Eval,
        settings: &Settings,
        last_step: f64,
        given: Option<fd::Sensitivities>,
    ) -> Result<(fd::Sensitivities, Vec<f64>), String> {
        let sens = match given.map_or_else(
            || fd::sensitivities(&self.sc, xh, e, settings.fd, settings.step()),
            Ok,
        ) {
            Ok(s) => s,
            Err(err) => {
                self.log(observer, k, e, f64::NAN, last_step);
                return Err(format!("finite differences failed: {err}"));
            }
        };
        self.evaluations += sens.evaluations;
        let g = if self.sc.nlp.objective().is_none() {
            vec![0.0; xh.len()]
        } else {
            sens.grad.clone()
        };
        Ok((sens, g))
    }

    pub fn log(
        &mut self,
        observer: &mut dyn FnMut(&Iteration),
        iteration: usize,
        e: &Eval,
        optimality: f64,
        step: f64,
    ) {
        let it = Iteration {
            iteration,
            objective: self.objective(e),
            max_violation: self.sc.violation(&e.c),
            optimality,
            step,
            evaluations: self.evaluations,
        };
        observer(&it);
        self.history.push(it);
    }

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

/// Inner product.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Largest absolute entry.
pub(crate) fn norm_inf(a: &[f64]) -> f64 {
    a.iter().fold(0.0, |m, x| m.max(x.abs()))
}
