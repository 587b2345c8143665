//! Running a call of the library from Python: on a worker thread, with the
//! GIL released, while the calling thread wakes every
//! [`POLL`] to run `PyErr_CheckSignals`. A pending `KeyboardInterrupt`
//! (Ctrl-C, in the main thread) sets the process-wide cancel flag
//! ([`bag_reader::cancel`]), waits for the worker to stop (it checks the
//! flag in its loops) and raises. No signal handler is installed: Ctrl-C
//! stays Python's.
//!
//! The flag is shared by every call of the process: it is cleared when a
//! call starts with none running and when the last running one ends, so
//! that a Ctrl-C stops every call in flight (the other threads' calls end
//! with `pumalab.Cancelled`) and none after it.

use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;
use std::time::Duration;

use pyo3::prelude::*;

use crate::errors;

/// How often a waiting call checks for signals.
pub const POLL: Duration = Duration::from_millis(20);

/// Calls running (their [`Active`] alive).
static ACTIVE: Mutex<usize> = Mutex::new(0);

/// One running call (or open iterator): see the [module docs](self).
pub struct Active(());

impl Active {
    /// Counts a call in, clearing the cancel flag if it is the only one.
    pub fn enter() -> Active {
        let mut n = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        if *n == 0 {
            bag_reader::cancel::reset();
        }
        *n += 1;
        Active(())
    }
}

impl Drop for Active {
    fn drop(&mut self) {
        let mut n = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
        *n = n.saturating_sub(1);
        if *n == 0 {
            bag_reader::cancel::reset();
        }
    }
}

/// The message of a panic's payload.
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` with the GIL released (see the [module docs](self)); its error
/// as a `pumalab.errors` exception, a panic as `pumalab.Error` (never an
/// abort of the interpreter).
pub fn released<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> anyhow::Result<T> + Send,
{
    let _active = Active::enter();
    let (tx, rx) = mpsc::sync_channel(1);
    // Sync, so that the wait can be handed to `detach`.
    let rx = Mutex::new(rx);
    let wait = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        }
    };
    std::thread::scope(|s| {
        let worker = std::thread::Builder::new()
            .name("pumalab".into())
            .spawn_scoped(s, move || {
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
                let _ = tx.send(r);
            });
        if let Err(e) = worker {
            return Err(errors::base(py, format!("starting a thread: {e}")));
        }
        loop {
            match py.detach(|| wait(Some(POLL))) {
                Ok(Ok(r)) => return r.map_err(|e| errors::to_py(py, &e)),
                Ok(Err(p)) => {
                    return Err(errors::base(
                        py,
                        format!("internal error (please report it): {}", panic_message(&*p)),
                    ))
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(errors::base(
                        py,
                        "internal error: the worker stopped".into(),
                    ))
                }
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(interrupt) = py.check_signals() {
                        bag_reader::cancel::request();
                        let _ = py.detach(|| wait(None));
                        return Err(interrupt);
                    }
                }
            }
        }
    })
}

/// Waits for the next item of `rx`, the GIL released, checking for signals
/// every [`POLL`]: `Ok(None)` when the sender hung up; a pending
/// `KeyboardInterrupt` sets the cancel flag and is raised.
pub fn recv<T: Send>(py: Python<'_>, rx: &Mutex<mpsc::Receiver<T>>) -> PyResult<Option<T>> {
    loop {
        let wait = || {
            rx.lock()
                .unwrap_or_else(|e| e.into_inner())
                .recv_timeout(POLL)
        };
        match py.detach(wait) {
            Ok(v) => return Ok(Some(v)),
            Err(RecvTimeoutError::Disconnected) => return Ok(None),
            Err(RecvTimeoutError::Timeout) => {
                if let Err(interrupt) = py.check_signals() {
                    bag_reader::cancel::request();
                    return Err(interrupt);
                }
            }
        }
    }
}
