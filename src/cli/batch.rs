//! `post-opt batch` and `post-opt merge`: many cases of one problem, and
//! the shards of a batch joined.

use std::path::{Path, PathBuf};

use post_opt::batch::{self, Batch, BatchOptions, Cases};
use post_opt::nlp::Source;
use post_opt::optim::Method;

use super::args::PlotArgs;
use super::{CliError, Exit, figures};

/// Figure options of `batch`.
pub struct BatchPlot {
    pub args: PlotArgs,
    pub x: Option<String>,
    pub y: String,
    pub group: Option<String>,
}

#[allow(clippy::too_many_arguments)]
pub fn run(
    file: &Path,
    cases: Option<&Path>,
    sweeps: &[String],
    method: Option<Method>,
    warm_start: bool,
    fig: BatchPlot,
    opts: BatchOptions,
) -> Result<Exit, CliError> {
    let usage = |message: &str| CliError::Usage(message.to_string());
    match opts.jobs {
        Some(0) => return Err(usage("--jobs must be at least 1")),
        Some(j) if j > batch::MAX_JOBS => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            return Err(CliError::Usage(format!(
                "--jobs {j}: at most {} threads (this machine has {cores} cores; more gain nothing)",
                batch::MAX_JOBS
            )));
        }
        _ => {}
    }
    if opts.resume && opts.out.is_none() {
        return Err(usage("--resume needs --out (the file to finish)"));
    }
    if fig.args.plot.is_some() && opts.out.is_none() {
        return Err(usage("--plot needs --out (the figure is drawn from it)"));
    }
    let table = match (cases, sweeps.is_empty()) {
        (None, true) => {
            return Err(usage(
                "give the cases: --cases FILE.csv and/or --sweep PATH=START:STOP:COUNT",
            ));
        }
        (Some(c), true) => Cases::from_csv(c)?,
        (None, false) => Cases::from_sweeps(sweeps)?,
        (Some(c), false) => Cases::from_csv(c)?.product(&Cases::from_sweeps(sweeps)?)?,
    };
    let src = Source::read(file)?;
    let batch = Batch::new(&src, table, method, warm_start)?;
    let quiet = !opts.progress;
    let s = batch.run(&opts)?;
    if !quiet {
        let solved = s.cases - s.resumed;
        eprintln!(
            "batch: {} cases: {} converged, {} not converged{}; {:.2} s, {:.1} cases/s{}",
            s.cases,
            s.converged,
            s.not_converged,
            if s.resumed > 0 {
                format!(" ({} resumed)", s.resumed)
            } else {
                String::new()
            },
            s.wall_time_s,
            solved as f64 / s.wall_time_s.max(1e-9),
            if solved > 0 {
                format!(
                    ", {:.1} iterations per case",
                    s.iterations as f64 / solved as f64
                )
            } else {
                String::new()
            }
        );
    }
    if let (Some(dir), Some(out)) = (&fig.args.plot, &opts.out) {
        figures::batch(
            out,
            dir,
            &fig.args.plot_format.0,
            fig.x.as_deref(),
            &fig.y,
            fig.group.as_deref(),
        )?;
    }
    Ok(if s.converged == s.cases {
        Exit::Done
    } else {
        Exit::NotConverged
    })
}

pub fn merge(inputs: &[PathBuf], out: &Path, csv: Option<&Path>) -> Result<Exit, CliError> {
    let paths: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let total = batch::merge(&paths, out)?;
    if let Some(c) = csv {
        let (lines, _) = batch::read_lines(out)?;
        let refs: Vec<&batch::CaseLine> = lines.iter().collect();
        batch::write_csv_table(&refs, c)?;
    }
    eprintln!(
        "merged {} files: {total} cases in {}",
        inputs.len(),
        out.display()
    );
    Ok(Exit::Done)
}
