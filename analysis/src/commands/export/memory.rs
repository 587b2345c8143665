//! `export`'s tables without files, for an embedding (the Python
//! bindings): every chosen topic's table in memory ([`read_tables`]), or
//! one topic's as a stream of batches in bounded memory
//! ([`stream_table`]). Both run the pass that writes `export`'s files, so
//! the columns, names, types and values are the files' own.

use std::sync::mpsc::SyncSender;

use anyhow::Result;
use polars::prelude::DataFrame;

use super::{build, chosen_topics, dropped_warning, failed_warnings, manifest, Request};
use crate::commands::Context;
use crate::export::writer::Target;
use crate::ingest::{Log, MessageFilter};

/// Which messages: the topics (empty: all) and a window of log times, ns
/// (Unix time; `start_ns` inclusive, `end_ns` exclusive).
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Topics, each of them in the log (empty: every topic).
    pub topics: Vec<String>,
    /// First log time, ns.
    pub start_ns: Option<u64>,
    /// Log time to stop at, ns.
    pub end_ns: Option<u64>,
}

impl Selection {
    fn filter(&self, topics: &[String]) -> MessageFilter {
        let mut f = MessageFilter::new().topics(topics.iter().cloned());
        f.start_ns = self.start_ns;
        f.end_ns = self.end_ns;
        f
    }
}

/// One topic's table in memory: its batches, each of the same columns.
#[derive(Debug)]
pub struct TopicTable {
    /// The topic.
    pub topic: String,
    /// Its message type (its channels' types joined by `, ` where they
    /// differ; `None` without a schema).
    pub type_name: Option<String>,
    /// Rows.
    pub rows: u64,
    /// The batches, in log-time order.
    pub batches: Vec<DataFrame>,
}

/// The tables of a log, and what could not be read.
#[derive(Debug)]
pub struct TableSet {
    /// One per topic with a decoded message, in topic order.
    pub tables: Vec<TopicTable>,
    /// Whether part of the log could not be read or decoded.
    pub partial: bool,
    /// What was lost or not decoded, as `export --json` says it.
    pub warnings: Vec<String>,
}

/// How many rows and what went wrong in a streamed table.
#[derive(Debug)]
pub struct Streamed {
    /// Rows sent.
    pub rows: u64,
    /// Whether part of the log could not be read or decoded.
    pub partial: bool,
    /// What was lost or not decoded.
    pub warnings: Vec<String>,
}

/// Every selected topic's table, in memory, as `export` writes it.
pub fn read_tables(log: &Log, selection: &Selection, ctx: &Context) -> Result<TableSet> {
    let mut warnings = log.warnings();
    let chosen = chosen_topics(&log.path, &selection.topics, log)?;
    let request = Request {
        topics: &chosen,
        targets: chosen.iter().map(|t| (t.clone(), Target::Memory)).collect(),
        filter: selection.filter(&chosen),
        batch_rows: crate::export::BATCH_ROWS,
        generic: false,
    };
    let built = build(log, &request, ctx, &mut warnings)?;
    let mut tables = Vec::with_capacity(built.written.len());
    for w in built.written {
        dropped_warning(&w, request.batch_rows, ctx, &mut warnings);
        tables.push(TopicTable {
            type_name: manifest::topic_type(&log.channels, &w.topic),
            topic: w.topic,
            rows: w.rows,
            batches: w.frames,
        });
    }
    failed_warnings(&built.failed, ctx, &mut warnings);
    Ok(TableSet {
        tables,
        partial: built.partial || !built.failed.is_empty(),
        warnings,
    })
}

/// One topic's table sent on `tx` in batches of `batch_rows` as they
/// fill, so memory stays bounded whatever the log's length. A receiver
/// that hangs up stops the pass (`Err`, [`bag_reader::cancel::Cancelled`]).
pub fn stream_table(
    log: &Log,
    topic: &str,
    selection: &Selection,
    batch_rows: usize,
    tx: SyncSender<DataFrame>,
    ctx: &Context,
) -> Result<Streamed> {
    let mut warnings = log.warnings();
    let chosen = chosen_topics(&log.path, &[topic.to_string()], log)?;
    let request = Request {
        topics: &chosen,
        targets: [(topic.to_string(), Target::Stream(tx))].into(),
        filter: selection.filter(&chosen),
        batch_rows,
        generic: false,
    };
    let built = build(log, &request, ctx, &mut warnings)?;
    let mut rows = 0;
    for w in &built.written {
        dropped_warning(w, batch_rows, ctx, &mut warnings);
        rows += w.rows;
    }
    failed_warnings(&built.failed, ctx, &mut warnings);
    Ok(Streamed {
        rows,
        partial: built.partial || !built.failed.is_empty(),
        warnings,
    })
}
