//! Solving the cases: a rayon pool of `jobs` threads runs the cases and,
//! inside them, the finite-difference simulations (one pool, so nothing is
//! oversubscribed). With warm starts the cases form a tree fixed in advance
//! (each starts from its nearest earlier case), so the results are the same
//! for any number of threads. Lines come out in case order on stdout; a
//! file gets each line as its case finishes (what `--resume` keeps) and is
//! rewritten in case order at the end.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use super::cases::{Cases, Origin, Shard};
use super::lines::{
    CaseLine, output_target, read_lines, refuse_existing, write_csv_table, write_sorted,
};
use super::montecarlo::OpenLoop;
use crate::nlp::{SimNlp, Source, set_path};
use crate::optim::{self, Method};
use crate::problem::error::{InputError, Location};
use crate::problem::file::ProblemFile;
use crate::report::record::{
    CaseRecord, FinalState, Inputs, MonteCarloRecord, SolveRecord, phase_ends,
};

/// The most threads `--jobs` may ask for. More threads than cores gain
/// nothing (results do not depend on the count), and a pool of a hundred
/// thousand (each with a 64 MiB stack reserved) never finishes starting.
pub const MAX_JOBS: usize = 1024;

/// A problem file and its cases.
#[derive(Clone, Debug)]
pub struct Batch {
    name: String,
    base: ProblemFile,
    id: String,
    /// The cases.
    pub cases: Cases,
    method: Option<Method>,
    warm_start: bool,
    /// A Monte Carlo run: what its lines say of it.
    pub(super) monte_carlo: Option<MonteCarloRecord>,
    /// Where every case without a warm start starts (a Monte Carlo solve:
    /// the nominal solution); the file's values when None.
    pub(super) start: Option<Vec<f64>>,
    /// A Monte Carlo simulate run: the cases are flown, not solved.
    pub(super) open_loop: Option<OpenLoop>,
}

/// How to run a batch.
#[derive(Clone, Debug, Default)]
pub struct BatchOptions {
    /// Threads (default: all cores).
    pub jobs: Option<usize>,
    /// Solve only this slice of the cases.
    pub shard: Option<Shard>,
    /// Keep the results already in `out` and solve only the missing cases.
    pub resume: bool,
    /// JSON-lines output; stdout when absent.
    pub out: Option<PathBuf>,
    /// Also write the results as a CSV table.
    pub csv: Option<PathBuf>,
    /// Draw a progress bar on stderr (when it is a terminal).
    pub progress: bool,
}

/// Counts of a finished batch (over the selected cases, resumed ones included).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Summary {
    /// Cases selected (after sharding).
    pub cases: usize,
    /// Cases that converged.
    pub converged: usize,
    /// Cases that did not converge or failed.
    pub not_converged: usize,
    /// Cases found already done in the output (`--resume`).
    pub resumed: usize,
    /// Iterations of the cases solved now.
    pub iterations: usize,
    /// Wall-clock time of the run.
    pub wall_time_s: f64,
    /// A Monte Carlo run: the statistics of its (selected) samples.
    pub monte_carlo: Option<super::stats::MonteCarloSummary>,
}

/// FNV-1a, for a batch fingerprint.
pub(super) fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

impl Batch {
    /// Checks the problem (it needs `[optimize]`) and that every column names
    /// a problem path. The fingerprint covers the problem file's text.
    pub fn new(
        src: &Source,
        cases: Cases,
        method: Option<Method>,
        warm_start: bool,
    ) -> Result<Batch, InputError> {
        let nlp = SimNlp::from_source(src)?;
        if let (None, Some(e)) = (method, &nlp.method_unavailable) {
            return Err(e.clone());
        }
        Batch::checked(src, cases, method, warm_start)
    }

    /// [`Batch::new`] for a problem checked already (with or without
    /// `[optimize]`): the columns are checked against it.
    pub(super) fn checked(
        src: &Source,
        cases: Cases,
        method: Option<Method>,
        warm_start: bool,
    ) -> Result<Batch, InputError> {
        if cases.is_empty() {
            return Err(InputError::Missing {
                path: cases.source.clone(),
                message: "no cases".into(),
            });
        }
        for (j, col) in cases.columns.iter().enumerate() {
            let mut probe = src.file.clone();
            // Every path takes 1 (a value error needs another), so a path
            // refused with it names nothing; one refusing the first case's
            // value is that cell's fault, not the header's.
            set_path(&mut probe, col, 1.0).map_err(|m| match cases.origins.get(j) {
                Some(o @ Origin::Csv { .. }) => {
                    o.error(col, format!("column {} names no problem path: {m}", j + 1))
                }
                Some(o @ Origin::Sweep(_)) => {
                    o.error(col, format!("'{col}' is not a problem path: {m}"))
                }
                None => InputError::Invalid {
                    path: cases.source.clone(),
                    at: Location::default(),
                    key: col.clone(),
                    message: format!("column {} names no problem path: {m}", j + 1),
                },
            })?;
            set_path(&mut probe, col, cases.rows[0][j]).map_err(|m| {
                let message = format!("the first case's value is refused: {m}");
                match (cases.origins.get(j), cases.first_row.get(j)) {
                    (Some(Origin::Csv { path, .. }), Some(at)) => InputError::Invalid {
                        path: path.clone(),
                        at: *at,
                        key: col.clone(),
                        message,
                    },
                    (Some(o), _) => o.error(col, message),
                    (None, _) => InputError::Invalid {
                        path: cases.source.clone(),
                        at: Location::default(),
                        key: col.clone(),
                        message,
                    },
                }
            })?;
        }
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        fnv(&mut h, src.text.as_bytes());
        for c in &cases.columns {
            fnv(&mut h, c.as_bytes());
            fnv(&mut h, &[0]);
        }
        for r in &cases.rows {
            for v in r {
                fnv(&mut h, &v.to_bits().to_le_bytes());
            }
        }
        fnv(&mut h, method.map_or("file", |m| m.name()).as_bytes());
        fnv(&mut h, &[u8::from(warm_start)]);
        Ok(Batch {
            name: src.name.clone(),
            base: src.file.clone(),
            id: format!("{h:016x}"),
            cases,
            method,
            warm_start,
            monte_carlo: None,
            start: None,
            open_loop: None,
        })
    }

    pub(super) fn set_id(&mut self, id: String) {
        self.id = id;
    }

    /// The batch fingerprint written in every line (problem text, cases, method, warm start).
    pub fn id(&self) -> &str {
        &self.id
    }

    /// Solves case `i` from `start` (or the file's values) and returns its line.
    pub fn solve_case(
        &self,
        i: usize,
        start: Option<&[f64]>,
        warm_from: Option<usize>,
    ) -> CaseLine {
        let clock = Instant::now();
        let row = &self.cases.rows[i];
        let result = match &self.open_loop {
            Some(ol) => ol.fly(&self.name, &self.cases.columns, row, &clock),
            None => self.solve_row(row, start, &clock),
        }
        .unwrap_or_else(|message| SolveRecord::input_error(message, clock.elapsed().as_secs_f64()));
        CaseLine::of(CaseRecord {
            batch: self.id.clone(),
            case: i,
            total_cases: self.cases.len(),
            inputs: Inputs(
                self.cases
                    .columns
                    .iter()
                    .cloned()
                    .zip(row.iter().copied())
                    .collect(),
            ),
            warm_start_from: warm_from,
            monte_carlo: self.monte_carlo.clone(),
            result,
        })
    }

    /// The record of one row, or why the row makes no valid problem.
    fn solve_row(
        &self,
        row: &[f64],
        start: Option<&[f64]>,
        clock: &Instant,
    ) -> Result<SolveRecord, String> {
        let mut file = self.base.clone();
        for (c, v) in self.cases.columns.iter().zip(row) {
            set_path(&mut file, c, *v).map_err(|m| format!("{c} = {v}: {m}"))?;
        }
        // A row whose values make no valid problem is an input error, not a
        // start that cannot be flown.
        crate::problem::build::build(&self.name, "", &file).map_err(|e| e.to_string())?;
        let mut nlp = SimNlp::new(&self.name, "", &file).map_err(|e| e.to_string())?;
        if let Some(x) = start {
            nlp.start_from(x);
        }
        let mut settings = nlp.settings.clone();
        if let Some(m) = self.method {
            settings.method = m;
        }
        let sol = optim::solve(&nlp, &settings, &mut |_| {});
        let flown = nlp.fly(&sol.x, false);
        let mut record = SolveRecord::new(
            &nlp,
            &sol,
            settings.method,
            &flown,
            FinalState::Summary,
            false,
            clock.elapsed().as_secs_f64(),
        );
        if let Ok(run) = &flown.run {
            record.notes.extend(nlp.ending_changes(run));
        }
        if self.monte_carlo.is_some()
            && let (Ok(run), Ok(problem)) = (&flown.run, nlp.problem_at(&sol.x))
        {
            record.phase_ends = phase_ends(run, &problem);
        }
        Ok(record)
    }

    /// Solves the selected cases, streaming one line per case to `opts.out`
    /// (or stdout) as each finishes; at the end the output is rewritten in case
    /// order. Errors are setup problems (output not writable, a resumed file
    /// of another batch); a case that fails is a line with its status.
    pub fn run(&self, opts: &BatchOptions) -> Result<Summary, InputError> {
        let clock = Instant::now();
        let n = self.cases.len();
        let selected: Vec<usize> = (0..n)
            .filter(|i| opts.shard.is_none_or(|s| s.contains(*i)))
            .collect();
        let parents = if self.warm_start {
            self.cases.nearest_earlier(&selected)
        } else {
            vec![None; selected.len()]
        };
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for (&i, p) in selected.iter().zip(&parents) {
            match p {
                Some(p) => children[*p].push(i),
                None => roots.push(i),
            }
        }
        // The output is checked (and a symlink resolved) before any work.
        let target = opts.out.as_deref().map(output_target).transpose()?;
        let done = self.resume_state(opts, target.as_deref())?;
        let out_err = |e: std::io::Error| InputError::Io {
            path: opts
                .out
                .as_ref()
                .map_or("stdout".into(), |p| p.display().to_string()),
            message: e.to_string(),
        };
        let sink: Box<dyn Write + Send> = match &target {
            Some(p) => Box::new(
                std::fs::OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(p)
                    .map_err(out_err)?,
            ),
            None => Box::new(std::io::stdout()),
        };
        let progress = if opts.progress {
            indicatif::ProgressBar::with_draw_target(
                Some(selected.len() as u64),
                indicatif::ProgressDrawTarget::stderr(),
            )
        } else {
            indicatif::ProgressBar::hidden()
        };
        progress.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} cases  {msg}  ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        let converged_before = done.values().filter(|l| l.converged()).count();
        // Lines to stdout come out in case order as soon as the cases before
        // them are done; a file gets them as they finish (for --resume) and
        // is rewritten in case order at the end.
        let in_order = opts.out.is_none().then(|| InOrder {
            position: selected.iter().enumerate().map(|(k, &i)| (i, k)).collect(),
            next: 0,
            waiting: BTreeMap::new(),
        });
        let state = Mutex::new(Shared {
            sink,
            error: None,
            converged: converged_before,
            failed: done.len() - converged_before,
            iterations: 0,
            in_order,
            kept: Vec::new(),
            keep: opts.out.is_none() && (opts.csv.is_some() || self.monte_carlo.is_some()),
        });
        progress.set_position(done.len() as u64);
        progress.set_message(format!(
            "converged {converged_before}, not converged {}",
            done.len() - converged_before
        ));
        let ctx = Ctx {
            batch: self,
            done: &done,
            children: &children,
            state: &state,
            progress: &progress,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(opts.jobs.unwrap_or(0))
            .stack_size(64 << 20)
            .build()
            .map_err(|e| InputError::Io {
                path: "--jobs".into(),
                message: e.to_string(),
            })?;
        pool.install(|| {
            rayon::scope(|s| {
                for &r in &roots {
                    ctx.visit(s, r, self.start.clone(), None);
                }
            })
        });
        progress.finish_and_clear();
        let shared = state
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(e) = shared.error {
            // A closed stdout (`| head`) just ends the batch.
            if opts.out.is_some() || e.kind() != std::io::ErrorKind::BrokenPipe {
                return Err(out_err(e));
            }
        }
        drop(shared.sink);
        let mut lines: Vec<CaseLine> = match &target {
            Some(p) => read_lines(p)?.0,
            None => shared.kept,
        };
        lines.sort_by_key(|l| l.case());
        let refs: Vec<&CaseLine> = lines.iter().collect();
        if let Some(p) = &target {
            write_sorted(&refs, p)?;
        }
        if let Some(p) = &opts.csv {
            write_csv_table(&refs, p)?;
        }
        Ok(Summary {
            cases: selected.len(),
            converged: shared.converged,
            not_converged: shared.failed,
            resumed: done.len(),
            iterations: shared.iterations,
            wall_time_s: clock.elapsed().as_secs_f64(),
            monte_carlo: super::stats::summarize(&refs),
        })
    }

    /// With `--resume`, the valid lines already in the output (the torn tail
    /// cut off); without it, the output must be new or empty.
    fn resume_state(
        &self,
        opts: &BatchOptions,
        target: Option<&Path>,
    ) -> Result<HashMap<usize, CaseLine>, InputError> {
        let (Some(out), Some(path)) = (&opts.out, target) else {
            return Ok(HashMap::new());
        };
        let name = out.display().to_string();
        let size = std::fs::metadata(path).map_or(0, |m| m.len());
        if !opts.resume {
            refuse_existing(out, "add --resume to finish that batch, or remove it")?;
            return Ok(HashMap::new());
        }
        let (lines, valid) = read_lines(path)?;
        let mut done = HashMap::new();
        for l in lines {
            let wrong = |message: String| InputError::Missing {
                path: name.clone(),
                message,
            };
            let case = l.case();
            if l.record.batch != self.id {
                return Err(wrong(format!(
                    "case {case} was written by another batch (a different problem file, cases, method or warm start): not resumable"
                )));
            }
            // The shard's rule, not a search of the selection (a million cases).
            if case >= self.cases.len() || opts.shard.is_some_and(|s| !s.contains(case)) {
                return Err(wrong(format!("case {case} is not in this shard")));
            }
            if done.contains_key(&case) {
                return Err(wrong(format!("case {case} is there twice")));
            }
            done.insert(case, l);
        }
        if (valid as u64) < size {
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .map_err(|e| InputError::Io {
                    path: name.clone(),
                    message: e.to_string(),
                })?;
            f.set_len(valid as u64).map_err(|e| InputError::Io {
                path: name.clone(),
                message: e.to_string(),
            })?;
        }
        Ok(done)
    }
}

struct Shared {
    sink: Box<dyn Write + Send>,
    error: Option<std::io::Error>,
    converged: usize,
    failed: usize,
    iterations: usize,
    /// Lines held back until the cases before them are written (stdout).
    in_order: Option<InOrder>,
    /// The lines written to stdout, kept for the CSV table.
    kept: Vec<CaseLine>,
    keep: bool,
}

/// Case order for a stream that cannot be rewritten at the end.
struct InOrder {
    /// Case → its place among the selected cases.
    position: HashMap<usize, usize>,
    /// The place of the next line to write.
    next: usize,
    /// Finished lines by place, waiting for the ones before them.
    waiting: BTreeMap<usize, String>,
}

impl Shared {
    /// Writes `text` as a line, now or (in case order) once its turn comes.
    fn write(&mut self, case: usize, text: &str) {
        let ready: Vec<String> = match &mut self.in_order {
            None => vec![text.to_string()],
            Some(o) => {
                let place = o.position.get(&case).copied().unwrap_or(o.next);
                o.waiting.insert(place, text.to_string());
                let mut ready = Vec::new();
                while let Some(t) = o.waiting.remove(&o.next) {
                    ready.push(t);
                    o.next += 1;
                }
                ready
            }
        };
        for t in ready {
            if self.error.is_some() {
                return;
            }
            let mut bytes = t.into_bytes();
            bytes.push(b'\n');
            if let Err(e) = self.sink.write_all(&bytes).and_then(|_| self.sink.flush()) {
                self.error = Some(e);
            }
        }
    }
}

struct Ctx<'a> {
    batch: &'a Batch,
    done: &'a HashMap<usize, CaseLine>,
    children: &'a [Vec<usize>],
    state: &'a Mutex<Shared>,
    progress: &'a indicatif::ProgressBar,
}

impl<'a> Ctx<'a> {
    /// Solves case `i` (unless already done), then its warm-start children.
    fn visit<'s>(
        &'s self,
        s: &rayon::Scope<'s>,
        i: usize,
        start: Option<Vec<f64>>,
        warm_from: Option<usize>,
    ) where
        'a: 's,
    {
        s.spawn(move |s| {
            if self.failed_output() {
                return;
            }
            let line = match self.done.get(&i) {
                Some(l) => l.clone(),
                None => {
                    let l = self.batch.solve_case(i, start.as_deref(), warm_from);
                    self.record(&l);
                    l
                }
            };
            // Neighbours start from this case's solution when it converged,
            // otherwise from where this case started.
            let next = line.record.start_for_neighbours();
            let next_from = if line.converged() {
                Some(i)
            } else {
                line.record.warm_start_from
            };
            for &c in &self.children[i] {
                self.visit(s, c, next.clone(), next_from);
            }
        });
    }

    /// True once writing the output has failed: the rest is not solved.
    fn failed_output(&self) -> bool {
        self.state.lock().map_or(true, |st| st.error.is_some())
    }

    fn record(&self, line: &CaseLine) {
        let mut st = self
            .state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if line.converged() {
            st.converged += 1;
        } else {
            st.failed += 1;
        }
        st.iterations += line.record.result.iterations;
        st.write(line.case(), &line.text);
        if st.keep {
            st.kept.push(line.clone());
        }
        self.progress.inc(1);
        self.progress.set_message(format!(
            "converged {}, not converged {}",
            st.converged, st.failed
        ));
    }
}
