//! SQP on the shuttle ascent from the POST pitch rates: maximize burnout
//! speed at 50 nmi altitude and zero flight-path angle (the issue's
//! acceptance: converged, altitude within 1 m, flight-path angle within
//! 1e-3 deg, speed ≥ 7,882.5 m/s, ≤ 15 iterations, ≤ 200 simulations).
//! Also: both methods from a cold start (rates halved), and the result is
//! bitwise identical with 1 and 2 threads.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Nlp, Status};
use post_opt::problem::build::parse_toml;
use post_opt::state::Var;

fn shuttle() -> SimNlp {
    common::nlp_of("problems/shuttle_ascent.toml")
}

#[test]
fn sqp_solves_the_shuttle_ascent() {
    let nlp = shuttle();
    let sol = optim::solve(&nlp, &nlp.settings, &mut |_| {});
    assert_eq!(sol.status, Status::Converged, "{}", sol.message);
    assert!(sol.iterations <= 15, "{} iterations", sol.iterations);
    assert!(sol.evaluations <= 200, "{} simulations", sol.evaluations);
    let run = nlp.run_at(&sol.x, false).unwrap();
    let end = run.final_state().unwrap();
    assert!(
        (end.get(Var::Altitude) - 92_599.764).abs() < 1.0,
        "altitude {}",
        end.get(Var::Altitude)
    );
    assert!(end.display(Var::FlightPathInertial).abs() < 1e-3);
    let v = end.get(Var::VelocityInertialNorm);
    assert!(v >= 7_882.5, "burnout speed {v}");
    assert!((v - sol.objective).abs() < 1e-9);
    // The optimum is better than POST's own pitch rates (7,879.8 m/s here).
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    let v0 = nlp
        .run_at(&x0, false)
        .unwrap()
        .final_state()
        .unwrap()
        .get(Var::VelocityInertialNorm);
    assert!(v > v0 + 3.0, "{v} vs start {v0}");
}

/// The shuttle problem with all eight pitch rates at half POST's values.
fn cold_start() -> SimNlp {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let (_, mut file) = parse_toml("shuttle_ascent.toml", &text).unwrap();
    for ph in &mut file.phases {
        if let Some(p) = ph.steering.as_mut().and_then(|s| s.pitch.as_mut()) {
            p.c1 = p.c1.map(|c| c * 0.5);
        }
    }
    SimNlp::new("shuttle_ascent.toml", "", &file).unwrap()
}

#[test]
fn sqp_converges_from_a_cold_start() {
    let nlp = cold_start();
    let sol = optim::solve(&nlp, &nlp.settings, &mut |_| {});
    assert_eq!(sol.status, Status::Converged, "{}", sol.message);
    assert!(sol.objective >= 7_882.5, "{}", sol.objective);
    println!(
        "cold start: {} iterations, {} simulations, {:.3} m/s",
        sol.iterations, sol.evaluations, sol.objective
    );
}

#[test]
fn pgm_converges_from_a_cold_start() {
    // A trial of a PGM under development (uncapped restoration) flew the
    // vehicle back into the atmosphere, where the located autothrottle
    // chattered for minutes (tests/run_status.rs); this start finds such
    // regions.
    let nlp = cold_start();
    let sol = common::solve_converged(&nlp, Method::Pgm);
    assert!(sol.max_violation <= 1.0, "violation {}", sol.max_violation);
    assert!(sol.objective >= 7_882.5, "{}", sol.objective);
    println!(
        "pgm cold start: {} iterations, {} simulations, {:.3} m/s",
        sol.iterations, sol.evaluations, sol.objective
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let nlp = shuttle();
    let mut settings = nlp.settings.clone();
    settings.max_iterations = 3;
    let solve_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| optim::solve(&nlp, &settings, &mut |_| {}))
    };
    let one = solve_with(1);
    let two = solve_with(2);
    assert_eq!(one.evaluations, two.evaluations);
    for (a, b) in one.x.iter().zip(&two.x) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
    assert_eq!(one.objective.to_bits(), two.objective.to_bits());
}

/// PGM (POST's method) from POST's pitch rates converges to within 0.5 m/s
/// of the SQP optimum (the acceptance), and SQP's is within 1e-3
/// m/s of it or better.
#[test]
fn pgm_converges_near_the_sqp_optimum() {
    let nlp = shuttle();
    let sqp = optim::solve(&nlp, &nlp.settings, &mut |_| {});
    let pgm = common::solve_converged(&nlp, Method::Pgm);
    assert!(pgm.max_violation <= 1.0, "violation {}", pgm.max_violation);
    assert!(
        (pgm.objective - sqp.objective).abs() < 0.5,
        "pgm {} vs sqp {}",
        pgm.objective,
        sqp.objective
    );
    assert!(sqp.objective >= pgm.objective - 1e-3);
    println!(
        "pgm: {} iterations, {} simulations, {:.3} m/s",
        pgm.iterations, pgm.evaluations, pgm.objective
    );
}

/// Every gradient method of this build (SQP, PGM, SLSQP, and IPOPT with
/// its feature) converges from POST's rates and from the cold start to
/// within 0.01 m/s of the best point any of them reports, within the
/// tolerances. PGM along the plain projected gradient stopped by POST's
/// rule 0.012 and 0.011 m/s below it.
#[test]
fn every_gradient_method_ends_within_a_hundredth_of_the_best() {
    for (start, nlp) in [("POST's rates", shuttle()), ("cold start", cold_start())] {
        let sols: Vec<_> = Method::ALL
            .into_iter()
            .filter(|m| *m != Method::Cobyla && m.unavailable().is_none())
            .map(|m| (m, common::solve_converged(&nlp, m)))
            .collect();
        assert!(sols.len() >= 3);
        let best = sols
            .iter()
            .map(|(_, s)| s.objective)
            .fold(f64::MIN, f64::max);
        for (m, s) in &sols {
            assert!(
                s.max_violation <= 1.0,
                "{start}: {} violation {}",
                m.name(),
                s.max_violation
            );
            assert!(
                best - s.objective <= 0.01,
                "{start}: {} ends at {:.4} m/s, {:.4} below the best {best:.4}",
                m.name(),
                s.objective,
                best - s.objective
            );
            println!(
                "{start}: {} {} iterations, {} simulations, {:.4} m/s",
                m.name(),
                s.iterations,
                s.evaluations,
                s.objective
            );
        }
    }
}

/// The shuttle with both targets a hundred times tighter (altitude within
/// 5 mm, flight-path angle within 5e-6 deg). The optimization step then
/// leaves the constraint surface by far more than the tolerance, and PGM,
/// with one restoring correction per trial, refused every step and stopped
/// by POST's rule at 7,880.21 m/s, 3 m/s short. Restored by repeated
/// corrections it ends within 0.005 m/s of SQP's optimum at the file's
/// tolerances (measured 0.0012; SLSQP on the tight problem: 7,883.3109; the
/// tolerance band's worth at the file's tolerances is below 0.01 m/s).
#[test]
fn pgm_holds_tight_tolerances() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let tight = text
        .replace("tolerance = 0.5\n", "tolerance = 0.005\n")
        .replace("tolerance = 5e-4\n", "tolerance = 5e-6\n");
    assert_eq!(tight.matches("tolerance = 0.005\n").count(), 1);
    assert_eq!(tight.matches("tolerance = 5e-6\n").count(), 1);
    let (_, file) = parse_toml("shuttle_tight.toml", &tight).unwrap();
    let nlp = SimNlp::new("shuttle_tight.toml", "", &file).unwrap();
    let nominal = shuttle();
    let sqp = optim::solve(&nominal, &nominal.settings, &mut |_| {});
    let pgm = common::solve_converged(&nlp, Method::Pgm);
    assert!(pgm.max_violation <= 1.0, "violation {}", pgm.max_violation);
    assert!(
        (pgm.objective - sqp.objective).abs() < 0.005,
        "pgm {} vs sqp {}",
        pgm.objective,
        sqp.objective
    );
    println!(
        "pgm, tight: {} iterations, {} simulations, {:.4} m/s",
        pgm.iterations, pgm.evaluations, pgm.objective
    );
}
