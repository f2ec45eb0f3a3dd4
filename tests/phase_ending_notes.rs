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

/// `solve` (text and JSON) and a batch line carry the note: a user's
/// three-stage launcher whose solve moves its upper stage from ending at
/// circular speed to burnout (and "converges" on the constant burnout mass).
#[test]
fn solve_and_batch_carry_the_note() {
    let file = common::data("three_stage_switching_end.toml");
    let note = "phase 's3_burn' ends by propellant_mass_kg = 0 at the reported point but by circular_speed_error_mps = 0 at the start";
    let exe = env!("CARGO_BIN_EXE_post-opt");
    let json = std::process::Command::new(exe)
        .args(["solve", "--json"])
        .arg(&file)
        .output()
        .unwrap();
    let doc: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    let notes: Vec<&str> = doc["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(notes.iter().any(|n| n.starts_with(note)), "{notes:?}");
    let text = std::process::Command::new(exe)
        .arg("solve")
        .arg(&file)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&text.stdout).contains(&format!("note: {note}")));
    let dir = std::env::temp_dir().join(format!("post-opt-endings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = dir.join("cases.csv");
    std::fs::write(&cases, "launch.azimuth_deg\n60\n").unwrap();
    let out = dir.join("out.jsonl");
    let o = std::process::Command::new(exe)
        .args(["batch", "--quiet", "--cases"])
        .arg(&cases)
        .arg("--out")
        .arg(&out)
        .arg(&file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let line = std::fs::read_to_string(&out).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(line.contains(note), "{line}");
}
