//! The `simulate` command: summary table, JSON document, CSV trajectory, exit codes.

mod common;

use std::process::Command;

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

#[test]
fn json_has_the_documented_keys() {
    let out = post_opt()
        .arg("simulate")
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["status"], "completed");
    let phases = doc["phases"].as_array().unwrap();
    assert_eq!(phases.len(), 11);
    assert_eq!(phases[6]["name"], "first_stage_burn");
    assert_eq!(phases[6]["end_reason"], "propellant_mass_kg = 0");
    let fin = &doc["final"];
    for key in [
        "time_s",
        "altitude_m",
        "mass_kg",
        "propellant_mass_kg",
        "flight_path_angle_inertial_deg",
        "velocity_inertial_norm_mps",
    ] {
        assert!(fin[key].is_number(), "{key}");
    }
    assert_eq!(fin["position_inertial_m"].as_array().unwrap().len(), 3);
    assert_eq!(fin["velocity_inertial_mps"].as_array().unwrap().len(), 3);
    let v = fin["velocity_inertial_norm_mps"].as_f64().unwrap();
    assert!((v - 7880.0).abs() < 1.0, "{v}");
}

#[test]
fn csv_has_one_row_per_step_and_si_headers() {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("traj.csv");
    let out = post_opt()
        .arg("simulate")
        .arg(common::repo("problems/mitre_vertical_ascent.toml"))
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "phase");
    for k in [
        "time_s",
        "altitude_m",
        "dynamic_pressure_pa",
        "alpha_deg",
        "mass_kg",
    ] {
        assert!(header.contains(&k), "{k}");
    }
    // 240 steps of 1 s plus the initial point
    assert_eq!(lines.count(), 241);
    let summary = String::from_utf8(out.stdout).unwrap();
    assert!(
        summary.contains("vertical_ascent") && summary.contains("time_s = 240"),
        "{summary}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_exits_with_code_2() {
    let out = post_opt()
        .arg("simulate")
        .arg("no_such_problem.toml")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_problem.toml"));
}

#[test]
fn json_of_a_failed_run_has_its_status_message_and_the_phases_flown() {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-fail-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dive = dir.join("dive.toml");
    std::fs::write(&dive, common::diving_shuttle_text()).unwrap();
    let out = post_opt()
        .arg("simulate")
        .arg(&dive)
        .arg("--json")
        .output()
        .unwrap();
    // Still the failing exit code, and the message on stderr too.
    assert_eq!(out.status.code(), Some(3));
    assert!(
        String::from_utf8_lossy(&out.stderr)
            .contains("simulation failed: the integration diverged")
    );
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)));
    assert_eq!(doc["status"], "simulation_failed");
    let message = doc["message"].as_str().unwrap();
    assert!(
        message.starts_with("the integration diverged in phase '"),
        "{message}"
    );
    assert!(doc["final"].is_null());
    // The phases before the one that diverged, as a completed run has them.
    let phases = doc["phases"].as_array().unwrap();
    let failed = message.split('\'').nth(1).unwrap();
    assert!(!phases.is_empty() && phases.len() < 11, "{}", phases.len());
    assert!(phases.iter().all(|p| p["name"] != failed));
    let full = post_opt()
        .arg("simulate")
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .arg("--json")
        .output()
        .unwrap();
    let full: serde_json::Value = serde_json::from_slice(&full.stdout).unwrap();
    // The dive changes the pitch rates from the first steered phase on: the
    // phases before it are flown bit for bit as the shuttle's own.
    assert_eq!(phases[0], full["phases"][0]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn csv_of_a_failed_run_has_what_was_flown_marked_incomplete() {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-failcsv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dive = dir.join("dive.toml");
    std::fs::write(&dive, common::diving_shuttle_text()).unwrap();
    let csv = dir.join("dive.csv");
    let out = post_opt()
        .arg("simulate")
        .arg(&dive)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(3));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The header, the steps flown up to the failure, and the mark.
    let last = lines.last().unwrap();
    assert!(
        last.starts_with(
            "# incomplete: the simulation failed: the integration diverged in phase '"
        ),
        "{last}"
    );
    let header = lines[0].split(',').count();
    let rows = &lines[1..lines.len() - 1];
    assert!(rows.len() > 10, "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.split(',').count() == header));
    // Time runs on to the failure, past the phases completed.
    let col = lines[0].split(',').position(|h| h == "time_s").unwrap();
    let t: Vec<f64> = rows
        .iter()
        .map(|r| r.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(t.windows(2).all(|w| w[1] >= w[0]));
    let _ = std::fs::remove_dir_all(&dir);
}
