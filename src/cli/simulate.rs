//! `post-opt simulate`: fly a problem as written.

use std::path::Path;

use post_opt::{Problem, Run, RunOptions, RunStatus, SimError, Simulator, report};

use super::args::PlotArgs;
use super::{CliError, Exit, emit, figures};

/// The outcome of a run: done, or ended early.
pub fn exit_of(run: &Run) -> Exit {
    if run.status == RunStatus::Completed {
        Exit::Done
    } else {
        Exit::EndedEarly
    }
}

/// Writes the recorded trajectory of `run` as CSV.
pub fn write_csv(path: &Path, run: &Run) -> Result<(), CliError> {
    let file = std::fs::File::create(path).map_err(CliError::io(path))?;
    report::write_csv(run, std::io::BufWriter::new(file)).map_err(|e| CliError::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(e),
    })
}

/// Checks a TOML file's `[optimize]` section, if it has one, although a
/// simulation does not use it: bad input is refused before anything flies.
pub fn check_optimize(file: &Path) -> Result<(), CliError> {
    let toml = file
        .extension()
        .is_none_or(|e| !e.eq_ignore_ascii_case("json"));
    if toml {
        let src = post_opt::nlp::Source::read(file)?;
        if src.file.optimize.is_some() {
            post_opt::nlp::SimNlp::check(&src.name, &src.text, &src.file)?;
        }
    }
    Ok(())
}

/// The phase a failure happened in.
fn failed_phase(e: &SimError) -> &str {
    match e {
        SimError::NonFinite { phase, .. }
        | SimError::NonPositiveMass { phase, .. }
        | SimError::Diverged { phase, .. }
        | SimError::StepTooSmall { phase, .. }
        | SimError::TooManySteps { phase, .. }
        | SimError::SteeringSingular { phase, .. }
        | SimError::TooManySwitches { phase, .. } => phase,
    }
}

/// The phases completed before the one that failed, flown again as a
/// problem that ends there (phases before it do not depend on it, so they
/// are the same bit for bit); None when the first phase failed.
fn flown_before(problem: &Problem, e: &SimError) -> Option<Run> {
    let k = problem
        .phases
        .iter()
        .position(|p| p.name == failed_phase(e))?;
    if k == 0 {
        return None;
    }
    let mut prefix = problem.clone();
    prefix.phases.truncate(k);
    Simulator::new(prefix)
        .run(RunOptions { record: false })
        .ok()
}

pub fn run(file: &Path, csv: Option<&Path>, json: bool, plot: &PlotArgs) -> Result<Exit, CliError> {
    let problem = Problem::from_path(file)?;
    check_optimize(file)?;
    let source = problem.source.clone();
    let sim = Simulator::new(problem);
    let run = match sim.run(RunOptions {
        record: csv.is_some() || plot.plot.is_some(),
    }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("simulation failed: {e:#}");
            if json {
                let flown = flown_before(sim.problem(), &e);
                let doc = report::failed_run_json(&source, &e.to_string(), flown.as_ref());
                emit(&format!("{doc:#}\n"));
            }
            return Ok(Exit::SimulationFailed);
        }
    };
    if let Some(path) = csv {
        write_csv(path, &run)?;
    }
    if let Some(dir) = &plot.plot {
        figures::trajectory(file, &run, dir, &plot.plot_format.0)?;
    }
    if json {
        emit(&format!("{:#}\n", report::run_json(&source, &run)));
    } else {
        emit(&report::summary(&run));
    }
    Ok(exit_of(&run))
}
