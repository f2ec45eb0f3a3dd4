//! `post-opt solve`: optimize (or target) a problem as its `[optimize]` says.

use std::path::Path;
use std::time::Instant;

use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Settings};
use post_opt::report::record::{FinalState, SolveRecord};
use post_opt::report::solve::{iteration_header, iteration_line, result_table};

use super::args::PlotArgs;
use super::{CliError, Exit, emit, figures, simulate};

pub fn run(
    file: &Path,
    method: Option<Method>,
    json: bool,
    write_solved: Option<&Path>,
    csv: Option<&Path>,
    plot: &PlotArgs,
) -> Result<Exit, CliError> {
    let nlp = SimNlp::from_path(file)?;
    if let Some(path) = write_solved {
        simulate::writable("--write-solved", path)?;
    }
    if let Some(path) = csv {
        simulate::writable("--csv", path)?;
    }
    let mut settings: Settings = nlp.settings.clone();
    match (method, &nlp.method_unavailable) {
        (Some(m), _) => settings.method = m,
        (None, Some(e)) => return Err(e.clone().into()),
        (None, None) => {}
    }
    let print = |line: String| {
        if json {
            eprintln!("{line}")
        } else {
            emit(&format!("{line}\n"))
        }
    };
    print(format!("method: {}", settings.method.name()));
    print(iteration_header());
    let start = Instant::now();
    let mut history = vec![];
    let sol = optim::solve(&nlp, &settings, &mut |it| {
        history.push(it.clone());
        print(iteration_line(it))
    });
    let wall = start.elapsed().as_secs_f64();
    let wants_trajectory = csv.is_some() || plot.plot.is_some();
    let flown = nlp.fly(&sol.x, wants_trajectory);
    let mut record = SolveRecord::new(
        &nlp,
        &sol,
        settings.method,
        &flown,
        FinalState::All,
        true,
        wall,
    );
    if let Ok(run) = &flown.run {
        record.notes.extend(nlp.ending_changes(run));
    }
    if let Some(path) = write_solved {
        let text = nlp
            .solved_toml(&sol.x, sol.status.name())
            .map_err(|e| CliError::Io {
                path: path.display().to_string(),
                source: std::io::Error::other(e),
            })?;
        std::fs::write(path, text).map_err(CliError::io(path))?;
    }
    if let Ok(run) = &flown.run {
        if let Some(path) = csv {
            simulate::write_csv(path, run)?;
        }
        if let Some(dir) = &plot.plot {
            figures::trajectory(file, run, dir, &plot.plot_format.0)?;
        }
    }
    if let Some(dir) = &plot.plot {
        figures::convergence(
            file,
            &nlp,
            &[(settings.method.name().to_string(), history)],
            dir,
            &plot.plot_format.0,
        )?;
    }
    if json {
        let text = serde_json::to_string_pretty(&record).unwrap_or_default();
        emit(&format!("{text}\n"));
    } else {
        emit(&format!("\n{}", result_table(&record)));
        emit(&format!("wall time: {wall:.3} s\n"));
    }
    // A trajectory asked for that cannot be flown is a failed simulation,
    // said once the results are out.
    if let (Err(e), true) = (&flown.run, wants_trajectory) {
        eprintln!(
            "error: the reported point could not be flown again, so no trajectory was written: {e}"
        );
        return Ok(Exit::SimulationFailed);
    }
    Ok(Exit::of_solve(record.status))
}
