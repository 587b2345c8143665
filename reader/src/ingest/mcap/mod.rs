//! MCAP, one format among the peers: rosbag2's default storage, Foxglove's
//! and the `mcap` CLI's files, in any layout (chunked or not, indexed or
//! not, zstd or lz4, messages in any order), truncated or damaged.
//!
//! Owns, bottom up: the record layer on byte slices (`records`), chunk
//! decompression, CRC and framing (`chunk`), records read by offset from a
//! [`BagFile`](super::file::BagFile) (`file`), the linear scanner for files
//! without a usable index (`scan`), the summary ([`summary::summarize`]),
//! the file's layout walk (`layout`), the chunk loader and the merge of
//! messages outside chunks (`load`), the read-ahead worker (`prefetch`),
//! attachments (`attachment`) and `recover`.
//!
//! It fills the contract of the layer (`super::contract`,
//! [`super::FileSummary`]) and calls no other format.

pub(crate) mod attachment;
pub(crate) mod chunk;
mod file;
pub(crate) mod layout;
pub(crate) mod load;
pub(crate) mod prefetch;
pub(crate) mod records;
pub(crate) mod recover;
pub(crate) mod scan;
pub(crate) mod summary;
