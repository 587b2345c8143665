//! The one pass over the messages: the feeds of the chosen topics (one per
//! topic and role), every message fed to the [`Analyzer`] and, when asked,
//! the [`SeriesSink`], through the feeds its channel was routed to when
//! first seen (by channel id: the feeds of its topic that read its type);
//! what could not be used (stream issues, undecodable messages, other types
//! on an analyzed topic, unmatched joint names, the log's own warnings)
//! becomes the analyzer's warnings. The loop runs here or, with more than
//! one core, on a worker of its own ([`super::pipeline`]).

use std::collections::BTreeMap;

use anyhow::{anyhow, Result};
use bag_reader::pipeline::{self, Stage};

use super::pipeline::{Recorder, Target};
use super::sink::{SeriesSink, Tee};
use super::topics::feed_of;
use super::{Progress, TopicChoice};
use crate::feed::{Role, TopicFeed};
use crate::ingest::{Channel, Log, MessageFilter};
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

/// What the decoding loop does with one channel's messages, resolved when
/// the channel is first seen: the feeds of its topic that read its type, or
/// (none does) its messages counted as of another type.
enum Route {
    /// Fed to these feeds (indices in the feeds).
    Feeds(Vec<usize>),
    /// Not fed: (topic, the channel's type), the type analyzed there (the
    /// last feed's of the topic, empty if none), and the messages seen.
    Other {
        key: (String, String),
        analyzed: String,
        count: u64,
    },
}

impl Route {
    fn of(channel: &Channel, feeds: &[Feed]) -> Route {
        let ty = channel.type_name();
        let mut analyzed = None;
        let mut fed = Vec::new();
        for (i, (f, f_ty)) in feeds.iter().enumerate() {
            if f.topic != channel.topic {
                continue;
            }
            if f_ty.as_deref() == ty {
                fed.push(i);
            } else {
                analyzed = f_ty.clone();
            }
        }
        if !fed.is_empty() {
            return Route::Feeds(fed);
        }
        Route::Other {
            key: (
                channel.topic.clone(),
                ty.unwrap_or("(no schema)").to_string(),
            ),
            analyzed: analyzed.unwrap_or_default(),
            count: 0,
        }
    }
}

impl Target for Tee<'_> {
    fn warn(&mut self, w: String) {
        self.0.warn(w);
    }
}

/// What the decoding loop reads: the log, the topics wanted, the run's
/// start (ns) and the progress callback.
struct Pass<'a> {
    log: &'a Log,
    wanted: Vec<String>,
    start_ns: u64,
    progress: Option<&'a Progress>,
}

/// The decoding loop: every message of `wanted` through its feeds into `to`.
fn decode(pass: Pass<'_>, feeds: &mut [Feed], to: &mut impl Target) -> Result<Decoded> {
    let Pass {
        log,
        wanted,
        start_ns,
        progress,
    } = pass;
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
    // By channel id (the index in the log's channels).
    let mut routes: Vec<Option<Route>> = Vec::with_capacity(log.channels.len());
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
        let id = m.channel.id;
        if routes.len() <= id {
            routes.resize_with(id + 1, || None);
        }
        let route = routes[id].get_or_insert_with(|| Route::of(m.channel, feeds));
        let fed = match route {
            Route::Feeds(fed) => fed,
            Route::Other { count, .. } => {
                *count += 1;
                continue;
            }
        };
        d.messages += 1;
        for &i in fed.iter() {
            let f = &mut feeds[i].0;
            if let Err(e) = f.feed(to, m.data, m.log_time_ns, start_ns) {
                let entry = d
                    .decode_errors
                    .entry(f.topic.clone())
                    .or_insert_with(|| (0, format!("(log time {} ns): {e}", m.log_time_ns)));
                entry.0 += 1;
            }
        }
    }
    if let Some(p) = progress {
        (p.0)(read, total);
    }
    for route in routes.into_iter().flatten() {
        if let Route::Other {
            key,
            analyzed,
            count,
        } = route
        {
            d.other_types.entry(key).or_insert((0, analyzed)).0 += count;
        }
    }
    d.issues = stream.take_issues().iter().map(|e| e.to_string()).collect();
    // A corrupt chunk found while reading (the summary looked fine).
    d.partial |= !stream.stats().lost.is_empty();
    Ok(d)
}

/// [`decode`] on a worker thread, replayed here into `to` (see
/// [`super::pipeline`]).
fn decode_on_worker(pass: Pass<'_>, feeds: &mut [Feed], to: &mut impl Target) -> Result<Decoded> {
    std::thread::scope(|s| {
        let (filler, batches) = pipeline::bounded(pipeline::IN_FLIGHT);
        let stage = Stage::scoped(s, "decode", batches, move || {
            let mut rec = Recorder::new(filler);
            let d = decode(pass, feeds, &mut rec);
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
        let pass = Pass {
            log,
            wanted,
            start_ns,
            progress,
        };
        if decode_thread {
            decode_on_worker(pass, feeds, &mut tee)?
        } else {
            decode(pass, feeds, &mut tee)?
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::{Feed, Route};
    use crate::feed::{Role, TopicFeed};
    use crate::ingest::{Channel, Schema};

    fn channel(id: usize, topic: &str, ty: Option<&str>) -> Channel {
        Channel {
            id,
            topic: topic.into(),
            message_encoding: "cdr".into(),
            schema: ty.map(|name| {
                Arc::new(Schema {
                    id: 1,
                    name: name.into(),
                    encoding: "ros2msg".into(),
                    data: Vec::new(),
                })
            }),
            schema_id: u16::from(ty.is_some()),
            metadata: Default::default(),
            message_count: 0,
        }
    }

    fn feed(topic: &str, ty: &str, role: Role) -> Feed {
        let text = crate::msgdefs::schema_for(ty, &[]).unwrap_or_else(|e| panic!("{e}"));
        let s = crate::ros2msg::Schema::parse(ty, &text).unwrap_or_else(|e| panic!("{e}"));
        let f = TopicFeed::new(topic, &s, role, &[]).unwrap_or_else(|e| panic!("{e}"));
        (f, Some(ty.to_string()))
    }

    #[test]
    fn a_channel_goes_to_the_feeds_of_its_topic_that_read_its_type() {
        let (js, traj) = (
            "sensor_msgs/msg/JointState",
            "trajectory_msgs/msg/JointTrajectory",
        );
        let feeds = [
            feed("/a", js, Role::Actual),
            feed("/b", traj, Role::Reference),
            feed("/a", js, Role::Reference),
        ];
        let fed = |c: &Channel| match Route::of(c, &feeds) {
            Route::Feeds(f) => f,
            Route::Other { .. } => Vec::new(),
        };
        assert_eq!(fed(&channel(0, "/a", Some(js))), [0, 2]);
        assert_eq!(fed(&channel(1, "/b", Some(traj))), [1]);
        // Another type on an analyzed topic, a channel without a schema, a
        // topic no feed reads: counted as (topic, type), with the type analyzed.
        for (c, ty, analyzed) in [
            (channel(2, "/b", Some(js)), js, traj),
            (channel(3, "/a", None), "(no schema)", js),
            (channel(4, "/c", Some(js)), js, ""),
        ] {
            let Route::Other {
                key,
                analyzed: a,
                count,
            } = Route::of(&c, &feeds)
            else {
                panic!("{} fed", c.topic);
            };
            assert_eq!(key, (c.topic.clone(), ty.to_string()));
            assert_eq!((a.as_str(), count), (analyzed, 0));
        }
    }
}
