//! The one pass over the messages: the feeds of the chosen topics (one per
//! topic and role), every message fed to the [`Analyzer`] and, when asked,
//! the [`SeriesSink`]; what could not be used (stream issues, undecodable
//! messages, other types on an analyzed topic, unmatched joint names, the
//! log's own warnings) becomes the analyzer's warnings. The loop runs here
//! or, with more than one core, on a worker of its own ([`super::pipeline`]).

use std::collections::BTreeMap;

use anyhow::{anyhow, Result};
use bag_reader::pipeline::{self, Stage};

use super::pipeline::{Recorder, Target};
use super::sink::{SeriesSink, Tee};
use super::topics::feed_of;
use super::{Progress, TopicChoice};
use crate::feed::{Role, TopicFeed};
use crate::ingest::{Log, MessageFilter};
use crate::metrics::Analyzer;

/// Messages between two calls of the progress callback.
const PROGRESS_EVERY: u64 = 4096;

/// A feed with the type it reads.
pub(super) type Feed = (TopicFeed, Option<String>);

/// The feeds of `topics` (and of the desired twist, for the figures).
pub(super) fn feeds(
    log: &Log,
    topics: &TopicChoice,
    actual_topic: &str,
    twist_desired: Option<&str>,
    joints: &[String],
) -> Result<Vec<Feed>> {
    let both = topics.reference.as_deref() == Some(actual_topic);
    let mut feeds: Vec<Feed> = Vec::new();
    let add = |feeds: &mut Vec<Feed>, topic: &str, role: Role| -> Result<()> {
        let (feed, ch) = feed_of(log, topic, role, joints)?;
        feeds.push((feed, ch.type_name().map(str::to_string)));
        Ok(())
    };
    add(
        &mut feeds,
        actual_topic,
        if both { Role::Both } else { Role::Actual },
    )?;
    if let Some(r) = topics.reference.as_deref().filter(|_| !both) {
        add(&mut feeds, r, Role::Reference)?;
    }
    if let Some(p) = &topics.pose {
        add(&mut feeds, p, Role::Pose)?;
    }
    if let Some(p) = &topics.pose_reference {
        add(&mut feeds, p, Role::PoseReference)?;
    }
    if let Some(t) = twist_desired.filter(|t| log.channels.iter().any(|c| c.topic == *t)) {
        add(&mut feeds, t, Role::TwistReference)?;
    }
    Ok(feeds)
}

/// What the decoding loop found besides the samples.
struct Decoded {
    messages: u64,
    /// Part of the input could not be read.
    partial: bool,
    /// The stream's issues (after the loop).
    issues: Vec<String>,
    /// topic -> (messages that did not decode, the first error).
    decode_errors: BTreeMap<String, (u64, String)>,
    /// Messages on an analyzed topic of another type than the one analyzed:
    /// (topic, their type) -> (count, the type analyzed).
    other_types: BTreeMap<(String, String), (u64, String)>,
}

impl Target for Tee<'_> {
    fn warn(&mut self, w: String) {
        self.0.warn(w);
    }
}

/// The decoding loop: every message of `wanted` through its feeds into `to`.
fn decode(
    log: &Log,
    wanted: Vec<String>,
    feeds: &mut [Feed],
    to: &mut impl Target,
    start_ns: u64,
    progress: Option<&Progress>,
) -> Result<Decoded> {
    let total: u64 = log
        .channels
        .iter()
        .filter(|c| wanted.contains(&c.topic))
        .map(|c| c.message_count)
        .sum();
    let mut read = 0u64;
    let mut stream = log
        .messages(&MessageFilter::new().topics(wanted))
        .map_err(|e| anyhow!("{e}"))?;
    let mut d = Decoded {
        messages: 0,
        partial: false,
        issues: Vec::new(),
        decode_errors: BTreeMap::new(),
        other_types: BTreeMap::new(),
    };
    while let Some(m) = stream.next() {
        read += 1;
        if let Some(p) = progress.filter(|_| read % PROGRESS_EVERY == 0) {
            (p.0)(read, total);
        }
        let m = match m {
            Ok(m) => m,
            Err(e) if e.is_cancelled() => return Err(e.into()),
            Err(e) => {
                d.partial = true;
                to.warn(e.to_string());
                continue;
            }
        };
        let (mut fed, mut not_fed) = (false, None);
        for (f, ty) in feeds.iter_mut().filter(|(f, _)| f.topic == m.channel.topic) {
            if m.channel.type_name() != ty.as_deref() {
                not_fed = ty.clone();
                continue;
            }
            fed = true;
            if let Err(e) = f.feed(to, m.data, m.log_time_ns, start_ns) {
                let entry = d
                    .decode_errors
                    .entry(f.topic.clone())
                    .or_insert_with(|| (0, format!("(log time {} ns): {e}", m.log_time_ns)));
                entry.0 += 1;
            }
        }
        if fed {
            d.messages += 1;
        } else {
            let key = (
                m.channel.topic.clone(),
                m.channel.type_name().unwrap_or("(no schema)").to_string(),
            );
            d.other_types
                .entry(key)
                .or_insert((0, not_fed.unwrap_or_default()))
                .0 += 1;
        }
    }
    if let Some(p) = progress {
        (p.0)(read, total);
    }
    d.issues = stream.take_issues().iter().map(|e| e.to_string()).collect();
    // A corrupt chunk found while reading (the summary looked fine).
    d.partial |= !stream.stats().lost.is_empty();
    Ok(d)
}

/// [`decode`] on a worker thread, replayed here into `to` (see
/// [`super::pipeline`]).
fn decode_on_worker(
    log: &Log,
    wanted: Vec<String>,
    feeds: &mut [Feed],
    to: &mut impl Target,
    start_ns: u64,
    progress: Option<&Progress>,
) -> Result<Decoded> {
    std::thread::scope(|s| {
        let (filler, batches) = pipeline::bounded(pipeline::IN_FLIGHT);
        let stage = Stage::scoped(s, "decode", batches, move || {
            let mut rec = Recorder::new(filler);
            let d = decode(log, wanted, feeds, &mut rec, start_ns, progress);
            rec.flush();
            d
        })
        .map_err(|e| anyhow!("cannot start the decoding thread: {e}"))?;
        while let Some(mut batch) = stage.next()? {
            batch.replay(to);
            batch.clear();
            stage.give_back(batch);
        }
        stage.finish()?
    })
}

/// Streams the feeds' topics into `analyzer` (and `series`), decoding on a
/// thread of its own when `decode_thread`; returns the messages fed and
/// whether part of the input could not be read.
#[allow(clippy::too_many_arguments)]
pub(super) fn stream(
    log: &Log,
    feeds: &mut [Feed],
    analyzer: &mut Analyzer,
    series: Option<&mut SeriesSink>,
    start_ns: u64,
    joints: &[String],
    decode_thread: bool,
    progress: Option<&Progress>,
) -> Result<(u64, bool)> {
    let mut wanted: Vec<String> = feeds.iter().map(|(f, _)| f.topic.clone()).collect();
    wanted.dedup();
    let d = {
        let mut tee = Tee(&mut *analyzer, series);
        if decode_thread {
            decode_on_worker(log, wanted, feeds, &mut tee, start_ns, progress)?
        } else {
            decode(log, wanted, feeds, &mut tee, start_ns, progress)?
        }
    };
    let Decoded {
        messages,
        mut partial,
        issues,
        decode_errors,
        other_types,
    } = d;
    for e in issues {
        analyzer.warn(e);
    }
    for ((topic, other), (count, ty)) in other_types {
        analyzer.warn(format!(
            "{count} messages on {topic} are {other}, not {ty}, and were skipped"
        ));
    }
    partial |= !decode_errors.is_empty();
    for (topic, (count, first)) in decode_errors {
        analyzer.warn(format!(
            "{count} messages on {topic} could not be decoded and were skipped; the first {first}"
        ));
    }
    for (f, _) in feeds.iter() {
        if f.unmatched > 0 {
            analyzer.warn(format!(
                "{} messages on {} named none of the joints {}",
                f.unmatched,
                f.topic,
                joints.join(", ")
            ));
        }
    }
    // What opening the log found (where each file stops, what the summaries
    // found unreadable or damaged), as every command says it.
    for w in log.warnings() {
        analyzer.warn(w);
    }
    if log.is_partial() {
        analyzer.warn(
            "the log is incomplete (truncated or damaged): the results cover what could be read"
                .into(),
        );
    }
    Ok((messages, partial))
}
