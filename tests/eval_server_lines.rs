//! `post-opt eval` answers exactly one line per input line, whatever the
//! line holds (not UTF-8, blank, whitespace, a lone carriage return, no
//! final newline), and goes on with the next; `--describe` says so. A stdin
//! that cannot be read at all is an error, not a silent exit 0.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

const GOOD: &[u8] = br#"{"x": [-1.5, -75.0, -0.1]}"#;

/// Feeds `input` (raw bytes, as given) to `eval docs/example.toml`.
fn serve(input: &[u8]) -> (Vec<Value>, std::process::ExitStatus) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .arg("eval")
        .arg(common::repo("docs/example.toml"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(input).unwrap();
    let out = child.wait_with_output().unwrap();
    let answers = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (answers, out.status)
}

#[test]
fn every_line_gets_one_answer_and_the_server_goes_on() {
    let mut input = Vec::new();
    for line in [
        &[0xc3, 0x28][..], // invalid UTF-8 (a broken two-byte sequence)
        GOOD,
        b"",
        b"   \t ",
        b"\r",
        &[b'{', 0xff, b'}'],
        GOOD,
    ] {
        input.extend_from_slice(line);
        input.push(b'\n');
    }
    // The last request without its newline is still a line.
    input.extend_from_slice(GOOD);
    let (a, status) = serve(&input);
    assert!(status.success());
    assert_eq!(a.len(), 8, "{a:?}");
    let error = |k: usize| {
        assert_eq!(a[k]["ok"], false, "{}", a[k]);
        a[k]["error"].as_str().unwrap().to_string()
    };
    assert_eq!(error(0), "the request is not UTF-8 text");
    for k in [2, 3, 4] {
        assert!(error(k).starts_with("empty request"), "{k}: {}", error(k));
    }
    assert_eq!(error(5), "the request is not UTF-8 text");
    for k in [1, 6, 7] {
        assert_eq!(a[k]["ok"], true, "{}", a[k]);
        assert_eq!(a[k]["f"], a[1]["f"]);
    }
    let f = a[1]["f"].as_f64().unwrap();
    assert!((f - 7815.890656678684).abs() < 1e-6, "{f}");
}

#[test]
fn describe_states_the_one_answer_per_line_rule() {
    let d = common::eval_describe("docs/example.toml");
    let rule = d["requests"]["lines"].as_str().unwrap_or_default();
    assert!(
        rule.starts_with("exactly one answer line per input line")
            && rule.contains("a blank line")
            && rule.contains("not UTF-8"),
        "{d}"
    );
}

#[test]
fn a_stdin_that_cannot_be_read_is_an_error_not_a_silent_end() {
    // A directory as stdin: every read fails (EISDIR).
    let dir = std::fs::File::open(std::env::temp_dir()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .arg("eval")
        .arg(common::repo("docs/example.toml"))
        .stdin(Stdio::from(dir))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stdin: "), "{err}");
}

/// A point whose flight falls back says where: the phase it ended in and
/// when, beside the phase the objective is read at.
#[test]
fn a_point_that_falls_back_says_in_which_phase_and_when() {
    let (answers, status) =
        serve(b"{\"x\": [-4.0, -75.0, -0.1]}\n{\"x\": [-4.0, -75.0, -0.1], \"jacobian\": true}\n");
    assert!(status.success());
    for a in &answers {
        assert_eq!(a["ok"], false, "{a}");
        assert_eq!(
            a["error"],
            "phase 'upper_burn' was not reached (ground_impact in phase 'gravity_turn' at t = 123.9 s)",
            "{a}"
        );
    }
}
