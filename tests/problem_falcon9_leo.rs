//! A Falcon-9-class launcher's largest payload to a 200 km circular orbit
//! at 51.6°: both methods converge to one payload; the orbit elements at
//! injection are the target's; the max-q bucket holds 32 kPa; the fairing
//! leaves, exactly its mass, where the heat flux reaches 1,135 W/m²; the Δv
//! budget closes; and polynomial pitch programs for the upper stage carry
//! the same payload as its linear-tangent law, to the solver's tolerance.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Method;
use post_opt::state::Var;

const FILE: &str = "problems/falcon9_leo.toml";

#[test]
fn both_methods_carry_the_same_payload_to_the_target_orbit() {
    let nlp = common::nlp_of(FILE);
    let sqp = common::solve_converged(&nlp, Method::Sqp);
    let pgm = common::solve_converged(&nlp, Method::Pgm);
    // x[0] is the payload.
    assert!(
        (sqp.x[0] - pgm.x[0]).abs() < 5.0,
        "{} vs {}",
        sqp.x[0],
        pgm.x[0]
    );
    assert!((20_000.0..30_000.0).contains(&sqp.x[0]), "{}", sqp.x[0]);

    let run = nlp.run_at(&sqp.x, false).unwrap();
    let end = run.final_state().unwrap();
    // The tolerances (10 m in radius, 0.05 m/s from circular, 0.01° of
    // climb) leave the orbit up to ~100 m from a circle.
    let req = 6_378_165.856_8;
    for (v, want, tol) in [
        (Var::PerigeeAltitude, 200e3, 150.0),
        (Var::ApogeeAltitude, 200e3, 150.0),
        (Var::SemiMajorAxis, req + 200e3, 150.0),
        (Var::Eccentricity, 0.0, 2e-5),
    ] {
        assert!(
            (end.get(v) - want).abs() < tol,
            "{}: {}",
            v.key(),
            end.get(v)
        );
    }
    assert!((end.display(Var::Inclination) - 51.6).abs() < 0.02);
    // Burnt out with the payload and the dry stage, fairing gone.
    assert!((end.get(Var::Mass) - (3900.0 + sqp.x[0])).abs() < 1e-6);
}

#[test]
fn the_bucket_holds_max_q_and_the_fairing_goes_at_its_heat_flux() {
    let nlp = common::nlp_of(FILE);
    let sol = common::solve_converged(&nlp, Method::Sqp);
    let run = nlp.run_at(&sol.x, true).unwrap();
    let bucket: Vec<_> = run
        .trajectory
        .iter()
        .filter(|p| p.phase <= 2 && p.values[Var::Throttle.index()] < 0.999)
        .collect();
    assert!(bucket.len() > 3, "no throttle bucket");
    for p in &bucket {
        let q = p.values[Var::DynamicPressure.index()];
        assert!((q / 32_000.0 - 1.0).abs() < 5e-3, "q {q}");
    }
    let max_q = run
        .trajectory
        .iter()
        .map(|p| p.values[Var::DynamicPressure.index()])
        .fold(0.0, f64::max);
    assert!(max_q < 32_000.0 * 1.005, "{max_q}");

    let i = run
        .phases
        .iter()
        .position(|p| p.name == "upper_burn")
        .unwrap();
    let before = &run.phases[i - 1].end;
    let after = run.trajectory.iter().find(|p| p.phase == i).unwrap();
    assert!((before.get(Var::HeatFluxFreeMolecular) - 1135.0).abs() < 1e-6);
    assert!((before.get(Var::Mass) - after.values[Var::Mass.index()] - 1900.0).abs() < 1e-9);

    let first = &run.trajectory[0];
    let end = run.final_state().unwrap();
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
    let ideal = end.get(Var::IdealDeltaV);
    assert!(
        (ideal - losses - gain).abs() < 5e-3 * gain,
        "{ideal} {losses} {gain}"
    );
}

/// The problem with the upper stage's linear-tangent law replaced by a
/// polynomial pitch program of `terms` coefficients in the launch frame.
fn polynomial(terms: usize) -> SimNlp {
    let text = std::fs::read_to_string(common::repo(FILE)).unwrap();
    let law = "steering = { pitch = { a = 0.25, b = -0.0009 } }";
    let vars = "[[optimize.variable]]\npath = \"phase.upper_burn.steering.pitch.a\"\ntypical = 0.1\n\n\
                [[optimize.variable]]\npath = \"phase.upper_burn.steering.pitch.b\"\ntypical = 0.001\n";
    assert!(
        text.contains(law) && text.contains(vars),
        "the file's tangent law moved"
    );
    let typical = [5.0, 0.01, 1e-4, 1e-7];
    let new_vars: String = (0..terms)
        .map(|k| {
            format!(
                "[[optimize.variable]]\npath = \"phase.upper_burn.steering.pitch.c{k}\"\ntypical = {}\n\n",
                typical[k]
            )
        })
        .collect();
    let text = text
        .replace(
            law,
            "steering = { reference = \"launch\", pitch = { variable = \"time_since_phase_s\", c0 = -75.0, c1 = -0.1 } }",
        )
        .replace(vars, &new_vars);
    let (_, file) = common::parse(&text);
    SimNlp::new("poly.toml", &text, &file).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn polynomial_pitch_programs_carry_the_payload_of_the_tangent_law() {
    let tangent = common::solve_converged(&common::nlp_of(FILE), Method::Sqp).x[0];
    for terms in [2, 4] {
        let poly = common::solve_converged(&polynomial(terms), Method::Sqp).x[0];
        assert!(
            (poly - tangent).abs() < 5.0,
            "{terms} coefficients: {poly} kg vs the tangent law's {tangent} kg"
        );
    }
}
