//! One exit code per outcome, the same for every command (the guide's
//! table): 0 done, 2 bad input, 3 a simulation failed, 4 the run ended
//! early, 5 not converged. A solve whose start cannot be flown is a failed
//! simulation, and a trajectory asked of it is reported missing, not
//! silently left out.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output};

fn post_opt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .args(args)
        .output()
        .unwrap()
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("post-opt-exit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// The diving shuttle (tests/common) as a file.
fn diving_shuttle() -> PathBuf {
    let p = tmp("dive.toml");
    std::fs::write(&p, common::diving_shuttle_text()).unwrap();
    p
}

fn code(o: &Output) -> Option<i32> {
    o.status.code()
}

#[test]
fn a_start_that_cannot_be_flown_is_a_failed_simulation_and_says_why() {
    let dive = diving_shuttle();
    let dive = dive.to_str().unwrap();
    let o = post_opt(&["simulate", dive]);
    assert_eq!(code(&o), Some(3));
    let csv = tmp("dive.csv");
    let o = post_opt(&["solve", dive, "--csv", csv.to_str().unwrap()]);
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(code(&o), Some(3), "{out}\n{err}");
    assert!(out.contains("status: simulation_failed"), "{out}");
    assert!(
        out.contains("could not be flown again") && out.contains("diverged"),
        "{out}"
    );
    assert!(
        err.contains("no trajectory was written") && err.contains("shorten step_s"),
        "{err}"
    );
    assert!(!csv.exists(), "no CSV for a run that cannot be flown");
    // The JSON record carries the reason.
    let o = post_opt(&["solve", dive, "--json"]);
    assert_eq!(code(&o), Some(3));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "simulation_failed");
    assert!(v["run_error"].as_str().unwrap().contains("diverged"), "{v}");
    assert!(v["final"].is_null());
}

#[test]
fn each_outcome_has_its_code() {
    let example = common::repo("docs/example.toml");
    let example = example.to_str().unwrap();
    assert_eq!(code(&post_opt(&["simulate", example])), Some(0));
    assert_eq!(code(&post_opt(&["solve", example])), Some(0));
    assert_eq!(code(&post_opt(&["simulate", "no/such/file.toml"])), Some(2));
    // A phase time limit ends the run early.
    let text = std::fs::read_to_string(example).unwrap().replace(
        "end = { variable = \"time_since_phase_s\", value = 1800.0 }",
        "end = { variable = \"time_since_phase_s\", value = 1800.0 }\nmax_duration_s = 100.0",
    );
    let early = tmp("early.toml");
    std::fs::write(&early, text).unwrap();
    assert_eq!(
        code(&post_opt(&["simulate", early.to_str().unwrap()])),
        Some(4)
    );
    // Two iterations are not enough: not converged.
    let text = std::fs::read_to_string(example)
        .unwrap()
        .replace("max_iterations = 100", "max_iterations = 1");
    let short = tmp("short.toml");
    std::fs::write(&short, text).unwrap();
    let o = post_opt(&["solve", short.to_str().unwrap()]);
    assert_eq!(code(&o), Some(5), "{}", String::from_utf8_lossy(&o.stdout));
    let o = post_opt(&["compare", short.to_str().unwrap()]);
    assert_eq!(code(&o), Some(5));
    // A simulation checks the [optimize] table too: its errors are bad
    // input, not found only when the file is first solved.
    let text = std::fs::read_to_string(example).unwrap().replacen(
        "[optimize]",
        "[optimize]\nmax_iteration = 3",
        1,
    );
    let typo = tmp("typo.toml");
    std::fs::write(&typo, text).unwrap();
    let o = post_opt(&["simulate", typo.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(code(&o), Some(2), "{err}");
    assert!(err.contains("optimize.max_iteration: unknown key"), "{err}");
    let dive = diving_shuttle();
    let o = post_opt(&["compare", dive.to_str().unwrap()]);
    assert_eq!(code(&o), Some(3), "{}", String::from_utf8_lossy(&o.stdout));
}
