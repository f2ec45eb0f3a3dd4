//! Initial states: planet-relative (an aircraft's airspeed), inertial, and
//! from orbit elements; each in its documented frame, with the errors and
//! the backwards-air-launch warning.

mod common;

use post_opt::state::Var;

const VEHICLE: &str = r#"
[[vehicle]]
name = "v"
structure_mass_kg = 1000.0
propellant_mass_kg = 500.0
reference_area_m2 = 1.0
[[vehicle.engine]]
thrust_vac_n = 20000.0
isp_vac_s = 290.0
[vehicle.aero]
cd = 0.3
cl = { axes = [{ variable = "alpha_deg", values = [-30.0, 30.0] }], data = [-1.0, 1.0] }
"#;

fn problem(launch: &str, steering: &str) -> String {
    format!(
        "[planet]\nmodel = \"fisher_1960\"\n[launch]\n{launch}\n{VEHICLE}\n\
         [[phase]]\nvehicle = \"v\"\nthrottle = 0.0\nstep_s = 0.5\n{steering}\n\
         end = {{ variable = \"time_s\", value = 2.0 }}\n"
    )
}

fn start(text: &str) -> post_opt::Run {
    let (p, _) = common::parse(text);
    common::fly(p, true)
}

fn at0(run: &post_opt::Run, v: Var) -> f64 {
    run.trajectory[0].values[v.index()] * v.display_scale()
}

#[test]
fn an_airspeed_is_planet_relative_and_the_inertial_speed_adds_the_rotation() {
    let site =
        "latitude_deg = 28.5\nlongitude_deg = -80.6\naltitude_m = 12000.0\nazimuth_deg = 90.0";
    let air = start(&problem(
        &format!("{site}\nspeed_relative_mps = 253.0\nflight_path_angle_deg = 2.0"),
        "steering.alpha = { c0 = 5.0 }",
    ));
    assert!((at0(&air, Var::VelocityPlanetNorm) - 253.0).abs() < 1e-9);
    // The angle is above the geodetic horizon; the catalogue reads it above
    // the geocentric one, which is tilted toward the equator by the
    // geodetic minus the geocentric latitude: flying east, the same angle.
    let r = [
        at0(&air, Var::PositionPlanetX),
        at0(&air, Var::PositionPlanetY),
        at0(&air, Var::PositionPlanetZ),
    ];
    let geocentric_deg = r[2].atan2(r[0].hypot(r[1])).to_degrees();
    let tilt = 28.5 - geocentric_deg;
    assert!((0.15..0.17).contains(&tilt), "{tilt}");
    let fpa = at0(&air, Var::FlightPathRelative);
    assert!((fpa - 2.0).abs() < 1e-4, "{fpa}");
    // (and a heading off by the tilt times the climb, 0.006°)
    assert!((at0(&air, Var::HeadingRelative) - 90.0).abs() < 0.01);
    assert!((at0(&air, Var::Altitude) - 12000.0).abs() < 1e-6);
    // Heading east at 28.5°, the planet adds about ω·r·cos φ ≈ 409 m/s.
    let rot = 7.292115e-5 * (6.378166e6 + 12000.0) * 28.5f64.to_radians().cos();
    let vi = at0(&air, Var::VelocityInertialNorm);
    assert!((vi - 253.0 - rot).abs() < 3.0, "{vi} vs {}", 253.0 + rot);
    assert_eq!(air.warnings().count(), 0);

    // The same number taken as inertial flies the aircraft backwards
    // through the air; the run says so.
    let inertial = start(&problem(
        &format!("{site}\nspeed_inertial_mps = 253.0"),
        "steering.pitch = { c0 = -90.0 }",
    ));
    assert!((at0(&inertial, Var::VelocityInertialNorm) - 253.0).abs() < 1e-9);
    let back = at0(&inertial, Var::HeadingRelative);
    assert!((back.rem_euclid(360.0) - 270.0).abs() < 1.0, "{back}");
    let w: Vec<&str> = inertial.warnings().collect();
    assert!(
        w.len() == 1 && w[0].contains("backwards") && w[0].contains("speed_relative_mps"),
        "{w:?}"
    );
}

#[test]
fn a_heading_other_than_the_azimuth_and_the_errors_of_a_launch() {
    let site = "latitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_m = 10000.0\nazimuth_deg = 90.0";
    let north = start(&problem(
        &format!("{site}\nspeed_relative_mps = 200.0\nheading_deg = 0.0"),
        "steering.alpha = { c0 = 0.0 }",
    ));
    assert!(at0(&north, Var::HeadingRelative).abs() < 1e-9);
    // Flying north from 28.5°, the geocentric horizon is 0.16° above the
    // geodetic one ahead.
    let north = start(&problem(
        "latitude_deg = 28.5\nlongitude_deg = 0.0\naltitude_m = 10000.0\nazimuth_deg = 0.0\n\
         speed_relative_mps = 200.0\nflight_path_angle_deg = 2.0",
        "steering.alpha = { c0 = 0.0 }",
    ));
    let fpa = at0(&north, Var::FlightPathRelative);
    assert!((fpa - (2.0 - 0.1608)).abs() < 2e-4, "{fpa}");
    let err = |launch: &str| {
        post_opt::problem::build::parse_toml("t.toml", &problem(launch, ""))
            .unwrap_err()
            .to_string()
    };
    let e = err(&format!(
        "{site}\nspeed_relative_mps = 200.0\nspeed_inertial_mps = 200.0"
    ));
    assert!(
        e.contains("launch.speed_relative_mps") && e.contains("not both"),
        "{e}"
    );
    let e = err(&format!("{site}\nheading_deg = 10.0"));
    assert!(
        e.contains("launch.heading_deg") && e.contains("initial speed"),
        "{e}"
    );
    let e = err("latitude_deg = 0.0\nazimuth_deg = 90.0");
    assert!(
        e.contains("launch.longitude_deg") && e.contains("required"),
        "{e}"
    );
    let e = err(&format!("{site}\nspeed_relative_mps = -5.0"));
    assert!(e.contains("launch.speed_relative_mps"), "{e}");
}

const ORBIT_ELEMENTS: &str = "[launch.orbit]\nsemi_major_axis_m = 7.2e6\neccentricity = 0.05\ninclination_deg = 51.6\nraan_deg = 30.0\nargument_of_perigee_deg = 40.0\ntrue_anomaly_deg = 60.0";

#[test]
fn an_orbit_start_reproduces_its_elements_at_t0() {
    let run = start(&problem(ORBIT_ELEMENTS, "steering.pitch = { c0 = -90.0 }"));
    let rel = |v: Var, want: f64| {
        let got = at0(&run, v);
        assert!(
            ((got - want) / want).abs() < 1e-9,
            "{}: {got} vs {want}",
            v.key()
        );
    };
    rel(Var::SemiMajorAxis, 7.2e6);
    rel(Var::Eccentricity, 0.05);
    rel(Var::Inclination, 51.6);
    rel(Var::Raan, 30.0);
    rel(Var::ArgumentOfPerigee, 40.0);
    rel(Var::TrueAnomaly, 60.0);
    assert_eq!(run.status, post_opt::RunStatus::Completed);

    // Apogee and perigee altitudes above the equatorial radius.
    let req = 6.378166e6;
    let run = start(&problem(
        "[launch.orbit]\napogee_altitude_m = 400e3\nperigee_altitude_m = 200e3\ninclination_deg = 28.5\ntrue_anomaly_deg = 10.0",
        "",
    ));
    let ha = at0(&run, Var::ApogeeAltitude);
    let hp = at0(&run, Var::PerigeeAltitude);
    assert!(((ha - 400e3) / (req + 400e3)).abs() < 1e-9, "{ha}");
    assert!(((hp - 200e3) / (req + 200e3)).abs() < 1e-9, "{hp}");
}

#[test]
fn orbit_elements_that_are_no_bound_orbit_above_the_surface_are_errors() {
    let err = |orbit: &str| {
        post_opt::problem::build::parse_toml("t.toml", &problem(orbit, ""))
            .unwrap_err()
            .to_string()
    };
    let e = err(&ORBIT_ELEMENTS.replace("eccentricity = 0.05", "eccentricity = 1.0"));
    assert!(
        e.contains("launch.orbit.eccentricity") && e.contains("below 1"),
        "{e}"
    );
    let e = err(&ORBIT_ELEMENTS.replace("7.2e6", "6.0e6"));
    assert!(
        e.contains("launch.orbit.semi_major_axis_m") && e.contains("below the surface"),
        "{e}"
    );
    let e = err(
        "[launch.orbit]\napogee_altitude_m = 100e3\nperigee_altitude_m = 300e3\ninclination_deg = 0.0",
    );
    assert!(e.contains("launch.orbit.apogee_altitude_m"), "{e}");
    let e = err("[launch.orbit]\nsemi_major_axis_m = 7e6\ninclination_deg = 0.0");
    assert!(
        e.contains("launch.orbit") && e.contains("semi_major_axis_m and eccentricity"),
        "{e}"
    );
    // A bound orbit whose perigee is under the ground, started past it.
    let e = err(
        "[launch.orbit]\nperigee_altitude_m = -200e3\napogee_altitude_m = 600e3\ninclination_deg = 0.0\ntrue_anomaly_deg = 0.0",
    );
    assert!(
        e.contains("launch.orbit.true_anomaly_deg") && e.contains("below the surface"),
        "{e}"
    );
    let e = err(&format!("latitude_deg = 3.0\n{ORBIT_ELEMENTS}"));
    assert!(
        e.contains("launch.latitude_deg") && e.contains("orbit gives"),
        "{e}"
    );
}
