//! Iterators over a log that runs on a worker thread: `batches` (one
//! topic's table, batch by batch, in bounded memory) and `messages`
//! (`cat`'s lines). The worker sends into a bounded channel; `__next__`
//! waits with the GIL released ([`crate::call::recv`]). Dropping the
//! iterator hangs up on the worker, which stops at its next send.

use std::sync::mpsc::{self, Receiver};
use std::sync::Mutex;
use std::thread::JoinHandle;

use polars::prelude::DataFrame;
use pyo3::exceptions::PyStopIteration;
use pyo3::prelude::*;

use crate::call::{self, Active};
use crate::errors;
use crate::table::NativeTable;

/// What a worker ends with: whether the log was read in part, and the
/// warnings.
pub type Ending = anyhow::Result<(bool, Vec<String>)>;

/// The worker's end, shared by both iterators.
struct Worker<T> {
    rx: Option<Mutex<Receiver<T>>>,
    handle: Option<JoinHandle<Ending>>,
    /// Once ended: partial, and the warnings.
    ended: Option<(bool, Vec<String>)>,
}

impl<T: Send + 'static> Worker<T> {
    /// Starts `work`, which sends items on the channel it is given.
    fn start(
        depth: usize,
        work: impl FnOnce(mpsc::SyncSender<T>) -> Ending + Send + 'static,
    ) -> anyhow::Result<Self> {
        let (tx, rx) = mpsc::sync_channel(depth);
        let handle = std::thread::Builder::new()
            .name("pumalab-stream".into())
            .spawn(move || {
                let _active = Active::enter();
                match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(tx))) {
                    Ok(r) => r,
                    Err(p) => Err(anyhow::anyhow!(
                        "internal error (please report it): {}",
                        call::panic_message(&*p)
                    )),
                }
            })?;
        Ok(Worker {
            rx: Some(Mutex::new(rx)),
            handle: Some(handle),
            ended: None,
        })
    }

    /// The next item; `None` once the worker ended well (its error raised).
    fn next(&mut self, py: Python<'_>) -> PyResult<Option<T>> {
        if let Some(rx) = &self.rx {
            if let Some(v) = call::recv(py, rx)? {
                return Ok(Some(v));
            }
        }
        self.rx = None;
        if let Some(h) = self.handle.take() {
            let ended = py.detach(|| h.join());
            match ended {
                Ok(Ok(e)) => self.ended = Some(e),
                Ok(Err(e)) => return Err(errors::to_py(py, &e)),
                Err(p) => {
                    return Err(errors::base(
                        py,
                        format!("internal error: {}", call::panic_message(&*p)),
                    ))
                }
            }
        }
        Ok(None)
    }

    fn partial(&self) -> Option<bool> {
        self.ended.as_ref().map(|e| e.0)
    }

    fn warnings(&self) -> Vec<String> {
        self.ended.as_ref().map(|e| e.1.clone()).unwrap_or_default()
    }
}

impl<T> Drop for Worker<T> {
    fn drop(&mut self) {
        // Hang up first, so that a worker blocked on a send stops.
        self.rx = None;
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

/// What a [`Stream`] gives.
enum Items {
    /// One topic's table, batch by batch (`pumalab.batches`).
    Batches(Worker<DataFrame>),
    /// Messages as `cat`'s lines, in chunks (`pumalab.messages`).
    Lines(Worker<Vec<String>>),
}

/// An iterator off a worker thread: tables (`batches`) or chunks of
/// `cat`'s lines (`messages`).
#[pyclass(module = "pumalab._native")]
pub struct Stream {
    items: Mutex<Items>,
}

impl Stream {
    /// Batches sent by `work` (one waiting at most).
    pub fn batches(
        work: impl FnOnce(mpsc::SyncSender<DataFrame>) -> Ending + Send + 'static,
    ) -> anyhow::Result<Self> {
        Ok(Self::of(Items::Batches(Worker::start(1, work)?)))
    }

    /// Chunks of lines sent by `work`.
    pub fn lines(
        work: impl FnOnce(mpsc::SyncSender<Vec<String>>) -> Ending + Send + 'static,
    ) -> anyhow::Result<Self> {
        Ok(Self::of(Items::Lines(Worker::start(4, work)?)))
    }

    fn of(items: Items) -> Self {
        Stream {
            items: Mutex::new(items),
        }
    }

    fn items(&self) -> std::sync::MutexGuard<'_, Items> {
        self.items.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Stream {
    fn __iter__(slf: PyRef<'_, Self>) -> PyRef<'_, Self> {
        slf
    }

    /// The next table (a `NativeTable`) or chunk of lines (JSON text, one
    /// message each).
    fn __next__(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let next = match &mut *self.items() {
            Items::Batches(w) => w.next(py)?.map(|df| {
                Py::new(py, NativeTable::new(vec![df], &DataFrame::empty())).map(|t| t.into_any())
            }),
            Items::Lines(w) => w
                .next(py)?
                .map(|lines| lines.into_pyobject(py).map(|l| l.into_any().unbind())),
        };
        match next {
            Some(v) => v,
            None => Err(PyStopIteration::new_err(())),
        }
    }

    /// Whether part of the log could not be read (`None` until the end).
    #[getter]
    fn partial(&self) -> Option<bool> {
        match &*self.items() {
            Items::Batches(w) => w.partial(),
            Items::Lines(w) => w.partial(),
        }
    }

    /// What could not be read or decoded (complete at the end).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        match &*self.items() {
            Items::Batches(w) => w.warnings(),
            Items::Lines(w) => w.warnings(),
        }
    }
}
