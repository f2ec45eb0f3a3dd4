//! problems/two_burn_transfer.toml: an upper stage in a parking orbit burns,
//! coasts half an orbit, burns again; both methods minimize the propellant
//! for a 1,000 × 1,500 km orbit at 27.5° (from 185 × 250 km at 28.5°).
//!
//! Physics checks and their budget: the final orbit within the file's
//! tolerances (100 m, 0.001°); the mass left between two impulsive
//! rocket-equation bounds: no plane change at all (an upper bound: the plane
//! change must cost something) and the whole 1° done at apogee (the optimum
//! splits it, so it should do better, less 10 kg for finite-burn losses);
//! burn 1 at the parking orbit's perigee; the coasts on the adaptive
//! integrator take few steps.

mod common;

use post_opt::models::planet::Planet;
use post_opt::optim::Method;
use post_opt::state::Var;

const G0: f64 = 9.80665;

#[test]
fn both_methods_reach_the_orbit_on_a_propellant_budget_between_the_impulsive_bounds() {
    let nlp = common::nlp_of("problems/two_burn_transfer.toml");

    // Impulsive budget from the parking perigee (185 km, 7,813.8 m/s).
    let earth = Planet::spherical();
    let (mu, r_e) = (earth.mu_m3ps2, earth.equatorial_radius_m);
    let vis_viva = |r: f64, a: f64| (mu * (2.0 / r - 1.0 / a)).sqrt();
    let (r1, r_apo, r_per) = (r_e + 185e3, r_e + 1500e3, r_e + 1000e3);
    let v_park = 7813.8;
    let a_transfer = 0.5 * (r1 + r_apo);
    let dv1 = vis_viva(r1, a_transfer) - v_park;
    let (v_t, v_f) = (
        vis_viva(r_apo, a_transfer),
        vis_viva(r_apo, 0.5 * (r_apo + r_per)),
    );
    let dv2_flat = v_f - v_t;
    let turn = 1f64.to_radians();
    let dv2_turn = (v_t * v_t + v_f * v_f - 2.0 * v_t * v_f * turn.cos()).sqrt();
    let c = 444.0 * G0;
    let m0 = 5300.0 + 13600.0;
    let m_no_turn = m0 * (-(dv1 + dv2_flat) / c).exp();
    let m_turn_at_apogee = m0 * (-(dv1 + dv2_turn) / c).exp();

    for method in [Method::Sqp, Method::Pgm] {
        let sol = common::solve_converged(&nlp, method);
        let run = nlp.run_at(&sol.x, false).unwrap();
        let f = run.final_state().unwrap();
        assert!((f.get(Var::ApogeeAltitude) - 1500e3).abs() <= 100.0);
        assert!((f.get(Var::PerigeeAltitude) - 1000e3).abs() <= 100.0);
        assert!((f.display(Var::Inclination) - 27.5).abs() <= 0.001);
        let m = f.get(Var::Mass);
        assert!(
            m < m_no_turn && m > m_turn_at_apogee - 10.0,
            "{}: {m} kg not within ({}, {m_no_turn})",
            method.name(),
            m_turn_at_apogee - 10.0
        );
        // Burn 1 starts at the parking perigee (the start), within a minute.
        let start = run.phase_end("parking_coast").unwrap().get(Var::Time);
        assert!(start < 60.0, "{start}");
        // The 3,000-s transfer coast takes few adaptive steps.
        let coast = run
            .phases
            .iter()
            .find(|p| p.name == "transfer_coast")
            .unwrap();
        assert!(coast.steps < 200, "{} steps", coast.steps);
        println!(
            "{}: {} iterations, {} simulations, {:.1} kg propellant (impulsive: {:.1} flat, {:.1} turning at apogee), coast {} steps",
            method.name(),
            sol.iterations,
            sol.evaluations,
            m0 - m,
            m0 - m_no_turn,
            m0 - m_turn_at_apogee,
            coast.steps
        );
    }
}
