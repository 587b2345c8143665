//! `puma-analyze export PATH -o DIR`: each topic as a table (one row a
//! message, nested fields and arrays flattened into named columns, time in
//! ns and in s), written as Parquet or CSV through polars in bounded
//! batches, each file renamed into place when complete.
//!
//! What was found damaged or not decoded is printed on stderr and, with
//! `--json`, in the object printed (`{"files": [{"topic", "file", "rows"}],
//! "partial": bool, "warnings": [...]}`); the status is 4 when part of the
//! input could not be read or decoded.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};

use super::Context;
use crate::cli::Status;
use crate::export::{Format, TopicWriter};
use crate::ingest::{Decoded, Decoders, IngestError, Log, MessageFilter};

/// Arguments of `export`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// An MCAP file or rosbag2 directory.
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

/// `/joint_states` -> `joint_states`; other characters that don't belong in
/// a file name become `_`.
pub fn file_stem(topic: &str) -> String {
    let s: String = topic
        .trim_start_matches('/')
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "root".into()
    } else {
        s
    }
}

/// Runs `export`.
pub fn run(args: &ExportArgs, ctx: &Context) -> Result<Status> {
    let log = Log::open_with(&args.path, &ctx.read)?;
    let mut warnings = log.warnings();
    for w in &warnings {
        ctx.warn(w);
    }
    let topics = log.topics();
    for t in &args.topics {
        if !topics.contains(t) {
            bail!(
                "{}: no topic {t}; the log has: {}",
                args.path.display(),
                topics.join(", ")
            );
        }
    }
    let chosen: Vec<String> = if args.topics.is_empty() {
        topics.clone()
    } else {
        args.topics.clone()
    };
    std::fs::create_dir_all(&args.output).with_context(|| args.output.display().to_string())?;
    let mut targets = BTreeMap::new();
    for t in &chosen {
        let p = args
            .output
            .join(format!("{}.{}", file_stem(t), args.format.extension()));
        if p.exists() && !args.force {
            bail!("{}: exists; pass --force to replace it", p.display());
        }
        targets.insert(t.clone(), p);
    }
    let t0 = log.time_range_ns().map_or(0, |r| r.0);
    // Writers in creation order, found by topic and (per message) by channel.
    let mut writers: Vec<Option<TopicWriter>> = Vec::new();
    let mut by_topic: BTreeMap<String, usize> = BTreeMap::new();
    let mut by_channel: Vec<Option<usize>> = Vec::new();
    let mut decoders = Decoders::new();
    let mut stream = log.messages(&MessageFilter::new().topics(chosen.clone()))?;
    let mut failed: BTreeMap<String, u64> = BTreeMap::new();
    let mut read_error = false;
    while let Some(m) = stream.next() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                ctx.warn(&e);
                warnings.push(e.to_string());
                read_error = true;
                continue;
            }
        };
        let topic = &m.channel.topic;
        let t_s = (m.log_time_ns as i128 - t0 as i128) as f64 * 1e-9;
        // The fast path reads CDR straight into the columns; the first
        // message of a topic goes the generic way, so that a topic whose
        // messages all fail to decode gets no file, as before.
        let mut slot = by_channel.get(m.channel.id).copied().flatten();
        let fast = match (
            decoders.kind(m.channel),
            slot.and_then(|i| writers[i].as_mut()),
        ) {
            (kind, Some(w)) if !args.generic && kind.schema().is_some() => {
                kind.schema().map(|schema| {
                    w.table
                        .push_cdr(m.channel.id, schema, m.data, m.log_time_ns, t_s)
                        .map_err(|e| IngestError::Decode {
                            topic: topic.clone(),
                            log_time_ns: m.log_time_ns,
                            reason: e.to_string(),
                        })
                })
            }
            _ => None,
        };
        let decoded = match fast {
            Some(Ok(())) => None,
            Some(Err(e)) => Some(Err(e)),
            None => match decoders.decode(m.channel, m.log_time_ns, m.data) {
                Ok(Some(d)) => Some(Ok(d)),
                Ok(None) => continue,
                Err(e) => Some(Err(e)),
            },
        };
        let decoded = match decoded {
            Some(Err(e)) => {
                if failed
                    .insert(
                        m.channel.topic.clone(),
                        failed.get(&m.channel.topic).copied().unwrap_or(0) + 1,
                    )
                    .is_none()
                {
                    ctx.warn(&e);
                }
                continue;
            }
            Some(Ok(d)) => Some(d),
            None => None,
        };
        if slot.is_none() {
            let i = match by_topic.get(topic) {
                Some(&i) => i,
                None => {
                    let Some(p) = targets.get(topic) else {
                        continue;
                    };
                    writers.push(Some(TopicWriter::create(p, args.format)?));
                    by_topic.insert(topic.clone(), writers.len() - 1);
                    writers.len() - 1
                }
            };
            if by_channel.len() <= m.channel.id {
                by_channel.resize(m.channel.id + 1, None);
            }
            by_channel[m.channel.id] = Some(i);
            slot = Some(i);
        }
        let Some(w) = slot.and_then(|i| writers[i].as_mut()) else {
            continue;
        };
        match &decoded {
            Some(Decoded::Cdr(v) | Decoded::Ros1(v)) => w.table.push(m.log_time_ns, t_s, v),
            Some(Decoded::Json(v)) => w.table.push_json(m.log_time_ns, t_s, v),
            None => {}
        }
        w.maybe_flush()?;
    }
    for e in stream
        .take_issues()
        .into_iter()
        .chain(decoders.take_issues())
    {
        ctx.warn(&e);
        warnings.push(e.to_string());
    }
    let mut written = Vec::new();
    for (topic, i) in by_topic {
        let Some(w) = writers[i].take() else {
            continue;
        };
        if !w.dropped.is_empty() {
            let msg = format!("{topic}: columns that first appeared after the first {} rows were not exported: {}", crate::export::BATCH_ROWS, w.dropped.iter().cloned().collect::<Vec<_>>().join(", "));
            ctx.warn(&msg);
            warnings.push(msg);
        }
        let path = targets.get(&topic).cloned().unwrap_or_default();
        let rows = w.finish()?;
        ctx.note(format!("{}: {rows} rows from {topic}", path.display()));
        written.push(serde_json::json!({"topic": topic, "file": path, "rows": rows}));
    }
    for (t, n) in &failed {
        let w = format!("{n} messages on {t} could not be decoded and were not exported");
        ctx.warn(&w);
        warnings.push(w);
    }
    let partial =
        log.is_partial() || !stream.stats().lost.is_empty() || !failed.is_empty() || read_error;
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
