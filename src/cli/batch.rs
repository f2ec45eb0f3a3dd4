//! `post-opt batch` and `post-opt merge`: many cases of one problem, and
//! the shards of a batch joined.

use std::path::{Path, PathBuf};

use post_opt::batch::{self, Batch, BatchOptions, Cases, Dispersions};
use post_opt::nlp::Source;
use post_opt::optim::Method;

use super::args::{MonteCarloArgs, PlotArgs};
use super::{CliError, Exit, figures, simulate};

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
    mc: &MonteCarloArgs,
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
    if let Some(p) = &opts.csv {
        simulate::writable("--csv", p)?;
    }
    if let Some(p) = &mc.summary {
        simulate::writable("--summary", p)?;
    }
    let monte_carlo = mc.monte_carlo.is_some() || mc.dispersions.is_some();
    let batch = if monte_carlo {
        if cases.is_some() || !sweeps.is_empty() {
            return Err(usage(
                "--monte-carlo draws its cases: give it no --cases or --sweep",
            ));
        }
        if warm_start {
            return Err(usage(
                "--monte-carlo: every sample starts from the nominal (--mode solve); no --warm-start",
            ));
        }
        let (Some(n), Some(disp)) = (mc.monte_carlo, &mc.dispersions) else {
            return Err(usage(if mc.monte_carlo.is_none() {
                "--dispersions needs --monte-carlo N (the number of samples)"
            } else {
                "--monte-carlo needs --dispersions DISP.toml (what to disperse)"
            }));
        };
        let src = Source::read(file)?;
        let d = Dispersions::read(disp, &src.file)?;
        let seed = mc.seed.or(d.seed).unwrap_or(0);
        Batch::monte_carlo(
            &src,
            &d,
            seed,
            n,
            mc.mode.unwrap_or(batch::Mode::Simulate),
            method,
        )?
    } else {
        if mc.seed.is_some() || mc.summary.is_some() || mc.mode.is_some() {
            return Err(usage(
                "--seed, --mode and --summary are for --monte-carlo runs",
            ));
        }
        let table = match (cases, sweeps.is_empty()) {
            (None, true) => {
                return Err(usage(
                    "give the cases: --cases FILE.csv and/or --sweep PATH=START:STOP:COUNT, or --monte-carlo N --dispersions DISP.toml",
                ));
            }
            (Some(c), true) => Cases::from_csv(c)?,
            (None, false) => Cases::from_sweeps(sweeps)?,
            (Some(c), false) => Cases::from_csv(c)?.product(&Cases::from_sweeps(sweeps)?)?,
        };
        let src = Source::read(file)?;
        Batch::new(&src, table, method, warm_start)?
    };
    let quiet = !opts.progress;
    let s = batch.run(&opts)?;
    if let Some(summary) = &s.monte_carlo {
        let path = mc
            .summary
            .clone()
            .or_else(|| opts.out.as_deref().map(batch::summary_path));
        if let Some(p) = &path {
            summary.write(p)?;
        }
        if !quiet {
            eprint!("{}", summary.table());
            if let Some(p) = &path {
                eprintln!("statistics in {}", p.display());
            }
        }
    }
    if !quiet {
        let solved = s.cases - s.resumed;
        let open_loop = s.monte_carlo.as_ref().is_some_and(|m| m.mode == "simulate");
        let (ok, not_ok) = match open_loop {
            true => ("completed", "failed"),
            false => ("converged", "not converged"),
        };
        eprintln!(
            "batch: {} cases: {} {ok}, {} {not_ok}{}; {:.2} s, {:.1} cases/s{}",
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
            if solved > 0 && !open_loop {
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
    if let Some(c) = csv {
        simulate::writable("--csv", c)?;
    }
    let paths: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let total = batch::merge(&paths, out)?;
    let (lines, _) = batch::read_lines(out)?;
    let refs: Vec<&batch::CaseLine> = lines.iter().collect();
    if let Some(c) = csv {
        batch::write_csv_table(&refs, c)?;
    }
    eprintln!(
        "merged {} files: {total} cases in {}",
        inputs.len(),
        out.display()
    );
    // The statistics of the whole run, from the lines in case order: the
    // bits of the one-machine summary.
    if let Some(summary) = batch::summarize(&refs) {
        let p = batch::summary_path(out);
        summary.write(&p)?;
        eprint!("{}", summary.table());
        eprintln!("statistics in {}", p.display());
    }
    Ok(Exit::Done)
}
