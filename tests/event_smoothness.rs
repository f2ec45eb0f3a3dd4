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
