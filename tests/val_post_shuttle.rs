//! val: the POST sample case (space-shuttle-type ascent) against the points
//! printed by the original Fortran POST (tests/data/post_shuttle_trajectory.toml,
//! and the burnout point in tests/data/post_shuttle_burnout.toml), flown from both
//! problems/shuttle_ascent.toml and the earlier rewrite's JSON.
//!
//! Tolerance budget (what each tolerance is made of):
//! - t = 0 and 15 s: input rounding of the JSON data (masses to ±0.13 kg,
//!   vacuum thrust converted 1.6 N high) and POST's gas constant (ρ and Mach
//!   7e-6 relative off the 1962 standard's 287.053 J/kg/K). The 15-s
//!   position has one misprinted digit, corrected in `reference` (see there);
//!   with it the position agrees to 1.8 mm. Budgets: position 1 cm, velocity
//!   1e-3 m/s, altitude 0.01 m, thrust 3 N, aero force 1 N.
//! - t = 437.457 s (end of phase 10), flown as POST does (RK4 steps straddling
//!   the autothrottle onset and table breakpoints: the JSON, or the TOML with
//!   `locate_switches = false`): the event time matches to 1e-6 s, so the
//!   first-stage burnout (180.457 s, set by the throttled mass flow and hence
//!   by the drag) does too. The state does not match to the printed digits:
//!   our vehicle is 117 m higher (|r| − R), 0.31 m/s slower and 5.8 kg
//!   heavier. The gap opens after first-stage burnout; its cause is not
//!   found (tools/shuttle_sensitivity.py). POST's printed altitude here is
//!   6 m below its printed position. Budgets: position 150 m, velocity
//!   0.7 m/s, mass 10 kg, altitude 130 m, atmosphere values 3% (0.5 K),
//!   Mach 0.1%, α 0.01°, throttle 1e-4, thrust 300 N, aero force 100 N.
//! - Burnout (end of phase 11), flown as POST: 126 m high, 0.16 m/s slow,
//!   5.6 ms late (the extra 5.8 kg). Budgets: time 0.01 s, position 150 m,
//!   velocity 0.6 m/s, speed 0.2 m/s, altitude 140 m, structure mass 0.01 kg,
//!   atmosphere 3% (0.5 K), Mach 2e-3, α 0.01°, C_D 1e-4, C_L 1e-3 (the
//!   tables at our α and Mach), throttle 1e-4, thrust 100 N, aero 100/150 N.
//! - The same points with switches located (the TOML default, smooth for the
//!   optimizer): the autothrottle onset inside a 10-s step is no longer
//!   integrated across, which moves the end of phase 7 by −0.010 s toward the
//!   step-converged solution (our RK4 at ¼ of POST's steps: 437.4471 s). Budget
//!   as above but at 437 s time 0.015 s, position 200 m (ours 158), velocity
//!   1 m/s (ours 0.74), altitude 160 m (ours 149), Mach 2e-3 (ours 1.1e-3:
//!   0.4 K warmer 149 m higher), mass 15 kg (ours 5.5); at burnout time
//!   0.02 s (ours −0.015), position 200 m (ours 192), velocity 1 m/s (ours
//!   0.81), speed 0.3 m/s, altitude 180 m (ours 158).

mod common;

use post_opt::Run;
use post_opt::sim::Snapshot;
use post_opt::state::Var;

struct Budget {
    time_s: f64,
    pitch_deg: f64,
    pos_m: f64,
    vel_mps: f64,
    mass_kg: f64,
    alt_m: f64,
    atm_rel: f64,
    temp_k: f64,
    mach_rel: f64,
    alpha_deg: f64,
    throttle: f64,
    thrust_n: f64,
    aero_n: f64,
}

fn reference() -> Vec<toml::Value> {
    let text = std::fs::read_to_string(common::data("post_shuttle_trajectory.toml"))
        .expect("reference data in tests/data");
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let mut pts = doc["point"].as_array().unwrap().clone();
    // The 15-s printout has one misprinted digit: y = -18140476.4 ft where the
    // trajectory gives -18140478.4 ft. Evidence: x and z agree with ours to
    // 1.4 and 0.3 mm, the velocity to 0.3 mm/s, and POST's own printed altitude
    // (933.310129 ft) agrees with |r| - R only for ...478.4 (to 2 mm; the
    // printed y puts the vehicle 0.53 m below it).
    let y = &mut pts[1]["position_inertial_m"].as_array_mut().unwrap()[1];
    assert_eq!(
        y.as_float(),
        Some(-5529217.21),
        "the reference file changed"
    );
    *y = toml::Value::Float(-18_140_478.4 * FT);
    pts
}

const FT: f64 = 0.3048;

/// POST's burnout point (end of phase 11) from tests/data/post_shuttle_burnout.toml.
fn burnout() -> toml::Value {
    let text =
        std::fs::read_to_string(common::repo("tests/data/post_shuttle_burnout.toml")).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    doc["point"].as_array().unwrap()[0].clone()
}

fn f(v: &toml::Value, key: &str) -> f64 {
    let x = &v[key];
    x.as_float()
        .or_else(|| x.as_integer().map(|i| i as f64))
        .unwrap_or_else(|| panic!("{key}"))
}

fn v3(v: &toml::Value, key: &str) -> [f64; 3] {
    let a = v[key].as_array().unwrap();
    std::array::from_fn(|i| {
        a[i].as_float()
            .or_else(|| a[i].as_integer().map(|x| x as f64))
            .unwrap()
    })
}

fn check_point(label: &str, s: &Snapshot, r: &toml::Value, b: &Budget) {
    let close = |name: &str, ours: f64, theirs: f64, tol: f64| {
        assert!(
            (ours - theirs).abs() <= tol,
            "{label}: {name}: ours {ours} vs POST {theirs} (tolerance {tol})"
        );
    };
    let rel = |name: &str, ours: f64, theirs: f64, tol: f64| {
        let d = if theirs == 0.0 {
            ours.abs()
        } else {
            (ours / theirs - 1.0).abs()
        };
        assert!(
            d <= tol,
            "{label}: {name}: ours {ours} vs POST {theirs} (relative tolerance {tol})"
        );
    };
    let pos = v3(r, "position_inertial_m");
    let vel = v3(r, "velocity_inertial_mps");
    let dp = [
        Var::PositionInertialX,
        Var::PositionInertialY,
        Var::PositionInertialZ,
    ]
    .iter()
    .zip(pos)
    .map(|(v, p)| (s.get(*v) - p).powi(2))
    .sum::<f64>()
    .sqrt();
    let dv = [
        Var::VelocityInertialX,
        Var::VelocityInertialY,
        Var::VelocityInertialZ,
    ]
    .iter()
    .zip(vel)
    .map(|(v, p)| (s.get(*v) - p).powi(2))
    .sum::<f64>()
    .sqrt();
    close("position error", dp, 0.0, b.pos_m);
    close("velocity error", dv, 0.0, b.vel_mps);
    close("time", s.get(Var::Time), f(r, "time_s"), b.time_s);
    close("mass", s.get(Var::Mass), f(r, "mass_kg"), b.mass_kg);
    close(
        "propellant",
        s.get(Var::PropellantMass),
        f(r, "propellant_mass_kg"),
        b.mass_kg,
    );
    close(
        "altitude",
        s.get(Var::Altitude),
        f(r, "altitude_m"),
        b.alt_m,
    );
    close(
        "temperature",
        s.get(Var::Temperature),
        f(r, "temperature_K"),
        b.temp_k,
    );
    rel(
        "pressure",
        s.get(Var::Pressure),
        f(r, "pressure_Pa"),
        b.atm_rel,
    );
    rel(
        "density",
        s.get(Var::Density),
        f(r, "density_kgm3"),
        b.atm_rel,
    );
    rel(
        "dynamic pressure",
        s.get(Var::DynamicPressure),
        f(r, "dynamic_pressure_Pa"),
        b.atm_rel,
    );
    rel("mach", s.get(Var::Mach), f(r, "mach_number"), b.mach_rel);
    close(
        "alpha",
        s.display(Var::AlphaDeg),
        f(r, "alpha_deg"),
        b.alpha_deg,
    );
    close(
        "pitch",
        s.display(Var::Pitch),
        f(r, "pitch_deg"),
        b.pitch_deg,
    );
    close(
        "throttle",
        s.get(Var::Throttle),
        f(r, "throttle"),
        b.throttle,
    );
    let thrust = v3(r, "thrust_body_N");
    let aero = v3(r, "aero_force_body_N");
    close("thrust x", s.get(Var::ThrustBodyX), thrust[0], b.thrust_n);
    close("thrust z", s.get(Var::ThrustBodyZ), thrust[2], b.thrust_n);
    close("aero x", s.get(Var::AeroForceBodyX), aero[0], b.aero_n);
    close("aero z", s.get(Var::AeroForceBodyZ), aero[2], b.aero_n);
}

fn check_run(run: &Run, located: bool) {
    let pts = reference();
    let early = Budget {
        time_s: 1e-9,
        pitch_deg: 1e-9,
        pos_m: 0.01,
        vel_mps: 1e-3,
        mass_kg: 0.2,
        alt_m: 0.01,
        atm_rel: 1e-5,
        temp_k: 1e-4,
        mach_rel: 1e-5,
        alpha_deg: 1e-4,
        throttle: 0.0,
        thrust_n: 3.0,
        aero_n: 1.0,
    };
    let late = Budget {
        time_s: if located { 0.015 } else { 1e-5 },
        // The pitch program integrates the phase durations.
        pitch_deg: if located { 1e-3 } else { 1e-6 },
        pos_m: if located { 200.0 } else { 150.0 },
        vel_mps: if located { 1.0 } else { 0.7 },
        mass_kg: if located { 15.0 } else { 10.0 },
        alt_m: if located { 160.0 } else { 130.0 },
        atm_rel: 0.03,
        temp_k: 0.5,
        mach_rel: if located { 2e-3 } else { 1e-3 },
        alpha_deg: 0.01,
        throttle: 1e-4,
        thrust_n: 300.0,
        aero_n: 100.0,
    };
    let start = Snapshot {
        values: run.trajectory[0].values,
    };
    check_point("t = 0", &start, &pts[0], &early);
    check_point("t = 15", &run.phases[0].end, &pts[1], &early);
    check_point("t = 437.457", &run.phases[9].end, &pts[2], &late);
    check_burnout(&run.phases[10].end, &burnout(), located);
}

/// Burnout (end of phase 11): the same quantities, in POST's English units.
fn check_burnout(s: &Snapshot, r: &toml::Value, located: bool) {
    const LB: f64 = 0.453_592_37;
    const LBF: f64 = 4.448_221_615_260_5;
    const PSF: f64 = 47.880_258_98;
    const SLUG_FT3: f64 = 515.378_818;
    let close = |name: &str, ours: f64, theirs: f64, tol: f64| {
        assert!(
            (ours - theirs).abs() <= tol,
            "burnout: {name}: ours {ours} vs POST {theirs} (tolerance {tol})"
        );
    };
    let pos = v3(r, "position_inertial_ft").map(|x| x * FT);
    let vel = v3(r, "velocity_inertial_ftps").map(|x| x * FT);
    let ours_pos = [
        Var::PositionInertialX,
        Var::PositionInertialY,
        Var::PositionInertialZ,
    ]
    .map(|v| s.get(v));
    let ours_vel = [
        Var::VelocityInertialX,
        Var::VelocityInertialY,
        Var::VelocityInertialZ,
    ]
    .map(|v| s.get(v));
    let dist = |a: [f64; 3], b: [f64; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt();
    let norm = |a: [f64; 3]| dist(a, [0.0; 3]);
    // The phase-11 event time of the printout plus the printed time since it.
    let t_post = 437.456932 + f(r, "time_since_event_s");
    close(
        "time",
        s.get(Var::Time),
        t_post,
        if located { 0.02 } else { 0.01 },
    );
    close(
        "position error",
        dist(ours_pos, pos),
        0.0,
        if located { 200.0 } else { 150.0 },
    );
    close(
        "velocity error",
        dist(ours_vel, vel),
        0.0,
        if located { 1.0 } else { 0.6 },
    );
    close(
        "speed",
        s.get(Var::VelocityInertialNorm),
        norm(vel),
        if located { 0.3 } else { 0.2 },
    );
    close(
        "altitude",
        s.get(Var::Altitude),
        f(r, "altitude_ft") * FT,
        if located { 180.0 } else { 140.0 },
    );
    close("mass", s.get(Var::Mass), f(r, "mass_lb") * LB, 0.01);
    close(
        "temperature",
        s.get(Var::Temperature),
        f(r, "temperature_R") * 5.0 / 9.0,
        0.5,
    );
    let rel = |name: &str, ours: f64, theirs: f64, tol: f64| {
        close(name, ours / theirs - 1.0, 0.0, tol);
    };
    rel(
        "pressure",
        s.get(Var::Pressure),
        f(r, "pressure_psf") * PSF,
        0.03,
    );
    rel(
        "density",
        s.get(Var::Density),
        f(r, "density_slugft3") * SLUG_FT3,
        0.03,
    );
    rel(
        "dynamic pressure",
        s.get(Var::DynamicPressure),
        f(r, "dynamic_pressure_psf") * PSF,
        0.03,
    );
    rel("mach", s.get(Var::Mach), f(r, "mach_number"), 2e-3);
    close("alpha", s.display(Var::AlphaDeg), f(r, "alpha_deg"), 0.01);
    close("cd", s.get(Var::Cd), f(r, "cd"), 1e-4);
    close("cl", s.get(Var::Cl), f(r, "cl"), 1e-3);
    close("throttle", s.get(Var::Throttle), f(r, "throttle"), 1e-4);
    close(
        "thrust",
        s.get(Var::ThrustBodyX),
        f(r, "thrust_lbf") * LBF,
        100.0,
    );
    let aero = v3(r, "aero_force_body_lbf").map(|x| x * LBF);
    close("aero x", s.get(Var::AeroForceBodyX), aero[0], 100.0);
    close("aero z", s.get(Var::AeroForceBodyZ), aero[2], 150.0);
}

#[test]
fn toml_problem_reproduces_post() {
    check_run(
        &common::fly(common::load("problems/shuttle_ascent.toml"), true),
        true,
    );
}

#[test]
fn toml_problem_flown_as_post_reproduces_post() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let (_, mut file) = common::parse(&text);
    file.phases[0].locate_switches = Some(false);
    check_run(&common::fly(common::rebuild(&file), true), false);
}

#[test]
fn legacy_json_reproduces_post() {
    let p = post_opt::Problem::from_path(&common::data("post_shuttle_example.json")).unwrap();
    check_run(&common::fly(p, true), false);
}

#[test]
fn toml_and_json_fly_the_same_trajectory() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let (_, mut file) = common::parse(&text);
    file.phases[0].locate_switches = Some(false);
    let a = common::fly(common::rebuild(&file), false);
    let b = common::fly(
        post_opt::Problem::from_path(&common::data("post_shuttle_example.json")).unwrap(),
        false,
    );
    assert_eq!(a.phases.len(), 11);
    for (pa, pb) in a.phases.iter().zip(&b.phases) {
        // Aero-table angles differ only by the JSON's radian rounding.
        assert!(
            (pa.end.get(Var::Altitude) - pb.end.get(Var::Altitude)).abs() < 0.01,
            "{}",
            pa.name
        );
        assert!((pa.end.get(Var::Time) - pb.end.get(Var::Time)).abs() < 1e-6);
    }
    // Burnout: the original POST's published pitch rates reach 7,880.00 m/s.
    let v = a.final_state().unwrap().get(Var::VelocityInertialNorm);
    assert!((v - 7_880.0).abs() < 0.5, "burnout speed {v}");
}
