//! Streaming messages: chunks are read one at a time through a buffered
//! reader, decompressed into reused buffers, and merged in log-time order,
//! whatever the file's layout.
//!
//! Within a file, chunks are taken in order of their start time and a
//! chunk is loaded only when its start time is not after the next message
//! to hand out, so overlapping chunks come out merged and memory stays at
//! the chunks that overlap at one time (one, in files written in order);
//! each chunk's messages are sorted when they are not in order. Chunks that
//! hold none of the wanted topics (per their index's message index offsets)
//! or end before the time range are skipped unread.
//!
//! Before a file's first message, one walk over its top-level records
//! ([`super::mcap::layout`], jumping over the chunks the summary lists) finds
//! the chunks the summary does not list (a writer that wrote no chunk
//! index: they join the merge above, indexed from their headers) and the
//! runs of ascending log time of the messages outside chunks. Each run is
//! read by its own scan of its byte range and the runs are merged, up to
//! 64 runs (a file written one topic after the other has one per topic).
//! Messages outside chunks in more runs than that (reversed, shuffled) are
//! read in passes over the file, each sorting the next
//! [`ReadOptions::sort_bytes`](super::ReadOptions::sort_bytes) of them (64
//! MiB by default; [`StreamStats::sort_passes`] counts the passes): memory
//! stays bounded, time grows with a pass per window.
//!
//! A corrupt chunk is skipped with an issue and its messages (those the
//! filter selects, where they can be counted from the message indexes) are
//! counted in [`StreamStats::lost`].

use std::collections::BTreeMap;
use std::path::Path;

use super::contract::{MessageFilter, RawStream, StreamStats, FILTERED, NO_CHANNEL};
use super::error::{IngestError, Result};
use super::format::Format;
use super::frames::{self, Frames};
use mcap::records::ChunkIndex;

use super::log::{Channel, Log};
use super::mcap::layout::LooseOrder;
use super::mcap::load::{skip_ranges, FileCtx, Loaded, Loader, Loose};
use super::mcap::prefetch::Prefetch;
use super::mcap::records;
use super::mcap::scan::{ScanOptions, Scanner};

/// One message, borrowed from the stream until its next call.
#[derive(Debug, Clone, Copy)]
pub struct Message<'a> {
    /// Its channel.
    pub channel: &'a Channel,
    /// Sequence number (0 when the writer does not set it).
    pub sequence: u32,
    /// Log (receive) time.
    pub log_time_ns: u64,
    /// Publish time.
    pub publish_time_ns: u64,
    /// The serialized message; empty when withheld.
    pub data: &'a [u8],
    /// The serialized message's length in the file, bytes (`data.len()`
    /// unless withheld).
    pub size: u64,
}

impl Message<'_> {
    /// Whether the data was withheld, being larger than the filter's
    /// [`MessageFilter::max_data_bytes`].
    pub fn withheld(&self) -> bool {
        self.data.len() as u64 != self.size
    }
}

/// A ROS 1 bag's or sqlite3 database's messages, from its format's reader.
struct RawFile<'log> {
    stream: Box<dyn RawStream + 'log>,
    /// File channel id to log channel (or a marker), as `FileCtx::accept`.
    accept: Vec<u32>,
}

/// The file being read, by its format.
enum Open<'log> {
    Raw(RawFile<'log>),
    Mcap(FileStream<'log>),
}

/// An MCAP file's stream: the chunk plan, the loaded chunks, the runs of
/// messages outside chunks.
struct FileStream<'log> {
    ctx: FileCtx,
    /// The summary's chunks and those only the walk found, by start time.
    plan: Vec<&'log ChunkIndex>,
    next_plan: usize,
    /// Loaded chunks with messages left, in load order.
    active: Vec<Loaded>,
    /// The runs of messages outside chunks, in file order (or one source
    /// sorting all of them).
    loose: Vec<Loose>,
    /// The worker loading `plan` ahead, when read-ahead is on.
    ahead: Option<Prefetch>,
}

impl FileStream<'_> {
    /// The earliest message at the head of the loaded chunks and the
    /// loose runs, with its log time (ns); the first of equal ones.
    #[inline]
    fn earliest(&self) -> Option<(u64, Last)> {
        let mut best: Option<(u64, Last)> = None;
        for (i, l) in self.active.iter().enumerate() {
            let t = l.entries[l.cur].log_time;
            if best.is_none_or(|(b, _)| t < b) {
                best = Some((t, Last::Chunk(i)));
            }
        }
        for (i, lo) in self.loose.iter().enumerate() {
            if let Some((t, _, _, _)) = lo.head {
                if best.is_none_or(|(b, _)| t < b) {
                    best = Some((t, Last::Loose(i)));
                }
            }
        }
        best
    }
}

#[derive(Clone, Copy)]
enum Last {
    None,
    Chunk(usize),
    Loose(usize),
    Raw,
}

/// The message stream of [`Log::messages`]: call [`Messages::next`] in a
/// `while let` loop.
pub struct Messages<'log> {
    log: &'log Log,
    filter: MessageFilter,
    /// Per log channel: wanted.
    wanted: Vec<bool>,
    next_file: usize,
    cur: Option<FileStream<'log>>,
    /// The ROS 1 or sqlite3 file being read (then `cur` is `None`).
    raw: Option<RawFile<'log>>,
    last: Last,
    loader: Loader,
    stats: StreamStats,
    issues: Vec<IngestError>,
    /// The message decompressed last (rosbag2 message compression).
    frames: Frames,
}

/// The message `last` names in `fs`: log time, publish time, sequence,
/// log channel, data as stored.
fn current<'a>(
    fs: Option<&'a FileStream<'_>>,
    raw: Option<&'a RawFile<'_>>,
    last: Last,
) -> Option<(u64, u64, u32, u32, &'a [u8], u64)> {
    match last {
        Last::Chunk(i) => {
            let l = fs?.active.get(i)?;
            let (h, data) = records::message(l.body())?;
            let size = data.len() as u64;
            Some((
                h.log_time,
                h.publish_time,
                h.sequence,
                l.entries[l.cur].channel,
                data,
                size,
            ))
        }
        Last::Loose(i) => {
            let lo = fs?.loose.get(i)?;
            let (t, p, s, c) = lo.head?;
            Some((t, p, s, c, &lo.data[..], lo.size))
        }
        Last::Raw => {
            let raw = raw?;
            let m = raw.stream.current();
            let c = *raw.accept.get(m.channel as usize)?;
            Some((
                m.log_time_ns,
                m.publish_time_ns,
                m.sequence,
                c,
                m.data,
                m.size,
            ))
        }
        Last::None => None,
    }
}

impl Log {
    /// Stream the messages selected by `filter`, in log-time order within
    /// each file, files in order. Fails when a topic asked for is not in
    /// the log.
    pub fn messages(&self, filter: &MessageFilter) -> Result<Messages<'_>> {
        Messages::new(self, filter)
    }
}

impl<'log> Messages<'log> {
    pub(crate) fn new(log: &'log Log, filter: &MessageFilter) -> Result<Self> {
        let mut wanted = vec![filter.topics.is_empty(); log.channels.len()];
        let mut missing = Vec::new();
        for t in &filter.topics {
            let mut found = false;
            for c in log.channels.iter().filter(|c| &c.topic == t) {
                wanted[c.id] = true;
                found = true;
            }
            if !found && !missing.contains(t) {
                missing.push(t.clone());
            }
        }
        if !missing.is_empty() {
            return Err(IngestError::UnknownTopics {
                missing,
                available: log.topics(),
            });
        }
        Ok(Messages {
            log,
            filter: filter.clone(),
            wanted,
            next_file: 0,
            cur: None,
            raw: None,
            last: Last::None,
            loader: Loader::new(&log.options),
            stats: StreamStats::default(),
            issues: Vec::new(),
            frames: Frames::default(),
        })
    }

    /// Counts so far.
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    /// Issues met since the last call (corrupt chunks, unknown channels).
    pub fn take_issues(&mut self) -> Vec<IngestError> {
        std::mem::take(&mut self.issues)
    }

    /// The next message, `None` at the end. `Err` only for I/O errors, and
    /// [`IngestError::Cancelled`] once [`crate::cancel`] is requested
    /// (checked at every message); the stream ends after an `Err`.
    ///
    /// A message rosbag2 compressed (`compression_mode: message`: a zstd
    /// frame on a `cdr` channel, see `frames`) comes out decompressed; a
    /// damaged frame is an issue naming file, topic and log time, counted
    /// in [`StreamStats::lost`] and skipped.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Result<Message<'_>>> {
        let decompressed = loop {
            match self.advance() {
                Ok(true) => {}
                Ok(false) => return None,
                Err(e) => {
                    self.cur = None;
                    self.raw = None;
                    self.next_file = self.log.files.len();
                    return Some(Err(e));
                }
            }
            let (log_time_ns, _, _, channel, data, size) =
                current(self.cur.as_ref(), self.raw.as_ref(), self.last)?;
            let channel = self.log.channels.get(channel as usize)?;
            if self.filter.withholds(size)
                || !frames::is_compressed(&channel.message_encoding, data)
            {
                break false;
            }
            match self
                .frames
                .decompress(data, self.log.options.max_record_bytes)
            {
                Ok(()) => break true,
                Err(reason) => {
                    self.stats.lost.messages += 1;
                    self.issues.push(IngestError::Compression {
                        path: self.log.files[self.next_file - 1].path.clone(),
                        what: format!(
                            "topic `{}`: message at log time {log_time_ns} ns (rosbag2 message compression)",
                            channel.topic
                        ),
                        reason: format!("{reason}; skipped"),
                    });
                }
            }
        };
        self.stats.messages += 1;
        let (log_time_ns, publish_time_ns, sequence, channel, mut data, size) =
            current(self.cur.as_ref(), self.raw.as_ref(), self.last)?;
        if self.filter.withholds(size) {
            data = &[];
            self.stats.withheld += 1;
            self.stats.withheld_bytes += size;
        } else if decompressed {
            data = &self.frames.out;
        }
        let channel = self.log.channels.get(channel as usize)?;
        Some(Ok(Message {
            channel,
            sequence,
            log_time_ns,
            publish_time_ns,
            data,
            size,
        }))
    }

    /// Move to the next message; false at the end.
    fn advance(&mut self) -> Result<bool> {
        // Not once ended (after an `Err` too): a loop that skips errors ends.
        if self.cur.is_some() || self.raw.is_some() || self.next_file < self.log.files.len() {
            crate::cancel::check()?;
        }
        self.step_past_last();
        loop {
            if self.cur.is_none() && self.raw.is_none() {
                if self.next_file >= self.log.files.len() {
                    return Ok(false);
                }
                let fi = self.next_file;
                self.next_file += 1;
                match self.open_file(fi)? {
                    Open::Raw(r) => self.raw = Some(r),
                    Open::Mcap(fs) => self.cur = Some(fs),
                }
            }
            if let Some(raw) = self.raw.as_mut() {
                if raw.stream.advance(
                    &self.filter,
                    &raw.accept,
                    &mut self.stats,
                    &mut self.issues,
                )? {
                    self.last = Last::Raw;
                    return Ok(true);
                }
                self.raw = None;
                continue;
            }
            let log = self.log;
            let summary = &log.files[self.next_file - 1];
            let Some(fs) = self.cur.as_mut() else {
                continue;
            };
            for lo in fs.loose.iter_mut() {
                if lo.head.is_none() && !lo.done {
                    lo.pull(&mut fs.ctx, &self.filter, &mut self.stats, &mut self.issues)?;
                }
            }
            let best = fs.earliest();
            if let Some(&c) = fs.plan.get(fs.next_plan) {
                if best.is_none_or(|(b, _)| c.message_start_time <= b) {
                    fs.next_plan += 1;
                    let loaded = match fs.ahead.as_mut() {
                        Some(ahead) => {
                            let p = ahead.next()?;
                            self.stats.add_loaded(&p.stats);
                            self.issues.extend(p.issues);
                            p.result?
                        }
                        None => self.loader.load(
                            &mut fs.ctx,
                            c,
                            &self.filter,
                            &mut self.stats,
                            &mut self.issues,
                        )?,
                    };
                    if let Some(l) = loaded {
                        fs.active.push(l);
                    }
                    continue;
                }
            }
            match best {
                Some((_, src)) => {
                    self.last = src;
                    return Ok(true);
                }
                None => {
                    if let Some(fs) = self.cur.take() {
                        self.close_file(fs, &summary.path)?;
                    }
                }
            }
        }
    }

    /// Let go of the message handed out last: its chunk's buffer goes back
    /// to be reused once all its messages are out.
    #[inline]
    fn step_past_last(&mut self) {
        if let Some(fs) = self.cur.as_mut() {
            match self.last {
                Last::Chunk(i) => {
                    let l = &mut fs.active[i];
                    l.cur += 1;
                    if l.cur == l.entries.len() {
                        let l = fs.active.remove(i);
                        match &fs.ahead {
                            Some(ahead) => ahead.recycle(l.buf),
                            None => self.loader.recycle(l.buf),
                        }
                    }
                }
                Last::Loose(i) => {
                    if let Some(lo) = fs.loose.get_mut(i) {
                        lo.head = None;
                    }
                }
                Last::Raw | Last::None => {}
            }
        }
        self.last = Last::None;
    }

    /// The file at `path` has no message left: count the messages of
    /// unknown channels (the read-ahead worker's too) as lost, and keep
    /// the chunks' buffers.
    fn close_file(&mut self, mut fs: FileStream<'log>, path: &Path) -> Result<()> {
        if let Some(ahead) = fs.ahead.take() {
            for (id, (offset, count)) in ahead.finish()? {
                let e = fs.ctx.unknown.entry(id).or_insert((offset, 0));
                e.0 = e.0.min(offset);
                e.1 += count;
            }
        }
        for (channel, (offset, count)) in fs.ctx.unknown {
            self.stats.lost.messages += count;
            self.issues.push(IngestError::UnknownChannel {
                path: path.to_owned(),
                offset,
                channel,
                count,
            });
        }
        for l in fs.active {
            self.loader.recycle(l.buf);
        }
        Ok(())
    }

    fn open_file(&self, fi: usize) -> Result<Open<'log>> {
        let log = self.log;
        let s = &log.files[fi];
        let accept = log.channel_maps[fi]
            .iter()
            .map(|&c| {
                if c == NO_CHANNEL || self.wanted[c as usize] {
                    c
                } else {
                    FILTERED
                }
            })
            .collect::<Vec<_>>();
        match s.format {
            Format::Mcap => {}
            #[cfg(feature = "ros1")]
            Format::Ros1 => {
                let stream = super::ros1::open_stream(s, &log.options)?;
                return Ok(Open::Raw(RawFile { stream, accept }));
            }
            #[cfg(feature = "sqlite")]
            Format::Sqlite3 => {
                let stream = super::sqlite::open_stream(s, &log.options)?;
                return Ok(Open::Raw(RawFile { stream, accept }));
            }
            // A summary of a format this build leaves out is never made.
            #[allow(unreachable_patterns)]
            _ => {}
        }
        let layout = log.layout(fi)?;
        let file = s.open_file()?;
        let mut plan: Vec<&ChunkIndex> = s.chunks.iter().chain(&layout.chunks).collect();
        plan.sort_by_key(|c| (c.message_start_time, c.chunk_start_offset));
        let skip = skip_ranges(plan.iter().copied(), &s.bad_chunks);
        let opts = |stop_at: u64| ScanOptions::for_loose(&log.options, skip.clone(), stop_at);
        let loose = match &layout.loose {
            LooseOrder::None => Vec::new(),
            LooseOrder::Runs(starts) => {
                let mut runs = Vec::with_capacity(starts.len());
                for (k, &start) in starts.iter().enumerate() {
                    let stop = starts.get(k + 1).copied().unwrap_or(s.data_end);
                    let scanner = Scanner::new(s.open_file()?, opts(stop))
                        .message_cap(self.filter.max_data_bytes);
                    runs.push(Loose::run(scanner.start_at(start)));
                }
                runs
            }
            LooseOrder::Unordered { .. } => {
                vec![Loose::sorted(s, opts(s.data_end), log.options.sort_bytes)]
            }
        };
        let ahead = if log.options.read_ahead > 0 && plan.len() >= 2 {
            Some(Prefetch::spawn(
                s,
                accept.clone(),
                plan.iter().map(|c| (*c).clone()).collect(),
                self.filter.clone(),
                &log.options,
                log.options.read_ahead,
            )?)
        } else {
            None
        };
        Ok(Open::Mcap(FileStream {
            ahead,
            ctx: FileCtx {
                file,
                accept,
                unknown: BTreeMap::new(),
            },
            plan,
            next_plan: 0,
            active: Vec::new(),
            loose,
        }))
    }
}
