//! The Δv budget: the ideal Δv (the rocket equation's) and the gravity,
//! drag, steering and back-pressure losses, integrated over the flight. It
//! closes: ideal − losses = the gain in inertial speed, within 0.5 %.

mod common;

use post_opt::state::Var;

/// (ideal, sum of losses, gain in inertial speed) of a problem file.
fn budget(path: &str) -> (f64, f64, f64) {
    let run = common::fly(common::load(path), true);
    let first = &run.trajectory[0];
    let end = run.final_state().unwrap();
    let ideal = end.get(Var::IdealDeltaV);
    let losses = [
        Var::GravityLoss,
        Var::DragLoss,
        Var::SteeringLoss,
        Var::BackPressureLoss,
    ]
    .iter()
    .map(|v| end.get(*v))
    .sum::<f64>();
    let gain = end.get(Var::VelocityInertialNorm) - first.values[Var::VelocityInertialNorm.index()];
    (ideal, losses, gain)
}

#[test]
fn the_budget_closes_on_every_launcher_of_the_library() {
    for path in [
        "problems/shuttle_ascent.toml",
        "problems/vls_alfa.toml",
        "problems/gravity_turn.toml",
        "docs/example.toml",
    ] {
        let (ideal, losses, gain) = budget(path);
        let miss = ideal - losses - gain;
        assert!(
            miss.abs() < 5e-3 * gain,
            "{path}: ideal {ideal} − losses {losses} − gain {gain} = {miss}"
        );
        assert!(losses > 0.0 && ideal > gain, "{path}");
    }
}

#[test]
fn in_vacuum_with_uniform_gravity_the_budget_is_the_rocket_equation() {
    // MITRE's vertical ascent: 3 MN, Isp 300 s, 300 t → 55.3 t in 240 s,
    // uniform g: ideal = Isp·g0·ln(m0/m1), gravity loss = g·t, nothing else.
    let (ideal, losses, gain) = budget("problems/mitre_vertical_ascent.toml");
    let g0 = 9.80665;
    let mdot = 3.0e6 / (300.0 * g0);
    let m1 = 300_000.0 - mdot * 240.0;
    let rocket = 300.0 * g0 * (300_000.0f64 / m1).ln();
    assert!((ideal / rocket - 1.0).abs() < 1e-4, "{ideal} vs {rocket}");
    let run = common::fly(common::load("problems/mitre_vertical_ascent.toml"), false);
    let end = run.final_state().unwrap();
    assert!((end.get(Var::GravityLoss) - g0 * 240.0).abs() < 1e-6);
    assert_eq!(end.get(Var::DragLoss), 0.0);
    assert!(
        end.get(Var::SteeringLoss).abs() < 1e-9,
        "{}",
        end.get(Var::SteeringLoss)
    );
    assert!((ideal - losses - gain).abs() < 1e-4 * gain);
}
