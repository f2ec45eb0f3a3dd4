//! `post-opt eval`: the problem as a black box for outside optimizers, one
//! JSON line in, one JSON line out.

use std::io::BufRead;
use std::path::Path;

use post_opt::nlp::SimNlp;
use post_opt::optim::Nlp;
use post_opt::report::json_number as num;
use serde_json::{Value, json};

use super::{CliError, Exit, emit};

/// What `--describe` prints: the variables, the objective and the constraints.
fn describe(nlp: &SimNlp) -> Value {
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
    })
}

/// The answer to one request line.
fn answer(nlp: &SimNlp, line: &str) -> Value {
    let n = nlp.variables().len();
    let expected = format!(
        "expected {{\"x\": [...]}} with {n} number{}",
        if n == 1 { "" } else { "s" }
    );
    let v = match serde_json::from_str::<Value>(line) {
        Ok(v) => v,
        Err(e) => return json!({"ok": false, "error": format!("bad JSON: {e}")}),
    };
    let x = v
        .get("x")
        .and_then(Value::as_array)
        .map(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>());
    match x {
        Some(Some(x)) if x.len() == n => match nlp.eval(&x) {
            Ok(e) => {
                let f = match nlp.objective() {
                    Some(o) if o.maximize => num(-e.f),
                    Some(_) => num(e.f),
                    None => Value::Null,
                };
                json!({"ok": true, "f": f, "c": e.c.iter().map(|c| num(*c)).collect::<Vec<_>>()})
            }
            Err(err) => json!({"ok": false, "error": err.to_string()}),
        },
        _ => json!({"ok": false, "error": expected}),
    }
}

pub fn run(file: &Path, describe_only: bool) -> Result<Exit, CliError> {
    let nlp = SimNlp::from_path(file)?;
    if describe_only {
        emit(&format!("{}\n", describe(&nlp)));
        return Ok(Exit::Done);
    }
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        emit(&format!("{}\n", answer(&nlp, &line)));
    }
    Ok(Exit::Done)
}
