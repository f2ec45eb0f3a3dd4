//! `post-opt compare`: several methods on one problem, side by side.

use std::path::Path;
use std::time::Instant;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method};
use post_opt::report::record::{FinalState, ResultStatus, SolveRecord};
use post_opt::report::solve::{compare_header, compare_row};

use super::args::{PlotArgs, parse_method};
use super::{CliError, Exit, emit, figures};

pub fn run(file: &Path, methods: &str, plot: &PlotArgs) -> Result<Exit, CliError> {
    let nlp = SimNlp::from_path(file)?;
    let methods: Vec<Method> = methods
        .split(',')
        .map(|m| parse_method(m.trim()))
        .collect::<Result<_, _>>()
        .map_err(|m| CliError::Usage(format!("--methods: {m}")))?;
    let mut out = compare_header();
    let mut statuses = vec![];
    let mut histories = vec![];
    for m in methods {
        let mut settings = nlp.settings.clone();
        settings.method = m;
        let start = Instant::now();
        let mut history = vec![];
        let sol = optim::solve(&nlp, &settings, &mut |it| history.push(it.clone()));
        let wall = start.elapsed().as_secs_f64();
        let flown = nlp.fly(&sol.x, false);
        let record = SolveRecord::new(&nlp, &sol, m, &flown, FinalState::Summary, false, wall);
        histories.push((m.name().to_string(), history));
        statuses.push(record.status);
        out += &compare_row(&record);
    }
    emit(&out);
    if let Some(dir) = &plot.plot {
        figures::convergence(file, &nlp, &histories, dir, &plot.plot_format.0)?;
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
