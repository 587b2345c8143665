//! Streaming messages: chunks are read one at a time through a buffered
//! reader, decompressed into reused buffers, and merged in log-time order.
//!
//! Within a file, chunks are taken in order of their start time and a
//! chunk is loaded only when its start time is not after the next message
//! to hand out, so overlapping chunks come out merged and memory stays at
//! the chunks that overlap at one time (one, in files written in order).
//! Chunks that hold none of the wanted topics (per their index's message
//! index offsets) or end before the time range are skipped unread. Messages
//! outside chunks (and in chunks the index does not list) are found by a
//! scan that jumps over the indexed chunks, and merged in (in file order
//! among themselves).
//!
//! A corrupt chunk is skipped with an issue and its messages (those the
//! filter selects, where they can be counted from the message indexes) are
//! counted in [`StreamStats::lost`].

use std::collections::BTreeMap;

use mcap::records::{op, ChunkIndex};

use super::chunk::{self, ChunkFault, Decompressor};
use super::error::{IngestError, Result};
use super::file::McapFile;
use super::log::{Channel, Log, NO_CHANNEL};
use super::records::{self, RecordIter, MESSAGE_HEADER};
use super::scan::{Event, ScanOptions, Scanner};
use super::summary::{FileSummary, Lost};

/// A channel id filtered out by the topic filter.
const FILTERED: u32 = u32::MAX - 1;

/// Which messages to stream.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MessageFilter {
    /// Topics to keep; empty keeps all.
    pub topics: Vec<String>,
    /// Keep messages with `log_time >= start_ns`.
    pub start_ns: Option<u64>,
    /// Keep messages with `log_time < end_ns`.
    pub end_ns: Option<u64>,
}

impl MessageFilter {
    /// Every message.
    pub fn new() -> Self {
        Self::default()
    }

    /// Also keep `topic`.
    pub fn topic(mut self, topic: impl Into<String>) -> Self {
        self.topics.push(topic.into());
        self
    }

    /// Keep these topics.
    pub fn topics<I: IntoIterator<Item = S>, S: Into<String>>(mut self, topics: I) -> Self {
        self.topics.extend(topics.into_iter().map(Into::into));
        self
    }

    /// Keep messages logged at or after `start_ns`.
    pub fn start_ns(mut self, start_ns: u64) -> Self {
        self.start_ns = Some(start_ns);
        self
    }

    /// Keep messages logged before `end_ns`.
    pub fn end_ns(mut self, end_ns: u64) -> Self {
        self.end_ns = Some(end_ns);
        self
    }

    fn in_range(&self, t: u64) -> bool {
        self.start_ns.is_none_or(|s| t >= s) && self.end_ns.is_none_or(|e| t < e)
    }
}

/// One message, borrowed from the stream until its next call.
#[derive(Debug, Clone, Copy)]
pub struct Message<'a> {
    /// Its channel.
    pub channel: &'a Channel,
    /// Sequence number (0 when the writer does not set it).
    pub sequence: u32,
    /// Log (receive) time.
    pub log_time_ns: u64,
    /// Publish time.
    pub publish_time_ns: u64,
    /// The serialized message.
    pub data: &'a [u8],
}

/// Counts of a stream so far.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct StreamStats {
    /// Messages handed out.
    pub messages: u64,
    /// Chunks decompressed.
    pub chunks_read: u64,
    /// Chunks skipped by the filter, unread.
    pub chunks_skipped: u64,
    /// What was unreadable.
    pub lost: Lost,
}

#[derive(Clone, Copy)]
struct Entry {
    log_time: u64,
    off: u32,
    len: u32,
    channel: u32,
}

struct Loaded {
    buf: Vec<u8>,
    start: usize,
    entries: Vec<Entry>,
    cur: usize,
}

struct Loose {
    scanner: Scanner,
    head: Option<(u64, u64, u32, u32)>, // log, publish, sequence, channel
    data: Vec<u8>,
    done: bool,
}

struct FileStream {
    file: McapFile,
    /// File channel id to log channel, [`NO_CHANNEL`] or [`FILTERED`].
    accept: Vec<u32>,
    /// Indexes into the summary's chunks, by start time.
    plan: Vec<usize>,
    next_plan: usize,
    active: Vec<Loaded>,
    loose: Option<Loose>,
    unknown: BTreeMap<u16, (u64, u64)>,
}

#[derive(Clone, Copy)]
enum Last {
    None,
    Chunk(usize),
    Loose,
}

/// The message stream of [`Log::messages`]: call [`Messages::next`] in a
/// `while let` loop.
pub struct Messages<'log> {
    log: &'log Log,
    filter: MessageFilter,
    /// Per log channel: wanted.
    wanted: Vec<bool>,
    next_file: usize,
    cur: Option<FileStream>,
    last: Last,
    raw: Vec<u8>,
    spare: Vec<u8>,
    pool: Vec<Vec<u8>>,
    decompressor: Decompressor,
    stats: StreamStats,
    issues: Vec<IngestError>,
}

impl<'log> Messages<'log> {
    pub(crate) fn new(log: &'log Log, filter: &MessageFilter) -> Result<Self> {
        let mut wanted = vec![filter.topics.is_empty(); log.channels.len()];
        let mut missing = Vec::new();
        for t in &filter.topics {
            let mut found = false;
            for c in log.channels.iter().filter(|c| &c.topic == t) {
                wanted[c.id] = true;
                found = true;
            }
            if !found && !missing.contains(t) {
                missing.push(t.clone());
            }
        }
        if !missing.is_empty() {
            return Err(IngestError::UnknownTopics {
                missing,
                available: log.topics(),
            });
        }
        Ok(Messages {
            log,
            filter: filter.clone(),
            wanted,
            next_file: 0,
            cur: None,
            last: Last::None,
            raw: Vec::new(),
            spare: Vec::new(),
            pool: Vec::new(),
            decompressor: Decompressor::new(),
            stats: StreamStats::default(),
            issues: Vec::new(),
        })
    }

    /// Counts so far.
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Issues met since the last call (corrupt chunks, unknown channels).
    pub fn take_issues(&mut self) -> Vec<IngestError> {
        std::mem::take(&mut self.issues)
    }

    /// The next message, `None` at the end. `Err` only for I/O errors.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Result<Message<'_>>> {
        match self.advance() {
            Ok(true) => {}
            Ok(false) => return None,
            Err(e) => {
                self.cur = None;
                self.next_file = self.log.files.len();
                return Some(Err(e));
            }
        }
        self.stats.messages += 1;
        let fs = self.cur.as_ref()?;
        let (log_time_ns, publish_time_ns, sequence, channel, data) = match self.last {
            Last::Chunk(i) => {
                let l = &fs.active[i];
                let e = l.entries[l.cur];
                let body =
                    &l.buf[l.start + e.off as usize..l.start + e.off as usize + e.len as usize];
                let (h, data) = records::message(body)?;
                (h.log_time, h.publish_time, h.sequence, e.channel, data)
            }
            Last::Loose => {
                let lo = fs.loose.as_ref()?;
                let (t, p, s, c) = lo.head?;
                (t, p, s, c, &lo.data[..])
            }
            Last::None => return None,
        };
        let channel = &self.log.channels[channel as usize];
        Some(Ok(Message {
            channel,
            sequence,
            log_time_ns,
            publish_time_ns,
            data,
        }))
    }

    /// Move to the next message; false at the end.
    fn advance(&mut self) -> Result<bool> {
        if let Some(fs) = self.cur.as_mut() {
            match self.last {
                Last::Chunk(i) => {
                    let l = &mut fs.active[i];
                    l.cur += 1;
                    if l.cur == l.entries.len() {
                        let l = fs.active.remove(i);
                        self.pool.push(l.buf);
                    }
                }
                Last::Loose => {
                    if let Some(lo) = fs.loose.as_mut() {
                        lo.head = None;
                    }
                }
                Last::None => {}
            }
        }
        self.last = Last::None;
        loop {
            if self.cur.is_none() {
                if self.next_file >= self.log.files.len() {
                    return Ok(false);
                }
                let fi = self.next_file;
                self.next_file += 1;
                self.cur = Some(self.open_file(fi)?);
            }
            let log = self.log;
            let summary = &log.files[self.next_file - 1];
            let Some(fs) = self.cur.as_mut() else {
                continue;
            };
            if let Some(lo) = fs.loose.as_mut() {
                if lo.head.is_none() && !lo.done {
                    let (lost, issues) = (&mut self.stats.lost, &mut self.issues);
                    pull_loose(lo, &fs.accept, &self.filter, &mut fs.unknown, lost, issues)?;
                }
            }
            let mut best: Option<(u64, Last)> = None;
            for (i, l) in fs.active.iter().enumerate() {
                let t = l.entries[l.cur].log_time;
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, Last::Chunk(i)));
                }
            }
            if let Some((t, _, _, _)) = fs.loose.as_ref().and_then(|l| l.head) {
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, Last::Loose));
                }
            }
            if let Some(&ci) = fs.plan.get(fs.next_plan) {
                let c = &summary.chunks[ci];
                if best.is_none_or(|(b, _)| c.message_start_time <= b) {
                    fs.next_plan += 1;
                    if self.spare.capacity() == 0 {
                        self.spare = self.pool.pop().unwrap_or_default();
                    }
                    let loaded = load_chunk(
                        fs,
                        summary,
                        c,
                        &self.filter,
                        &self.wanted,
                        &mut self.raw,
                        &mut self.spare,
                        &mut self.decompressor,
                        log.options.verify_crcs,
                        log.options.max_record_bytes,
                        &mut self.stats,
                        &mut self.issues,
                    )?;
                    if let Some(l) = loaded {
                        fs.active.push(l);
                    }
                    continue;
                }
            }
            match best {
                Some((_, src)) => {
                    self.last = src;
                    return Ok(true);
                }
                None => {
                    let fs = self.cur.take();
                    if let Some(fs) = fs {
                        for (channel, (offset, count)) in fs.unknown {
                            self.stats.lost.messages += count;
                            self.issues.push(IngestError::UnknownChannel {
                                path: summary.path.clone(),
                                offset,
                                channel,
                                count,
                            });
                        }
                        for l in fs.active {
                            self.pool.push(l.buf);
                        }
                    }
                }
            }
        }
    }

    fn open_file(&self, fi: usize) -> Result<FileStream> {
        let s = &self.log.files[fi];
        let file = McapFile::open(&s.path)?;
        let accept = self.log.channel_maps[fi]
            .iter()
            .map(|&c| {
                if c == NO_CHANNEL || self.wanted[c as usize] {
                    c
                } else {
                    FILTERED
                }
            })
            .collect::<Vec<_>>();
        let mut plan: Vec<usize> = (0..s.chunks.len()).collect();
        plan.sort_by_key(|&i| {
            (
                s.chunks[i].message_start_time,
                s.chunks[i].chunk_start_offset,
            )
        });
        let loose = if s.loose_messages == Some(0) {
            None
        } else {
            let opts = ScanOptions {
                decode_chunks: true,
                verify_crcs: self.log.options.verify_crcs,
                max_record_bytes: self.log.options.max_record_bytes,
                skip: skip_ranges(&s.chunks, &s.bad_chunks),
                stop_at: Some(s.data_end),
                messages_only: true,
            };
            Some(Loose {
                scanner: Scanner::new(McapFile::open(&s.path)?, opts),
                head: None,
                data: Vec::new(),
                done: false,
            })
        };
        Ok(FileStream {
            file,
            accept,
            plan,
            next_plan: 0,
            active: Vec::new(),
            loose,
            unknown: BTreeMap::new(),
        })
    }
}

/// Byte ranges of the indexed chunks and their message indexes, merged.
fn skip_ranges(chunks: &[ChunkIndex], bad: &[(u64, u64)]) -> Vec<(u64, u64)> {
    let mut r: Vec<(u64, u64)> = Vec::with_capacity(chunks.len() * 2 + bad.len());
    r.extend(bad.iter().map(|&(o, l)| (o, o.saturating_add(l))));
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

/// The next message of the scan for messages outside the indexed chunks
/// (loose messages, and those of chunks the index does not list, in file
/// order).
fn pull_loose(
    lo: &mut Loose,
    accept: &[u32],
    filter: &MessageFilter,
    unknown: &mut BTreeMap<u16, (u64, u64)>,
    lost: &mut Lost,
    issues: &mut Vec<IngestError>,
) -> Result<()> {
    while let Some(ev) = lo.scanner.next_event() {
        match ev? {
            Event::Message {
                header,
                data,
                offset,
                ..
            } => {
                let c = accept
                    .get(header.channel_id as usize)
                    .copied()
                    .unwrap_or(NO_CHANNEL);
                if c == NO_CHANNEL {
                    unknown.entry(header.channel_id).or_insert((offset, 0)).1 += 1;
                    continue;
                }
                if c == FILTERED || !filter.in_range(header.log_time) {
                    continue;
                }
                lo.data.clear();
                lo.data.extend_from_slice(data);
                lo.head = Some((header.log_time, header.publish_time, header.sequence, c));
                return Ok(());
            }
            Event::BadChunk { error, messages } => {
                issues.push(error);
                lost.chunks += 1;
                match messages {
                    Some(n) => lost.messages += n,
                    None => lost.chunks_uncounted += 1,
                }
            }
            _ => {}
        }
    }
    lo.done = true;
    Ok(())
}

/// Read, check and index one chunk; `None` when it is skipped, empty after
/// filtering, or corrupt (then counted as lost, with an issue).
#[allow(clippy::too_many_arguments)]
fn load_chunk(
    fs: &mut FileStream,
    summary: &FileSummary,
    c: &ChunkIndex,
    filter: &MessageFilter,
    wanted: &[bool],
    raw: &mut Vec<u8>,
    buf: &mut Vec<u8>,
    decompressor: &mut Decompressor,
    verify_crcs: bool,
    limit: u64,
    stats: &mut StreamStats,
    issues: &mut Vec<IngestError>,
) -> Result<Option<Loaded>> {
    let out_of_range = filter.end_ns.is_some_and(|e| c.message_start_time >= e)
        || filter.start_ns.is_some_and(|s| c.message_end_time < s);
    let no_topic = !c.message_index_offsets.is_empty()
        && c.message_index_offsets.keys().all(|&id| {
            let a = fs.accept.get(id as usize).copied().unwrap_or(NO_CHANNEL);
            a == FILTERED || a == NO_CHANNEL
        });
    if out_of_range || no_topic {
        stats.chunks_skipped += 1;
        return Ok(None);
    }
    let path = &summary.path;
    let offset = c.chunk_start_offset;
    let bad = |reason: String| IngestError::BadChunk {
        path: path.clone(),
        offset,
        reason,
    };
    let fault = |f: ChunkFault| match f {
        ChunkFault::UnknownCompression(compression) => IngestError::UnknownCompression {
            path: path.clone(),
            offset,
            compression,
        },
        ChunkFault::Bad(reason) => IngestError::BadChunk {
            path: path.clone(),
            offset,
            reason,
        },
        ChunkFault::Crc { expected, actual } => IngestError::ChunkCrc {
            path: path.clone(),
            offset,
            expected,
            actual,
        },
    };
    let read = match fs.file.read_record_at(offset, limit, raw) {
        Ok(op::CHUNK) => Ok(()),
        Ok(other) => Err(bad(format!(
            "the chunk index points to a {} record",
            super::error::opcode_name(other)
        ))),
        Err(e @ (IngestError::Truncated { .. } | IngestError::RecordTooLarge { .. })) => Err(e),
        Err(e) => return Err(e),
    };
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
            lose(fs, summary, c, filter, wanted, None, stats, issues, e)?;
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
        lose(fs, summary, c, filter, wanted, None, stats, issues, e)?;
        return Ok(None);
    }
    if verify_crcs {
        if let Err(f) = chunk::check_crc(&header, data) {
            lose(
                fs,
                summary,
                c,
                filter,
                wanted,
                Some(data),
                stats,
                issues,
                fault(f),
            )?;
            return Ok(None);
        }
    }
    let mut entries = Vec::new();
    let mut sorted = true;
    let mut last_t = 0u64;
    let mut framing = None;
    for rec in RecordIter::new(data) {
        let (at, opcode, body) = match rec {
            Ok(r) => r,
            Err(e) => {
                framing = Some(e);
                break;
            }
        };
        if opcode != op::MESSAGE {
            continue;
        }
        if body.len() < MESSAGE_HEADER {
            framing = Some(format!(
                "message record at byte {at} of the chunk is too short"
            ));
            break;
        }
        let id = u16::from_le_bytes([body[0], body[1]]);
        let mut t = [0u8; 8];
        t.copy_from_slice(&body[6..14]);
        let log_time = u64::from_le_bytes(t);
        let ch = fs.accept.get(id as usize).copied().unwrap_or(NO_CHANNEL);
        if ch == NO_CHANNEL {
            fs.unknown.entry(id).or_insert((offset, 0)).1 += 1;
            continue;
        }
        if ch == FILTERED || !filter.in_range(log_time) {
            continue;
        }
        sorted &= log_time >= last_t;
        last_t = log_time;
        entries.push(Entry {
            log_time,
            off: (at + records::RECORD_PREFIX) as u32,
            len: body.len() as u32,
            channel: ch,
        });
    }
    if let Some(reason) = framing {
        lose(
            fs,
            summary,
            c,
            filter,
            wanted,
            Some(data),
            stats,
            issues,
            bad(reason),
        )?;
        return Ok(None);
    }
    stats.chunks_read += 1;
    if entries.is_empty() {
        return Ok(None);
    }
    if !sorted {
        entries.sort_by_key(|e| e.log_time);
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

/// Count a corrupt chunk's selected messages (from its message indexes,
/// else from its records) as lost, and record the issue.
#[allow(clippy::too_many_arguments)]
fn lose(
    fs: &mut FileStream,
    summary: &FileSummary,
    c: &ChunkIndex,
    filter: &MessageFilter,
    wanted: &[bool],
    data: Option<&[u8]>,
    stats: &mut StreamStats,
    issues: &mut Vec<IngestError>,
    error: IngestError,
) -> Result<()> {
    issues.push(error);
    stats.lost.chunks += 1;
    let keep_channel = |accept: &[u32], id: u16| {
        let a = accept.get(id as usize).copied().unwrap_or(NO_CHANNEL);
        a != NO_CHANNEL && a != FILTERED && wanted.get(a as usize).copied().unwrap_or(false)
    };
    let mut counted = None;
    if !c.message_index_offsets.is_empty() {
        let mut n = 0u64;
        let mut body = Vec::new();
        let mut ok = true;
        for (&id, &off) in &c.message_index_offsets {
            if !keep_channel(&fs.accept, id) {
                continue;
            }
            match fs.file.read_record_at(off, summary.size_bytes, &mut body) {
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
            let accept = &fs.accept;
            counted = Some(chunk::count_messages_lenient(data, |id, t| {
                keep_channel(accept, id) && filter.in_range(t)
            }));
        }
    }
    match counted {
        Some(n) => stats.lost.messages += n,
        None => stats.lost.chunks_uncounted += 1,
    }
    Ok(())
}
