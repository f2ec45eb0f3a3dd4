//! Event states are smooth functions of the inputs: the burnout altitude of
//! the shuttle ascent, differentiated with respect to a pitch rate by central
//! and forward differences (step 1e-6 relative), gives the same derivative.

mod common;

use post_opt::problem::file::ProblemFile;
use post_opt::state::Var;

fn burnout_altitude(file: &ProblemFile, phase: usize, c1: f64) -> f64 {
    let mut f = file.clone();
    f.phases[phase]
        .steering
        .as_mut()
        .unwrap()
        .pitch
        .as_mut()
        .unwrap()
        .c1 = Some(c1);
    let run = common::fly(common::rebuild(&f), false);
    run.final_state().unwrap().get(Var::Altitude)
}

#[test]
fn central_and_forward_differences_agree() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let (_, file) = common::parse(&text);
    for phase in [4, 8] {
        let c1 = file.phases[phase]
            .steering
            .as_ref()
            .unwrap()
            .pitch
            .as_ref()
            .unwrap()
            .c1
            .unwrap();
        let h = 1e-6 * c1.abs();
        let f0 = burnout_altitude(&file, phase, c1);
        let fp = burnout_altitude(&file, phase, c1 + h);
        let fm = burnout_altitude(&file, phase, c1 - h);
        let central = (fp - fm) / (2.0 * h);
        let forward = (fp - f0) / h;
        assert!(
            central.abs() > 1e3,
            "phase {phase}: derivative {central} m/(deg/s) is implausibly small"
        );
        assert!(
            ((forward - central) / central).abs() < 1e-4,
            "phase {phase}: forward {forward} vs central {central}"
        );
    }
}

/// Where the angle of attack just touches a table breakpoint inside an RK4
/// step (the pitch program below makes α peak near 5° at t ≈ 48 s), the
/// trajectory stays smooth: the burnout altitude against a pitch rate shows
/// the slope change of the touch, without a jump. (Missed in-step excursions
/// and RK4 steps split at switches once made jumps of ~1 m here.)
#[test]
fn breakpoint_touch_bends_without_a_jump() {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let (_, mut file) = common::parse(&text);
    let rates = [
        (1, -0.47012275830165395),
        (2, -0.7616700020739443),
        (3, 0.1514105946932625),
        (4, -0.7109633573271303),
        (5, -0.24532657714872858),
        (6, -0.10974775061862627),
        (8, -0.1079193116516511),
        (9, -0.12795451981130201),
    ];
    for (phase, c1) in rates {
        file.phases[phase]
            .steering
            .as_mut()
            .unwrap()
            .pitch
            .as_mut()
            .unwrap()
            .c1 = Some(c1);
    }
    // Scaling this rate by 0.9895..0.9945 takes α's peak through 5°: the
    // excursion begins at 0.9899; a check of the step ends alone would see
    // it only from 0.994 on, with a jump of 0.5 m.
    let c1 = rates[0].1 * 0.992;
    let h = 1.25e-4 * rates[0].1.abs();
    // Burnout altitude, and whether α crossed 5° between 45 and 50 s.
    let fly = |x: f64| {
        let mut f = file.clone();
        f.phases[1]
            .steering
            .as_mut()
            .unwrap()
            .pitch
            .as_mut()
            .unwrap()
            .c1 = Some(x);
        let run = common::fly(common::rebuild(&f), true);
        let touched = run.trajectory.iter().any(|p| {
            let t = p.values[Var::Time.index()];
            let alpha_deg = p.values[Var::AlphaDeg.index()].to_degrees();
            t > 45.0 && t < 50.0 && (alpha_deg - 5.0).abs() < 1e-6
        });
        (run.final_state().unwrap().get(Var::Altitude), touched)
    };
    let scan: Vec<(f64, bool)> = (-20..=20).map(|k| fly(c1 + k as f64 * h)).collect();
    assert!(
        scan.iter().any(|s| s.1) && scan.iter().any(|s| !s.1),
        "α does not start touching 5° within the scan: the test lost its subject"
    );
    let inc: Vec<f64> = scan.windows(2).map(|w| w[1].0 - w[0].0).collect();
    let mean = inc.iter().sum::<f64>() / inc.len() as f64;
    for w in inc.windows(2) {
        assert!(
            (w[1] - w[0]).abs() < 5e-3 * mean.abs(),
            "jump: increments {} then {} (mean {mean})",
            w[0],
            w[1]
        );
    }
}

/// The example, edited by `edit`, flown with problem path `path` set to
/// `x`: the upper stage's burnout speed.
fn burnout_speed(text: &str, path: &str, x: f64) -> f64 {
    let (_, mut file) = common::parse(text);
    post_opt::nlp::paths::set_path(&mut file, path, x).unwrap_or_else(|e| panic!("{e}"));
    let run = common::fly(common::rebuild(&file), false);
    run.phase_end("upper_burn")
        .unwrap()
        .get(Var::VelocityInertialNorm)
}

/// Central and forward differences of `path` at `x` agree (to 1e-4
/// relative), and a scan of 41 points over ±20 steps of `scan_h` shows no
/// jump (increments within 5 % of their mean).
fn smooth_in(text: &str, path: &str, x: f64, scan_h: f64) {
    let h = 1e-6 * x.abs().max(1.0);
    let f0 = burnout_speed(text, path, x);
    let fp = burnout_speed(text, path, x + h);
    let fm = burnout_speed(text, path, x - h);
    let central = (fp - fm) / (2.0 * h);
    let forward = (fp - f0) / h;
    assert!(
        central.abs() > 1e-6,
        "{path}: derivative {central}: the test lost its subject"
    );
    assert!(
        ((forward - central) / central).abs() < 1e-4,
        "{path}: forward {forward} vs central {central}"
    );
    let scan: Vec<f64> = (-20..=20)
        .map(|k| burnout_speed(text, path, x + k as f64 * scan_h))
        .collect();
    let inc: Vec<f64> = scan.windows(2).map(|w| w[1] - w[0]).collect();
    let mean = inc.iter().sum::<f64>() / inc.len() as f64;
    for w in inc.windows(2) {
        assert!(
            (w[1] - w[0]).abs() < 0.05 * mean.abs(),
            "{path}: jump: increments {} then {} (mean {mean})",
            w[0],
            w[1]
        );
    }
}

fn example() -> String {
    std::fs::read_to_string(common::repo("docs/example.toml")).unwrap()
}

#[test]
fn a_throttle_table_is_smooth_in_its_values_and_its_breakpoints() {
    // The first stage throttled down from 30 to 60 s of its gravity turn:
    // the breakpoints pass through RK4 steps as they move.
    let text = example().replace(
        "max_sensed_acceleration_mps2 = 45.0   # autothrottle: at most 4.6 g",
        "throttle = { variable = \"time_since_phase_s\", values = [0.0, 30.0, 60.0, 61.3], throttle = [1.0, 1.0, 0.7, 1.0] }",
    );
    assert!(text.contains("values = [0.0, 30.0"));
    // (Off the RK4 nodes: a breakpoint crossing a node moves the split
    // step's correction to the next step, a change of ~2e-5 m/s here.)
    smooth_in(&text, "phase.gravity_turn.throttle.values[2]", 59.0, 0.1);
    smooth_in(&text, "phase.gravity_turn.throttle.throttle[2]", 0.7, 0.003);
}

#[test]
fn the_dynamic_pressure_autothrottle_onset_is_smooth() {
    // Held at 36 kPa: the onset and the release move with
    // the pitch rate of the kick.
    let text = example().replace(
        "max_sensed_acceleration_mps2 = 45.0   # autothrottle: at most 4.6 g",
        "max_dynamic_pressure_pa = 36000.0",
    );
    let (p, _) = common::parse(&text);
    let run = common::fly(p, true);
    let held = run
        .trajectory
        .iter()
        .filter(|p| p.values[Var::Throttle.index()] < 0.999)
        .count();
    assert!(
        held > 5,
        "the limit never throttles: the test lost its subject"
    );
    smooth_in(&text, "phase.kick.steering.pitch.c1", -1.5, 0.003);
}

#[test]
fn a_jettison_on_a_located_heat_flux_is_smooth() {
    // The fairing (400 kg) leaves when ½ρv³ falls below 1,135 W/m²,
    // located inside a step of the upper-stage burn.
    let text = example().replace("name = \"upper_burn\"", "name = \"fairing_on\"");
    let text = text.replacen(
        "end = { variable = \"propellant_mass_kg\", value = 0.0 }\n\n[[phase]]\nname = \"coast\"",
        "end = { variable = \"free_molecular_heat_flux_wpm2\", value = 1135.0, direction = \"decreasing\" }\n\n\
         [[phase]]\nname = \"upper_burn\"\nsteering.pitch = { variable = \"time_since_phase_s\", c1 = -0.1 }\n\
         end = { variable = \"propellant_mass_kg\", value = 0.0 }\n\
         [[phase.jettison]]\nname = \"fairing\"\nmass_kg = 400.0\n\n[[phase]]\nname = \"coast\"",
        1,
    );
    let (p, _) = common::parse(&text);
    let run = common::fly(p, false);
    let at = run
        .phase_end("fairing_on")
        .unwrap()
        .get(Var::TimeSincePhase);
    assert!(
        at > 2.0,
        "the fairing goes at once ({at} s): the test lost its subject"
    );
    smooth_in(&text, "phase.kick.steering.pitch.c1", -1.5, 0.003);
    smooth_in(
        &text,
        "phase.upper_burn.jettison.fairing.mass_kg",
        400.0,
        5.0,
    );
}
