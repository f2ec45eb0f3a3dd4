//! The guide's scipy example (docs/scipy_eval.py) drives `post-opt eval` with
//! SLSQP and reaches the shuttle optimum that `solve` finds. Runs when a
//! Python with scipy is there (`POST_OPT_PYTHON`, else `python3`; `.ci/run`
//! installs scipy into a venv); otherwise says so and passes.

mod common;

use std::process::Command;

use serde_json::Value;

#[test]
fn scipy_slsqp_through_eval_reaches_the_solve_optimum() {
    let python = std::env::var("POST_OPT_PYTHON").unwrap_or_else(|_| "python3".into());
    let has_scipy = Command::new(&python)
        .args(["-c", "import scipy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_scipy {
        eprintln!("skipped: no Python with scipy ({python}); set POST_OPT_PYTHON");
        return;
    }
    let out = Command::new(&python)
        .arg(common::repo("docs/scipy_eval.py"))
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .arg(env!("CARGO_BIN_EXE_post-opt"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["success"], true, "{r}");
    let f = r["f"].as_f64().unwrap();
    let c: Vec<f64> = r["c"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    // Same optimum as `post-opt solve` (7,883.311 m/s), constraints within tolerance.
    assert!((f - 7883.311).abs() < 0.05, "{f}");
    assert!(c[0].abs() <= 0.5 && c[1].abs() <= 5e-4, "{c:?}");
    println!(
        "scipy SLSQP: {} iterations, {} simulations, {f:.6} m/s",
        r["iterations"], r["simulations"]
    );
}
