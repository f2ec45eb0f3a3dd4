//! Both methods on small analytic programs with known solutions: the solvers
//! know nothing of rockets and must work on any `Nlp`.

use post_opt::optim::{
    self, ConInfo, ConKind, Eval, EvalError, Method, Nlp, ObjInfo, Settings, Status, VarInfo,
};

struct Analytic {
    vars: Vec<VarInfo>,
    cons: Vec<ConInfo>,
    obj: Option<ObjInfo>,
    f: fn(&[f64]) -> (f64, Vec<f64>),
}

impl Nlp for Analytic {
    fn variables(&self) -> &[VarInfo] {
        &self.vars
    }
    fn constraints(&self) -> &[ConInfo] {
        &self.cons
    }
    fn objective(&self) -> Option<&ObjInfo> {
        self.obj.as_ref()
    }
    fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
        let (f, c) = (self.f)(x);
        Ok(Eval { f, c })
    }
}

fn var(name: &str, initial: f64) -> VarInfo {
    VarInfo {
        name: name.into(),
        initial,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        typical: 1.0,
    }
}

fn con(name: &str, kind: ConKind) -> ConInfo {
    ConInfo {
        name: name.into(),
        kind,
        scale: 1e-6,
    }
}

fn settings(method: Method) -> Settings {
    Settings {
        method,
        max_iterations: 200,
        optimality_tolerance: 1e-5,
        ..Settings::default()
    }
}

/// min (x0−2)² + (x1−1)² s.t. x0² − x1 ≤ 0, x0 + x1 ≤ 2: both active at (1, 1), f = 1.
fn two_active_inequalities() -> Analytic {
    Analytic {
        vars: vec![var("x0", -1.0), var("x1", 3.0)],
        cons: vec![con("parabola", ConKind::Ineq), con("line", ConKind::Ineq)],
        obj: Some(ObjInfo {
            name: "f".into(),
            maximize: false,
            scale: Some(1.0),
        }),
        f: |x| {
            (
                (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
                vec![x[0] * x[0] - x[1], x[0] + x[1] - 2.0],
            )
        },
    }
}

#[test]
fn sqp_finds_the_kkt_point_with_two_active_inequalities() {
    let sol = optim::solve(
        &two_active_inequalities(),
        &settings(Method::Sqp),
        &mut |_| {},
    );
    assert_eq!(sol.status, Status::Converged, "{}", sol.message);
    assert!(
        (sol.x[0] - 1.0).abs() < 1e-5 && (sol.x[1] - 1.0).abs() < 1e-5,
        "{:?}",
        sol.x
    );
    assert!((sol.objective - 1.0).abs() < 1e-5);
    assert!(sol.iterations < 30, "{} iterations", sol.iterations);
}

#[test]
fn pgm_finds_the_kkt_point_with_two_active_inequalities() {
    // A first-order method: it gets close, slowly.
    let sol = optim::solve(
        &two_active_inequalities(),
        &settings(Method::Pgm),
        &mut |_| {},
    );
    assert!(
        (sol.x[0] - 1.0).abs() < 1e-2 && (sol.x[1] - 1.0).abs() < 1e-2,
        "{:?} {}",
        sol.x,
        sol.message
    );
    assert!(sol.max_violation <= 1.0);
}

#[test]
fn maximization_and_bounds() {
    // max −(x0 − 3)² − (x1 + 1)² with x0 ≤ 2: optimum (2, −1), objective −1.
    let mut nlp = Analytic {
        vars: vec![var("x0", 0.0), var("x1", 0.0)],
        cons: vec![],
        obj: Some(ObjInfo {
            name: "g".into(),
            maximize: true,
            scale: Some(1.0),
        }),
        f: |x| ((x[0] - 3.0).powi(2) + (x[1] + 1.0).powi(2), vec![]),
    };
    nlp.vars[0].upper = 2.0;
    for (m, tol) in [(Method::Sqp, 1e-4), (Method::Pgm, 2e-2)] {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert!(
            (sol.x[0] - 2.0).abs() < 1e-6 && (sol.x[1] + 1.0).abs() < tol,
            "{m:?}: {:?}",
            sol.x
        );
        assert!(
            (sol.objective + 1.0).abs() < tol,
            "{m:?}: {}",
            sol.objective
        );
    }
}

#[test]
fn targeting_takes_the_minimum_norm_change() {
    // x0 + x1 + x2 = 3, x0 − x1 = 0 from the origin: (1, 1, 1).
    let nlp = Analytic {
        vars: vec![var("x0", 0.0), var("x1", 0.0), var("x2", 0.0)],
        cons: vec![con("sum", ConKind::Eq), con("diff", ConKind::Eq)],
        obj: None,
        f: |x| (0.0, vec![x[0] + x[1] + x[2] - 3.0, x[0] - x[1]]),
    };
    for m in [Method::Sqp, Method::Pgm] {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        for x in &sol.x {
            assert!((x - 1.0).abs() < 1e-6, "{m:?}: {:?}", sol.x);
        }
    }
}

#[test]
fn nonlinear_targeting_converges() {
    // x0² + x1² = 4, x0 = x1 from (1, 0.5): (√2, √2).
    let nlp = Analytic {
        vars: vec![var("x0", 1.0), var("x1", 0.5)],
        cons: vec![con("circle", ConKind::Eq), con("diagonal", ConKind::Eq)],
        obj: None,
        f: |x| (0.0, vec![x[0] * x[0] + x[1] * x[1] - 4.0, x[0] - x[1]]),
    };
    for m in [Method::Sqp, Method::Pgm] {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        assert!(
            (sol.x[0] - 2f64.sqrt()).abs() < 1e-6 && (sol.x[1] - 2f64.sqrt()).abs() < 1e-6,
            "{m:?}: {:?}",
            sol.x
        );
    }
}

#[test]
fn inconsistent_constraints_are_reported_infeasible() {
    // x0 = 1 and x0 = 2 cannot both hold.
    let nlp = Analytic {
        vars: vec![var("x0", 0.0)],
        cons: vec![con("one", ConKind::Eq), con("two", ConKind::Eq)],
        obj: None,
        f: |x| (0.0, vec![x[0] - 1.0, x[0] - 2.0]),
    };
    let sol = optim::solve(&nlp, &settings(Method::Sqp), &mut |_| {});
    assert_ne!(sol.status, Status::Converged);
    assert!(sol.max_violation > 1.0);
}

/// An analytic program whose "simulation" fails ("cannot fly") where the
/// predicate holds.
struct FailsWhere(Analytic, fn(&[f64]) -> bool);

impl Nlp for FailsWhere {
    fn variables(&self) -> &[VarInfo] {
        self.0.variables()
    }
    fn constraints(&self) -> &[ConInfo] {
        self.0.constraints()
    }
    fn objective(&self) -> Option<&ObjInfo> {
        self.0.objective()
    }
    fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
        if (self.1)(x) {
            return Err(EvalError("cannot fly".into()));
        }
        self.0.eval(x)
    }
}

#[test]
fn a_failing_start_is_a_status() {
    let nlp = Analytic {
        vars: vec![var("x0", 0.0)],
        cons: vec![],
        obj: None,
        f: |_| (f64::NAN, vec![]),
    };
    let sol = optim::solve(
        &FailsWhere(nlp, |_| true),
        &settings(Method::Sqp),
        &mut |_| {},
    );
    assert_eq!(sol.status, Status::SimulationFailed);
    assert!(sol.message.contains("cannot fly"));
}

/// min x0² + x1² s.t. x0 + x1 = 1 (optimum (½, ½), multiplier −1), the
/// constraint stepping by 2e-7 (a fifth of its tolerance) just past the
/// optimum, at x0 = ½ + 5e-7, as a simulation's output can where a located
/// switch moves onto the step grid. The forward difference in x0 at the
/// optimum straddles the step: its column is 20 % wrong, the QP's steps then
/// break the true constraint and the trust region collapses.
fn jump_beside_the_optimum() -> Analytic {
    Analytic {
        vars: vec![var("x0", 2.0), var("x1", -0.5)],
        cons: vec![con("line", ConKind::Eq)],
        obj: Some(ObjInfo {
            name: "f".into(),
            maximize: false,
            scale: Some(1.0),
        }),
        f: |x| {
            let jump = if x[0] > 0.5 + 5e-7 { 2e-7 } else { 0.0 };
            (x[0] * x[0] + x[1] * x[1], vec![x[0] + x[1] - 1.0 + jump])
        },
    }
}

#[test]
fn sqp_steps_over_a_jump_that_spoils_a_forward_difference() {
    let sol = optim::solve(
        &jump_beside_the_optimum(),
        &settings(Method::Sqp),
        &mut |_| {},
    );
    // Without a second look at the derivatives the trust region collapses.
    assert_eq!(sol.status, Status::Converged, "{}", sol.message);
    // f = ½ (x0 + x1)² + ½ (x0 − x1)²: the constraint's tolerance (1e-6)
    // and the jump (2e-7) move the first term by up to 1.2e-6.
    assert!((sol.objective - 0.5).abs() < 1.5e-6, "{}", sol.objective);
    assert!(
        (sol.x[0] - 0.5).abs() < 1e-4 && (sol.x[1] - 0.5).abs() < 1e-4,
        "{:?}",
        sol.x
    );
}

/// min x1² s.t. e^{5(x0 − 1.15)} = 1 from (0.9, 0.5), and no simulation
/// beyond x0 = 1.18 (a flight that ends early, say). PGM's first correction
/// (Newton on the constraint, capped at 0.3) lands at x0 = 1.2, where
/// nothing can be flown; a shortened correction can.
#[test]
fn pgm_shortens_a_correction_that_cannot_be_flown() {
    let nlp = FailsWhere(
        Analytic {
            vars: vec![var("x0", 0.9), var("x1", 0.5)],
            cons: vec![con("exp", ConKind::Eq)],
            obj: Some(ObjInfo {
                name: "f".into(),
                maximize: false,
                scale: Some(1.0),
            }),
            f: |x| (x[1] * x[1], vec![(5.0 * (x[0] - 1.15)).exp() - 1.0]),
        },
        |x| x[0] > 1.18,
    );
    let sol = optim::solve(&nlp, &settings(Method::Pgm), &mut |_| {});
    assert!(sol.iterations > 1, "{}", sol.message);
    assert!(
        (sol.x[0] - 1.15).abs() < 1e-6,
        "{:?} {}",
        sol.x,
        sol.message
    );
    assert!(sol.x[1].abs() < 1e-2, "{:?} {}", sol.x, sol.message);
}

/// max x0 on the unit circle to a tolerance of 1e-8, from near (0, 1): a
/// step along the curved constraint misses it by about the step squared,
/// so at this tolerance by thousands of tolerances, and the multiplier is
/// 1e-8 of the objective's gradient in scaled units. A merit penalty fixed
/// at its start value of 1 weighed those misses 1e8 times too much: the
/// trust region stayed at a few thousandths and 200 iterations reached
/// x0 = 0.6.
fn far_around_a_tight_circle() -> Analytic {
    Analytic {
        vars: vec![var("x0", 0.1), var("x1", 0.995)],
        cons: vec![ConInfo {
            name: "circle".into(),
            kind: ConKind::Eq,
            scale: 1e-8,
        }],
        obj: Some(ObjInfo {
            name: "x0".into(),
            maximize: true,
            scale: Some(1.0),
        }),
        f: |x| (-x[0], vec![x[0] * x[0] + x[1] * x[1] - 1.0]),
    }
}

#[test]
fn sqp_follows_a_curved_constraint_with_a_tight_tolerance() {
    let sol = optim::solve(
        &far_around_a_tight_circle(),
        &settings(Method::Sqp),
        &mut |_| {},
    );
    assert_eq!(sol.status, Status::Converged, "{}", sol.message);
    assert!(sol.max_violation <= 1.0);
    assert!(
        (sol.x[0] - 1.0).abs() < 1e-6 && sol.x[1].abs() < 1e-4,
        "{:?}",
        sol.x
    );
    assert!(sol.iterations < 100, "{} iterations", sol.iterations);
}
