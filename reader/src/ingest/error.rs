//! The error type of [`crate::ingest`]: one enum for fatal errors and for
//! the non-fatal issues (warnings) collected while reading.

use std::fmt;
use std::path::PathBuf;

/// Result of the ingest functions.
pub type Result<T, E = IngestError> = std::result::Result<T, E>;

/// What went wrong, with the file, byte offset and values that matter.
///
/// The same type describes fatal errors (returned as `Err`) and issues that
/// only cost part of the data (collected in [`crate::ingest::FileSummary::issues`]
/// or returned by [`crate::ingest::Messages::take_issues`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IngestError {
    /// Reading or opening a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is of a format this build of the reader leaves out (its
    /// cargo feature is off).
    #[error("{}: a {format} file, but this build reads no {format} files (build bag-reader with the `{feature}` feature)", path.display())]
    FormatNotBuilt {
        /// The file.
        path: PathBuf,
        /// The format found (`ROS 1 bag`, `sqlite3`).
        format: &'static str,
        /// The cargo feature that reads it.
        feature: &'static str,
    },
    /// The file has no bytes at all.
    #[error("{}: empty file (0 bytes), not an MCAP file", path.display())]
    EmptyFile {
        /// The file.
        path: PathBuf,
    },
    /// The first bytes are no magic of a format read (MCAP, ROS 1 bag,
    /// SQLite), or, for `recover`, not MCAP's.
    #[error("{}: not an MCAP file: bad magic at byte 0 (found {found}, expected 89 4D 43 41 50 30 0D 0A; ROS 1 bags and rosbag2 .db3 files are read too){hint}", path.display())]
    BadMagic {
        /// The file.
        path: PathBuf,
        /// The first bytes, in hex.
        found: String,
        /// What the file looks like instead, if recognized (`: a SQLite
        /// database ...`), or empty.
        hint: String,
    },
    /// The file ends before its footer: a recording cut off mid-write.
    #[error("{}: truncated at byte {at} {cut}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where the bytes end (the file size).
        at: u64,
        /// What the file was in the middle of.
        cut: Cut,
    },
    /// A chunk's uncompressed data does not match its CRC.
    #[error("{}: CRC mismatch in chunk at offset {offset}: expected {expected:08X}, got {actual:08X}", path.display())]
    ChunkCrc {
        /// The file.
        path: PathBuf,
        /// Offset of the chunk record.
        offset: u64,
        /// CRC stored in the chunk.
        expected: u32,
        /// CRC of the data.
        actual: u32,
    },
    /// The summary section does not match the footer's CRC.
    #[error("{}: CRC mismatch in the summary section at offset {offset}: expected {expected:08X}, got {actual:08X}", path.display())]
    SummaryCrc {
        /// The file.
        path: PathBuf,
        /// Offset of the summary section.
        offset: u64,
        /// CRC stored in the footer.
        expected: u32,
        /// CRC of the bytes.
        actual: u32,
    },
    /// A chunk uses a compression other than zstd, lz4 or none.
    #[error("{}: chunk at offset {offset} uses unknown compression `{compression}`", path.display())]
    UnknownCompression {
        /// The file.
        path: PathBuf,
        /// Offset of the chunk record.
        offset: u64,
        /// The chunk's compression string.
        compression: String,
    },
    /// A chunk could not be read (bad header, decompression failure, bad
    /// records inside).
    #[error("{}: bad chunk at offset {offset}: {reason}", path.display())]
    BadChunk {
        /// The file.
        path: PathBuf,
        /// Offset of the chunk record.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
    /// A record outside chunks could not be parsed.
    #[error("{}: bad {} record at offset {offset}: {reason}", path.display(), opcode_name(*opcode))]
    BadRecord {
        /// The file.
        path: PathBuf,
        /// Offset of the record.
        offset: u64,
        /// The record's opcode.
        opcode: u8,
        /// What is wrong.
        reason: String,
    },
    /// A record of a ROS 1 bag (format 2.0) could not be parsed: its
    /// header fields, lengths or contents (chunk records are [`Self::BadChunk`]).
    #[error("{}: bad ROS 1 {}record at offset {offset}: {reason}", path.display(), ros1_op_prefix(*op))]
    BadRos1Record {
        /// The file.
        path: PathBuf,
        /// Offset of the record (of its header length field).
        offset: u64,
        /// Its `op` field (0 when it could not be read).
        op: u8,
        /// What is wrong, and what was done instead.
        reason: String,
    },
    /// A record declares a length above [`crate::ingest::ReadOptions::max_record_bytes`].
    #[error("{}: {} record at offset {offset} declares {len} bytes, above the limit of {limit}", path.display(), opcode_name(*opcode))]
    RecordTooLarge {
        /// The file.
        path: PathBuf,
        /// Offset of the record.
        offset: u64,
        /// The record's opcode.
        opcode: u8,
        /// Declared length.
        len: u64,
        /// The limit.
        limit: u64,
    },
    /// The summary section or footer is inconsistent; the file is scanned instead.
    #[error("{}: unusable summary: {reason}", path.display())]
    BadSummary {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A channel names a schema id that no schema record defines.
    #[error("{}: channel {channel} (`{topic}`) references missing schema {schema}", path.display())]
    MissingSchema {
        /// The file.
        path: PathBuf,
        /// Channel id.
        channel: u16,
        /// The channel's topic.
        topic: String,
        /// The schema id it names.
        schema: u16,
    },
    /// Two channel records give one id different topics, schemas or
    /// encodings (a writer that numbered channels wrong): the first is
    /// kept, and the messages on that id may be either's.
    #[error("{}: channel {channel} is defined twice, as {first} and as {second}: its messages are read as the first, though they may be the second's", path.display())]
    ConflictingChannel {
        /// The file.
        path: PathBuf,
        /// Channel id.
        channel: u16,
        /// The definition kept: topic, schema id, encoding.
        first: String,
        /// The one ignored.
        second: String,
    },
    /// Messages name a channel id that no channel record defines.
    #[error("{}: {count} message(s) reference unknown channel {channel} (first at offset {offset})", path.display())]
    UnknownChannel {
        /// The file.
        path: PathBuf,
        /// Offset of the first such message (of its chunk record, inside chunks).
        offset: u64,
        /// Channel id.
        channel: u16,
        /// How many messages were dropped.
        count: u64,
    },
    /// A path is neither an MCAP file nor a bag directory with MCAP files.
    #[error("{}: no .mcap or .db3 files in this directory (a bag directory holds them)", dir.display())]
    NoMcapFiles {
        /// The directory.
        dir: PathBuf,
    },
    /// A bag's `metadata.yaml` is missing, unreadable or lists missing files.
    #[error("{}: {reason}", path.display())]
    BagMetadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong, and what was done instead.
        reason: String,
    },
    /// A bag that this reader cannot read (other storage, file compression).
    #[error("{}: unsupported bag: {reason}", path.display())]
    UnsupportedBag {
        /// The bag directory or file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Topics asked for are not in the log.
    #[error("topic(s) not in the log: {}; the log has: {}", missing.join(", "), list_or_none(available))]
    UnknownTopics {
        /// The topics asked for that are missing.
        missing: Vec<String>,
        /// The topics the log has.
        available: Vec<String>,
    },
    /// A channel's messages cannot be decoded (encoding or schema); they are skipped.
    #[error("topic `{topic}`: messages not decoded: {reason}")]
    UnsupportedChannel {
        /// The topic.
        topic: String,
        /// Why.
        reason: String,
    },
    /// One message could not be decoded.
    #[error("topic `{topic}`: message at log time {log_time_ns} ns not decoded: {reason}")]
    Decode {
        /// The topic.
        topic: String,
        /// The message's log time.
        log_time_ns: u64,
        /// Why.
        reason: String,
    },
    /// A rosbag2 sqlite3 database could not be read, or a part of it
    /// (a table, a row) is damaged.
    #[error("{}: sqlite3 bag: {what}: {reason}", path.display())]
    Sqlite {
        /// The database file.
        path: PathBuf,
        /// What was being read: the database, a table, a row (`table
        /// messages, row id 12`), the stream after the last good timestamp.
        what: String,
        /// SQLite's message or what is wrong.
        reason: String,
    },
    /// rosbag2's own zstd compression is damaged: a whole-file stream
    /// (`compression_mode: file`) that stops decompressing part way, or one
    /// message's frame (`compression_mode: message`).
    #[error("{}: {what}: {reason}", path.display())]
    Compression {
        /// The split.
        path: PathBuf,
        /// What was damaged: the whole-file compression, or `topic `T`:
        /// message at log time N ns`.
        what: String,
        /// What is wrong and what was done about it.
        reason: String,
    },
    /// A private temporary copy (a decompressed split, a database with its
    /// WAL) could not be made: over the size limit, or the temporary
    /// directory is not writable.
    #[error("{}: {what}: {reason}", path.display())]
    Scratch {
        /// The file that could not be copied (the split, the `-wal`).
        path: PathBuf,
        /// What the copy was for.
        what: String,
        /// Why, and what was not read.
        reason: String,
    },
    /// A topic of a bag whose type has no definition in the bag, in the
    /// bundled set or on `--msg-path`: listed, not decoded.
    #[error("{}: topic `{topic}`: no definition for {type_name}; pass --msg-path DIR ({reason})", path.display())]
    NoDefinition {
        /// The database file.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// Its type, `pkg/msg/Type`.
        type_name: String,
        /// What the lookup found missing.
        reason: String,
    },
    /// Recovery would write over its own input.
    #[error("{}: refusing to write over the input {}", output.display(), input.display())]
    SameFile {
        /// The input.
        input: PathBuf,
        /// The output asked for.
        output: PathBuf,
    },
    /// The output exists and overwriting was not allowed.
    #[error("{}: exists; pass --force to overwrite", path.display())]
    OutputExists {
        /// The output.
        path: PathBuf,
    },
    /// Writing an MCAP file failed.
    #[error("{}: writing failed: {source}", path.display())]
    Write {
        /// The output.
        path: PathBuf,
        /// The writer's error.
        #[source]
        source: mcap::McapError,
    },
    /// [`crate::cancel`] was requested (Ctrl-C, or the caller's request):
    /// reading stopped, and what was being written is not.
    #[error("{0}")]
    Cancelled(#[from] crate::cancel::Cancelled),
}

impl From<crate::atomic::AtomicError> for IngestError {
    fn from(e: crate::atomic::AtomicError) -> Self {
        match e {
            crate::atomic::AtomicError::Exists { path } => IngestError::OutputExists { path },
            crate::atomic::AtomicError::Io { path, error, .. } => IngestError::io(path, error),
            crate::atomic::AtomicError::Cancelled { source, .. } => IngestError::Cancelled(source),
        }
    }
}

impl IngestError {
    /// A writer's error for `path`: its I/O errors keep the OS error.
    pub(crate) fn write(path: &std::path::Path, e: mcap::McapError) -> Self {
        match e {
            mcap::McapError::Io(source) => IngestError::io(path, source),
            source => IngestError::Write {
                path: path.to_owned(),
                source,
            },
        }
    }

    /// Whether this issue means that part of the input could not be read as
    /// it says (a record that does not parse, a chunk that does not check,
    /// a file cut off, a summary that does not match, a channel whose
    /// schema or a message whose channel is missing, a channel id defined
    /// twice): a result read past it is partial. Issues of a bag's
    /// `metadata.yaml` are not (a split it lists that is missing is
    /// counted by [`crate::ingest::Log::is_partial`] itself), nor are the
    /// limits of this reader (a topic asked for that is not there, an
    /// encoding it does not decode).
    pub fn is_damage(&self) -> bool {
        use IngestError::*;
        match self {
            Truncated { .. }
            | ChunkCrc { .. }
            | SummaryCrc { .. }
            | UnknownCompression { .. }
            | BadChunk { .. }
            | BadRecord { .. }
            | BadRos1Record { .. }
            | RecordTooLarge { .. }
            | BadSummary { .. }
            | MissingSchema { .. }
            | ConflictingChannel { .. }
            | UnknownChannel { .. }
            | EmptyFile { .. }
            | BadMagic { .. }
            | Compression { .. }
            | Scratch { .. }
            | Sqlite { .. } => true,
            Io { .. }
            | FormatNotBuilt { .. }
            | NoMcapFiles { .. }
            | BagMetadata { .. }
            | UnsupportedBag { .. }
            | UnknownTopics { .. }
            | UnsupportedChannel { .. }
            | NoDefinition { .. }
            | Decode { .. }
            | SameFile { .. }
            | OutputExists { .. }
            | Write { .. }
            | Cancelled(_) => false,
        }
    }

    /// Whether this is a cancellation ([`IngestError::Cancelled`]), not a
    /// fault of the input.
    pub fn is_cancelled(&self) -> bool {
        matches!(self, IngestError::Cancelled(_))
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        IngestError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Where inside the file's structure a truncated file ends.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Cut {
    /// Inside the 8-byte start magic.
    Magic,
    /// Inside the 9-byte opcode and length of a record.
    RecordHeader {
        /// Where the record starts.
        offset: u64,
    },
    /// Inside a record's body.
    Record {
        /// Where the record starts.
        offset: u64,
        /// Its opcode.
        opcode: u8,
        /// Its declared body length.
        declared_len: u64,
    },
    /// After a complete record, before the data end record.
    AfterRecord {
        /// Where the last complete record ends.
        offset: u64,
    },
    /// After the data section, inside the summary or footer: every message
    /// is readable, the index is lost.
    Summary {
        /// Where the summary section starts (after the data end record).
        offset: u64,
    },
    /// Inside a record of a ROS 1 bag.
    Ros1Record {
        /// Where the record starts (its header length field).
        offset: u64,
        /// Its `op` field, when its header could be read.
        op: Option<u8>,
        /// Its declared length in bytes (both length fields, header and
        /// data), when the lengths could be read.
        declared_len: Option<u64>,
    },
    /// A ROS 1 bag that ends after a complete record without its index
    /// (the connection and chunk info records a closed bag ends with, or
    /// the bag header's `index_pos`): every chunk is readable.
    Ros1Index {
        /// Where the last complete record ends.
        offset: u64,
    },
}

impl Cut {
    /// Offset of the first byte that could not be used: everything from here
    /// to the end of the file is lost.
    pub fn lost_from(&self, file_len: u64) -> u64 {
        match *self {
            Cut::Magic => 0,
            Cut::RecordHeader { offset }
            | Cut::Record { offset, .. }
            | Cut::Ros1Record { offset, .. } => offset,
            Cut::AfterRecord { .. } | Cut::Summary { .. } | Cut::Ros1Index { .. } => file_len,
        }
    }
}

impl fmt::Display for Cut {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cut::Magic => write!(f, "inside the start magic"),
            Cut::RecordHeader { offset } => {
                write!(f, "inside the opcode and length of a record starting at byte {offset}")
            }
            Cut::Record { offset, opcode, declared_len: u64::MAX } => write!(
                f,
                "inside a {} record starting at byte {offset} (its length was never written: \
                 the writer stopped inside it)",
                opcode_name(*opcode)
            ),
            Cut::Record { offset, opcode, declared_len } => write!(
                f,
                "inside a {} record starting at byte {offset} (declared length {declared_len})",
                opcode_name(*opcode)
            ),
            Cut::AfterRecord { offset } => write!(
                f,
                "after a complete record ending at byte {offset}, before the data end record and summary"
            ),
            Cut::Summary { offset } => write!(
                f,
                "inside the summary section starting at byte {offset} (all data records are complete)"
            ),
            Cut::Ros1Record { offset, op, declared_len } => {
                let what = op.map_or("ROS 1", |op| ros1_op_name(op));
                match (op, declared_len) {
                    (_, Some(n)) => write!(
                        f,
                        "inside a {what} record starting at byte {offset} (declared length {n})"
                    ),
                    (Some(_), None) => write!(
                        f,
                        "inside a {what} record starting at byte {offset} (after its header, before its data length)"
                    ),
                    (None, None) => write!(
                        f,
                        "inside the header of a ROS 1 record starting at byte {offset}"
                    ),
                }
            }
            Cut::Ros1Index { offset } => write!(
                f,
                "after a complete record ending at byte {offset}: the bag's index (connection and \
                 chunk info records) is missing, as when the recorder stopped before closing it"
            ),
        }
    }
}

/// The spec's name of a record opcode, for messages.
pub fn opcode_name(opcode: u8) -> &'static str {
    use mcap::records::op;
    match opcode {
        op::HEADER => "header",
        op::FOOTER => "footer",
        op::SCHEMA => "schema",
        op::CHANNEL => "channel",
        op::MESSAGE => "message",
        op::CHUNK => "chunk",
        op::MESSAGE_INDEX => "message index",
        op::CHUNK_INDEX => "chunk index",
        op::ATTACHMENT => "attachment",
        op::ATTACHMENT_INDEX => "attachment index",
        op::STATISTICS => "statistics",
        op::METADATA => "metadata",
        op::METADATA_INDEX => "metadata index",
        op::SUMMARY_OFFSET => "summary offset",
        op::DATA_END => "data end",
        0x80..=0xff => "private",
        _ => "unknown",
    }
}

/// The name of a ROS 1 bag record `op` (format 2.0), for messages.
pub fn ros1_op_name(op: u8) -> &'static str {
    match op {
        0x02 => "message data",
        0x03 => "bag header",
        0x04 => "index data",
        0x05 => "chunk",
        0x06 => "chunk info",
        0x07 => "connection",
        _ => "unknown",
    }
}

/// `chunk ` for a chunk's op, nothing for an op that could not be read.
fn ros1_op_prefix(op: u8) -> String {
    if op == 0 {
        String::new()
    } else {
        format!("{} ", ros1_op_name(op))
    }
}

fn list_or_none(v: &[String]) -> String {
    if v.is_empty() {
        "no topics".to_owned()
    } else {
        v.join(", ")
    }
}
