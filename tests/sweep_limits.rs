//! Limits a batch states up front: a grid of more cases than a batch takes
//! is refused before it is built (it used to fill the memory with no
//! output), and so is a thread count no machine has (it used to hang).

mod common;

use std::ffi::OsStr;
use std::process::Output;

/// `post-opt batch docs/example.toml ARGS --quiet`, within `seconds`.
fn batch(args: &[&str], seconds: u64) -> Output {
    let example = common::repo("docs/example.toml");
    let mut all: Vec<&OsStr> = vec![OsStr::new("batch"), example.as_os_str()];
    all.extend(args.iter().map(OsStr::new));
    all.push(OsStr::new("--quiet"));
    common::post_opt_within(&all, seconds)
        .unwrap_or_else(|| panic!("batch {args:?} still running after {seconds} s"))
}

fn refused(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    err
}

#[test]
fn a_grid_beyond_the_case_limit_is_refused_before_it_is_built() {
    // 1,001 × 1,000 cases: one grid over the limit of a million.
    let e = refused(&batch(
        &[
            "--sweep",
            "launch.azimuth_deg=80:100:1001",
            "--sweep",
            "optimize.constraint.altitude_m.target=180000:220000:1000",
        ],
        20,
    ));
    assert!(
        e.contains("--sweep: 1001000 cases: a batch takes at most 1000000"),
        "{e}"
    );
    // One sweep of a billion: refused from its COUNT, nothing allocated.
    let e = refused(&batch(
        &["--sweep", "launch.azimuth_deg=80:100:1000000000"],
        20,
    ));
    assert!(
        e.contains(
            "--sweep: launch.azimuth_deg=80:100:1000000000: COUNT 1000000000 is more than the 1000000 cases a batch takes"
        ),
        "{e}"
    );
    // A grid whose count overflows a machine word.
    let big = "=0:1:1000000";
    let sweeps: Vec<String> = [
        "launch.azimuth_deg",
        "launch.latitude_deg",
        "launch.longitude_deg",
        "launch.altitude_m",
    ]
    .iter()
    .map(|p| format!("{p}{big}"))
    .collect();
    let mut args = vec![];
    for s in &sweeps {
        args.extend(["--sweep", s.as_str()]);
    }
    let e = refused(&batch(&args, 20));
    assert!(e.contains("--sweep: more than 1000000 cases"), "{e}");
    // A CSV file times a grid counts too, and names both.
    let dir = std::env::temp_dir().join(format!("post-opt-sweep-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("two.csv");
    std::fs::write(&csv, "launch.latitude_deg\n10\n20\n").unwrap();
    let e = refused(&batch(
        &[
            "--cases",
            csv.to_str().unwrap(),
            "--sweep",
            "launch.azimuth_deg=80:100:1000",
            "--sweep",
            "optimize.constraint.altitude_m.target=180000:220000:501",
        ],
        20,
    ));
    assert!(
        e.contains("two.csv and --sweep: 1002000 cases: a batch takes at most 1000000"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn more_jobs_than_the_limit_are_refused_naming_jobs() {
    let sweep = ["--sweep", "launch.azimuth_deg=80:100:2"];
    for jobs in ["2000", "100000"] {
        let e = refused(&batch(&[sweep[0], sweep[1], "--jobs", jobs], 20));
        assert!(
            e.contains(&format!("--jobs {jobs}: at most 1024 threads")),
            "{e}"
        );
    }
    let e = refused(&batch(&[sweep[0], sweep[1], "--jobs", "0"], 20));
    assert!(e.contains("--jobs must be at least 1"), "{e}");
}
