//! A Pegasus-class air-launched three-stage solid: it starts at the
//! carrier's airspeed and altitude (planet-relative, flying forwards
//! through the air), both methods find one payload to a 400 km circular
//! orbit under the 55 kPa limit, the coast ends at the apogee, the fairing
//! leaves exactly its mass, and the Δv budget closes.

mod common;

use post_opt::optim::Method;
use post_opt::state::Var;

const FILE: &str = "problems/air_launch_solid.toml";

#[test]
fn it_is_dropped_at_the_carriers_airspeed_flying_forwards() {
    let run = common::fly(common::load(FILE), true);
    let p0 = &run.trajectory[0];
    assert!((p0.values[Var::VelocityPlanetNorm.index()] - 236.0).abs() < 1e-9);
    assert!((p0.values[Var::Altitude.index()] - 11_900.0).abs() < 1e-6);
    assert!(p0.values[Var::AlphaDeg.index()].abs() < 1e-9);
    // East at 28°: the planet adds ≈ 409 m/s.
    let vi = p0.values[Var::VelocityInertialNorm.index()];
    assert!((vi - 236.0 - 409.0).abs() < 5.0, "{vi}");
    assert_eq!(
        run.warnings().count(),
        0,
        "{:?}",
        run.warnings().collect::<Vec<_>>()
    );
}

#[test]
fn both_methods_carry_one_payload_to_the_orbit_under_the_q_limit() {
    let nlp = common::nlp_of(FILE);
    let sqp = common::solve_converged(&nlp, Method::Sqp);
    let pgm = common::solve_converged(&nlp, Method::Pgm);
    assert!(
        (sqp.x[0] - pgm.x[0]).abs() < 0.5,
        "{} vs {}",
        sqp.x[0],
        pgm.x[0]
    );
    assert!((350.0..500.0).contains(&sqp.x[0]), "{}", sqp.x[0]);

    let run = nlp.run_at(&sqp.x, true).unwrap();
    let end = run.final_state().unwrap();
    let req = 6_378_165.856_8;
    for (v, want, tol) in [
        (Var::PerigeeAltitude, 400e3, 150.0),
        (Var::ApogeeAltitude, 400e3, 150.0),
        (Var::Eccentricity, 0.0, 2e-5),
    ] {
        assert!(
            (end.get(v) - want).abs() < tol,
            "{}: {}",
            v.key(),
            end.get(v)
        );
    }
    assert!((end.get(Var::Radius) - req - 400e3).abs() < 10.0);
    // The third stage burns out dry with the payload.
    assert!((end.get(Var::Mass) - 277.0 - sqp.x[0]).abs() < 1e-6);
    // The limit holds along the flight (to the 50 Pa tolerance).
    let max_q = run
        .trajectory
        .iter()
        .map(|p| p.values[Var::DynamicPressure.index()])
        .fold(0.0, f64::max);
    assert!(max_q < 55_050.0, "{max_q}");

    // The coast ends at the apogee, and drops exactly the fairing.
    let coast = run.phase_end("coast2").unwrap();
    assert!(coast.get(Var::FlightPathInertial).abs() < 1e-9);
    let burnout2 = run.phase_end("stage2_burn").unwrap();
    let i = run.phases.iter().position(|p| p.name == "coast2").unwrap();
    let first = run.trajectory.iter().find(|p| p.phase == i).unwrap();
    assert!((burnout2.get(Var::Mass) - first.values[Var::Mass.index()] - 170.0).abs() < 1e-9);

    let losses: f64 = [
        Var::GravityLoss,
        Var::DragLoss,
        Var::SteeringLoss,
        Var::BackPressureLoss,
    ]
    .iter()
    .map(|v| end.get(*v))
    .sum();
    let gain = end.get(Var::VelocityInertialNorm)
        - run.trajectory[0].values[Var::VelocityInertialNorm.index()];
    let ideal = end.get(Var::IdealDeltaV);
    assert!(
        (ideal - losses - gain).abs() < 5e-3 * gain,
        "{ideal} {losses} {gain}"
    );
    // The three motors' rocket equations, summed.
    let g0 = 9.80665;
    let stack = 1369.0 + 15_014.0 + 576.0 + 3925.0 + 277.0 + 770.0 + sqp.x[0];
    let s2 = 576.0 + 3925.0 + 277.0 + 770.0 + sqp.x[0];
    let s3 = 277.0 + 770.0 + sqp.x[0];
    let rocket = g0
        * (295.0 * (stack / (stack - 15_014.0)).ln()
            + 289.0 * (s2 / (s2 - 3925.0)).ln()
            + 287.0 * (s3 / (s3 - 770.0)).ln());
    assert!((ideal / rocket - 1.0).abs() < 1e-4, "{ideal} vs {rocket}");
}
