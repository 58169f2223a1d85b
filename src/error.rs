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
    #[error("{}: {}{}", cut(file), if key.is_empty() { String::new() } else { format!("key `{}`: ", cut(key)) }, cut(reason))]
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
    #[error("{}", cut(.0))]
    Infeasible(String),
    /// Writing an output failed. Exit 1.
    #[error("{}: {}", cut(path), cut(reason))]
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

/// Longest part of a message shown whole, bytes: a file name, key, reason or message beyond it
/// (e.g. a 5 MB string value echoed back) is cut in the middle ([`cut`]).
pub const MESSAGE_PART_MAX: usize = 1000;

/// `text => text` if at most [`MESSAGE_PART_MAX`] bytes, else its first 600 and last 300 bytes
/// (on character boundaries) around "… [N bytes cut] …".
pub fn cut(text: &str) -> std::borrow::Cow<'_, str> {
    if text.len() <= MESSAGE_PART_MAX {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut a = 600;
    while !text.is_char_boundary(a) {
        a -= 1;
    }
    let mut b = text.len() - 300;
    while !text.is_char_boundary(b) {
        b += 1;
    }
    std::borrow::Cow::Owned(format!(
        "{}… [{} bytes cut] …{}",
        &text[..a],
        b - a,
        &text[b..]
    ))
}

/// Result with [`enum@Error`].
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_parts_are_cut_in_the_middle() {
        let long = format!("start{}é{}end", "y".repeat(5_000_000), "z".repeat(10));
        let e = Error::config(long.clone(), "name", long.clone());
        let m = e.to_string();
        assert!(m.len() < 2 * MESSAGE_PART_MAX + 100, "{}", m.len());
        assert!(
            m.starts_with("start") && m.ends_with("zzzzzzzzzzend"),
            "{m:.80}"
        );
        assert!(m.contains("bytes cut]"));
        assert!(Error::Infeasible(long).to_string().len() <= MESSAGE_PART_MAX + 50);
        // Short messages are untouched.
        assert_eq!(
            Error::config("f.toml", "a.b", "bad").to_string(),
            "f.toml: key `a.b`: bad"
        );
    }
}
