//! Read-ahead for the MCAP message stream: a worker thread reads,
//! decompresses, checks and indexes a file's chunks in the stream's plan
//! order while the caller consumes the messages of the chunks before.
//!
//! Owns: the worker (its own file handle and [`Loader`]) and the hand-over:
//! a bounded channel of [`Prefetched`] chunks (at most `depth` loaded
//! chunks wait, so memory stays at a few chunks whatever the file's size),
//! and the buffers handed back for reuse. The stream takes the chunks in
//! exactly the order and at exactly the points it would load them itself
//! ([`crate::ingest::stream`]), so the messages, their order, the statistics and
//! the issues are the same with and without read-ahead, to the bit; only
//! the decompression overlaps the caller's work, on a second core.
//!
//! Does not own: the merge in log-time order, the messages outside chunks
//! (read in the caller's thread, as without read-ahead).

use std::collections::BTreeMap;
use std::sync::mpsc::{self, Receiver, Sender, SyncSender};
use std::thread::JoinHandle;

use mcap::records::ChunkIndex;

use super::load::{FileCtx, Loaded, Loader};
use crate::ingest::contract::{MessageFilter, StreamStats};
use crate::ingest::error::Result;
use crate::ingest::file::BagFile;
use crate::ingest::summary::FileSummary;
use crate::ingest::{error::IngestError, options::ReadOptions};

/// One chunk of the plan, loaded by the worker.
pub(crate) struct Prefetched {
    /// What [`Loader::load`] returned for it.
    pub result: Result<Option<Loaded>>,
    /// The counts loading it added (chunks read or skipped, loss).
    pub stats: StreamStats,
    /// The issues loading it met.
    pub issues: Vec<IngestError>,
}

/// Unknown-channel counts: file channel id to (first offset, messages).
type Unknown = BTreeMap<u16, (u64, u64)>;

/// The worker of one file.
pub(crate) struct Prefetch {
    rx: Receiver<Prefetched>,
    recycle: Sender<Vec<u8>>,
    worker: Option<JoinHandle<Unknown>>,
}

impl Prefetch {
    /// Start loading `plan` (in this order) from the file of `summary`
    /// with the channel map `accept`; at most `depth` loaded chunks wait.
    pub fn spawn(
        summary: &FileSummary,
        accept: Vec<u32>,
        plan: Vec<ChunkIndex>,
        filter: MessageFilter,
        options: &ReadOptions,
        depth: usize,
    ) -> Result<Prefetch> {
        let path = &summary.path;
        let file = summary.open_file()?;
        let (tx, rx) = mpsc::sync_channel(depth.max(1));
        let (recycle, returned) = mpsc::channel();
        let options = options.clone();
        let worker = std::thread::Builder::new()
            .name("mcap-read-ahead".into())
            .spawn(move || work(file, accept, plan, filter, options, tx, returned))
            .map_err(|e| IngestError::io(path, e))?;
        Ok(Prefetch {
            rx,
            recycle,
            worker: Some(worker),
        })
    }

    /// The next chunk of the plan, `None` when the worker has ended.
    pub fn next(&mut self) -> Option<Prefetched> {
        self.rx.recv().ok()
    }

    /// Give a read-out chunk's buffer back to the worker.
    pub fn recycle(&self, buf: Vec<u8>) {
        let _ = self.recycle.send(buf);
    }

    /// Wait for the worker (after the whole plan was taken) and return the
    /// messages it found on channels the file does not define.
    pub fn finish(mut self) -> Unknown {
        self.worker
            .take()
            .and_then(|w| w.join().ok())
            .unwrap_or_default()
    }
}

fn work(
    file: BagFile,
    accept: Vec<u32>,
    plan: Vec<ChunkIndex>,
    filter: MessageFilter,
    options: ReadOptions,
    tx: SyncSender<Prefetched>,
    returned: Receiver<Vec<u8>>,
) -> Unknown {
    let mut loader = Loader::new(&options);
    let mut ctx = FileCtx {
        file,
        accept,
        unknown: BTreeMap::new(),
    };
    for c in &plan {
        while let Ok(buf) = returned.try_recv() {
            loader.recycle(buf);
        }
        let mut stats = StreamStats::default();
        let mut issues = Vec::new();
        let result = loader.load(&mut ctx, c, &filter, &mut stats, &mut issues);
        let fatal = result.is_err();
        let sent = tx.send(Prefetched {
            result,
            stats,
            issues,
        });
        if sent.is_err() || fatal {
            break;
        }
    }
    ctx.unknown
}
