//! An output path that cannot be written is refused before anything is
//! solved, flown or merged, naming the option: a folder, or a file in a
//! folder that does not exist.

mod common;

use std::ffi::OsString;
use std::process::Command;

fn post_opt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_post-opt"))
}

#[test]
fn unwritable_output_paths_are_refused_before_any_work() {
    let dir = std::env::temp_dir();
    let missing = dir
        .join(format!("post-opt-no-such-{}", std::process::id()))
        .join("x.csv");
    let example: OsString = common::repo("docs/example.toml").into();
    let cases = dir.join(format!("post-opt-out-cases-{}.csv", std::process::id()));
    std::fs::write(&cases, "launch.azimuth_deg\n90\n").unwrap();
    let disp = dir.join(format!("post-opt-out-disp-{}.toml", std::process::id()));
    std::fs::write(
        &disp,
        "[[dispersion]]\npath = \"atmosphere.density_scale\"\ndistribution = \"normal\"\nsigma = 0.05\n",
    )
    .unwrap();
    let os = |s: &str| OsString::from(s);
    let folder = format!("{}: is a folder", dir.display());
    let runs: Vec<(Vec<OsString>, String)> = vec![
        (
            vec![
                os("solve"),
                os("--write-solved"),
                dir.clone().into(),
                example.clone(),
            ],
            format!("--write-solved {folder}"),
        ),
        (
            vec![
                os("solve"),
                os("--csv"),
                missing.clone().into(),
                example.clone(),
            ],
            "which is not a folder that exists".into(),
        ),
        (
            vec![
                os("simulate"),
                os("--csv"),
                dir.clone().into(),
                example.clone(),
            ],
            format!("--csv {folder}"),
        ),
        (
            vec![
                os("batch"),
                os("--cases"),
                cases.clone().into(),
                os("--csv"),
                dir.clone().into(),
                example.clone(),
            ],
            format!("--csv {folder}"),
        ),
        (
            vec![
                os("batch"),
                os("--monte-carlo"),
                os("5"),
                os("--dispersions"),
                disp.clone().into(),
                os("--summary"),
                missing.clone().into(),
                example.clone(),
            ],
            "--summary".into(),
        ),
        (
            vec![
                os("merge"),
                os("nothing.jsonl"),
                os("--out"),
                dir.join("never.jsonl").into(),
                os("--csv"),
                dir.clone().into(),
            ],
            format!("--csv {folder}"),
        ),
    ];
    for (args, want) in runs {
        let o = post_opt().args(&args).output().unwrap();
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&want), "{args:?}: {err}");
        // Nothing ran: no iteration table, no phase table, no case line.
        assert!(
            out.is_empty() || !(out.contains("iter") || out.contains("phase")),
            "{out}"
        );
    }
    let _ = std::fs::remove_file(&cases);
    let _ = std::fs::remove_file(&disp);
}
