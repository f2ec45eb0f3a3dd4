//! Text reports of solves: the iteration log, the result table of one
//! solve and the comparison table of several, all from result records.

use super::record::{Sense, SolveRecord};
use crate::optim::Iteration;

/// Header of the iteration log.
pub fn iteration_header() -> String {
    format!(
        "{:>4} {:>16} {:>12} {:>11} {:>10} {:>6}",
        "iter", "objective", "max viol", "optimality", "step", "sims"
    )
}

/// One iteration line (optimality `-` where it was not measured: the
/// point the iteration limit stopped at).
pub fn iteration_line(it: &Iteration) -> String {
    let optimality = if it.optimality.is_finite() {
        format!("{:.3e}", it.optimality)
    } else {
        "-".to_string()
    };
    format!(
        "{:>4} {:>16.6} {:>12.4e} {:>11} {:>10.3e} {:>6}",
        it.iteration, it.objective, it.max_violation, optimality, it.step, it.evaluations
    )
}

/// A value for a table column: six decimals where they read well, else
/// scientific notation.
pub fn table_number(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-3 && x.abs() < 1e7) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

/// A violation in tolerances, to three figures.
fn fmt_tolerances(v: f64) -> String {
    if v < 1e4 {
        format!("{v:.3}")
    } else {
        format!("{v:.3e}")
    }
}

/// Variables before/after, constraints with target and value, the objective.
pub fn result_table(r: &SolveRecord) -> String {
    let mut s = format!("status: {} ({})\n", r.status.name(), r.message);
    s += &format!(
        "iterations: {}, simulations: {}\n",
        r.iterations, r.simulations
    );
    if let Some(p) = &r.reported_point {
        s += &format!("reported point: {}", p.describe());
        // Nothing flown met the constraints: "best" is the least violated
        // (infinite when not even the start could be flown).
        if r.max_constraint_violation > 1.0 && r.max_constraint_violation.is_finite() {
            s += &format!(
                "; nothing flown met the constraints: it is the least violated, {} tolerances off",
                fmt_tolerances(r.max_constraint_violation)
            );
        }
        s += "\n";
    }
    s += "\n";
    // Names get at least 48 columns, and as many as the longest needs.
    let w = r
        .variables
        .iter()
        .map(|v| v.name.chars().count())
        .chain(r.constraints.iter().map(|c| c.name.chars().count()))
        .fold(48, usize::max);
    s += &format!("{:<w$} {:>16} {:>16}\n", "variable", "initial", "final");
    for v in &r.variables {
        s += &format!(
            "{:<w$} {:>16} {:>16}\n",
            v.name,
            table_number(v.initial),
            table_number(v.final_value)
        );
    }
    if !r.constraints.is_empty() {
        s += &format!(
            "\n{:<w$} {:>16} {:>16} {:>10}\n",
            "constraint", "target", "value", "tolerance"
        );
        for c in &r.constraints {
            s += &format!(
                "{:<w$} {:>16} {:>16} {:>10}\n",
                c.name,
                table_number(c.target),
                table_number(c.value),
                table_number(c.tolerance)
            );
        }
    }
    if let Some(name) = &r.objective_name {
        let sense = if r.sense == Sense::Maximize {
            "maximize"
        } else {
            "minimize"
        };
        s += &format!(
            "\nobjective: {sense} {name} = {}\n",
            table_number(r.objective.unwrap_or(f64::NAN))
        );
    } else if let Some(change) = r.objective {
        s += &format!(
            "\nobjective: targeting, the scaled change ½‖Δu‖² = {} (Δu in typicals)\n",
            table_number(change)
        );
    }
    if let Some(e) = &r.run_error {
        s += &format!("\nthe reported point could not be flown again: {e}\n");
    }
    for note in &r.notes {
        s += &format!("note: {note}\n");
    }
    s
}

/// The reported point for a table column (`-` when none).
fn point_short(r: &SolveRecord) -> String {
    r.reported_point
        .as_ref()
        .map_or_else(|| "-".to_string(), |p| p.short())
}

/// Header of the comparison table: objective and violation are those of
/// the reported point (`point`: the last iterate, or which one).
pub fn compare_header() -> String {
    format!(
        "{:<6} {:<20} {:>16} {:>12} {:>9} {:>6} {:>6} {:>10}\n",
        "method", "status", "objective", "max viol", "point", "iter", "sims", "wall [s]"
    )
}

/// One method's row of the comparison table.
pub fn compare_row(r: &SolveRecord) -> String {
    format!(
        "{:<6} {:<20} {:>16.6} {:>12.4e} {:>9} {:>6} {:>6} {:>10.3}\n",
        r.method,
        r.status.name(),
        r.objective.unwrap_or(if r.sense == Sense::Target {
            0.0
        } else {
            f64::NAN
        }),
        r.max_constraint_violation,
        point_short(r),
        r.iterations,
        r.simulations,
        r.wall_time_s
    )
}

/// A problem's comparison as a Markdown table (a heading with its name).
pub fn compare_markdown(name: &str, records: &[SolveRecord]) -> String {
    let mut s = format!(
        "### {name}\n\n| method | status | objective | max viol | point | iter | sims | wall [s] |\n\
         |---|---|---:|---:|---|---:|---:|---:|\n"
    );
    for r in records {
        s += &format!(
            "| {} | {} | {} | {:.3e} | {} | {} | {} | {:.3} |\n",
            r.method,
            r.status.name(),
            r.objective
                .map_or_else(|| "-".to_string(), |v| format!("{v:.6}")),
            r.max_constraint_violation,
            point_short(r),
            r.iterations,
            r.simulations,
            r.wall_time_s
        );
    }
    s
}
