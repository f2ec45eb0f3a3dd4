//! `post-opt eval` with derivatives: `{"x": [...], "jacobian": true}` is
//! answered with f, c, grad (df/dx in the objective's own sense) and jac
//! (dc/dx), taken as the solvers take them; every line gets an answer, a
//! malformed one an error that says what was expected.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::{Value, json};

/// Sends `lines` (raw bytes) to `post-opt eval FILE` and reads the answers.
fn ask(file: &str, lines: &[Vec<u8>]) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_post-opt"))
        .arg("eval")
        .arg(common::repo(file))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let stdin = child.stdin.as_mut().unwrap();
        for l in lines {
            stdin.write_all(l).unwrap();
            stdin.write_all(b"\n").unwrap();
        }
    }
    let out = child.wait_with_output().unwrap();
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn derivatives_agree_with_differences_of_plain_answers() {
    let file = "docs/example.toml";
    let x = vec![-1.5, -75.0, -0.1];
    let typical = [1.5, 10.0, 0.05];
    // Central differences by hand, 1e-4 of each typical size.
    let mut lines = vec![json!({"x": x, "jacobian": true}).to_string().into_bytes()];
    for (j, t) in typical.iter().enumerate() {
        for s in [1.0, -1.0] {
            let mut xp = x.clone();
            xp[j] += s * 1e-4 * t;
            lines.push(json!({ "x": xp }).to_string().into_bytes());
        }
    }
    let a = ask(file, &lines);
    assert_eq!(a.len(), 7);
    let d = &a[0];
    assert_eq!(d["ok"], true, "{d}");
    // One base flight and one per variable (forward differences).
    assert_eq!(d["simulations"], 4);
    let grad = numbers(&d["grad"]);
    let jac: Vec<Vec<f64>> = d["jac"].as_array().unwrap().iter().map(numbers).collect();
    assert_eq!((grad.len(), jac.len(), jac[0].len()), (3, 3, 3));
    for (j, t) in typical.iter().enumerate() {
        let (p, m) = (&a[1 + 2 * j], &a[2 + 2 * j]);
        let h = 2e-4 * t;
        // The objective is maximized: grad is of f as answered, larger better.
        let g = (p["f"].as_f64().unwrap() - m["f"].as_f64().unwrap()) / h;
        assert!(
            (grad[j] - g).abs() <= 1e-3 * g.abs().max(1.0),
            "df/dx{j}: {} vs {g}",
            grad[j]
        );
        for (i, row) in jac.iter().enumerate() {
            let dc = (numbers(&p["c"])[i] - numbers(&m["c"])[i]) / h;
            assert!(
                (row[j] - dc).abs() <= 2e-3 * dc.abs().max(1.0),
                "dc{i}/dx{j}: {} vs {dc}",
                row[j]
            );
        }
    }
    // The answer's f and c are the plain answer's.
    let plain = ask(file, &[json!({ "x": x }).to_string().into_bytes()]);
    assert_eq!(plain[0]["f"], d["f"]);
    assert_eq!(plain[0]["c"], d["c"]);
}

#[test]
fn every_line_is_answered_and_bad_ones_say_what_was_expected() {
    let lines: Vec<Vec<u8>> = vec![
        b"".to_vec(),
        vec![0xff, 0xfe, b'{'],
        br#"{"x": [1, 2, 3], "x": [4, 5, 6]}"#.to_vec(),
        br#"{"x": [1, 2, 3], "jacobain": true}"#.to_vec(),
        br#"{"x": [1, 2]}"#.to_vec(),
        b"{not json".to_vec(),
        b"[-1.5, -75.0, -0.1]".to_vec(),
        br#"{"x": [-1.5, -75.0, -0.1]}"#.to_vec(),
    ];
    let a = ask("docs/example.toml", &lines);
    assert_eq!(a.len(), lines.len(), "{a:?}");
    let error = |k: usize| a[k]["error"].as_str().unwrap().to_string();
    assert!(error(0).contains("empty request"), "{}", error(0));
    assert!(error(1).contains("not UTF-8"), "{}", error(1));
    assert!(error(2).contains("duplicate field `x`"), "{}", error(2));
    assert!(
        error(3).contains("unknown field `jacobain`") && error(3).contains("`jacobian`"),
        "{}",
        error(3)
    );
    assert!(error(4).contains("2 numbers given") && error(4).contains("with 3 numbers"));
    assert!(error(5).contains("bad JSON"), "{}", error(5));
    assert!(
        error(6).contains("a request is a JSON object"),
        "{}",
        error(6)
    );
    assert!(a[..7].iter().all(|v| v["ok"] == false));
    assert_eq!(a[7]["ok"], true);
}

#[test]
fn describe_says_how_derivatives_are_taken() {
    let d = common::eval_describe("docs/example.toml");
    assert_eq!(d["derivatives"]["fd"], "forward");
    assert_eq!(d["derivatives"]["fd_step"], 1e-6);
    assert!(d["requests"]["jacobian"].as_str().unwrap().contains("grad"));
}
