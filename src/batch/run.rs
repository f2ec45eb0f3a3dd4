//! Solving the cases: a rayon pool of `jobs` threads runs the cases and,
//! inside them, the finite-difference simulations (one pool, so nothing is
//! oversubscribed). With warm starts the cases form a tree fixed in advance
//! (each starts from its nearest earlier case), so the results are the same
//! for any number of threads.

use std::collections::HashMap;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use serde_json::{Map, Value, json};

use super::cases::{Cases, Shard};
use super::lines::{CaseLine, read_lines, write_csv_table, write_sorted};
use crate::nlp::{SimNlp, set_path};
use crate::optim::{self, Method, Nlp};
use crate::problem::error::{InputError, Location};
use crate::problem::file::ProblemFile;
use crate::state::Var;

/// Final-state values every result line carries (besides the objective and
/// constrained variables).
const FINAL_KEYS: [Var; 12] = [
    Var::Time,
    Var::Altitude,
    Var::VelocityInertialNorm,
    Var::FlightPathInertial,
    Var::Mass,
    Var::PropellantMass,
    Var::Latitude,
    Var::Longitude,
    Var::Downrange,
    Var::Inclination,
    Var::ApogeeAltitude,
    Var::PerigeeAltitude,
];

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
}

/// FNV-1a, for a batch fingerprint.
fn fnv(hash: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *hash ^= u64::from(*b);
        *hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

impl Batch {
    /// Checks the problem (it needs `[optimize]`) and that every column names
    /// a problem path. `text` is the problem file's text (for its fingerprint).
    pub fn new(
        name: &str,
        text: &str,
        base: &ProblemFile,
        cases: Cases,
        method: Option<Method>,
        warm_start: bool,
    ) -> Result<Batch, InputError> {
        SimNlp::new(name, text, base)?;
        if cases.is_empty() {
            return Err(InputError::Missing {
                path: cases.source.clone(),
                message: "no cases".into(),
            });
        }
        for (j, col) in cases.columns.iter().enumerate() {
            let mut probe = base.clone();
            set_path(&mut probe, col, cases.rows[0][j]).map_err(|m| InputError::Invalid {
                path: cases.source.clone(),
                at: Location {
                    line: 1,
                    column: j + 1,
                },
                key: col.clone(),
                message: format!("column {} names no problem path: {m}", j + 1),
            })?;
        }
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        fnv(&mut h, text.as_bytes());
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
            name: name.to_string(),
            base: base.clone(),
            id: format!("{h:016x}"),
            cases,
            method,
            warm_start,
        })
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
        let mut inputs = Map::new();
        for (c, v) in self.cases.columns.iter().zip(row) {
            inputs.insert(c.clone(), num(*v));
        }
        let mut line = Map::new();
        line.insert("batch".into(), json!(self.id));
        line.insert("case".into(), json!(i));
        line.insert("total_cases".into(), json!(self.cases.len()));
        line.insert("inputs".into(), Value::Object(inputs));
        line.insert(
            "warm_start_from".into(),
            warm_from.map_or(Value::Null, |p| json!(p)),
        );
        let result = self.solve_row(row, start);
        match result {
            Ok(fields) => line.extend(fields),
            Err(message) => {
                line.insert("status".into(), json!("input_error"));
                line.insert("message".into(), json!(message));
                line.insert("objective".into(), Value::Null);
                line.insert("iterations".into(), json!(0));
                line.insert("simulations".into(), json!(0));
                line.insert("max_constraint_violation".into(), Value::Null);
                line.insert("variables".into(), json!([]));
                line.insert("constraints".into(), json!([]));
                line.insert("final".into(), Value::Null);
            }
        }
        line.insert("wall_time_s".into(), num(clock.elapsed().as_secs_f64()));
        let value = Value::Object(line);
        let text = value.to_string();
        CaseLine {
            case: i,
            batch: self.id.clone(),
            total_cases: self.cases.len(),
            status: value["status"].as_str().unwrap_or("").to_string(),
            text,
            value,
        }
    }

    fn solve_row(&self, row: &[f64], start: Option<&[f64]>) -> Result<Map<String, Value>, String> {
        let mut file = self.base.clone();
        for (c, v) in self.cases.columns.iter().zip(row) {
            set_path(&mut file, c, *v).map_err(|m| format!("{c} = {v}: {m}"))?;
        }
        let mut nlp = SimNlp::new(&self.name, "", &file).map_err(|e| e.to_string())?;
        if let Some(x) = start {
            nlp.start_from(x);
        }
        let mut settings = nlp.settings.clone();
        if let Some(m) = self.method {
            settings.method = m;
        }
        let sol = optim::solve(&nlp, &settings, &mut |_| {});
        let run = nlp.run_at(&sol.x, false).ok();
        let outputs = run.as_ref().and_then(|r| nlp.outputs(r).ok());
        let targets = nlp.constraint_targets();
        let mut m = Map::new();
        m.insert("status".into(), json!(sol.status.name()));
        m.insert("message".into(), json!(sol.message));
        m.insert("method".into(), json!(settings.method.name()));
        m.insert(
            "objective".into(),
            if nlp.objective().is_some() {
                num(sol.objective)
            } else {
                Value::Null
            },
        );
        m.insert("iterations".into(), json!(sol.iterations));
        m.insert("simulations".into(), json!(sol.evaluations));
        m.insert("max_constraint_violation".into(), num(sol.max_violation));
        m.insert(
            "variables".into(),
            nlp.variables()
                .iter()
                .zip(&sol.x)
                .map(|(v, x)| json!({"name": v.name, "initial": num(v.initial), "final": num(*x)}))
                .collect(),
        );
        m.insert(
            "constraints".into(),
            nlp.constraints()
                .iter()
                .enumerate()
                .map(|(k, c)| {
                    json!({"name": c.name, "target": num(targets[k]),
                           "value": outputs.as_ref().map_or(Value::Null, |o| num(o.1[k]))})
                })
                .collect(),
        );
        let final_state = run.as_ref().and_then(|r| r.final_state()).map(|s| {
            FINAL_KEYS
                .iter()
                .map(|v| (v.key().to_string(), num(s.display(*v))))
                .collect::<Map<_, _>>()
        });
        m.insert(
            "final".into(),
            final_state.map_or(Value::Null, Value::Object),
        );
        Ok(m)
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
        let done = self.resume_state(opts, &selected)?;
        let out_err = |e: std::io::Error| InputError::Io {
            path: opts
                .out
                .as_ref()
                .map_or("stdout".into(), |p| p.display().to_string()),
            message: e.to_string(),
        };
        let sink: Box<dyn Write + Send> = match &opts.out {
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
        let converged_before = done.values().filter(|l| l.status == "converged").count();
        let state = Mutex::new(Shared {
            sink,
            error: None,
            converged: converged_before,
            failed: done.len() - converged_before,
            iterations: 0,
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
                    ctx.visit(s, r, None, None);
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
        let mut lines: Vec<CaseLine> = match &opts.out {
            Some(p) => read_lines(p)?.0,
            None => Vec::new(),
        };
        lines.sort_by_key(|l| l.case);
        let refs: Vec<&CaseLine> = lines.iter().collect();
        if let Some(p) = &opts.out {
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
        })
    }

    /// With `--resume`, the valid lines already in the output (the torn tail
    /// cut off); without it, the output must be new or empty.
    fn resume_state(
        &self,
        opts: &BatchOptions,
        selected: &[usize],
    ) -> Result<HashMap<usize, CaseLine>, InputError> {
        let Some(path) = &opts.out else {
            return Ok(HashMap::new());
        };
        let name = path.display().to_string();
        let size = std::fs::metadata(path).map_or(0, |m| m.len());
        if !opts.resume {
            if size > 0 {
                return Err(InputError::Missing {
                    path: name,
                    message:
                        "the output file exists: add --resume to finish that batch, or remove it"
                            .into(),
                });
            }
            return Ok(HashMap::new());
        }
        let (lines, valid) = read_lines(path)?;
        let mut done = HashMap::new();
        for l in lines {
            let wrong = |message: String| InputError::Missing {
                path: name.clone(),
                message,
            };
            if l.batch != self.id {
                return Err(wrong(format!(
                    "case {} was written by another batch (a different problem file, cases, method or warm start): not resumable",
                    l.case
                )));
            }
            if !selected.contains(&l.case) {
                return Err(wrong(format!("case {} is not in this shard", l.case)));
            }
            if done.contains_key(&l.case) {
                return Err(wrong(format!("case {} is there twice", l.case)));
            }
            done.insert(l.case, l);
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
            let (next, next_from) = if line.status == "converged" {
                (line.start_for_neighbours(), Some(i))
            } else {
                (
                    line.start_for_neighbours(),
                    line.value
                        .get("warm_start_from")
                        .and_then(Value::as_u64)
                        .map(|v| v as usize),
                )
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
        if line.status == "converged" {
            st.converged += 1;
        } else {
            st.failed += 1;
        }
        st.iterations += line
            .value
            .get("iterations")
            .and_then(Value::as_u64)
            .unwrap_or(0) as usize;
        if st.error.is_none() {
            let mut bytes = line.text.clone().into_bytes();
            bytes.push(b'\n');
            if let Err(e) = st.sink.write_all(&bytes).and_then(|_| st.sink.flush()) {
                st.error = Some(e);
            }
        }
        self.progress.inc(1);
        self.progress.set_message(format!(
            "converged {}, not converged {}",
            st.converged, st.failed
        ));
    }
}
