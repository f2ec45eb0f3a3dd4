//! The nonlinear program as the solvers see it: a black box x ↦ (f, c) with
//! bounds and scales. Knows nothing of rockets.

/// One independent variable.
#[derive(Clone, Debug, PartialEq)]
pub struct VarInfo {
    /// Name (the problem path).
    pub name: String,
    /// Starting value.
    pub initial: f64,
    /// Lower bound (−∞ if none).
    pub lower: f64,
    /// Upper bound (+∞ if none).
    pub upper: f64,
    /// Typical size: variables are scaled by it, finite-difference steps are relative to it.
    pub typical: f64,
}

/// Constraint kinds; inequalities are in `c ≤ 0` form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConKind {
    /// Equality: c(x) = 0.
    Eq,
    /// Inequality: c(x) ≤ 0.
    Ineq,
}

impl ConKind {
    /// `eq` or `ineq`.
    pub fn name(self) -> &'static str {
        match self {
            ConKind::Eq => "eq",
            ConKind::Ineq => "ineq",
        }
    }
}

/// One constraint: `c = 0` or `c ≤ 0`, satisfied when |c| (or c) ≤ `scale`.
#[derive(Clone, Debug, PartialEq)]
pub struct ConInfo {
    /// Name for reports.
    pub name: String,
    /// Equality or inequality.
    pub kind: ConKind,
    /// Tolerance; constraints are scaled by it.
    pub scale: f64,
}

/// Objective description; `None` in [`Nlp::objective`] means pure targeting.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjInfo {
    /// Name for reports.
    pub name: String,
    /// True when the user maximizes (f is then the negated value).
    pub maximize: bool,
    /// Objective scale (a typical size of its changes); `None` = from the first evaluation.
    pub scale: Option<f64>,
}

/// Result of one evaluation: `f` in minimization form (0 when targeting).
#[derive(Clone, Debug, PartialEq)]
pub struct Eval {
    /// Objective, to be minimized (negated for maximization).
    pub f: f64,
    /// Constraint values: c = 0 for equalities, c ≤ 0 for inequalities.
    pub c: Vec<f64>,
}

/// A failed evaluation (e.g. the simulation could not be flown).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EvalError(pub String);

/// A nonlinear program over a black-box function.
pub trait Nlp: Sync {
    /// The independent variables.
    fn variables(&self) -> &[VarInfo];
    /// The constraints, in the order of `Eval::c`.
    fn constraints(&self) -> &[ConInfo];
    /// The objective; `None` for targeting.
    fn objective(&self) -> Option<&ObjInfo>;
    /// Evaluates at `x` (unscaled). Must not panic.
    fn eval(&self, x: &[f64]) -> Result<Eval, EvalError>;
    /// Evaluates at `x`, a point near `base` (a finite-difference
    /// perturbation of a point evaluated before, possibly from several
    /// threads at once). Must give exactly what [`Nlp::eval`] gives; an
    /// implementation may use `base` to do less work.
    fn eval_near(&self, base: &[f64], x: &[f64]) -> Result<Eval, EvalError> {
        let _ = base;
        self.eval(x)
    }
}

/// Scaled view of an [`Nlp`]: x̂ = x / typical, ĉ = c / scale, f̂ = f / f_scale.
pub(crate) struct Scaled<'a> {
    pub nlp: &'a dyn Nlp,
    pub typ: Vec<f64>,
    pub cs: Vec<f64>,
    pub fs: f64,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub eq: Vec<bool>,
    /// Order of work for the Jacobian's columns (timings of the last batch).
    pub fd_schedule: super::fd::Schedule,
    /// Order of work for the finite-difference Hessian's points.
    pub hessian_schedule: super::fd::Schedule,
    /// Targeting (no objective): the scaled start, from which f̂ is
    /// ½‖x̂ − x̂₀‖², the scaled change of the variables.
    pub origin: Option<Vec<f64>>,
}

impl<'a> Scaled<'a> {
    pub fn new(nlp: &'a dyn Nlp, f0: f64) -> Self {
        let vars = nlp.variables();
        let typ: Vec<f64> = vars.iter().map(|v| v.typical).collect();
        let fs = match nlp.objective() {
            None => 1.0,
            Some(o) => o.scale.unwrap_or_else(|| f0.abs().max(1e-12)),
        };
        Scaled {
            nlp,
            lower: vars.iter().zip(&typ).map(|(v, t)| v.lower / t).collect(),
            upper: vars.iter().zip(&typ).map(|(v, t)| v.upper / t).collect(),
            typ,
            cs: nlp.constraints().iter().map(|c| c.scale).collect(),
            fs,
            eq: nlp
                .constraints()
                .iter()
                .map(|c| c.kind == ConKind::Eq)
                .collect(),
            fd_schedule: Default::default(),
            hessian_schedule: Default::default(),
            origin: None,
        }
    }

    /// ½‖x̂ − x̂₀‖², the targeting objective (0 when optimizing).
    pub fn change(&self, xh: &[f64]) -> f64 {
        self.origin.as_ref().map_or(0.0, |o| {
            0.5 * xh
                .iter()
                .zip(o)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        })
    }

    pub fn unscale(&self, xh: &[f64]) -> Vec<f64> {
        xh.iter().zip(&self.typ).map(|(a, t)| a * t).collect()
    }

    /// Scaled evaluation.
    pub fn eval(&self, xh: &[f64]) -> Result<Eval, EvalError> {
        self.scaled(xh, self.nlp.eval(&self.unscale(xh))?)
    }

    /// [`Scaled::eval`] at `xh`, near `base` (see [`Nlp::eval_near`]).
    pub fn eval_near(&self, base: &[f64], xh: &[f64]) -> Result<Eval, EvalError> {
        self.scaled(
            xh,
            self.nlp.eval_near(&self.unscale(base), &self.unscale(xh))?,
        )
    }

    /// An unscaled evaluation at `xh` in scaled units (targeting: f̂ the
    /// change from the start); non-finite values are an error.
    pub fn scaled(&self, xh: &[f64], e: Eval) -> Result<Eval, EvalError> {
        if !e.f.is_finite() || e.c.iter().any(|v| !v.is_finite()) {
            return Err(EvalError("non-finite objective or constraint".into()));
        }
        Ok(Eval {
            f: if self.origin.is_some() {
                self.change(xh)
            } else {
                e.f / self.fs
            },
            c: e.c.iter().zip(&self.cs).map(|(c, s)| c / s).collect(),
        })
    }

    /// Largest scaled violation (≤ 1 = within tolerance).
    pub fn violation(&self, c: &[f64]) -> f64 {
        c.iter()
            .zip(&self.eq)
            .map(|(c, eq)| if *eq { c.abs() } else { c.max(0.0) })
            .fold(0.0, f64::max)
    }

    /// ℓ1 norm of the violations.
    pub fn violation_l1(&self, c: &[f64]) -> f64 {
        self.violation_l1_beyond(c, 0.0)
    }

    /// ℓ1 norm of the violations beyond `slack` (scaled units, so a
    /// fraction of each constraint's tolerance).
    pub fn violation_l1_beyond(&self, c: &[f64], slack: f64) -> f64 {
        c.iter()
            .zip(&self.eq)
            .map(|(c, eq)| (if *eq { c.abs() } else { c.max(0.0) } - slack).max(0.0))
            .sum()
    }
}
