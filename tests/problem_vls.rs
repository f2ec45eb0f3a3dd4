//! problems/vls_alfa.toml (payload maximization into a 500 km circular orbit)
//! and problems/vls.toml (the four-stage VLS, simulated), from INPE's study.
//!
//! Checks and their budget:
//! - VLS-alfa, SQP: converged; r, γ and v_I at injection within the file's
//!   tolerances (100 m, 0.01°, 0.5 m/s); a payload between 150 and 600 kg.
//! - The Δv budget along the optimal flight, integrated from the recorded
//!   steps (trapezoids): the thrust integral ∫T/m dt equals the ideal rocket
//!   equation Σ Isp g0 ln(m0/mf) of the three stages to 0.2 %; the speed
//!   gained plus the gravity loss ∫(−g·v̂)dt plus the drag loss ∫D/m dt plus a
//!   non-negative steering loss makes it up (steering ≥ −10 m/s for the
//!   integration error); the losses are of the usual size for a small
//!   launcher (gravity 0.5–2 km/s, drag 20–500 m/s).
//! - PGM from the same start ends within 2 kg of SQP's payload (it limit
//!   cycles around the optimum instead of meeting its convergence test; see
//!   the README).
//! - VLS: the staging masses are the table's sums and each burn lasts the
//!   table's burn time (to 1e-4 s: depletion is located; the thrusts are
//!   rounded to 0.1 N).

mod common;

use post_opt::optim::{self, Method};
use post_opt::sim::{Run, TrajectoryPoint};
use post_opt::state::Var;

const G0: f64 = 9.80665;

fn trapezoid(run: &Run, f: impl Fn(&TrajectoryPoint) -> f64) -> f64 {
    let t = |p: &TrajectoryPoint| p.values[Var::Time.index()];
    run.trajectory
        .windows(2)
        .map(|w| 0.5 * (f(&w[0]) + f(&w[1])) * (t(&w[1]) - t(&w[0])))
        .sum()
}

#[test]
fn vls_alfa_payload_and_its_delta_v_budget() {
    let nlp = common::nlp_of("problems/vls_alfa.toml");
    let sol = common::solve_converged(&nlp, Method::Sqp);
    let payload = sol.x[4];
    assert!(payload > 150.0 && payload < 600.0, "{payload}");
    let run = nlp.run_at(&sol.x, true).unwrap();
    let f = run.final_state().unwrap();
    assert!((f.get(Var::Radius) - 6_878_165.856_8).abs() <= 100.0);
    assert!(f.display(Var::FlightPathInertial).abs() <= 0.01);
    assert!((f.get(Var::VelocityInertialNorm) - 7612.5994).abs() <= 0.5);

    // Ideal Δv of each stage with this payload (the file's masses).
    let m3_dry = 987.422 + payload;
    let m3 = m3_dry + 6900.0;
    let m2 = 1680.0 + 7140.0 + m3;
    let m1 = 6200.0 + 28900.0 + m2;
    let ideal = 257.9 * G0 * (m1 / (m1 - 28900.0)).ln()
        + 279.1 * G0 * (m2 / (m2 - 7140.0)).ln()
        + 315.0 * G0 * (m3 / m3_dry).ln();

    let v = |p: &TrajectoryPoint, c: [Var; 3]| {
        nalgebra::Vector3::new(
            p.values[c[0].index()],
            p.values[c[1].index()],
            p.values[c[2].index()],
        )
    };
    let vel = [
        Var::VelocityInertialX,
        Var::VelocityInertialY,
        Var::VelocityInertialZ,
    ];
    let grav = [Var::GravityX, Var::GravityY, Var::GravityZ];
    let thrust = trapezoid(&run, |p| {
        p.values[Var::Thrust.index()] / p.values[Var::Mass.index()]
    });
    let gravity_loss = trapezoid(&run, |p| {
        let u = v(p, vel);
        -v(p, grav).dot(&(u / u.norm()))
    });
    let drag_loss = trapezoid(&run, |p| {
        p.values[Var::DynamicPressure.index()] * 0.785 * p.values[Var::Cd.index()]
            / p.values[Var::Mass.index()]
    });
    let first = run.trajectory.first().unwrap();
    let gained = f.get(Var::VelocityInertialNorm) - first.values[Var::VelocityInertialNorm.index()];
    let steering_loss = thrust - gained - gravity_loss - drag_loss;
    println!(
        "payload {payload:.1} kg; ideal Δv {ideal:.1} m/s (thrust integral {thrust:.1}) = gained {gained:.1} \
         + gravity {gravity_loss:.1} + drag {drag_loss:.1} + steering {steering_loss:.1}"
    );
    assert!((thrust - ideal).abs() < 2e-3 * ideal, "{thrust} vs {ideal}");
    assert!((500.0..2000.0).contains(&gravity_loss), "{gravity_loss}");
    assert!((20.0..500.0).contains(&drag_loss), "{drag_loss}");
    assert!(
        steering_loss > -10.0 && steering_loss < 1000.0,
        "{steering_loss}"
    );

    let mut settings = nlp.settings.clone();
    settings.method = Method::Pgm;
    let pgm = optim::solve(&nlp, &settings, &mut |_| {});
    assert_eq!(pgm.status, optim::Status::Converged, "{}", pgm.message);
    assert!(pgm.max_violation <= 1.0, "{}", pgm.message);
    assert!(
        (pgm.x[4] - payload).abs() < 2.0,
        "{} vs {payload}",
        pgm.x[4]
    );
}

#[test]
fn vls_stages_separate_at_the_table_masses_and_burn_times() {
    let run = common::fly(common::load("problems/vls.toml"), false);
    let end = |name: &str| run.phase_end(name).unwrap();
    let payload_and_stage4 = 170.0 + 820.0 + 100.0;
    let stage3_full = 1330.0 + 4370.0 + payload_and_stage4;
    let stage2_full = 1680.0 + 7140.0 + stage3_full;
    assert!((end("stage1_burn").get(Var::Mass) - (6200.0 + stage2_full)).abs() < 1e-6);
    assert!((end("stage2_burn").get(Var::Mass) - (1680.0 + stage3_full)).abs() < 1e-6);
    assert!((end("stage3_burn").get(Var::Mass) - (1330.0 + payload_and_stage4)).abs() < 1e-6);
    assert!((end("stage4_burn").get(Var::Mass) - 270.0).abs() < 1e-6);
    let t = |name: &str| end(name).get(Var::Time);
    assert!(
        (t("stage1_burn") - 62.826).abs() < 1e-4,
        "{}",
        t("stage1_burn")
    );
    assert!((t("stage2_burn") - t("stage1_burn") - 62.087).abs() < 1e-4);
    assert!((t("stage3_burn") - t("stage2_burn") - 58.267).abs() < 1e-4);
    assert!((t("stage4_burn") - t("coast") - 74.546).abs() < 1e-4);
    // It reaches orbit: perigee above 200 km.
    let f = run.final_state().unwrap();
    assert!(
        f.get(Var::PerigeeAltitude) > 200e3,
        "{}",
        f.get(Var::PerigeeAltitude)
    );
}

#[test]
fn a_stack_weighs_what_it_carries() {
    // `carries` adds the whole upper vehicle; `payload_mass_kg` rides with
    // the structure of the vehicle that names it, and so with every stack below.
    let p = common::load("problems/vls_alfa.toml");
    let mass = |name: &str| {
        let v = p.vehicles.iter().find(|v| v.name == name).unwrap();
        v.structure_mass_kg + v.propellant_mass_kg
    };
    let stage3 = 987.422 + 400.0 + 6900.0;
    assert!((mass("stage3") - stage3).abs() < 1e-9);
    assert!((mass("stage2") - (1680.0 + 7140.0 + stage3)).abs() < 1e-9);
    assert!((mass("stage1") - (6200.0 + 28900.0 + 1680.0 + 7140.0 + stage3)).abs() < 1e-9);
}
