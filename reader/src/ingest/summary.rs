//! What one file of the log holds, whatever its format: the contract every
//! format's summary fills ([`FileSummary`], in MCAP's vocabulary: header,
//! schemas, channels, statistics, chunk indexes, metadata, attachments),
//! with what was lost ([`Lost`]) and where it came from ([`SummarySource`]).
//! Each format reads its own (`mcap::summary`, `ros1`, `sqlite`).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

use mcap::records::{AttachmentIndex, Channel, ChunkIndex, Header, Metadata, Statistics};
use serde::Serialize;

use super::error::{Cut, IngestError, Result};
use super::file::BagFile;
use super::format::Format;
use super::scratch::{CompressionMode, Scratch};

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Schema {
    /// Id in the file it was first read from.
    pub id: u16,
    /// Type name, e.g. `sensor_msgs/msg/JointState`.
    pub name: String,
    /// Schema encoding, e.g. `ros2msg`.
    pub encoding: String,
    /// The schema text or bytes.
    pub data: Vec<u8>,
}

/// Where a [`FileSummary`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SummarySource {
    /// The file's summary section.
    Index,
    /// A linear scan of the data section (no usable summary).
    Scan,
}

/// Data that could not be read.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Lost {
    /// Chunks skipped as corrupt.
    pub chunks: u64,
    /// Messages in those chunks (and messages on unknown channels), where
    /// they could be counted.
    pub messages: u64,
    /// Corrupt chunks whose messages could not be counted.
    pub chunks_uncounted: u64,
}

impl Lost {
    /// Whether nothing was lost.
    pub fn is_empty(&self) -> bool {
        self.chunks == 0 && self.messages == 0 && self.chunks_uncounted == 0
    }

    pub(crate) fn add(&mut self, o: &Lost) {
        self.chunks += o.chunks;
        self.messages += o.messages;
        self.chunks_uncounted += o.chunks_uncounted;
    }

    /// Count a corrupt chunk with its `messages`, where it could tell
    /// them; returns true when it could not (then it is uncounted).
    pub(crate) fn corrupt_chunk(&mut self, messages: Option<u64>) -> bool {
        self.chunks += 1;
        match messages {
            Some(n) => {
                self.messages += n;
                false
            }
            None => {
                self.chunks_uncounted += 1;
                true
            }
        }
    }
}

/// The contents of one MCAP file, without its messages.
#[derive(Debug)]
pub struct FileSummary {
    /// The file.
    pub path: PathBuf,
    /// Its storage format.
    pub format: Format,
    /// Its size (of the decompressed copy, for a split rosbag2 compressed whole).
    pub size_bytes: u64,
    /// rosbag2's own compression of the file (`file`: the split was one
    /// zstd stream, read from a private decompressed copy; `message`: its
    /// messages are zstd frames, decompressed as they are streamed).
    pub compression: Option<CompressionMode>,
    /// The header record (empty strings if it could not be read).
    pub header: Header,
    /// Summary section or scan.
    pub source: SummarySource,
    /// Schemas by id.
    pub schemas: BTreeMap<u16, Arc<Schema>>,
    /// Channels by id.
    pub channels: BTreeMap<u16, Channel>,
    /// Counts and time range (`message_start_time`/`message_end_time` are 0
    /// when there are no messages).
    pub statistics: Statistics,
    /// Chunk indexes (from a scan: the complete, intact chunks; their
    /// `message_index_offsets` are filled from the message index records
    /// that followed).
    pub chunks: Vec<ChunkIndex>,
    /// Metadata records.
    pub metadata: Vec<Metadata>,
    /// Attachments (their data is not read).
    pub attachments: Vec<AttachmentIndex>,
    /// Messages outside chunks, when counted (by a scan).
    pub loose_messages: Option<u64>,
    /// Where the file is cut off, if it is.
    pub truncation: Option<Cut>,
    /// What could not be read.
    pub lost: Lost,
    /// Non-fatal problems, in file order.
    pub issues: Vec<IngestError>,
    /// Where the data section ends (the scanner's stop).
    pub(crate) data_end: u64,
    /// Offsets and lengths of the chunks a scan found corrupt.
    pub(crate) bad_chunks: Vec<(u64, u64)>,
    /// Whether the file stores its messages in log-time order, so that a
    /// stream may read them in storage order (sqlite3: the summary's scan
    /// found the timestamps non-decreasing in `id` order). `false` when
    /// unknown.
    pub(crate) stored_in_time_order: bool,
    /// The private copy the file is read from, if any (see `scratch`);
    /// shared by every reader of the file, removed with the last.
    pub(crate) scratch: Option<Arc<Scratch>>,
}

impl FileSummary {
    pub(crate) fn empty(file: &BagFile, source: SummarySource) -> Self {
        Self::new(file.path(), file.len(), Format::Mcap, source)
    }

    /// An empty summary of `path` (`size_bytes` long) in `format`, for the
    /// format readers to fill.
    pub(crate) fn new(
        path: &std::path::Path,
        size_bytes: u64,
        format: Format,
        source: SummarySource,
    ) -> Self {
        FileSummary {
            path: path.to_owned(),
            format,
            size_bytes,
            header: Header {
                profile: String::new(),
                library: String::new(),
            },
            source,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            statistics: Statistics::default(),
            chunks: Vec::new(),
            metadata: Vec::new(),
            attachments: Vec::new(),
            loose_messages: None,
            truncation: None,
            lost: Lost::default(),
            issues: Vec::new(),
            data_end: size_bytes,
            bad_chunks: Vec::new(),
            stored_in_time_order: false,
            compression: None,
            scratch: None,
        }
    }

    /// The file opened for reading (its private copy, if it has one).
    pub(crate) fn open_file(&self) -> Result<BagFile> {
        BagFile::open_in(&self.path, self.scratch.as_deref())
    }

    /// Time range of the messages, `None` without messages.
    pub fn time_range_ns(&self) -> Option<(u64, u64)> {
        (self.statistics.message_count > 0).then_some((
            self.statistics.message_start_time,
            self.statistics.message_end_time,
        ))
    }

    /// The error describing the truncation, if any.
    pub fn truncation_error(&self) -> Option<IngestError> {
        self.truncation.clone().map(|cut| IngestError::Truncated {
            path: self.path.clone(),
            at: self.size_bytes,
            cut,
        })
    }

    /// Adds a channel record. Another definition of a known id that
    /// differs keeps the first, with an issue (once per id).
    pub(crate) fn add_channel(&mut self, c: Channel) {
        let Some(old) = self.channels.get(&c.id) else {
            self.channels.insert(c.id, c);
            return;
        };
        let same = old.topic == c.topic
            && old.schema_id == c.schema_id
            && old.message_encoding == c.message_encoding;
        let reported = self.issues.iter().any(
            |e| matches!(e, IngestError::ConflictingChannel { channel, .. } if *channel == c.id),
        );
        if !same && !reported {
            let describe = |c: &Channel| {
                format!(
                    "`{}` (schema {}, {})",
                    c.topic, c.schema_id, c.message_encoding
                )
            };
            self.issues.push(IngestError::ConflictingChannel {
                path: self.path.clone(),
                channel: c.id,
                first: describe(old),
                second: describe(&c),
            });
        }
    }

    /// Whether a channel id is defined twice, differently.
    pub(crate) fn has_conflicting_channels(&self) -> bool {
        self.issues
            .iter()
            .any(|e| matches!(e, IngestError::ConflictingChannel { .. }))
    }

    pub(crate) fn check_schemas(&mut self) {
        for c in self.channels.values() {
            if c.schema_id != 0 && !self.schemas.contains_key(&c.schema_id) {
                self.issues.push(IngestError::MissingSchema {
                    path: self.path.clone(),
                    channel: c.id,
                    topic: c.topic.clone(),
                    schema: c.schema_id,
                });
            }
        }
    }
}
