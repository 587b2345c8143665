//! A bag's summary from its index section (at the bag header's
//! `index_pos`: connection records, then chunk info records), without
//! reading chunk data: each chunk's record header is read for its
//! compression and sizes, and the headers of the index data records after
//! it for where they are (the stream counts lost messages from them).
//! Anything that does not add up sends the caller to the scan instead.

use std::collections::BTreeMap;

use mcap::records::ChunkIndex;

use super::conns::Connections;
use super::read::{read_data, read_head, Fault};
use super::records::{
    self, BagHeader, ChunkInfo, OP_CHUNK, OP_CHUNK_INFO, OP_CONNECTION, OP_INDEX_DATA,
};
use super::{Compression, FIRST_RECORD};
use crate::ingest::error::{IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::format::Format;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::{FileSummary, SummarySource};

/// What the index gave.
pub(super) enum Indexed {
    Summary(Box<FileSummary>),
    /// Scan instead, with why when the index was there but unusable.
    Scan(Option<String>),
}

/// Why the index cannot be used, as a sentence.
type Unusable = String;

/// Read the summary from the index of the bag `bag` describes.
pub(super) fn read(file: &mut BagFile, bag: &BagHeader, opts: &ReadOptions) -> Result<Indexed> {
    let len = file.len();
    let limit = opts.max_record_bytes;
    let index_pos = bag.index_pos;
    if index_pos == 0 {
        return Ok(Indexed::Scan(None));
    }
    if index_pos < FIRST_RECORD || index_pos > len {
        return Ok(Indexed::Scan(Some(format!(
            "the bag header's index_pos {index_pos} is outside the file's {len} bytes"
        ))));
    }
    let (conns, infos) = match read_index_records(file, index_pos, limit)? {
        Ok(found) => found,
        Err(reason) => return Ok(Indexed::Scan(Some(reason))),
    };
    if let Err(reason) = check_index(bag, &conns, &infos) {
        return Ok(Indexed::Scan(Some(reason)));
    }
    let mut s = FileSummary::new(file.path(), len, Format::Ros1, SummarySource::Index);
    s.header = super::records::header_record();
    s.data_end = index_pos;
    let map = conns.fill(&mut s)?;
    if let Err(reason) = add_chunks(file, &mut s, &infos, &map, index_pos, limit)? {
        return Ok(Indexed::Scan(Some(reason)));
    }
    Ok(Indexed::Summary(Box::new(s)))
}

/// The connection and chunk info records of the index section, from
/// `index_pos` to the end of the file.
fn read_index_records(
    file: &mut BagFile,
    index_pos: u64,
    limit: u64,
) -> Result<std::result::Result<(Connections, Vec<ChunkInfo>), Unusable>> {
    let len = file.len();
    let mut conns = Connections::default();
    let mut infos: Vec<ChunkInfo> = Vec::new();
    let (mut header, mut data) = (Vec::new(), Vec::new());
    let mut pos = index_pos;
    while pos < len {
        let head = match read_head(file, pos, limit, &mut header)? {
            Ok(h) => h,
            Err(Fault::Cut(cut)) => {
                return Ok(Err(format!("the index is cut off: the file ends {cut}")))
            }
            Err(Fault::Bad { reason, .. }) => {
                return Ok(Err(format!("index record at offset {pos}: {reason}")))
            }
        };
        if !matches!(head.op, OP_CONNECTION | OP_CHUNK_INFO) {
            return Ok(Err(format!(
                "a {} record at offset {pos} in the index",
                crate::ingest::error::ros1_op_name(head.op)
            )));
        }
        if let Err(e) = read_data(file, &head, limit, &mut data)? {
            return Ok(Err(format!("index record at offset {pos}: {e}")));
        }
        let parsed = if head.op == OP_CONNECTION {
            records::connection(&header, &data).map(|c| conns.add(c))
        } else {
            records::chunk_info(&header, &data).map(|c| infos.push(c))
        };
        if let Err(e) = parsed {
            return Ok(Err(format!(
                "{} record at offset {pos} in the index: {e}",
                crate::ingest::error::ros1_op_name(head.op)
            )));
        }
        pos = head.end();
    }
    Ok(Ok((conns, infos)))
}

/// Whether the index has the connections and chunks the bag header counts,
/// and defines every connection its chunk infos count.
fn check_index(
    bag: &BagHeader,
    conns: &Connections,
    infos: &[ChunkInfo],
) -> std::result::Result<(), Unusable> {
    if conns.len() != bag.conn_count as usize || infos.len() != bag.chunk_count as usize {
        return Err(format!(
            "the bag header says {} connections and {} chunks, the index has {} and {}",
            bag.conn_count,
            bag.chunk_count,
            conns.len(),
            infos.len()
        ));
    }
    if let Some((conn, pos)) = infos.iter().find_map(|i| {
        i.counts
            .iter()
            .find(|c| !conns.contains(c.0))
            .map(|c| (c.0, i.chunk_pos))
    }) {
        return Err(format!(
            "the chunk info of the chunk at offset {pos} counts messages of connection {conn}, which the index does not define"
        ));
    }
    Ok(())
}

/// Index the chunks `infos` point to into `s` (with the index data
/// records after each), and count their messages per channel (`map`:
/// connection id to channel id).
fn add_chunks(
    file: &mut BagFile,
    s: &mut FileSummary,
    infos: &[ChunkInfo],
    map: &BTreeMap<u32, u16>,
    index_pos: u64,
    limit: u64,
) -> Result<std::result::Result<(), Unusable>> {
    let mut header = Vec::new();
    let mut chunks = Vec::with_capacity(infos.len());
    let (mut start, mut end) = (u64::MAX, 0u64);
    for info in infos {
        let Some(mut chunk) = chunk_at(file, info, index_pos, limit, &mut header)? else {
            return Ok(Err(format!(
                "the chunk info at chunk_pos {} does not point to a chunk record before the index",
                info.chunk_pos
            )));
        };
        let indexes = index_data_after(
            file,
            chunk.chunk_start_offset + chunk.chunk_length,
            info,
            index_pos,
            limit,
            &mut header,
        )?;
        if let Some((offsets, length)) = indexes {
            chunk.message_index_offsets = offsets
                .into_iter()
                .filter_map(|(conn, off)| Some((*map.get(&conn)?, off)))
                .collect();
            chunk.message_index_length = length;
        }
        let mut any = false;
        for &(conn, n) in &info.counts {
            if let Some(&id) = map.get(&conn) {
                *s.statistics.channel_message_counts.entry(id).or_insert(0) += u64::from(n);
                s.statistics.message_count += u64::from(n);
                any |= n > 0;
            }
        }
        if any {
            start = start.min(info.start_ns);
            end = end.max(info.end_ns);
        }
        chunks.push(chunk);
    }
    if s.statistics.message_count > 0 {
        s.statistics.message_start_time = start;
        s.statistics.message_end_time = end;
    }
    s.statistics.chunk_count = chunks.len() as u32;
    s.chunks = chunks;
    Ok(Ok(()))
}

/// The chunk index of the chunk record `info` points to, from its header
/// (times from `info`); `None` when there is no chunk record there.
fn chunk_at(
    file: &mut BagFile,
    info: &ChunkInfo,
    index_pos: u64,
    limit: u64,
    header: &mut Vec<u8>,
) -> Result<Option<ChunkIndex>> {
    if info.chunk_pos < FIRST_RECORD || info.chunk_pos >= index_pos {
        return Ok(None);
    }
    let Ok(head) = read_head(file, info.chunk_pos, limit, header)? else {
        return Ok(None);
    };
    if head.op != OP_CHUNK || head.end() > index_pos {
        return Ok(None);
    }
    let Ok(ch) = records::chunk_header(header) else {
        return Ok(None);
    };
    // An unknown compression is shown as written, and reported when read.
    let compression = Compression::parse(&ch.compression)
        .map_or(ch.compression.clone(), |c| c.mcap_name().to_owned());
    Ok(Some(ChunkIndex {
        message_start_time: info.start_ns,
        message_end_time: info.end_ns,
        chunk_start_offset: info.chunk_pos,
        chunk_length: head.end() - info.chunk_pos,
        message_index_offsets: BTreeMap::new(),
        message_index_length: 0,
        compression,
        compressed_size: u64::from(head.data_len),
        uncompressed_size: u64::from(ch.size),
    }))
}

/// The offsets of the index data records after a chunk (from `at`), by
/// connection, and their total length, when there is one for each
/// connection `info` counts (else `None`: the stream then never skips the
/// chunk by connection).
fn index_data_after(
    file: &mut BagFile,
    mut at: u64,
    info: &ChunkInfo,
    index_pos: u64,
    limit: u64,
    header: &mut Vec<u8>,
) -> Result<Option<(BTreeMap<u32, u64>, u64)>> {
    let mut offsets = BTreeMap::new();
    let start = at;
    while offsets.len() < info.counts.len() && at < index_pos {
        let Ok(head) = read_head(file, at, limit, header)? else {
            break;
        };
        if head.op != OP_INDEX_DATA || head.end() > index_pos {
            break;
        }
        let Ok((conn, count)) = records::index_data_header(header) else {
            break;
        };
        if u64::from(count) * records::INDEX_ENTRY as u64 != u64::from(head.data_len) {
            break;
        }
        offsets.insert(conn, at);
        at = head.end();
    }
    let complete = info.counts.iter().all(|(c, _)| offsets.contains_key(c));
    Ok(complete.then_some((offsets, at - start)))
}

/// The summary's `BadSummary` note for a scan that replaces the index.
pub(super) fn note(path: &std::path::Path, reason: String) -> IngestError {
    IngestError::BadSummary {
        path: path.to_owned(),
        reason,
    }
}
