//! bag-reader: read robot logs without ROS.
//!
//! One reader for the bag formats robots leave behind, with the decoders
//! for what they carry:
//! - MCAP files, as rosbag2, Foxglove and the `mcap` CLI write them (any
//!   layout: chunked or not, indexed or not, zstd or lz4, truncated or
//!   damaged);
//! - rosbag2 bags: a directory with `metadata.yaml` and its splits, in
//!   `mcap` or `sqlite3` storage (feature `sqlite`), with rosbag2's own file
//!   or message compression; a bare `.db3` file;
//! - ROS 1 `.bag` files (feature `ros1`), bz2 and lz4 chunks included.
//!
//! Modules, bottom up:
//! - [`cancel`]: the one process-wide cancel flag long loops check;
//! - [`atomic`]: every output file, written beside its target and renamed
//!   into place when complete;
//! - [`ros2msg`]: the message-definition grammar (`ros2msg`, and ROS 1's
//!   `ros1msg` dialect) into a [`ros2msg::Schema`];
//! - [`schema`]: the bundled `.msg` files (`data/msgs/`) as the schema texts
//!   rosbag2 stores; [`msgdefs`]: finding a definition a bag does not keep
//!   (the bundled set, `--msg-path` directories);
//! - [`cdr`]: decoding CDR (XCDR1) and ROS 1 messages for any schema;
//! - [`ingest`]: the formats, as peers behind one contract ([`Log`], the
//!   per-file [`ingest::FileSummary`], the message stream and its filter);
//! - [`convert`]: any log to one MCAP file; [`ingest::recover`] rewrites
//!   what can be read of a damaged MCAP file.
//!
//! Every fallible call returns [`Error`] (the ingest layer's error enum);
//! it names the file, the offset or the topic, and says whether the input
//! is damaged ([`Error::is_damage`]). Nothing panics on input.
//!
//! It depends on neither `pumalab` (the simulator and recorder) nor
//! `puma-analyze` (metrics, tables, figures): both build on it.
//!
//! # Features
//! - `sqlite` (default): rosbag2's sqlite3 storage; builds SQLite from
//!   source (no system library).
//! - `ros1` (default): ROS 1 bags.
//!
//! Without them (`default-features = false`) the crate reads MCAP and
//! rosbag2 bags in `mcap` storage only; opening another format is an
//! [`Error`] that names the missing feature.
//!
//! # Example
//! Read a bag and print the decoded messages of one topic as JSON:
//! ```
//! use bag_reader::{Decoders, Log, MessageFilter};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let dir = tempfile::tempdir()?;
//! # let path = dir.path().join("run.mcap");
//! # write_joint_states(&path)?;
//! let log = Log::open(&path)?;
//! let mut decoders = Decoders::new();
//! let mut messages = log.messages(&MessageFilter::new().topic("/joint_states"))?;
//! let mut count = 0;
//! while let Some(m) = messages.next() {
//!     let m = m?;
//!     if let Some(value) = decoders.decode(m.channel, m.log_time_ns, m.data)? {
//!         println!("{} {}", m.log_time_ns, value.to_json());
//!         count += 1;
//!     }
//! }
//! assert_eq!(count, 3);
//! # Ok(())
//! # }
//! # /// Three `sensor_msgs/msg/JointState` messages, CDR little endian.
//! # fn write_joint_states(path: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
//! #     let text = bag_reader::schema::schema_text("sensor_msgs/msg/JointState", bag_reader::schema::bundled_definition)?;
//! #     let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(path)?))?;
//! #     let schema = w.add_schema("sensor_msgs/msg/JointState", "ros2msg", text.as_bytes())?;
//! #     let channel = w.add_channel(schema, "/joint_states", "cdr", &Default::default())?;
//! #     for i in 0..3u32 {
//! #         let mut b = vec![0u8, 1, 0, 0];
//! #         let pad = |b: &mut Vec<u8>, n: usize| while (b.len() - 4) % n != 0 { b.push(0) };
//! #         b.extend(i.to_le_bytes()); b.extend(0u32.to_le_bytes()); // stamp
//! #         b.extend(1u32.to_le_bytes()); b.push(0); // frame_id ""
//! #         pad(&mut b, 4); b.extend(1u32.to_le_bytes()); // name: ["q1"]
//! #         b.extend(3u32.to_le_bytes()); b.extend(b"q1\0");
//! #         for v in [f64::from(i), 0.0, 0.0] { // position, velocity, effort
//! #             pad(&mut b, 4); b.extend(1u32.to_le_bytes()); pad(&mut b, 8); b.extend(v.to_le_bytes());
//! #         }
//! #         let t = u64::from(i) * 1_000_000_000;
//! #         w.write_to_known_channel(&mcap::records::MessageHeader { channel_id: channel, sequence: i, log_time: t, publish_time: t }, &b)?;
//! #     }
//! #     w.finish()?;
//! #     Ok(())
//! # }
//! ```
#![deny(missing_docs)]
// A build without a format (`--no-default-features`) leaves some shared
// helpers of that format unused.
#![cfg_attr(
    not(all(feature = "ros1", feature = "sqlite")),
    allow(dead_code, unused_mut, unused_variables, unused_imports)
)]

pub mod atomic;
pub mod cancel;
pub mod cdr;
pub mod convert;
pub mod ingest;
pub mod msgdefs;
pub mod pipeline;
pub mod ros2msg;
pub mod schema;

pub use ingest::{Decoders, IngestError as Error, Log, MessageFilter, ReadOptions};
