//! Heating: the free-molecular heat flux ½ρV³ and the stagnation-point
//! flux (Sutton–Graves, with the vehicle's nose radius) as catalogue
//! variables, their time integrals as heat loads, and a phase ended on the
//! usual fairing-jettison criterion.

mod common;

use post_opt::state::Var;

fn example(extra_vehicle: &str) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    text.replace(
        "reference_area_m2 = 3.1\n",
        &format!("reference_area_m2 = 3.1\n{extra_vehicle}"),
    )
}

#[test]
fn fluxes_are_what_their_formulas_give_at_every_step() {
    let run = common::fly(common::parse(&example("nose_radius_m = 0.5\n")).0, true);
    let mut n = 0;
    for p in &run.trajectory {
        let v = |var: Var| p.values[var.index()];
        let (rho, speed) = (v(Var::Density), v(Var::VelocityAtmosphereNorm));
        let fm = 0.5 * rho * speed.powi(3);
        assert!((v(Var::HeatFluxFreeMolecular) - fm).abs() <= 1e-12 * fm.max(1.0));
        let sg = 1.7415e-4 * (rho / 0.5).sqrt() * speed.powi(3);
        assert!((v(Var::HeatFluxStagnation) - sg).abs() <= 1e-12 * sg.max(1.0));
        n += 1;
    }
    assert!(n > 100);
}

#[test]
fn heat_loads_are_the_integrals_of_the_fluxes() {
    let run = common::fly(common::parse(&example("nose_radius_m = 0.5\n")).0, true);
    // Trapezoids over the recorded points (every step) give the load.
    let pts = &run.trajectory;
    let mut load = 0.0;
    for w in pts.windows(2) {
        let dt = w[1].values[Var::Time.index()] - w[0].values[Var::Time.index()];
        let q = |p: &post_opt::sim::TrajectoryPoint| p.values[Var::HeatFluxStagnation.index()];
        load += 0.5 * dt * (q(&w[0]) + q(&w[1]));
    }
    let last = pts.last().unwrap().values[Var::HeatLoad.index()];
    assert!((last / load - 1.0).abs() < 1e-3, "{last} vs {load}");
    assert!(last > 0.0);
    // Without a nose radius the stagnation flux is not known.
    let run = common::fly(common::parse(&example("")).0, false);
    let end = run.final_state().unwrap();
    assert!(end.get(Var::HeatFluxStagnation).is_nan());
    assert!(end.get(Var::HeatLoadFreeMolecular) > 0.0);
}

#[test]
fn a_phase_ends_where_the_free_molecular_flux_falls_to_1135_w_per_m2() {
    // The upper stage climbs out of the air during its burn: a fairing
    // phase ends where ½ρV³ falls through the usual 1,135 W/m².
    let burn = "steering.pitch = { variable = \"time_since_phase_s\", c0 = -75.0, c1 = -0.1 }\nend = { variable = \"propellant_mass_kg\", value = 0.0 }";
    let text = example("");
    assert!(text.contains(burn));
    let text = text.replace(
        burn,
        "steering.pitch = { variable = \"time_since_phase_s\", c0 = -75.0, c1 = -0.1 }\n\
         end = { variable = \"free_molecular_heat_flux_wpm2\", value = 1135.0, direction = \"decreasing\" }\n\n\
         [[phase]]\nname = \"fairing_off\"\nend = { variable = \"propellant_mass_kg\", value = 0.0 }",
    );
    let run = common::fly(common::parse(&text).0, false);
    assert_eq!(run.status, post_opt::RunStatus::Completed);
    let burn = run.phase_end("upper_burn").unwrap();
    let flux = burn.get(Var::HeatFluxFreeMolecular);
    assert!((flux / 1135.0 - 1.0).abs() < 1e-9, "{flux}");
    let t = burn.get(Var::TimeSincePhase);
    assert!(t > 10.0 && t < 250.0, "{t} s into the burn");
}
