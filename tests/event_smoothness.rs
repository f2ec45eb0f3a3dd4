//! Event states are smooth functions of the inputs: the burnout altitude of
//! the shuttle ascent, differentiated with respect to a pitch rate by central
//! and forward differences (step 1e-6 relative), gives the same derivative.

mod common;

use post_opt::problem::file::ProblemFile;
use post_opt::sim::vars::Var;

fn burnout_altitude(file: &ProblemFile, phase: usize, c1: f64) -> f64 {
    let mut f = file.clone();
    f.phases[phase]
        .steering
        .as_mut()
        .unwrap()
        .pitch
        .as_mut()
        .unwrap()
        .c1 = c1;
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
            .c1;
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
