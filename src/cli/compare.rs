//! `post-opt compare`: several methods on one or more problems, side by
//! side, as text or Markdown tables.

use std::path::PathBuf;
use std::time::Instant;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method};
use post_opt::report::record::{FinalState, ResultStatus, SolveRecord};
use post_opt::report::solve::{compare_header, compare_markdown, compare_row};

use super::args::{PlotArgs, parse_method};
use super::{CliError, Exit, emit, figures};

/// The methods `--methods` names: a list, or `all` (every method this
/// build has; the others are noted).
fn methods_of(list: &str) -> Result<(Vec<Method>, Vec<String>), CliError> {
    if list.trim() == "all" {
        let (have, lack): (Vec<Method>, Vec<Method>) = Method::ALL
            .into_iter()
            .partition(|m| m.unavailable().is_none());
        let notes = lack.iter().filter_map(|m| m.unavailable()).collect();
        return Ok((have, notes));
    }
    let methods: Vec<Method> = list
        .split(',')
        .map(|m| parse_method(m.trim()))
        .collect::<Result<_, _>>()
        .map_err(|m| CliError::Usage(format!("--methods: {m}")))?;
    if let Some((_, m)) = methods
        .iter()
        .enumerate()
        .find(|(i, m)| methods[..*i].contains(m))
    {
        return Err(CliError::Usage(format!(
            "--methods: '{}' is given twice (each method runs once)",
            m.name()
        )));
    }
    Ok((methods, Vec::new()))
}

/// Each method on each problem: one table per problem (text, or Markdown
/// with `--markdown`); the exit code is the worst outcome.
pub fn run(
    files: &[PathBuf],
    methods: &str,
    markdown: bool,
    plot: &PlotArgs,
) -> Result<Exit, CliError> {
    let (methods, lacking) = methods_of(methods)?;
    // Every file is read before anything is solved: a typo in the last
    // one is found at once.
    let nlps = files
        .iter()
        .map(|f| SimNlp::from_path(f).map(|n| (f, n)))
        .collect::<Result<Vec<_>, _>>()?;
    let several = nlps.len() > 1;
    let mut statuses = vec![];
    for (k, (file, nlp)) in nlps.iter().enumerate() {
        let mut records = vec![];
        let mut histories = vec![];
        for &m in &methods {
            let mut settings = nlp.settings.clone();
            settings.method = m;
            let start = Instant::now();
            let mut history = vec![];
            let sol = optim::solve(nlp, &settings, &mut |it| history.push(it.clone()));
            let wall = start.elapsed().as_secs_f64();
            let flown = nlp.fly(&sol.x, false);
            let record = SolveRecord::new(nlp, &sol, m, &flown, FinalState::Summary, false, wall);
            histories.push((m.name().to_string(), history));
            statuses.push(record.status);
            records.push(record);
        }
        let mut out = String::new();
        if markdown {
            if k > 0 {
                out += "\n";
            }
            out += &compare_markdown(&file.display().to_string(), &records);
        } else {
            if several {
                out += &format!("{}{}\n", if k > 0 { "\n" } else { "" }, file.display());
            }
            out += &compare_header();
            for r in &records {
                out += &compare_row(r);
            }
        }
        emit(&out);
        if let Some(dir) = &plot.plot {
            // Several problems: a folder each.
            let dir = if several {
                dir.join(file.file_stem().unwrap_or_default())
            } else {
                dir.clone()
            };
            figures::convergence(file, nlp, &histories, &dir, &plot.plot_format.0)?;
        }
    }
    // On stderr, so that a redirected Markdown file holds only the tables.
    for note in lacking {
        eprintln!("note: {note}");
    }
    // The worst outcome of the methods.
    Ok(if statuses.contains(&ResultStatus::SimulationFailed) {
        Exit::SimulationFailed
    } else if statuses.iter().any(|s| *s != ResultStatus::Converged) {
        Exit::NotConverged
    } else {
        Exit::Done
    })
}
