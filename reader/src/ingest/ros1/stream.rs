//! A bag's messages in log-time order ([`RawStream`]): chunks are taken in
//! order of their start time and one is loaded only when its start time is
//! not after the next message to hand out, so overlapping chunks come out
//! merged and memory stays at the chunks that overlap at once (one, in a
//! bag written in order). A loaded chunk's selected messages are sorted by
//! (time, position) when they are out of order. Chunks with none of the
//! wanted channels (by their index data records) or outside the time range
//! are skipped unread; buffers are reused from chunk to chunk.

use std::collections::BTreeMap;

use mcap::records::ChunkIndex;

use super::chunk::Compression;
use super::chunk::{self as rchunk, Item};
use super::conns::{issue_channel, ConnMap};
use super::read::{read_data, read_head, Fault};
use super::records::{self, OP_CHUNK, OP_INDEX_DATA};
use crate::ingest::contract::NO_CHANNEL;
use crate::ingest::contract::{selected, FILTERED};
use crate::ingest::contract::{MessageFilter, StreamStats};
use crate::ingest::contract::{RawMessage, RawStream};
use crate::ingest::error::{IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::FileSummary;

/// How `read_chunk` starts the reason for a compression it does not know
/// (then reported as [`IngestError::UnknownCompression`]).
const UNKNOWN: &str = "unknown compression `";

/// One selected message of a loaded chunk.
#[derive(Clone, Copy)]
struct Entry {
    time_ns: u64,
    off: u32,
    len: u32,
    channel: u16,
}

/// A chunk's records and its selected messages, in log-time order.
struct Loaded {
    buf: Vec<u8>,
    entries: Vec<Entry>,
    cur: usize,
    /// Load order: ties in time go to the chunk loaded first.
    seq: u64,
}

/// The stream of one bag.
pub(super) struct Ros1Stream<'s> {
    summary: &'s FileSummary,
    file: BagFile,
    conns: ConnMap,
    limit: u64,
    /// The chunks by (start time, offset).
    plan: Vec<&'s ChunkIndex>,
    next_plan: usize,
    active: Vec<Loaded>,
    /// The active chunk of the current message.
    cur: Option<usize>,
    loads: u64,
    /// Spare buffers: records, entries.
    pool: Vec<Vec<u8>>,
    entry_pool: Vec<Vec<Entry>>,
    raw: Vec<u8>,
    header: Vec<u8>,
    /// Messages of connections without a channel: first chunk offset, count.
    unknown: BTreeMap<u16, (u64, u64)>,
    done: bool,
}

impl<'s> Ros1Stream<'s> {
    pub(super) fn open(summary: &'s FileSummary, opts: &ReadOptions) -> Result<Self> {
        let mut plan: Vec<&ChunkIndex> = summary.chunks.iter().collect();
        plan.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        Ok(Ros1Stream {
            summary,
            file: summary.open_file()?,
            conns: ConnMap::of(summary),
            limit: opts.max_record_bytes,
            plan,
            next_plan: 0,
            active: Vec::new(),
            cur: None,
            loads: 0,
            pool: Vec::new(),
            entry_pool: Vec::new(),
            raw: Vec::new(),
            header: Vec::new(),
            unknown: BTreeMap::new(),
            done: false,
        })
    }

    fn recycle(&mut self, l: Loaded) {
        self.pool.push(l.buf);
        let mut e = l.entries;
        e.clear();
        self.entry_pool.push(e);
    }

    /// Read, check and index the chunk of `c` (or skip it).
    fn load(
        &mut self,
        c: &ChunkIndex,
        filter: &MessageFilter,
        accept: &[u32],
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<()> {
        let out_of_range = filter.end_ns.is_some_and(|e| c.message_start_time >= e)
            || filter.start_ns.is_some_and(|s| c.message_end_time < s);
        let no_channel = !c.message_index_offsets.is_empty()
            && !c
                .message_index_offsets
                .keys()
                .any(|&id| selected(accept, id));
        if out_of_range || no_channel {
            stats.chunks_skipped += 1;
            return Ok(());
        }
        let mut out = self.pool.pop().unwrap_or_default();
        let mut entries = self.entry_pool.pop().unwrap_or_default();
        let mut unknown: BTreeMap<u16, u64> = BTreeMap::new();
        let res = self.read_chunk(c, &mut out)?.and_then(|in_out| {
            let records = if in_out { &out[..] } else { &self.raw[..] };
            let conns = &self.conns;
            let mut sorted = true;
            let mut last = 0u64;
            rchunk::walk(records, |item| {
                let Item::Message(m) = item else { return };
                let ch = conns.get(m.conn);
                let a = ch.map_or(NO_CHANNEL, |id| {
                    accept.get(id as usize).copied().unwrap_or(NO_CHANNEL)
                });
                if a == NO_CHANNEL {
                    let key = ch.unwrap_or_else(|| issue_channel(m.conn));
                    *unknown.entry(key).or_insert(0) += 1;
                    return;
                }
                if a == FILTERED || !filter.in_range(m.time_ns) {
                    return;
                }
                sorted &= m.time_ns >= last;
                last = m.time_ns;
                entries.push(Entry {
                    time_ns: m.time_ns,
                    off: m.off,
                    len: m.len,
                    channel: ch.unwrap_or(0),
                });
            })?;
            Ok((in_out, sorted))
        });
        let (in_out, sorted) = match res {
            Ok(v) => v,
            Err(reason) => {
                self.lose(c, filter, accept, stats, issues, reason)?;
                entries.clear();
                self.pool.push(out);
                self.entry_pool.push(entries);
                return Ok(());
            }
        };
        stats.chunks_read += 1;
        for (key, n) in unknown {
            self.unknown
                .entry(key)
                .or_insert((c.chunk_start_offset, 0))
                .1 += n;
        }
        if entries.is_empty() {
            self.pool.push(out);
            self.entry_pool.push(entries);
            return Ok(());
        }
        if !sorted {
            // Stable: equal times keep their order in the chunk.
            entries.sort_by_key(|e| e.time_ns);
        }
        let buf = if in_out {
            out
        } else {
            std::mem::replace(&mut self.raw, out)
        };
        self.loads += 1;
        self.active.push(Loaded {
            buf,
            entries,
            cur: 0,
            seq: self.loads,
        });
        Ok(())
    }

    /// Read the chunk record of `c` and decompress it (into `out`: true,
    /// or left in `self.raw`: false); `Ok(Err)` says why it is unusable.
    fn read_chunk(
        &mut self,
        c: &ChunkIndex,
        out: &mut Vec<u8>,
    ) -> Result<std::result::Result<bool, String>> {
        let head = match read_head(
            &mut self.file,
            c.chunk_start_offset,
            self.limit,
            &mut self.header,
        )? {
            Ok(h) if h.op == OP_CHUNK => h,
            Ok(h) => {
                return Ok(Err(format!(
                    "the index points to a {} record",
                    crate::ingest::error::ros1_op_name(h.op)
                )))
            }
            Err(Fault::Cut(cut)) => return Ok(Err(format!("the file ends {cut}"))),
            Err(Fault::Bad { reason, .. }) => return Ok(Err(reason)),
        };
        let ch = match records::chunk_header(&self.header) {
            Ok(ch) => ch,
            Err(e) => return Ok(Err(format!("its header does not parse: {e}"))),
        };
        let Some(compression) = Compression::parse(&ch.compression) else {
            return Ok(Err(format!("{UNKNOWN}{}`", ch.compression)));
        };
        if let Err(e) = read_data(&mut self.file, &head, self.limit, &mut self.raw)? {
            return Ok(Err(e));
        }
        Ok(rchunk::decompress(
            compression,
            &self.raw,
            ch.size,
            self.limit,
            out,
        ))
    }

    /// Report a corrupt chunk and count its selected messages as lost,
    /// from its index data records when they can be read.
    fn lose(
        &mut self,
        c: &ChunkIndex,
        filter: &MessageFilter,
        accept: &[u32],
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
        reason: String,
    ) -> Result<()> {
        issues.push(if let Some(compression) = reason.strip_prefix(UNKNOWN) {
            IngestError::UnknownCompression {
                path: self.summary.path.clone(),
                offset: c.chunk_start_offset,
                compression: compression.trim_end_matches('`').to_owned(),
            }
        } else {
            IngestError::BadChunk {
                path: self.summary.path.clone(),
                offset: c.chunk_start_offset,
                reason,
            }
        });
        stats.lost.chunks += 1;
        if c.message_index_offsets.is_empty() {
            stats.lost.chunks_uncounted += 1;
            return Ok(());
        }
        let mut n = 0u64;
        for (&id, &off) in &c.message_index_offsets {
            if !selected(accept, id) {
                continue;
            }
            let counted = match read_head(&mut self.file, off, self.limit, &mut self.header)? {
                Ok(h) if h.op == OP_INDEX_DATA => {
                    match read_data(&mut self.file, &h, self.limit, &mut self.raw)? {
                        Ok(()) => Some(
                            records::index_times(&self.raw)
                                .filter(|&t| filter.in_range(t))
                                .count(),
                        ),
                        Err(_) => None,
                    }
                }
                _ => None,
            };
            match counted {
                Some(k) => n += k as u64,
                None => {
                    stats.lost.chunks_uncounted += 1;
                    return Ok(());
                }
            }
        }
        stats.lost.messages += n;
        Ok(())
    }
}

impl RawStream for Ros1Stream<'_> {
    fn advance(
        &mut self,
        filter: &MessageFilter,
        accept: &[u32],
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<bool> {
        if let Some(i) = self.cur.take() {
            if let Some(l) = self.active.get_mut(i) {
                l.cur += 1;
                if l.cur >= l.entries.len() {
                    let l = self.active.swap_remove(i);
                    self.recycle(l);
                }
            }
        }
        if self.done {
            return Ok(false);
        }
        loop {
            let mut best: Option<(u64, u64, usize)> = None;
            for (i, l) in self.active.iter().enumerate() {
                let Some(e) = l.entries.get(l.cur) else {
                    continue;
                };
                if best.is_none_or(|b| (e.time_ns, l.seq) < (b.0, b.1)) {
                    best = Some((e.time_ns, l.seq, i));
                }
            }
            if let Some(&c) = self.plan.get(self.next_plan) {
                if best.is_none_or(|b| c.message_start_time <= b.0) {
                    self.next_plan += 1;
                    self.load(c, filter, accept, stats, issues)?;
                    continue;
                }
            }
            match best {
                Some((_, _, i)) => {
                    self.cur = Some(i);
                    return Ok(true);
                }
                None => {
                    self.done = true;
                    for (channel, (offset, count)) in std::mem::take(&mut self.unknown) {
                        stats.lost.messages += count;
                        issues.push(IngestError::UnknownChannel {
                            path: self.summary.path.clone(),
                            offset,
                            channel,
                            count,
                        });
                    }
                    return Ok(false);
                }
            }
        }
    }

    fn current(&self) -> RawMessage<'_> {
        let (channel, log_time_ns, data) = self
            .cur
            .and_then(|i| self.active.get(i))
            .and_then(|l| {
                let e = l.entries.get(l.cur)?;
                let at = e.off as usize;
                let data = l.buf.get(at..at.checked_add(e.len as usize)?)?;
                Some((e.channel, e.time_ns, data))
            })
            .unwrap_or((0, 0, &[]));
        RawMessage {
            channel,
            log_time_ns,
            publish_time_ns: log_time_ns,
            sequence: 0,
            data,
            size: data.len() as u64,
        }
    }
}
