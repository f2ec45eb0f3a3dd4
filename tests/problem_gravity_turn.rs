//! problems/gravity_turn.toml: a three-stage solid launcher flown
//! MITRE-style (vertical rise, kick, zero-α gravity turn, coast, third
//! stage), targeted to burnout altitude, flight-path angle and inclination
//! by both methods; its instantaneous impact points are checked against a
//! flown vacuum fall of the burnt-out first stage.
//!
//! Tolerance budget: targets within their file tolerances (10 m, 0.01°,
//! 0.01°). Impact point of the fall: the flown fall and the two-body
//! estimate share μ, the spheroid and the rotation (J2 and air off in the
//! fall), so they differ only by RK4 error (0.5-s steps) and event
//! location: measured 0.3 mm and 2e-7 s; budget 1 m and 1 ms.

mod common;

use nalgebra::Vector3;
use post_opt::models::planet::Planet;
use post_opt::nlp::SimNlp;
use post_opt::optim::{Method, Nlp};
use post_opt::state::Var;
use post_opt::{RunOptions, RunStatus, Simulator};

fn nlp() -> SimNlp {
    common::nlp_of("problems/gravity_turn.toml")
}

#[test]
fn both_methods_target_burnout_altitude_flight_path_angle_and_inclination() {
    let nlp = nlp();
    for method in [Method::Sqp, Method::Pgm] {
        let sol = common::solve_converged(&nlp, method);
        let run = nlp.run_at(&sol.x, false).unwrap();
        assert_eq!(run.status, RunStatus::Completed);
        let f = run.final_state().unwrap();
        assert!((f.get(Var::Altitude) - 200_000.0).abs() <= 10.0);
        assert!((f.display(Var::FlightPathInertial) - 2.0).abs() <= 0.01);
        assert!((f.display(Var::Inclination) - 38.0).abs() <= 0.01);
        // In orbit: perigee above the atmosphere, below the apogee; the
        // inclination cannot be below the launch latitude; no impact point.
        let (hp, ha) = (f.get(Var::PerigeeAltitude), f.get(Var::ApogeeAltitude));
        assert!(hp > 120e3 && hp < ha, "{hp} {ha}");
        assert!(f.get(Var::ImpactLatitude).is_nan());
        // The burnt-out stages fall downrange of their burnout, in order.
        let s1 = run.phase_end("stage1_burn").unwrap();
        let s2 = run.phase_end("stage2_burn").unwrap();
        let (d1, d2) = (s1.get(Var::ImpactDownrange), s2.get(Var::ImpactDownrange));
        assert!(d1 > s1.get(Var::Downrange) + 100e3, "{d1}");
        assert!(d2 > s2.get(Var::Downrange) + 500e3 && d2 > d1, "{d2}");
        println!(
            "{}: {} iterations, {} simulations; orbit {:.0} x {:.0} km; stage 1 falls {:.0} km, stage 2 {:.0} km downrange",
            method.name(),
            sol.iterations,
            sol.evaluations,
            hp / 1e3,
            ha / 1e3,
            d1 / 1e3,
            d2 / 1e3
        );
    }
}

#[test]
fn the_impact_point_is_where_a_vacuum_fall_lands() {
    let nlp = nlp();
    let x0: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    let run = nlp.run_at(&x0, false).unwrap();
    let b = run.phase_end("stage1_burn").unwrap();
    let t_b = b.get(Var::Time);

    // The burnout state as a launch state: planet-fixed position, and the
    // inertial velocity in the geodetic north/east/up axes there.
    let planet = Planet::fisher_1960();
    let (lat, lon) = (b.get(Var::Latitude), b.get(Var::Longitude));
    let (s, c) = (planet.rotation_rate_radps * t_b).sin_cos();
    let v = Vector3::new(
        b.get(Var::VelocityInertialX),
        b.get(Var::VelocityInertialY),
        b.get(Var::VelocityInertialZ),
    );
    let v_fixed_axes = Vector3::new(c * v.x + s * v.y, -s * v.x + c * v.y, v.z);
    let (n, e, u) = Planet::ned_axes(lat, lon);
    let (vn, ve, vu) = (
        v_fixed_axes.dot(&n),
        v_fixed_axes.dot(&e),
        v_fixed_axes.dot(&u),
    );
    let fall = format!(
        r#"
[planet]
model = "fisher_1960"
j2 = 0.0
[atmosphere]
model = "none"
[launch]
latitude_deg = {lat_deg:.15}
longitude_deg = {lon_deg:.15}
altitude_m = {alt:.9}
speed_inertial_mps = {speed:.12}
flight_path_angle_deg = {fpa:.15}
heading_deg = {heading:.15}
azimuth_deg = 90.0
[[vehicle]]
name = "stage"
structure_mass_kg = 2500.0
propellant_mass_kg = 0.0
[[vehicle.engine]]
thrust_vac_n = 1.0
isp_vac_s = 100.0
[[phase]]
name = "fall"
step_s = 0.5
throttle = 0.0
end = {{ variable = "time_s", value = 5000.0 }}
"#,
        lat_deg = lat.to_degrees(),
        lon_deg = lon.to_degrees(),
        alt = b.get(Var::Altitude),
        speed = v.norm(),
        fpa = vu.atan2(vn.hypot(ve)).to_degrees(),
        heading = ve.atan2(vn).to_degrees(),
    );
    let (problem, _) = common::parse(&fall);
    let fell = Simulator::new(problem).run(RunOptions::default()).unwrap();
    assert_eq!(fell.status, RunStatus::GroundImpact);
    let land = fell.final_state().unwrap();

    let on_ground = |lat: f64, lon: f64| planet.geodetic_to_fixed(lat, lon, 0.0);
    let predicted = on_ground(b.get(Var::ImpactLatitude), b.get(Var::ImpactLongitude));
    let flown = on_ground(land.get(Var::Latitude), land.get(Var::Longitude));
    let miss = (predicted - flown).norm();
    let dt = (land.get(Var::Time) - b.get(Var::ImpactTimeToGo)).abs();
    println!("impact point: flown fall {miss:.3e} m from the estimate, time {dt:.3e} s");
    assert!(miss < 1.0, "impact points {miss} m apart");
    assert!(dt < 1e-3, "times of flight differ by {dt} s");
    // And it is a real fall: hundreds of kilometres, minutes.
    assert!(b.get(Var::ImpactDownrange) - b.get(Var::Downrange) > 100e3);
    assert!(land.get(Var::Time) > 100.0);
}
