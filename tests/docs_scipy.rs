//! The guide's scipy example (docs/scipy_eval.py) drives `post-opt eval` with
//! SLSQP, our finite-difference Jacobians included, and reaches the shuttle
//! optimum that `solve` finds in at most three times our SQP's simulations
//! (without them, scipy's own differences took 1,866 and stopped at its
//! iteration limit); a point that cannot be flown is a rejected point, not
//! the end of the script. Runs when a Python with scipy is there
//! (`POST_OPT_PYTHON`, else `python3`; `.ci/run` installs scipy into a
//! venv); otherwise says so and passes.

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
    // Against our own SQP's simulations on the same file.
    let ours = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .args(["solve", "--json"])
        .arg(common::repo("problems/shuttle_ascent.toml"))
        .output()
        .unwrap();
    let ours: Value = serde_json::from_slice(&ours.stdout).unwrap();
    let (theirs, ours) = (
        r["simulations"].as_u64().unwrap(),
        ours["simulations"].as_u64().unwrap(),
    );
    assert!(
        theirs <= 3 * ours,
        "scipy {theirs} vs ours {ours} simulations"
    );
    println!(
        "scipy SLSQP: {} iterations, {theirs} simulations (ours {ours}), {f:.6} m/s",
        r["iterations"]
    );

    // A point that crashes (pitch 3,000° in 60 s) reads as rejected.
    let probe = format!(
        "import sys; sys.path.insert(0, {docs:?}); import scipy_eval as s\n\
         p = s.PostOpt({file:?}, {exe:?})\n\
         x = [v['initial'] for v in p.describe['variables']]\n\
         x[3] = 50.0\n\
         a = p(x)\n\
         print(a['ok'], p.rejected)\n\
         p.close()",
        docs = common::repo("docs").display().to_string(),
        file = common::repo("problems/shuttle_ascent.toml")
            .display()
            .to_string(),
        exe = env!("CARGO_BIN_EXE_post-opt"),
    );
    let out = Command::new(&python).args(["-c", &probe]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "False 1");
}
