//! The dynamic-pressure autothrottle: `max_dynamic_pressure_pa` throttles
//! back to hold q at its limit, alone or with the acceleration limit (the
//! tighter wins), its onset located like a table breakpoint.

mod common;

use post_opt::state::Var;

/// The guide's example with a q limit in the gravity turn; `accel` keeps or
/// removes its 45 m/s² acceleration limit.
fn example(q_max: f64, accel: bool) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let line = "max_sensed_acceleration_mps2 = 45.0   # autothrottle: at most 4.6 g";
    assert!(text.contains(line));
    let limits = if accel {
        format!("max_sensed_acceleration_mps2 = 45.0\nmax_dynamic_pressure_pa = {q_max}")
    } else {
        format!("max_dynamic_pressure_pa = {q_max}")
    };
    text.replace(line, &limits)
}

struct Point {
    t: f64,
    q: f64,
    throttle: f64,
    accel: f64,
}

fn gravity_turn(text: &str) -> Vec<Point> {
    let run = common::fly(common::parse(text).0, true);
    assert_eq!(run.status, post_opt::RunStatus::Completed);
    let i = run
        .phases
        .iter()
        .position(|p| p.name == "gravity_turn")
        .unwrap();
    run.trajectory
        .iter()
        .filter(|p| p.phase == i)
        .map(|p| Point {
            t: p.values[Var::Time.index()],
            q: p.values[Var::DynamicPressure.index()],
            throttle: p.values[Var::Throttle.index()],
            accel: p.values[Var::SensedAcceleration.index()],
        })
        .collect()
}

#[test]
fn q_is_held_at_its_limit_while_the_throttle_is_back() {
    for q_max in [35_000.0, 40_000.0] {
        let pts = gravity_turn(&example(q_max, false));
        let held: Vec<&Point> = pts.iter().filter(|p| p.throttle < 1.0 - 1e-9).collect();
        assert!(held.len() >= 5, "{q_max}: {} throttled points", held.len());
        for p in &held {
            assert!(
                (p.q / q_max - 1.0).abs() < 5e-3,
                "{q_max}: q = {} at t = {}",
                p.q,
                p.t
            );
        }
        // Nowhere above the limit by more than the hold's tolerance.
        let q_top = pts.iter().map(|p| p.q).fold(0.0, f64::max);
        assert!(q_top < q_max * 1.005, "{q_top}");
        // The onset is located: a recorded point sits on the limit where
        // the throttle starts to come back.
        let first = held[0];
        assert!(
            (first.q / q_max - 1.0).abs() < 1e-6,
            "onset at q = {}",
            first.q
        );
        // Without the limit the flight goes well above it.
        let free = gravity_turn(&example(1e9, false));
        assert!(free.iter().map(|p| p.q).fold(0.0, f64::max) > 1.1 * q_max);
    }
}

#[test]
fn with_the_acceleration_limit_the_tighter_one_wins() {
    let both = gravity_turn(&example(40_000.0, true));
    let q_only = gravity_turn(&example(40_000.0, false));
    // Both limits are met throughout, and each binds somewhere.
    assert!(
        both.iter()
            .all(|p| p.q < 40_000.0 * 1.005 && p.accel < 45.0 * (1.0 + 1e-6))
    );
    assert!(
        both.iter()
            .any(|p| p.throttle < 0.999 && (p.q / 40_000.0 - 1.0).abs() < 5e-3)
    );
    assert!(
        both.iter()
            .any(|p| p.throttle < 0.999 && (p.accel / 45.0 - 1.0).abs() < 1e-6)
    );
    // Without the acceleration limit the end of the burn is over 45 m/s².
    assert!(q_only.iter().any(|p| p.accel > 50.0));
}
