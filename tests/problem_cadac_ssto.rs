//! CADAC's SSTO under its dynamic-pressure autothrottle: the fastest
//! burnout above 100 km by the three angles of attack of the seed's
//! schedule. Both methods converge to one optimum; the q limit holds where
//! the throttle can hold it; the Δv budget closes and is the rocket
//! equation's; the burnout orbit's elements agree with its energy.

mod common;

use post_opt::optim::Method;
use post_opt::state::Var;

const FILE: &str = "problems/cadac_ssto.toml";

#[test]
fn both_methods_find_the_fastest_burnout_above_100_km() {
    let nlp = common::nlp_of(FILE);
    let sqp = common::solve_converged(&nlp, Method::Sqp);
    let pgm = common::solve_converged(&nlp, Method::Pgm);
    assert!(
        (sqp.objective - pgm.objective).abs() < 0.05,
        "{} vs {}",
        sqp.objective,
        pgm.objective
    );
    // From the seed's 7815 m/s: a flatter pull-up gains 400 m/s.
    assert!(sqp.objective > 8200.0, "{}", sqp.objective);
    for s in [&sqp, &pgm] {
        assert!(s.c[0] <= 10.0 * 1e-3 + 1e-9, "altitude bound: {:?}", s.c);
        assert!((sqp.x[0] - s.x[0]).abs() < 0.2, "{:?} vs {:?}", sqp.x, s.x);
    }
}

#[test]
fn the_optimum_holds_q_flies_the_rocket_equation_and_reaches_its_orbit() {
    let nlp = common::nlp_of(FILE);
    let sol = common::solve_converged(&nlp, Method::Sqp);
    let run = nlp.run_at(&sol.x, true).unwrap();
    let q_max = 60_000.0;
    // Where the throttle is between its floor and the schedule's, the
    // limit is what sets it: q within 0.5 % of it (once the 2-s hold has
    // taken up what a dive at zero throttle left above the limit).
    let mut held = 0;
    let mut floor_t = f64::NEG_INFINITY;
    for p in &run.trajectory {
        let eta = p.values[Var::Throttle.index()];
        let t = p.values[Var::Time.index()];
        if eta <= 0.01 {
            floor_t = t;
        }
        if eta > 0.01 && eta < 0.89 && p.phase < 2 && t > floor_t + 4.0 {
            let q = p.values[Var::DynamicPressure.index()];
            assert!(
                (q / q_max - 1.0).abs() < 5e-3,
                "t = {}: q {q} at throttle {eta}",
                p.values[Var::Time.index()]
            );
            held += 1;
        }
    }
    assert!(held > 20, "the limit barely throttles ({held} points)");
    // Where the vehicle dives with the throttle at 0 the run says so.
    assert!(run.warnings().any(|w| w.contains("cannot hold it")));

    let first = &run.trajectory[0];
    let end = run.final_state().unwrap();
    // The ideal Δv is the rocket equation's whatever the throttle did (to
    // the trapezoid rule's error over 1-s steps).
    let g0 = 9.80665;
    let rocket = 406.9 * g0 * ((9890.0f64 + 86_000.0) / 9890.0).ln();
    let ideal = end.get(Var::IdealDeltaV);
    assert!((ideal / rocket - 1.0).abs() < 1e-4, "{ideal} vs {rocket}");
    let losses: f64 = [
        Var::GravityLoss,
        Var::DragLoss,
        Var::SteeringLoss,
        Var::BackPressureLoss,
    ]
    .iter()
    .map(|v| end.get(*v))
    .sum();
    let gain = end.get(Var::VelocityInertialNorm) - first.values[Var::VelocityInertialNorm.index()];
    assert!(
        (ideal - losses - gain).abs() < 5e-3 * gain,
        "ideal {ideal} − losses {losses} ≠ gain {gain}"
    );
    // The burnout orbit: vis-viva's semi-major axis, and perigee/apogee
    // from a and e.
    let mu = 3.986012e14;
    let r = end.get(Var::Radius);
    let v = end.get(Var::VelocityInertialNorm);
    let a = end.get(Var::SemiMajorAxis);
    assert!((a / (1.0 / (2.0 / r - v * v / mu)) - 1.0).abs() < 1e-9);
    let e = end.get(Var::Eccentricity);
    let req = 6_378_165.856_8;
    assert!((end.get(Var::PerigeeAltitude) - (a * (1.0 - e) - req)).abs() < 1e-3);
    assert!((end.get(Var::ApogeeAltitude) - (a * (1.0 + e) - req)).abs() < 1e-3);
    // Faster than circular at burnout: an orbit with its perigee up.
    assert!(end.get(Var::CircularSpeedError) > 0.0);
}
