//! The methods on small analytic programs with known solutions: the solvers
//! know nothing of rockets and must work on any `Nlp`. The external
//! backends (SLSQP, COBYLA, and IPOPT in a build with the feature `ipopt`)
//! are held to SQP's tests where they take derivatives, and COBYLA, which
//! does not, to what a derivative-free method reaches.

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

fn minimize(f: &str) -> Option<ObjInfo> {
    Some(ObjInfo {
        name: f.into(),
        maximize: false,
        scale: Some(1.0),
    })
}

fn bounded(name: &str, initial: f64, lower: f64, upper: f64) -> VarInfo {
    VarInfo {
        lower,
        upper,
        ..var(name, initial)
    }
}

/// Hock–Schittkowski 71: min x0·x3·(x0 + x1 + x2) + x2 s.t. x0·x1·x2·x3 ≥ 25,
/// Σxᵢ² = 40, 1 ≤ xᵢ ≤ 5, from (1, 5, 5, 1). At the optimum the product
/// and the sphere are active and x0 sits on its lower bound.
fn hs071() -> Analytic {
    Analytic {
        vars: ["x0", "x1", "x2", "x3"]
            .iter()
            .zip([1.0, 5.0, 5.0, 1.0])
            .map(|(n, x)| bounded(n, x, 1.0, 5.0))
            .collect(),
        cons: vec![con("product", ConKind::Ineq), con("sphere", ConKind::Eq)],
        obj: minimize("f"),
        f: |x| {
            (
                x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
                vec![
                    25.0 - x[0] * x[1] * x[2] * x[3],
                    x.iter().map(|v| v * v).sum::<f64>() - 40.0,
                ],
            )
        },
    }
}

/// Hock–Schittkowski 35: min 9 − 8x0 − 6x1 − 4x2 + 2x0² + 2x1² + x2² + 2x0x1 +
/// 2x0x2 s.t. x0 + x1 + 2x2 ≤ 3, xᵢ ≥ 0, from (½, ½, ½): the inequality is
/// active at (4/3, 7/9, 4/9), f* = 1/9.
fn hs035() -> Analytic {
    Analytic {
        vars: ["x0", "x1", "x2"]
            .iter()
            .map(|n| bounded(n, 0.5, 0.0, f64::INFINITY))
            .collect(),
        cons: vec![con("sum", ConKind::Ineq)],
        obj: minimize("f"),
        f: |x| {
            (
                9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                    + 2.0 * x[0] * x[0]
                    + 2.0 * x[1] * x[1]
                    + x[2] * x[2]
                    + 2.0 * x[0] * x[1]
                    + 2.0 * x[0] * x[2],
                vec![x[0] + x[1] + 2.0 * x[2] - 3.0],
            )
        },
    }
}

/// Rosenbrock's banana (1 − x0)² + 100(x1 − x0²)² inside the unit disk,
/// x0² + x1² ≤ 1, with bounds −1.5 ≤ x0 ≤ 1.5, −0.5 ≤ x1 ≤ 2.5, from the
/// classic (−1.2, 1), which is outside the disk. The disk cuts the valley
/// off before (1, 1): the optimum lies on the circle.
fn rosenbrock_in_disk() -> Analytic {
    Analytic {
        vars: vec![
            bounded("x0", -1.2, -1.5, 1.5),
            bounded("x1", 1.0, -0.5, 2.5),
        ],
        cons: vec![con("disk", ConKind::Ineq)],
        obj: minimize("f"),
        f: |x| {
            (
                (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2),
                vec![x[0] * x[0] + x[1] * x[1] - 1.0],
            )
        },
    }
}

/// min x0² + 2·x1² s.t. x0 + x1 = 2 and x0 + x1 + (x0 − x1)² = 3, from the
/// origin: there both constraints linearize to d0 + d1 = const with
/// different constants (2 and 3), so the first QP is inconsistent and only
/// its elastic form gives a step. The feasible points are (1.5, 0.5) and
/// (0.5, 1.5); the first is the optimum, f* = 2.75.
fn inconsistent_first_linearization() -> Analytic {
    Analytic {
        vars: vec![var("x0", 0.0), var("x1", 0.0)],
        cons: vec![con("line", ConKind::Eq), con("bent", ConKind::Eq)],
        obj: minimize("f"),
        f: |x| {
            let s = x[0] + x[1];
            (
                x[0] * x[0] + 2.0 * x[1] * x[1],
                vec![s - 2.0, s + (x[0] - x[1]).powi(2) - 3.0],
            )
        },
    }
}

fn max_error(x: &[f64], x_star: &[f64]) -> f64 {
    x.iter()
        .zip(x_star)
        .fold(0.0f64, |a, (x, xs)| a.max((x - xs).abs()))
}

/// Asserts convergence within the constraint tolerances, the objective
/// within `f_tol` of f* and every variable within `x_tol` of x*.
fn assert_optimum(
    name: &str,
    sol: &optim::Solution,
    (x_star, f_star): (&[f64], f64),
    (x_tol, f_tol): (f64, f64),
) {
    assert_eq!(sol.status, Status::Converged, "{name}: {}", sol.message);
    assert!(sol.max_violation <= 1.0, "{name}: {}", sol.max_violation);
    let err = max_error(&sol.x, x_star);
    assert!(err < x_tol, "{name}: x = {:?}, off by {err:e}", sol.x);
    assert!(
        (sol.objective - f_star).abs() < f_tol,
        "{name}: f = {} (f* = {f_star})",
        sol.objective
    );
}

/// HS71's optimum to 16 digits (KKT system solved by Newton's method, x0
/// on its bound): f* = 17.0140172891563, as published (17.0140173).
const HS71_X: [f64; 4] = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];
const HS71_F: f64 = 17.014_017_289_156_3;

#[test]
fn sqp_solves_hock_schittkowski_71() {
    // With central differences and a 1e-6 optimality tolerance: f to 1e-10
    // (measured 7e-12), x to 1e-5 (measured 7e-6; x1..x3 move together along
    // the sphere, where the objective is flat to second order).
    let tight = Settings {
        optimality_tolerance: 1e-6,
        fd: optim::FdKind::Central,
        ..settings(Method::Sqp)
    };
    let sol = optim::solve(&hs071(), &tight, &mut |_| {});
    assert_optimum("HS71 central", &sol, (&HS71_X, HS71_F), (1e-5, 1e-10));
    assert!(sol.iterations <= 15, "{} iterations", sol.iterations);
    // Forward differences: the objective still to 1e-6.
    let sol = optim::solve(&hs071(), &settings(Method::Sqp), &mut |_| {});
    assert_optimum("HS71 forward", &sol, (&HS71_X, HS71_F), (1e-4, 1e-6));
    assert!(sol.iterations <= 20, "{} iterations", sol.iterations);
}

#[test]
fn pgm_solves_hock_schittkowski_71() {
    // A first-order method, with x0 held on its bound: the objective to 1e-6
    // (measured 3e-7 below f*, inside the constraint tolerances), x to 1e-4
    // (measured 2.3e-5).
    let sol = optim::solve(&hs071(), &settings(Method::Pgm), &mut |_| {});
    assert_optimum("HS71 PGM", &sol, (&HS71_X, HS71_F), (1e-4, 1e-6));
    assert!(sol.iterations <= 100, "{} iterations", sol.iterations);
}

/// min ½ xᵀAx − bᵀx s.t. Σx = 1, A = H diag(1, 10, 100, 1000) H with H the
/// Householder reflection of (1, 2, 3, 4): a narrow valley oblique to every
/// axis, which no diagonal weighting straightens. x* and f* from the KKT
/// system solved by numpy.
fn rotated_valley() -> Analytic {
    Analytic {
        vars: (0..4).map(|j| var(&format!("x{j}"), 0.0)).collect(),
        cons: vec![con("sum", ConKind::Eq)],
        obj: minimize("f"),
        f: |x| {
            let v = [1.0, 2.0, 3.0, 4.0];
            let reflect = |y: &[f64]| -> Vec<f64> {
                let k = 2.0 * (0..4).map(|j| v[j] * y[j]).sum::<f64>() / 30.0;
                (0..4).map(|j| y[j] - k * v[j]).collect()
            };
            let hx = reflect(x);
            let d: Vec<f64> = [1.0, 10.0, 100.0, 1000.0]
                .iter()
                .zip(&hx)
                .map(|(l, y)| l * y)
                .collect();
            let ax = reflect(&d);
            let b = [1.0, -1.0, 2.0, 0.5];
            let f = (0..4).map(|j| 0.5 * x[j] * ax[j] - b[j] * x[j]).sum();
            (f, vec![x.iter().sum::<f64>() - 1.0])
        },
    }
}

#[test]
fn pgm_follows_a_narrow_valley() {
    // Along the projected gradient alone PGM zig-zags across the valley
    // with ever shorter steps: it stalled after 168 iterations with x off
    // by 3e-4. Conjugate directions take it down the valley (measured: 31
    // iterations, x within 7.5e-6).
    let x_star = [
        2.316_475_555_555_555_4,
        -0.575_567_407_407_407_3,
        -0.341_721_481_481_481_46,
        -0.399_186_666_666_666_2,
    ];
    let f_star = 1.815_867_037_037_066_6;
    let sol = optim::solve(&rotated_valley(), &settings(Method::Pgm), &mut |_| {});
    assert_optimum("valley PGM", &sol, (&x_star, f_star), (1e-4, 1e-8));
    assert!(sol.iterations <= 50, "{} iterations", sol.iterations);
    let sol = optim::solve(&rotated_valley(), &settings(Method::Sqp), &mut |_| {});
    assert_optimum("valley SQP", &sol, (&x_star, f_star), (1e-5, 1e-9));
}

#[test]
fn sqp_solves_hock_schittkowski_35() {
    let x_star = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    let sol = optim::solve(&hs035(), &settings(Method::Sqp), &mut |_| {});
    assert_optimum("HS35", &sol, (&x_star, 1.0 / 9.0), (1e-6, 1e-9));
}

#[test]
fn pgm_solves_hock_schittkowski_35() {
    // A first-order method: the objective to 1e-9, x to 1e-4.
    let x_star = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    let sol = optim::solve(&hs035(), &settings(Method::Pgm), &mut |_| {});
    assert_optimum("HS35 PGM", &sol, (&x_star, 1.0 / 9.0), (1e-4, 1e-9));
}

#[test]
fn sqp_solves_rosenbrock_in_the_unit_disk() {
    // The optimum on the circle, from the KKT conditions (2·x0·λ = −∂f/∂x0,
    // 2·x1·λ = −∂f/∂x1, x0² + x1² = 1) solved by Newton's method.
    let x_star = [0.786_415_154_168, 0.617_698_312_523];
    let sol = optim::solve(&rosenbrock_in_disk(), &settings(Method::Sqp), &mut |_| {});
    assert_optimum(
        "Rosenbrock",
        &sol,
        (&x_star, 0.045_674_808_720),
        (1e-6, 1e-6),
    );
}

#[test]
fn sqp_steps_out_of_an_inconsistent_linearization() {
    let sol = optim::solve(
        &inconsistent_first_linearization(),
        &settings(Method::Sqp),
        &mut |_| {},
    );
    assert_optimum("elastic", &sol, (&[1.5, 0.5], 2.75), (1e-6, 1e-6));
}

#[test]
fn a_variable_on_its_bound_meets_the_kkt_conditions() {
    // min 3·x0 + x1² s.t. x0 + x1 = 1, x0 ≥ 0: the optimum (0, 1) has x0 on
    // its bound, whose multiplier takes ∂L/∂x0 = 1. Fitting λ to all of ∇f
    // instead of the free x1 alone would leave 0.5 there at the exact optimum.
    let mut nlp = Analytic {
        vars: vec![var("x0", 0.5), var("x1", 0.5)],
        cons: vec![con("line", ConKind::Eq)],
        obj: minimize("f"),
        f: |x| (3.0 * x[0] + x[1] * x[1], vec![x[0] + x[1] - 1.0]),
    };
    nlp.vars[0].lower = 0.0;
    let sol = optim::solve(&nlp, &settings(Method::Sqp), &mut |_| {});
    assert_eq!(sol.message, "KKT conditions met");
    assert_optimum("bound", &sol, (&[0.0, 1.0], 1.0), (1e-9, 1e-9));
    let last = sol.history.last().map_or(f64::NAN, |h| h.optimality);
    assert!(last < 1e-6, "optimality {last:e}");
}

/// The gradient methods of this build besides SQP: SLSQP, and IPOPT with
/// the feature `ipopt`.
fn gradient_backends() -> Vec<Method> {
    let mut methods = vec![Method::Slsqp];
    if cfg!(feature = "ipopt") {
        methods.push(Method::Ipopt);
    }
    methods
}

/// Every method this build has.
fn all_methods() -> Vec<Method> {
    Method::ALL
        .into_iter()
        .filter(|m| m.unavailable().is_none())
        .collect()
}

/// COBYLA's settings: one evaluation is one of its iterations.
fn cobyla() -> Settings {
    Settings {
        max_iterations: 5000,
        ..settings(Method::Cobyla)
    }
}

#[test]
fn backends_solve_hock_schittkowski_71() {
    // Forward differences, as SQP: the objective to 1e-6, x to 1e-4
    // (measured: SLSQP 4 iterations / 25 simulations, f off by 6e-8; IPOPT
    // 7 / 45, f off by 1e-9).
    for m in gradient_backends() {
        let sol = optim::solve(&hs071(), &settings(m), &mut |_| {});
        let name = format!("HS71 {}", m.name());
        assert_optimum(&name, &sol, (&HS71_X, HS71_F), (1e-4, 1e-6));
        assert!(
            sol.iterations <= 20,
            "{name}: {} iterations",
            sol.iterations
        );
    }
    // Central differences and a 1e-6 optimality tolerance, as SQP's tight
    // case, with a looser objective (SQP's QP is exact on the bound x0 = 1;
    // SLSQP's stop within the sphere's band and IPOPT's barrier leave
    // up to 1e-8).
    for m in gradient_backends() {
        let tight = Settings {
            optimality_tolerance: 1e-6,
            fd: optim::FdKind::Central,
            ..settings(m)
        };
        let sol = optim::solve(&hs071(), &tight, &mut |_| {});
        let name = format!("HS71 central {}", m.name());
        assert_optimum(&name, &sol, (&HS71_X, HS71_F), (1e-5, 1e-7));
    }
}

#[test]
fn backends_solve_hock_schittkowski_35() {
    // SQP's tolerances for SLSQP; IPOPT stops at optimality 1e-5 a little
    // inside the active inequality (measured f off by 8e-9, x by 2e-6).
    let x_star = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    for m in gradient_backends() {
        let sol = optim::solve(&hs035(), &settings(m), &mut |_| {});
        let tol = if m == Method::Ipopt {
            (1e-5, 1e-7)
        } else {
            (1e-6, 1e-9)
        };
        assert_optimum(
            &format!("HS35 {}", m.name()),
            &sol,
            (&x_star, 1.0 / 9.0),
            tol,
        );
    }
}

#[test]
fn backends_solve_rosenbrock_in_the_unit_disk() {
    // x to 3e-6: SLSQP stops 0.7 tolerances outside the disk, which moves
    // x by 2.3e-6 along the valley (the objective is then below f*).
    let x_star = [0.786_415_154_168, 0.617_698_312_523];
    for m in gradient_backends() {
        let sol = optim::solve(&rosenbrock_in_disk(), &settings(m), &mut |_| {});
        assert_optimum(
            &format!("Rosenbrock {}", m.name()),
            &sol,
            (&x_star, 0.045_674_808_720),
            (3e-6, 1e-6),
        );
    }
}

#[test]
fn backends_find_the_kkt_point_with_two_active_inequalities() {
    for m in gradient_backends() {
        let sol = optim::solve(&two_active_inequalities(), &settings(m), &mut |_| {});
        assert_optimum(
            &format!("two active {}", m.name()),
            &sol,
            (&[1.0, 1.0], 1.0),
            (1e-5, 1e-5),
        );
    }
}

#[test]
fn backends_step_out_of_an_inconsistent_linearization() {
    for m in gradient_backends() {
        let sol = optim::solve(
            &inconsistent_first_linearization(),
            &settings(m),
            &mut |_| {},
        );
        assert_optimum(
            &format!("elastic {}", m.name()),
            &sol,
            (&[1.5, 0.5], 2.75),
            (1e-6, 1e-6),
        );
    }
}

#[test]
fn backends_follow_a_curved_constraint_with_a_tight_tolerance() {
    for m in gradient_backends() {
        let sol = optim::solve(&far_around_a_tight_circle(), &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        assert!(sol.max_violation <= 1.0, "{m:?}");
        assert!(
            (sol.x[0] - 1.0).abs() < 1e-6 && sol.x[1].abs() < 1e-4,
            "{m:?}: {:?}",
            sol.x
        );
        assert!(sol.iterations < 100, "{m:?}: {} iterations", sol.iterations);
    }
}

#[test]
fn backends_step_over_a_jump_that_spoils_a_forward_difference() {
    for m in gradient_backends() {
        let sol = optim::solve(&jump_beside_the_optimum(), &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        assert!(
            (sol.objective - 0.5).abs() < 1.5e-6,
            "{m:?}: {}",
            sol.objective
        );
        assert!(
            (sol.x[0] - 0.5).abs() < 1e-4 && (sol.x[1] - 0.5).abs() < 1e-4,
            "{m:?}: {:?}",
            sol.x
        );
    }
}

#[test]
fn backends_maximize_within_bounds() {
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
    for m in gradient_backends() {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        assert!(
            (sol.x[0] - 2.0).abs() < 1e-6 && (sol.x[1] + 1.0).abs() < 1e-4,
            "{m:?}: {:?}",
            sol.x
        );
        assert!(
            (sol.objective + 1.0).abs() < 1e-4,
            "{m:?}: {}",
            sol.objective
        );
    }
    let sol = optim::solve(&nlp, &cobyla(), &mut |_| {});
    assert!(
        (sol.x[0] - 2.0).abs() < 1e-6 && (sol.x[1] + 1.0).abs() < 1e-4,
        "cobyla: {:?} {}",
        sol.x,
        sol.message
    );
}

#[test]
fn backends_target_with_the_minimum_norm_change() {
    // Linear: x0 + x1 + x2 = 3, x0 − x1 = 0 from the origin gives (1, 1, 1);
    // nonlinear: x0² + x1² = 4, x0 = x1 from (1, 0.5) gives (√2, √2). The
    // equality bands of SLSQP and COBYLA leave a tenth of the 1e-6
    // tolerance.
    let linear = Analytic {
        vars: vec![var("x0", 0.0), var("x1", 0.0), var("x2", 0.0)],
        cons: vec![con("sum", ConKind::Eq), con("diff", ConKind::Eq)],
        obj: None,
        f: |x| (0.0, vec![x[0] + x[1] + x[2] - 3.0, x[0] - x[1]]),
    };
    let circle = Analytic {
        vars: vec![var("x0", 1.0), var("x1", 0.5)],
        cons: vec![con("circle", ConKind::Eq), con("diagonal", ConKind::Eq)],
        obj: None,
        f: |x| (0.0, vec![x[0] * x[0] + x[1] * x[1] - 4.0, x[0] - x[1]]),
    };
    for m in gradient_backends() {
        let sol = optim::solve(&linear, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        for x in &sol.x {
            assert!((x - 1.0).abs() < 1e-6, "{m:?}: {:?}", sol.x);
        }
        let sol = optim::solve(&circle, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        for x in &sol.x {
            assert!((x - 2f64.sqrt()).abs() < 1e-6, "{m:?}: {:?}", sol.x);
        }
    }
    let sol = optim::solve(&linear, &cobyla(), &mut |_| {});
    assert_eq!(sol.status, Status::Converged, "cobyla: {}", sol.message);
    for x in &sol.x {
        assert!((x - 1.0).abs() < 1e-5, "cobyla: {:?}", sol.x);
    }
}

#[test]
fn cobyla_reaches_the_analytic_optima_without_derivatives() {
    // Derivative-free, to its simplex size of 1e-6 (scaled): the objective
    // to 1e-6 and x to 1e-3 (measured: HS35 85 simulations, x off by
    // 6e-7; two active inequalities 40; Rosenbrock 776; HS71 140, x off
    // by 3e-4 along the sphere, where f is flat).
    let x35 = [4.0 / 3.0, 7.0 / 9.0, 4.0 / 9.0];
    let cases: [(&str, Analytic, &[f64], f64); 4] = [
        ("HS35", hs035(), &x35, 1.0 / 9.0),
        ("two active", two_active_inequalities(), &[1.0, 1.0], 1.0),
        (
            "Rosenbrock",
            rosenbrock_in_disk(),
            &[0.786_415_154_168, 0.617_698_312_523],
            0.045_674_808_720,
        ),
        ("HS71", hs071(), &HS71_X, HS71_F),
    ];
    for (name, nlp, x_star, f_star) in cases {
        let sol = optim::solve(&nlp, &cobyla(), &mut |_| {});
        assert_optimum(
            &format!("{name} cobyla"),
            &sol,
            (x_star, f_star),
            (1e-3, 1e-6),
        );
        assert_eq!(sol.iterations, sol.history.len());
        assert!(sol.evaluations <= sol.iterations + 1, "{name}");
    }
}

#[test]
fn every_method_reports_a_failing_start_as_a_status() {
    let nlp = Analytic {
        vars: vec![var("x0", 0.0)],
        cons: vec![],
        obj: None,
        f: |_| (f64::NAN, vec![]),
    };
    let nlp = FailsWhere(nlp, |_| true);
    for m in all_methods() {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::SimulationFailed, "{m:?}");
        assert!(sol.message.contains("cannot fly"), "{m:?}: {}", sol.message);
    }
}

#[test]
fn backends_step_back_from_points_that_cannot_be_flown() {
    // min x1² s.t. e^{5(x0 − 1.15)} = 1 from (0.9, 0.5), nothing flown
    // beyond x0 = 1.18: a full step can land there, and each solver must
    // back off from it (and never panic).
    let nlp = FailsWhere(
        Analytic {
            vars: vec![var("x0", 0.9), var("x1", 0.5)],
            cons: vec![con("exp", ConKind::Eq)],
            obj: minimize("f"),
            f: |x| (x[1] * x[1], vec![(5.0 * (x[0] - 1.15)).exp() - 1.0]),
        },
        |x| x[0] > 1.18,
    );
    for m in gradient_backends() {
        let sol = optim::solve(&nlp, &settings(m), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{m:?}: {}", sol.message);
        assert!((sol.x[0] - 1.15).abs() < 1e-6, "{m:?}: {:?}", sol.x);
        assert!(sol.x[1].abs() < 1e-2, "{m:?}: {:?}", sol.x);
    }
    let sol = optim::solve(&nlp, &cobyla(), &mut |_| {});
    assert!(sol.max_violation <= 1.0, "cobyla: {}", sol.message);
    assert!((sol.x[0] - 1.15).abs() < 1e-5, "cobyla: {:?}", sol.x);
}

/// A history as bits (NaN, an optimality not measured, equals itself).
fn bits(history: &[optim::Iteration]) -> Vec<[u64; 6]> {
    history
        .iter()
        .map(|h| {
            [
                h.iteration as u64,
                h.objective.to_bits(),
                h.max_violation.to_bits(),
                h.optimality.to_bits(),
                h.step.to_bits(),
                h.evaluations as u64,
            ]
        })
        .collect()
}

#[test]
fn backends_give_the_same_bits_on_one_thread_and_two() {
    // The finite differences run on the rayon pool; results are gathered
    // in index order, so the solve must not depend on the thread count.
    for m in all_methods() {
        let s = if m == Method::Cobyla {
            cobyla()
        } else {
            settings(m)
        };
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| optim::solve(&hs071(), &s, &mut |_| {}))
        };
        let (one, two) = (on(1), on(2));
        assert_eq!(one.x, two.x, "{m:?}");
        assert_eq!(one.evaluations, two.evaluations, "{m:?}");
        assert_eq!(bits(&one.history), bits(&two.history), "{m:?}");
    }
}

#[test]
fn every_method_logs_its_iterations_and_counts_its_simulations() {
    for m in all_methods() {
        let s = if m == Method::Cobyla {
            cobyla()
        } else {
            settings(m)
        };
        let mut seen = Vec::new();
        let sol = optim::solve(&hs035(), &s, &mut |it| seen.push(it.clone()));
        assert_eq!(bits(&seen), bits(&sol.history), "{m:?}");
        // The start and each iterate; a solve converged at an iterate took
        // one step fewer.
        let n = sol.history.len();
        assert!(
            sol.iterations == n || sol.iterations + 1 == n,
            "{m:?}: {} of {n}",
            sol.iterations
        );
        let evals: Vec<usize> = sol.history.iter().map(|h| h.evaluations).collect();
        assert!(evals.windows(2).all(|w| w[0] <= w[1]), "{m:?}: {evals:?}");
        assert!(sol.evaluations >= evals[evals.len() - 1], "{m:?}");
        for (k, h) in sol.history.iter().enumerate() {
            assert_eq!(h.iteration, k, "{m:?}");
        }
    }
}

#[test]
fn ipopt_without_its_feature_is_refused_by_name() {
    if cfg!(feature = "ipopt") {
        return;
    }
    let s = settings(Method::Ipopt);
    let why = s.validate().unwrap_err();
    assert!(why.contains("`--features ipopt`"), "{why}");
    let sol = optim::solve(&hs035(), &s, &mut |_| {});
    assert_eq!(sol.status, Status::SimulationFailed);
    assert_eq!(sol.message, why);
    assert_eq!(sol.evaluations, 0);
}
