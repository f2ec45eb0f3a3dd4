//! Errors in [optimize] name the path or key that is wrong.

mod common;

use post_opt::nlp::SimNlp;
use post_opt::problem::build::parse_toml;

fn error_of(edit: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(common::repo("problems/shuttle_ascent.toml")).unwrap();
    let bad = edit(&text);
    assert_ne!(bad, text);
    let (_, file) = parse_toml("s.toml", &bad).unwrap();
    SimNlp::new("s.toml", &bad, &file).unwrap_err().to_string()
}

#[test]
fn unknown_phase_in_a_path() {
    let e = error_of(|t| {
        t.replacen(
            "phase.pitch_over_1.steering",
            "phase.pitch_over_9.steering",
            1,
        )
    });
    assert!(
        e.contains("optimize.variable[0].path") && e.contains("no phase is named 'pitch_over_9'"),
        "{e}"
    );
    assert!(e.starts_with("s.toml:"), "{e}");
}

#[test]
fn non_numeric_or_missing_field() {
    let e = error_of(|t| t.replacen("steering.pitch.c1\"\n", "steering.pitch.variable\"\n", 1));
    assert!(e.contains("steering coefficients are c0..c3"), "{e}");
    let e = error_of(|t| {
        t.replacen(
            "path = \"phase.max_q.steering.pitch.c1\"",
            "path = \"phase.max_q.steering.pitch.c0\"",
            1,
        )
    });
    assert!(
        e.contains("continues steering.pitch from the previous phase"),
        "{e}"
    );
    let e = error_of(|t| {
        t.replacen(
            "path = \"phase.max_q.steering.pitch.c1\"",
            "path = \"phase.staging_coast.steering.pitch.c1\"",
            1,
        )
    });
    assert!(e.contains("does not set steering.pitch"), "{e}");
}

#[test]
fn unknown_output_variable_and_bad_constraint() {
    let e = error_of(|t| {
        t.replacen(
            "variable = \"altitude_m\"\ntarget",
            "variable = \"altitud_m\"\ntarget",
            1,
        )
    });
    assert!(
        e.contains("unknown state variable 'altitud_m' (did you mean 'altitude_m'?)"),
        "{e}"
    );
    let e = error_of(|t| t.replacen("target = 0.0\ntolerance = 5e-4", "tolerance = 5e-4", 1));
    assert!(e.contains("give target, or min and/or max"), "{e}");
    let e = error_of(|t| {
        t.replacen(
            "target = 0.0\ntolerance = 5e-4",
            "min = 1.0\nmax = -1.0\ntolerance = 5e-4",
            1,
        )
    });
    assert!(
        e.contains("optimize.constraint[1].min") && e.contains("min (1) exceeds max (-1)"),
        "{e}"
    );
    let e = error_of(|t| {
        t.replacen(
            "target = 0.0\ntolerance = 5e-4",
            "target = nan\ntolerance = 5e-4",
            1,
        )
    });
    assert!(
        e.contains("optimize.constraint[1].target: must be a finite number"),
        "{e}"
    );
}

#[test]
fn bounds_that_cross_or_exclude_the_start() {
    let first = "path = \"phase.pitch_over_1.steering.pitch.c1\"\n";
    let e = error_of(|t| t.replacen(first, &format!("{first}lower = 0.5\nupper = -0.5\n"), 1));
    assert!(
        e.contains("optimize.variable[0].lower")
            && e.contains(
                "'phase.pitch_over_1.steering.pitch.c1': lower (0.5) exceeds upper (-0.5)"
            ),
        "{e}"
    );
    // The POST start is -0.40295911: a lower bound above it excludes it.
    let e = error_of(|t| t.replacen(first, &format!("{first}lower = -0.3\n"), 1));
    assert!(
        e.contains("optimize.variable[0].lower")
            && e.contains("initial value -0.40295911 is outside the bounds [-0.3, inf]"),
        "{e}"
    );
    let e = error_of(|t| t.replacen(first, &format!("{first}upper = -0.5\n"), 1));
    assert!(
        e.contains("optimize.variable[0].upper") && e.contains("outside the bounds [-inf, -0.5]"),
        "{e}"
    );
}

#[test]
fn a_bad_setting_and_a_target_with_limits_name_their_key() {
    let e = error_of(|t| {
        t.replacen(
            "max_iterations = 300",
            "max_iterations = 300\nfd_step = 0.0",
            1,
        )
    });
    assert!(
        e.contains("optimize.fd_step: fd_step must be in (0, 0.1)") && e.starts_with("s.toml:172:"),
        "{e}"
    );
    let e = error_of(|t| t.replacen("target = 92599.764", "target = 92599.764\nmin = 1.0", 1));
    assert!(
        e.contains("optimize.constraint[0].target: give a target, or min and/or max, not both"),
        "{e}"
    );
}
