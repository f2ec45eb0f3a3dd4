//! Optimizers over a black-box [`Nlp`]: SQP with Clarabel QP subproblems
//! (`sqp`) and POST's projected-gradient method (`pgm`). Both run in one
//! iteration loop (`driver`: the iteration count, the best point, the
//! history, the observer, POST's stall rule, the final status) and share the
//! settings, finite differences ([`fd`]), the first-order optimality tests
//! (`kkt`) and the result type. Established solvers are backends beside
//! them (`external`: SLSQP, COBYLA and, with the cargo feature `ipopt`,
//! IPOPT) on the same scaled problem, finite differences and driver state.
//! Not converging is a status, never an error.
//!
//! Knows nothing of rockets: it sees only the [`Nlp`] trait.

mod dense;
mod driver;
mod external;
pub mod fd;
mod kkt;
pub mod nlp;
mod pgm;
pub mod qp;
mod sqp;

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
    /// Kraft's SLSQP (the `slsqp` crate, NLopt's version of the algorithm
    /// behind scipy's).
    Slsqp,
    /// Powell's derivative-free COBYLA (the `cobyla` crate, from NLopt).
    Cobyla,
    /// The interior-point solver IPOPT (the `ipopt` crate on the system's
    /// library); only in a build with the cargo feature `ipopt`.
    Ipopt,
}

impl Method {
    /// Every method, in the order the CLI lists them.
    pub const ALL: [Method; 5] = [
        Method::Sqp,
        Method::Pgm,
        Method::Slsqp,
        Method::Cobyla,
        Method::Ipopt,
    ];

    /// `sqp`, `pgm`, `slsqp`, `cobyla` or `ipopt`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sqp => "sqp",
            Method::Pgm => "pgm",
            Method::Slsqp => "slsqp",
            Method::Cobyla => "cobyla",
            Method::Ipopt => "ipopt",
        }
    }

    /// The method named `name` (as [`Method::name`] spells it).
    pub fn from_name(name: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Why this build cannot run the method, if it cannot: IPOPT needs
    /// the cargo feature `ipopt`.
    pub fn unavailable(self) -> Option<String> {
        (self == Method::Ipopt && !cfg!(feature = "ipopt")).then(|| {
            "method 'ipopt' needs post-opt built with `--features ipopt` \
             (and Debian's coinor-libipopt-dev)"
                .to_string()
        })
    }
}

/// Solver settings (flat, with defaults).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The method.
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
    /// The scaled finite-difference step: `fd_step`, or the kind's default.
    pub fn step(&self) -> f64 {
        self.fd_step.unwrap_or(match self.fd {
            FdKind::Forward => 1e-6,
            FdKind::Central => 1e-4,
        })
    }

    /// Checks the settings (including that this build has the method).
    pub fn validate(&self) -> Result<(), String> {
        if let Some(why) = self.method.unavailable() {
            return Err(why);
        }
        self.validate_values()
    }

    /// Checks the settings' numbers (not whether this build has the method).
    pub fn validate_values(&self) -> Result<(), String> {
        if self.max_iterations == 0 {
            return Err("max_iterations must be at least 1".into());
        }
        let positive = |name: &str, x: f64| {
            if x.is_nan() {
                Err(format!("{name} must be a positive number, not nan"))
            } else if x <= 0.0 {
                Err(format!("{name} must be positive, not {x}"))
            } else {
                Ok(())
            }
        };
        positive("optimality_tolerance", self.optimality_tolerance)?;
        positive("max_step", self.max_step)?;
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
    /// Objective in the user's sense and units (targeting: the scaled
    /// change ½‖Δu‖² from the start).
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

/// Which point a solve reports: the best it flew (least violation beyond
/// the tolerances, then the lowest objective), which is usually the last
/// iterate but need not be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reported {
    /// The last iterate (this iteration's point).
    LastIterate(usize),
    /// An earlier iterate, better than every point after it.
    Iterate(usize),
    /// A trial point flown during this iteration and not taken as the next
    /// iterate (a step the method refused, or one cut short).
    Trial(usize),
}

impl Reported {
    /// `last_iterate`, `iterate` or `trial`.
    pub fn kind(self) -> &'static str {
        match self {
            Reported::LastIterate(_) => "last_iterate",
            Reported::Iterate(_) => "iterate",
            Reported::Trial(_) => "trial",
        }
    }

    /// The iteration it belongs to.
    pub fn iteration(self) -> usize {
        match self {
            Reported::LastIterate(k) | Reported::Iterate(k) | Reported::Trial(k) => k,
        }
    }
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
    /// Objective in the user's sense (targeting: ½‖Δu‖², Δu the scaled
    /// change of the variables).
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
    /// Which point `x` is.
    pub reported: Reported,
}

/// The values and first derivatives of an NLP at a point, in its own
/// (unscaled) variables; `f` and `grad` in the minimization form of
/// [`Nlp::eval`].
#[derive(Clone, Debug, PartialEq)]
pub struct Derivatives {
    /// The objective.
    pub f: f64,
    /// The constraints.
    pub c: Vec<f64>,
    /// ∂f/∂x.
    pub grad: Vec<f64>,
    /// ∂c/∂x, one row per constraint.
    pub jac: Vec<Vec<f64>>,
    /// Evaluations used, the point's own included.
    pub evaluations: usize,
}

/// [`Derivatives`] at `x` by the finite differences the solvers take: the
/// kind and step of `settings`, in units of each variable's `typical`, the
/// columns in parallel, each perturbation flown near `x`
/// ([`Nlp::eval_near`]).
pub fn derivatives(
    nlp: &dyn Nlp,
    x: &[f64],
    settings: &Settings,
) -> Result<Derivatives, EvalError> {
    let e = nlp.eval(x)?;
    let sc = nlp::Scaled::new(nlp, e.f);
    let xh: Vec<f64> = x.iter().zip(&sc.typ).map(|(x, t)| x / t).collect();
    let es = sc.scaled(&xh, e.clone())?;
    let sens = fd::sensitivities(&sc, &xh, &es, settings.fd, settings.step())?;
    Ok(Derivatives {
        grad: sens
            .grad
            .iter()
            .zip(&sc.typ)
            .map(|(g, t)| g * sc.fs / t)
            .collect(),
        jac: sens
            .jac
            .iter()
            .zip(&sc.cs)
            .map(|(row, s)| row.iter().zip(&sc.typ).map(|(d, t)| d * s / t).collect())
            .collect(),
        f: e.f,
        c: e.c,
        evaluations: 1 + sens.evaluations,
    })
}

/// Solves with the method in `settings`, reporting each iteration to `observer`.
/// A method this build does not have (see [`Method::unavailable`]) ends
/// as `simulation_failed` before anything is evaluated, with the reason.
pub fn solve(nlp: &dyn Nlp, settings: &Settings, observer: &mut dyn FnMut(&Iteration)) -> Solution {
    if let Some(why) = settings.method.unavailable() {
        return Solution {
            status: Status::SimulationFailed,
            message: why,
            x: nlp.variables().iter().map(|v| v.initial).collect(),
            objective: f64::NAN,
            c: vec![f64::NAN; nlp.constraints().len()],
            max_violation: f64::INFINITY,
            iterations: 0,
            evaluations: 0,
            history: Vec::new(),
            reported: Reported::LastIterate(0),
        };
    }
    let (st, start) = match driver::State::start(nlp, observer) {
        Ok(s) => s,
        Err(failed) => return failed,
    };
    match settings.method {
        Method::Sqp => driver::drive(
            st,
            |st, x, e| sqp::Sqp::new(st, settings, x, e),
            start,
            settings,
        ),
        Method::Pgm => driver::drive(st, |_, x, e| pgm::Pgm::new(settings, x, e), start, settings),
        Method::Slsqp => external::slsqp::solve(st, start, settings),
        Method::Cobyla => external::cobyla::solve(st, start, settings),
        Method::Ipopt => external::ipopt(st, start, settings),
    }
}
