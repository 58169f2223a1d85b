//! Errors and exit codes (docs/interface.md): 2 bad command line (clap), 3 invalid input file,
//! 4 infeasible request (unreachable pose, singular configuration, friction jamming).

use thiserror::Error;

/// Exit code for an invalid input file.
pub const EXIT_INPUT: i32 = 3;
/// Exit code for an infeasible request.
pub const EXIT_INFEASIBLE: i32 = 4;
/// Exit code for other failures (I/O while writing outputs).
pub const EXIT_OTHER: i32 = 1;

/// Every error the library reports.
#[derive(Debug, Error)]
pub enum Error {
    /// An input file is invalid: names the file, the key and the reason. Exit 3.
    #[error("{file}: {}{reason}", if key.is_empty() { String::new() } else { format!("key `{key}`: ") })]
    Config {
        /// The file (or `preset NAME`).
        file: String,
        /// The dotted key path, e.g. `geometry.zero_lengths[1]`; empty for the whole file.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// The request cannot be met: unreachable pose, singular configuration, jamming. Exit 4.
    /// The message names the time, leg or joint and the measure.
    #[error("{0}")]
    Infeasible(String),
    /// Writing an output failed. Exit 1.
    #[error("{path}: {reason}")]
    Output {
        /// The file or directory.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

impl Error {
    /// The process exit code for this error (docs/interface.md).
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config { .. } => EXIT_INPUT,
            Error::Infeasible(_) => EXIT_INFEASIBLE,
            Error::Output { .. } => EXIT_OTHER,
        }
    }

    /// Shorthand for a config error.
    pub fn config(
        file: impl Into<String>,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Config {
            file: file.into(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for an output error.
    pub fn output(path: impl std::fmt::Display, reason: impl std::fmt::Display) -> Self {
        Error::Output {
            path: path.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Result with [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;
