//! Masses jettisoned at a phase start (a fairing, an interstage) without a
//! vehicle switch: exactly the named mass leaves at the event, and what is
//! dropped can be a problem path.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::state::Var;

/// The example with a fairing dropped when the upper stage has burned 60 s
/// (its burn split in two phases, the second dropping it).
fn example(fairing_kg: f64) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let burn = "steering.pitch = { variable = \"time_since_phase_s\", c0 = -75.0, c1 = -0.1 }\nend = { variable = \"propellant_mass_kg\", value = 0.0 }";
    assert!(text.contains(burn));
    let split = format!(
        "steering.pitch = {{ variable = \"time_since_phase_s\", c0 = -75.0, c1 = -0.1 }}\n\
         end = {{ variable = \"time_since_phase_s\", value = 60.0 }}\n\n\
         [[phase]]\nname = \"fairing_gone\"\n\
         end = {{ variable = \"propellant_mass_kg\", value = 0.0 }}\n\
         [[phase.jettison]]\nname = \"fairing\"\nmass_kg = {fairing_kg}"
    );
    text.replace(burn, &split)
}

#[test]
fn exactly_the_named_mass_leaves_at_the_event() {
    let text = example(600.0);
    let (problem, _) = common::parse(&text);
    let names: Vec<&str> = problem.phases.iter().map(|p| p.name.as_str()).collect();
    assert!(names.contains(&"fairing_gone"), "{names:?}");
    let run = common::fly(problem, true);
    assert_eq!(run.status, post_opt::RunStatus::Completed);
    let i = run
        .phases
        .iter()
        .position(|p| p.name == "fairing_gone")
        .unwrap();
    let before = &run.phases[i - 1].end;
    let first = run.trajectory.iter().find(|p| p.phase == i).unwrap();
    let m_before = before.get(Var::Mass);
    let m_after = first.values[Var::Mass.index()];
    assert!(
        (m_before - m_after - 600.0).abs() < 1e-9,
        "{m_before} → {m_after}"
    );
    // The propellant is untouched.
    assert_eq!(
        before.get(Var::PropellantMass),
        first.values[Var::PropellantMass.index()]
    );
    // Lighter, the upper stage burns out faster.
    let plain = common::fly(common::parse(&example(1e-3)).0, false);
    let v = |r: &post_opt::Run| {
        r.phase_end("fairing_gone")
            .unwrap()
            .get(Var::VelocityInertialNorm)
    };
    assert!(v(&run) > v(&plain));
}

#[test]
fn a_jettisoned_mass_is_a_problem_path_and_too_much_is_an_error() {
    let mut text = example(600.0);
    text.push_str(
        "\n[[optimize.variable]]\npath = \"phase.fairing_gone.jettison.fairing.mass_kg\"\n",
    );
    let (_, file) = common::parse(&text);
    let nlp = SimNlp::new("t.toml", &text, &file).unwrap();
    assert_eq!(nlp.variables().last().unwrap().initial, 600.0);
    let e = post_opt::problem::build::parse_toml("t.toml", &example(5300.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("jettison[0].mass_kg") && e.contains("no structure") && e.contains("5300 kg"),
        "{e}"
    );
    let e = post_opt::problem::build::parse_toml("t.toml", &example(-1.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("jettison[0].mass_kg") && e.contains("positive"),
        "{e}"
    );
}
