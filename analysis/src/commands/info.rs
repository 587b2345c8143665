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
//! `--json` or not.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;
use serde::Serialize;

use super::{human_bytes, iso8601_ns, seconds_ns, Context};
use crate::cli::Status;
use crate::ingest::{CompressionMode, Format, Input, Log, Lost, SummarySource};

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
    let (kind, bag) = match &log.input {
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
    };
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
        compression: comp.into_values().collect(),
        rosbag2_compression: Rosbag2Compression::of(log.compression()),
        metadata,
        attachments,
        partial: log.is_partial(),
        lost: log.lost(),
        issues: log.warnings(),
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
        print_text(&mut out, &r)?;
    }
    out.flush()?;
    Ok(Status::partial_if(r.partial))
}

fn print_text(out: &mut impl Write, r: &InfoReport) -> std::io::Result<()> {
    let label = |out: &mut dyn Write, k: &str, v: &str| writeln!(out, "{:<13}{v}", format!("{k}:"));
    label(out, "path", &r.path.display().to_string())?;
    label(
        out,
        "storage",
        match r.storage {
            Format::Mcap => "mcap",
            Format::Ros1 => "ros1 (ROS 1 bag, format 2.0)",
            Format::Sqlite3 => "sqlite3 (rosbag2)",
        },
    )?;
    if let Some(bag) = &r.bag {
        let get = |k: &str| bag.get(k).cloned().unwrap_or_default();
        let distro = get("ros_distro");
        let distro = if distro.is_empty() {
            String::new()
        } else {
            format!(", ROS {distro}")
        };
        label(
            out,
            "bag",
            &format!(
                "rosbag2 v{}, storage {}{distro}",
                get("version"),
                get("storage_identifier")
            ),
        )?;
    }
    if let Some(c) = r.rosbag2_compression {
        label(
            out,
            "compression",
            &match c.mode {
                CompressionMode::File => format!(
                    "{}, file mode (rosbag2: each split one {0} stream, read from a private decompressed copy)",
                    c.format
                ),
                CompressionMode::Message => format!(
                    "{}, message mode (rosbag2: each message one {0} frame, decompressed as read)",
                    c.format
                ),
            },
        )?;
    }
    if r.files.len() == 1 && r.kind == "file" {
        let f = &r.files[0];
        label(
            out,
            "size",
            &format!("{} ({} bytes)", human_bytes(f.size_bytes), f.size_bytes),
        )?;
    } else {
        label(
            out,
            "files",
            &format!("{} ({} total)", r.files.len(), human_bytes(r.size_bytes)),
        )?;
        for f in &r.files {
            let name = f
                .path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            writeln!(
                out,
                "  {name}  {}  {} messages",
                human_bytes(f.size_bytes),
                f.messages
            )?;
        }
    }
    if let Some(f) = r.files.first() {
        let lib = if f.library.is_empty() {
            String::new()
        } else {
            format!(" (library: {})", f.library)
        };
        label(
            out,
            "profile",
            &format!(
                "{}{lib}",
                if f.profile.is_empty() {
                    "-"
                } else {
                    &f.profile
                }
            ),
        )?;
    }
    if r.files.iter().any(|f| f.source == SummarySource::Scan) {
        label(out, "summary", "none usable: read by scanning the data")?;
    }
    label(out, "messages", &r.messages.to_string())?;
    label(out, "duration", &format!("{} s", seconds_ns(r.duration_ns)))?;
    if let (Some(s), Some(e)) = (&r.start, &r.end) {
        label(out, "start", &format!("{} ({})", s.iso, s.ns))?;
        label(out, "end", &format!("{} ({})", e.iso, e.ns))?;
    }
    let indexed: u64 = r.compression.iter().map(|c| c.chunks).sum();
    if indexed > 0 {
        let by = r
            .compression
            .iter()
            .map(|c| format!("{} {}", c.compression, c.chunks))
            .collect::<Vec<_>>()
            .join(", ");
        let comp: u64 = r.compression.iter().map(|c| c.compressed_bytes).sum();
        let unc: u64 = r.compression.iter().map(|c| c.uncompressed_bytes).sum();
        let pct = if unc > 0 {
            format!(" ({:.1}%)", 100.0 * comp as f64 / unc as f64)
        } else {
            String::new()
        };
        label(
            out,
            "chunks",
            &format!(
                "{}: {by}; {} compressed, {} uncompressed{pct}",
                r.chunks,
                human_bytes(comp),
                human_bytes(unc)
            ),
        )?;
    } else if r.chunks > 0 {
        label(out, "chunks", &format!("{} (no chunk index)", r.chunks))?;
    } else {
        label(out, "chunks", "0")?;
    }
    writeln!(out, "topics ({}):", r.topics.len())?;
    let w_topic = r
        .topics
        .iter()
        .map(|t| t.topic.chars().count())
        .max()
        .unwrap_or(0);
    let w_type = r
        .topics
        .iter()
        .map(|t| t.type_name.as_deref().unwrap_or("-").chars().count())
        .max()
        .unwrap_or(0);
    let w_count = r
        .topics
        .iter()
        .map(|t| t.count.to_string().len())
        .max()
        .unwrap_or(0);
    for t in &r.topics {
        let rate = t.rate_hz.map_or("-".to_owned(), |h| format!("{h:.2} Hz"));
        let enc = format!(
            "{}/{}",
            t.message_encoding,
            t.schema_encoding.as_deref().unwrap_or("-")
        );
        writeln!(
            out,
            "  {:<w_topic$}  {:<w_type$}  {:>w_count$} msgs  {rate:>12}  {enc}",
            t.topic,
            t.type_name.as_deref().unwrap_or("-"),
            t.count
        )?;
    }
    if !r.metadata.is_empty() {
        writeln!(out, "metadata ({}):", r.metadata.len())?;
        for m in &r.metadata {
            let entries = m
                .entries
                .iter()
                .map(|(k, v)| {
                    if v.len() <= 40 && !v.contains('\n') {
                        format!("{k}={v}")
                    } else {
                        format!("{k} ({})", human_bytes(v.len() as u64))
                    }
                })
                .collect::<Vec<_>>()
                .join(", ");
            writeln!(out, "  {}: {entries}", m.name)?;
        }
    }
    if !r.attachments.is_empty() {
        writeln!(out, "attachments ({}):", r.attachments.len())?;
        for a in &r.attachments {
            writeln!(
                out,
                "  {}  {}  {}",
                a.name,
                a.media_type,
                human_bytes(a.size_bytes)
            )?;
        }
    }
    for f in &r.files {
        if let Some(t) = &f.truncation {
            label(out, "truncated", t)?;
        }
    }
    if !r.lost.is_empty() {
        let unc = if r.lost.chunks_uncounted > 0 {
            format!(" ({} chunk(s) not counted)", r.lost.chunks_uncounted)
        } else {
            String::new()
        };
        label(
            out,
            "lost",
            &format!(
                "{} corrupt chunk(s), {} message(s){unc}",
                r.lost.chunks, r.lost.messages
            ),
        )?;
    }
    Ok(())
}
