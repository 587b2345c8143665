//! A bag's summary from a linear scan of its records (like `rosbag
//! reindex`), for bags without a usable index: every chunk is read and
//! walked (messages counted per connection, connection records collected,
//! its time range found), the index data records after it give where they
//! are (and, after a corrupt chunk, how many messages it held), and the
//! connection and chunk info records of an index are used where present.
//! A damaged record is an issue and the scan goes on at the next record
//! found ([`super::read::resync`]); a file that ends inside a record, or
//! without its index, is [`FileSummary::truncation`].

use std::collections::BTreeMap;

use mcap::records::ChunkIndex;

use super::chunk::Compression;
use super::chunk::{self as rchunk, Item};
use super::conns::{issue_channel, Connections};
use super::read::{read_data, read_head, resync, Fault, Head};
use super::records::{self, OP_BAG_HEADER, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION, OP_INDEX_DATA};
use crate::ingest::error::{Cut, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::format::Format;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::{FileSummary, SummarySource};

/// What the index data records met next belong to.
enum After {
    Nothing,
    /// The intact chunk `chunks[i]`.
    Chunk(usize),
    /// A corrupt chunk (at this offset) whose messages are not counted yet.
    BadUncounted(u64),
    /// A corrupt chunk counted from its index data records.
    BadCounted,
    /// A record (at this offset) too damaged to tell what it was: index
    /// data records after it make it a lost chunk.
    Damaged(u64),
}

/// A chunk found intact, with its index data records by connection.
struct Found {
    index: ChunkIndex,
    offsets: BTreeMap<u32, u64>,
    /// The connections with messages in it.
    conns: Vec<u32>,
}

struct Scan<'f> {
    file: &'f mut BagFile,
    s: FileSummary,
    limit: u64,
    conns: Connections,
    chunks: Vec<Found>,
    /// Messages per connection: count, offset of the first chunk holding one.
    counts: BTreeMap<u32, (u64, u64)>,
    /// Per connection: first and last message time (ns).
    times: BTreeMap<u32, (u64, u64)>,
    /// Chunk infos met (in an index), by chunk offset: messages.
    info_counts: BTreeMap<u64, u64>,
    /// Corrupt chunks whose messages no index data record counted.
    uncounted: Vec<u64>,
    /// Damaged records not known to be chunks (a chunk info may say so).
    damaged: Vec<u64>,
    /// Whether connection or chunk info records were met outside chunks:
    /// the bag has an index, if not one the bag header points to.
    saw_index: bool,
    after: After,
    header: Vec<u8>,
    data: Vec<u8>,
    out: Vec<u8>,
}

/// Scan the bag from `first` (the record after the bag header); `indexed`
/// says whether the bag header points to an index inside the file.
pub(super) fn scan(
    file: &mut BagFile,
    first: u64,
    indexed: bool,
    issues: Vec<IngestError>,
    opts: &ReadOptions,
) -> Result<FileSummary> {
    let mut s = FileSummary::new(file.path(), file.len(), Format::Ros1, SummarySource::Scan);
    s.header = super::records::header_record();
    s.issues = issues;
    let mut sc = Scan {
        file,
        s,
        limit: opts.max_record_bytes,
        conns: Connections::default(),
        chunks: Vec::new(),
        counts: BTreeMap::new(),
        times: BTreeMap::new(),
        info_counts: BTreeMap::new(),
        uncounted: Vec::new(),
        damaged: Vec::new(),
        saw_index: false,
        after: After::Nothing,
        header: Vec::new(),
        data: Vec::new(),
        out: Vec::new(),
    };
    let end = sc.walk(first)?;
    let cut_short = sc.s.truncation.is_some();
    if !cut_short && !indexed && !sc.saw_index {
        sc.s.truncation = Some(Cut::Ros1Index { offset: end });
    }
    sc.s.data_end = end;
    sc.finish()
}

impl Scan<'_> {
    /// Walk the records from `pos` to the end; returns where reading stopped.
    fn walk(&mut self, mut pos: u64) -> Result<u64> {
        let len = self.file.len();
        while pos < len {
            let head = match read_head(self.file, pos, self.limit, &mut self.header)? {
                Ok(h) => h,
                Err(Fault::Bad { op, reason, end }) => {
                    self.after = After::Nothing;
                    match end {
                        Some(e) => {
                            self.issue(pos, op, format!("{reason}; skipped"));
                            pos = e;
                        }
                        None => match self.skip_damage(pos, op, reason)? {
                            Some(next) => {
                                self.damaged(pos);
                                pos = next;
                            }
                            None => return Ok(pos),
                        },
                    }
                    continue;
                }
                Err(Fault::Cut(cut)) => {
                    // A damaged length, or the end of a cut-off file.
                    self.after = After::Nothing;
                    match resync(self.file, pos + 1, self.limit)? {
                        Some(next) => {
                            let what = format!("its lengths run past the end of the file ({cut}); the next record found is at offset {next}");
                            let op = match cut {
                                Cut::Ros1Record { op: Some(op), .. } => op,
                                _ => 0,
                            };
                            self.issue(pos, op, what);
                            self.damaged(pos);
                            pos = next;
                        }
                        None => {
                            self.s.truncation = Some(cut);
                            return Ok(pos);
                        }
                    }
                    continue;
                }
            };
            self.record(&head)?;
            pos = head.end();
        }
        Ok(pos)
    }

    /// Report damage at `pos` and find the next record; `None` when there
    /// is none (the rest of the file is lost).
    fn skip_damage(&mut self, pos: u64, op: u8, reason: String) -> Result<Option<u64>> {
        let next = resync(self.file, pos + 1, self.limit)?;
        let then = match next {
            Some(n) => format!("the next record found is at offset {n}"),
            None => format!(
                "no record found after it: the last {} bytes are not read",
                self.file.len() - pos
            ),
        };
        self.issue(pos, op, format!("{reason}; {then}"));
        Ok(next)
    }

    /// The record at `at` was skipped without its lengths.
    fn damaged(&mut self, at: u64) {
        self.damaged.push(at);
        self.after = After::Damaged(at);
    }

    fn issue(&mut self, offset: u64, op: u8, reason: String) {
        self.s.issues.push(IngestError::BadRos1Record {
            path: self.s.path.clone(),
            offset,
            op,
            reason,
        });
    }

    fn record(&mut self, head: &Head) -> Result<()> {
        let keep_after = head.op == OP_INDEX_DATA;
        if !keep_after {
            self.after = After::Nothing;
        }
        match head.op {
            OP_CHUNK => self.chunk(head)?,
            OP_INDEX_DATA => self.index_data(head),
            OP_CONNECTION => {
                self.saw_index = true;
                if let Err(e) = read_data(self.file, head, self.limit, &mut self.data)? {
                    self.issue(head.offset, head.op, e);
                } else {
                    match records::connection(&self.header, &self.data) {
                        Ok(c) => self.conns.add(c),
                        Err(e) => self.issue(head.offset, head.op, e),
                    }
                }
            }
            OP_CHUNK_INFO => {
                self.saw_index = true;
                let ok = read_data(self.file, head, self.limit, &mut self.data)?.is_ok();
                if let Some(info) = ok
                    .then(|| records::chunk_info(&self.header, &self.data).ok())
                    .flatten()
                {
                    let n = info.counts.iter().map(|c| u64::from(c.1)).sum();
                    self.info_counts.insert(info.chunk_pos, n);
                }
            }
            OP_BAG_HEADER => {}
            other => self.issue(
                head.offset,
                other,
                "not a record of a bag's top level (format 2.0); skipped".into(),
            ),
        }
        Ok(())
    }

    fn index_data(&mut self, head: &Head) {
        let Ok((conn, count)) = records::index_data_header(&self.header) else {
            self.issue(
                head.offset,
                head.op,
                "its header does not parse; skipped".into(),
            );
            return;
        };
        match self.after {
            After::Chunk(i) => {
                if let Some(c) = self.chunks.get_mut(i) {
                    c.offsets.insert(conn, head.offset);
                    c.index.message_index_length += head.end() - head.offset;
                }
            }
            After::BadUncounted(at) => {
                self.s.lost.messages += u64::from(count);
                self.uncounted.retain(|&u| u != at);
                self.after = After::BadCounted;
            }
            After::BadCounted => self.s.lost.messages += u64::from(count),
            After::Damaged(at) => {
                self.damaged.retain(|&d| d != at);
                self.s.lost.chunks += 1;
                self.s.lost.messages += u64::from(count);
                self.after = After::BadCounted;
            }
            After::Nothing => {}
        }
    }

    fn chunk(&mut self, head: &Head) -> Result<()> {
        let at = head.offset;
        match self.read_chunk(head)? {
            Ok(found) => {
                self.chunks.push(found);
                self.after = After::Chunk(self.chunks.len() - 1);
            }
            Err(reason) => {
                self.s.issues.push(IngestError::BadChunk {
                    path: self.s.path.clone(),
                    offset: at,
                    reason,
                });
                self.s.lost.chunks += 1;
                self.s.bad_chunks.push((at, head.end() - at));
                self.uncounted.push(at);
                self.after = After::BadUncounted(at);
            }
        }
        Ok(())
    }

    /// Read, decompress and walk one chunk; its counts are added only when
    /// the whole chunk reads.
    fn read_chunk(&mut self, head: &Head) -> Result<std::result::Result<Found, String>> {
        let ch = match records::chunk_header(&self.header) {
            Ok(c) => c,
            Err(e) => return Ok(Err(format!("its header does not parse: {e}"))),
        };
        let Some(compression) = Compression::parse(&ch.compression) else {
            return Ok(Err(format!("unknown compression `{}`", ch.compression)));
        };
        if let Err(e) = read_data(self.file, head, self.limit, &mut self.data)? {
            return Ok(Err(e));
        }
        let in_out =
            match rchunk::decompress(compression, &self.data, ch.size, self.limit, &mut self.out) {
                Ok(b) => b,
                Err(e) => return Ok(Err(e)),
            };
        let records = if in_out {
            &self.out[..]
        } else {
            &self.data[..]
        };
        let mut msgs: BTreeMap<u32, (u64, u64, u64)> = BTreeMap::new();
        let mut conns = Vec::new();
        let walked = rchunk::walk(records, |item| match item {
            Item::Message(m) => {
                let e = msgs.entry(m.conn).or_insert((0, u64::MAX, 0));
                e.0 += 1;
                e.1 = e.1.min(m.time_ns);
                e.2 = e.2.max(m.time_ns);
            }
            Item::Connection(at, h, d) => {
                conns.push(records::connection(h, d).map_err(|e| (at, e)))
            }
        });
        if let Err(e) = walked {
            return Ok(Err(e));
        }
        // A connection record that frames but does not parse costs its
        // connection only (its messages are then on an unknown one).
        for c in conns {
            match c {
                Ok(c) => self.conns.add(c),
                Err((at, e)) => self.issue(
                    head.offset,
                    OP_CHUNK,
                    format!("connection record at byte {at} of the chunk: {e}; skipped"),
                ),
            }
        }
        let (mut start, mut end) = (u64::MAX, 0);
        for (&conn, &(n, t0, t1)) in &msgs {
            let e = self.counts.entry(conn).or_insert((0, head.offset));
            e.0 += n;
            let t = self.times.entry(conn).or_insert((u64::MAX, 0));
            *t = (t.0.min(t0), t.1.max(t1));
            start = start.min(t0);
            end = end.max(t1);
        }
        if msgs.is_empty() {
            start = 0;
        }
        Ok(Ok(Found {
            index: ChunkIndex {
                message_start_time: start,
                message_end_time: end,
                chunk_start_offset: head.offset,
                chunk_length: head.end() - head.offset,
                message_index_offsets: BTreeMap::new(),
                message_index_length: 0,
                compression: compression.mcap_name().to_owned(),
                compressed_size: u64::from(head.data_len),
                uncompressed_size: u64::from(ch.size),
            },
            offsets: BTreeMap::new(),
            conns: msgs.keys().copied().collect(),
        }))
    }

    /// Channels, counts, loss and unknown connections into the summary.
    fn finish(mut self) -> Result<FileSummary> {
        let map = std::mem::take(&mut self.conns).fill(&mut self.s)?;
        let s = &mut self.s;
        for at in &self.uncounted {
            match self.info_counts.get(at) {
                Some(&n) => s.lost.messages += n,
                None => s.lost.chunks_uncounted += 1,
            }
        }
        for at in &self.damaged {
            if let Some(&n) = self.info_counts.get(at) {
                s.lost.chunks += 1;
                s.lost.messages += n;
            }
        }
        let (mut start, mut end) = (u64::MAX, 0u64);
        for (&conn, &(n, first)) in &self.counts {
            match map.get(&conn) {
                Some(&id) => {
                    *s.statistics.channel_message_counts.entry(id).or_insert(0) += n;
                    s.statistics.message_count += n;
                    if let Some(&(t0, t1)) = self.times.get(&conn) {
                        start = start.min(t0);
                        end = end.max(t1);
                    }
                }
                None => {
                    s.lost.messages += n;
                    s.issues.push(IngestError::UnknownChannel {
                        path: s.path.clone(),
                        offset: first,
                        channel: issue_channel(conn),
                        count: n,
                    });
                }
            }
        }
        if s.statistics.message_count > 0 {
            s.statistics.message_start_time = start;
            s.statistics.message_end_time = end;
        }
        for f in self.chunks {
            let mut c = f.index;
            // Skipping by connection needs every connection's index data.
            if f.conns.iter().all(|k| f.offsets.contains_key(k)) {
                c.message_index_offsets = f
                    .offsets
                    .into_iter()
                    .filter_map(|(conn, off)| Some((*map.get(&conn)?, off)))
                    .collect();
            } else {
                c.message_index_length = 0;
            }
            s.chunks.push(c);
        }
        s.statistics.chunk_count = s.chunks.len() as u32;
        s.loose_messages = Some(0);
        Ok(self.s)
    }
}
