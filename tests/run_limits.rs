//! Every run ends in bounded time and memory: a step too short to fly is an
//! input error; a run past its step limit fails (it no longer spins inside
//! one step where the step is below the time's rounding); a point of an
//! optimization that needs a thousand times the start's steps is a failed
//! point; a long recorded run keeps a bounded trajectory; and a vehicle
//! that climbs off the pad by less than its altitude's rounding has not hit
//! the ground.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::problem::build::parse_toml;
use post_opt::sim::EndReason;
use post_opt::sim::{RECORD_LIMIT, RUN_STEP_LIMIT};
use post_opt::{RunOptions, SimError, Simulator};

fn shuttle_text() -> String {
    std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap()
}

/// The shuttle with every `step_s` set to `step`.
fn shuttle_with_step(step: &str) -> String {
    let text = shuttle_text();
    let n = text.matches("\nstep_s = ").count();
    assert_eq!(n, 3);
    text.lines()
        .map(|l| {
            if l.starts_with("step_s = ") {
                format!("step_s = {step}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_step_too_short_to_fly_is_an_input_error_naming_it() {
    // 1e-20 s once hung forever: k·step fell below one ulp of t and the
    // grid loop spun inside one step.
    let err = parse_toml("s.toml", &shuttle_with_step("1e-20"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("s.toml:105:"), "{err}");
    assert!(
        err.contains("step_s") && err.contains("at least 1e-6 s"),
        "{err}"
    );
    let dopri = shuttle_text().replace(
        "integrator = \"rk4\"",
        "integrator = \"dopri5\"\nmax_step_s = 1e-9",
    );
    let err = parse_toml("d.toml", &dopri).unwrap_err().to_string();
    assert!(
        err.contains("max_step_s") && err.contains("at least 1e-6 s"),
        "{err}"
    );
}

#[test]
fn a_run_past_its_step_limit_fails() {
    // 1e-5 s steps: some 50 million for the ascent. The run stops at the
    // run's limit (it took 5 million steps per phase, 19 s, and with a
    // recorded trajectory 7.8 GB).
    let (problem, _) = parse_toml("s.toml", &shuttle_with_step("1e-5")).unwrap();
    for record in [false, true] {
        match Simulator::new(problem.clone()).run(RunOptions { record }) {
            Err(SimError::TooManySteps {
                phase,
                limit,
                time_s,
            }) => {
                assert_eq!(limit, RUN_STEP_LIMIT);
                assert_eq!(phase, "liftoff");
                // 500,000 steps of 1e-5 s.
                assert!((time_s - 5.0).abs() < 1e-4, "{time_s}");
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn a_long_recorded_run_keeps_a_bounded_trajectory_with_every_phase_end() {
    // 2 ms steps: some 240,000 steps, recorded at a growing stride.
    let (problem, _) = parse_toml("s.toml", &shuttle_with_step("0.002")).unwrap();
    let run = Simulator::new(problem)
        .run(RunOptions { record: true })
        .unwrap();
    let steps: usize = run.phases.iter().map(|p| p.steps).sum();
    assert!(steps > 200_000, "{steps}");
    assert!(
        run.trajectory.len() <= RECORD_LIMIT,
        "{}",
        run.trajectory.len()
    );
    assert!(
        run.trajectory.len() > RECORD_LIMIT / 4,
        "{}",
        run.trajectory.len()
    );
    assert_eq!(run.record_stride, 4);
    for (k, phase) in run.phases.iter().enumerate() {
        let last = run
            .trajectory
            .iter()
            .rev()
            .find(|p| p.phase == k)
            .unwrap_or_else(|| panic!("phase {k} not recorded"));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            bits(&last.values),
            bits(&phase.end.values),
            "phase {}",
            phase.name
        );
    }
    // Time increases along what was kept.
    let t = |p: &post_opt::sim::TrajectoryPoint| p.values[post_opt::state::Var::Time as usize];
    assert!(run.trajectory.windows(2).all(|w| t(&w[1]) >= t(&w[0])));
    assert!(run.warnings().any(|w| w.contains("keeps one step in 2")));
}

/// The example with a coast of 0.5 s steps whose length is the variable
/// (its start: 100 s, some 300 steps in all).
fn coast_nlp() -> SimNlp {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let head = &text[..text.find("[optimize]").unwrap()];
    let head = head.replace(
        "integrator = \"dopri5\"\nthrottle = 0.0\nend = { variable = \"time_since_phase_s\", value = 1800.0 }",
        "integrator = \"rk4\"\nstep_s = 0.5\nmax_duration_s = 1e6\nthrottle = 0.0\nend = { variable = \"time_since_phase_s\", value = 100.0 }",
    );
    assert!(head.contains("max_duration_s = 1e6"));
    let text = format!(
        "{head}[optimize]\n[[optimize.variable]]\npath = \"phase.coast.end[0].value\"\n\n[optimize.objective]\nvariable = \"altitude_m\"\nsense = \"maximize\"\n"
    );
    let (_, file) = parse_toml("coast.toml", &text).unwrap();
    SimNlp::new("coast.toml", &text, &file).unwrap()
}

#[test]
fn a_point_flying_a_thousand_times_the_starts_steps_is_a_failed_point() {
    let nlp = coast_nlp();
    let start = nlp.run_at(&[100.0], false).unwrap();
    let start_steps: usize = start.phases.iter().map(|p| p.steps).sum();
    // A 400,000 s coast needs 800,000 steps: refused at 1000 × the start's.
    let err = nlp.eval(&[400_000.0]).unwrap_err().0;
    assert!(err.contains("1000 times the start's steps"), "{err}");
    let limit: usize = err
        .split("more than ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{err}"));
    assert_eq!(limit, 1000 * start_steps);
    assert!(limit < RUN_STEP_LIMIT);
    // A longer coast within the limit still flies.
    assert!(nlp.eval(&[50_000.0]).is_ok());
}

#[test]
fn a_vehicle_climbing_off_the_pad_by_less_than_its_rounding_has_not_hit_the_ground() {
    // The pad is at −1.4e-9 m (the geodetic conversion's rounding); a step
    // of 1e-7 s climbs 1e-14 m, so the altitude's last digits may fall.
    // (Below the input's 1e-6 s floor, set on the built problem.)
    let mut problem = common::load("problems/falcon9_leo.toml");
    problem.phases[0].step_s = 1e-7;
    problem.phases[0].ends[0].value = 0.01;
    let run = Simulator::new(problem).run(RunOptions::default()).unwrap();
    assert!(
        matches!(run.phases[0].reason, EndReason::Event { .. }),
        "{:?}",
        run.phases[0].reason
    );
    let t_end = run.phases[0].end.get(post_opt::state::Var::Time);
    assert!((t_end - 0.01).abs() < 1e-12, "{t_end}");
    assert!(run.phases.len() > 1);
}
