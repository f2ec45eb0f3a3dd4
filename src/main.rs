//! `post-opt`: runs the command line and maps its outcome to the exit code
//! (see the guide's table of exit codes).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(exit) => exit.into(),
        Err(e) => {
            eprintln!("error: {e:#}");
            cli::Exit::BadInput.into()
        }
    }
}
