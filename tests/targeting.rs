//! Targeting (no objective) takes the smallest scaled change of the
//! variables that meets the constraints, ½‖Δu‖² with Δu in units of each
//! variable's `typical`, and reports that value as its objective: not merely
//! the first point that meets them.

mod common;

use post_opt::optim::{
    self, ConInfo, ConKind, Eval, EvalError, Method, Nlp, ObjInfo, Settings, Status, VarInfo,
};

struct Targets {
    vars: Vec<VarInfo>,
    cons: Vec<ConInfo>,
    c: fn(&[f64]) -> Vec<f64>,
}

impl Nlp for Targets {
    fn variables(&self) -> &[VarInfo] {
        &self.vars
    }
    fn constraints(&self) -> &[ConInfo] {
        &self.cons
    }
    fn objective(&self) -> Option<&ObjInfo> {
        None
    }
    fn eval(&self, x: &[f64]) -> Result<Eval, EvalError> {
        Ok(Eval {
            f: 0.0,
            c: (self.c)(x),
        })
    }
}

fn var(initial: f64, typical: f64) -> VarInfo {
    VarInfo {
        name: format!("x{initial}"),
        initial,
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        typical,
    }
}

fn con(kind: ConKind) -> ConInfo {
    ConInfo {
        name: "c".into(),
        kind,
        scale: 1e-6,
    }
}

/// Every gradient method this build has.
fn gradient_methods() -> Vec<Method> {
    Method::ALL
        .into_iter()
        .filter(|m| m.unavailable().is_none() && *m != Method::Cobyla)
        .collect()
}

fn settings(method: Method) -> Settings {
    Settings {
        method,
        max_iterations: 100,
        optimality_tolerance: 1e-6,
        ..Settings::default()
    }
}

/// ½‖(x − x0)/typical‖².
fn change(x: &[f64], nlp: &Targets) -> f64 {
    0.5 * x
        .iter()
        .zip(&nlp.vars)
        .map(|(x, v)| ((x - v.initial) / v.typical).powi(2))
        .sum::<f64>()
}

#[test]
fn linear_targets_take_the_pseudo_inverse_step_in_scaled_units() {
    // A x = b with A = [[1, 2, 3], [0, 1, −1]], b = (4, 1); x0 = (1, −1, 2),
    // typical (1, 2, 0.5). In û = x/t: (A T) û = b, and the step is
    // Δû = (AT)ᵀ ((AT)(AT)ᵀ)⁻¹ (b − A x0).
    let nlp = Targets {
        vars: vec![var(1.0, 1.0), var(-1.0, 2.0), var(2.0, 0.5)],
        cons: vec![con(ConKind::Eq), con(ConKind::Eq)],
        c: |x| vec![x[0] + 2.0 * x[1] + 3.0 * x[2] - 4.0, x[1] - x[2] - 1.0],
    };
    let t = [1.0, 2.0, 0.5];
    let at = [[1.0, 4.0, 1.5], [0.0, 2.0, -0.5]];
    let r = [4.0 - (1.0 - 2.0 + 6.0), 1.0 - (-1.0 - 2.0)];
    let m = |i: usize, j: usize| (0..3).map(|k| at[i][k] * at[j][k]).sum::<f64>();
    let det = m(0, 0) * m(1, 1) - m(0, 1) * m(1, 0);
    let y = [
        (m(1, 1) * r[0] - m(0, 1) * r[1]) / det,
        (m(0, 0) * r[1] - m(1, 0) * r[0]) / det,
    ];
    let want: Vec<f64> = (0..3)
        .map(|k| nlp.vars[k].initial + t[k] * (at[0][k] * y[0] + at[1][k] * y[1]))
        .collect();
    for method in gradient_methods() {
        let sol = optim::solve(&nlp, &settings(method), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        for (x, w) in sol.x.iter().zip(&want) {
            assert!((x - w).abs() < 1e-7, "{method:?}: {:?} vs {want:?}", sol.x);
        }
        let half_norm = change(&want, &nlp);
        // (SLSQP meets equalities within a tenth of their tolerance.)
        assert!(
            (sol.objective - half_norm).abs() < 1e-6,
            "{method:?}: objective {} vs ½‖Δu‖² {half_norm}",
            sol.objective
        );
    }
}

/// The point of x1·x2 = 1 nearest (2, 0), by Newton on the distance's
/// derivative along x2 = 1/x1 (independent of the solvers).
fn nearest_on_hyperbola() -> (f64, f64) {
    // d/dt [(t − 2)² + t⁻²] = 2(t − 2) − 2 t⁻³ = 0.
    let mut t: f64 = 2.0;
    for _ in 0..50 {
        let g = (t - 2.0) - t.powi(-3);
        let h = 1.0 + 3.0 * t.powi(-4);
        t -= g / h;
    }
    (t, 1.0 / t)
}

/// x1·x2 = 1 from (2, 0). The minimum-norm Newton step lands on (2, 0.5),
/// which meets the target with ½‖Δu‖² = 0.125; the nearest point is at
/// 0.1184.
fn hyperbola(kind: ConKind) -> Targets {
    Targets {
        vars: vec![var(2.0, 1.0), var(0.0, 1.0)],
        cons: vec![con(kind)],
        c: |x| vec![1.0 - x[0] * x[1]],
    }
}

#[test]
fn a_curved_target_is_met_at_the_nearest_point_not_the_first_one_reached() {
    let (t1, t2) = nearest_on_hyperbola();
    let nlp = hyperbola(ConKind::Eq);
    let best = change(&[t1, t2], &nlp);
    assert!((best - 0.1184).abs() < 1e-4, "{best}");
    for method in gradient_methods() {
        let mut log = Vec::new();
        let sol = optim::solve(&nlp, &settings(method), &mut |it| log.push(it.clone()));
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        // The reported point is the best one flown within the tolerance: a
        // miss of up to 1e-6 buys λ·1e-6 ≈ 2.3e-7 of change, which pays for
        // a slide along the curve of up to √(2·2.3e-7) ≈ 7e-4.
        assert!(
            (sol.x[0] - t1).abs() < 1e-3 && (sol.x[1] - t2).abs() < 1e-3,
            "{method:?}: {:?} vs ({t1}, {t2})",
            sol.x
        );
        // (A miss inside the tolerance buys up to λ·1e-6 of change.)
        assert!(
            (sol.objective - best).abs() < 1e-6,
            "{method:?}: {}",
            sol.objective
        );
        // The log shows the targeting objective, 0 only at the start.
        assert_eq!(log[0].objective, 0.0);
        assert!(log[1..].iter().all(|it| it.objective > 0.04), "{log:?}");
        assert!(sol.max_violation <= 1.0);
    }
}

#[test]
fn an_active_inequality_target_is_met_at_the_nearest_point_and_an_inactive_one_costs_nothing() {
    let (t1, t2) = nearest_on_hyperbola();
    // x1·x2 ≥ 1: active, the same answer as the equality.
    let nlp = hyperbola(ConKind::Ineq);
    for method in gradient_methods() {
        let sol = optim::solve(&nlp, &settings(method), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        // Along the curve the change is flat to first order: the point
        // is known to the root of the tolerance, the change much better.
        assert!(
            (sol.x[0] - t1).abs() < 1e-4 && (sol.x[1] - t2).abs() < 1e-4,
            "{method:?}: {:?}",
            sol.x
        );
        // (A violation inside the tolerance buys up to λ·1e-6 of change.)
        let best = change(&[t1, t2], &nlp);
        assert!(
            (sol.objective - best).abs() < 1e-6,
            "{method:?}: {}",
            sol.objective
        );
    }
    // x1·x2 ≤ 1 holds at the start: nothing moves.
    let nlp = Targets {
        c: |x| vec![x[0] * x[1] - 1.0],
        ..hyperbola(ConKind::Ineq)
    };
    for method in gradient_methods() {
        let sol = optim::solve(&nlp, &settings(method), &mut |_| {});
        assert_eq!(sol.status, Status::Converged, "{method:?}: {}", sol.message);
        assert_eq!(sol.x, vec![2.0, 0.0], "{method:?}");
        assert_eq!(sol.objective, 0.0);
    }
}

/// problems/gravity_turn.toml with the kick's duration as a fourth
/// variable: three targets, four variables, a curve of solutions. The
/// first feasible point SQP reached before targeting minimized the change
/// had ½‖Δu‖² = 1.81 (the kick shortened by 0.9 s); the smallest change
/// keeps the kick and turns the azimuth: 1.4045 by every method, each
/// within what the targets' tolerances buy of the other.
#[test]
fn an_underdetermined_launcher_is_targeted_with_the_smallest_change() {
    let text = std::fs::read_to_string(common::repo("problems/gravity_turn.toml"))
        .unwrap()
        .replace(
            "[[optimize.variable]]\npath = \"launch.azimuth_deg\"",
            "[[optimize.variable]]\npath = \"phase.kick.end[0].value\"\ntypical = 1.0\n\n\
             [[optimize.variable]]\npath = \"launch.azimuth_deg\"",
        );
    let (_, file) = common::parse(&text);
    let nlp = post_opt::nlp::SimNlp::new("t.toml", &text, &file).unwrap();
    assert_eq!(nlp.variables().len(), 4);
    let mut found = Vec::new();
    for method in gradient_methods() {
        let sol = common::solve_converged(&nlp, method);
        assert!(sol.max_violation <= 1.0, "{method:?}");
        assert!(
            sol.objective > 1.40 && sol.objective < 1.41,
            "{method:?}: {}",
            sol.objective
        );
        // The kick stays within 0.01 s of its 4 s.
        assert!((sol.x[2] - 4.0).abs() < 0.01, "{method:?}: {:?}", sol.x);
        found.push(sol.objective);
    }
    for f in &found {
        assert!((f - found[0]).abs() < 1e-3, "{found:?}");
    }
}
