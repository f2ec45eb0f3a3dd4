//! `post-opt simulate`: fly a problem as written.

use std::io::Write;
use std::path::Path;

use post_opt::{Problem, Run, RunOptions, RunStatus, Simulator, report};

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

/// Refuses an output path that cannot be written, before any work: an
/// existing folder, or a file in a folder that does not exist. `option`
/// names it (`--csv`).
pub fn writable(option: &str, path: &Path) -> Result<(), CliError> {
    let why = if path.is_dir() {
        "is a folder: give a file's path".to_string()
    } else {
        match path.parent() {
            Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
                format!("is in {}, which is not a folder that exists", dir.display())
            }
            _ => return Ok(()),
        }
    };
    Err(CliError::Usage(format!(
        "{option} {}: {why}",
        path.display()
    )))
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

pub fn run(file: &Path, csv: Option<&Path>, json: bool, plot: &PlotArgs) -> Result<Exit, CliError> {
    let problem = Problem::from_path(file)?;
    check_optimize(file)?;
    if let Some(path) = csv {
        writable("--csv", path)?;
    }
    let source = problem.source.clone();
    let design = problem.design.clone();
    let with_design = |doc| report::with_design(doc, &design);
    let sim = Simulator::new(problem);
    let (run, failed) = sim.run_partial(RunOptions {
        record: csv.is_some() || plot.plot.is_some(),
    });
    if let Some(e) = failed {
        eprintln!("simulation failed: {e:#}");
        // What was flown is still written, marked as incomplete.
        if let Some(path) = csv {
            write_csv(path, &run)?;
            let mut f = std::fs::OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(CliError::io(path))?;
            writeln!(f, "# incomplete: the simulation failed: {e}").map_err(CliError::io(path))?;
        }
        if json {
            let flown = (!run.phases.is_empty()).then_some(&run);
            let doc = with_design(report::failed_run_json(&source, &e.to_string(), flown));
            emit(&format!("{doc:#}\n"));
        }
        return Ok(Exit::SimulationFailed);
    }
    if let Some(path) = csv {
        write_csv(path, &run)?;
    }
    if let Some(dir) = &plot.plot {
        figures::trajectory(file, &run, dir, &plot.plot_format.0)?;
    }
    if json {
        emit(&format!(
            "{:#}\n",
            with_design(report::run_json(&source, &run))
        ));
    } else {
        emit(&(report::design_table(&design) + &report::summary(&run)));
    }
    Ok(exit_of(&run))
}
