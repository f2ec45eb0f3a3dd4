//! The `post-opt` command line: wires problem files, the simulator and reports.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use post_opt::{Problem, RunOptions, Simulator, report};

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
    },
    /// List the state variables (keys with units) usable for steering, tables, events and constraints.
    Variables,
}

/// Exit codes: 0 ok, 2 bad input, 3 simulation failed, 4 run ended early (impact, time limit).
fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate { file, csv, json } => simulate(&file, csv.as_deref(), json),
        Command::Variables => {
            let mut out = String::new();
            for v in post_opt::sim::vars::Var::ALL {
                let usable = match v.level() {
                    post_opt::sim::vars::Level::State => "steering, tables, events",
                    post_opt::sim::vars::Level::Attitude => "tables, events",
                    post_opt::sim::vars::Level::Force => "events",
                };
                out += &format!("{:<34} {:<26} {}\n", v.key(), usable, v.description());
            }
            emit(&out);
            ExitCode::SUCCESS
        }
    }
}

fn simulate(file: &std::path::Path, csv: Option<&std::path::Path>, json: bool) -> ExitCode {
    let problem = match Problem::from_path(file) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    let source = problem.source.clone();
    let sim = Simulator::new(problem);
    let run = match sim.run(RunOptions {
        record: csv.is_some(),
    }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("simulation failed: {e:#}");
            return ExitCode::from(3);
        }
    };
    if let Some(path) = csv {
        let written = std::fs::File::create(path)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                report::write_csv(&run, std::io::BufWriter::new(f)).map_err(|e| e.to_string())
            });
        if let Err(e) = written {
            eprintln!("error: {}: {e}", path.display());
            return ExitCode::from(2);
        }
    }
    if json {
        emit(&format!("{:#}\n", report::run_json(&source, &run)));
    } else {
        emit(&report::summary(&run));
    }
    if run.status == post_opt::RunStatus::Completed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(4)
    }
}

/// Writes to stdout; a closed pipe (`| head`) is not an error worth a panic.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}
