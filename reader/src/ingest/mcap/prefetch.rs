//! Read-ahead for the MCAP message stream: a worker thread reads,
//! decompresses, checks and indexes a file's chunks in the stream's plan
//! order while the caller consumes the messages of the chunks before.
//!
//! Owns: the worker (its own file handle and [`Loader`]) and the hand-over,
//! a [`crate::pipeline::Stage`]: at most `depth` loaded [`Prefetched`]
//! chunks wait, so memory stays at a few chunks whatever the file's size,
//! and the chunks' buffers come back for reuse. A panic of the worker is an
//! error naming the file; dropping the stream joins the worker. The stream takes the chunks in
//! exactly the order and at exactly the points it would load them itself
//! ([`crate::ingest::stream`]), so the messages, their order, the statistics and
//! the issues are the same with and without read-ahead, to the bit; only
//! the decompression overlaps the caller's work, on a second core.
//!
//! Does not own: the merge in log-time order, the messages outside chunks
//! (read in the caller's thread, as without read-ahead).

use std::collections::BTreeMap;
use std::path::PathBuf;

use mcap::records::ChunkIndex;

use super::load::{FileCtx, Loaded, Loader};
use crate::ingest::contract::{MessageFilter, StreamStats};
use crate::ingest::error::Result;
use crate::ingest::file::BagFile;
use crate::ingest::summary::FileSummary;
use crate::ingest::{error::IngestError, options::ReadOptions};
use crate::pipeline::{self, Batches, Filler, Stage};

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
    /// Loaded chunks in, their buffers back (`None` once it ended early).
    stage: Option<Stage<'static, Batches<Prefetched, Vec<u8>>, Unknown>>,
    path: PathBuf,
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
        let options = options.clone();
        let (filler, batches) = pipeline::bounded(depth);
        let stage = Stage::spawn("mcap-read-ahead", batches, move || {
            work(file, accept, plan, filter, options, filler)
        })
        .map_err(|e| IngestError::io(path, e))?;
        Ok(Prefetch {
            stage: Some(stage),
            path: path.clone(),
        })
    }

    /// The next chunk of the plan; an error when the worker has ended
    /// before it (it panicked), or [`IngestError::Cancelled`] when the
    /// stream is cancelled while waiting for it.
    pub fn next(&mut self) -> Result<Prefetched> {
        if let Some(p) = self.stage.as_ref().map(|s| s.next()).transpose()?.flatten() {
            return Ok(p);
        }
        let why = match self.stage.take().map(Stage::finish) {
            Some(Err(p)) => std::io::Error::other(p),
            _ => std::io::Error::other("the read-ahead worker stopped"),
        };
        Err(IngestError::io(&self.path, why))
    }

    /// Give a read-out chunk's buffer back to the worker.
    pub fn recycle(&self, buf: Vec<u8>) {
        if let Some(s) = &self.stage {
            s.give_back(buf);
        }
    }

    /// Wait for the worker (after the whole plan was taken) and return the
    /// messages it found on channels the file does not define.
    pub fn finish(self) -> Result<Unknown> {
        match self.stage {
            Some(s) => s
                .finish()
                .map_err(|p| IngestError::io(&self.path, std::io::Error::other(p))),
            None => Ok(Unknown::new()),
        }
    }
}

fn work(
    file: BagFile,
    accept: Vec<u32>,
    plan: Vec<ChunkIndex>,
    filter: MessageFilter,
    options: ReadOptions,
    filler: Filler<Prefetched, Vec<u8>>,
) -> Unknown {
    let mut loader = Loader::new(&options);
    let mut ctx = FileCtx {
        file,
        accept,
        unknown: BTreeMap::new(),
    };
    for c in &plan {
        while let Some(buf) = filler.spent() {
            loader.recycle(buf);
        }
        let mut stats = StreamStats::default();
        let mut issues = Vec::new();
        let result = loader.load(&mut ctx, c, &filter, &mut stats, &mut issues);
        let fatal = result.is_err();
        let sent = filler.send(Prefetched {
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
