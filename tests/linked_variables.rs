//! Linked variables: one optimization variable drives several problem
//! paths, each set to its factor times the variable.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::state::Var;

/// The example with the kick's pitch rate and the upper stage's driven by
/// one variable (the upper stage's a fifteenth of the kick's).
fn linked(extra: &str) -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let first = "[[optimize.variable]]\npath = \"phase.kick.steering.pitch.c1\"\nlower = -4.0\nupper = -0.2\n";
    assert!(text.contains(first));
    text.replace(
        first,
        &format!(
            "[[optimize.variable]]\npaths = [\"phase.kick.steering.pitch.c1\", \"phase.upper_burn.steering.pitch.c1\"]\n{extra}lower = -4.0\nupper = -0.2\n"
        ),
    )
    .replace(
        "[[optimize.variable]]\npath = \"phase.upper_burn.steering.pitch.c1\"\ntypical = 0.05\n",
        "",
    )
}

fn nlp(text: &str) -> Result<SimNlp, String> {
    let (_, file) = common::parse(text);
    SimNlp::new("t.toml", text, &file).map_err(|e| e.to_string())
}

#[test]
fn one_variable_sets_every_linked_path_times_its_factor() {
    let text = linked("factors = [1.0, 0.0666666666666666667]\n");
    let nlp = nlp(&text).unwrap();
    let v = &nlp.variables()[0];
    assert_eq!(v.initial, -1.5);
    assert!(
        v.name.contains("phase.kick.steering.pitch.c1, ") && v.name.contains(" (×0.0666"),
        "{}",
        v.name
    );
    let mut x: Vec<f64> = nlp.variables().iter().map(|v| v.initial).collect();
    x[0] = -2.25;
    let file = nlp.file_at(&x);
    let pitch = |i: usize| match &file.phases[i].steering.as_ref().unwrap().pitch {
        Some(a) => a.c1.unwrap(),
        None => panic!("no pitch"),
    };
    assert_eq!(pitch(1), -2.25);
    let factor: f64 = "0.0666666666666666667".parse().unwrap();
    assert_eq!(pitch(4), -2.25 * factor);
    // The run the optimizer flies (a patched prebuilt problem) is the file's.
    let patched = nlp.run_at(&x, false).unwrap();
    let built = common::fly(
        post_opt::problem::build::build("t.toml", "", &file).unwrap(),
        false,
    );
    let bits = |r: &post_opt::Run| r.final_state().unwrap().values.map(f64::to_bits);
    assert_eq!(bits(&patched), bits(&built));
    // And it differs from the file's own: both rates moved.
    let own = nlp.run_at(
        &nlp.variables()
            .iter()
            .map(|v| v.initial)
            .collect::<Vec<_>>(),
        false,
    );
    let speed = |r: &post_opt::Run| {
        r.phase_end("upper_burn")
            .unwrap()
            .get(Var::VelocityInertialNorm)
    };
    assert!((speed(&own.unwrap()) - speed(&patched)).abs() > 1.0);
}

/// The example with its upper-stage burn split at 60 s, the second part
/// continuing the pitch line: one pitch rate must serve both parts.
fn split_burn() -> String {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let burn = "name = \"upper_burn\"";
    let end =
        "end = { variable = \"propellant_mass_kg\", value = 0.0 }\n\n[[phase]]\nname = \"coast\"";
    assert!(text.contains(burn) && text.contains(end));
    text.replacen(burn, "name = \"upper_burn_a\"", 1)
        .replace(
            end,
            "end = { variable = \"time_since_phase_s\", value = 60.0 }\n\n[[phase]]\nname = \"upper_burn\"\n\
             steering.pitch = { variable = \"time_since_phase_s\", c1 = -0.1 }\n\
             end = { variable = \"propellant_mass_kg\", value = 0.0 }\n\n[[phase]]\nname = \"coast\"",
        )
        .replace(
            "path = \"phase.upper_burn.steering.pitch.c0\"",
            "path = \"phase.upper_burn_a.steering.pitch.c0\"",
        )
        .replace(
            "path = \"phase.upper_burn.steering.pitch.c1\"",
            "paths = [\"phase.upper_burn_a.steering.pitch.c1\", \"phase.upper_burn.steering.pitch.c1\"]",
        )
}

#[test]
fn one_pitch_rate_over_two_phases_solves_as_the_unsplit_burn() {
    let whole = common::nlp_of("docs/example.toml");
    let split = nlp(&split_burn()).unwrap();
    assert_eq!(split.variables().len(), whole.variables().len());
    for method in [post_opt::optim::Method::Sqp, post_opt::optim::Method::Pgm] {
        let a = common::solve_converged(&whole, method);
        let b = common::solve_converged(&split, method);
        assert!(
            (a.objective - b.objective).abs() < 1e-3,
            "{}: {} vs {}",
            method.name(),
            a.objective,
            b.objective
        );
        assert!((a.x[2] - b.x[2]).abs() < 1e-6, "{:?} vs {:?}", a.x, b.x);
    }
}

#[test]
fn linked_paths_that_disagree_or_are_malformed_are_errors_naming_the_key() {
    // Factors of 1: the file's −0.1 is not the kick's −1.5.
    let e = nlp(&linked("")).unwrap_err();
    assert!(
        e.contains("optimize.variable[0].paths[1]") && e.contains("make the file agree"),
        "{e}"
    );
    let e = nlp(&linked("factors = [1.0]\n")).unwrap_err();
    assert!(
        e.contains("optimize.variable[0].factors") && e.contains("one factor per path"),
        "{e}"
    );
    let e = nlp(&linked("factors = [1.0, 0.0]\n")).unwrap_err();
    assert!(e.contains("optimize.variable[0].factors[1]"), "{e}");
    let twice = linked("").replace(
        "\"phase.upper_burn.steering.pitch.c1\"]",
        "\"phase.kick.steering.pitch.c1\"]",
    );
    let e = nlp(&twice).unwrap_err();
    assert!(e.contains("paths[1]") && e.contains("linked twice"), "{e}");
    let both = linked("path = \"phase.kick.steering.pitch.c1\"\n");
    let e = nlp(&both).unwrap_err();
    assert!(e.contains("not both"), "{e}");
}
