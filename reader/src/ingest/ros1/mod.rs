//! Reading ROS 1 bags (format 2.0): the [`crate::ingest::format`] contract for
//! this format. Message bytes are delivered as stored (ROS 1
//! serialization); decoding them is the decoders' job.
//!
//! Owns: the summary of a bag ([`summarize`]: from its index section when
//! the bag header points to a usable one, else from a linear scan like
//! `rosbag reindex`, which says where a cut-off bag stops) and its message
//! stream in log-time order ([`open_stream`]).
//!
//! A bag maps onto the MCAP-shaped [`FileSummary`] as `mcap convert` maps
//! it: one channel per connection (ids from 0 in connection id order,
//! `message_encoding` `ros1`, metadata `md5sum`, `callerid`, `latching`
//! where set and `ros1_connection_id`), one schema per distinct type and
//! `message_definition` (encoding `ros1msg`, name as written, e.g.
//! `sensor_msgs/JointState`), one chunk index per chunk (compression `""`,
//! `bz2` or `lz4`; `message_index_offsets` are the offsets of the chunk's
//! index data records by channel, when there is one for each of its
//! connections), times in ns.
//!
//! # Shape
//! `records` parses slices; `read` reads one top-level record's lengths and
//! header through the buffered [`BagFile`] (never memory-mapped), checked
//! against the file size and [`ReadOptions::max_record_bytes`] before
//! anything is allocated, and finds the next record after damage; `chunk`
//! decompresses and walks a chunk's records; `conns` turns connections into
//! channels and schemas; `index` and `scan` build the summary; `stream`
//! merges the chunks.
//!
//! # Bad input
//! Nothing panics and no length field sizes an allocation unchecked. A
//! damaged index means a scan (with a `BadSummary` issue saying why); in a
//! scan, a damaged record is an issue and reading goes on at the next
//! record found; a corrupt chunk costs its messages only (counted from the
//! index data records after it or its chunk info, [`super::Lost`]).

mod chunk;
mod conns;
mod index;
mod read;
mod records;
mod scan;
mod stream;

use std::path::Path;

use crate::ingest::contract::RawStream;
use crate::ingest::error::{Cut, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::format::Format;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::{FileSummary, SummarySource};
use chunk::Compression;
use read::{read_head, Fault};

/// The first line of every bag of format 2.0.
const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
/// Bytes the bag header record takes (it is padded to this).
const BAG_HEADER_BYTES: u64 = 4096;
/// Where the record after the bag header starts.
const FIRST_RECORD: u64 = MAGIC.len() as u64 + BAG_HEADER_BYTES;

/// The summary of the bag at `path` (which starts with the magic).
pub(crate) fn summarize(
    path: &Path,
    scratch: Option<&crate::ingest::scratch::Scratch>,
    opts: &ReadOptions,
) -> Result<FileSummary> {
    let mut file = BagFile::open_in(path, scratch)?;
    let len = file.len();
    let mut magic = [0u8; MAGIC.len()];
    if len < MAGIC.len() as u64 || {
        file.read_at(0, &mut magic)?;
        magic != MAGIC
    } {
        return Err(IngestError::UnsupportedBag {
            path: path.to_owned(),
            reason: "not a ROS 1 bag of format 2.0 (no `#ROSBAG V2.0` line)".into(),
        });
    }
    let at = MAGIC.len() as u64;
    let mut header = Vec::new();
    let mut issues = Vec::new();
    let bad = |reason: String, op: u8| IngestError::BadRos1Record {
        path: path.to_owned(),
        offset: at,
        op,
        reason,
    };
    let (bag, first) = match read_head(&mut file, at, opts.max_record_bytes, &mut header)? {
        Ok(h) if h.op == records::OP_BAG_HEADER => match records::bag_header(&header) {
            Ok(b) => (Some(b), h.end().max(FIRST_RECORD)),
            Err(e) => {
                issues.push(bad(
                    format!("{e}; records are read from offset {FIRST_RECORD}"),
                    h.op,
                ));
                (None, FIRST_RECORD)
            }
        },
        Ok(h) => {
            issues.push(bad(
                format!("the first record is not the bag header; records are read from offset {FIRST_RECORD}"),
                h.op,
            ));
            (None, FIRST_RECORD)
        }
        Err(Fault::Cut(cut)) if len <= FIRST_RECORD => {
            let mut s = FileSummary::new(path, len, Format::Ros1, SummarySource::Scan);
            s.header = records::header_record();
            s.data_end = len.min(at);
            s.truncation = Some(cut);
            return Ok(s);
        }
        Err(Fault::Cut(cut)) => {
            issues.push(bad(
                format!("its lengths run past the end ({cut}); records are read from offset {FIRST_RECORD}"),
                records::OP_BAG_HEADER,
            ));
            (None, FIRST_RECORD)
        }
        Err(Fault::Bad { op, reason, .. }) => {
            issues.push(bad(
                format!("{reason}; records are read from offset {FIRST_RECORD}"),
                op,
            ));
            (None, FIRST_RECORD)
        }
    };
    if let Some(bag) = &bag {
        match index::read(&mut file, bag, opts)? {
            index::Indexed::Summary(s) => return Ok(*s),
            index::Indexed::Scan(note) => issues.extend(note.map(|r| index::note(path, r))),
        }
    }
    if len <= first {
        // Nothing after the bag header: an empty bag when it is indexed
        // as one, else a bag cut off right after its header.
        let mut s = FileSummary::new(path, len, Format::Ros1, SummarySource::Scan);
        s.header = records::header_record();
        s.issues = issues;
        s.data_end = len;
        let closed = bag.is_some_and(|b| b.index_pos != 0 && b.chunk_count == 0);
        if !closed || len < first {
            s.truncation = Some(if len < first {
                Cut::Ros1Record {
                    offset: at,
                    op: Some(records::OP_BAG_HEADER),
                    declared_len: Some(BAG_HEADER_BYTES),
                }
            } else {
                Cut::Ros1Index { offset: len }
            });
        }
        s.loose_messages = Some(0);
        return Ok(s);
    }
    let indexed = bag.is_some_and(|b| b.index_pos >= FIRST_RECORD && b.index_pos <= len);
    scan::scan(&mut file, first, indexed, issues, opts)
}

/// The messages of the bag `summary` describes, in log-time order.
pub(crate) fn open_stream<'s>(
    summary: &'s FileSummary,
    opts: &ReadOptions,
) -> Result<Box<dyn RawStream + 's>> {
    Ok(Box::new(stream::Ros1Stream::open(summary, opts)?))
}
