//! val: unpowered orbits. A spherical planet conserves energy and angular
//! momentum (adaptive Dormand–Prince, one day, 1e-9 relative); a J2 planet
//! regresses the node at the textbook rate
//! dΩ/dt = −(3/2) n J2 (R/p)² cos i (secular, first order in J2).
//!
//! Tolerance budget: conservation 1e-9 (integrator at rel_tol 1e-12, ~1,500
//! steps); nodal rate 1% (first-order theory; J2² and short-period terms are
//! ~0.1%, the fit over 15 orbits averages the latter).

mod common;

use post_opt::state::Var;

const MU: f64 = 3.986_004_418e14;
const RE: f64 = 6_378_137.0;

fn orbit_problem(
    j2: f64,
    alt_m: f64,
    speed_factor: f64,
    fpa_deg: f64,
    heading_deg: f64,
    hours: f64,
) -> String {
    let v = speed_factor * (MU / (RE + alt_m)).sqrt();
    format!(
        r#"
[planet]
model = "custom"
radius_m = {RE}
mu_m3ps2 = {MU}
j2 = {j2}
rotation_rate_radps = 7.292115e-5

[atmosphere]
model = "none"

[launch]
latitude_deg = 0.0
longitude_deg = 10.0
altitude_m = {alt_m}
azimuth_deg = 90.0
speed_inertial_mps = {v}
flight_path_angle_deg = {fpa_deg}
heading_deg = {heading_deg}

[[vehicle]]
name = "satellite"
structure_mass_kg = 1000.0
propellant_mass_kg = 0.0

[[phase]]
name = "coast"
integrator = "dopri5"
tolerance = 1e-12
step_s = 10.0
max_step_s = 120.0
max_duration_s = 200000.0
end = {{ variable = "time_s", value = {} }}
"#,
        hours * 3600.0
    )
}

fn energy_and_momentum(v: &[f64]) -> (f64, f64) {
    let r = [
        v[Var::PositionInertialX.index()],
        v[Var::PositionInertialY.index()],
        v[Var::PositionInertialZ.index()],
    ];
    let u = [
        v[Var::VelocityInertialX.index()],
        v[Var::VelocityInertialY.index()],
        v[Var::VelocityInertialZ.index()],
    ];
    let rn = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let e = 0.5 * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) - MU / rn;
    let h = [
        r[1] * u[2] - r[2] * u[1],
        r[2] * u[0] - r[0] * u[2],
        r[0] * u[1] - r[1] * u[0],
    ];
    (e, (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt())
}

#[test]
fn spherical_orbit_conserves_energy_and_momentum_for_a_day() {
    let (p, _) = common::parse(&orbit_problem(0.0, 400e3, 1.05, 3.0, 60.0, 24.0));
    let run = common::fly(p, true);
    assert_eq!(run.final_state().unwrap().get(Var::Time), 86_400.0);
    let (e0, h0) = energy_and_momentum(&run.trajectory[0].values);
    let mut worst = (0.0f64, 0.0f64);
    for pt in &run.trajectory {
        let (e, h) = energy_and_momentum(&pt.values);
        worst.0 = worst.0.max(((e - e0) / e0).abs());
        worst.1 = worst.1.max(((h - h0) / h0).abs());
    }
    assert!(worst.0 < 1e-9, "energy drift {:e}", worst.0);
    assert!(worst.1 < 1e-9, "angular momentum drift {:e}", worst.1);
    // An eccentric orbit was really flown: the radius varies by > 100 km.
    let radii: Vec<f64> = run
        .trajectory
        .iter()
        .map(|p| p.values[Var::Radius.index()])
        .collect();
    let span = radii.iter().cloned().fold(f64::MIN, f64::max)
        - radii.iter().cloned().fold(f64::MAX, f64::min);
    assert!(span > 100e3, "radius span {span}");
}

#[test]
fn j2_nodal_regression_matches_theory() {
    let j2 = 1.082_63e-3;
    let inc_deg: f64 = 51.6;
    // At the equator, heading = 90° − inclination.
    let (p, _) = common::parse(&orbit_problem(j2, 500e3, 1.0, 0.0, 90.0 - inc_deg, 24.0));
    let run = common::fly(p, true);
    let t: Vec<f64> = run
        .trajectory
        .iter()
        .map(|p| p.values[Var::Time.index()])
        .collect();
    let mut raan: Vec<f64> = run
        .trajectory
        .iter()
        .map(|p| p.values[Var::Raan.index()])
        .collect();
    for i in 1..raan.len() {
        while raan[i] - raan[i - 1] > std::f64::consts::PI {
            raan[i] -= std::f64::consts::TAU;
        }
        while raan[i] - raan[i - 1] < -std::f64::consts::PI {
            raan[i] += std::f64::consts::TAU;
        }
    }
    // Least-squares slope.
    let n = t.len() as f64;
    let (mt, mr) = (t.iter().sum::<f64>() / n, raan.iter().sum::<f64>() / n);
    let num: f64 = t.iter().zip(&raan).map(|(a, b)| (a - mt) * (b - mr)).sum();
    let den: f64 = t.iter().map(|a| (a - mt).powi(2)).sum();
    let rate = num / den;
    let a = RE + 500e3;
    let mean_motion = (MU / a.powi(3)).sqrt();
    let expected = -1.5 * mean_motion * j2 * (RE / a).powi(2) * inc_deg.to_radians().cos();
    assert!(
        ((rate - expected) / expected).abs() < 0.01,
        "rate {rate:e} rad/s vs {expected:e}"
    );
    let inc = run.final_state().unwrap().display(Var::Inclination);
    assert!((inc - inc_deg).abs() < 0.05, "inclination {inc}");
}
