//! A step long against the flight: burnout inside a step that overshoots it
//! is located (the run failed with "mass is not positive" at the step's
//! end), and a run whose integration is that inaccurate says so, since the
//! Δv budget (ideal less the losses) no longer meets the speed gained.

mod common;

use post_opt::state::Var;

/// The example with every step `step` s long.
fn example_with_step(step: f64) -> post_opt::Run {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with("step_s = ") {
                format!("step_s = {step}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let (problem, _) = common::parse(&text);
    common::fly(problem, false)
}

#[test]
fn burnout_inside_an_overshooting_step_is_located() {
    let run = example_with_step(100.0);
    let burn = run.phase_end("gravity_turn").unwrap();
    assert!(burn.get(Var::PropellantMass).abs() < 1e-6);
    assert!(run.warnings().any(|w| w.contains("the Δv budget")
        && w.contains("the integration is inaccurate; shorten step_s")));
}

#[test]
fn an_accurate_run_has_no_budget_note() {
    for step in [1.0, 2.0] {
        let run = example_with_step(step);
        assert!(!run.warnings().any(|w| w.contains("Δv budget")), "{step}");
    }
    let run = common::fly(common::load("problems/shuttle_ascent.toml"), false);
    assert!(!run.warnings().any(|w| w.contains("Δv budget")));
}
