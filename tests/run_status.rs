//! How runs end: burnout inside a phase stops the thrust, ground impact and
//! phase time limits end the run with a status, failures are errors.

mod common;

use post_opt::RunStatus;
use post_opt::sim::EndReason;
use post_opt::state::Var;

const BASE: &str = r#"
[planet]
model = "spherical"
[atmosphere]
model = "us1962"
[launch]
latitude_deg = 10.0
longitude_deg = 20.0
azimuth_deg = 45.0
[[vehicle]]
name = "sounding_rocket"
structure_mass_kg = 500.0
propellant_mass_kg = 1500.0
reference_area_m2 = 0.5
aero.cd = 0.3
[[vehicle.engine]]
thrust_vac_n = 60000.0
isp_vac_s = 250.0
exit_area_m2 = 0.05
"#;

#[test]
fn burnout_stops_thrust_and_impact_ends_the_run() {
    let text = format!(
        "{BASE}
[[phase]]
name = \"ballistic\"
step_s = 0.5
steering.pitch = {{ c0 = -5.0 }}
end = {{ variable = \"time_s\", value = 5000.0 }}
"
    );
    let run = common::fly(common::parse(&text).0, true);
    assert_eq!(run.status, RunStatus::GroundImpact);
    assert_eq!(run.phases[0].reason, EndReason::GroundImpact);
    let end = run.final_state().unwrap();
    assert!(
        end.get(Var::Altitude).abs() < 1e-3,
        "impact located at altitude {}",
        end.get(Var::Altitude)
    );
    // Burnout at m_prop / mdot, located exactly; no thrust afterwards.
    let t_burn = 1500.0 / (60000.0 / (250.0 * 9.806_65));
    let after: Vec<_> = run
        .trajectory
        .iter()
        .filter(|p| p.values[Var::Time.index()] > t_burn + 1e-9)
        .collect();
    assert!(!after.is_empty());
    assert!(
        after.iter().all(|p| p.values[Var::Thrust.index()] == 0.0
            && p.values[Var::PropellantMass.index()] == 0.0)
    );
    let at = run
        .trajectory
        .iter()
        .find(|p| (p.values[Var::Time.index()] - t_burn).abs() < 1e-9);
    assert!(at.is_some(), "a trajectory point at burnout t = {t_burn}");
}

#[test]
fn time_limit_ends_the_run_with_a_status() {
    let text = format!(
        "{BASE}
[[phase]]
name = \"waiting\"
step_s = 1.0
max_duration_s = 30.0
end = {{ variable = \"altitude_m\", value = 1.0e7 }}
[[phase]]
name = \"never_flown\"
end = {{ variable = \"time_since_phase_s\", value = 1.0 }}
"
    );
    let run = common::fly(common::parse(&text).0, false);
    assert_eq!(run.status, RunStatus::PhaseTimeLimit);
    assert_eq!(run.phases.len(), 1);
    assert_eq!(run.final_state().unwrap().get(Var::Time), 30.0);
}

#[test]
fn non_time_events_are_located_to_tight_tolerance() {
    let text = format!(
        "{BASE}
[[phase]]
name = \"climb\"
step_s = 2.0
end = {{ variable = \"altitude_m\", value = 12345.0 }}
[[phase]]
name = \"to_mach_2\"
end = {{ variable = \"mach\", value = 2.0, direction = \"increasing\" }}
"
    );
    let run = common::fly(common::parse(&text).0, false);
    assert_eq!(run.status, RunStatus::Completed);
    assert!((run.phases[0].end.get(Var::Altitude) - 12345.0).abs() < 1e-6);
    assert!((run.phases[1].end.get(Var::Mach) - 2.0).abs() < 1e-9);
}

#[test]
fn zero_angle_of_attack_steering_flies_a_gravity_turn() {
    let text = format!(
        "{BASE}
[[phase]]
name = \"rise\"
step_s = 0.2
end = {{ variable = \"velocity_planet_norm_mps\", value = 60.0 }}
[[phase]]
name = \"kick\"
steering.pitch = {{ c1 = -1.0 }}
end = {{ variable = \"time_since_phase_s\", value = 3.0 }}
[[phase]]
name = \"gravity_turn\"
steering.alpha = {{ c0 = 0.0 }}
end = {{ variable = \"time_s\", value = 25.0 }}
"
    );
    let run = common::fly(common::parse(&text).0, true);
    let turn: Vec<_> = run.trajectory.iter().filter(|p| p.phase == 2).collect();
    assert!(turn.len() > 10);
    for p in &turn {
        assert!(p.values[Var::AlphaDeg.index()].abs() < 1e-9);
        assert!(p.values[Var::Cn.index()].abs() < 1e-12);
    }
    // The flight path bends over: the relative flight-path angle falls.
    let g0 = turn[0].values[Var::FlightPathRelative.index()];
    let g1 = turn.last().unwrap().values[Var::FlightPathRelative.index()];
    assert!(g1 < g0 - 1e-3, "{g0} -> {g1}");
    // Sideslip and bank, not named, continue at their values from the kick;
    // pitch (an output in this mode) follows the velocity down.
    let b0 = run.phases[1].end.get(Var::Sideslip);
    assert!(
        turn.iter()
            .all(|p| (p.values[Var::Sideslip.index()] - b0).abs() < 1e-12)
    );
    let p0 = turn[0].values[Var::Pitch.index()];
    let p1 = turn.last().unwrap().values[Var::Pitch.index()];
    assert!(p1 < p0 - 1e-3, "pitch {p0} -> {p1}");
}

#[test]
fn an_autothrottle_that_cannot_meet_its_limit_does_not_chatter() {
    // Falling nose-first at 1.5 km/s with the engine burning against a drag
    // far beyond the 3-g limit: full throttle lowers the sensed acceleration
    // and still exceeds the limit, so the limit does not bind (only more than
    // full thrust would meet it). The located autothrottle used to switch on
    // and off here every microsecond until the step limit, minutes later.
    let text = format!(
        "{}
[[phase]]
name = \"dive\"
step_s = 0.5
max_sensed_acceleration_mps2 = 29.42
steering.pitch = {{ c0 = 180.0 }}
end = {{ variable = \"time_s\", value = 40.0 }}
",
        BASE.replace(
            "azimuth_deg = 45.0",
            "azimuth_deg = 45.0\naltitude_m = 20000.0\nspeed_inertial_mps = 1500.0\nflight_path_angle_deg = -90.0"
        )
        .replace("reference_area_m2 = 0.5", "reference_area_m2 = 20.0")
    );
    let (p, _) = common::parse(&text);
    let prop = post_opt::models::propulsion::PropulsionSet::new(&p.vehicles[0].engines);
    let run = common::fly(p, true);
    assert_eq!(run.status, RunStatus::Completed);
    assert!(run.evaluations < 10_000, "{} evaluations", run.evaluations);
    // At every grid point the held mode gives the throttle law's value
    // (located switch points are recorded in the mode they end).
    let v = |s: &post_opt::sim::TrajectoryPoint, var: Var| s.values[var.index()];
    let on_grid = |s: &&post_opt::sim::TrajectoryPoint| {
        let k = v(s, Var::Time) / 0.5;
        (k - k.round()).abs() < 1e-9
    };
    let mut full_above_limit = 0;
    for s in run.trajectory.iter().skip(1).filter(on_grid) {
        let aero = nalgebra::Vector3::new(
            v(s, Var::AeroForceBodyX),
            v(s, Var::AeroForceBodyY),
            v(s, Var::AeroForceBodyZ),
        );
        let (p_pa, m) = (v(s, Var::Pressure), v(s, Var::Mass));
        let law = prop.limited_throttle(1.0, 29.42, &aero, p_pa, m);
        assert!(
            (v(s, Var::Throttle) - law).abs() < 1e-9,
            "t = {}: throttle {} law {law} sensed {}",
            v(s, Var::Time),
            v(s, Var::Throttle),
            v(s, Var::SensedAcceleration)
        );
        if law == 1.0 && v(s, Var::SensedAcceleration) > 29.42 {
            full_above_limit += 1;
        }
    }
    assert!(full_above_limit > 3, "{full_above_limit}");
}

#[test]
fn a_vehicle_too_heavy_to_lift_off_hits_the_ground_at_once() {
    // 60 kN against 2,000 kg × 9.8 m/s² lifts off; 15 kN does not, and used
    // to sink through the ground unnoticed (an impact needed a height to fall from).
    for (thrust, lifts) in [("60000.0", true), ("15000.0", false), ("0.0", false)] {
        let text = format!(
            "{}
[[phase]]
name = \"vertical\"
step_s = 0.5
steering.pitch = {{ c0 = 0.0 }}
end = {{ variable = \"time_s\", value = 5.0 }}
",
            BASE.replace(
                "thrust_vac_n = 60000.0",
                &format!("thrust_vac_n = {thrust}")
            )
        );
        let run = common::fly(common::parse(&text).0, false);
        let end = &run.phases[0];
        if lifts {
            assert_eq!(run.status, RunStatus::Completed);
            assert!(end.end.get(Var::Altitude) > 100.0);
        } else {
            assert_eq!(run.status, RunStatus::GroundImpact, "thrust {thrust}");
            assert_eq!(end.reason, EndReason::GroundImpact);
            let t = end.end.get(Var::Time);
            assert!(t < 1e-9, "thrust {thrust}: impact at {t} s");
            assert!(end.end.get(Var::Altitude).abs() < 1e-3);
        }
    }
}

#[test]
fn a_vehicle_that_lifts_off_in_tiny_steps_has_not_hit_the_ground() {
    // The pad's altitude is zero to a rounding (−1.4e-9 m on an oblate
    // planet); a 1-µs step climbs less than that, and once made a ground
    // impact at t = 0.
    for step in ["1e-6", "1e-5", "1e-3"] {
        let text = format!(
            "{}
[[phase]]
name = \"vertical\"
step_s = {step}
steering.pitch = {{ c0 = 0.0 }}
end = {{ variable = \"time_s\", value = 0.01 }}
",
            BASE.replace("model = \"spherical\"", "model = \"fisher_1960\"")
        );
        let run = common::fly(common::parse(&text).0, true);
        assert_eq!(run.status, RunStatus::Completed, "step {step}");
        let climbed = run.final_state().unwrap().get(Var::Altitude)
            - run.trajectory[0].values[Var::Altitude.index()];
        assert!(climbed > 0.0, "step {step}: {climbed}");
    }
}

#[test]
fn a_step_too_long_for_a_dive_is_a_divergence_not_a_trajectory() {
    // The shuttle with every pitch rate at −0.4 °/s turns its second stage
    // down into the air at 5 km/s: hundreds of g, dynamic pressure in MPa.
    // With the case's 20-s steps RK4 blows up (the located ground impact
    // once reported 9e8 m/s); with 0.5-s steps it hits the ground near
    // 2.4 km/s.
    let dive = common::diving_shuttle_text();
    let sim = post_opt::Simulator::new(common::parse(&dive).0);
    let err = sim
        .run(post_opt::RunOptions { record: false })
        .expect_err("diverges");
    assert!(
        matches!(err, post_opt::sim::SimError::Diverged { speed_mps, .. } if speed_mps > 1e5),
        "{err}"
    );
    assert!(err.to_string().contains("shorten step_s"), "{err}");
    let fine = dive.replace("step_s = 20.0", "step_s = 0.5");
    let run = common::fly(common::parse(&fine).0, false);
    assert_eq!(run.status, RunStatus::GroundImpact);
    let end = run.final_state().unwrap();
    let v = end.get(Var::VelocityInertialNorm);
    assert!((1_000.0..5_000.0).contains(&v), "impact at {v} m/s");
    assert!(end.get(Var::Altitude).abs() < 1e-3);
}
