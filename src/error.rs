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
    /// The writer of a recording failed with an OS error; [`Error::Io`]
    /// once the file is known.
    #[error("writing the recording: {0}")]
    Write(std::io::Error),
    /// An atomic output (the recording's temporary file, its rename).
    #[error(transparent)]
    Output(#[from] crate::atomic::AtomicError),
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

/// An error and its causes as one line, `error: cause: cause`, leaving out a
/// cause whose text is already said (wrappers that print their source), so
/// that an OS error ("No space left on device (os error 28)") is said once.
/// Pass `anyhow::Error::chain()` or a `source()` walk.
pub fn chain_message<'a>(
    chain: impl IntoIterator<Item = &'a (dyn std::error::Error + 'static)>,
) -> String {
    let mut out = String::new();
    for cause in chain {
        let text = cause.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_message_says_each_cause_once() {
        let os = std::io::Error::from_raw_os_error(28);
        let e = anyhow::Error::new(std::io::Error::new(os.kind(), os.to_string()))
            .context(format!("writing out.csv: {os}"))
            .context("export");
        assert_eq!(
            chain_message(e.chain()),
            "export: writing out.csv: No space left on device (os error 28)"
        );
    }
}
