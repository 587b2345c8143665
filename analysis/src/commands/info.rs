//! `info PATH [--json]`: what `ros2 bag info`, `rosbag info` and `mcap info`
//! show together, for every format read (storage, profile, compression of
//! the chunks, duration, per-topic counts, types and encodings).
//!
//! Read from the files' summaries (the data section is not read), or from a
//! scan for files without one. A truncated or damaged file shows what could
//! be read, where it stops, and exits with status 4.
//!
//! `--json` prints one object ([`InfoReport`]): times as raw ns and ISO
//! 8601 UTC; `rate_hz` is a topic's message count over the log's duration
//! (null when the duration is 0); metadata values in full; `issues` as
//! sentences ([`Log::warnings`]), which are also printed on stderr, with
//! `--json` or not. The text output is in `info/text.rs`.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use serde::Serialize;

use super::{iso8601_ns, Context, Status};
use crate::ingest::{CompressionMode, Format, Input, Log, Lost, SummarySource};

mod text;

/// Arguments of `info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// A log: an .mcap, .bag (ROS 1) or .db3 file, or a rosbag2 bag directory.
    pub path: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// A time as raw ns and ISO 8601.
#[derive(Debug, Serialize)]
pub struct Time {
    /// Unix time, ns.
    pub ns: u64,
    /// ISO 8601 UTC with ns.
    pub iso: String,
}

impl Time {
    fn new(ns: u64) -> Self {
        Time {
            ns,
            iso: iso8601_ns(ns),
        }
    }
}

/// One file of the log.
#[derive(Debug, Serialize)]
pub struct FileInfo {
    /// Path.
    pub path: PathBuf,
    /// Size.
    pub size_bytes: u64,
    /// Storage format: `mcap`, `ros1` (a ROS 1 bag) or `sqlite3`.
    pub storage: Format,
    /// Header profile.
    pub profile: String,
    /// Header library.
    pub library: String,
    /// `index` or `scan`.
    pub source: SummarySource,
    /// Messages.
    pub messages: u64,
    /// Chunks.
    pub chunks: u64,
    /// First log time.
    pub start: Option<Time>,
    /// Last log time.
    pub end: Option<Time>,
    /// Where the file is cut off.
    pub truncation: Option<String>,
    /// What could not be read.
    pub lost: Lost,
    /// rosbag2's own compression of the file, if any.
    pub rosbag2_compression: Option<Rosbag2Compression>,
}

/// rosbag2's own compression (`ros2 bag record --compression-mode
/// file|message --compression-format zstd`), as rosbag2 names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Rosbag2Compression {
    /// `file` (each split one zstd stream) or `message` (each message a zstd frame).
    pub mode: CompressionMode,
    /// Always `zstd`, the one format rosbag2 writes.
    pub format: &'static str,
}

impl Rosbag2Compression {
    fn of(mode: Option<CompressionMode>) -> Option<Self> {
        mode.map(|mode| Rosbag2Compression {
            mode,
            format: "zstd",
        })
    }
}

/// One channel.
#[derive(Debug, Serialize)]
pub struct TopicInfo {
    /// Topic.
    pub topic: String,
    /// Schema name.
    #[serde(rename = "type")]
    pub type_name: Option<String>,
    /// Messages.
    pub count: u64,
    /// Count over the log's duration.
    pub rate_hz: Option<f64>,
    /// Message encoding.
    pub message_encoding: String,
    /// Schema encoding.
    pub schema_encoding: Option<String>,
}

/// Chunks of one compression.
#[derive(Debug, Serialize)]
pub struct CompressionInfo {
    /// `zstd`, `lz4` or `none`.
    pub compression: String,
    /// Chunks.
    pub chunks: u64,
    /// Compressed bytes.
    pub compressed_bytes: u64,
    /// Uncompressed bytes.
    pub uncompressed_bytes: u64,
}

/// A metadata record.
#[derive(Debug, Serialize)]
pub struct MetadataInfo {
    /// Name.
    pub name: String,
    /// Entries.
    pub entries: BTreeMap<String, String>,
}

/// An attachment.
#[derive(Debug, Serialize)]
pub struct AttachmentInfo {
    /// Name.
    pub name: String,
    /// Media type.
    pub media_type: String,
    /// Data size.
    pub size_bytes: u64,
    /// Log time.
    pub log_time_ns: u64,
}

/// Everything `info` shows.
#[derive(Debug, Serialize)]
pub struct InfoReport {
    /// The path given.
    pub path: PathBuf,
    /// `file` or `bag`.
    pub kind: &'static str,
    /// Storage format of the (first) file: `mcap`, `ros1` or `sqlite3`.
    pub storage: Format,
    /// Bag metadata: storage, version, distro.
    pub bag: Option<BTreeMap<&'static str, String>>,
    /// The files, in reading order.
    pub files: Vec<FileInfo>,
    /// Sum of file sizes.
    pub size_bytes: u64,
    /// Messages.
    pub messages: u64,
    /// First log time.
    pub start: Option<Time>,
    /// Last log time.
    pub end: Option<Time>,
    /// End minus start, ns.
    pub duration_ns: u64,
    /// Channels, by topic.
    pub topics: Vec<TopicInfo>,
    /// Chunks (from the statistics when there is no chunk index).
    pub chunks: u64,
    /// Chunks by compression (indexed or scanned chunks).
    pub compression: Vec<CompressionInfo>,
    /// rosbag2's own compression (of the first file that has one).
    pub rosbag2_compression: Option<Rosbag2Compression>,
    /// Metadata records.
    pub metadata: Vec<MetadataInfo>,
    /// Attachments.
    pub attachments: Vec<AttachmentInfo>,
    /// Whether part of the log could not be read.
    pub partial: bool,
    /// What could not be read.
    pub lost: Lost,
    /// Problems, as sentences ([`Log::warnings`]).
    pub issues: Vec<String>,
}

/// The channels by topic, then type, with their rates over `duration_ns`.
fn topics(log: &Log, duration_ns: u64) -> Vec<TopicInfo> {
    let mut topics: Vec<TopicInfo> = log
        .channels
        .iter()
        .map(|c| TopicInfo {
            topic: c.topic.clone(),
            type_name: c.type_name().map(str::to_owned),
            count: c.message_count,
            rate_hz: (duration_ns > 0)
                .then(|| c.message_count as f64 / (duration_ns as f64 * 1e-9)),
            message_encoding: c.message_encoding.clone(),
            schema_encoding: c.schema.as_ref().map(|s| s.encoding.clone()),
        })
        .collect();
    topics.sort_by(|a, b| {
        a.topic
            .cmp(&b.topic)
            .then_with(|| a.type_name.cmp(&b.type_name))
    });
    topics
}

/// The chunks of every file summed by compression, in name order.
fn compression(log: &Log) -> Vec<CompressionInfo> {
    let mut comp: BTreeMap<String, CompressionInfo> = BTreeMap::new();
    for c in log.files.iter().flat_map(|f| f.chunks.iter()) {
        let name = if c.compression.is_empty() {
            "none".to_owned()
        } else {
            c.compression.clone()
        };
        let e = comp.entry(name.clone()).or_insert(CompressionInfo {
            compression: name,
            chunks: 0,
            compressed_bytes: 0,
            uncompressed_bytes: 0,
        });
        e.chunks += 1;
        e.compressed_bytes += c.compressed_size;
        e.uncompressed_bytes += c.uncompressed_size;
    }
    comp.into_values().collect()
}

/// Build the report of an opened log.
pub fn report(log: &Log) -> InfoReport {
    let (start, end) = log
        .time_range_ns()
        .map_or((None, None), |(s, e)| (Some(s), Some(e)));
    let duration_ns = match (start, end) {
        (Some(s), Some(e)) => e.saturating_sub(s),
        _ => 0,
    };
    let files = log
        .files
        .iter()
        .map(|f| FileInfo {
            path: f.path.clone(),
            size_bytes: f.size_bytes,
            storage: f.format,
            profile: f.header.profile.clone(),
            library: f.header.library.clone(),
            source: f.source,
            messages: f.statistics.message_count,
            chunks: f.chunks.len() as u64,
            start: f.time_range_ns().map(|r| Time::new(r.0)),
            end: f.time_range_ns().map(|r| Time::new(r.1)),
            truncation: f.truncation_error().map(|e| e.to_string()),
            lost: f.lost,
            rosbag2_compression: Rosbag2Compression::of(f.compression),
        })
        .collect();
    let topics = topics(log, duration_ns);
    let comp = compression(log);
    let metadata = log
        .files
        .iter()
        .flat_map(|f| f.metadata.iter())
        .map(|m| MetadataInfo {
            name: m.name.clone(),
            entries: m.metadata.clone(),
        })
        .collect();
    let attachments = log
        .files
        .iter()
        .flat_map(|f| f.attachments.iter())
        .map(|a| AttachmentInfo {
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            size_bytes: a.data_size,
            log_time_ns: a.log_time,
        })
        .collect();
    let (kind, bag) = kind_and_bag(&log.input);
    InfoReport {
        path: log.path.clone(),
        kind,
        storage: log.files.first().map_or(Format::Mcap, |f| f.format),
        bag,
        files,
        size_bytes: log.size_bytes(),
        messages: log.message_count(),
        start: start.map(Time::new),
        end: end.map(Time::new),
        duration_ns,
        topics,
        chunks: log
            .files
            .iter()
            .map(|f| (f.chunks.len() as u64).max(u64::from(f.statistics.chunk_count)))
            .sum(),
        compression: comp,
        rosbag2_compression: Rosbag2Compression::of(log.compression()),
        metadata,
        attachments,
        partial: log.is_partial(),
        lost: log.lost(),
        issues: log.warnings(),
    }
}

/// `file` or `bag`, with a bag's metadata.
fn kind_and_bag(input: &Input) -> (&'static str, Option<BTreeMap<&'static str, String>>) {
    match input {
        Input::File(_) => ("file", None),
        Input::Bag { info, .. } => (
            "bag",
            info.as_ref().map(|i| {
                BTreeMap::from([
                    ("storage_identifier", i.storage_identifier.clone()),
                    ("version", i.version.to_string()),
                    ("ros_distro", i.ros_distro.clone()),
                    ("message_count", i.message_count.to_string()),
                    ("compression_mode", i.compression_mode.clone()),
                    ("compression_format", i.compression_format.clone()),
                ])
            }),
        ),
    }
}

/// Run `info`.
pub fn run(args: &InfoArgs, ctx: &Context) -> anyhow::Result<Status> {
    let log = Log::open_with(&args.path, &ctx.read)?;
    let r = report(&log);
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    for issue in &r.issues {
        ctx.warn(issue);
    }
    if args.json {
        serde_json::to_writer_pretty(&mut out, &r).context("writing JSON")?;
        writeln!(out)?;
    } else {
        text::print(&mut out, &r)?;
    }
    out.flush()?;
    Ok(Status::partial_if(r.partial))
}
