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
