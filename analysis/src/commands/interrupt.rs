//! What a command stopped by SIGINT or SIGTERM says it did not write: the
//! one line `puma-analyze` prints before it exits 130 or 143. The handlers
//! are the binary's (`main.rs`); the library only sees
//! [`pumalab::cancel`], which its loops check (every message read, every
//! record recovered, every run recorded or rendered). A cancelled command
//! removes its temporary files and commits nothing more
//! ([`pumalab::atomic`]), so the files that were there stay as they were.

use crate::cli::Command;

/// Whether `err` is (or was caused by) a cancellation.
pub fn is_cancelled(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.is::<pumalab::cancel::Cancelled>()
            || c.downcast_ref::<crate::ingest::IngestError>()
                .is_some_and(crate::ingest::IngestError::is_cancelled)
    })
}

/// The line for `command` stopped by the signal `signal` (`SIGINT`), or
/// finished when the signal came (`finished`).
pub fn stopped_line(command: &Command, signal: &str, finished: bool) -> String {
    if finished {
        return format!(
            "puma-analyze: {signal} came as the command finished: its output is complete"
        );
    }
    let d = |p: &std::path::Path| p.display().to_string();
    let what = match command {
        Command::Convert(a) => Some(d(&a.output)),
        Command::Recover(a) => Some(d(&a.output)),
        Command::Export(a) => Some(format!("the tables of {} in {}", d(&a.path), d(&a.output))),
        Command::Figures(a) => Some(format!("the figures in {}", d(&a.output))),
        Command::Report(a) => Some(format!("the report in {}", d(&a.output))),
        Command::Sweep(a) => a
            .output
            .as_deref()
            .map(|o| format!("the sweep in {}", d(o))),
        Command::Analyze(a) => a.table.as_deref().map(d),
        Command::Compare(a) => a
            .output
            .as_deref()
            .map(|o| format!("the figures in {}", d(o))),
        Command::Info(_) | Command::Cat(_) => None,
    };
    match what {
        Some(w) => format!(
            "puma-analyze: stopped by {signal}: {w} not written (no temporary file left; files there before are as they were)"
        ),
        None => format!("puma-analyze: stopped by {signal}: the output is incomplete"),
    }
}
