//! The reader layer: the storage formats a log's files come in, and the one
//! interface every format implements below the message stream.
//!
//! Owns: telling the formats apart by their first bytes ([`Format::sniff`]),
//! and the per-format contract: `summarize` (a [`FileSummary`]: channels
//! with their schemas, counts, time range, issues, where a file is cut off;
//! the same struct for every format) and a [`RawStream`] of the file's
//! messages in log-time order with the topic and time filter applied.
//! [`super::Log`] merges channels, counts loss and hands messages out the
//! same way whatever the format; only `summary`/`stream` (MCAP),
//! [`super::ros1`] and [`super::sqlite`] know bytes on disk.
//!
//! Does not own: decoding message bytes (the channel's `message_encoding`
//! and schema encoding choose the decoder in [`super::Decoders`]).

use serde::Serialize;

use super::error::Result;
use super::stream::{MessageFilter, StreamStats};
use super::IngestError;

/// The storage format of one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    /// MCAP (`.mcap`, any profile).
    Mcap,
    /// ROS 1 bag, format 2.0 (`.bag`).
    Ros1,
    /// rosbag2's sqlite3 storage (`.db3`).
    Sqlite3,
}

impl Format {
    /// The format whose magic `first` (a file's first bytes, at least 16
    /// when the file has them) starts with, if any.
    pub fn sniff(first: &[u8]) -> Option<Format> {
        if first.starts_with(&mcap::MAGIC[..first.len().min(mcap::MAGIC.len())])
            && !first.is_empty()
        {
            Some(Format::Mcap)
        } else if first.starts_with(b"#ROSBAG V2.0\n") {
            Some(Format::Ros1)
        } else if first.starts_with(b"SQLite format 3\0") {
            Some(Format::Sqlite3)
        } else {
            None
        }
    }

    /// The storage name `info` shows (rosbag2's storage ids; `ros1` for bags).
    pub fn storage_name(self) -> &'static str {
        match self {
            Format::Mcap => "mcap",
            Format::Ros1 => "ros1",
            Format::Sqlite3 => "sqlite3",
        }
    }
}

/// One message of a [`RawStream`], borrowed until its next `advance`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RawMessage<'a> {
    /// The channel id in the file's [`super::FileSummary::channels`].
    pub channel: u16,
    /// Log (receive) time, ns.
    pub log_time_ns: u64,
    /// Publish time, ns (the log time where the format keeps none).
    pub publish_time_ns: u64,
    /// Sequence number (0 where the format keeps none).
    pub sequence: u32,
    /// The serialized message, as stored; empty when withheld (above the
    /// filter's [`MessageFilter::max_data_bytes`], not read).
    pub data: &'a [u8],
    /// The serialized message's length in the file, bytes.
    pub size: u64,
}

/// A non-MCAP file's messages in log-time order (ties in file order).
pub(crate) trait RawStream {
    /// Move to the next message whose channel is wanted (`accept[id] !=
    /// FILTERED`; an id beyond `accept` or `NO_CHANNEL` is a message of a
    /// channel the summary does not know: count it in `stats.lost` and
    /// report it) and whose log time is in `filter`'s range. `Ok(false)` at
    /// the end. Damage met on the way (a corrupt chunk, a bad row) is
    /// pushed to `issues`, counted in `stats.lost` where it can be, and
    /// skipped; `Err` only when the file can't be read on at all.
    fn advance(
        &mut self,
        filter: &MessageFilter,
        accept: &[u32],
        stats: &mut StreamStats,
        issues: &mut Vec<IngestError>,
    ) -> Result<bool>;

    /// The message `advance` moved to (only called after it returned true).
    fn current(&self) -> RawMessage<'_>;
}
