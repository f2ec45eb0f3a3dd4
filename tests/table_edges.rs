//! Table edges: a lookup beyond a table's breakpoints is clamped (the
//! default) or continues the end interval's line (`extrapolate =
//! "linear"`), and each run reports which table and axis left, how far and
//! how long, in the summary and in JSON.

mod common;

use std::process::Command;

use post_opt::state::Var;

/// A glider released at 12 km, flown at a constant angle of attack beyond
/// its lift table (which ends at 10°).
fn glider(alpha_deg: f64, extrapolate: &str) -> String {
    format!(
        r#"[launch]
latitude_deg = 0.0
longitude_deg = 0.0
altitude_m = 12000.0
azimuth_deg = 90.0
speed_relative_mps = 250.0
[[vehicle]]
name = "glider"
structure_mass_kg = 1000.0
propellant_mass_kg = 0.0
reference_area_m2 = 2.0
[vehicle.aero]
cd = 0.1
cl = {{ axes = [{{ variable = "alpha_deg", values = [0.0, 5.0, 10.0] }}], data = [0.0, 0.3, 0.5]{extrapolate} }}
[[phase]]
name = "glide"
vehicle = "glider"
step_s = 0.5
steering.alpha = {{ c0 = {alpha_deg} }}
end = {{ variable = "time_s", value = 20.0 }}
"#
    )
}

fn cl_and_edges(text: &str) -> (f64, Vec<post_opt::sim::TableEdge>) {
    let (p, _) = common::parse(text);
    let run = common::fly(p, true);
    let cl = run.trajectory[3].values[Var::Cl.index()];
    (cl, run.table_edges().map(|(_, e)| e.clone()).collect())
}

#[test]
fn beyond_its_breakpoints_a_table_clamps_or_extrapolates_and_the_run_says_so() {
    let (cl, edges) = cl_and_edges(&glider(14.9, ""));
    assert_eq!(cl, 0.5);
    assert_eq!(edges.len(), 1, "{edges:?}");
    let e = &edges[0];
    assert_eq!(e.table, "vehicle 'glider' aero.cl");
    assert_eq!(e.axis, Var::AlphaDeg);
    assert!(
        (e.above.to_degrees() - 4.9).abs() < 1e-9,
        "{}",
        e.above.to_degrees()
    );
    assert_eq!(e.below, 0.0);
    assert!((e.duration_s - 20.0).abs() < 1e-9, "{}", e.duration_s);
    assert_eq!(e.first_time_s, 0.0);

    let (cl, edges) = cl_and_edges(&glider(14.9, ", extrapolate = \"linear\""));
    assert!((cl - (0.5 + 0.04 * 4.9)).abs() < 1e-12, "{cl}");
    assert_eq!(edges.len(), 1);

    // Inside the table: nothing to report.
    let (cl, edges) = cl_and_edges(&glider(7.5, ""));
    assert!((cl - 0.4).abs() < 1e-12);
    assert!(edges.is_empty(), "{edges:?}");
    // Below it, for part of the flight only: a pitch that starts at −2° α.
    let text = glider(-2.0, "");
    assert!(text.contains("steering.alpha = { c0 = -2 }"));
    let (p, _) = common::parse(&text.replace(
        "steering.alpha = { c0 = -2 }",
        "steering.alpha = { c0 = -2.0, c1 = 0.5 }",
    ));
    let run = common::fly(p, false);
    let e: Vec<_> = run.table_edges().collect();
    assert_eq!(e.len(), 1);
    assert!((e[0].1.below.to_degrees() - 2.0).abs() < 1e-9);
    // α reaches 0 at 4 s (the breakpoint crossing located).
    assert!(
        (e[0].1.duration_s - 4.0).abs() <= 1e-6,
        "{}",
        e[0].1.duration_s
    );
    assert_eq!(e[0].1.first_time_s, 0.0);
    // Entering late: α climbs through 10° at 6 s and stays above it.
    let (p, _) = common::parse(&text.replace(
        "steering.alpha = { c0 = -2 }",
        "steering.alpha = { c0 = 7.0, c1 = 0.5 }",
    ));
    let run = common::fly(p, false);
    let e: Vec<_> = run.table_edges().collect();
    assert_eq!(e.len(), 1);
    assert!((e[0].1.first_time_s - 6.0).abs() <= 1e-6, "{:?}", e[0].1);
    assert!((e[0].1.duration_s - 14.0).abs() <= 1e-6, "{:?}", e[0].1);
}

#[test]
fn the_summary_and_the_json_of_a_run_name_the_table_that_left() {
    let dir = std::env::temp_dir().join(format!("post-opt-edges-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("glider.toml");
    std::fs::write(&path, glider(14.9, "")).unwrap();
    let bin = env!("CARGO_BIN_EXE_post-opt");
    let out = Command::new(bin)
        .arg("simulate")
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("note: phase 'glide': vehicle 'glider' aero.cl: alpha_deg left its breakpoints [0, 10] deg, up to 4.9000 deg above, for 20.000 s from t = 0.000 s"),
        "{text}"
    );
    let out = Command::new(bin)
        .args(["simulate", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let e = &v["table_edges"][0];
    assert_eq!(e["table"], "vehicle 'glider' aero.cl");
    assert_eq!(e["axis"], "alpha_deg");
    assert!((e["above"].as_f64().unwrap() - 4.9).abs() < 1e-9, "{e}");
    assert_eq!(v["phases"][0]["table_edges"][0]["axis"], "alpha_deg");
    assert_eq!(e["expected"], false);
    // An extrapolation given: the user expects the table to be left; the
    // JSON still records it, the summary does not note it.
    std::fs::write(&path, glider(14.9, ", extrapolate = \"clamp\"")).unwrap();
    let out = Command::new(bin)
        .arg("simulate")
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("left its breakpoints"), "{text}");
    let out = Command::new(bin)
        .args(["simulate", "--json"])
        .arg(&path)
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["table_edges"][0]["expected"], true, "{v}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unknown_extrapolation_is_an_error_naming_the_key() {
    let e =
        post_opt::problem::build::parse_toml("t.toml", &glider(5.0, ", extrapolate = \"cubic\""))
            .unwrap_err()
            .to_string();
    assert!(
        e.contains("extrapolate") && e.contains("clamp") && e.contains("linear"),
        "{e}"
    );
}
