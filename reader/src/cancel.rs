//! Cancellation: one process-wide flag that the long loops of pumalab and
//! puma-analyze check, so that a caller can stop them cleanly.
//!
//! The library installs no signal handler. A binary does (`puma-analyze`
//! calls [`request`] from its SIGINT and SIGTERM handlers; [`request`] is
//! one atomic store, async-signal-safe); an embedding such as a Python
//! module sets the same flag from its own `KeyboardInterrupt` (its thread
//! polls `PyErr_CheckSignals` while the call runs with the GIL released),
//! so Ctrl-C stays the host's. The flag stays set until [`reset`], which
//! such a caller does before each call.
//!
//! A loop that sees the flag returns [`Cancelled`] (wrapped in its own
//! error type where it has one), distinct from bad input, and every output
//! being written is dropped on the way out: [`crate::atomic::AtomicFile`]
//! removes its temporary file when dropped, and its `commit` refuses once
//! the flag is set, so that nothing new appears under a target's name and
//! the files that were there stay as they were.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// The work was stopped by [`request`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

/// Asks every loop of the process to stop (async-signal-safe).
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether [`request`] was called since the last [`reset`].
pub fn is_requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Cancelled)` once [`request`] was called.
pub fn check() -> Result<(), Cancelled> {
    if is_requested() {
        Err(Cancelled)
    } else {
        Ok(())
    }
}

/// Clears the flag (for a caller that runs one call after another).
pub fn reset() {
    REQUESTED.store(false, Ordering::Relaxed);
}

/// The flag itself, for the functions that take a stop flag
/// ([`crate::record::record_to_path`]).
pub fn flag() -> &'static AtomicBool {
    &REQUESTED
}
