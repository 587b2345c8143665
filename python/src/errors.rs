//! Rust errors as the exceptions of `pumalab.errors` (defined in Python,
//! where their docs are): the class from what the error is, the message
//! the CLI prints (file, offset, topic, and each cause once).

use bag_reader::ingest::IngestError;
use pyo3::prelude::*;

/// An instance of `pumalab.errors.<class>` with `msg` (or the error of
/// importing it).
pub fn exception(py: Python<'_>, class: &str, msg: String) -> PyErr {
    let made = py
        .import("pumalab.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1((msg,)));
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// `pumalab.Error`.
pub fn base(py: Python<'_>, msg: String) -> PyErr {
    exception(py, "Error", msg)
}

/// `pumalab.ArgumentError` (a `ValueError`) naming `argument`.
pub fn argument(py: Python<'_>, argument: &str, msg: impl std::fmt::Display) -> PyErr {
    exception(py, "ArgumentError", format!("{argument}: {msg}"))
}

/// The class of an error of the reader.
fn ingest_class(e: &IngestError) -> &'static str {
    match e {
        IngestError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            "LogNotFoundError"
        }
        IngestError::UnknownTopics { .. } => "TopicNotFoundError",
        IngestError::SameFile { .. }
        | IngestError::OutputExists { .. }
        | IngestError::Write { .. } => "OutputError",
        IngestError::Cancelled(_) => "Cancelled",
        _ => "LogError",
    }
}

/// The exception for `e`, with the CLI's message (each cause said once).
pub fn to_py(py: Python<'_>, e: &anyhow::Error) -> PyErr {
    let msg = pumalab::error::chain_message(e.chain());
    if puma_analyze::commands::interrupt::is_cancelled(e) {
        return exception(py, "Cancelled", msg);
    }
    for cause in e.chain() {
        if let Some(ie) = cause.downcast_ref::<IngestError>() {
            return exception(py, ingest_class(ie), msg);
        }
        // The reader wraps its input's I/O errors in IngestError: what is
        // left is writing.
        if cause.is::<bag_reader::atomic::AtomicError>() || cause.is::<std::io::Error>() {
            return exception(py, "OutputError", msg);
        }
    }
    exception(py, "AnalysisError", msg)
}
