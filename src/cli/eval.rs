//! `post-opt eval`: the problem as a black box for outside optimizers, one
//! JSON line in, one JSON line out; with `"jacobian": true` the answer has
//! the derivatives too, taken as the built-in solvers take them.

use std::io::BufRead;
use std::path::Path;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, FdKind, Nlp};
use post_opt::report::json_number as num;
use serde::Deserialize;
use serde_json::{Value, json};

use super::{CliError, Exit, emit};

/// What `--describe` prints: the variables, the objective and the
/// constraints, and how derivatives are taken when a request asks for them.
fn describe(nlp: &SimNlp) -> Value {
    let fd = &nlp.settings;
    json!({
        "variables": nlp.variables().iter().map(|v| json!({
            "name": v.name, "initial": num(v.initial), "lower": num(v.lower),
            "upper": num(v.upper), "typical": num(v.typical)
        })).collect::<Vec<_>>(),
        "objective": nlp.objective().map_or(Value::Null, |o| json!({
            "name": o.name, "sense": if o.maximize { "maximize" } else { "minimize" }
        })),
        "constraints": nlp.constraints().iter().map(|c| json!({
            "name": c.name, "kind": c.kind.name(), "scale": num(c.scale)
        })).collect::<Vec<_>>(),
        "requests": {
            "x": "the variables, one number each: answers ok, f, c",
            "jacobian": "true: also grad (df/dx, in the objective's sense) and jac (dc/dx, a row per constraint), by the finite differences the solvers take",
            "lines": "exactly one answer line per input line, in order: a blank line, one that is not UTF-8 or not a request is answered {\"ok\": false, \"error\": ...}",
        },
        "derivatives": {
            "fd": match fd.fd { FdKind::Forward => "forward", FdKind::Central => "central" },
            "step": "fd_step times each variable's typical (times |x/typical| where that exceeds 1)",
            "fd_step": num(fd.step()),
        },
    })
}

/// One request line.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    x: Vec<f64>,
    #[serde(default)]
    jacobian: bool,
}

fn numbers(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| num(*x)).collect())
}

/// The answer to one request line.
fn answer(nlp: &SimNlp, line: &str) -> Value {
    let n = nlp.variables().len();
    let expected = format!(
        "expected {{\"x\": [...]}} with {n} number{} (and \"jacobian\": true for derivatives)",
        if n == 1 { "" } else { "s" }
    );
    if !line.trim_start().starts_with('{') && serde_json::from_str::<Value>(line).is_ok() {
        return json!({"ok": false, "error": format!("a request is a JSON object: {expected}")});
    }
    let req: Request = match serde_json::from_str(line) {
        Ok(r) => r,
        Err(e) if e.is_syntax() || e.is_eof() => {
            return json!({"ok": false, "error": format!("bad JSON: {e}")});
        }
        Err(e) => return json!({"ok": false, "error": format!("{e}: {expected}")}),
    };
    if req.x.len() != n {
        return json!({"ok": false, "error": format!("{} numbers given: {expected}", req.x.len())});
    }
    // The objective in its own sense (the NLP minimizes).
    let sign = match nlp.objective() {
        Some(o) if o.maximize => -1.0,
        _ => 1.0,
    };
    let f = |v: f64| match nlp.objective() {
        Some(_) => num(sign * v),
        None => Value::Null,
    };
    if !req.jacobian {
        return match nlp.eval(&req.x) {
            Ok(e) => json!({"ok": true, "f": f(e.f), "c": numbers(&e.c)}),
            Err(err) => json!({"ok": false, "error": err.to_string()}),
        };
    }
    match optim::derivatives(nlp, &req.x, &nlp.settings) {
        Ok(d) => {
            let grad: Vec<f64> = d.grad.iter().map(|g| sign * g).collect();
            json!({
                "ok": true,
                "f": f(d.f),
                "c": numbers(&d.c),
                "grad": if nlp.objective().is_some() { numbers(&grad) } else { Value::Null },
                "jac": d.jac.iter().map(|r| numbers(r)).collect::<Vec<_>>(),
                "simulations": d.evaluations,
            })
        }
        Err(err) => json!({"ok": false, "error": err.to_string()}),
    }
}

pub fn run(file: &Path, describe_only: bool) -> Result<Exit, CliError> {
    let nlp = SimNlp::from_path(file)?;
    if describe_only {
        emit(&format!("{}\n", describe(&nlp)));
        return Ok(Exit::Done);
    }
    // Every line gets an answer (a client waits for one): a line that is
    // not UTF-8 or is blank too.
    let stdin = std::io::stdin();
    for line in stdin.lock().split(b'\n') {
        // A read that fails (stdin a directory) ends the server, said.
        let bytes = line.map_err(|source| CliError::Io {
            path: "stdin".into(),
            source,
        })?;
        let reply = match String::from_utf8(bytes) {
            Err(_) => json!({"ok": false, "error": "the request is not UTF-8 text"}),
            Ok(text) if text.trim().is_empty() => {
                json!({"ok": false, "error": "empty request: expected {\"x\": [...]}"})
            }
            Ok(text) => answer(&nlp, text.trim_end_matches('\r')),
        };
        emit(&format!("{reply}\n"));
    }
    Ok(Exit::Done)
}
