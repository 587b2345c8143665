//! The library's error type: every message names the file, key, joint or
//! point that is wrong, and by how much where that applies.

use std::path::PathBuf;

/// Errors of the pumalab library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written. (The OS error is part of the
    /// message and deliberately not a `source`, so `{:#}` prints it once.)
    #[error("{}: {error}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// A TOML file (model or scenario) does not parse or has wrong keys.
    #[error("{file}: {message}")]
    Parse {
        /// The file (or built-in name).
        file: String,
        /// The parser's message, which names the key and line.
        message: String,
    },
    /// A value in a model or scenario file is out of its allowed range.
    #[error("{file}: `{key}`: {message}")]
    Invalid {
        /// The file (or built-in name).
        file: String,
        /// The dotted key of the offending value.
        key: String,
        /// What is wrong with it.
        message: String,
    },
    /// An operational-space target is out of reach of the arm.
    #[error("{0}")]
    Unreachable(String),
    /// Anything that is not a finite number where one is needed.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A failure writing a recording.
    #[error("{0}")]
    Record(String),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Invalid`] for `key` of `file`.
    pub fn invalid(
        file: impl Into<String>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            file: file.into(),
            key: key.into(),
            message: message.into(),
        }
    }
}
