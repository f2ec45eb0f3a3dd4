//! Where `batch` and `merge` write: through a symlink to its target (the
//! link stays), never over a path that is not a regular file (a FIFO, a
//! directory), a stale `OUT.tmp` file cleaned up and a stale `OUT.tmp`
//! directory refused before any case is solved, and `merge` refusing to
//! overwrite a file, above all one of its own inputs.

mod common;

use std::ffi::OsStr;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::Output;

const SWEEP: &str = "launch.azimuth_deg=80:100:3";

/// A fresh directory of this test process.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("post-opt-outputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `post-opt ARGS`, failing the test if it runs longer than a minute.
fn run(args: &[&OsStr]) -> Output {
    common::post_opt_within(args, 60).unwrap_or_else(|| panic!("{args:?} still running after 60 s"))
}

/// `batch docs/example.toml --sweep SWEEP --quiet --out OUT EXTRA`.
fn batch(out: &Path, extra: &[&str]) -> Output {
    let example = common::repo("docs/example.toml");
    let mut args: Vec<&OsStr> = ["batch".as_ref(), example.as_os_str()].to_vec();
    args.extend(["--sweep", SWEEP, "--quiet", "--out"].map(OsStr::new));
    args.push(out.as_os_str());
    args.extend(extra.iter().map(OsStr::new));
    run(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
}

fn case_count(path: &Path) -> usize {
    std::fs::read_to_string(path).unwrap().lines().count()
}

#[test]
fn a_symlinked_out_is_written_through_and_stays_a_link() {
    let d = dir("link");
    let target = d.join("results.jsonl");
    let link = d.join("link.jsonl");
    // A link to a file still to be made.
    std::os::unix::fs::symlink("results.jsonl", &link).unwrap();
    ok(&batch(&link, &[]));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(case_count(&target), 3);
    // Resumed through the link: still a link, the target still complete.
    let text = std::fs::read_to_string(&target).unwrap();
    let first = text.lines().next().unwrap();
    std::fs::write(&target, format!("{first}\n")).unwrap();
    ok(&batch(&link, &["--resume"]));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let resumed = std::fs::read_to_string(&target).unwrap();
    assert_eq!(resumed.lines().next(), Some(first), "the kept case is kept");
    let order: Vec<u64> = resumed
        .lines()
        .map(|l| {
            serde_json::from_str::<serde_json::Value>(l).unwrap()["case"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(order, [0, 1, 2]);
    assert!(!d.join("link.jsonl.tmp").exists() && !d.join("results.jsonl.tmp").exists());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_out_that_is_not_a_regular_file_is_refused_naming_out() {
    let d = dir("fifo");
    let fifo = d.join("pipe.jsonl");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    for extra in [&[][..], &["--resume"][..]] {
        // Used to block on opening the FIFO (and, with --resume, reading it).
        let o = batch(&fifo, extra);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(
            e.contains("pipe.jsonl: --out is a FIFO, not a regular file"),
            "{e}"
        );
        assert!(
            std::fs::symlink_metadata(&fifo)
                .unwrap()
                .file_type()
                .is_fifo()
        );
    }
    // A directory, and a link to one, likewise (the link named as given).
    let sub = d.join("sub");
    std::fs::create_dir(&sub).unwrap();
    let o = batch(&sub, &[]);
    assert!(
        stderr(&o).contains("--out is a directory, not a regular file"),
        "{}",
        stderr(&o)
    );
    let link = d.join("to_sub");
    std::os::unix::fs::symlink(&sub, &link).unwrap();
    let o = batch(&link, &[]);
    let e = stderr(&o);
    assert!(
        e.contains("to_sub: --out is a directory (the link's target") && e.contains("sub)"),
        "{e}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_stale_temporary_file_is_cleaned_and_a_directory_refused_up_front() {
    let d = dir("stale");
    let out = d.join("out.jsonl");
    let tmp = d.join("out.jsonl.tmp");
    std::fs::write(&tmp, "{\"torn\": ").unwrap();
    ok(&batch(&out, &[]));
    assert_eq!(case_count(&out), 3);
    assert!(!tmp.exists());

    // A directory in the temporary file's place is refused before any case
    // is solved (it used to fail at the end, naming out.jsonl).
    let out2 = d.join("out2.jsonl");
    let tmp2 = d.join("out2.jsonl.tmp");
    std::fs::create_dir(&tmp2).unwrap();
    let o = batch(&out2, &[]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("out2.jsonl.tmp: the temporary path of --out")
            && e.contains("is a directory, not a file this program left"),
        "{e}"
    );
    assert!(!out2.exists(), "no case was solved");
    assert!(tmp2.is_dir(), "not ours to delete");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn merge_never_overwrites_a_file_least_of_all_an_input() {
    let d = dir("merge");
    let (a, b) = (d.join("a.jsonl"), d.join("b.jsonl"));
    ok(&batch(&a, &["--shard", "1/2"]));
    ok(&batch(&b, &["--shard", "2/2"]));
    let a_text = std::fs::read_to_string(&a).unwrap();
    let merge = |out: &Path| {
        run(&[
            "merge".as_ref(),
            a.as_os_str(),
            b.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ])
    };
    // Into one of its inputs: refused, the input untouched.
    let o = merge(&a);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("a.jsonl: --out is the input"), "{e}");
    assert_eq!(std::fs::read_to_string(&a).unwrap(), a_text);
    // Also through a link to it.
    let link = d.join("link.jsonl");
    std::os::unix::fs::symlink(&a, &link).unwrap();
    let o = merge(&link);
    assert!(stderr(&o).contains("--out is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&a).unwrap(), a_text);
    // Into a new file: done; again into it: refused, as batch refuses.
    let all = d.join("all.jsonl");
    ok(&merge(&all));
    assert_eq!(case_count(&all), 3);
    let merged = std::fs::read_to_string(&all).unwrap();
    let o = merge(&all);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("all.jsonl: the output file exists: remove it first"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&all).unwrap(), merged);
    std::fs::remove_dir_all(&d).ok();
}
