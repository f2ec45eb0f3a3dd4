//! The `solve`, `compare` and `eval` commands.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-opt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn solve_json_and_write_solved_round_trip() {
    let solved = tmp("solved.toml");
    let out = post_opt()
        .args(["solve", "--json", "--write-solved"])
        .arg(&solved)
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["status"], "converged");
    for key in [
        "objective",
        "iterations",
        "simulations",
        "max_constraint_violation",
    ] {
        assert!(doc[key].is_number(), "{key}");
    }
    assert_eq!(doc["variables"].as_array().unwrap().len(), 8);
    assert_eq!(doc["constraints"][0]["name"], "altitude_m = 92599.764");
    let v = doc["final"]["velocity_inertial_norm_mps"].as_f64().unwrap();
    assert!((v - doc["objective"].as_f64().unwrap()).abs() < 1e-9);
    // simulate reproduces the optimum from the written file
    let sim = post_opt()
        .arg("simulate")
        .arg("--json")
        .arg(&solved)
        .output()
        .unwrap();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    let v2 = s["final"]["velocity_inertial_norm_mps"].as_f64().unwrap();
    assert!((v - v2).abs() < 1e-6, "{v} vs {v2}");
    let alt = s["final"]["altitude_m"].as_f64().unwrap();
    assert!((alt - 92_599.764).abs() < 1.0);
}

#[test]
fn compare_prints_both_methods() {
    let out = post_opt()
        .args(["compare"])
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].contains("method") && lines[0].contains("sims"),
        "{text}"
    );
    assert!(
        lines[1].starts_with("sqp") && lines[1].contains("converged"),
        "{text}"
    );
    assert!(lines[2].starts_with("pgm"), "{text}");
}

#[test]
fn eval_serves_an_outside_optimizer() {
    let problem = common::repo("problems/shuttle_ascent.toml");
    let desc = common::eval_describe("problems/shuttle_ascent.toml");
    let vars = desc["variables"].as_array().unwrap();
    assert_eq!(vars.len(), 8);
    assert_eq!(desc["objective"]["sense"], "maximize");
    assert_eq!(desc["constraints"][1]["kind"], "eq");
    let x: Vec<f64> = vars
        .iter()
        .map(|v| v["initial"].as_f64().unwrap())
        .collect();
    let mut child = post_opt()
        .arg("eval")
        .arg(&problem)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let stdin = child.stdin.as_mut().unwrap();
        writeln!(stdin, "{}", serde_json::json!({ "x": x })).unwrap();
        writeln!(stdin, "{{\"x\": [1.0]}}").unwrap();
        writeln!(stdin, "not json").unwrap();
        let mut far = x.clone();
        far[3] = 50.0; // pitch 3,000 deg in 60 s: the vehicle crashes
        writeln!(stdin, "{}", serde_json::json!({ "x": far })).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    let answers: Vec<serde_json::Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), 4);
    assert_eq!(answers[0]["ok"], true);
    let f = answers[0]["f"].as_f64().unwrap();
    assert!((f - 7_879.8).abs() < 0.5, "{f}");
    // altitude − target, in metres
    let c0 = answers[0]["c"][0].as_f64().unwrap();
    assert!(c0.abs() > 10.0 && c0.abs() < 1000.0, "{c0}");
    assert_eq!(answers[1]["ok"], false);
    assert_eq!(answers[2]["ok"], false);
    assert_eq!(answers[3]["ok"], false, "{}", answers[3]);
}

#[test]
fn an_unknown_method_lists_them_all() {
    let out = post_opt()
        .args(["solve", "--method", "newton"])
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown method 'newton' (sqp, pgm, slsqp, cobyla or ipopt)"),
        "{err}"
    );
}

#[test]
fn a_method_named_twice_in_compare_is_refused() {
    let out = post_opt()
        .args(["compare", "--methods", "sqp, pgm,sqp"])
        .arg(common::repo("docs/example.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--methods: 'sqp' is given twice"), "{err}");
    assert!(out.stdout.is_empty(), "nothing was solved");
}

#[test]
fn slsqp_solves_the_shuttle_from_the_cli() {
    let out = post_opt()
        .args(["solve", "--json", "--method", "slsqp"])
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["status"], "converged", "{doc}");
    assert_eq!(doc["method"], "slsqp");
    // SQP's optimum (7883.311 m/s) to within the constraint tolerances.
    let v = doc["objective"].as_f64().unwrap();
    assert!((v - 7883.31).abs() < 0.05, "{v}");
}

#[test]
fn ipopt_solves_the_shuttle_or_names_its_feature() {
    let out = post_opt()
        .args(["solve", "--json", "--method", "ipopt"])
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if cfg!(feature = "ipopt") {
        assert!(out.status.success(), "{err}");
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(doc["status"], "converged", "{doc}");
        let v = doc["objective"].as_f64().unwrap();
        assert!((v - 7883.31).abs() < 0.05, "{v}");
    } else {
        assert!(!out.status.success());
        assert!(
            err.contains("method 'ipopt' needs post-opt built with `--features ipopt`"),
            "{err}"
        );
    }
}

/// A file whose `[optimize]` names IPOPT flies, evaluates and solves by
/// another `--method` in a build without the feature; only a solve or a
/// batch that would use IPOPT is refused, at the file's `method` key.
#[test]
fn a_file_naming_ipopt_is_refused_only_where_ipopt_would_run() {
    let text = std::fs::read_to_string(common::repo("docs/example.toml"))
        .unwrap()
        .replacen("[optimize]", "[optimize]\nmethod = \"ipopt\"", 1);
    let dir = std::env::temp_dir().join(format!("post-opt-ipopt-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("ipopt.toml");
    std::fs::write(&file, &text).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("method = \"ipopt\""))
        .unwrap()
        + 1;
    let run = |args: &[&str]| post_opt().args(args).arg(&file).output().unwrap();
    for args in [
        &["simulate"][..],
        &["eval", "--describe"],
        &["solve", "--method", "sqp"],
    ] {
        let o = run(args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let solve = run(&["solve"]);
    let cases = dir.join("cases.csv");
    std::fs::write(&cases, "launch.azimuth_deg\n90\n").unwrap();
    let batch = post_opt()
        .args(["batch", "--quiet", "--cases"])
        .arg(&cases)
        .arg("--out")
        .arg(dir.join("out.jsonl"))
        .arg(&file)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    if cfg!(feature = "ipopt") {
        assert!(solve.status.success());
        assert!(batch.status.success());
    } else {
        for o in [solve, batch] {
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{err}");
            assert!(
                err.contains(&format!("ipopt.toml:{line}:"))
                    && err.contains("optimize.method")
                    && err.contains("`--features ipopt`")
                    && err.contains("--method chooses another"),
                "{err}"
            );
        }
    }
}

/// A target out of reach: the reported point is the least violated one
/// flown, and the summary says that none met the constraints.
#[test]
fn an_unreachable_target_reports_the_least_violated_point() {
    let text = std::fs::read_to_string(common::repo("docs/example.toml")).unwrap();
    let far = text.replace("target = 200000.0", "target = 9000000.0");
    assert_ne!(far, text);
    let path = tmp("unreachable.toml");
    std::fs::write(&path, far).unwrap();
    let out = post_opt().arg("solve").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("status: infeasible"), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("reported point:"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        line.contains("nothing flown met the constraints: it is the least violated, ")
            && line.ends_with(" tolerances off"),
        "{line}"
    );
    // Millions of tolerances: the target lies thousands of kilometres above
    // any burnout, its tolerance 1 m.
    let off: f64 = line
        .rsplit(", ")
        .next()
        .and_then(|s| s.strip_suffix(" tolerances off"))
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(off > 1e6 && off < 9e6, "{off}");
}

/// A start that cannot be flown has no violation to report: the summary
/// does not call it the least violated point.
#[test]
fn an_unflyable_start_is_not_called_the_least_violated() {
    let path = tmp("diving.toml");
    std::fs::write(&path, common::diving_shuttle_text()).unwrap();
    let out = post_opt().arg("solve").arg(&path).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("status: simulation_failed"), "{stdout}");
    assert!(!stdout.contains("least violated"), "{stdout}");
}
