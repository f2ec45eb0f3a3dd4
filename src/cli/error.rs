//! The command line's error: bad input of any kind, keeping its source.

use post_opt::InputError;
use post_opt::plot::PlotError;

/// Why a command could not run (it exits with [`super::exit::Exit::BadInput`]).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A problem file, cases file or batch output that cannot be used.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A file that cannot be written or read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        #[source]
        source: std::io::Error,
    },
    /// A figure that cannot be made.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Arguments that do not go together.
    #[error("{0}")]
    Usage(String),
}

impl CliError {
    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
        move |source| CliError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}
