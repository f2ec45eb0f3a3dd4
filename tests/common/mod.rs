//! Helpers shared by the integration tests.
#![allow(dead_code)]

use post_opt::problem::build;
use post_opt::problem::file::ProblemFile;
use post_opt::{Problem, Run, RunOptions, Simulator};

/// Path of a file in the repository.
pub fn repo(path: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)
}

/// Path of a reference data file the repository carries (tests/data/).
pub fn data(path: &str) -> std::path::PathBuf {
    repo("tests/data").join(path)
}

/// Loads a problem file of the repository.
pub fn load(path: &str) -> Problem {
    Problem::from_path(&repo(path)).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses TOML text into the file struct (to be edited) and builds it.
pub fn parse(text: &str) -> (Problem, ProblemFile) {
    build::parse_toml("test.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

/// Builds an edited file struct.
pub fn rebuild(file: &ProblemFile) -> Problem {
    build::build("test.toml", "", file).unwrap_or_else(|e| panic!("{e}"))
}

/// Flies a problem.
pub fn fly(p: Problem, record: bool) -> Run {
    Simulator::new(p)
        .run(RunOptions { record })
        .unwrap_or_else(|e| panic!("{e}"))
}

/// The optimization problem of a repository problem file.
pub fn nlp_of(path: &str) -> post_opt::nlp::SimNlp {
    post_opt::nlp::SimNlp::from_path(&repo(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Solves `nlp` with `method` (its other settings from the file) and
/// requires convergence.
pub fn solve_converged(
    nlp: &post_opt::nlp::SimNlp,
    method: post_opt::optim::Method,
) -> post_opt::optim::Solution {
    let mut settings = nlp.settings.clone();
    settings.method = method;
    let sol = post_opt::optim::solve(nlp, &settings, &mut |_| {});
    assert_eq!(
        sol.status,
        post_opt::optim::Status::Converged,
        "{}: {}",
        method.name(),
        sol.message
    );
    sol
}

/// The shuttle with every pitch rate at −0.4 °/s: its second stage turns
/// down into the air at 5 km/s, where the case's 20-s RK4 steps diverge.
pub fn diving_shuttle_text() -> String {
    let text = std::fs::read_to_string(repo("problems/shuttle_ascent.toml")).unwrap();
    let mut dive = String::new();
    for line in text.lines() {
        let line = match line.find("c1 = -") {
            Some(at) if line.starts_with("steering.pitch") => {
                format!("{}c1 = -0.4 }}", &line[..at])
            }
            _ => line.to_string(),
        };
        dive.push_str(&line);
        dive.push('\n');
    }
    dive
}

/// Runs `post-opt ARGS` and waits at most `seconds`: a run still going then
/// is killed and reported as None (a hang must fail a test, not stall the
/// suite).
pub fn post_opt_within(args: &[&std::ffi::OsStr], seconds: u64) -> Option<std::process::Output> {
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
    while std::time::Instant::now() < deadline {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// `post-opt eval --describe` of a repository problem file, parsed.
pub fn eval_describe(path: &str) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .args(["eval", "--describe"])
        .arg(repo(path))
        .output()
        .unwrap();
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{path}: {e}"))
}
