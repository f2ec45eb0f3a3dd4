//! Steering laws and references: pitch from the local horizontal, along the
//! inertial or the planet-relative velocity, piecewise-linear tables, the
//! linear- and bilinear-tangent laws (with their singular denominator), and
//! the sign of yaw.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Method;
use post_opt::state::Var;

/// A vacuum upper stage from 120 km at 3 km/s, burning to depletion.
fn upper_stage(steering: &str, planet: &str) -> String {
    format!(
        r#"{planet}
[atmosphere]
model = "none"
[launch]
latitude_deg = 0.0
longitude_deg = 0.0
altitude_m = 120000.0
azimuth_deg = 90.0
speed_inertial_mps = 3000.0
flight_path_angle_deg = 5.0
[[vehicle]]
name = "upper"
structure_mass_kg = 2000.0
propellant_mass_kg = 8000.0
[[vehicle.engine]]
thrust_vac_n = 100e3
isp_vac_s = 340.0
[[phase]]
name = "burn"
vehicle = "upper"
step_s = 2.0
{steering}
end = {{ variable = "propellant_mass_kg", value = 0.0 }}
"#
    )
}

fn fly(text: &str) -> post_opt::Run {
    let run = common::fly(common::parse(text).0, true);
    assert_eq!(run.status, post_opt::RunStatus::Completed);
    run
}

fn deg(p: &post_opt::sim::TrajectoryPoint, v: Var) -> f64 {
    p.values[v.index()] * v.display_scale()
}

#[test]
fn pitch_from_the_local_horizontal_turns_with_the_downrange_angle() {
    // On a sphere that does not turn, the flight stays in the launch plane:
    // the launch-frame pitch is −90° + θ − (the central angle flown).
    let planet = "[planet]\nrotation_rate_radps = 0.0";
    let run = fly(&upper_stage(
        "steering = { reference = \"local_horizontal\", pitch = { c0 = 10.0 } }",
        planet,
    ));
    let r_eq = 6.378166e6;
    for p in run.trajectory.iter().step_by(20) {
        let phi_deg = (p.values[Var::Downrange.index()] / r_eq).to_degrees();
        let want = -90.0 + 10.0 - phi_deg;
        assert!(
            (deg(p, Var::Pitch) - want).abs() < 1e-6,
            "{} vs {want}",
            deg(p, Var::Pitch)
        );
    }
    let end = run.trajectory.last().unwrap();
    assert!(end.values[Var::Downrange.index()] > 1.0e6);
}

#[test]
fn pitch_along_the_velocity_costs_exactly_the_cosine_of_its_offset() {
    // Flown along the velocity from a 5° climb the stage falls back to the
    // ground; the budget holds up to the impact all the same.
    let end = |pitch: f64| {
        let text = upper_stage(
            &format!("steering = {{ reference = \"velocity\", pitch = {{ c0 = {pitch} }} }}"),
            "",
        );
        let run = common::fly(common::parse(&text).0, false);
        run.final_state().unwrap().clone()
    };
    let along = end(0.0);
    assert!(along.get(Var::SteeringLoss).abs() < 1e-6);
    let off = end(5.0);
    let ratio = off.get(Var::SteeringLoss) / off.get(Var::IdealDeltaV);
    let want = 1.0 - 5f64.to_radians().cos();
    assert!(((ratio - want) / want).abs() < 1e-9, "{ratio} vs {want}");
}

#[test]
fn pitch_along_the_relative_velocity_flies_at_zero_angle_of_attack() {
    // Through the air of a turning planet (no wind): the relative velocity
    // is the air velocity.
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let gravity_turn = "steering.alpha = { c0 = 0.0 }";
    assert!(text.contains(gravity_turn));
    let text = text.replace(
        gravity_turn,
        "steering = { reference = \"relative_velocity\", pitch = { c0 = 0.0 }, yaw = { c0 = 0.0 }, roll = { c0 = 0.0 } }",
    );
    let (p, _) = common::parse(&text);
    let i = p
        .phases
        .iter()
        .position(|p| p.name == "gravity_turn")
        .unwrap();
    let run = common::fly(p, true);
    let mut n = 0;
    for p in run.trajectory.iter().filter(|p| p.phase == i) {
        assert!(
            deg(p, Var::AlphaDeg).abs() < 1e-6,
            "{}",
            deg(p, Var::AlphaDeg)
        );
        n += 1;
    }
    assert!(n > 20);
}

#[test]
fn a_steering_table_interpolates_clamps_or_extrapolates_and_reports_its_edge() {
    let table = |extra: &str| {
        upper_stage(
            &format!(
                "steering.pitch = {{ variable = \"time_since_phase_s\", values = [0.0, 100.0, 200.0], angles_deg = [-60.0, -80.0, -100.0]{extra} }}"
            ),
            "",
        )
    };
    let want = |t: f64, linear: bool| match t {
        t if t <= 100.0 => -60.0 - 0.2 * t,
        t if t <= 200.0 || linear => -80.0 - 0.2 * (t - 100.0),
        _ => -100.0,
    };
    for (extra, linear) in [("", false), (", extrapolate = \"linear\"", true)] {
        let run = fly(&table(extra));
        for p in &run.trajectory {
            let t = p.values[Var::TimeSincePhase.index()];
            assert!(
                (deg(p, Var::Pitch) - want(t, linear)).abs() < 1e-9,
                "t = {t}: {} vs {}",
                deg(p, Var::Pitch),
                want(t, linear)
            );
        }
        // The burn lasts 266.7 s: 66.7 s beyond the table, whichever way.
        let edges: Vec<_> = run.table_edges().collect();
        assert_eq!(edges.len(), 1, "{edges:?}");
        let (phase, e) = edges[0];
        assert_eq!((phase, e.table.as_str()), ("burn", "steering.pitch"));
        assert_eq!(e.axis, Var::TimeSincePhase);
        assert!((e.above - 66.74).abs() < 0.01, "{}", e.above);
        // Counted from the crossing, located at the last breakpoint.
        assert!((e.duration_s - e.above).abs() < 1e-6, "{}", e.duration_s);
    }
}

/// The tangent law's problem: reach 200 km horizontally at the highest
/// speed, over a planet so large and a gravity so uniform that the ground is
/// flat, where the linear-tangent law is the optimal steering (Bryson &
/// Ho, the linear tangent law) and no cubic can beat it.
fn tangent_problem(pitch: &str, variables: &[(&str, f64)]) -> String {
    let flat = "[planet]\nmodel = \"custom\"\nradius_m = 6.378e9\nmu_m3ps2 = 3.986e20\n\
                rotation_rate_radps = 0.0\ngravity = \"uniform\"\nuniform_gravity_mps2 = 9.0";
    let mut text = upper_stage(&format!("steering.pitch = {pitch}"), flat);
    text.push_str("[optimize]\nmax_iterations = 150\n");
    for (name, typical) in variables {
        text.push_str(&format!(
            "[[optimize.variable]]\npath = \"phase.burn.steering.pitch.{name}\"\ntypical = {typical}\n"
        ));
    }
    text.push_str(
        "[optimize.objective]\nvariable = \"velocity_inertial_norm_mps\"\nsense = \"maximize\"\n\
         [[optimize.constraint]]\nvariable = \"altitude_m\"\ntarget = 200000.0\ntolerance = 1.0\n\
         [[optimize.constraint]]\nvariable = \"flight_path_angle_inertial_deg\"\ntarget = 0.0\ntolerance = 1e-3\n",
    );
    text
}

fn best_speed(text: &str, method: Method) -> f64 {
    let (_, file) = common::parse(text);
    let nlp = SimNlp::new("t.toml", text, &file).unwrap_or_else(|e| panic!("{e}"));
    common::solve_converged(&nlp, method).objective
}

#[test]
fn linear_tangent_steering_beats_the_best_cubic_on_a_vacuum_upper_stage() {
    let cubic = tangent_problem(
        "{ c0 = -70.0, c1 = -0.05 }",
        &[("c0", 10.0), ("c1", 0.05), ("c2", 0.001), ("c3", 1e-6)],
    );
    let linear = tangent_problem("{ a = 0.6, b = -0.003 }", &[("a", 0.1), ("b", 0.001)]);
    let mut best = f64::NEG_INFINITY;
    for method in [Method::Sqp, Method::Pgm] {
        let cub = best_speed(&cubic, method);
        let lin = best_speed(&linear, method);
        assert!(
            lin >= cub,
            "{}: linear tangent {lin} < cubic {cub}",
            method.name()
        );
        assert!((7555.0..7570.0).contains(&lin), "{lin}");
        best = best.max(lin);
    }
    // With d free the law includes the linear one: as good, within what
    // the 1-m / 1e-3° tolerances leave to the solver.
    let bilinear = tangent_problem(
        "{ a = 0.6, b = -0.003 }",
        &[("a", 0.1), ("b", 0.001), ("d", 0.001)],
    );
    let bil = best_speed(&bilinear, Method::Sqp);
    assert!(bil >= best - 0.3, "bilinear {bil} < linear {best}");
}

#[test]
fn a_tangent_denominator_that_reaches_zero_is_an_error_naming_the_law() {
    // c + d·t = 1 − 0.01·t vanishes 100 s into the 267-s burn.
    let (p, _) = common::parse(&upper_stage(
        "steering.pitch = { a = 0.5, b = 0.0, d = -0.01 }",
        "",
    ));
    let e = post_opt::Simulator::new(p)
        .run(post_opt::RunOptions { record: false })
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("phase 'burn', steering.pitch") && msg.contains("100.000 s into the phase"),
        "{msg}"
    );
    let e = post_opt::problem::build::parse_toml(
        "t.toml",
        &upper_stage("steering.pitch = { a = 0.5, b = 0.0, c = -1.0 }", ""),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("steering.pitch.c") && e.contains("c > 0"), "{e}");
    let e = post_opt::problem::build::parse_toml(
        "t.toml",
        &upper_stage("steering.yaw = { a = 0.5, b = 0.0 }", ""),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("steering.yaw"), "{e}");
}

#[test]
fn yaw_is_positive_to_the_right_of_the_downrange_direction() {
    // Launched east on the equator, a positive yaw turns the heading south.
    let heading = |yaw: f64| {
        let run = fly(&upper_stage(
            &format!("steering = {{ pitch = {{ c0 = -80.0 }}, yaw = {{ c0 = {yaw} }} }}"),
            "",
        ));
        run.final_state()
            .unwrap()
            .get(Var::HeadingInertial)
            .to_degrees()
    };
    let (right, straight, left) = (heading(10.0), heading(0.0), heading(-10.0));
    assert!((straight - 90.0).abs() < 1e-6, "{straight}");
    assert!(right > 92.0 && left < 88.0, "{right} / {left}");
}

#[test]
fn the_local_horizontal_stays_downrange_past_a_quarter_orbit() {
    // A circular equatorial orbit around a sphere that does not turn, a
    // 1-N engine held along the local horizontal for half a revolution:
    // the launch-frame pitch is −90° − (the angle flown around).
    let text = upper_stage(
        "steering = { reference = \"local_horizontal\", pitch = { c0 = 0.0 } }",
        "[planet]\nrotation_rate_radps = 0.0",
    )
    .replace(
        "latitude_deg = 0.0\nlongitude_deg = 0.0\naltitude_m = 120000.0\nazimuth_deg = 90.0\nspeed_inertial_mps = 3000.0\nflight_path_angle_deg = 5.0",
        "[launch.orbit]\nsemi_major_axis_m = 6.7e6\neccentricity = 0.0\ninclination_deg = 0.0",
    )
    .replace("thrust_vac_n = 100e3", "thrust_vac_n = 1.0")
    .replace(
        "end = { variable = \"propellant_mass_kg\", value = 0.0 }",
        "end = { variable = \"time_s\", value = 3000.0 }",
    )
    .replace("step_s = 2.0", "step_s = 10.0");
    assert!(text.contains("[launch.orbit]") && text.contains("value = 3000.0"));
    let run = fly(&text);
    let mut past_quarter = 0;
    let around = |p: &post_opt::sim::TrajectoryPoint| {
        let v = |k: Var| p.values[k.index()];
        v(Var::PositionInertialY)
            .atan2(v(Var::PositionInertialX))
            .to_degrees()
            .rem_euclid(360.0)
    };
    let start = around(&run.trajectory[0]);
    for p in &run.trajectory {
        let nu = (around(p) - start).rem_euclid(360.0);
        let want = -90.0 - nu;
        let diff = (deg(p, Var::Pitch) - want).rem_euclid(360.0);
        let diff = diff.min(360.0 - diff);
        assert!(
            diff < 1e-6,
            "ν = {nu}: pitch {} vs {want}",
            deg(p, Var::Pitch)
        );
        if nu > 90.0 {
            past_quarter += 1;
        }
    }
    assert!(
        past_quarter > 50,
        "the orbit stays short of a quarter ({past_quarter})"
    );
}
