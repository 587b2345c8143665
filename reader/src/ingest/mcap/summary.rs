//! Reading one MCAP file's [`FileSummary`]: from its summary section
//! (footer, then the summary records, then metadata records through their
//! index: the data section is not read), or, when there is no usable
//! summary, from a linear scan that recovers what it can and says where it
//! stopped.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use mcap::records::{
    op, AttachmentIndex, ChunkIndex, Footer, MessageHeader, MetadataIndex, Statistics,
};

use super::records::{self, RecordIter, FOOTER_BODY, RECORD_PREFIX};
use super::scan::{self, ChunkSeen, Event, Finish, HeaderAt, ScanOptions, Scanner};
use crate::ingest::error::{Cut, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::format::Format;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::{FileSummary, Schema, SummarySource};

const MAGIC_LEN: u64 = 8;
/// Footer record plus end magic.
const TAIL: u64 = RECORD_PREFIX as u64 + FOOTER_BODY as u64 + MAGIC_LEN;

/// Read one MCAP file's summary: the index when it is usable, else a scan.
/// `file` is open and not empty; `head` is its first (up to 16) bytes.
pub(crate) fn summarize(mut file: BagFile, head: &[u8], opts: &ReadOptions) -> Result<FileSummary> {
    let len = file.len();
    let magic = &head[..len.min(MAGIC_LEN) as usize];
    if magic[..] != mcap::MAGIC[..magic.len()] {
        return Err(bad_magic(&mut file, magic));
    }
    if len < MAGIC_LEN {
        let mut s = FileSummary::empty(&file, SummarySource::Scan);
        s.truncation = Some(Cut::Magic);
        return Ok(s);
    }
    let (has_footer, note) = match read_index(&mut file, opts)? {
        Indexed::Summary(s) => return Ok(*s),
        Indexed::Scan { has_footer, note } => (has_footer, note),
    };
    let mut s = scan(file, opts)?;
    if let Some(n) = note {
        s.issues.insert(0, n);
    }
    if s.truncation.is_none() && !has_footer {
        s.truncation = Some(Cut::Summary { offset: s.data_end });
    }
    Ok(s)
}

/// The error for a file that starts with none of the magics read (MCAP,
/// ROS 1 bag, SQLite), naming what it looks like where that is known.
/// `recover`, which repairs MCAP only, says so for the other two.
pub(crate) fn bad_magic(file: &mut BagFile, first: &[u8]) -> IngestError {
    let mut head = vec![0u8; file.len().min(16) as usize];
    let sniffed = file
        .read_at(0, &mut head)
        .ok()
        .and_then(|_| Format::sniff(&head));
    let known = match sniffed {
        Some(Format::Sqlite3) => {
            ": a SQLite database (rosbag2's sqlite3 storage): recover repairs MCAP files only; `puma-analyze convert` writes it as MCAP"
        }
        Some(Format::Ros1) => {
            ": a ROS 1 bag: recover repairs MCAP files only; `puma-analyze convert` writes it as MCAP"
        }
        _ if first.starts_with(&[0x28, 0xB5, 0x2F, 0xFD]) => {
            ": zstd-compressed (a rosbag2 file-compressed split?); decompress it first"
        }
        _ => match file.path().extension().and_then(|e| e.to_str()) {
            Some("db3") => {
                ": named .db3, but no SQLite database either (one starts with `SQLite format 3`)"
            }
            Some("bag") => ": named .bag, but no ROS 1 bag either (one starts with `#ROSBAG V2.0`)",
            _ => "",
        },
    };
    let found = first
        .iter()
        .map(|b| format!("{b:02X}"))
        .collect::<Vec<_>>()
        .join(" ");
    IngestError::BadMagic {
        path: file.path().to_owned(),
        found,
        hint: known.to_owned(),
    }
}

enum Indexed {
    Summary(Box<FileSummary>),
    /// Scan instead, with the reason when the summary was there but bad.
    Scan {
        has_footer: bool,
        note: Option<IngestError>,
    },
}

impl Indexed {
    /// Scan instead, the summary not bad but not enough.
    fn scan(has_footer: bool) -> Self {
        Indexed::Scan {
            has_footer,
            note: None,
        }
    }

    /// Scan instead: the summary section of the file at `path` is bad.
    fn bad(path: &std::path::Path, reason: String) -> Self {
        Indexed::Scan {
            has_footer: true,
            note: Some(IngestError::BadSummary {
                path: path.to_owned(),
                reason,
            }),
        }
    }
}

/// What a file's summary section lists (besides what goes straight into
/// the summary being built).
struct Listed {
    stats: Option<Statistics>,
    metadata_indexes: Vec<MetadataIndex>,
}

fn read_index(file: &mut BagFile, opts: &ReadOptions) -> Result<Indexed> {
    let (footer, summary) = match read_summary_section(file, opts)? {
        Ok(found) => found,
        Err(instead) => return Ok(instead),
    };
    let path = file.path().to_owned();
    let mut s = FileSummary::empty(file, SummarySource::Index);
    s.data_end = footer.summary_start;
    let listed = match list_summary(&mut s, &summary, footer.summary_start) {
        Ok(listed) => listed,
        Err(reason) => return Ok(Indexed::bad(&path, reason)),
    };
    let Some(stats) = listed.stats else {
        // Counts are not in the index: scan for them.
        return Ok(Indexed::scan(true));
    };
    // Channels or schemas that live only in the chunks: scan to find them.
    let no_channel = stats
        .channel_message_counts
        .iter()
        .find(|(id, &n)| n > 0 && !s.channels.contains_key(id));
    let no_schema = s
        .channels
        .values()
        .find(|c| c.schema_id != 0 && !s.schemas.contains_key(&c.schema_id));
    if no_channel.is_some() || no_schema.is_some() {
        return Ok(Indexed::scan(true));
    }
    s.statistics = stats;
    let data_end = footer.summary_start;
    let before = s.chunks.len();
    s.chunks.retain(|c| {
        c.chunk_start_offset
            .checked_add(c.chunk_length)
            .is_some_and(|e| e <= data_end)
    });
    if s.chunks.len() != before {
        let reason = format!(
            "{} chunk index(es) point past the data section",
            before - s.chunks.len()
        );
        return Ok(Indexed::bad(&path, reason));
    }
    match scan::header_at(file, opts.max_record_bytes)? {
        HeaderAt::Header(h, _) => s.header = h,
        HeaderAt::Bad(e, _) | HeaderAt::Cut(e) => s.issues.push(e),
    }
    read_metadata(
        file,
        &mut s,
        &listed.metadata_indexes,
        opts.max_record_bytes,
    )?;
    s.check_schemas();
    Ok(Indexed::Summary(Box::new(s)))
}

/// The footer and the summary section's bytes, checked against the
/// footer's CRC; `Err` is what to do instead when they are missing or bad.
fn read_summary_section(
    file: &mut BagFile,
    opts: &ReadOptions,
) -> Result<std::result::Result<(Footer, Vec<u8>), Indexed>> {
    let len = file.len();
    if len < MAGIC_LEN + TAIL {
        return Ok(Err(Indexed::scan(false)));
    }
    let mut tail = [0u8; TAIL as usize];
    let footer_off = len - TAIL;
    file.read_at(footer_off, &mut tail)?;
    let footer_ok = tail[0] == op::FOOTER
        && tail[1..RECORD_PREFIX] == (FOOTER_BODY as u64).to_le_bytes()
        && tail[TAIL as usize - 8..] == *mcap::MAGIC;
    if !footer_ok {
        return Ok(Err(Indexed::scan(false)));
    }
    let bad = |reason: String| Ok(Err(Indexed::bad(file.path(), reason)));
    let footer = match records::footer(&tail[RECORD_PREFIX..RECORD_PREFIX + FOOTER_BODY]) {
        Ok(f) => f,
        Err(e) => return bad(e),
    };
    if footer.summary_start == 0 {
        return Ok(Err(Indexed::scan(true)));
    }
    if footer.summary_start < MAGIC_LEN || footer.summary_start > footer_off {
        return bad(format!(
            "summary start {} is outside the file's data (footer at {footer_off})",
            footer.summary_start
        ));
    }
    let summary_len = footer_off - footer.summary_start;
    if summary_len > opts.max_record_bytes {
        return bad(format!(
            "summary section of {summary_len} bytes is above the limit"
        ));
    }
    let mut summary = Vec::new();
    file.seek(footer.summary_start)?;
    file.read_vec(summary_len, &mut summary)?;
    if footer.summary_crc != 0 && opts.verify_crcs {
        let mut h = crc32fast::Hasher::new();
        h.update(&summary);
        h.update(&tail[..RECORD_PREFIX + 16]);
        let actual = h.finalize();
        if actual != footer.summary_crc {
            let note = IngestError::SummaryCrc {
                path: file.path().to_owned(),
                offset: footer.summary_start,
                expected: footer.summary_crc,
                actual,
            };
            return Ok(Err(Indexed::Scan {
                has_footer: true,
                note: Some(note),
            }));
        }
    }
    Ok(Ok((footer, summary)))
}

/// Put the schemas, channels, chunk and attachment indexes of the summary
/// section `summary` (at `summary_start` in the file) into `s`; `Err` names
/// the first record that does not parse.
fn list_summary(
    s: &mut FileSummary,
    summary: &[u8],
    summary_start: u64,
) -> std::result::Result<Listed, String> {
    let mut stats = None;
    let mut metadata_indexes = Vec::new();
    for rec in RecordIter::new(summary) {
        let (at, opcode, body) = rec.map_err(|e| format!("summary section: {e}"))?;
        let offset = summary_start + at as u64;
        let res = match opcode {
            op::SCHEMA => records::schema(body).map(|(h, data)| {
                let schema = Schema {
                    id: h.id,
                    name: h.name,
                    encoding: h.encoding,
                    data: data.to_vec(),
                };
                s.schemas.insert(h.id, Arc::new(schema));
            }),
            op::CHANNEL => records::channel(body).map(|c| s.add_channel(c)),
            op::CHUNK_INDEX => records::chunk_index(body).map(|c| s.chunks.push(c)),
            op::ATTACHMENT_INDEX => records::attachment_index(body).map(|a| s.attachments.push(a)),
            op::METADATA_INDEX => records::metadata_index(body).map(|m| metadata_indexes.push(m)),
            op::STATISTICS => records::statistics(body).map(|st| stats = Some(st)),
            _ => Ok(()),
        };
        if let Err(reason) = res {
            return Err(format!(
                "{} record at offset {offset}: {reason}",
                crate::ingest::error::opcode_name(opcode)
            ));
        }
    }
    Ok(Listed {
        stats,
        metadata_indexes,
    })
}

/// Read the metadata records the summary's metadata indexes point to into
/// `s`; a bad one is an issue.
fn read_metadata(
    file: &mut BagFile,
    s: &mut FileSummary,
    indexes: &[MetadataIndex],
    max_record_bytes: u64,
) -> Result<()> {
    let mut buf = Vec::new();
    for mi in indexes {
        match file.read_record_at(mi.offset, max_record_bytes, &mut buf) {
            Ok(op::METADATA) => match records::metadata(&buf) {
                Ok(m) => s.metadata.push(m),
                Err(reason) => s.issues.push(IngestError::BadRecord {
                    path: s.path.clone(),
                    offset: mi.offset,
                    opcode: op::METADATA,
                    reason,
                }),
            },
            Ok(other) => s.issues.push(IngestError::BadRecord {
                path: s.path.clone(),
                offset: mi.offset,
                opcode: other,
                reason: format!(
                    "metadata index `{}` points to a {} record",
                    mi.name,
                    crate::ingest::error::opcode_name(other)
                ),
            }),
            Err(e @ (IngestError::Truncated { .. } | IngestError::RecordTooLarge { .. })) => {
                s.issues.push(e)
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Build a summary by scanning the whole data section.
fn scan(file: BagFile, opts: &ReadOptions) -> Result<FileSummary> {
    let mut acc = Scanned::new(FileSummary::empty(&file, SummarySource::Scan));
    let mut scanner = Scanner::new(file, ScanOptions::for_summary(opts));
    while let Some(ev) = scanner.next_event() {
        let ev = ev?;
        acc.track_after(&ev);
        match ev {
            Event::Header(h) => {
                if !acc.header_seen {
                    acc.s.header = h;
                    acc.header_seen = true;
                }
            }
            Event::Schema { header, data, .. } => {
                acc.s.schemas.entry(header.id).or_insert_with(|| {
                    Arc::new(Schema {
                        id: header.id,
                        name: header.name,
                        encoding: header.encoding,
                        data: data.to_vec(),
                    })
                });
            }
            Event::Channel { channel, .. } => {
                acc.channel_ids.insert(channel.id);
                acc.s.add_channel(channel);
            }
            Event::Message {
                header,
                offset,
                chunk,
                ..
            } => acc.message(&header, offset, chunk.is_none()),
            Event::ChunkStart(seen) => acc.chunk_start(seen),
            Event::ChunkEnd => {}
            Event::BadChunk { error, messages } => acc.bad_chunk(scanner.span(), error, messages),
            Event::MessageIndex {
                offset,
                length,
                channel,
                count,
            } => acc.message_index(offset, length, channel, count),
            Event::Metadata(metadata) => acc.s.metadata.push(metadata),
            Event::Attachment {
                offset,
                length,
                header,
                data_len,
            } => acc.s.attachments.push(AttachmentIndex {
                offset,
                length,
                log_time: header.log_time,
                create_time: header.create_time,
                data_size: data_len,
                name: header.name,
                media_type: header.media_type,
            }),
            Event::BadRecord(e) => acc.s.issues.push(e),
            Event::ChunkSkipped { .. } | Event::Other => {}
            Event::End(end_kind) => match end_kind {
                Finish::DataEnd(off) | Finish::Footer(off) => acc.s.data_end = off,
                Finish::StopAt => {}
                Finish::Truncated(cut) => {
                    acc.s.data_end = cut.lost_from(acc.s.size_bytes);
                    acc.s.truncation = Some(cut);
                }
            },
        }
    }
    Ok(acc.finish())
}

/// What the records just scanned were followed by, for the message
/// indexes that come after a chunk.
enum After {
    Nothing,
    /// Index into `chunks` of the chunk whose message indexes may follow.
    Chunk(usize),
    /// A corrupt chunk whose messages are counted from its message indexes.
    BadUncounted,
    /// A corrupt chunk whose messages are being counted from them.
    BadCounted,
}

/// The summary a scan is building, and what the scan carries from record
/// to record.
struct Scanned {
    s: FileSummary,
    /// Messages outside chunks.
    loose: u64,
    /// Offset and length of each corrupt chunk.
    bad_chunks: Vec<(u64, u64)>,
    /// Earliest and latest log time of the messages counted (ns).
    start: u64,
    end: u64,
    /// Messages of channels never defined: per channel id, the first
    /// message's offset and the count.
    unknown: BTreeMap<u16, (u64, u64)>,
    after: After,
    header_seen: bool,
    channel_ids: BTreeSet<u16>,
}

impl Scanned {
    fn new(s: FileSummary) -> Self {
        Scanned {
            s,
            loose: 0,
            bad_chunks: Vec::new(),
            start: u64::MAX,
            end: 0,
            unknown: BTreeMap::new(),
            after: After::Nothing,
            header_seen: false,
            channel_ids: BTreeSet::new(),
        }
    }

    /// Forget the chunk before unless `ev` may still belong with it.
    fn track_after(&mut self, ev: &Event<'_>) {
        let keeps_after = matches!(
            ev,
            Event::MessageIndex { .. }
                | Event::ChunkEnd
                | Event::Message { chunk: Some(_), .. }
                | Event::Schema { chunk: Some(_), .. }
                | Event::Channel { chunk: Some(_), .. }
        );
        // Cut off among the message indexes after a chunk: they name only
        // some of its channels, so the chunk must not be skipped by them.
        if let (Event::End(Finish::Truncated(_)), After::Chunk(i)) = (ev, &self.after) {
            self.s.chunks[*i].message_index_offsets.clear();
            self.s.chunks[*i].message_index_length = 0;
        }
        if !keeps_after {
            self.after = After::Nothing;
        }
    }

    /// Count a message (one of a channel never defined as lost).
    #[inline]
    fn message(&mut self, header: &MessageHeader, offset: u64, loose: bool) {
        if !self.channel_ids.contains(&header.channel_id) {
            let e = self.unknown.entry(header.channel_id).or_insert((offset, 0));
            e.1 += 1;
            return;
        }
        let st = &mut self.s.statistics;
        st.message_count += 1;
        *st.channel_message_counts
            .entry(header.channel_id)
            .or_insert(0) += 1;
        self.start = self.start.min(header.log_time);
        self.end = self.end.max(header.log_time);
        if loose {
            self.loose += 1;
        }
    }

    /// An intact chunk, indexed as the summary section would.
    fn chunk_start(&mut self, seen: ChunkSeen) {
        self.s.chunks.push(ChunkIndex {
            message_start_time: seen.header.message_start_time,
            message_end_time: seen.header.message_end_time,
            chunk_start_offset: seen.offset,
            chunk_length: seen.length,
            message_index_offsets: BTreeMap::new(),
            message_index_length: 0,
            compression: seen.header.compression,
            compressed_size: seen.header.compressed_size,
            uncompressed_size: seen.header.uncompressed_size,
        });
        self.after = After::Chunk(self.s.chunks.len() - 1);
    }

    /// A corrupt chunk at `span` (offset, length), lost with its messages.
    fn bad_chunk(&mut self, span: (u64, u64), error: IngestError, messages: Option<u64>) {
        self.bad_chunks.push(span);
        self.s.issues.push(error);
        if self.s.lost.corrupt_chunk(messages) {
            self.after = After::BadUncounted;
        }
    }

    /// A message index: of the chunk before, or counting the messages of
    /// the corrupt one before.
    fn message_index(&mut self, offset: u64, length: u64, channel: u16, count: u64) {
        match self.after {
            After::Chunk(i) => {
                let c = &mut self.s.chunks[i];
                c.message_index_offsets.insert(channel, offset);
                c.message_index_length += length;
            }
            After::BadUncounted => {
                let lost = &mut self.s.lost;
                lost.messages += count;
                lost.chunks_uncounted = lost.chunks_uncounted.saturating_sub(1);
                self.after = After::BadCounted;
            }
            After::BadCounted => self.s.lost.messages += count,
            After::Nothing => {}
        }
    }

    /// The summary: unknown channels' messages lost, statistics counted.
    fn finish(self) -> FileSummary {
        let mut s = self.s;
        for (channel, (offset, count)) in self.unknown {
            s.lost.messages += count;
            s.issues.push(IngestError::UnknownChannel {
                path: s.path.clone(),
                offset,
                channel,
                count,
            });
        }
        let st = &mut s.statistics;
        if st.message_count > 0 {
            st.message_start_time = self.start;
            st.message_end_time = self.end;
        }
        st.schema_count = s.schemas.len().min(u16::MAX as usize) as u16;
        st.channel_count = s.channels.len() as u32;
        st.chunk_count = s.chunks.len() as u32;
        st.metadata_count = s.metadata.len() as u32;
        st.attachment_count = s.attachments.len() as u32;
        s.loose_messages = Some(self.loose);
        s.bad_chunks = self.bad_chunks;
        s.check_schemas();
        s
    }
}
