//! One bounded batch pipeline: a worker thread and the calling thread
//! joined by a channel of at most `in_flight` batches going one way and the
//! spent batches coming back the other way to be refilled, so memory stays
//! at a few batches whatever the input's size.
//!
//! Owns: the two ends ([`Filler`], which sends full batches and takes spent
//! ones back, and [`Batches`], which receives them and hands them back),
//! and [`Stage`], which runs one end on a thread of its own ([`Stage::spawn`],
//! or [`Stage::scoped`] for work that borrows) and keeps the other for the
//! caller. The worker is the producer (MCAP read-ahead, the sqlite3 query,
//! the decoding loop of `analyze`) or the consumer (one per table writer of
//! `export`).
//!
//! The guarantees, tested below:
//! - **Bounded**: at most `in_flight` batches wait in the channel; a
//!   producer that takes its next batch from [`Filler::fresh`] after
//!   sending the last one, with a consumer that gives each batch back
//!   before taking the next, never has more than `in_flight + 2` batches
//!   alive (one filling, `in_flight` waiting, one being read).
//! - **Ordered**: batches arrive in the order they were sent.
//! - **Clean shutdown**: when either side stops (returns, errs, or is
//!   dropped), the other side's next [`Filler::send`] fails with
//!   [`Stopped`] or its [`Batches::next`] returns `None`; dropping a
//!   [`Stage`] hangs up the caller's end and joins the worker, so no thread
//!   is left running.
//! - **Cancel respected**: [`Batches::next`] waiting for a batch that does
//!   not come returns [`Cancelled`] once [`crate::cancel`] is requested; a
//!   batch already waiting is still handed out (no cost on the hot path).
//! - **Panics are errors**: a worker that panics hangs up its end (the
//!   caller's side ends as above), and [`Stage::finish`] returns
//!   [`WorkerPanicked`] with the panic's message instead of unwinding.
//!
//! Does not own: what a batch holds, when it is full, what an error inside
//! the work means (that travels in the batches or in the worker's output).

use std::io;
use std::ops::Deref;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender, SyncSender};
use std::thread::{JoinHandle, Scope, ScopedJoinHandle};
use std::time::Duration;

use crate::cancel::Cancelled;

/// Batches on their way at once, where a stage has no reason for more:
/// the producer works one batch ahead while the next waits.
pub const IN_FLIGHT: usize = 2;

/// How often a consumer waiting for a batch looks at the cancel flag.
const CANCEL_POLL: Duration = Duration::from_millis(50);

/// The receiving side has gone: stop producing.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, thiserror::Error)]
#[error("the other end of the pipeline has stopped")]
pub struct Stopped;

/// The worker thread of a [`Stage`] panicked.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the {thread} thread stopped on an internal error: {message}")]
pub struct WorkerPanicked {
    /// The thread's name.
    pub thread: String,
    /// The panic's message, when it had one.
    pub message: String,
}

/// The producing end: sends full batches of type `T` and takes back spent
/// ones of type `R` (the same type unless the batch's reusable part is
/// only a piece of it).
pub struct Filler<T, R = T> {
    tx: SyncSender<T>,
    spent: Receiver<R>,
}

/// The consuming end: receives the batches in order and hands spent ones
/// back.
pub struct Batches<T, R = T> {
    rx: Receiver<T>,
    back: Sender<R>,
}

/// The two ends of a pipeline with at most `in_flight` (at least 1)
/// batches waiting.
pub fn bounded<T, R>(in_flight: usize) -> (Filler<T, R>, Batches<T, R>) {
    let (tx, rx) = mpsc::sync_channel(in_flight.max(1));
    let (back, spent) = mpsc::channel();
    (Filler { tx, spent }, Batches { rx, back })
}

impl<T, R> Filler<T, R> {
    /// Sends a full batch, waiting while `in_flight` batches wait already;
    /// `Err(Stopped)` when the consuming end has gone (the batch is
    /// dropped).
    pub fn send(&self, batch: T) -> Result<(), Stopped> {
        self.tx.send(batch).map_err(|_| Stopped)
    }

    /// A spent batch handed back, if one is waiting (never blocks).
    pub fn spent(&self) -> Option<R> {
        self.spent.try_recv().ok()
    }
}

impl<T, R: Default> Filler<T, R> {
    /// A batch to fill: a spent one if one came back, else a new one.
    /// (Spent batches come back as the consumer left them: clear them on
    /// one side.)
    pub fn fresh(&self) -> R {
        self.spent().unwrap_or_default()
    }
}

impl<T, R> Batches<T, R> {
    /// The next batch, `Ok(None)` once the producing end has gone and every
    /// batch it sent was taken. Waiting, it returns `Err(Cancelled)` once
    /// [`crate::cancel`] is requested.
    pub fn next(&self) -> Result<Option<T>, Cancelled> {
        loop {
            match self.rx.recv_timeout(CANCEL_POLL) {
                Ok(batch) => return Ok(Some(batch)),
                Err(RecvTimeoutError::Disconnected) => return Ok(None),
                Err(RecvTimeoutError::Timeout) => crate::cancel::check()?,
            }
        }
    }

    /// Hands a spent batch back to be refilled (dropped if the producer
    /// has gone).
    pub fn give_back(&self, spent: R) {
        let _ = self.back.send(spent);
    }
}

enum Handle<'scope, O> {
    Owned(JoinHandle<O>),
    Scoped(ScopedJoinHandle<'scope, O>),
}

/// A worker thread running one end of a pipeline (its output `O`), and
/// the other end `E` for the caller (reached through `Deref`).
///
/// Dropping it hangs up the caller's end and joins the worker.
pub struct Stage<'scope, E, O> {
    end: Option<E>,
    worker: Option<Handle<'scope, O>>,
    name: String,
}

impl<E, O: Send + 'static> Stage<'static, E, O> {
    /// Starts `run` on a thread named `name`. `run` holds one end of a
    /// [`bounded`] pair (a [`Filler`] for a producing worker, [`Batches`]
    /// for a consuming one), and the caller the other one, `end`. The
    /// thread is joined when the stage is finished or dropped.
    pub fn spawn(name: &str, end: E, run: impl FnOnce() -> O + Send + 'static) -> io::Result<Self> {
        let handle = std::thread::Builder::new().name(name.into()).spawn(run)?;
        Ok(Stage::new(end, Handle::Owned(handle), name))
    }
}

impl<'scope, E, O: Send + 'scope> Stage<'scope, E, O> {
    /// [`Stage::spawn`] in `scope`, so that `run` may borrow.
    pub fn scoped<'env>(
        scope: &'scope Scope<'scope, 'env>,
        name: &str,
        end: E,
        run: impl FnOnce() -> O + Send + 'scope,
    ) -> io::Result<Self> {
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn_scoped(scope, run)?;
        Ok(Stage::new(end, Handle::Scoped(handle), name))
    }
}

impl<'scope, E, O> Stage<'scope, E, O> {
    fn new(end: E, worker: Handle<'scope, O>, name: &str) -> Self {
        Stage {
            end: Some(end),
            worker: Some(worker),
            name: name.to_owned(),
        }
    }

    /// Hangs up the caller's end (a producing worker's next send fails, a
    /// consuming worker sees the end of its batches), waits for the worker
    /// and returns its output, or [`WorkerPanicked`].
    pub fn finish(mut self) -> Result<O, WorkerPanicked> {
        self.end = None;
        let joined = match self.worker.take() {
            Some(Handle::Owned(h)) => h.join(),
            Some(Handle::Scoped(h)) => h.join(),
            None => unreachable!("a stage is finished once"),
        };
        joined.map_err(|payload| WorkerPanicked {
            thread: std::mem::take(&mut self.name),
            message: panic_message(payload.as_ref()),
        })
    }
}

impl<E, O> Stage<'_, E, O> {
    /// [`Stage::finish`] for several stages, hanging up on all of them
    /// before joining the first, so that their workers end side by side;
    /// the outputs in the stages' order.
    pub fn finish_all(stages: Vec<Self>) -> Vec<Result<O, WorkerPanicked>> {
        let mut stages = stages;
        for s in &mut stages {
            s.end = None;
        }
        stages.into_iter().map(Stage::finish).collect()
    }
}

impl<E, O> Deref for Stage<'_, E, O> {
    type Target = E;

    fn deref(&self) -> &E {
        match &self.end {
            Some(end) => end,
            None => unreachable!("the end is only taken by finish and drop"),
        }
    }
}

impl<E, O> Drop for Stage<'_, E, O> {
    fn drop(&mut self) {
        self.end = None;
        match self.worker.take() {
            Some(Handle::Owned(h)) => drop(h.join()),
            Some(Handle::Scoped(h)) => drop(h.join()),
            None => {}
        }
    }
}

/// The text of a panic's payload (`panic!` with a message gives a `&str`
/// or a `String`).
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_owned()
    }
}

#[cfg(test)]
mod tests;
