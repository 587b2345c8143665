//! Recovery: rewrite what can be read of a damaged MCAP file (cut off
//! mid-write, corrupt chunks) as a valid, indexed one: zstd chunks, message
//! indexes, summary with statistics, and the schemas, channels, metadata
//! and attachments that survived.
//!
//! The input is scanned linearly ([`super::scan`]); every intact chunk and
//! every message outside chunks is kept, in file order. When the input is
//! cut off inside a chunk (a writer that streams its chunks, killed), the
//! complete records of what was written of that chunk are kept too
//! ([`RecoverReport::salvaged_messages`]). A corrupt chunk is dropped
//! whole. The output is written to a temporary file beside it and renamed
//! into place when complete; the input is never written to.

use std::collections::{BTreeMap, BTreeSet};
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{Channel, MessageHeader, SchemaHeader};
use mcap::{Compression, WriteOptions};
use serde::Serialize;

use super::records;
use super::scan::{Event, Finish, ScanOptions, Scanner};
use crate::atomic::{AtomicFile, Replace};
use crate::ingest::error::{Cut, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::options::ReadOptions;
use crate::ingest::summary::Lost;

/// Options of [`recover`].
#[derive(Debug, Clone, Default)]
pub struct RecoverOptions {
    /// Replace an existing output.
    pub force: bool,
    /// Reading limits and checks.
    pub read: ReadOptions,
}

impl RecoverOptions {
    /// Defaults: no overwrite.
    pub fn new() -> Self {
        Self::default()
    }

    /// Allow replacing an existing output.
    pub fn force(mut self, force: bool) -> Self {
        self.force = force;
        self
    }
}

/// What [`recover`] saved and lost.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecoverReport {
    /// The input.
    pub input: PathBuf,
    /// The output written.
    pub output: PathBuf,
    /// Input size.
    pub input_size_bytes: u64,
    /// Output size.
    pub output_size_bytes: u64,
    /// Messages written.
    pub messages: u64,
    /// Of which were outside chunks in the input.
    pub loose_messages: u64,
    /// Of which were salvaged from the chunk the input is cut off in: the
    /// complete records of what was written of it, unverified (the chunk's
    /// CRC covers bytes that were never written).
    pub salvaged_messages: u64,
    /// Schemas written.
    pub schemas: u64,
    /// Channels written.
    pub channels: u64,
    /// Intact chunks read from the input.
    pub chunks_read: u64,
    /// Chunks in the output.
    pub chunks_written: u64,
    /// Metadata records written.
    pub metadata: u64,
    /// Attachments written.
    pub attachments: u64,
    /// Corrupt chunks and the messages in them.
    pub lost: Lost,
    /// Bytes at the end of the input that could not be used.
    pub bytes_lost: u64,
    /// Where the input is cut off, if it is.
    pub truncation: Option<String>,
    /// Problems met, as sentences.
    pub issues: Vec<String>,
}

/// Recover `input` into `output`: every intact chunk and loose message, the
/// complete records of a cut-off last chunk, and the schemas, channels,
/// metadata and attachments that survived, into a temporary file beside
/// `output` renamed into place when complete. Refuses
/// to write over the input, and over an existing output unless
/// [`RecoverOptions::force`].
pub fn recover(input: &Path, output: &Path, opts: &RecoverOptions) -> Result<RecoverReport> {
    if input.is_dir() {
        return Err(IngestError::UnsupportedBag {
            path: input.to_owned(),
            reason: "recover reads one .mcap file; recover the splits of a bag one at a time"
                .into(),
        });
    }
    let file = BagFile::open(input)?;
    if same_file(input, output) {
        return Err(IngestError::SameFile {
            input: input.to_owned(),
            output: output.to_owned(),
        });
    }
    if !opts.force && output.exists() {
        return Err(IngestError::OutputExists {
            path: output.to_owned(),
        });
    }
    let out = AtomicFile::new(output)?;
    let mut report = recover_into(file, BufWriter::new(out.try_clone()?), output, opts)?;
    report.output_size_bytes = out.commit(Replace::when(opts.force))?;
    Ok(report)
}
/// Whether `a` and `b` name the same file (through links, `..`, hard links).
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            if ma.dev() == mb.dev() && ma.ino() == mb.ino() {
                return true;
            }
        }
    }
    let canon = |p: &Path| -> Option<PathBuf> {
        if let Ok(c) = p.canonicalize() {
            return Some(c);
        }
        let parent = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.canonicalize().ok()?,
            _ => std::env::current_dir().ok()?,
        };
        Some(parent.join(p.file_name()?))
    };
    match (canon(a), canon(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

type SchemaContent = (String, String, Vec<u8>);

fn recover_into<W: Write + Seek>(
    mut file: BagFile,
    w: W,
    output: &Path,
    opts: &RecoverOptions,
) -> Result<RecoverReport> {
    let input = file.path().to_owned();
    let len = file.len();
    if len == 0 {
        return Err(IngestError::EmptyFile { path: input });
    }
    let mut magic = vec![0u8; len.min(8) as usize];
    file.read_at(0, &mut magic)?;
    if magic[..] != mcap::MAGIC[..magic.len()] {
        return Err(super::summary::bad_magic(&mut file, &magic));
    }
    let writer = WriteOptions::new()
        .profile(header_profile(&mut file))
        .library(concat!("puma-analyze recover ", env!("CARGO_PKG_VERSION")))
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .create(w)
        .map_err(werr(output))?;
    let mut scanner = Scanner::new(file, ScanOptions::for_recover(&opts.read));
    let mut rw = Rewrite::new(writer, input, output, len);
    while let Some(ev) = scanner.next_event() {
        // The writer is dropped unwritten, its temporary file removed.
        crate::cancel::check()?;
        let ev = ev?;
        if !matches!(ev, Event::MessageIndex { .. }) {
            rw.uncounted_bad = false;
        }
        match ev {
            Event::Schema { header, data, .. } => rw.schema(&header, data)?,
            Event::Channel { channel, .. } => rw.channel(&channel)?,
            Event::Message {
                header,
                data,
                offset,
                chunk,
                ..
            } => rw.message(header, data, offset, chunk.is_none())?,
            Event::ChunkStart(seen) => {
                rw.salvaging = seen.salvaged;
                if !seen.salvaged {
                    rw.report.chunks_read += 1;
                }
            }
            Event::BadChunk { error, messages } => rw.bad_chunk(&error, messages),
            Event::MessageIndex { count, .. } => rw.message_index(count),
            Event::Metadata(metadata) => {
                rw.writer.write_metadata(&metadata).map_err(werr(output))?;
                rw.report.metadata += 1;
            }
            Event::Attachment {
                header, data_len, ..
            } => {
                let name = header.name.clone();
                let writer = &mut rw.writer;
                writer
                    .start_attachment(data_len, header)
                    .map_err(werr(output))?;
                let crc_ok = scanner
                    .copy_attachment(|b| writer.put_attachment_bytes(b).map_err(werr(output)))?;
                writer.finish_attachment().map_err(werr(output))?;
                if !crc_ok {
                    rw.issues
                        .push(format!("attachment `{name}` fails its CRC; kept as read"));
                }
                rw.report.attachments += 1;
            }
            Event::BadRecord(e) => rw.issues.push(e.to_string()),
            Event::End(Finish::Truncated(cut)) => rw.truncated(cut),
            Event::End(_)
            | Event::Header(_)
            | Event::ChunkEnd
            | Event::ChunkSkipped { .. }
            | Event::Other => {}
        }
    }
    rw.finish()
}

/// The profile of the input's header record, empty if it has none.
fn header_profile(file: &mut BagFile) -> String {
    let mut buf = Vec::new();
    if let Ok(op) = file.read_record_at(8, 1 << 20, &mut buf) {
        if op == mcap::records::op::HEADER {
            if let Ok(h) = records::header(&buf) {
                return h.profile;
            }
        }
    }
    String::new()
}

/// The error of a failed write to `output`.
fn werr(output: &Path) -> impl Fn(mcap::McapError) -> IngestError + '_ {
    move |e| IngestError::write(output, e)
}

/// The output being written, and what the scan has met so far.
struct Rewrite<'a, W: Write + Seek> {
    writer: mcap::Writer<W>,
    input: PathBuf,
    output: &'a Path,
    /// Input size in bytes.
    len: u64,
    report: RecoverReport,
    issues: Vec<String>,
    /// Input schema id to output id and content (name, encoding, data).
    schemas: BTreeMap<u16, (u16, SchemaContent)>,
    /// Input channel id to output id.
    channels: BTreeMap<u16, u16>,
    /// Channels dropped for want of their schema, reported once each.
    dropped_channels: BTreeSet<u16>,
    /// Messages of channels never defined: per channel id, the first
    /// message's offset and the count.
    unknown: BTreeMap<u16, (u64, u64)>,
    /// The records just before were a corrupt chunk whose messages were not
    /// counted: the message indexes that follow count them.
    uncounted_bad: bool,
    /// The messages reported are from the salvaged chunk the input ends in.
    salvaging: bool,
}

impl<'a, W: Write + Seek> Rewrite<'a, W> {
    fn new(writer: mcap::Writer<W>, input: PathBuf, output: &'a Path, len: u64) -> Self {
        Rewrite {
            writer,
            report: RecoverReport {
                input: input.clone(),
                output: output.to_owned(),
                input_size_bytes: len,
                ..Default::default()
            },
            input,
            output,
            len,
            issues: Vec::new(),
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            dropped_channels: BTreeSet::new(),
            unknown: BTreeMap::new(),
            uncounted_bad: false,
            salvaging: false,
        }
    }

    /// Write a schema the first time its id is met; a second, different
    /// one under the same id is an issue.
    fn schema(&mut self, header: &SchemaHeader, data: &[u8]) -> Result<()> {
        let content = (header.name.clone(), header.encoding.clone(), data.to_vec());
        match self.schemas.get(&header.id) {
            Some((_, old)) if *old == content => {}
            Some(_) => self.issues.push(format!(
                "schema {} is defined twice with different contents; the first is kept",
                header.id
            )),
            None => {
                let id = self
                    .writer
                    .add_schema(&header.name, &header.encoding, data)
                    .map_err(werr(self.output))?;
                self.schemas.insert(header.id, (id, content));
            }
        }
        Ok(())
    }

    /// Write a channel the first time its id is met, if its schema was
    /// written; otherwise it is dropped, with an issue.
    fn channel(&mut self, channel: &Channel) -> Result<()> {
        if self.channels.contains_key(&channel.id) {
            return Ok(());
        }
        let schema_id = if channel.schema_id == 0 {
            Some(0)
        } else {
            self.schemas.get(&channel.schema_id).map(|(id, _)| *id)
        };
        match schema_id {
            Some(sid) => {
                let id = self
                    .writer
                    .add_channel(
                        sid,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )
                    .map_err(werr(self.output))?;
                self.channels.insert(channel.id, id);
            }
            None => {
                if self.dropped_channels.insert(channel.id) {
                    self.issues.push(
                        IngestError::MissingSchema {
                            path: self.input.clone(),
                            channel: channel.id,
                            topic: channel.topic.clone(),
                            schema: channel.schema_id,
                        }
                        .to_string(),
                    );
                }
            }
        }
        Ok(())
    }

    /// Write a message of a written channel; one of a channel never
    /// defined is counted as lost.
    #[inline]
    fn message(
        &mut self,
        header: MessageHeader,
        data: &[u8],
        offset: u64,
        loose: bool,
    ) -> Result<()> {
        match self.channels.get(&header.channel_id) {
            Some(&id) => {
                let h = MessageHeader {
                    channel_id: id,
                    ..header
                };
                self.writer
                    .write_to_known_channel(&h, data)
                    .map_err(werr(self.output))?;
                self.report.messages += 1;
                if loose {
                    self.report.loose_messages += 1;
                } else if self.salvaging {
                    self.report.salvaged_messages += 1;
                }
            }
            None => {
                self.unknown
                    .entry(header.channel_id)
                    .or_insert((offset, 0))
                    .1 += 1
            }
        }
        Ok(())
    }

    /// A corrupt chunk, lost with its messages (counted by the message
    /// indexes that follow when the chunk cannot tell).
    fn bad_chunk(&mut self, error: &IngestError, messages: Option<u64>) {
        self.issues.push(error.to_string());
        if self.report.lost.corrupt_chunk(messages) {
            self.uncounted_bad = true;
        }
    }

    /// A message index of `count` messages: those of the corrupt chunk
    /// before it, if that one's were not counted.
    fn message_index(&mut self, count: u64) {
        if self.uncounted_bad {
            let lost = &mut self.report.lost;
            lost.messages += count;
            if lost.chunks_uncounted > 0 && count > 0 {
                lost.chunks_uncounted -= 1;
            }
        }
    }

    /// The input ends at `cut`: the bytes after the last usable record are lost.
    fn truncated(&mut self, cut: Cut) {
        let from = cut.lost_from(self.len);
        self.report.bytes_lost = self.len.saturating_sub(from);
        self.report.truncation = Some(
            IngestError::Truncated {
                path: self.input.clone(),
                at: self.len,
                cut,
            }
            .to_string(),
        );
    }

    /// Count the messages of unknown channels as lost, write the summary
    /// and flush the output.
    fn finish(mut self) -> Result<RecoverReport> {
        for (channel, (offset, count)) in std::mem::take(&mut self.unknown) {
            self.report.lost.messages += count;
            self.issues.push(
                IngestError::UnknownChannel {
                    path: self.input.clone(),
                    offset,
                    channel,
                    count,
                }
                .to_string(),
            );
        }
        let summary = self.writer.finish().map_err(werr(self.output))?;
        self.report.chunks_written = summary.chunk_indexes.len() as u64;
        self.report.schemas = summary.schemas.len() as u64;
        self.report.channels = summary.channels.len() as u64;
        let mut w = self.writer.into_inner();
        w.flush().map_err(|e| IngestError::io(self.output, e))?;
        self.report.issues = self.issues;
        Ok(self.report)
    }
}
