//! `post-opt batch` and `post-opt merge`: results independent of the thread
//! count and of sharding, an interrupted batch resumed with every case
//! exactly once, warm starts, and bad input.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("post-opt-cli-batch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

fn shuttle() -> PathBuf {
    common::repo("problems/shuttle_ascent.toml")
}

/// The stderr of `batch PROBLEM ARGS`, which must refuse its input (exit 2).
fn refused(problem: &Path, args: &[&str]) -> String {
    let o = post_opt()
        .arg("batch")
        .arg(problem)
        .args(args)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A cases file `name` holding `text`, as a path argument.
fn csv(name: &str, text: &str) -> String {
    let p = tmp(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const AZIMUTH: &str = "launch.azimuth_deg=85:95:3";
const ALTITUDE: &str = "optimize.constraint.altitude_m.target=90000:100000:2";

fn batch(args: &[&str], out: &Path) -> Output {
    post_opt()
        .arg("batch")
        .arg(shuttle())
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}: {}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The case numbers of output lines, in the order written.
fn case_order(text: &str) -> Vec<u64> {
    text.lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["case"]
                .as_u64()
                .unwrap()
        })
        .collect()
}

/// Lines of an output file by case, without the timing field; panics on a
/// repeated case.
fn cases(path: &Path) -> BTreeMap<u64, Value> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut m = BTreeMap::new();
    for line in text.lines() {
        let mut v: Value = serde_json::from_str(line).unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        let case = v["case"].as_u64().unwrap();
        assert!(m.insert(case, v).is_none(), "case {case} twice in {path:?}");
    }
    m
}

#[test]
fn results_do_not_depend_on_jobs_and_lines_are_in_case_order() {
    let (one, two) = (tmp("jobs1.jsonl"), tmp("jobs2.jsonl"));
    let csv = tmp("jobs2.csv");
    ok(&batch(
        &["--sweep", AZIMUTH, "--sweep", ALTITUDE, "--jobs", "1"],
        &one,
    ));
    let o = post_opt()
        .arg("batch")
        .arg(shuttle())
        .args([
            "--sweep", AZIMUTH, "--sweep", ALTITUDE, "--jobs", "2", "--out",
        ])
        .arg(&two)
        .arg("--csv")
        .arg(&csv)
        .output()
        .unwrap();
    ok(&o);
    let summary = String::from_utf8_lossy(&o.stderr);
    assert!(summary.contains("6 cases: 6 converged"), "{summary}");
    let (a, b) = (cases(&one), cases(&two));
    assert_eq!(a.len(), 6);
    assert_eq!(a, b);
    let order: Vec<u64> = std::fs::read_to_string(&two)
        .unwrap()
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["case"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(order, [0, 1, 2, 3, 4, 5]);
    // Case 2 is azimuth 90, altitude 90 km (first sweep outermost), and it hit its target.
    let c = &a[&2];
    assert_eq!(c["inputs"]["launch.azimuth_deg"], 90.0);
    assert_eq!(
        c["inputs"]["optimize.constraint.altitude_m.target"],
        90000.0
    );
    assert_eq!(c["status"], "converged");
    let alt = c["final"]["altitude_m"].as_f64().unwrap();
    assert!((alt - 90000.0).abs() < 1.0, "{alt}");
    assert_eq!(c["variables"].as_array().unwrap().len(), 8);
    // A higher target costs burnout speed.
    assert!(a[&2]["objective"].as_f64() > a[&3]["objective"].as_f64());
    let table = std::fs::read_to_string(&csv).unwrap();
    let header = table.lines().next().unwrap();
    assert!(
        header.starts_with("case,launch.azimuth_deg,optimize.constraint.altitude_m.target,status")
    );
    assert_eq!(table.lines().count(), 7);
}

#[test]
fn shards_merge_into_the_unsharded_run() {
    let sweep = "launch.azimuth_deg=84:96:5";
    let all = tmp("all.jsonl");
    ok(&batch(&["--sweep", sweep], &all));
    let shards: Vec<PathBuf> = (1..=3).map(|k| tmp(&format!("shard{k}.jsonl"))).collect();
    for (k, s) in shards.iter().enumerate() {
        ok(&batch(
            &["--sweep", sweep, "--shard", &format!("{}/3", k + 1)],
            s,
        ));
    }
    // Shard 1 of 3 has cases 0 and 3.
    assert_eq!(
        cases(&shards[0]).keys().copied().collect::<Vec<_>>(),
        [0, 3]
    );
    let merged = tmp("merged.jsonl");
    let o = post_opt()
        .arg("merge")
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(cases(&merged), cases(&all));
    // A missing shard and a repeated one are errors that say so.
    let o = post_opt()
        .arg("merge")
        .args(&shards[..2])
        .arg("--out")
        .arg(tmp("bad.jsonl"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("missing: 2"), "{e}");
    let o = post_opt()
        .arg("merge")
        .args([&shards[0], &shards[1], &shards[2], &shards[0]])
        .arg("--out")
        .arg(tmp("bad.jsonl"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("case 0 is also in"), "{e}");
}

#[test]
fn an_interrupted_batch_resumes_with_every_case_once() {
    let sweep = "launch.azimuth_deg=82:98:9";
    let full = tmp("full.jsonl");
    ok(&batch(&["--sweep", sweep, "--jobs", "1"], &full));
    let reference = cases(&full);
    assert_eq!(reference.len(), 9);

    // Killed while writing: two whole lines and half of the third.
    let torn = tmp("torn.jsonl");
    let text = std::fs::read_to_string(&full).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(
        &torn,
        format!(
            "{}\n{}\n{}",
            lines[0],
            lines[1],
            &lines[2][..lines[2].len() / 2]
        ),
    )
    .unwrap();
    let o = batch(&["--sweep", sweep, "--jobs", "1", "--resume"], &torn);
    ok(&o);
    assert_eq!(cases(&torn), reference);

    // Really killed midway.
    let killed = tmp("killed.jsonl");
    let mut child = post_opt()
        .arg("batch")
        .arg(shuttle())
        .args(["--sweep", sweep, "--jobs", "1", "--quiet", "--out"])
        .arg(&killed)
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&killed).map_or(0, |t| t.lines().count()) < 2 {
        assert!(start.elapsed().as_secs() < 60, "no output");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done = std::fs::read_to_string(&killed).unwrap().lines().count();
    assert!(done < 9, "the batch finished before it was killed");
    ok(&batch(
        &["--sweep", sweep, "--jobs", "1", "--resume"],
        &killed,
    ));
    assert_eq!(cases(&killed), reference);

    // Resuming a different batch into that file is refused.
    let o = batch(
        &["--sweep", "launch.azimuth_deg=80:90:9", "--resume"],
        &killed,
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another batch"));
    // And an existing output is not overwritten without --resume.
    let o = batch(&["--sweep", sweep], &killed);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
}

#[test]
fn warm_starts_cut_iterations() {
    let sweep = "launch.azimuth_deg=86:94:5";
    let (cold, warm) = (tmp("cold.jsonl"), tmp("warm.jsonl"));
    ok(&batch(&["--sweep", sweep], &cold));
    ok(&batch(&["--sweep", sweep, "--warm-start"], &warm));
    let total = |p: &Path| -> u64 {
        cases(p)
            .values()
            .map(|v| v["iterations"].as_u64().unwrap())
            .sum()
    };
    let (c, w) = (cases(&cold), cases(&warm));
    assert!(w.values().all(|v| v["status"] == "converged"));
    // Each case starts from its neighbour before it.
    assert_eq!(w[&0]["warm_start_from"], Value::Null);
    for i in 1..5u64 {
        assert_eq!(w[&i]["warm_start_from"], i - 1);
        let first = &w[&i]["variables"][0];
        let prev = &w[&(i - 1)]["variables"][0];
        assert_eq!(first["initial"], prev["final"]);
    }
    // The same optima (to the tolerances), in far fewer iterations.
    for i in 0..5u64 {
        let (a, b) = (
            c[&i]["objective"].as_f64().unwrap(),
            w[&i]["objective"].as_f64().unwrap(),
        );
        assert!((a - b).abs() < 0.05, "case {i}: {a} vs {b}");
    }
    let (tc, tw) = (total(&cold), total(&warm));
    assert!(2 * tw < tc, "warm {tw} vs cold {tc} iterations");
}

#[test]
fn bad_cases_are_errors_naming_row_and_column() {
    let run = |args: &[&str]| refused(&shuttle(), args);
    let unknown = csv("unknown.csv", "launch.azimuth_deg,launch.azimut\n90,1\n");
    let e = run(&["--cases", &unknown]);
    assert!(
        e.contains(":1:2") && e.contains("launch.azimut") && e.contains("column 2"),
        "{e}"
    );
    let phase = csv("phase.csv", "phase.nope.step_s\n1\n");
    let e = run(&["--cases", &phase]);
    assert!(e.contains("no phase is named 'nope'"), "{e}");
    let cell = csv("cell.csv", "launch.azimuth_deg\n90\nninety\n");
    let e = run(&["--cases", &cell]);
    assert!(
        e.contains(":3:1") && e.contains("row 2") && e.contains("'ninety'"),
        "{e}"
    );
    let empty = csv("empty.csv", "");
    assert!(run(&["--cases", &empty]).contains("empty cases file"));
    let header_only = csv("header.csv", "launch.azimuth_deg\n");
    assert!(run(&["--cases", &header_only]).contains("no cases"));
    for bad in [
        "launch.azimuth_deg=80:100",
        "launch.azimuth_deg=80:100:0",
        "launch.azimuth_deg=a:100:3",
    ] {
        let e = run(&["--sweep", bad]);
        assert!(e.contains(bad), "{e}");
    }
    let e = run(&["--sweep", "optimize.constraint.mass_kg.target=1:2:2"]);
    assert!(e.contains("no constraint is on 'mass_kg'"), "{e}");
    assert!(run(&[]).contains("--cases"));
}

#[test]
fn a_case_that_cannot_be_built_is_a_row_not_a_crash() {
    // A negative step in the first row: that case reports its error, the
    // other is solved, and the exit code says not all converged.
    let p = tmp("mixed.csv");
    std::fs::write(&p, "launch.azimuth_deg,phase.liftoff.step_s\n90,-1\n90,5\n").unwrap();
    let out = tmp("mixed.jsonl");
    let o = post_opt()
        .arg("batch")
        .arg(shuttle())
        .arg("--cases")
        .arg(&p)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(5),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let c = cases(&out);
    assert_eq!(c.len(), 2);
    assert_ne!(c[&0]["status"], "converged");
    assert!(
        c[&0]["message"].as_str().unwrap().contains("step_s"),
        "{}",
        c[&0]
    );
    assert_eq!(c[&1]["status"], "converged");
}

/// The acceptance sweep: launch azimuth 80–100° × target altitude
/// 85–110 km, 100 cases, all converge, the same lines on 1 and 2 threads.
#[test]
fn the_azimuth_altitude_sweep_converges_everywhere() {
    let sweeps = [
        "--sweep",
        "launch.azimuth_deg=80:100:10",
        "--sweep",
        "optimize.constraint.altitude_m.target=85000:110000:10",
    ];
    let (one, two) = (tmp("sweep1.jsonl"), tmp("sweep2.jsonl"));
    let mut args = sweeps.to_vec();
    args.extend(["--jobs", "2"]);
    ok(&batch(&args, &two));
    let b = cases(&two);
    assert_eq!(b.len(), 100);
    let failed: Vec<_> = b
        .values()
        .filter(|v| v["status"] != "converged")
        .map(|v| (v["case"].clone(), v["message"].clone()))
        .collect();
    assert!(failed.is_empty(), "{failed:?}");
    for v in b.values() {
        let target = v["inputs"]["optimize.constraint.altitude_m.target"]
            .as_f64()
            .unwrap();
        let alt = v["final"]["altitude_m"].as_f64().unwrap();
        assert!(
            (alt - target).abs() <= 0.5,
            "case {}: {alt} vs {target}",
            v["case"]
        );
    }
    args = sweeps.to_vec();
    args.extend(["--jobs", "1"]);
    ok(&batch(&args, &one));
    assert_eq!(cases(&one), b);
}

#[test]
fn lines_to_stdout_come_in_case_order_and_a_csv_is_still_written() {
    // Cases of unequal cost on two threads finish out of order; stdout
    // gets them in case order all the same, and --csv lists them all.
    let csv = tmp("stdout.csv");
    let o = post_opt()
        .arg("batch")
        .arg(common::repo("docs/example.toml"))
        .args([
            "--sweep",
            "launch.azimuth_deg=40:140:6",
            "--jobs",
            "2",
            "--quiet",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(
        case_order(&String::from_utf8_lossy(&o.stdout)),
        [0, 1, 2, 3, 4, 5]
    );
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 7);
}

#[test]
fn an_invalid_case_is_written_with_the_status_the_guide_names() {
    let p = tmp("invalid.csv");
    std::fs::write(&p, "phase.liftoff.step_s\n-1\n").unwrap();
    let out = tmp("invalid.jsonl");
    let o = batch(&["--cases", p.to_str().unwrap()], &out);
    assert_eq!(o.status.code(), Some(5));
    let c = cases(&out);
    assert_eq!(c[&0]["status"], "input_error");
    let guide = std::fs::read_to_string(common::repo("docs/guide.md")).unwrap();
    assert!(
        guide.contains("`input_error`"),
        "the guide names the status"
    );
}

#[test]
fn csv_errors_count_comment_and_blank_lines_and_a_sweep_is_no_column() {
    let run = |args: &[&str]| refused(&common::repo("docs/example.toml"), args);
    // The header on line 3, the bad cell on line 6 of the file.
    let cell = csv(
        "commented.csv",
        "# azimuths\n\nlaunch.azimuth_deg\n90\n# the next row is wrong\nninety\n",
    );
    let e = run(&["--cases", &cell]);
    assert!(
        e.contains("commented.csv:6:1: launch.azimuth_deg: row 2, column 1: 'ninety'"),
        "{e}"
    );
    let header = csv(
        "late_header.csv",
        "# paths\n\nlaunch.azimuth_deg,launch.azimut\n90,1\n",
    );
    let e = run(&["--cases", &header]);
    assert!(
        e.contains("late_header.csv:3:20: launch.azimut: column 2 names no problem path"),
        "{e}"
    );
    // A sweep is an argument: named as given, with no column or line.
    let e = run(&["--sweep", "launch.azimut=80:100:3"]);
    assert_eq!(
        e.trim(),
        "error: --sweep: launch.azimut=80:100:3: 'launch.azimut' is not a problem path: launch has no numeric field 'azimut'"
    );
    // A cases file times a sweep: each column named where it was given.
    let good = csv("good.csv", "# one row\nlaunch.azimuth_deg\n90\n");
    let e = run(&["--cases", &good, "--sweep", "launch.azimut=80:100:3"]);
    assert!(
        e.contains("error: --sweep: launch.azimut=80:100:3: 'launch.azimut' is not"),
        "{e}"
    );
}
