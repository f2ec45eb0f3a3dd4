//! `post-opt plot`: figures of a problem's trajectory or of a batch output.

use std::path::Path;

use post_opt::plot::Format;
use post_opt::{Problem, RunOptions, Simulator};

use super::{CliError, Exit, figures, simulate};

pub fn run(
    file: &Path,
    out: &Path,
    formats: &[Format],
    x: Option<&str>,
    y: &str,
    group: Option<&str>,
) -> Result<Exit, CliError> {
    if file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("jsonl"))
    {
        figures::batch(file, out, formats, x, y, group)?;
        return Ok(Exit::Done);
    }
    let problem = Problem::from_path(file)?;
    let run = match Simulator::new(problem).run(RunOptions { record: true }) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("simulation failed: {e:#}");
            return Ok(Exit::SimulationFailed);
        }
    };
    figures::trajectory(file, &run, out, formats)?;
    Ok(simulate::exit_of(&run))
}
