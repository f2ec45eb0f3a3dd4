//! Reports of optimization results: iteration lines, result tables, JSON.

use serde_json::{Value, json};

use super::state_json;
use crate::nlp::SimNlp;
use crate::optim::{Iteration, Nlp, Solution};
use crate::sim::Run;

/// Header of the iteration log.
pub fn iteration_header() -> String {
    format!(
        "{:>4} {:>16} {:>12} {:>11} {:>10} {:>6}",
        "iter", "objective", "max viol", "optimality", "step", "sims"
    )
}

/// One iteration line.
pub fn iteration_line(it: &Iteration) -> String {
    format!(
        "{:>4} {:>16.6} {:>12.4e} {:>11.3e} {:>10.3e} {:>6}",
        it.iteration, it.objective, it.max_violation, it.optimality, it.step, it.evaluations
    )
}

fn fmt(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-3 && x.abs() < 1e7) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

/// Variables before/after, constraints with target and value, the objective.
pub fn result_table(nlp: &SimNlp, sol: &Solution, run: Option<&Run>) -> String {
    let mut s = format!("status: {} ({})\n", sol.status.name(), sol.message);
    s += &format!(
        "iterations: {}, simulations: {}\n\n",
        sol.iterations, sol.evaluations
    );
    s += &format!("{:<48} {:>16} {:>16}\n", "variable", "initial", "final");
    for (v, x) in nlp.variables().iter().zip(&sol.x) {
        s += &format!("{:<48} {:>16} {:>16}\n", v.name, fmt(v.initial), fmt(*x));
    }
    let outputs = run.and_then(|r| nlp.outputs(r).ok());
    if !nlp.constraints().is_empty() {
        s += &format!(
            "\n{:<48} {:>16} {:>16} {:>10}\n",
            "constraint", "target", "value", "tolerance"
        );
        let targets = nlp.constraint_targets();
        for (i, c) in nlp.constraints().iter().enumerate() {
            let value = outputs.as_ref().map_or(f64::NAN, |o| o.1[i]);
            s += &format!(
                "{:<48} {:>16} {:>16} {:>10}\n",
                c.name,
                fmt(targets[i]),
                fmt(value),
                fmt(c.scale)
            );
        }
    }
    if let Some(o) = nlp.objective() {
        s += &format!(
            "\nobjective: {} {} = {}\n",
            if o.maximize { "maximize" } else { "minimize" },
            o.name,
            fmt(sol.objective)
        );
    }
    s
}

/// The result as JSON.
pub fn result_json(nlp: &SimNlp, sol: &Solution, run: Option<&Run>, wall_time_s: f64) -> Value {
    let outputs = run.and_then(|r| nlp.outputs(r).ok());
    let targets = nlp.constraint_targets();
    let num = |x: f64| serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
    json!({
        "status": sol.status.name(),
        "message": sol.message,
        "objective": if nlp.objective().is_some() { num(sol.objective) } else { Value::Null },
        "iterations": sol.iterations,
        "simulations": sol.evaluations,
        "max_constraint_violation": num(sol.max_violation),
        "wall_time_s": wall_time_s,
        "variables": nlp.variables().iter().zip(&sol.x).map(|(v, x)| json!({"name": v.name, "initial": num(v.initial), "final": num(*x)})).collect::<Vec<_>>(),
        "constraints": nlp.constraints().iter().enumerate().map(|(i, c)| json!({
            "name": c.name, "kind": c.kind.name(), "target": num(targets[i]),
            "value": outputs.as_ref().map_or(Value::Null, |o| num(o.1[i])), "tolerance": num(c.scale),
        })).collect::<Vec<_>>(),
        "history": sol.history.iter().map(|it| json!({
            "iteration": it.iteration, "objective": num(it.objective), "max_violation": num(it.max_violation),
            "optimality": num(it.optimality), "step": num(it.step), "simulations": it.evaluations,
        })).collect::<Vec<_>>(),
        "final": run.and_then(|r| r.final_state()).map_or(Value::Null, state_json),
    })
}
