//! The `post-opt` command line: wires problem files, the simulator, the
//! optimizers and the reports. Exit codes: 0 done, 2 bad input, 3 simulation
//! failed, 4 the run ended early (impact, time limit), 5 not converged.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use post_opt::batch::{self, Batch, BatchOptions, Cases, Shard};
use post_opt::nlp::SimNlp;
use post_opt::optim::{self, Method, Nlp, Settings};
use post_opt::plot::{self, Format};
use post_opt::problem::build::parse_toml;
use post_opt::problem::file::ProblemFile;
use post_opt::state::{Level, Var};
use post_opt::{InputError, Problem, RunOptions, RunStatus, Simulator, report};
use serde_json::{Value, json};

#[derive(Parser)]
#[command(
    name = "post-opt",
    version,
    about = "Trajectory simulation and optimization in the spirit of NASA's POST"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Figure options shared by the commands that can plot.
#[derive(clap::Args, Clone, Debug)]
struct PlotArgs {
    /// Also draw figures into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Figure formats, comma-separated (svg, png).
    #[arg(long, default_value = "svg,png", value_parser = parse_formats, value_name = "svg,png")]
    plot_format: Formats,
}

/// Parsed `--plot-format` / `--format`.
#[derive(Clone, Debug)]
struct Formats(Vec<Format>);

fn parse_formats(s: &str) -> Result<Formats, String> {
    s.split(',')
        .map(|f| {
            Format::parse(f.trim())
                .ok_or_else(|| format!("unknown figure format '{f}' (svg or png)"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Formats)
}

#[derive(Subcommand)]
enum Command {
    /// Fly a problem file (TOML, or the earlier rewrite's JSON) and report each phase.
    Simulate {
        /// Problem file.
        file: PathBuf,
        /// Write the trajectory (every step, every state variable) as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Print the result as JSON instead of a table.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Optimize (or target) a problem as its [optimize] section says.
    Solve {
        file: PathBuf,
        /// Override the method of the file.
        #[arg(long, value_parser = parse_method)]
        method: Option<Method>,
        /// Print the result as JSON (iteration lines go to stderr).
        #[arg(long)]
        json: bool,
        /// Write the problem file with the optimized values put in.
        #[arg(long)]
        write_solved: Option<PathBuf>,
        /// Write the optimal trajectory as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Figures of the optimal trajectory and a convergence figure.
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Solve with several methods and compare them side by side.
    Compare {
        file: PathBuf,
        /// Comma-separated methods.
        #[arg(long, default_value = "sqp,pgm")]
        methods: String,
        /// A convergence figure with one curve per method.
        #[command(flatten)]
        plot: PlotArgs,
    },
    /// Black-box server for outside optimizers: JSON lines {"x": [...]} on stdin,
    /// one answer line {"ok", "f", "c"} each on stdout.
    Eval {
        file: PathBuf,
        /// Print the variables, objective and constraints as JSON and exit.
        #[arg(long)]
        describe: bool,
    },
    /// Solve many cases of one problem in parallel: each case overrides some
    /// problem paths (a CSV table and/or --sweep grids); results as JSON lines.
    Batch {
        /// Problem file (TOML with an [optimize] section).
        file: PathBuf,
        /// CSV of cases: a header of problem paths, one row of numbers per case.
        #[arg(long)]
        cases: Option<PathBuf>,
        /// PATH=START:STOP:COUNT (repeatable; several make a grid, first outermost).
        #[arg(long = "sweep", value_name = "PATH=START:STOP:COUNT")]
        sweeps: Vec<String>,
        /// Override the method of the file.
        #[arg(long, value_parser = parse_method)]
        method: Option<Method>,
        /// Threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// JSON-lines output, one line per case (default: stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write the results as a CSV table at the end.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Keep the cases already in --out and solve only the missing ones.
        #[arg(long)]
        resume: bool,
        /// Start each case from the solution of its nearest earlier case.
        #[arg(long)]
        warm_start: bool,
        /// Solve only slice K of N (case i belongs to slice i mod N + 1).
        #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
        shard: Option<Shard>,
        /// No progress bar and no summary.
        #[arg(long)]
        quiet: bool,
        /// A figure of one output against an input (needs --out).
        #[command(flatten)]
        plot: PlotArgs,
        /// Horizontal axis of the figure (default: the first input).
        #[arg(long, value_name = "KEY")]
        plot_x: Option<String>,
        /// Vertical axis of the figure.
        #[arg(long, value_name = "KEY", default_value = "objective")]
        plot_y: String,
        /// One curve per value of this input (default: the other input of two).
        #[arg(long, value_name = "KEY")]
        plot_group: Option<String>,
    },
    /// Join the JSON-lines outputs of batch shards into one file ordered by case.
    Merge {
        /// Shard outputs.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        #[arg(long)]
        out: PathBuf,
        /// Also write the merged results as a CSV table.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Draw figures: of a problem file's trajectory (simulated), or of a
    /// batch output (JSON lines) against its inputs.
    Plot {
        /// Problem file (TOML or JSON) or batch output (.jsonl).
        file: PathBuf,
        /// Directory for the figures.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Figure formats, comma-separated (svg, png).
        #[arg(long, default_value = "svg,png", value_parser = parse_formats, value_name = "svg,png")]
        format: Formats,
        /// Batch figure: horizontal axis (default: the first input).
        #[arg(long, value_name = "KEY")]
        x: Option<String>,
        /// Batch figure: vertical axis.
        #[arg(long, value_name = "KEY", default_value = "objective")]
        y: String,
        /// Batch figure: one curve per value of this input.
        #[arg(long, value_name = "KEY")]
        group: Option<String>,
    },
    /// List the state variables (keys with units) usable for steering, tables, events and constraints.
    Variables,
}

fn parse_method(s: &str) -> Result<Method, String> {
    match s {
        "sqp" => Ok(Method::Sqp),
        "pgm" => Ok(Method::Pgm),
        other => Err(format!("unknown method '{other}' (sqp or pgm)")),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate {
            file,
            csv,
            json,
            plot,
        } => simulate(&file, csv.as_deref(), json, &plot),
        Command::Solve {
            file,
            method,
            json,
            write_solved,
            csv,
            plot,
        } => solve(
            &file,
            method,
            json,
            write_solved.as_deref(),
            csv.as_deref(),
            &plot,
        ),
        Command::Compare {
            file,
            methods,
            plot,
        } => compare(&file, &methods, &plot),
        Command::Eval { file, describe } => eval_server(&file, describe),
        Command::Batch {
            file,
            cases,
            sweeps,
            method,
            jobs,
            out,
            csv,
            resume,
            warm_start,
            shard,
            quiet,
            plot,
            plot_x,
            plot_y,
            plot_group,
        } => batch(
            &file,
            cases.as_deref(),
            &sweeps,
            method,
            warm_start,
            BatchPlot {
                args: plot,
                x: plot_x,
                y: plot_y,
                group: plot_group,
            },
            BatchOptions {
                jobs,
                shard,
                resume,
                out,
                csv,
                progress: !quiet,
            },
        ),
        Command::Merge { inputs, out, csv } => merge(&inputs, &out, csv.as_deref()),
        Command::Plot {
            file,
            out,
            format,
            x,
            y,
            group,
        } => plot(&file, &out, &format.0, x.as_deref(), &y, group.as_deref()),
        Command::Variables => {
            let mut out = format!(
                "{:<34} {:<7} {:<26} {}\n",
                "key", "unit", "usable in", "meaning"
            );
            out += "(every variable can also be an objective, a constraint, a CSV column and a batch key)\n";
            for v in Var::ALL {
                let usable = match v.level() {
                    Level::State => "steering, tables, events",
                    Level::Attitude => "tables, events",
                    Level::Force => "events",
                };
                out += &format!(
                    "{:<34} {:<7} {:<26} {}\n",
                    v.key(),
                    v.unit(),
                    usable,
                    v.description()
                );
            }
            emit(&out);
            Ok(ExitCode::SUCCESS)
        }
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        ExitCode::from(2)
    })
}

/// Writes to stdout; a closed pipe (`| head`) is not an error worth a panic.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

fn write_csv(path: &Path, run: &post_opt::Run) -> Result<(), InputError> {
    std::fs::File::create(path)
        .map_err(|e| e.to_string())
        .and_then(|f| report::write_csv(run, std::io::BufWriter::new(f)).map_err(|e| e.to_string()))
        .map_err(|message| InputError::Io {
            path: path.display().to_string(),
            message,
        })
}

fn simulate(
    file: &Path,
    csv: Option<&Path>,
    json: bool,
    plot: &PlotArgs,
) -> Result<ExitCode, InputError> {
    let problem = Problem::from_path(file)?;
    let source = problem.source.clone();
    let run = match Simulator::new(problem).run(RunOptions {
        record: csv.is_some() || plot.plot.is_some(),
    }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("simulation failed: {e:#}");
            return Ok(ExitCode::from(3));
        }
    };
    if let Some(path) = csv {
        write_csv(path, &run)?;
    }
    if let Some(dir) = &plot.plot {
        plot_trajectory(file, &run, dir, &plot.plot_format.0)?;
    }
    if json {
        emit(&format!("{:#}\n", report::run_json(&source, &run)));
    } else {
        emit(&report::summary(&run));
    }
    Ok(if run.status == RunStatus::Completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(4)
    })
}

/// Reads a TOML problem with an [optimize] section.
fn load_nlp(file: &Path) -> Result<SimNlp, InputError> {
    let (name, text, pf) = read_toml_problem(file)?;
    SimNlp::new(&name, &text, &pf)
}

/// Reads and parses a TOML problem file: (name, text, file struct).
fn read_toml_problem(file: &Path) -> Result<(String, String, ProblemFile), InputError> {
    let name = file.display().to_string();
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    {
        return Err(InputError::Missing {
            path: name,
            message: "optimization needs a TOML problem file with an [optimize] section (the JSON format has none)".into(),
        });
    }
    let text = std::fs::read_to_string(file).map_err(|e| InputError::Io {
        path: name.clone(),
        message: e.to_string(),
    })?;
    let (_, pf) = parse_toml(&name, &text)?;
    Ok((name, text, pf))
}

fn solve(
    file: &Path,
    method: Option<Method>,
    json: bool,
    write_solved: Option<&Path>,
    csv: Option<&Path>,
    plot: &PlotArgs,
) -> Result<ExitCode, InputError> {
    let nlp = load_nlp(file)?;
    let mut settings: Settings = nlp.settings.clone();
    if let Some(m) = method {
        settings.method = m;
    }
    let print = |line: String| {
        if json {
            eprintln!("{line}")
        } else {
            emit(&format!("{line}\n"))
        }
    };
    print(format!("method: {}", settings.method.name()));
    print(report::optim::iteration_header());
    let start = Instant::now();
    let mut history = vec![];
    let sol = optim::solve(&nlp, &settings, &mut |it| {
        history.push(it.clone());
        print(report::optim::iteration_line(it))
    });
    let wall = start.elapsed().as_secs_f64();
    let run = nlp
        .run_at(&sol.x, csv.is_some() || plot.plot.is_some())
        .ok();
    if let (Some(path), Some(run)) = (csv, &run) {
        write_csv(path, run)?;
    }
    if let Some(dir) = &plot.plot {
        if let Some(run) = &run {
            plot_trajectory(file, run, dir, &plot.plot_format.0)?;
        }
        plot_convergence(
            file,
            &nlp,
            &[(settings.method.name().to_string(), history)],
            dir,
            &plot.plot_format.0,
        )?;
    }
    if let Some(path) = write_solved {
        let text = toml::to_string_pretty(&nlp.file_at(&sol.x)).map_err(|e| InputError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let header = format!(
            "# Written by post-opt solve from {} ({}).\n",
            file.display(),
            sol.status.name()
        );
        std::fs::write(path, header + &text).map_err(|e| InputError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
    }
    if json {
        emit(&format!(
            "{:#}\n",
            report::optim::result_json(&nlp, &sol, run.as_ref(), wall)
        ));
    } else {
        emit(&format!(
            "\n{}",
            report::optim::result_table(&nlp, &sol, run.as_ref())
        ));
        emit(&format!("wall time: {wall:.3} s\n"));
    }
    Ok(if sol.status == optim::Status::Converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(5)
    })
}

fn compare(file: &Path, methods: &str, plot: &PlotArgs) -> Result<ExitCode, InputError> {
    let nlp = load_nlp(file)?;
    let methods: Vec<Method> = methods
        .split(',')
        .map(|m| parse_method(m.trim()))
        .collect::<Result<_, _>>()
        .map_err(|message| InputError::Io {
            path: "--methods".into(),
            message,
        })?;
    let mut out = format!(
        "{:<6} {:<20} {:>16} {:>12} {:>6} {:>6} {:>10}\n",
        "method", "status", "objective", "max viol", "iter", "sims", "wall [s]"
    );
    let mut all = true;
    let mut histories = vec![];
    for m in methods {
        let mut settings = nlp.settings.clone();
        settings.method = m;
        let start = Instant::now();
        let mut history = vec![];
        let sol = optim::solve(&nlp, &settings, &mut |it| history.push(it.clone()));
        let wall = start.elapsed().as_secs_f64();
        histories.push((m.name().to_string(), history));
        all &= sol.status == optim::Status::Converged;
        out += &format!(
            "{:<6} {:<20} {:>16.6} {:>12.4e} {:>6} {:>6} {:>10.3}\n",
            m.name(),
            sol.status.name(),
            sol.objective,
            sol.max_violation,
            sol.iterations,
            sol.evaluations,
            wall
        );
    }
    emit(&out);
    if let Some(dir) = &plot.plot {
        plot_convergence(file, &nlp, &histories, dir, &plot.plot_format.0)?;
    }
    Ok(if all {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(5)
    })
}

/// Figure options of `batch`.
struct BatchPlot {
    args: PlotArgs,
    x: Option<String>,
    y: String,
    group: Option<String>,
}

#[allow(clippy::too_many_arguments)]
fn batch(
    file: &Path,
    cases: Option<&Path>,
    sweeps: &[String],
    method: Option<Method>,
    warm_start: bool,
    fig: BatchPlot,
    opts: BatchOptions,
) -> Result<ExitCode, InputError> {
    let usage = |message: &str| InputError::Missing {
        path: file.display().to_string(),
        message: message.to_string(),
    };
    if opts.jobs == Some(0) {
        return Err(usage("--jobs must be at least 1"));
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
    let (name, text, pf) = read_toml_problem(file)?;
    let batch = Batch::new(&name, &text, &pf, table, method, warm_start)?;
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
        plot_batch(
            out,
            dir,
            &fig.args.plot_format.0,
            fig.x.as_deref(),
            &fig.y,
            fig.group.as_deref(),
        )?;
    }
    Ok(if s.converged == s.cases {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(5)
    })
}

fn plot_error(e: plot::PlotError) -> InputError {
    InputError::Io {
        path: "plot".into(),
        message: e.to_string(),
    }
}

/// Names the written figures on stderr.
fn wrote(paths: &[PathBuf]) {
    for p in paths {
        eprintln!("wrote {}", p.display());
    }
}

fn stem(file: &Path) -> String {
    file.file_stem().map_or_else(
        || file.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

fn plot_trajectory(
    file: &Path,
    run: &post_opt::Run,
    dir: &Path,
    formats: &[Format],
) -> Result<(), InputError> {
    let figs = plot::trajectory_figures(run, &stem(file)).map_err(plot_error)?;
    wrote(&plot::write_all(&figs, dir, formats).map_err(plot_error)?);
    Ok(())
}

fn plot_convergence(
    file: &Path,
    nlp: &SimNlp,
    histories: &[(String, Vec<optim::Iteration>)],
    dir: &Path,
    formats: &[Format],
) -> Result<(), InputError> {
    let objective = nlp
        .objective()
        .map(|o| format!("{} {}", if o.maximize { "max" } else { "min" }, o.name));
    let fig = plot::convergence_figure(
        &format!("{}: convergence", stem(file)),
        objective.as_deref(),
        histories,
    )
    .map_err(plot_error)?;
    wrote(&plot::write_all(&[("convergence".into(), fig)], dir, formats).map_err(plot_error)?);
    Ok(())
}

fn plot_batch(
    lines_file: &Path,
    dir: &Path,
    formats: &[Format],
    x: Option<&str>,
    y: &str,
    group: Option<&str>,
) -> Result<(), InputError> {
    let (lines, _) = batch::read_lines(lines_file)?;
    let fig = plot::batch_figure(&stem(lines_file), &lines, x, y, group).map_err(plot_error)?;
    let name = format!("batch_{}", y.replace(['.', '/', ' '], "_"));
    wrote(&plot::write_all(&[(name, fig)], dir, formats).map_err(plot_error)?);
    Ok(())
}

fn plot(
    file: &Path,
    out: &Path,
    formats: &[Format],
    x: Option<&str>,
    y: &str,
    group: Option<&str>,
) -> Result<ExitCode, InputError> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("jsonl"))
    {
        plot_batch(file, out, formats, x, y, group)?;
        return Ok(ExitCode::SUCCESS);
    }
    let problem = Problem::from_path(file)?;
    let run = match Simulator::new(problem).run(RunOptions { record: true }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("simulation failed: {e:#}");
            return Ok(ExitCode::from(3));
        }
    };
    plot_trajectory(file, &run, out, formats)?;
    Ok(if run.status == RunStatus::Completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(4)
    })
}

fn merge(inputs: &[PathBuf], out: &Path, csv: Option<&Path>) -> Result<ExitCode, InputError> {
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
    Ok(ExitCode::SUCCESS)
}

fn num(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

fn eval_server(file: &Path, describe: bool) -> Result<ExitCode, InputError> {
    let nlp = load_nlp(file)?;
    if describe {
        let d = json!({
            "variables": nlp.variables().iter().map(|v| json!({
                "name": v.name, "initial": num(v.initial), "lower": num(v.lower), "upper": num(v.upper), "typical": num(v.typical)
            })).collect::<Vec<_>>(),
            "objective": nlp.objective().map_or(Value::Null, |o| json!({"name": o.name, "sense": if o.maximize { "maximize" } else { "minimize" }})),
            "constraints": nlp.constraints().iter().map(|c| json!({"name": c.name, "kind": c.kind.name(), "scale": num(c.scale)})).collect::<Vec<_>>(),
        });
        emit(&format!("{d}\n"));
        return Ok(ExitCode::SUCCESS);
    }
    let n = nlp.variables().len();
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        let answer = match serde_json::from_str::<Value>(&line) {
            Err(e) => json!({"ok": false, "error": format!("bad JSON: {e}")}),
            Ok(v) => match v
                .get("x")
                .and_then(Value::as_array)
                .map(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
            {
                Some(Some(x)) if x.len() == n => match nlp.eval(&x) {
                    Ok(e) => {
                        let f = match nlp.objective() {
                            Some(o) if o.maximize => num(-e.f),
                            Some(_) => num(e.f),
                            None => Value::Null,
                        };
                        json!({"ok": true, "f": f, "c": e.c.iter().map(|c| num(*c)).collect::<Vec<_>>()})
                    }
                    Err(err) => json!({"ok": false, "error": err.to_string()}),
                },
                _ => json!({"ok": false, "error": format!("expected {{\"x\": [{n} numbers]}}")}),
            },
        };
        emit(&format!("{answer}\n"));
    }
    Ok(ExitCode::SUCCESS)
}
