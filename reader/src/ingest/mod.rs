//! Reading ROS 2 MCAP logs: pumalab's recordings and bags from any ROS 2
//! system (`ros2 bag record`, Python `rosbags`, Foxglove), without ROS.
//!
//! Owns: resolving the input (a bare `.mcap` file, or a rosbag2 bag
//! directory whose splits are read in `metadata.yaml` order as one log),
//! the per-file summary ([`FileSummary`]: from the summary section without
//! reading the data, or from a linear scan of a file without one, which
//! says where a truncated file stops), streaming messages in log-time order
//! ([`Log::messages`], whatever the layout: chunked or not, indexed or not,
//! messages written in any order; see `stream`) with a topic and time
//! filter, per-channel decoding ([`Decoders`]), and [`recover`].
//!
//! Does not own: the CDR wire format and `ros2msg` schemas
//! ([`crate::cdr`], [`crate::ros2msg`]), metrics, output formats.
//!
//! # Shape
//! The byte-level parts work on slices and never touch a file
//! (`records`: record bodies; `chunk`: decompression, CRC and framing);
//! a small adapter (`file`) reads the file through a 64 KiB buffer, one
//! record at a time, never memory-mapped, so resident memory is bounded by
//! the chunks held at once (one, in a file written in order), not by the
//! file. Every length field is checked against the bytes the file has, and
//! against [`ReadOptions::max_record_bytes`], before anything is allocated.
//!
//! # Bad input
//! Nothing panics. A file that is empty, not MCAP, or unreadable is an
//! `Err`. A truncated file is read as far as it goes ([`FileSummary::truncation`]).
//! A corrupt chunk (bad CRC, undecodable, bad records inside) is skipped
//! with an issue and the scan goes on with the next record; its messages
//! are counted as lost where the message indexes allow ([`Lost`]). A
//! damaged header record (opcode or length overwritten) is an issue, and
//! the records after it are found where a header's body would end.
//!
//! Issues are reported by every command through one list,
//! [`Log::warnings`] (stderr and the JSON's `warnings` or `issues`), and
//! any that is damage ([`IngestError::is_damage`]) makes the log partial
//! ([`Log::is_partial`], exit status 4).
//!
//! ```no_run
//! use bag_reader::ingest::{Decoders, Log, MessageFilter};
//! # fn main() -> Result<(), bag_reader::ingest::IngestError> {
//! let log = Log::open("run.mcap")?;
//! let mut decoders = Decoders::new();
//! let mut messages = log.messages(&MessageFilter::new().topic("/joint_states"))?;
//! while let Some(m) = messages.next() {
//!     let m = m?;
//!     if let Ok(Some(value)) = decoders.decode(m.channel, m.log_time_ns, m.data) {
//!         println!("{} {}", m.log_time_ns, value.to_json());
//!     }
//! }
//! # Ok(())
//! # }
//! ```

mod attachment;
mod chunk;
mod decode;
mod error;
mod file;
mod format;
mod frames;
mod layout;
mod load;
mod log;
mod prefetch;
mod records;
mod recover;
mod ros1;
mod scan;
mod scratch;
mod source;
mod sqlite;
mod stream;
mod summary;

pub use attachment::read_attachment;
pub use decode::{channel_schema, Decoded, DecoderKind, Decoders};
pub use error::{opcode_name, Cut, IngestError, Result};
pub use format::Format;
pub use log::{Channel, ChannelId, Log};
pub(crate) use recover::same_file;
pub use recover::{recover, RecoverOptions, RecoverReport};
pub use scratch::{CompressionMode, DEFAULT_SCRATCH_BYTES};
pub use source::{BagInfo, Input};
pub use stream::{Message, MessageFilter, Messages, StreamStats};
pub use summary::{FileSummary, Lost, Schema, SummarySource};

/// Limits and checks for reading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// Check chunk and summary CRCs (default true).
    pub verify_crcs: bool,
    /// Largest record (or uncompressed chunk, or message decompressed
    /// from rosbag2's message compression) read into memory; larger ones
    /// are reported and skipped (default 1 GiB).
    pub max_record_bytes: u64,
    /// Memory in bytes for the messages held at once (each one's data plus a
    /// small fixed overhead) to sort the messages outside chunks of a file that
    /// has them out of log-time order in more runs than are merged at once
    /// (default 64 MiB): such a file is read in one pass per this many bytes
    /// of them.
    pub sort_bytes: u64,
    /// Chunks of an MCAP file read, decompressed and indexed ahead by a
    /// worker thread while the caller consumes the ones before (default 2
    /// on a machine with more than one core, else 0: no worker). The
    /// messages and every count are the same either way.
    pub read_ahead: usize,
    /// Directories searched for `.msg` definitions (`DIR/<pkg>/msg/<Type>.msg`
    /// or `DIR/<pkg>/<Type>.msg`), before the bundled Jazzy set, for bags
    /// that keep none (rosbag2 sqlite3, Humble and earlier). MCAP files
    /// carry their schemas and do not use it.
    pub msg_path: Vec<std::path::PathBuf>,
    /// Most bytes of one private temporary copy in the system's temporary
    /// directory (a split rosbag2 compressed whole, decompressed; a WAL
    /// database with its `-wal`, copied to read the WAL without a `-shm`;
    /// see `scratch`). Default [`DEFAULT_SCRATCH_BYTES`] (8 GiB).
    pub scratch_bytes: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            verify_crcs: true,
            max_record_bytes: 1 << 30,
            sort_bytes: 64 << 20,
            read_ahead: if std::thread::available_parallelism().map_or(1, |n| n.get()) > 1 {
                2
            } else {
                0
            },
            msg_path: Vec::new(),
            scratch_bytes: DEFAULT_SCRATCH_BYTES,
        }
    }
}

impl ReadOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }

    /// Check CRCs or not.
    pub fn verify_crcs(mut self, verify: bool) -> Self {
        self.verify_crcs = verify;
        self
    }

    /// Set the record size limit.
    pub fn max_record_bytes(mut self, bytes: u64) -> Self {
        self.max_record_bytes = bytes;
        self
    }

    /// Set the read-ahead depth (0: no worker thread).
    pub fn read_ahead(mut self, chunks: usize) -> Self {
        self.read_ahead = chunks;
        self
    }

    /// Also search `dir` for message definitions (after those added before).
    pub fn msg_path(mut self, dir: impl Into<std::path::PathBuf>) -> Self {
        self.msg_path.push(dir.into());
        self
    }

    /// Set the size limit of a private temporary copy.
    pub fn scratch_bytes(mut self, bytes: u64) -> Self {
        self.scratch_bytes = bytes;
        self
    }

    /// Set the memory for sorting unordered messages outside chunks.
    pub fn sort_bytes(mut self, bytes: u64) -> Self {
        self.sort_bytes = bytes;
        self
    }
}
