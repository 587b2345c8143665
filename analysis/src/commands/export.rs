//! `puma-analyze export PATH -o DIR`: each topic as a table (one row a
//! message, nested fields and arrays flattened into named columns, time in
//! ns and in s), written as Parquet or CSV through polars in bounded
//! batches, each file renamed into place when complete.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};

use super::Context;
use crate::cli::Status;
use crate::export::{Format, TopicWriter};
use crate::ingest::{Decoded, Decoders, Log, MessageFilter};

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
    /// Print the files written as JSON.
    #[arg(long)]
    pub json: bool,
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
    let log = Log::open(&args.path)?;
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
    let mut writers: BTreeMap<String, TopicWriter> = BTreeMap::new();
    let mut decoders = Decoders::new();
    let mut stream = log.messages(&MessageFilter::new().topics(chosen.clone()))?;
    let mut failed: BTreeMap<String, u64> = BTreeMap::new();
    while let Some(m) = stream.next() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                ctx.warn(e);
                continue;
            }
        };
        let decoded = match decoders.decode(m.channel, m.log_time_ns, m.data) {
            Ok(Some(d)) => d,
            Ok(None) => continue,
            Err(e) => {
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
        };
        let topic = &m.channel.topic;
        if !writers.contains_key(topic) {
            let Some(p) = targets.get(topic) else {
                continue;
            };
            writers.insert(topic.clone(), TopicWriter::create(p, args.format)?);
        }
        let Some(w) = writers.get_mut(topic) else {
            continue;
        };
        let t_s = (m.log_time_ns as i128 - t0 as i128) as f64 * 1e-9;
        match &decoded {
            Decoded::Cdr(v) => w.table.push(m.log_time_ns, t_s, v),
            Decoded::Json(v) => w.table.push_json(m.log_time_ns, t_s, v),
        }
        w.maybe_flush()?;
    }
    for e in stream
        .take_issues()
        .into_iter()
        .chain(decoders.take_issues())
    {
        ctx.warn(e);
    }
    let mut written = Vec::new();
    for (topic, w) in writers {
        if !w.dropped.is_empty() {
            ctx.warn(format!("{topic}: columns that first appeared after the first {} rows were not exported: {}", crate::export::BATCH_ROWS, w.dropped.iter().cloned().collect::<Vec<_>>().join(", ")));
        }
        let path = targets.get(&topic).cloned().unwrap_or_default();
        let rows = w.finish()?;
        ctx.note(format!("{}: {rows} rows from {topic}", path.display()));
        written.push(serde_json::json!({"topic": topic, "file": path, "rows": rows}));
    }
    for (t, n) in &failed {
        ctx.warn(format!(
            "{n} messages on {t} could not be decoded and were not exported"
        ));
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&written)?);
    }
    Ok(Status::partial_if(log.is_partial() || !failed.is_empty()))
}
