//! The contract between the formats and the log: what every format's
//! reader takes and gives, whatever the bytes on disk.
//!
//! Owns: the message filter ([`MessageFilter`]) and which file channels it
//! selects ([`selected`], with the channel markers [`NO_CHANNEL`] and
//! [`FILTERED`]), a format's raw message stream ([`RawStream`],
//! [`RawMessage`]) and the counts a stream keeps ([`StreamStats`]). The
//! per-file summary every format fills is [`super::FileSummary`]
//! (`summary`), the options every reader takes [`super::ReadOptions`]
//! (`options`), the one error enum [`super::IngestError`] (`error`).
//!
//! Every format (`mcap`, `ros1`, `sqlite`) imports these downward; nothing
//! here knows a format.

use super::error::{IngestError, Result};
use super::summary::Lost;

/// Marks a file channel id with no log channel.
pub(crate) const NO_CHANNEL: u32 = u32::MAX;

/// A channel id filtered out by the topic filter.
pub(crate) const FILTERED: u32 = u32::MAX - 1;

/// Whether file channel `id` is read: `accept` maps it to a log channel,
/// neither [`NO_CHANNEL`] nor [`FILTERED`] (every format's stream asks).
pub(crate) fn selected(accept: &[u32], id: u16) -> bool {
    !matches!(
        accept.get(usize::from(id)).copied().unwrap_or(NO_CHANNEL),
        NO_CHANNEL | FILTERED
    )
}

/// Which messages to stream.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MessageFilter {
    /// Topics to keep; empty keeps all.
    pub topics: Vec<String>,
    /// Keep messages with `log_time >= start_ns`.
    pub start_ns: Option<u64>,
    /// Keep messages with `log_time < end_ns`.
    pub end_ns: Option<u64>,
    /// Hand out messages with more data bytes than this without their data
    /// ([`Message::withheld`]): their bytes are never copied, and where the
    /// format allows not even read (sqlite3: `length(data)` in the query;
    /// MCAP records outside chunks: the record's length). Inside an MCAP or
    /// ROS 1 chunk the chunk is decompressed as for any message.
    pub max_data_bytes: Option<u64>,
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

    /// Hand out messages above `bytes` without their data (see
    /// [`MessageFilter::max_data_bytes`]).
    pub fn max_data_bytes(mut self, bytes: u64) -> Self {
        self.max_data_bytes = Some(bytes);
        self
    }

    /// Whether a message of `size` data bytes is withheld.
    pub(crate) fn withholds(&self, size: u64) -> bool {
        self.max_data_bytes.is_some_and(|c| size > c)
    }

    pub(crate) fn in_range(&self, t: u64) -> bool {
        self.start_ns.is_none_or(|s| t >= s) && self.end_ns.is_none_or(|e| t < e)
    }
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
    /// Passes over a file whose messages outside chunks are in too many
    /// runs of ascending log time to merge at once, each sorting a window
    /// of [`crate::ingest::ReadOptions::sort_bytes`] (0 for every other file).
    pub sort_passes: u64,
    /// What was unreadable.
    pub lost: Lost,
    /// Messages handed out without their data, above the filter's
    /// [`MessageFilter::max_data_bytes`], and their bytes (never copied).
    pub withheld: u64,
    /// See `withheld`.
    pub withheld_bytes: u64,
}

impl StreamStats {
    /// Add what loading one chunk counted (chunks read or skipped, loss).
    pub(crate) fn add_loaded(&mut self, o: &StreamStats) {
        self.chunks_read += o.chunks_read;
        self.chunks_skipped += o.chunks_skipped;
        self.sort_passes += o.sort_passes;
        self.lost.add(&o.lost);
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
