//! What a command stopped by SIGINT or SIGTERM says it did not write: the
//! one line `puma-analyze` prints before it exits 130 or 143. The handlers
//! are the binary's (`main.rs`); the library only sees
//! [`pumalab::cancel`], which its loops check (every message read, every
//! record recovered, every run recorded or rendered). A cancelled command
//! removes its temporary files and commits nothing more
//! ([`pumalab::atomic`]), so the files that were there stay as they were.

/// Whether `err` is (or was caused by) a cancellation.
pub fn is_cancelled(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.is::<pumalab::cancel::Cancelled>()
            || c.downcast_ref::<crate::ingest::IngestError>()
                .is_some_and(crate::ingest::IngestError::is_cancelled)
    })
}

/// The line for a command stopped by the signal `signal` (`SIGINT`), or
/// finished when the signal came (`finished`); `unwritten` names what the
/// command was writing (`crate::cli::Command::output`), `None` for a command
/// that prints to stdout or writes nothing.
pub fn stopped_line(unwritten: Option<String>, signal: &str, finished: bool) -> String {
    if finished {
        return format!(
            "puma-analyze: {signal} came as the command finished: its output is complete"
        );
    }
    match unwritten {
        Some(w) => format!(
            "puma-analyze: stopped by {signal}: {w} not written (no temporary file left; files there before are as they were)"
        ),
        None => format!("puma-analyze: stopped by {signal}: the output is incomplete"),
    }
}
