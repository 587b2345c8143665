//! Streaming a `.db3` file's messages: `SELECT topic_id, timestamp, data
//! FROM messages WHERE topic_id IN (...) AND timestamp >= ? AND timestamp
//! <= ? ORDER BY timestamp, id` (the `timestamp_idx` index serves the order
//! when present; without it SQLite sorts in temporary files, its memory
//! bounded by the page cache), run on a thread of its own so that SQLite's
//! reading overlaps the caller's decoding. When the summary found the rows
//! stored in time order and no time filter narrows the read, the same rows
//! come from one sequential scan in `id` order instead (no index lookup per
//! row: a third less SQLite time, BENCHMARKS.md "Every format").
//!
//! Rows go to the caller in batches (at most [`BATCH_ROWS`] rows or
//! [`BATCH_BYTES`] of data, the blobs copied into one buffer), through a
//! channel of [`IN_FLIGHT`] batches; spent batches come back to be refilled,
//! so memory stays at a few batches whatever the file's size. The query
//! starts on the first `advance`, when the wanted channels are known.
//!
//! With a [`MessageFilter::max_data_bytes`] cap the query selects
//! `CASE WHEN length(data) <= cap THEN data END, length(data)`: SQLite
//! takes a blob's length from the record header, so a larger blob is
//! never read (its overflow pages stay on disk) nor copied; the row comes
//! out withheld, with its size. Without a cap the query is the one above.
//!
//! A database error mid-stream ("database disk image is malformed") ends
//! the file with an issue naming it and the last good timestamp; the
//! messages before it stand (a partial result). Dropping the stream
//! interrupts the query and joins the thread.

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use rusqlite::types::ValueRef;

use super::{channel_ids, db, tables};
use crate::ingest::contract::selected;
use crate::ingest::contract::{MessageFilter, StreamStats};
use crate::ingest::contract::{RawMessage, RawStream};
use crate::ingest::error::{IngestError, Result};
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::FileSummary;

/// Most rows in one batch.
const BATCH_ROWS: usize = 4096;
/// Most blob bytes in one batch (a larger single blob is a batch of its own).
const BATCH_BYTES: usize = 4 << 20;
/// Batches on their way to the caller at once.
const IN_FLIGHT: usize = 2;

/// One row: channel, timestamp (ns), where its blob is in the batch's data
/// (`len` 0 when withheld), its size in the database (bytes).
#[derive(Debug, Clone, Copy)]
struct Row {
    channel: u16,
    time_ns: u64,
    start: usize,
    len: usize,
    size: u64,
}

#[derive(Debug, Default)]
struct Batch {
    rows: Vec<Row>,
    data: Vec<u8>,
}

enum Event {
    Rows(Batch),
    /// A row skipped (it counts as lost).
    Skipped(IngestError),
    /// The query failed: the file ends here.
    Failed(IngestError),
}

struct Running {
    rx: Receiver<Event>,
    recycle: SyncSender<Batch>,
    interrupt: Option<rusqlite::InterruptHandle>,
    thread: Option<JoinHandle<()>>,
}

/// The [`RawStream`] of one `.db3` file.
pub(super) struct SqliteStream<'s> {
    summary: &'s FileSummary,
    max_blob: u64,
    running: Option<Running>,
    batch: Batch,
    /// Index of the current row in `batch`, + 1 (0: none yet).
    next: usize,
    done: bool,
}

impl<'s> SqliteStream<'s> {
    pub(super) fn new(summary: &'s FileSummary, opts: &ReadOptions) -> Self {
        SqliteStream {
            summary,
            max_blob: opts.max_record_bytes,
            running: None,
            batch: Batch::default(),
            next: 0,
            done: false,
        }
    }

    fn start(&mut self, filter: &MessageFilter, accept: &[u32]) -> Result<()> {
        let wanted: Vec<u16> = self
            .summary
            .channels
            .keys()
            .copied()
            .filter(|&c| selected(accept, c))
            .collect();
        let path = self.summary.path.clone();
        let scratch = self.summary.scratch.clone();
        let start = filter.start_ns.map_or(0, |s| s.min(i64::MAX as u64) as i64);
        // `end_ns` is exclusive; past i64::MAX every timestamp is before it.
        let end = match filter.end_ns {
            None => i64::MAX,
            Some(e) if e > i64::MAX as u64 => i64::MAX,
            Some(0) => -1,
            Some(e) => e as i64 - 1,
        };
        let (tx, rx) = mpsc::sync_channel(IN_FLIGHT);
        let (recycle, spent) = mpsc::sync_channel(IN_FLIGHT + 2);
        let (handle_tx, handle_rx) = mpsc::sync_channel(1);
        let max_blob = self.max_blob;
        let cap = filter.max_data_bytes.map(|c| c.min(i64::MAX as u64) as i64);
        let in_storage_order = self.summary.stored_in_time_order && start == 0 && end == i64::MAX;
        let thread = std::thread::Builder::new()
            .name("sqlite-reader".into())
            .spawn(move || {
                let q = Query {
                    path,
                    scratch,
                    wanted,
                    start,
                    end,
                    max_blob,
                    cap,
                    in_storage_order,
                };
                q.run(&tx, &spent, &handle_tx)
            })
            .map_err(|e| IngestError::io(&self.summary.path, e))?;
        let interrupt = handle_rx.recv().ok();
        self.running = Some(Running {
            rx,
            recycle,
            interrupt,
            thread: Some(thread),
        });
        Ok(())
    }
}

impl RawStream for SqliteStream<'_> {
    fn advance(
        &mut self,
        filter: &MessageFilter,
        accept: &[u32],
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<bool> {
        if self.done {
            return Ok(false);
        }
        if self.running.is_none() {
            self.start(filter, accept)?;
        }
        loop {
            if let Some(row) = self.batch.rows.get(self.next) {
                self.next += 1;
                if filter.in_range(row.time_ns) {
                    return Ok(true);
                }
                continue;
            }
            let Some(run) = self.running.as_ref() else {
                return Ok(false);
            };
            match run.rx.recv() {
                Ok(Event::Rows(b)) => {
                    let mut old = std::mem::replace(&mut self.batch, b);
                    old.rows.clear();
                    old.data.clear();
                    let _ = run.recycle.try_send(old);
                    self.next = 0;
                }
                Ok(Event::Skipped(e)) => {
                    stats.lost.messages += 1;
                    issues.push(e);
                }
                Ok(Event::Failed(e)) => {
                    issues.push(e);
                    self.done = true;
                    return Ok(false);
                }
                Err(_) => {
                    self.done = true;
                    return Ok(false);
                }
            }
        }
    }

    fn current(&self) -> RawMessage<'_> {
        let row = self
            .next
            .checked_sub(1)
            .and_then(|i| self.batch.rows.get(i))
            .copied()
            .unwrap_or(Row {
                channel: u16::MAX,
                time_ns: 0,
                start: 0,
                len: 0,
                size: 0,
            });
        let data = self
            .batch
            .data
            .get(row.start..row.start + row.len)
            .unwrap_or_default();
        RawMessage {
            channel: row.channel,
            log_time_ns: row.time_ns,
            publish_time_ns: row.time_ns,
            sequence: 0,
            data,
            size: row.size,
        }
    }
}

impl Drop for SqliteStream<'_> {
    fn drop(&mut self) {
        if let Some(mut run) = self.running.take() {
            if let Some(h) = &run.interrupt {
                h.interrupt();
            }
            let thread = run.thread.take();
            drop(run);
            if let Some(t) = thread {
                let _ = t.join();
            }
        }
    }
}

/// The query the thread runs.
struct Query {
    path: PathBuf,
    /// The database's private copy, if it is read from one.
    scratch: Option<std::sync::Arc<crate::ingest::scratch::Scratch>>,
    wanted: Vec<u16>,
    start: i64,
    end: i64,
    max_blob: u64,
    /// Blobs above this many bytes are not read (the filter's cap).
    cap: Option<i64>,
    /// Read in `id` order (the rows are stored in time order).
    in_storage_order: bool,
}

impl Query {
    fn run(
        self,
        tx: &SyncSender<Event>,
        spent: &Receiver<Batch>,
        handle_tx: &SyncSender<rusqlite::InterruptHandle>,
    ) {
        if let Err(e) = self.rows(tx, spent, handle_tx) {
            let _ = tx.send(Event::Failed(e));
        }
    }

    fn rows(
        &self,
        tx: &SyncSender<Event>,
        spent: &Receiver<Batch>,
        handle_tx: &SyncSender<rusqlite::InterruptHandle>,
    ) -> Result<()> {
        let path = &self.path;
        let db = db::open(path, self.scratch.as_deref())?;
        let _ = handle_tx.send(db.conn.get_interrupt_handle());
        let mut ignored = Vec::new();
        let t = tables::read(&db.conn, path, &mut ignored)?;
        let ids = channel_ids(path, &t.topics)?;
        // topic id -> channel, sorted by topic id (a binary search per
        // row, no hashing).
        let mut by_topic: Vec<(i64, u16)> = Vec::new();
        for (topic, &c) in t.topics.iter().zip(&ids) {
            if self.wanted.binary_search(&c).is_ok() && !by_topic.iter().any(|b| b.0 == topic.id) {
                by_topic.push((topic.id, c));
            }
        }
        by_topic.sort_unstable();
        if by_topic.is_empty() || self.start > self.end {
            return Ok(());
        }
        // Every topic wanted: no `IN` test per row in SQLite (rows of no
        // topic are dropped below, by the lookup).
        let topics = if by_topic.len() >= t.topics.len() {
            String::new()
        } else {
            let list: Vec<String> = by_topic.iter().map(|(k, _)| k.to_string()).collect();
            format!("topic_id IN ({}) AND ", list.join(","))
        };
        let data = match self.cap {
            Some(c) => format!("CASE WHEN length(data) <= {c} THEN data END, length(data)"),
            None => "data".to_owned(),
        };
        let sql = if self.in_storage_order {
            format!(
                "SELECT topic_id, timestamp, {data} FROM messages NOT INDEXED \
                 WHERE {topics}?1 <= ?2 ORDER BY id"
            )
        } else {
            format!(
                "SELECT topic_id, timestamp, {data} FROM messages WHERE {topics}\
                 timestamp >= ?1 AND timestamp <= ?2 ORDER BY timestamp, id"
            )
        };
        let what = "table `messages`";
        let mut st = db
            .conn
            .prepare(&sql)
            .map_err(|e| db::error(path, what, e))?;
        let mut rows = st
            .query([self.start, self.end])
            .map_err(|e| db::error(path, what, e))?;
        let mut batch = Batch::default();
        let mut last_good: Option<u64> = None;
        loop {
            let r = match rows.next() {
                Ok(Some(r)) => r,
                Ok(None) => break,
                Err(e) => {
                    let after = match last_good {
                        Some(t) => format!("after the row at timestamp {t} ns"),
                        None => "before the first row".to_owned(),
                    };
                    return Err(db::error(
                        path,
                        format!("{what}, reading on {after}; the rows after it are not read"),
                        e,
                    ));
                }
            };
            let topic_id = match r.get_ref(0) {
                Ok(ValueRef::Integer(i)) => i,
                _ => continue,
            };
            // Non-integer timestamps pass SQL's range (they compare as
            // reals or text): the summary counted them; skip.
            let time_ns = match r.get_ref(1) {
                Ok(ValueRef::Integer(i)) if i >= 0 => i as u64,
                _ => continue,
            };
            let Ok(k) = by_topic.binary_search_by_key(&topic_id, |b| b.0) else {
                continue;
            };
            let channel = by_topic[k].1;
            // Above the cap: only the length was read (NULL data is not).
            let withheld = match (self.cap, r.get_ref(2), r.get_ref(3)) {
                (Some(_), Ok(ValueRef::Null), Ok(ValueRef::Integer(n))) => Some(n.max(0) as u64),
                _ => None,
            };
            let blob = match r.get_ref(2) {
                _ if withheld.is_some() => &[][..],
                Ok(ValueRef::Blob(b)) | Ok(ValueRef::Text(b)) => b,
                _ => {
                    let e = db::error(
                        path,
                        format!("{what}, topic_id {topic_id}, timestamp {time_ns} ns"),
                        "data is NULL or not a blob: skipped",
                    );
                    if tx.send(Event::Skipped(e)).is_err() {
                        return Ok(());
                    }
                    continue;
                }
            };
            let size = withheld.unwrap_or(blob.len() as u64);
            if size > self.max_blob {
                let e = db::error(
                    path,
                    format!("{what}, topic_id {topic_id}, timestamp {time_ns} ns"),
                    format!(
                        "{size} bytes of data, above the limit of {}: skipped",
                        self.max_blob
                    ),
                );
                if tx.send(Event::Skipped(e)).is_err() {
                    return Ok(());
                }
                continue;
            }
            if !batch.rows.is_empty()
                && (batch.rows.len() >= BATCH_ROWS || batch.data.len() + blob.len() > BATCH_BYTES)
            {
                let next = spent.try_recv().unwrap_or_default();
                if tx
                    .send(Event::Rows(std::mem::replace(&mut batch, next)))
                    .is_err()
                {
                    return Ok(());
                }
            }
            batch.rows.push(Row {
                channel,
                time_ns,
                start: batch.data.len(),
                len: blob.len(),
                size,
            });
            batch.data.extend_from_slice(blob);
            last_good = Some(time_ns);
        }
        if !batch.rows.is_empty() {
            let _ = tx.send(Event::Rows(batch));
        }
        Ok(())
    }
}
