//! Loading for the message stream: one indexed chunk read, checked and
//! indexed into a reused buffer (messages selected by the filter, sorted by
//! log time), and the scan for messages outside the indexed chunks.

use std::collections::{BTreeMap, BinaryHeap};
use std::path::PathBuf;
use std::sync::Arc;

use mcap::records::{op, ChunkIndex};

use super::chunk::{self, ChunkFault, Decompressor};
use super::records::{self, RecordIter, MESSAGE_HEADER, RECORD_PREFIX};
use super::scan::{Event, ScanOptions, Scanner};
use crate::ingest::contract::NO_CHANNEL;
use crate::ingest::contract::{selected, MessageFilter, StreamStats, FILTERED};
use crate::ingest::error::{opcode_name, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::options::ReadOptions;
use crate::ingest::scratch::Scratch;
use crate::ingest::summary::FileSummary;

/// One selected message of a loaded chunk.
#[derive(Clone, Copy)]
pub(crate) struct Entry {
    pub log_time: u64,
    /// Offset of the message record's body in the chunk's records.
    pub off: u32,
    pub len: u32,
    /// Log channel.
    pub channel: u32,
}

/// A chunk's records and its selected messages, in log-time order.
pub(crate) struct Loaded {
    pub buf: Vec<u8>,
    /// Where the records start in `buf`.
    pub start: usize,
    pub entries: Vec<Entry>,
    pub cur: usize,
}

impl Loaded {
    /// The body of the current message record.
    pub fn body(&self) -> &[u8] {
        let e = self.entries[self.cur];
        let at = self.start + e.off as usize;
        &self.buf[at..at + e.len as usize]
    }
}

/// What the loader needs of one file.
pub(crate) struct FileCtx {
    pub file: BagFile,
    /// File channel id to log channel, [`NO_CHANNEL`] or [`FILTERED`].
    pub accept: Vec<u32>,
    /// Messages on channels the file does not define: first offset, count.
    pub unknown: BTreeMap<u16, (u64, u64)>,
}

impl FileCtx {
    fn channel(&self, id: u16) -> u32 {
        self.accept.get(id as usize).copied().unwrap_or(NO_CHANNEL)
    }

    fn selected(&self, id: u16) -> bool {
        selected(&self.accept, id)
    }
}

/// Reads chunks, reusing its buffers.
pub(crate) struct Loader {
    raw: Vec<u8>,
    spare: Vec<u8>,
    pool: Vec<Vec<u8>>,
    decompressor: Decompressor,
    verify_crcs: bool,
    limit: u64,
}

impl Loader {
    pub fn new(opts: &ReadOptions) -> Self {
        Loader {
            raw: Vec::new(),
            spare: Vec::new(),
            pool: Vec::new(),
            decompressor: Decompressor::new(),
            verify_crcs: opts.verify_crcs,
            limit: opts.max_record_bytes,
        }
    }

    /// Take back the buffer of a chunk that has been read out.
    pub fn recycle(&mut self, buf: Vec<u8>) {
        self.pool.push(buf);
    }

    /// Read, check and index the chunk of `c`; `None` when it is skipped
    /// by the filter, holds no selected message, or is corrupt (then
    /// counted as lost, with an issue).
    pub fn load(
        &mut self,
        fc: &mut FileCtx,
        c: &ChunkIndex,
        filter: &MessageFilter,
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<Option<Loaded>> {
        let out_of_range = filter.end_ns.is_some_and(|e| c.message_start_time >= e)
            || filter.start_ns.is_some_and(|s| c.message_end_time < s);
        let no_topic = !c.message_index_offsets.is_empty()
            && !c.message_index_offsets.keys().any(|&id| fc.selected(id));
        if out_of_range || no_topic {
            stats.chunks_skipped += 1;
            return Ok(None);
        }
        if self.spare.capacity() == 0 {
            self.spare = self.pool.pop().unwrap_or_default();
        }
        let path = fc.file.path().to_owned();
        let offset = c.chunk_start_offset;
        let bad = |reason: String| IngestError::BadChunk {
            path: path.clone(),
            offset,
            reason,
        };
        let fault = |f: ChunkFault| f.at(&path, offset);
        let (raw, buf, limit) = (&mut self.raw, &mut self.spare, self.limit);
        let read = match fc.file.read_record_at(offset, limit, raw) {
            Ok(op::CHUNK) => Ok(()),
            Ok(other) => Err(bad(format!(
                "the chunk index points to a {} record",
                opcode_name(other)
            ))),
            Err(e @ (IngestError::Truncated { .. } | IngestError::RecordTooLarge { .. })) => Err(e),
            Err(e) => return Err(e),
        };
        let decompressor = &mut self.decompressor;
        let result = read.and_then(|()| {
            let (header, range) = records::chunk(raw).map_err(bad)?;
            let in_buf = decompressor
                .decompress(&header, &raw[range.clone()], limit, buf)
                .map_err(fault)?;
            Ok((header, range, in_buf))
        });
        let (header, range, in_buf) = match result {
            Ok(v) => v,
            Err(e) => {
                lose(fc, c, filter, None, limit, stats, issues, e)?;
                return Ok(None);
            }
        };
        let (data, start) = if in_buf {
            (&buf[..], 0)
        } else {
            (&raw[range.clone()], range.start)
        };
        if data.len() > u32::MAX as usize {
            let e = bad("chunk data above 4 GiB".into());
            lose(fc, c, filter, None, limit, stats, issues, e)?;
            return Ok(None);
        }
        if self.verify_crcs {
            if let Err(f) = chunk::check_crc(&header, data) {
                lose(fc, c, filter, Some(data), limit, stats, issues, fault(f))?;
                return Ok(None);
            }
        }
        let (entries, framing) = index(fc, offset, data, filter);
        if let Some(reason) = framing {
            lose(fc, c, filter, Some(data), limit, stats, issues, bad(reason))?;
            return Ok(None);
        }
        stats.chunks_read += 1;
        if entries.is_empty() {
            return Ok(None);
        }
        let buf = if in_buf {
            std::mem::take(buf)
        } else {
            std::mem::replace(raw, std::mem::take(buf))
        };
        Ok(Some(Loaded {
            buf,
            start,
            entries,
            cur: 0,
        }))
    }
}

/// The selected messages of a chunk's records, sorted by log time, and the
/// framing error that stopped the walk, if any.
fn index(
    fc: &mut FileCtx,
    offset: u64,
    data: &[u8],
    filter: &MessageFilter,
) -> (Vec<Entry>, Option<String>) {
    let mut entries = Vec::new();
    let mut sorted = true;
    let mut last_t = 0u64;
    for rec in RecordIter::new(data) {
        let (at, opcode, body) = match rec {
            Ok(r) => r,
            Err(e) => return (entries, Some(e)),
        };
        if opcode != op::MESSAGE {
            continue;
        }
        if body.len() < MESSAGE_HEADER {
            return (
                entries,
                Some(format!(
                    "message record at byte {at} of the chunk is too short"
                )),
            );
        }
        let id = u16::from_le_bytes([body[0], body[1]]);
        let mut t = [0u8; 8];
        t.copy_from_slice(&body[6..14]);
        let log_time = u64::from_le_bytes(t);
        let ch = fc.channel(id);
        if ch == NO_CHANNEL {
            fc.unknown.entry(id).or_insert((offset, 0)).1 += 1;
            continue;
        }
        if ch == FILTERED || !filter.in_range(log_time) {
            continue;
        }
        sorted &= log_time >= last_t;
        last_t = log_time;
        entries.push(Entry {
            log_time,
            off: (at + RECORD_PREFIX) as u32,
            len: body.len() as u32,
            channel: ch,
        });
    }
    if !sorted {
        // Stable: messages with equal log times keep their file order.
        entries.sort_by_key(|e| e.log_time);
    }
    (entries, None)
}

/// Count a corrupt chunk's selected messages as lost (from its message
/// indexes, else from its records when they could be read) and record the
/// issue.
#[allow(clippy::too_many_arguments)]
fn lose(
    fc: &mut FileCtx,
    c: &ChunkIndex,
    filter: &MessageFilter,
    data: Option<&[u8]>,
    limit: u64,
    stats: &mut StreamStats,
    issues: &mut Vec<IngestError>,
    error: IngestError,
) -> Result<()> {
    issues.push(error);
    stats.lost.chunks += 1;
    let mut counted = None;
    if !c.message_index_offsets.is_empty() {
        let mut n = 0u64;
        let mut body = Vec::new();
        let mut ok = true;
        for (&id, &off) in &c.message_index_offsets {
            if !fc.selected(id) {
                continue;
            }
            match fc.file.read_record_at(off, limit, &mut body) {
                Ok(op::MESSAGE_INDEX) => match records::message_index_times(&body) {
                    Ok((_, times)) => {
                        n += times.iter().filter(|&&t| filter.in_range(t)).count() as u64
                    }
                    Err(_) => ok = false,
                },
                Ok(_)
                | Err(IngestError::Truncated { .. })
                | Err(IngestError::RecordTooLarge { .. }) => ok = false,
                Err(e) => return Err(e),
            }
        }
        if ok {
            counted = Some(n);
        }
    }
    if counted.is_none() {
        if let Some(data) = data {
            let fc = &*fc;
            counted = Some(chunk::count_messages_lenient(data, |id, t| {
                fc.selected(id) && filter.in_range(t)
            }));
        }
    }
    match counted {
        Some(n) => stats.lost.messages += n,
        None => stats.lost.chunks_uncounted += 1,
    }
    Ok(())
}

/// The next message of a [`Loose`] source: log time, publish time,
/// sequence, channel.
pub(crate) type Head = (u64, u64, u32, u32);

/// Messages outside chunks, one message ahead, in log-time order: one run
/// of them that is in order (read by a scan of its byte range), or all of
/// them, sorted in windows ([`Window`]).
pub(crate) struct Loose {
    src: Source,
    /// The next selected message.
    pub head: Option<Head>,
    /// The head's data: empty when withheld (above the filter's
    /// [`MessageFilter::max_data_bytes`]; never copied).
    pub data: Vec<u8>,
    /// The head's data length in the file, bytes.
    pub size: u64,
    pub done: bool,
}

enum Source {
    Run(Box<Scanner>),
    Window(Window),
}

impl Loose {
    /// The run that `scanner` reads (its start and stop are the run's).
    pub fn run(scanner: Scanner) -> Self {
        Self::with(Source::Run(Box::new(scanner)))
    }

    /// All the messages outside chunks, sorted in windows of `budget`
    /// bytes; `opts` scans the whole data section.
    pub fn sorted(summary: &FileSummary, opts: ScanOptions, budget: u64) -> Self {
        Self::with(Source::Window(Window {
            path: summary.path.clone(),
            scratch: summary.scratch.clone(),
            opts,
            budget,
            after: None,
            ready: Vec::new(),
            passes: 0,
            complete: false,
        }))
    }

    fn with(src: Source) -> Self {
        Loose {
            src,
            head: None,
            data: Vec::new(),
            size: 0,
            done: false,
        }
    }

    /// Fill `head` with the next selected message, or set `done`.
    pub fn pull(
        &mut self,
        fc: &mut FileCtx,
        filter: &MessageFilter,
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<()> {
        let scanner = match &mut self.src {
            Source::Run(scanner) => scanner,
            Source::Window(w) => {
                if w.ready.is_empty() && !w.complete {
                    w.pass(fc, filter, stats, issues)?;
                }
                match w.ready.pop() {
                    Some(m) => {
                        self.head = Some((m.key.0, m.publish_time, m.sequence, m.channel));
                        self.data = m.data;
                        self.size = m.size;
                    }
                    None => self.done = true,
                }
                return Ok(());
            }
        };
        while let Some(ev) = scanner.next_event() {
            match ev? {
                Event::Message {
                    header,
                    data,
                    offset,
                    size,
                    ..
                } => {
                    let c = fc.channel(header.channel_id);
                    if c == NO_CHANNEL {
                        fc.unknown.entry(header.channel_id).or_insert((offset, 0)).1 += 1;
                        continue;
                    }
                    if c == FILTERED || !filter.in_range(header.log_time) {
                        continue;
                    }
                    self.data.clear();
                    if !filter.withholds(size) {
                        self.data.extend_from_slice(data);
                    }
                    self.size = size;
                    self.head = Some((header.log_time, header.publish_time, header.sequence, c));
                    return Ok(());
                }
                Event::BadChunk { error, messages } => {
                    issues.push(error);
                    stats.lost.corrupt_chunk(messages);
                }
                _ => {}
            }
        }
        self.done = true;
        Ok(())
    }
}

/// Messages outside chunks that are not in log-time order, in too many
/// runs to merge: read in passes over the file, each keeping the messages
/// with the smallest (log time, offset) after the last one handed out, as
/// many as fit in the budget; memory is the budget, time a pass per
/// budget's worth of messages.
struct Window {
    path: PathBuf,
    /// The file's private copy, if it is read from one.
    scratch: Option<Arc<Scratch>>,
    opts: ScanOptions,
    budget: u64,
    /// The key of the last message of the previous window.
    after: Option<(u64, u64)>,
    /// The current window, the next message last.
    ready: Vec<Held>,
    passes: u64,
    /// The last pass kept every message it saw after `after`.
    complete: bool,
}

/// Bytes a held message costs beyond its data.
const HELD_OVERHEAD: u64 = 64;

struct Held {
    /// Log time, offset of the record.
    key: (u64, u64),
    publish_time: u64,
    sequence: u32,
    channel: u32,
    /// Empty when withheld (see [`Loose::data`]).
    data: Vec<u8>,
    size: u64,
}

impl Held {
    fn cost(&self) -> u64 {
        self.data.len() as u64 + HELD_OVERHEAD
    }
}

impl PartialEq for Held {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl Eq for Held {}
impl PartialOrd for Held {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Held {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.key.cmp(&o.key)
    }
}

impl Window {
    fn pass(
        &mut self,
        fc: &mut FileCtx,
        filter: &MessageFilter,
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<()> {
        let first = self.passes == 0;
        self.passes += 1;
        stats.sort_passes += 1;
        let mut scanner = Scanner::new(
            BagFile::open_in(&self.path, self.scratch.as_deref())?,
            self.opts.clone(),
        )
        .message_cap(filter.max_data_bytes);
        let mut heap: BinaryHeap<Held> = BinaryHeap::new();
        let mut bytes = 0u64;
        let mut left_out = false;
        while let Some(ev) = scanner.next_event() {
            match ev? {
                Event::Message {
                    header,
                    data,
                    offset,
                    size,
                    ..
                } => {
                    let c = fc.channel(header.channel_id);
                    if c == NO_CHANNEL {
                        if first {
                            fc.unknown.entry(header.channel_id).or_insert((offset, 0)).1 += 1;
                        }
                        continue;
                    }
                    let key = (header.log_time, offset);
                    if c == FILTERED
                        || !filter.in_range(header.log_time)
                        || self.after.is_some_and(|a| key <= a)
                    {
                        continue;
                    }
                    let cost = data.len() as u64 + HELD_OVERHEAD;
                    if bytes + cost > self.budget && heap.peek().is_some_and(|m| key > m.key) {
                        left_out = true;
                        continue;
                    }
                    heap.push(Held {
                        key,
                        publish_time: header.publish_time,
                        sequence: header.sequence,
                        channel: c,
                        data: if filter.withholds(size) {
                            Vec::new()
                        } else {
                            data.to_vec()
                        },
                        size,
                    });
                    bytes += cost;
                    while bytes > self.budget && heap.len() > 1 {
                        if let Some(m) = heap.pop() {
                            bytes -= m.cost();
                            left_out = true;
                        }
                    }
                }
                Event::BadChunk { error, messages } if first => {
                    issues.push(error);
                    stats.lost.corrupt_chunk(messages);
                }
                _ => {}
            }
        }
        let mut ready = heap.into_sorted_vec();
        self.after = ready.last().map(|m| m.key).or(self.after);
        ready.reverse();
        self.ready = ready;
        self.complete = !left_out;
        Ok(())
    }
}

/// Byte ranges of the indexed chunks, their message indexes and the chunks
/// known to be corrupt, sorted and merged: the loose scan jumps over them.
pub(crate) fn skip_ranges<'a>(
    chunks: impl IntoIterator<Item = &'a ChunkIndex>,
    bad: &[(u64, u64)],
) -> Vec<(u64, u64)> {
    let mut r: Vec<(u64, u64)> = bad.iter().map(|&(o, l)| (o, o.saturating_add(l))).collect();
    for c in chunks {
        r.push((
            c.chunk_start_offset,
            c.chunk_start_offset.saturating_add(c.chunk_length),
        ));
        if let Some(&mi) = c.message_index_offsets.values().min() {
            r.push((mi, mi.saturating_add(c.message_index_length)));
        }
    }
    r.sort_unstable();
    let mut out: Vec<(u64, u64)> = Vec::with_capacity(r.len());
    for (s, e) in r {
        match out.last_mut() {
            Some(last) if s <= last.1 => last.1 = last.1.max(e),
            _ => out.push((s, e)),
        }
    }
    out
}
