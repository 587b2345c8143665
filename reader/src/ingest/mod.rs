//! Reading logs, every format a peer: pumalab's recordings and bags from
//! any robot (`ros2 bag record`, Python `rosbags`, Foxglove, ROS 1
//! `rosbag`), without ROS.
//!
//! # The house
//! Bottom up; every arrow points down, and no format names another:
//! - the contract, in this folder: [`IngestError`] (`error`),
//!   [`ReadOptions`] (`options`), the per-file [`FileSummary`] every format
//!   fills (`summary`), and the stream's side of it (`contract`): the
//!   [`MessageFilter`], the channel markers and which channels a filter
//!   selects, a format's `RawStream`, the [`StreamStats`]; with the file
//!   adapter every format reads through (`file`), the format sniffing
//!   ([`Format`]), the private copies of compressed splits (`scratch`) and
//!   rosbag2's message compression (`frames`);
//! - the formats, one folder each: `mcap/` (records, chunks, the linear
//!   scanner, the summary, the layout walk, the chunk loader, the read-ahead
//!   worker, attachments, [`recover`]), `ros1/` (feature `ros1`), `sqlite/`
//!   (feature `sqlite`);
//! - the log, on top: resolving the input (`source`: a bare file, or a
//!   rosbag2 bag directory whose splits are read in `metadata.yaml` order as
//!   one log), the summaries by format and the merged channels ([`Log`]),
//!   the message stream in log-time order ([`Log::messages`], `stream`),
//!   per-channel decoding ([`Decoders`]).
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

mod contract;
mod decode;
mod error;
mod file;
mod format;
mod frames;
mod log;
mod mcap;
mod options;
#[cfg(feature = "ros1")]
mod ros1;
mod scratch;
mod source;
#[cfg(feature = "sqlite")]
mod sqlite;
mod stream;
mod summary;

pub use self::mcap::attachment::read_attachment;
pub(crate) use self::mcap::recover::same_file;
pub use self::mcap::recover::{recover, RecoverOptions, RecoverReport};
pub use contract::{MessageFilter, StreamStats};
pub use decode::{channel_schema, Decoded, DecoderKind, Decoders};
pub use error::{opcode_name, Cut, IngestError, Result};
pub use format::Format;
pub use log::{Channel, ChannelId, Log};
pub use options::{ReadOptions, DEFAULT_SCRATCH_BYTES};
pub use scratch::CompressionMode;
pub use source::{BagInfo, Input};
pub use stream::{Message, Messages};
pub use summary::{FileSummary, Lost, Schema, SummarySource};
