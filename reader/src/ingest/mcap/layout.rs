//! What a file's data section holds that its summary does not say, found
//! by one walk over the top-level records before its messages are
//! streamed (jumping over the chunks the summary lists, reading only the
//! header of the others): the chunks the summary does not list (a writer
//! that wrote no chunk index), and how the messages outside chunks are
//! ordered: the offsets where each run of them in ascending log time
//! starts, so that [`crate::ingest::stream`] can merge the runs, or, past
//! [`MAX_RUNS`], only their number.
//!
//! Memory: one chunk index per chunk found (as the summary holds for the
//! chunks it lists) and at most [`MAX_RUNS`] offsets.

use mcap::records::{ChunkHeader, ChunkIndex};

use super::load::skip_ranges;
use super::scan::{Event, ScanOptions, Scanner};
use crate::ingest::error::Result;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::FileSummary;

/// Most runs of messages outside chunks merged at once, each read by its
/// own scanner (a 64 KiB buffer and one message).
pub(crate) const MAX_RUNS: usize = 64;

/// Messages outside chunks with more data bytes than this are walked over
/// by their record length, unread.
const SKIP_DATA_ABOVE: u64 = 64 << 10;

/// How the messages outside chunks are ordered.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub(crate) enum LooseOrder {
    /// There are none.
    #[default]
    None,
    /// Where each run in ascending log time starts (one run: in order).
    Runs(Vec<u64>),
    /// More than [`MAX_RUNS`] runs.
    Unordered {
        /// How many.
        runs: u64,
    },
}

/// What the walk found.
#[derive(Debug, Default, Clone)]
pub(crate) struct Layout {
    /// Chunks the summary does not list, in file order, indexed from their
    /// headers (a header that does not parse gives the widest time range,
    /// so that the loader reports the chunk as it reads it).
    pub chunks: Vec<ChunkIndex>,
    /// The messages outside chunks.
    pub loose: LooseOrder,
}

/// Walk the data section of the file of `s`.
pub(crate) fn discover(s: &FileSummary, opts: &ReadOptions) -> Result<Layout> {
    if s.loose_messages == Some(0) {
        // A scan found every chunk, and no message outside them.
        return Ok(Layout::default());
    }
    let scan_opts =
        ScanOptions::for_layout(opts, skip_ranges(&s.chunks, &s.bad_chunks), s.data_end);
    // Only the messages' headers are needed: a large one's data is jumped
    // over, not read (a robot description of hundreds of MB, say).
    let mut scanner = Scanner::new(s.open_file()?, scan_opts).message_cap(Some(SKIP_DATA_ABOVE));
    let mut layout = Layout::default();
    let mut starts = Vec::new();
    let mut runs = 0u64;
    let mut last: Option<u64> = None;
    while let Some(ev) = scanner.next_event() {
        match ev? {
            Event::ChunkSkipped {
                offset,
                length,
                header,
            } => layout.chunks.push(index(offset, length, header)),
            Event::Message {
                header,
                offset,
                chunk: None,
                ..
            } => {
                if last.is_none_or(|t| header.log_time < t) {
                    runs += 1;
                    if starts.len() < MAX_RUNS {
                        starts.push(offset);
                    }
                }
                last = Some(header.log_time);
            }
            _ => {}
        }
    }
    layout.loose = match runs {
        0 => LooseOrder::None,
        n if n <= MAX_RUNS as u64 => LooseOrder::Runs(starts),
        runs => LooseOrder::Unordered { runs },
    };
    Ok(layout)
}

fn index(offset: u64, length: u64, header: Option<ChunkHeader>) -> ChunkIndex {
    let h = header.unwrap_or(ChunkHeader {
        message_start_time: 0,
        message_end_time: u64::MAX,
        uncompressed_size: 0,
        uncompressed_crc: 0,
        compression: String::new(),
        compressed_size: 0,
    });
    ChunkIndex {
        message_start_time: h.message_start_time,
        message_end_time: h.message_end_time,
        chunk_start_offset: offset,
        chunk_length: length,
        message_index_offsets: Default::default(),
        message_index_length: 0,
        compression: h.compression,
        compressed_size: h.compressed_size,
        uncompressed_size: h.uncompressed_size,
    }
}
