//! The one pass over the messages: the feeds of the chosen topics (one per
//! topic and role), every message fed to the [`Analyzer`] and, when asked,
//! the [`SeriesSink`]; what could not be used (stream issues, undecodable
//! messages, other types on an analyzed topic, unmatched joint names, the
//! log's own warnings) becomes the analyzer's warnings.

use std::collections::BTreeMap;

use anyhow::{anyhow, Result};

use super::sink::{SeriesSink, Tee};
use super::topics::feed_of;
use super::TopicChoice;
use crate::feed::{Role, TopicFeed};
use crate::ingest::{Log, MessageFilter};
use crate::metrics::Analyzer;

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

/// Streams the feeds' topics into `analyzer` (and `series`); returns the
/// messages fed and whether part of the input could not be read.
pub(super) fn stream(
    log: &Log,
    feeds: &mut [Feed],
    analyzer: &mut Analyzer,
    mut series: Option<&mut SeriesSink>,
    start_ns: u64,
    joints: &[String],
) -> Result<(u64, bool)> {
    let mut partial = false;
    let mut wanted: Vec<String> = feeds.iter().map(|(f, _)| f.topic.clone()).collect();
    wanted.dedup();
    let mut stream = log
        .messages(&MessageFilter::new().topics(wanted))
        .map_err(|e| anyhow!("{e}"))?;
    let mut messages = 0u64;
    let mut decode_errors: BTreeMap<String, (u64, String)> = BTreeMap::new();
    // Messages on an analyzed topic of another type than the one analyzed:
    // (topic, their type) -> (count, the type analyzed).
    let mut other_types: BTreeMap<(String, String), (u64, String)> = BTreeMap::new();
    while let Some(m) = stream.next() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                partial = true;
                analyzer.warn(e.to_string());
                continue;
            }
        };
        let mut tee = Tee(analyzer, series.as_deref_mut());
        let (mut fed, mut not_fed) = (false, None);
        for (f, ty) in feeds.iter_mut().filter(|(f, _)| f.topic == m.channel.topic) {
            if m.channel.type_name() != ty.as_deref() {
                not_fed = ty.clone();
                continue;
            }
            fed = true;
            if let Err(e) = f.feed(&mut tee, m.data, m.log_time_ns, start_ns) {
                let entry = decode_errors
                    .entry(f.topic.clone())
                    .or_insert_with(|| (0, format!("(log time {} ns): {e}", m.log_time_ns)));
                entry.0 += 1;
            }
        }
        if fed {
            messages += 1;
        } else {
            let key = (
                m.channel.topic.clone(),
                m.channel.type_name().unwrap_or("(no schema)").to_string(),
            );
            other_types
                .entry(key)
                .or_insert((0, not_fed.unwrap_or_default()))
                .0 += 1;
        }
    }
    for e in stream.take_issues() {
        analyzer.warn(e.to_string());
    }
    // A corrupt chunk found while reading (the summary looked fine).
    partial |= !stream.stats().lost.is_empty();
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
