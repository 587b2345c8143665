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
//! [`crate::pipeline::Stage`] of [`pipeline::IN_FLIGHT`] batches; spent
//! batches come back to be refilled, so memory stays at a few batches
//! whatever the file's size. The query starts on the first `advance`, when
//! the wanted channels are known.
//!
//! With a [`MessageFilter::max_data_bytes`] cap the query selects
//! `CASE WHEN length(data) <= cap THEN data END, length(data)`: SQLite
//! takes a blob's length from the record header, so a larger blob is
//! never read (its overflow pages stay on disk) nor copied; the row comes
//! out withheld, with its size. Without a cap the query is the one above.
//!
//! A database error mid-stream ("database disk image is malformed") ends
//! the file with an issue naming it and the last good timestamp; the
//! messages before it stand (a partial result); a panic of the thread is
//! an error naming the file. Dropping the stream interrupts the query and
//! joins the thread.

use std::path::PathBuf;
use std::sync::mpsc::{self, SyncSender};

use rusqlite::types::ValueRef;

use super::{channel_ids, db, tables};
use crate::ingest::contract::selected;
use crate::ingest::contract::{MessageFilter, StreamStats};
use crate::ingest::contract::{RawMessage, RawStream};
use crate::ingest::error::{IngestError, Result};
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::FileSummary;
use crate::pipeline::{self, Batches, Filler, Stage};

/// Most rows in one batch.
const BATCH_ROWS: usize = 4096;
/// Most blob bytes in one batch (a larger single blob is a batch of its own).
const BATCH_BYTES: usize = 4 << 20;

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
    stage: Stage<'static, Batches<Event, Batch>, ()>,
    interrupt: Option<rusqlite::InterruptHandle>,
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
        let (handle_tx, handle_rx) = mpsc::sync_channel(1);
        let max_blob = self.max_blob;
        let cap = filter.max_data_bytes.map(|c| c.min(i64::MAX as u64) as i64);
        let in_storage_order = self.summary.stored_in_time_order && start == 0 && end == i64::MAX;
        let (filler, batches) = pipeline::bounded(pipeline::IN_FLIGHT);
        let stage = Stage::spawn("sqlite-reader", batches, move || {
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
            q.run(&filler, &handle_tx)
        })
        .map_err(|e| IngestError::io(&self.summary.path, e))?;
        let interrupt = handle_rx.recv().ok();
        self.running = Some(Running { stage, interrupt });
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
            match run.stage.next()? {
                Some(Event::Rows(b)) => {
                    let mut old = std::mem::replace(&mut self.batch, b);
                    old.rows.clear();
                    old.data.clear();
                    run.stage.give_back(old);
                    self.next = 0;
                }
                Some(Event::Skipped(e)) => {
                    stats.lost.messages += 1;
                    issues.push(e);
                }
                Some(Event::Failed(e)) => {
                    issues.push(e);
                    self.done = true;
                    return Ok(false);
                }
                None => {
                    self.done = true;
                    let run = self.running.take();
                    if let Some(Err(p)) = run.map(|r| r.stage.finish()) {
                        return Err(IngestError::io(
                            &self.summary.path,
                            std::io::Error::other(p),
                        ));
                    }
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
        if let Some(run) = self.running.take() {
            if let Some(h) = &run.interrupt {
                h.interrupt();
            }
            // Hangs up and joins the thread.
            drop(run.stage);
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
    fn run(self, filler: &Filler<Event, Batch>, handle_tx: &SyncSender<rusqlite::InterruptHandle>) {
        if let Err(e) = self.rows(filler, handle_tx) {
            let _ = filler.send(Event::Failed(e));
        }
    }

    /// Runs the query, sending its rows in batches; `Ok` also when the
    /// stream has gone.
    fn rows(
        &self,
        filler: &Filler<Event, Batch>,
        handle_tx: &SyncSender<rusqlite::InterruptHandle>,
    ) -> Result<()> {
        let path = &self.path;
        let db = db::open(path, self.scratch.as_deref())?;
        let _ = handle_tx.send(db.conn.get_interrupt_handle());
        let mut ignored = Vec::new();
        let t = tables::read(&db.conn, path, &mut ignored)?;
        let by_topic = self.wanted_topics(&t.topics)?;
        if by_topic.is_empty() || self.start > self.end {
            return Ok(());
        }
        let sql = self.sql(&by_topic, t.topics.len());
        let mut st = db
            .conn
            .prepare(&sql)
            .map_err(|e| db::error(path, MESSAGES, e))?;
        let mut rows = st
            .query([self.start, self.end])
            .map_err(|e| db::error(path, MESSAGES, e))?;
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
                        format!("{MESSAGES}, reading on {after}; the rows after it are not read"),
                        e,
                    ));
                }
            };
            let (row, blob) = match self.row(r, &by_topic) {
                Got::Nothing => continue,
                Got::Lost(e) => {
                    if filler.send(Event::Skipped(e)).is_err() {
                        return Ok(());
                    }
                    continue;
                }
                Got::Message(row, blob) => (row, blob),
            };
            if batch.full_before(blob.len()) {
                if filler
                    .send(Event::Rows(std::mem::take(&mut batch)))
                    .is_err()
                {
                    return Ok(());
                }
                batch = filler.fresh();
            }
            batch.push(row, blob);
            last_good = Some(row.time_ns);
        }
        if !batch.rows.is_empty() {
            let _ = filler.send(Event::Rows(batch));
        }
        Ok(())
    }

    /// Topic id -> channel of the wanted topics, sorted by topic id (a
    /// binary search per row, no hashing).
    fn wanted_topics(&self, topics: &[tables::Topic]) -> Result<Vec<(i64, u16)>> {
        let ids = channel_ids(&self.path, topics)?;
        let mut by_topic: Vec<(i64, u16)> = Vec::new();
        for (topic, &c) in topics.iter().zip(&ids) {
            if self.wanted.binary_search(&c).is_ok() && !by_topic.iter().any(|b| b.0 == topic.id) {
                by_topic.push((topic.id, c));
            }
        }
        by_topic.sort_unstable();
        Ok(by_topic)
    }

    /// The query for the topics of `by_topic`, of `topics` in the file.
    fn sql(&self, by_topic: &[(i64, u16)], topics: usize) -> String {
        // Every topic wanted: no `IN` test per row in SQLite (rows of no
        // topic are dropped by the lookup in `row`).
        let topics = if by_topic.len() >= topics {
            String::new()
        } else {
            let list: Vec<String> = by_topic.iter().map(|(k, _)| k.to_string()).collect();
            format!("topic_id IN ({}) AND ", list.join(","))
        };
        let data = match self.cap {
            Some(c) => format!("CASE WHEN length(data) <= {c} THEN data END, length(data)"),
            None => "data".to_owned(),
        };
        if self.in_storage_order {
            format!(
                "SELECT topic_id, timestamp, {data} FROM messages NOT INDEXED \
                 WHERE {topics}?1 <= ?2 ORDER BY id"
            )
        } else {
            format!(
                "SELECT topic_id, timestamp, {data} FROM messages WHERE {topics}\
                 timestamp >= ?1 AND timestamp <= ?2 ORDER BY timestamp, id"
            )
        }
    }

    /// What the query's row `r` gives (`start` in the row is left to
    /// [`Batch::push`]).
    fn row<'r>(&self, r: &'r rusqlite::Row<'_>, by_topic: &[(i64, u16)]) -> Got<'r> {
        let topic_id = match r.get_ref(0) {
            Ok(ValueRef::Integer(i)) => i,
            _ => return Got::Nothing,
        };
        // Non-integer timestamps pass SQL's range (they compare as
        // reals or text): the summary counted them; skip.
        let time_ns = match r.get_ref(1) {
            Ok(ValueRef::Integer(i)) if i >= 0 => i as u64,
            _ => return Got::Nothing,
        };
        let Ok(k) = by_topic.binary_search_by_key(&topic_id, |b| b.0) else {
            return Got::Nothing;
        };
        let channel = by_topic[k].1;
        // Above the cap: only the length was read (NULL data is not).
        let withheld = match (self.cap, r.get_ref(2), r.get_ref(3)) {
            (Some(_), Ok(ValueRef::Null), Ok(ValueRef::Integer(n))) => Some(n.max(0) as u64),
            _ => None,
        };
        let what = || format!("{MESSAGES}, topic_id {topic_id}, timestamp {time_ns} ns");
        let blob = match r.get_ref(2) {
            _ if withheld.is_some() => &[][..],
            Ok(ValueRef::Blob(b)) | Ok(ValueRef::Text(b)) => b,
            _ => {
                let why = "data is NULL or not a blob: skipped";
                return Got::Lost(db::error(&self.path, what(), why));
            }
        };
        let size = withheld.unwrap_or(blob.len() as u64);
        if size > self.max_blob {
            let why = format!(
                "{size} bytes of data, above the limit of {}: skipped",
                self.max_blob
            );
            return Got::Lost(db::error(&self.path, what(), why));
        }
        let row = Row {
            channel,
            time_ns,
            start: 0,
            len: blob.len(),
            size,
        };
        Got::Message(row, blob)
    }
}

/// The table the query reads, as errors name it.
const MESSAGES: &str = "table `messages`";

/// What one row of the query gives.
enum Got<'r> {
    /// Not a message of a wanted topic, or a timestamp the summary
    /// counted: skipped without a word.
    Nothing,
    /// A message that cannot be read: an issue, counted as lost.
    Lost(IngestError),
    /// A message and its blob (empty when withheld).
    Message(Row, &'r [u8]),
}

impl Batch {
    /// Whether a blob of `len` bytes starts the next batch.
    fn full_before(&self, len: usize) -> bool {
        !self.rows.is_empty()
            && (self.rows.len() >= BATCH_ROWS || self.data.len() + len > BATCH_BYTES)
    }

    /// Appends `row` with its blob.
    fn push(&mut self, row: Row, blob: &[u8]) {
        self.rows.push(Row {
            start: self.data.len(),
            ..row
        });
        self.data.extend_from_slice(blob);
    }
}
