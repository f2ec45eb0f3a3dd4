//! Burnout located together with a mode switch: an aerodynamic-table
//! breakpoint crossed at the very instant the propellant runs out must not
//! hide the burnout (the engines would burn on with negative propellant),
//! and an end condition on the propellant that the burnout meets ends its
//! phase (instead of the vehicle coasting on in it).

mod common;

use post_opt::RunStatus;
use post_opt::sim::EndReason;
use post_opt::state::Var;

/// A single-engine rocket whose drag table has a breakpoint at zero
/// propellant: that segment switch and the burnout are the same root.
const COINCIDENT: &str = r#"
[planet]
model = "spherical"

[atmosphere]
model = "us1962"

[launch]
latitude_deg = 0.0
longitude_deg = 0.0
azimuth_deg = 90.0

[[vehicle]]
name = "rocket"
structure_mass_kg = 2000.0
propellant_mass_kg = 8000.0
reference_area_m2 = 1.0

[[vehicle.engine]]
thrust_vac_n = 250000.0
isp_vac_s = 300.0

[vehicle.aero.cd]
axes = [{ variable = "propellant_mass_kg", values = [-1000.0, 0.0, 4000.0] }]
data = [0.5, 0.3, 0.4]

[[phase]]
name = "rise"
vehicle = "rocket"
step_s = STEP
steering.pitch = { c0 = 0.0 }
end = { variable = "time_s", value = 5.0 }

[[phase]]
name = "burn"
steering.pitch = { variable = "time_since_phase_s", c1 = -0.5 }
end = { variable = "propellant_mass_kg", value = 0.0 }

[[phase]]
name = "coast"
throttle = 0.0
end = { variable = "time_since_phase_s", value = 10.0 }
"#;

#[test]
fn a_breakpoint_at_zero_propellant_does_not_hide_the_burnout() {
    // No nozzle exit area, full throttle: the mass flow is constant, and the
    // propellant is gone at 8000 kg · Isp · g0 / T.
    let t_burnout_s = 8000.0 * 300.0 * 9.80665 / 250_000.0;
    for step in ["0.7", "0.9", "1.0", "1.1", "1.3", "2.0"] {
        let (problem, _) = common::parse(&COINCIDENT.replace("STEP", step));
        let run = common::fly(problem, false);
        assert_eq!(run.status, RunStatus::Completed, "step {step}");
        let burn = &run.phases[1];
        assert!(
            matches!(burn.reason, EndReason::Event { index: 0, .. }),
            "step {step}: {:?}",
            burn.reason
        );
        let t = burn.end.get(Var::Time);
        assert!(
            (t - t_burnout_s).abs() < 1e-6,
            "step {step}: burnout at {t} s"
        );
        let left = burn.end.get(Var::PropellantMass);
        assert!(left.abs() < 1e-6, "step {step}: {left} kg left");
        let end = run.final_state().map(|s| s.get(Var::Time));
        assert_eq!(end, Some(t + 10.0), "step {step}: the coast follows");
    }
}

/// A user's heavy launcher (the case that showed both faults): wind table,
/// C_A/C_N tables (C_N with a breakpoint at α = 0, which the zero-α turn
/// rides), a 40 m/s² autothrottle, oblate planet. Its turn phase ends at
/// burnout; it used to fly on, unpowered, until it hit the ground.
const LAUNCHER: &str = r#"
[planet]
model = "smithsonian"

[atmosphere]
model = "us1962"
wind_table = { altitude_m = [0.0, 10000.0, 20000.0, 60000.0], north_mps = [0.0, 5.0, 20.0, 0.0], east_mps = [5.0, 30.0, 10.0, 0.0], up_mps = [0.0, 0.0, 0.0, 0.0] }

[launch]
latitude_deg = 5.236
longitude_deg = -52.775
azimuth_deg = 94.81308597137539

[[vehicle]]
name = "core_boost"
structure_mass_kg = 80000.0
propellant_mass_kg = 480000.0
reference_area_m2 = 20.0
carries = "upper"

[[vehicle.engine]]
thrust_vac_n = 12.0e6
isp_vac_s = 300.0
exit_area_m2 = 8.0

[[vehicle.engine]]
thrust_vac_n = 1.39e6
isp_vac_s = 432.0
exit_area_m2 = 4.0

[vehicle.aero.ca]
axes = [{ variable = "mach", values = [0.0, 0.9, 1.2, 2.0, 5.0] }]
data = [0.3, 0.45, 0.6, 0.4, 0.25]

[vehicle.aero.cn]
axes = [{ variable = "alpha_deg", values = [-10.0, ALPHA0, 10.0] }, { variable = "mach", values = [0.0, 2.0, 5.0] }]
data = [[-0.8, -0.9, -0.6], [0.0, 0.0, 0.0], [0.8, 0.9, 0.6]]

[[vehicle]]
name = "upper"
structure_mass_kg = 4500.0
propellant_mass_kg = 14000.0
payload_mass_kg = 8813.08594248544
reference_area_m2 = 20.0

[[vehicle.engine]]
thrust_vac_n = 65.0e3
isp_vac_s = 446.0

[[phase]]
name = "rise"
vehicle = "core_boost"
step_s = 1.0
steering.pitch = { c0 = 0.0 }
end = { variable = "time_s", value = 10.0 }

[[phase]]
name = "kick"
steering.pitch = { variable = "time_since_phase_s", c1 = -2.9675818669900558 }
end = { variable = "time_since_phase_s", value = 10.0 }

[[phase]]
name = "turn"
steering.alpha = { c0 = 0.0 }
max_sensed_acceleration_mps2 = 40.0
step_s = 2.0
end = { variable = "propellant_mass_kg", value = 0.0 }

[[phase]]
name = "upper_burn"
vehicle = "upper"
max_sensed_acceleration_mps2 = inf
steering.pitch = { variable = "time_since_phase_s", c0 = -80.93457027930982, c1 = -0.021869140258668537 }
end = { variable = "propellant_mass_kg", value = 0.0 }
"#;

#[test]
fn an_end_on_propellant_that_the_burnout_meets_ends_its_phase() {
    let mut ends = Vec::new();
    for alpha0 in ["0.0", "0.001"] {
        let (problem, _) = common::parse(&LAUNCHER.replace("ALPHA0", alpha0));
        let run = common::fly(problem, false);
        assert_eq!(run.status, RunStatus::Completed, "α breakpoint {alpha0}");
        let turn = &run.phases[2];
        assert!(
            matches!(turn.reason, EndReason::Event { index: 0, .. }),
            "{:?}",
            turn.reason
        );
        let left = turn.end.get(Var::PropellantMass);
        assert!(left.abs() < 1e-6, "{left} kg left");
        // 80 t dry + the upper stage (4.5 + 14 + 8.813 t) at burnout.
        let mass = turn.end.get(Var::Mass);
        assert!((mass - 107_313.085_942_485).abs() < 1e-5, "mass {mass}");
        ends.push(turn.end.get(Var::Time));
    }
    // Burnout near 143.6 s either way (the C_N breakpoint moves it by ms).
    for t in &ends {
        assert!((t - 143.604).abs() < 0.01, "burnout at {t} s");
    }
}
