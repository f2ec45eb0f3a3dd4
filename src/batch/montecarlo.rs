//! Monte Carlo runs as batches: the samples of a [`Dispersions`] file are
//! the cases (a column per dispersed path), run by the batch machinery
//! (threads, shards, `--resume`, `merge`) unchanged. Two modes: `simulate`
//! flies each sample open-loop with the file's values of the variables (a
//! solved file: the dispersion of a fixed trajectory); `solve` re-optimizes
//! each sample from the nominal problem's solution (the margin under
//! dispersion).

use std::time::Instant;

use super::dispersions::Dispersions;
use super::run::{Batch, fnv};
use crate::nlp::{Flown, SimNlp, Source, set_path};
use crate::optim::{self, EvalError, Method, Nlp};
use crate::problem::build;
use crate::problem::error::InputError;
use crate::problem::file::ProblemFile;
use crate::report::record::{MonteCarloRecord, SolveRecord};
use crate::sim::{RunOptions, Simulator};

/// How each sample is run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Flown open-loop with the file's values.
    Simulate,
    /// Re-optimized, starting from the nominal solution.
    Solve,
}

impl Mode {
    /// `simulate` or `solve`.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Simulate => "simulate",
            Mode::Solve => "solve",
        }
    }

    /// The mode named `s`.
    pub fn parse(s: &str) -> Result<Mode, String> {
        match s {
            "simulate" => Ok(Mode::Simulate),
            "solve" => Ok(Mode::Solve),
            _ => Err(format!("unknown mode '{s}' (simulate or solve)")),
        }
    }
}

/// What an open-loop sample is flown from: the file with the variables at
/// their values, and (when the file has `[optimize]`) its objective and
/// constraints to read from each flight.
#[derive(Clone, Debug)]
pub(super) struct OpenLoop {
    base: ProblemFile,
    nlp: Option<SimNlp>,
    /// The variables' values the samples fly.
    x0: Vec<f64>,
}

impl OpenLoop {
    /// Flies one sample (`row`, the values of `columns`); an error is a
    /// sample that makes no valid problem.
    pub(super) fn fly(
        &self,
        name: &str,
        columns: &[String],
        row: &[f64],
        clock: &Instant,
    ) -> Result<SolveRecord, String> {
        let mut file = self.base.clone();
        for (c, v) in columns.iter().zip(row) {
            set_path(&mut file, c, *v).map_err(|m| format!("{c} = {v}: {m}"))?;
        }
        let problem = build::build(name, "", &file).map_err(|e| e.to_string())?;
        let record = self.nlp.as_ref().is_some_and(SimNlp::records_trajectory);
        let sim = Simulator::new(problem);
        let run = sim
            .run(RunOptions { record })
            .map_err(|e| EvalError(e.to_string()));
        let nlp = self.nlp.as_ref();
        let (objective, values, c) = match (nlp, &run) {
            (Some(n), Ok(r)) => match (n.outputs_in(&file, r), n.eval_run(&self.x0, r)) {
                (Ok((o, v)), Ok(e)) => (o, Some(v), Some(e.c)),
                _ => (None, None, None),
            },
            _ => (None, None, None),
        };
        let flown = Flown {
            run,
            values,
            targets: nlp.map(SimNlp::constraint_targets).unwrap_or_default(),
        };
        Ok(SolveRecord::open_loop(
            nlp.map(|n| n as &dyn Nlp),
            sim.problem(),
            &flown,
            objective,
            c.as_deref(),
            clock.elapsed().as_secs_f64(),
        ))
    }
}

impl Batch {
    /// A Monte Carlo run of `n` samples of `disp` drawn from `seed`. The
    /// fingerprint covers the samples and the mode besides the batch's own.
    pub fn monte_carlo(
        src: &Source,
        disp: &Dispersions,
        seed: u64,
        n: usize,
        mode: Mode,
        method: Option<Method>,
    ) -> Result<Batch, InputError> {
        let cases = disp.cases(seed, n)?;
        let mut batch = match mode {
            Mode::Solve => Batch::new(src, cases, method, false)?,
            Mode::Simulate => {
                // The file must fly as given; [optimize] is optional here.
                build::build(&src.name, &src.text, &src.file)?;
                let nlp = match src.file.optimize {
                    Some(_) => Some(SimNlp::from_source(src)?),
                    None => None,
                };
                let x0: Vec<f64> = nlp
                    .as_ref()
                    .map(|n| n.variables().iter().map(|v| v.initial).collect())
                    .unwrap_or_default();
                let base = match &nlp {
                    Some(n) => n.file_at(&x0),
                    None => src.file.clone(),
                };
                let mut b = Batch::checked(src, cases, method, false)?;
                b.open_loop = Some(OpenLoop { base, nlp, x0 });
                b
            }
        };
        if mode == Mode::Solve {
            // Every sample starts from the nominal solution; each shard
            // solves it again, to the same bits.
            let nlp = SimNlp::from_source(src)?;
            let mut settings = nlp.settings.clone();
            if let Some(m) = method {
                settings.method = m;
            }
            // A solve chooses its variables: a sample of one would be
            // thrown away by the start.
            for (k, d) in disp.list.iter().enumerate() {
                if nlp.sets(&d.path) {
                    return Err(disp.error_at(
                        k,
                        format!(
                            "'{}' is an optimization variable: --mode solve chooses its value, so a sample of it would be lost; disperse it with --mode simulate, or disperse what the variable responds to",
                            d.path
                        ),
                    ));
                }
            }
            let sol = optim::solve(&nlp, &settings, &mut |_| {});
            if sol.status != optim::Status::Converged {
                return Err(InputError::Missing {
                    path: src.name.clone(),
                    message: format!(
                        "--mode solve: the nominal problem ended {} ({}); every sample would start from that point: make the nominal converge first",
                        sol.status.name(),
                        sol.message
                    ),
                });
            }
            batch.start = Some(sol.x);
        }
        let mut h = u64::from_str_radix(batch.id(), 16).unwrap_or(0);
        fnv(&mut h, mode.name().as_bytes());
        fnv(&mut h, &seed.to_le_bytes());
        for o in &disp.outputs {
            fnv(&mut h, o.as_bytes());
            fnv(&mut h, &[0]);
        }
        batch.set_id(format!("{h:016x}"));
        batch.monte_carlo = Some(MonteCarloRecord {
            mode: mode.name().to_string(),
            seed,
            outputs: disp.outputs.clone(),
        });
        Ok(batch)
    }
}
