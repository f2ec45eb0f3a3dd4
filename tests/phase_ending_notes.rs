//! A phase that ends by another of its end conditions at the reported point
//! than at the start is said in a note: what an objective or a constraint
//! reads at its end then means something else (a burnout mass is constant,
//! and a solve converges on it).

mod common;

use post_opt::nlp::SimNlp;

/// The guide's example with its upper stage ending at 7,800 m/s or at
/// burnout, whichever comes first: at the start it reaches the speed (its
/// burnout speed is 7,816 m/s); pitched 45° steeper it burns out first.
fn two_endings() -> (String, post_opt::problem::file::ProblemFile) {
    let text = std::fs::read_to_string(common::repo("docs/example.toml"))
        .unwrap()
        .replacen(
            "c0 = -75.0, c1 = -0.1 }\nend = { variable = \"propellant_mass_kg\", value = 0.0 }",
            "c0 = -75.0, c1 = -0.1 }\nend = [{ variable = \"velocity_inertial_norm_mps\", value = 7800.0 }, { variable = \"propellant_mass_kg\", value = 0.0 }]",
            1,
        );
    assert!(text.contains("value = 7800.0"));
    let file = common::parse(&text).1;
    (text, file)
}

#[test]
fn a_phase_ending_by_another_condition_than_at_the_start_is_noted() {
    let (text, file) = two_endings();
    let nlp = SimNlp::new("two_endings", &text, &file).unwrap();
    let start = nlp.run_at(&[-1.5, -75.0, -0.1], false).unwrap();
    assert!(nlp.ending_changes(&start).is_empty());
    let steep = nlp.run_at(&[-1.5, -30.0, -0.1], false).unwrap();
    let notes = nlp.ending_changes(&steep);
    assert_eq!(notes.len(), 1, "{notes:?}");
    assert_eq!(
        notes[0],
        "phase 'upper_burn' ends by propellant_mass_kg = 0 at the reported point but by velocity_inertial_norm_mps = 7800 at the start: what is read at its end may mean something else now"
    );
    // The library's own problems keep their endings through their solves.
    for f in ["problems/shuttle_ascent.toml", "docs/example.toml"] {
        let nlp = common::nlp_of(f);
        let sol = common::solve_converged(&nlp, post_opt::optim::Method::Sqp);
        let run = nlp.run_at(&sol.x, false).unwrap();
        assert!(nlp.ending_changes(&run).is_empty(), "{f}");
    }
}
