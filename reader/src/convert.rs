//! Any log as one MCAP file (`puma-analyze convert IN -o OUT.mcap`), as
//! `mcap convert` does: a ROS 1 bag with the `ros1` profile (`ros1msg`
//! schemas, `ros1` message encoding, message bytes copied), a rosbag2
//! sqlite3 bag with the `ros2` profile (`ros2msg` schemas from the bag, or
//! from the bundled definitions and `--msg-path` when the bag keeps none;
//! `cdr` bytes copied), and MCAP files or split bags (merged into one file,
//! in reading order) with their own profile and attachments.
//!
//! Owns: the mapping of the log's channels and schemas to the output's,
//! the metadata carried over (rosbag2's `metadata` table, MCAP metadata
//! records), and the write itself: zstd chunks, message indexes, full
//! summary, into a temporary file beside OUT renamed into place when
//! complete ([`crate::atomic`]). The input is never written: OUT naming
//! one of its files is refused, an existing OUT is replaced only with
//! `force`.
//!
//! Does not own: reading the formats ([`crate::ingest`]) or decoding: bytes
//! pass through unchanged, so a message the input holds is the message the
//! output holds.
//!
//! rosbag2's own compression is undone: a split compressed whole is read
//! from its decompressed copy, and messages compressed one by one are
//! written decompressed (the output's chunks are zstd-compressed); the
//! `rosbag2` metadata copied says `compression_mode: ''` accordingly.
//!
//! What is not carried over is said, never dropped silently: a channel
//! without a schema its encoding needs (a sqlite3 topic whose type no
//! definition covers) is skipped with an issue and makes the result
//! partial; an MCAP attachment that can't be read is reported and left out.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use serde::Serialize;

use crate::atomic::{AtomicFile, Replace};
use crate::ingest::{
    same_file, Format, IngestError, Log, Lost, MessageFilter, ReadOptions, Result,
};

/// What to convert and how.
#[derive(Debug, Clone, Default)]
pub struct ConvertOptions {
    /// Replace OUT if it exists.
    pub force: bool,
    /// Topics to keep (empty: all).
    pub topics: Vec<String>,
    /// How to read the input.
    pub read: ReadOptions,
}

/// What a conversion did (`convert --json`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct ConvertReport {
    /// The input, as given.
    pub input: PathBuf,
    /// The output.
    pub output: PathBuf,
    /// Storage format of the input (`mcap`, `ros1`, `sqlite3`).
    pub input_format: String,
    /// MCAP profile written (`ros1`, `ros2`, or the input's).
    pub profile: String,
    /// Messages written.
    pub messages: u64,
    /// Channels written.
    pub channels: u64,
    /// Schemas written.
    pub schemas: u64,
    /// Metadata records written.
    pub metadata: u64,
    /// Attachments copied (MCAP inputs).
    pub attachments: u64,
    /// Chunks written.
    pub chunks: u64,
    /// Output size.
    pub output_size_bytes: u64,
    /// Topics not converted, with why.
    pub skipped_topics: BTreeMap<String, String>,
    /// What could not be read of the input.
    pub lost: Lost,
    /// Whether only part of the input is in the output.
    pub partial: bool,
    /// Every issue met, as sentences.
    pub warnings: Vec<String>,
}

/// The profile of the output: `ros1` for ROS 1 bags, `ros2` for sqlite3
/// bags, else the first MCAP file's own.
fn profile_of(log: &Log) -> String {
    match log.files.first().map(|f| f.format) {
        Some(Format::Ros1) => "ros1".into(),
        Some(Format::Sqlite3) => "ros2".into(),
        _ => log
            .files
            .first()
            .map(|f| f.header.profile.clone())
            .unwrap_or_default(),
    }
}

/// Whether a channel of `encoding` can go without a schema in its profile
/// (`json` can; `cdr` and `ros1` need theirs to be read).
fn needs_schema(encoding: &str) -> bool {
    matches!(encoding, "cdr" | "ros1" | "protobuf" | "flatbuffer")
}

/// rosbag2's serialized metadata `text` with its `compression_mode` and
/// `compression_format` emptied (the converted messages are plain).
fn without_compression(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let key = line.trim_start();
        let indent = &line[..line.len() - key.len()];
        match ["compression_mode:", "compression_format:"]
            .iter()
            .find(|k| key.starts_with(*k))
        {
            Some(k) => {
                out.push_str(indent);
                out.push_str(k);
                out.push_str(" ''");
                if line.ends_with('\n') {
                    out.push('\n');
                }
            }
            None => out.push_str(line),
        }
    }
    out
}

/// Convert `input` (any log [`Log::open`] reads) into the MCAP file `output`.
pub fn convert(input: &Path, output: &Path, opts: &ConvertOptions) -> Result<ConvertReport> {
    convert_with_progress(input, output, opts, &mut |_, _| {})
}

/// [`convert`], calling `progress(messages_done, messages_total)` now and then.
pub fn convert_with_progress(
    input: &Path,
    output: &Path,
    opts: &ConvertOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ConvertReport> {
    let log = Log::open_with(input, &opts.read)?;
    if let Some(f) = log.files.iter().find(|f| same_file(&f.path, output)) {
        return Err(IngestError::SameFile {
            input: f.path.clone(),
            output: output.to_owned(),
        });
    }
    if !opts.force && output.exists() {
        return Err(IngestError::OutputExists {
            path: output.to_owned(),
        });
    }
    let out = AtomicFile::new(output)?;
    let mut report = write_log(
        &log,
        BufWriter::new(out.try_clone()?),
        output,
        opts,
        progress,
    )?;
    report.output_size_bytes = out.commit(Replace::when(opts.force))?;
    Ok(report)
}

fn write_log<W: Write + Seek>(
    log: &Log,
    w: W,
    output: &Path,
    opts: &ConvertOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ConvertReport> {
    let werr = |e: mcap::McapError| IngestError::write(output, e);
    let profile = profile_of(log);
    let mut report = ConvertReport {
        input: log.path.clone(),
        output: output.to_owned(),
        input_format: log
            .files
            .first()
            .map(|f| f.format.storage_name())
            .unwrap_or("mcap")
            .to_owned(),
        profile: profile.clone(),
        warnings: log.warnings(),
        ..Default::default()
    };
    let mut writer = WriteOptions::new()
        .profile(profile)
        .library(concat!("puma-analyze convert ", env!("CARGO_PKG_VERSION")))
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .create(w)
        .map_err(werr)?;
    let mut out = Output {
        writer: &mut writer,
        path: output,
        report: &mut report,
    };
    // Channels first, so that a topic without messages is still listed.
    let channels = out.channels(log, &opts.topics)?;
    out.metadata(log)?;
    out.attachments(log, opts.read.max_record_bytes)?;
    let issues = out.messages(log, &channels, progress)?;
    report.warnings.extend(issues.iter().map(|e| e.to_string()));
    report.lost.add(&log.lost());
    let summary = writer.finish().map_err(werr)?;
    report.chunks = summary.chunk_indexes.len() as u64;
    report.schemas = summary.schemas.len() as u64;
    report.channels = summary.channels.len() as u64;
    let mut w = writer.into_inner();
    w.flush().map_err(|e| IngestError::io(output, e))?;
    report.partial = log.is_partial()
        || !report.lost.is_empty()
        || !report.skipped_topics.is_empty()
        || issues.iter().any(IngestError::is_damage);
    Ok(report)
}

/// The channels written: per channel of the log, its id in the output
/// (`None`: not converted), and the topics kept.
struct Written {
    ids: Vec<Option<u16>>,
    topics: BTreeSet<String>,
}

/// The output being written, and the report of what went into it.
struct Output<'a, W: Write + Seek> {
    writer: &'a mut mcap::Writer<W>,
    /// The output file, for errors.
    path: &'a Path,
    report: &'a mut ConvertReport,
}

impl<W: Write + Seek> Output<'_, W> {
    /// Write the schemas and channels of `topics` (empty: all), each
    /// schema once; a channel without a schema its encoding needs is
    /// skipped, with a warning. A topic the log does not have is an error.
    fn channels(&mut self, log: &Log, topics: &[String]) -> Result<Written> {
        let path = self.path;
        let werr = |e: mcap::McapError| IngestError::write(path, e);
        let wanted = |topic: &str| topics.is_empty() || topics.iter().any(|t| t == topic);
        let mut schema_ids: BTreeMap<(String, String, Vec<u8>), u16> = BTreeMap::new();
        let mut ids: Vec<Option<u16>> = vec![None; log.channels.len()];
        let mut kept_topics = BTreeSet::new();
        for c in log.channels.iter().filter(|c| wanted(&c.topic)) {
            let usable = c
                .schema
                .as_ref()
                .filter(|s| !(s.encoding.is_empty() && needs_schema(&c.message_encoding)));
            let sid = match usable {
                Some(s) => {
                    let key = (s.name.clone(), s.encoding.clone(), s.data.clone());
                    match schema_ids.get(&key) {
                        Some(&id) => id,
                        None => {
                            let id = self
                                .writer
                                .add_schema(&s.name, &s.encoding, &s.data)
                                .map_err(werr)?;
                            schema_ids.insert(key, id);
                            id
                        }
                    }
                }
                None if needs_schema(&c.message_encoding) => {
                    let why = format!(
                        "`{}` messages without a schema (no definition of its type was found; pass --msg-path DIR)",
                        c.message_encoding
                    );
                    self.report
                        .warnings
                        .push(format!("topic `{}`: not converted: {why}", c.topic));
                    self.report.skipped_topics.insert(c.topic.clone(), why);
                    continue;
                }
                None => 0,
            };
            let id = self
                .writer
                .add_channel(sid, &c.topic, &c.message_encoding, &c.metadata)
                .map_err(werr)?;
            ids[c.id] = Some(id);
            kept_topics.insert(c.topic.clone());
        }
        for t in topics {
            if !log.channels.iter().any(|c| &c.topic == t) {
                return Err(IngestError::UnknownTopics {
                    missing: vec![t.clone()],
                    available: log.topics(),
                });
            }
        }
        Ok(Written {
            ids,
            topics: kept_topics,
        })
    }

    /// Write every file's metadata records, each distinct one once
    /// (rosbag2's with its compression emptied where it was undone).
    fn metadata(&mut self, log: &Log) -> Result<()> {
        let path = self.path;
        let werr = |e: mcap::McapError| IngestError::write(path, e);
        let mut seen_metadata: BTreeSet<(String, Vec<(String, String)>)> = BTreeSet::new();
        for f in &log.files {
            for m in &f.metadata {
                let key = (
                    m.name.clone(),
                    m.metadata
                        .iter()
                        .map(|(k, v)| (k.clone(), v.clone()))
                        .collect(),
                );
                if seen_metadata.insert(key) {
                    let mut metadata = m.metadata.clone();
                    if m.name == "rosbag2" && f.compression.is_some() {
                        if let Some(text) = metadata.get_mut("serialized_metadata") {
                            *text = without_compression(text);
                        }
                    }
                    self.writer
                        .write_metadata(&Metadata {
                            name: m.name.clone(),
                            metadata,
                        })
                        .map_err(werr)?;
                    self.report.metadata += 1;
                }
            }
        }
        Ok(())
    }

    /// Copy every file's attachments; one that cannot be read (above
    /// `max_record_bytes`, damaged) is left out with a warning.
    fn attachments(&mut self, log: &Log, max_record_bytes: u64) -> Result<()> {
        let path = self.path;
        let werr = |e: mcap::McapError| IngestError::write(path, e);
        for f in &log.files {
            for a in &f.attachments {
                match f.read_attachment(a, max_record_bytes) {
                    Ok(att) => {
                        self.writer.attach(&att).map_err(werr)?;
                        self.report.attachments += 1;
                    }
                    Err(why) => self.report.warnings.push(format!(
                        "{}: attachment `{}` at offset {} not copied: {why}",
                        f.path.display(),
                        a.name,
                        a.offset
                    )),
                }
            }
        }
        Ok(())
    }

    /// Copy the messages of the channels written, in reading order, calling
    /// `progress` every 65536 and at the end; returns the stream's issues.
    fn messages(
        &mut self,
        log: &Log,
        channels: &Written,
        progress: &mut dyn FnMut(u64, u64),
    ) -> Result<Vec<IngestError>> {
        let path = self.path;
        let werr = |e: mcap::McapError| IngestError::write(path, e);
        let report = &mut *self.report;
        let total: u64 = log
            .channels
            .iter()
            .filter(|c| channels.ids[c.id].is_some())
            .map(|c| c.message_count)
            .sum();
        let mut issues = Vec::new();
        if !channels.topics.is_empty() {
            let filter = MessageFilter::new().topics(channels.topics.iter().cloned());
            let mut messages = log.messages(&filter)?;
            while let Some(m) = messages.next() {
                let m = m?;
                let Some(id) = channels.ids[m.channel.id] else {
                    continue;
                };
                let h = MessageHeader {
                    channel_id: id,
                    sequence: m.sequence,
                    log_time: m.log_time_ns,
                    publish_time: m.publish_time_ns,
                };
                self.writer
                    .write_to_known_channel(&h, m.data)
                    .map_err(werr)?;
                report.messages += 1;
                if report.messages % 65536 == 0 {
                    progress(report.messages, total);
                }
            }
            issues.extend(messages.take_issues());
            report.lost = messages.stats().lost;
        }
        progress(report.messages, total);
        Ok(issues)
    }
}
