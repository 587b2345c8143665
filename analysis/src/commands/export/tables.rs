//! The tables of a set of topics: each message of those topics decoded
//! (the fast CDR path, or the generic value tree) and pushed as a row into
//! its topic's [`TopicWriter`], which hands on batches as they fill (to a
//! file, memory or a channel: its [`Target`]). One
//! [`Tables`] is owned by one thread; [`super::fanout`] gives each worker
//! its own topics. What a message raised (a decode failure, an undecodable
//! channel) is kept with the message's index in the stream, so that the
//! caller reports it in stream order however the topics were split.

use std::collections::{BTreeMap, BTreeSet};

use anyhow::Result;
use polars::prelude::DataFrame;

use crate::export::writer::Target;
use crate::export::TopicWriter;
use crate::ingest::{Channel, Decoded, Decoders, IngestError};

/// One message, as the stream gave it.
#[derive(Debug, Clone, Copy)]
pub(super) struct Row<'m> {
    /// Its index in the stream (the order reports are made in).
    pub index: u64,
    /// Its channel.
    pub channel: &'m Channel,
    /// Log time, ns.
    pub log_time_ns: u64,
    /// The serialized message.
    pub data: &'m [u8],
}

/// A written topic table.
#[derive(Debug)]
pub(super) struct Written {
    /// The topic.
    pub topic: String,
    /// Rows written.
    pub rows: u64,
    /// Columns first seen after the first batch, not written.
    pub dropped: BTreeSet<String>,
    /// The batches, for [`Target::Memory`].
    pub frames: Vec<DataFrame>,
}

/// What a set of topics gave once finished.
#[derive(Debug, Default)]
pub(super) struct Outcome {
    /// The tables, in topic order.
    pub written: Vec<Written>,
    /// Per topic: messages that could not be decoded.
    pub failed: BTreeMap<String, u64>,
    /// The first decode failure of each topic, by stream index.
    pub failures: Vec<(u64, IngestError)>,
    /// Channels found undecodable, by stream index.
    pub issues: Vec<(u64, IngestError)>,
}

impl Outcome {
    /// Merges the outcomes of disjoint sets of topics, keeping topic and
    /// stream order.
    pub fn merge(parts: impl IntoIterator<Item = Outcome>) -> Outcome {
        let mut all = Outcome::default();
        for p in parts {
            all.written.extend(p.written);
            all.failed.extend(p.failed);
            all.failures.extend(p.failures);
            all.issues.extend(p.issues);
        }
        all.written.sort_by(|a, b| a.topic.cmp(&b.topic));
        all.failures.sort_by_key(|(i, _)| *i);
        all.issues.sort_by_key(|(i, _)| *i);
        all
    }
}

/// The tables of some topics under construction.
pub(super) struct Tables<'a> {
    /// Where each chosen topic's table goes.
    targets: &'a BTreeMap<String, Target>,
    /// Rows per batch.
    batch_rows: usize,
    /// Every message through the generic value tree (the reference path).
    generic: bool,
    /// The log's first time, ns (`t_s` is counted from it).
    t0_ns: u64,
    writers: Vec<(String, TopicWriter)>,
    by_topic: BTreeMap<String, usize>,
    by_channel: Vec<Option<usize>>,
    decoders: Decoders,
    outcome: Outcome,
}

impl<'a> Tables<'a> {
    /// No tables yet.
    pub fn new(
        targets: &'a BTreeMap<String, Target>,
        batch_rows: usize,
        generic: bool,
        t0_ns: u64,
    ) -> Self {
        Tables {
            targets,
            batch_rows,
            generic,
            t0_ns,
            writers: Vec::new(),
            by_topic: BTreeMap::new(),
            by_channel: Vec::new(),
            decoders: Decoders::new(),
            outcome: Outcome::default(),
        }
    }

    /// Adds one message as a row of its topic's table (none if it does not
    /// decode); `Err` only when a table cannot be written.
    pub fn push(&mut self, m: Row<'_>) -> Result<()> {
        let r = self.push_row(m);
        if self.decoders.has_issues() {
            let index = m.index;
            let issues = self.decoders.take_issues();
            self.outcome
                .issues
                .extend(issues.into_iter().map(|e| (index, e)));
        }
        r
    }

    fn push_row(&mut self, m: Row<'_>) -> Result<()> {
        let channel = m.channel;
        let t_s = (m.log_time_ns as i128 - self.t0_ns as i128) as f64 * 1e-9;
        // The fast path reads CDR straight into the columns; the first
        // message of a topic goes the generic way, so that a topic whose
        // messages all fail to decode gets no file.
        let mut slot = self.by_channel.get(channel.id).copied().flatten();
        let fast = match (self.decoders.kind(channel), slot) {
            (kind, Some(i)) if !self.generic => kind.schema().map(|schema| {
                self.writers[i]
                    .1
                    .table
                    .push_cdr(channel.id, schema, m.data, m.log_time_ns, t_s)
                    .map_err(|e| IngestError::Decode {
                        topic: channel.topic.clone(),
                        log_time_ns: m.log_time_ns,
                        reason: e.to_string(),
                    })
            }),
            _ => None,
        };
        let decoded = match fast {
            Some(Ok(())) => None,
            Some(Err(e)) => Some(Err(e)),
            None => match self.decoders.decode(channel, m.log_time_ns, m.data) {
                Ok(Some(d)) => Some(Ok(d)),
                Ok(None) => return Ok(()),
                Err(e) => Some(Err(e)),
            },
        };
        let decoded = match decoded {
            Some(Err(e)) => {
                let n = self
                    .outcome
                    .failed
                    .entry(channel.topic.clone())
                    .or_insert(0);
                *n += 1;
                if *n == 1 {
                    self.outcome.failures.push((m.index, e));
                }
                return Ok(());
            }
            Some(Ok(d)) => Some(d),
            None => None,
        };
        if slot.is_none() {
            let i = match self.by_topic.get(&channel.topic) {
                Some(&i) => i,
                None => {
                    let Some(target) = self.targets.get(&channel.topic) else {
                        return Ok(());
                    };
                    let w = TopicWriter::to(target.clone(), self.batch_rows)?;
                    self.writers.push((channel.topic.clone(), w));
                    self.by_topic
                        .insert(channel.topic.clone(), self.writers.len() - 1);
                    self.writers.len() - 1
                }
            };
            if self.by_channel.len() <= channel.id {
                self.by_channel.resize(channel.id + 1, None);
            }
            self.by_channel[channel.id] = Some(i);
            slot = Some(i);
        }
        let Some(w) = slot.and_then(|i| self.writers.get_mut(i)).map(|w| &mut w.1) else {
            return Ok(());
        };
        match &decoded {
            Some(Decoded::Cdr(v) | Decoded::Ros1(v)) => w.table.push(m.log_time_ns, t_s, v),
            Some(Decoded::Json(v)) => w.table.push_json(m.log_time_ns, t_s, v),
            None => {}
        }
        w.maybe_flush()
    }

    /// Writes what is left of every table and renames the files into place.
    pub fn finish(mut self) -> Result<Outcome> {
        for (topic, mut w) in self.writers {
            let dropped = std::mem::take(&mut w.dropped);
            let done = w.finish()?;
            self.outcome.written.push(Written {
                topic,
                rows: done.rows,
                dropped,
                frames: done.frames,
            });
        }
        self.outcome.written.sort_by(|a, b| a.topic.cmp(&b.topic));
        Ok(self.outcome)
    }
}
