//! `compare FILE... --methods all --markdown`: every method this build has
//! over several problems, one Markdown table per problem.

mod common;

use std::process::Command;

fn compare(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .arg("compare")
        .args(args)
        .current_dir(common::repo(""))
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn every_method_over_two_problems_as_markdown_tables() {
    let (code, out, err) = compare(&[
        "docs/example.toml",
        "problems/gravity_turn.toml",
        "--methods",
        "all",
        "--markdown",
    ]);
    assert_eq!(code, Some(0), "{out}\n{err}");
    let headings: Vec<&str> = out.lines().filter(|l| l.starts_with("### ")).collect();
    assert_eq!(
        headings,
        ["### docs/example.toml", "### problems/gravity_turn.toml"]
    );
    let header = "| method | status | objective | max viol | point | iter | sims | wall [s] |";
    assert_eq!(out.lines().filter(|l| *l == header).count(), 2, "{out}");
    for method in ["sqp", "pgm", "slsqp", "cobyla"] {
        let rows: Vec<&str> = out
            .lines()
            .filter(|l| l.starts_with(&format!("| {method} | converged | ")))
            .collect();
        assert_eq!(rows.len(), 2, "{method}: {out}");
    }
    // The example's optimum, 7,939.76 m/s, by the gradient methods.
    for method in ["sqp", "pgm", "slsqp"] {
        let row = out
            .lines()
            .find(|l| l.starts_with(&format!("| {method} |")))
            .unwrap();
        let objective: f64 = row.split('|').nth(3).unwrap().trim().parse().unwrap();
        assert!((objective - 7939.76).abs() < 0.02, "{row}");
    }
    if cfg!(feature = "ipopt") {
        assert!(out.contains("| ipopt | converged |"), "{out}");
    } else {
        assert!(
            err.contains("note: method 'ipopt' needs post-opt built with `--features ipopt`"),
            "{err}"
        );
        assert!(!out.contains("note:"), "{out}");
    }
}

#[test]
fn several_problems_as_text_are_headed_by_their_file_and_a_bad_method_is_an_error() {
    let (code, out, _) = compare(&[
        "docs/example.toml",
        "problems/gravity_turn.toml",
        "--methods",
        "sqp",
    ]);
    assert_eq!(code, Some(0));
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "docs/example.toml");
    assert!(lines[1].starts_with("method status"), "{out}");
    assert!(lines.contains(&"problems/gravity_turn.toml"), "{out}");
    let (code, _, err) = compare(&["docs/example.toml", "--methods", "sqp,newton"]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("--methods") && err.contains("newton") && err.contains("slsqp"),
        "{err}"
    );
    // A file that cannot be read stops the comparison before any solve.
    let (code, out, err) = compare(&["docs/example.toml", "no/such.toml"]);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.is_empty() && err.contains("no/such.toml"), "{err}");
}
