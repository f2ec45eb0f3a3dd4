//! Every orbit element that is defined has its value and every one that is
//! not is null: MITRE's vertical ascent flies a radial path (no orbit
//! plane), whose inclination, node, argument of perigee and true anomaly
//! are undefined, while its apogee (2a − 0, bound) and its impact point
//! (it falls back) are defined. They printed 0.0 for the angles, and null
//! for the apogee and the impact point.

mod common;

use post_opt::state::Var;

#[test]
fn a_radial_flight_has_an_apogee_and_an_impact_point_but_no_plane() {
    let run = common::fly(common::load("problems/mitre_vertical_ascent.toml"), false);
    let end = run.final_state().unwrap();
    for var in [
        Var::Inclination,
        Var::Raan,
        Var::ArgumentOfPerigee,
        Var::TrueAnomaly,
    ] {
        assert!(end.get(var).is_nan(), "{var:?} = {}", end.get(var));
    }
    let a = end.get(Var::SemiMajorAxis);
    assert!((end.get(Var::Eccentricity) - 1.0).abs() < 1e-9);
    // The apsides of the radial ellipse: the centre and 2a from it.
    let r_eq = 6_378_137.0;
    assert!((end.get(Var::PerigeeAltitude) + r_eq).abs() < 1.0);
    let apogee = end.get(Var::ApogeeAltitude);
    assert!((apogee - (2.0 * a - r_eq)).abs() < 1.0, "{apogee}");
    assert!((apogee - 544_166.0).abs() < 1_000.0, "{apogee}");
    // It falls back onto the pad (a non-rotating planet, launched at 0°, 0°).
    for var in [
        Var::ImpactLatitude,
        Var::ImpactLongitude,
        Var::ImpactDownrange,
    ] {
        assert!(end.get(var).abs() < 1e-6, "{var:?} = {}", end.get(var));
    }
    assert!(end.get(Var::ImpactTimeToGo) > 0.0);
    // A time to impact no shorter than the coast back from apogee's height.
    let r = end.get(Var::Radius);
    let mu = 3.986004418e14_f64;
    let rise = (2.0 * (2.0 * a - r) / (mu / (r * r))).sqrt();
    assert!(
        end.get(Var::ImpactTimeToGo) > rise,
        "{}",
        end.get(Var::ImpactTimeToGo)
    );
}

/// Straight up on a spherical, non-rotating planet without air: the
/// apogee is the same at every point of the radial path, whichever side
/// of 1 the eccentricity's rounding falls (it read −R at e = 1 − 1e-16).
#[test]
fn the_apogee_of_a_radial_path_does_not_depend_on_the_rounding_of_e() {
    let text = r#"
[planet]
model = "spherical"
rotation_rate_radps = 0.0
[atmosphere]
model = "none"
[launch]
latitude_deg = 10.0
longitude_deg = 20.0
azimuth_deg = 90.0
[[vehicle]]
name = "v"
structure_mass_kg = 1000.0
propellant_mass_kg = 3000.0
reference_area_m2 = 1.0
[[vehicle.engine]]
thrust_vac_n = 80000.0
isp_vac_s = 300.0
[vehicle.aero]
cd = 0.0
[[phase]]
name = "up"
vehicle = "v"
step_s = 0.5
steering.pitch = { c0 = 0.0 }
end = { variable = "propellant_mass_kg", value = 0.0 }
[[phase]]
name = "coast"
throttle = 0.0
end = { variable = "time_since_phase_s", value = 30.0 }
"#;
    let (problem, _) = common::parse(text);
    let run = common::fly(problem, false);
    let apogees: Vec<f64> = run
        .phases
        .iter()
        .map(|p| p.end.get(Var::ApogeeAltitude))
        .collect();
    assert!(apogees[0] > 600e3, "{apogees:?}");
    assert!((apogees[1] - apogees[0]).abs() < 1.0, "{apogees:?}");
}
