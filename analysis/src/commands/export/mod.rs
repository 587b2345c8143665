//! `puma-analyze export PATH -o DIR`: each topic as a table (one row a
//! message, nested fields and arrays flattened into named columns, time in
//! ns and in s), written as Parquet or CSV through polars in bounded
//! batches, each file renamed into place when complete.
//!
//! Each topic's file is named one-to-one from the topic, and
//! `manifest.json` beside the tables says which file holds which topic
//! ([`manifest`]).
//!
//! What was found damaged or not decoded is printed on stderr and, with
//! `--json`, in the object printed (`{"files": [{"topic", "type", "file",
//! "rows"}], "partial": bool, "warnings": [...]}`, the files as in the
//! manifest, by their path); the status is 4 when part of the input could
//! not be read or decoded.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};
use indicatif::ProgressBar;

use super::{Context, Status};
use crate::export::Format;
use crate::ingest::{Channel, IngestError, Log, MessageFilter, Messages};

mod fanout;
pub mod manifest;
pub mod memory;
mod tables;

use crate::export::writer::Target;
use fanout::Fanout;
use tables::{Outcome, Row, Tables, Written};

/// Arguments of `export`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// A log: an .mcap, .db3 (rosbag2 sqlite3) or .bag (ROS 1) file, or a
    /// rosbag2 bag directory (mcap or sqlite3 storage).
    pub path: PathBuf,
    /// Output directory (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Table format.
    #[arg(long, value_enum, default_value = "parquet")]
    pub format: Format,
    /// Only these topics (repeatable; default: all decodable topics).
    #[arg(long = "topic", value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// Replace existing output files.
    #[arg(long)]
    pub force: bool,
    /// Print the files written, whether the result is partial, and the
    /// warnings, as JSON.
    #[arg(long)]
    pub json: bool,
    /// Decode every message into a value tree first (the generic path the
    /// fast CDR path is tested against; same output, slower).
    #[arg(long, hide = true)]
    pub generic: bool,
}

/// Messages between two updates of the progress bar.
const PROGRESS_EVERY: u64 = 4096;

/// Threads that build tables beside the reading thread: none (the tables
/// are built on the reading thread) when there is one core, no topic, or
/// under `--generic` (the reference path); else two per core (the topics
/// differ in cost, and more sets than cores even out the load), at most
/// one per topic, so that even one topic's table is built beside the read.
fn worker_count(generic: bool, topics: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores <= 1 || generic || topics == 0 {
        return 0;
    }
    (2 * cores).min(topics).min(8)
}

/// Runs `export`.
pub fn run(args: &ExportArgs, ctx: &Context) -> Result<Status> {
    let log = Log::open_with(&args.path, &ctx.read)?;
    let mut warnings = log.warnings();
    for w in &warnings {
        ctx.warn(w);
    }
    let chosen = chosen_topics(&args.path, &args.topics, &log)?;
    std::fs::create_dir_all(&args.output).with_context(|| args.output.display().to_string())?;
    let files = manifest::targets(&args.output, &chosen, args.format, args.force)?;
    let request = Request {
        topics: &chosen,
        targets: files
            .iter()
            .map(|(t, p)| {
                let target = Target::File {
                    path: p.clone(),
                    format: args.format,
                };
                (t.clone(), target)
            })
            .collect(),
        filter: MessageFilter::new().topics(chosen.clone()),
        batch_rows: crate::export::BATCH_ROWS,
        generic: args.generic,
    };
    let built = build(&log, &request, ctx, &mut warnings)?;
    let written = write_manifest(args, &log, &files, built.written, ctx, &mut warnings)?;
    failed_warnings(&built.failed, ctx, &mut warnings);
    let partial = built.partial || !built.failed.is_empty();
    if args.json {
        let v = serde_json::json!({"files": written, "partial": partial, "warnings": warnings});
        writeln!(
            std::io::stdout().lock(),
            "{}",
            serde_json::to_string_pretty(&v)?
        )?;
    }
    Ok(Status::partial_if(partial))
}

/// The tables one pass builds: which topics, where each goes, which
/// messages (the filter's topics and time window), in what batches, and
/// whether through the generic path.
struct Request<'r> {
    topics: &'r [String],
    targets: BTreeMap<String, Target>,
    filter: MessageFilter,
    batch_rows: usize,
    generic: bool,
}

/// What one pass built.
struct Built {
    /// The tables, in topic order.
    written: Vec<Written>,
    /// Per topic: messages that could not be decoded.
    failed: BTreeMap<String, u64>,
    /// Whether part of the log could not be read (damage, a read error);
    /// decode failures are in `failed`.
    partial: bool,
}

/// One pass over `log` into the tables of `request` (on this thread or
/// fanned out to workers), with a progress bar unless quiet; what went
/// wrong is warned and added to `warnings`.
fn build(
    log: &Log,
    request: &Request<'_>,
    ctx: &Context,
    warnings: &mut Vec<String>,
) -> Result<Built> {
    let t0 = log.time_range_ns().map_or(0, |r| r.0);
    let workers = worker_count(request.generic, request.topics.len());
    let mut stream = log.messages(&request.filter)?;
    let total = log
        .channels
        .iter()
        .filter(|c| request.targets.contains_key(&c.topic))
        .map(|c| c.message_count)
        .sum();
    let mut pass = Pass {
        request,
        t0,
        pb: super::progress::bar(
            total,
            ctx.quiet,
            "export [{elapsed_precise}] [{bar:30}] {pos}/{len} messages, ETA {eta}",
        ),
        ctx,
        warnings,
        read_error: false,
    };
    let outcome = if workers == 0 {
        pass.serial(&mut stream)?
    } else {
        pass.fanout(&mut stream, &log.channels, request.topics, workers)?
    };
    let read_error = pass.read_error;
    for (_, e) in &outcome.failures {
        ctx.warn(e);
    }
    // A channel whose messages cannot be decoded (no schema, a schema
    // that does not parse) is not in the tables: the result is partial,
    // as `cat`'s is.
    let mut undecodable = false;
    for e in stream
        .take_issues()
        .into_iter()
        .chain(outcome.issues.into_iter().map(|(_, e)| e))
    {
        undecodable |= matches!(e, IngestError::UnsupportedChannel { .. });
        ctx.warn(&e);
        warnings.push(e.to_string());
    }
    Ok(Built {
        written: outcome.written,
        failed: outcome.failed,
        partial: log.is_partial() || !stream.stats().lost.is_empty() || read_error || undecodable,
    })
}

/// Warns of the messages of each topic that could not be decoded.
fn failed_warnings(failed: &BTreeMap<String, u64>, ctx: &Context, warnings: &mut Vec<String>) {
    for (t, n) in failed {
        let w = format!("{n} messages on {t} could not be decoded and were not exported");
        ctx.warn(&w);
        warnings.push(w);
    }
}

/// The topics to export, each once, in the order given (default: all);
/// `Err` naming the log's topics when one is not in the log.
fn chosen_topics(path: &std::path::Path, asked: &[String], log: &Log) -> Result<Vec<String>> {
    let topics = log.topics();
    for t in asked {
        if !topics.contains(t) {
            bail!(
                "{}: no topic {t}; the log has: {}",
                path.display(),
                topics.join(", ")
            );
        }
    }
    let mut chosen: Vec<String> = if asked.is_empty() {
        topics.clone()
    } else {
        asked.to_vec()
    };
    // A topic given twice is one table.
    let mut seen = std::collections::BTreeSet::new();
    chosen.retain(|t| seen.insert(t.clone()));
    Ok(chosen)
}

/// One pass over the stream into the tables, on this thread or fanned out
/// to workers: the progress bar, and the read errors noted as warnings.
struct Pass<'a> {
    request: &'a Request<'a>,
    /// The log's first time, ns (the tables' time in s counts from it).
    t0: u64,
    pb: ProgressBar,
    ctx: &'a Context,
    warnings: &'a mut Vec<String>,
    /// Whether a message could not be read.
    read_error: bool,
}

impl<'a> Pass<'a> {
    /// A read error, skipped: warned, noted, and the result partial.
    fn on_error(&mut self, e: IngestError) {
        self.ctx.warn(&e);
        self.warnings.push(e.to_string());
        self.read_error = true;
    }

    /// Moves the progress bar every [`PROGRESS_EVERY`] messages.
    fn tick(&self, index: u64) {
        if index % PROGRESS_EVERY == 0 {
            self.pb.set_position(index);
        }
    }

    /// No tables yet.
    fn tables(&self) -> Tables<'a> {
        let r = self.request;
        Tables::new(&r.targets, r.batch_rows, r.generic, self.t0)
    }

    /// Every table built on this thread.
    fn serial(&mut self, stream: &mut Messages<'_>) -> Result<Outcome> {
        let mut tables = self.tables();
        let mut index = 0u64;
        while let Some(m) = stream.next() {
            match m {
                Ok(m) => tables.push(Row {
                    index,
                    channel: m.channel,
                    log_time_ns: m.log_time_ns,
                    data: m.data,
                })?,
                // The tables are dropped unwritten, their temporary files removed.
                Err(e) if e.is_cancelled() => return Err(e.into()),
                Err(e) => self.on_error(e),
            }
            index += 1;
            self.tick(index);
        }
        self.pb.finish_and_clear();
        tables.finish()
    }

    /// The topics split over `workers` threads, each building its tables
    /// ([`fanout`]); this thread reads.
    fn fanout(
        &mut self,
        stream: &mut Messages<'_>,
        channels: &'a [Channel],
        chosen: &[String],
        workers: usize,
    ) -> Result<Outcome> {
        let route = fanout::route(channels, chosen, workers);
        let parts = (0..workers).map(|_| self.tables()).collect();
        std::thread::scope(|s| {
            let mut fan = Fanout::start(s, channels, parts, route)?;
            let mut index = 0u64;
            while let Some(m) = stream.next() {
                match m {
                    Ok(m) => {
                        if fan
                            .push(index, m.channel.id, m.log_time_ns, m.data)
                            .is_err()
                        {
                            break; // a worker stopped: its error follows
                        }
                    }
                    // Dropping `fan` hangs up on the workers, which drop
                    // their tables unwritten (see `fanout::work`).
                    Err(e) if e.is_cancelled() => return Err(e.into()),
                    Err(e) => self.on_error(e),
                }
                index += 1;
                self.tick(index);
            }
            self.pb.finish_and_clear();
            fan.finish()
        })
    }
}

/// Notes each written table (and the columns it dropped), writes
/// `manifest.json`, and returns the tables as `--json` lists them.
fn write_manifest(
    args: &ExportArgs,
    log: &Log,
    targets: &BTreeMap<String, PathBuf>,
    outcome: Vec<Written>,
    ctx: &Context,
    warnings: &mut Vec<String>,
) -> Result<Vec<serde_json::Value>> {
    let mut written = Vec::new();
    let mut tables = Vec::new();
    for w in outcome {
        let topic = &w.topic;
        dropped_warning(&w, crate::export::BATCH_ROWS, ctx, warnings);
        let path = targets.get(topic).cloned().unwrap_or_default();
        ctx.note(format!("{}: {} rows from {topic}", path.display(), w.rows));
        let type_name = manifest::topic_type(&log.channels, topic);
        written.push(
            serde_json::json!({"topic": topic, "type": type_name, "file": path, "rows": w.rows}),
        );
        tables.push(manifest::Table {
            topic: topic.clone(),
            type_name,
            file: path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            rows: w.rows,
        });
    }
    manifest::write(&args.output, &args.path, args.format, &tables)?;
    Ok(written)
}

/// Warns of the columns of a table that first appeared after its first
/// batch (of `batch_rows`), which were not kept.
fn dropped_warning(w: &Written, batch_rows: usize, ctx: &Context, warnings: &mut Vec<String>) {
    if !w.dropped.is_empty() {
        let msg = format!(
            "{}: columns that first appeared after the first {batch_rows} rows were not exported: {}",
            w.topic,
            w.dropped.iter().cloned().collect::<Vec<_>>().join(", ")
        );
        ctx.warn(&msg);
        warnings.push(msg);
    }
}
