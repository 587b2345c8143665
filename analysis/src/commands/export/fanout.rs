//! Topic tables built on worker threads: topics are independent, so each
//! worker owns the [`Tables`] of some topics (split by message count), and
//! the reading thread copies each message into the batch of its topic's
//! worker. A topic's rows keep stream order, so every file is the same as
//! one thread writes; what the workers report carries stream indices and
//! is merged in stream order ([`Outcome::merge`]).
//!
//! Each worker is the consuming end of a [`Stage`] of its own (one stage
//! per worker rather than one stage with many consumers: a topic's batches
//! must reach the one worker that owns its tables, so the routing is ours
//! either way, and per-worker stages keep the stage one-to-one). Memory
//! stays bounded: at most [`pipeline::IN_FLIGHT`] batches of
//! [`BATCH_BYTES`] wait for each worker, and spent batches come back to be
//! refilled.

use std::collections::BTreeMap;
use std::thread::Scope;

use anyhow::{anyhow, Result};
use bag_reader::pipeline::{self, Batches, Filler, Stage};

use super::tables::{Outcome, Row, Tables};
use crate::ingest::Channel;

/// Messages in one batch, at most.
const BATCH_MESSAGES: usize = 4096;
/// Message bytes in one batch, about.
const BATCH_BYTES: usize = 1 << 20;

/// One message in a batch; its bytes end at `end` in [`Batch::data`] and
/// start where the previous one's end.
#[derive(Debug, Clone, Copy)]
struct Item {
    index: u64,
    channel: u32,
    log_time_ns: u64,
    end: usize,
}

#[derive(Debug, Default)]
struct Batch {
    data: Vec<u8>,
    items: Vec<Item>,
}

impl Batch {
    fn clear(&mut self) {
        self.data.clear();
        self.items.clear();
    }
}

/// The topics of `weights` (topic, messages) split over `workers` sets of
/// about equal message counts: the largest first, each to the lightest set.
/// Returns each topic's set.
pub(super) fn split_topics(weights: &[(String, u64)], workers: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..weights.len()).collect();
    order.sort_by(|&a, &b| weights[b].1.cmp(&weights[a].1).then(a.cmp(&b)));
    let mut load = vec![0u64; workers.max(1)];
    let mut set = vec![0; weights.len()];
    for i in order {
        let lightest = (0..load.len()).min_by_key(|&w| (load[w], w)).unwrap_or(0);
        load[lightest] += weights[i].1.max(1);
        set[i] = lightest;
    }
    set
}

/// Each channel's worker (by index in `channels`; `None`: its topic is not
/// in `chosen`): the chosen topics split over `workers` by their message
/// counts.
pub(super) fn route(channels: &[Channel], chosen: &[String], workers: usize) -> Vec<Option<usize>> {
    let mut counts: BTreeMap<&str, u64> = chosen.iter().map(|t| (t.as_str(), 0)).collect();
    for c in channels {
        if let Some(n) = counts.get_mut(c.topic.as_str()) {
            *n += c.message_count;
        }
    }
    let weights: Vec<(String, u64)> = counts
        .into_iter()
        .map(|(t, n)| (t.to_string(), n))
        .collect();
    let set = split_topics(&weights, workers);
    channels
        .iter()
        .map(|c| {
            weights
                .iter()
                .position(|(t, _)| *t == c.topic)
                .map(|i| set[i])
        })
        .collect()
}

/// Workers building tables, fed by the reading thread.
pub(super) struct Fanout<'scope> {
    /// Channel id -> worker.
    route: Vec<Option<usize>>,
    filling: Vec<Batch>,
    workers: Vec<Stage<'scope, Filler<Batch>, Result<Outcome>>>,
}

impl<'scope> Fanout<'scope> {
    /// Starts one worker per [`Tables`] in `scope`; `route` gives each
    /// channel id's worker (`None`: not exported).
    pub fn start<'env: 'scope>(
        scope: &'scope Scope<'scope, 'env>,
        channels: &'env [Channel],
        parts: Vec<Tables<'env>>,
        route: Vec<Option<usize>>,
    ) -> Result<Self> {
        let mut fan = Fanout {
            route,
            filling: Vec::new(),
            workers: Vec::new(),
        };
        for tables in parts {
            let (filler, batches) = pipeline::bounded(pipeline::IN_FLIGHT);
            let stage = Stage::scoped(scope, "export", filler, move || {
                work(tables, channels, batches)
            })
            .map_err(|e| anyhow!("cannot start an export worker: {e}"))?;
            fan.workers.push(stage);
            fan.filling.push(Batch::default());
        }
        Ok(fan)
    }

    /// Queues one message for its topic's worker. `Err` when that worker
    /// has stopped (its error comes from [`Fanout::finish`]).
    pub fn push(
        &mut self,
        index: u64,
        channel: usize,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<()> {
        let Some(w) = self.route.get(channel).copied().flatten() else {
            return Ok(());
        };
        let b = &mut self.filling[w];
        b.data.extend_from_slice(data);
        b.items.push(Item {
            index,
            channel: channel as u32,
            log_time_ns,
            end: b.data.len(),
        });
        if b.items.len() >= BATCH_MESSAGES || b.data.len() >= BATCH_BYTES {
            self.send(w)?;
        }
        Ok(())
    }

    fn send(&mut self, w: usize) -> Result<()> {
        let full = std::mem::take(&mut self.filling[w]);
        let sent = self.workers[w].send(full);
        self.filling[w] = self.workers[w].fresh();
        sent.map_err(|_| anyhow!("an export worker stopped"))
    }

    /// Sends what is buffered, waits for the workers to write their tables,
    /// and returns their merged outcome, or the first worker's error (a
    /// worker's panic is an error too).
    pub fn finish(mut self) -> Result<Outcome> {
        for w in 0..self.filling.len() {
            if !self.filling[w].items.is_empty() {
                // A stopped worker's error is returned below.
                let _ = self.send(w);
            }
        }
        let mut parts = Vec::new();
        for r in Stage::finish_all(std::mem::take(&mut self.workers)) {
            parts.push(r??);
        }
        Ok(Outcome::merge(parts))
    }
}

impl Drop for Fanout<'_> {
    /// Hangs up on every worker at once (they drop or write their tables
    /// side by side), then joins them.
    fn drop(&mut self) {
        let _ = Stage::finish_all(std::mem::take(&mut self.workers));
    }
}

/// A worker: pushes each batch's messages into its tables, then finishes
/// them when the reading thread hangs up, unless [`pumalab::cancel`] was
/// requested: then the tables are dropped, their temporary files removed.
fn work(mut tables: Tables<'_>, channels: &[Channel], batches: Batches<Batch>) -> Result<Outcome> {
    while let Some(mut batch) = batches.next()? {
        pumalab::cancel::check()?;
        let mut start = 0;
        for it in &batch.items {
            let data = batch.data.get(start..it.end).unwrap_or_default();
            start = it.end;
            let Some(channel) = channels.get(it.channel as usize) else {
                continue;
            };
            tables.push(Row {
                index: it.index,
                channel,
                log_time_ns: it.log_time_ns,
                data,
            })?;
        }
        batch.clear();
        // The reading thread may be done and gone.
        batches.give_back(batch);
    }
    pumalab::cancel::check()?;
    tables.finish()
}

#[cfg(test)]
mod tests {
    use super::split_topics;

    #[test]
    fn topics_are_split_by_message_count() {
        let w = |v: &[(&str, u64)]| -> Vec<(String, u64)> {
            v.iter().map(|(t, n)| (t.to_string(), *n)).collect()
        };
        // Seven equal topics and two small ones over four workers: 2,2,2,1+small.
        let topics = w(&[
            ("a", 10),
            ("b", 10),
            ("c", 10),
            ("d", 10),
            ("e", 10),
            ("f", 10),
            ("g", 10),
            ("h", 1),
            ("i", 1),
        ]);
        let set = split_topics(&topics, 4);
        let mut load = [0u64; 4];
        for (i, s) in set.iter().enumerate() {
            load[*s] += topics[i].1;
        }
        assert_eq!(load, [20, 20, 20, 12]);
        // One worker takes everything.
        assert_eq!(split_topics(&topics, 1), vec![0; 9]);
    }
}
