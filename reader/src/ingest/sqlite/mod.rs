//! Reading rosbag2 sqlite3 databases (`.db3`): the [`crate::ingest::format`]
//! contract for this format, read-only (see `db`: nothing is ever written
//! beside the bag, SQLite's memory is bounded).
//!
//! - `summarize`: the tables found in `sqlite_master` (`tables`) become a
//!   [`FileSummary`] as rosbag2's MCAP storage would write it: one channel
//!   per `topics` row (`cdr`, metadata `offered_qos_profiles` and, where the
//!   row has one, `type_description_hash`), one `ros2msg` schema per type
//!   (from `message_definitions`, Iron and later: the row of the topic's
//!   hash, type or, for a service event, service; else built from the
//!   `--msg-path` directories and the bundled Jazzy set, [`crate::msgdefs`];
//!   else none, with one issue), named as the bag names the type (`pkg/Type`
//!   in Dashing to Foxy bags), counts and time range from one scan of
//!   `messages`, the `metadata` row as a `rosbag2` metadata record.
//! - `open_stream` (`stream`): the rows in `ORDER BY timestamp, id` (in
//!   storage order when the summary found that to be the same), topic and
//!   time filter in the SQL, read on a thread in bounded batches.
//!
//! Rows of `messages` whose `topic_id` no `topics` row has, and rows whose
//! timestamp is not a non-negative integer, are counted here (the summary's
//! [`FileSummary::lost`], one issue each kind) and never streamed.

mod db;
mod stream;
mod tables;

pub(crate) use db::wal_without_shm;

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use mcap::records::{Channel, Header, Metadata};

use crate::ingest::contract::RawStream;
use crate::ingest::error::{IngestError, Result};
use crate::ingest::format::Format;
use crate::ingest::options::ReadOptions;
use crate::ingest::scratch::{CompressionMode, Scratch};
use crate::ingest::summary::{FileSummary, Schema, SummarySource};

/// The summary of the file at `path`.
pub(crate) fn summarize(
    path: &Path,
    scratch: Option<&Scratch>,
    opts: &ReadOptions,
) -> Result<FileSummary> {
    let size = std::fs::metadata(scratch.and_then(Scratch::db_path).unwrap_or(path))
        .map_err(|e| IngestError::io(path, e))?
        .len();
    let db = db::open(path, scratch)?;
    let mut issues = db.issues;
    let t = tables::read(&db.conn, path, &mut issues)?;
    let ids = channel_ids(path, &t.topics)?;
    let mut s = FileSummary::new(path, size, Format::Sqlite3, SummarySource::Index);
    s.header = Header {
        profile: "ros2".into(),
        library: match &t.schema {
            Some((v, d)) => format!("rosbag2 sqlite3 (schema version {v}, distro {d})"),
            None => "rosbag2 sqlite3 (no schema table)".into(),
        },
    };
    let types = add_schemas(&mut s, &t, opts);
    add_channels(&mut s, &t.topics, &ids, &types, &mut issues);
    if let Some(text) = &t.metadata {
        s.metadata.push(Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_owned(), text.clone())]),
        });
    }
    fill_statistics(&mut s, &db.conn, &t.topics, &ids, &mut issues);
    if first_message_is_a_frame(&db.conn) {
        s.compression = Some(CompressionMode::Message);
    }
    s.issues.extend(issues);
    Ok(s)
}

/// The schemas of a database's types: by type name, the schema id; the
/// types without a definition, with why.
struct Types<'t> {
    ids: BTreeMap<&'t str, u16>,
    no_definition: Vec<(&'t str, String)>,
}

/// Put one schema per type of `t`'s topics into `s`, numbered in order of
/// first use; a type without a definition gets a named schema without one
/// (MCAP's empty schema encoding): `info` shows the type, decoders skip it.
fn add_schemas<'t>(s: &mut FileSummary, t: &'t tables::Tables, opts: &ReadOptions) -> Types<'t> {
    let mut schema_ids: BTreeMap<&str, u16> = BTreeMap::new();
    let mut no_definition: Vec<(&str, String)> = Vec::new();
    for topic in &t.topics {
        let ty = topic.type_name.as_str();
        if schema_ids.contains_key(ty) || no_definition.iter().any(|(n, _)| *n == ty) {
            continue;
        }
        let Ok(id) = u16::try_from(schema_ids.len() + 1) else {
            no_definition.push((ty, "more than 65535 types in one file".into()));
            continue;
        };
        let (encoding, data) = match schema_for(t, topic, opts) {
            Ok(found) => found,
            Err(reason) => {
                no_definition.push((ty, reason));
                (String::new(), Vec::new())
            }
        };
        schema_ids.insert(ty, id);
        s.schemas.insert(
            id,
            Arc::new(Schema {
                id,
                name: ty.to_owned(),
                encoding,
                data,
            }),
        );
    }
    Types {
        ids: schema_ids,
        no_definition,
    }
}

/// Put one channel per topic into `s` (`ids`: their channel ids), with
/// its QoS and type hash as metadata; a topic whose type has no
/// definition is an issue.
fn add_channels(
    s: &mut FileSummary,
    topics: &[tables::Topic],
    ids: &[u16],
    types: &Types<'_>,
    issues: &mut Vec<IngestError>,
) {
    for (topic, &id) in topics.iter().zip(ids) {
        let schema_id = types
            .ids
            .get(topic.type_name.as_str())
            .copied()
            .unwrap_or(0);
        let no_definition = types
            .no_definition
            .iter()
            .find(|(n, _)| *n == topic.type_name);
        if let Some((_, reason)) = no_definition {
            issues.push(IngestError::NoDefinition {
                path: s.path.clone(),
                topic: topic.name.clone(),
                type_name: topic.type_name.clone(),
                reason: reason.clone(),
            });
        }
        let mut metadata = BTreeMap::new();
        if let Some(q) = &topic.offered_qos_profiles {
            metadata.insert("offered_qos_profiles".to_owned(), q.clone());
        }
        if let Some(h) = topic
            .type_description_hash
            .as_ref()
            .filter(|h| !h.is_empty())
        {
            metadata.insert("type_description_hash".to_owned(), h.clone());
        }
        s.channels.insert(
            id,
            Channel {
                id,
                topic: topic.name.clone(),
                schema_id,
                message_encoding: topic.serialization_format.clone(),
                metadata,
            },
        );
    }
}

/// Whether the first row of `messages` holds a zstd frame (rosbag2's
/// message compression), for `info` of a database without `metadata.yaml`;
/// the stream tells each message by itself.
fn first_message_is_a_frame(conn: &rusqlite::Connection) -> bool {
    conn.query_row("SELECT substr(data, 1, 4) FROM messages LIMIT 1", [], |r| {
        r.get::<_, Vec<u8>>(0)
    })
    .is_ok_and(|head| head == crate::ingest::scratch::ZSTD_MAGIC)
}

/// The `(encoding, text)` of the schema of `topic`'s type, or why there is
/// none: the bag's own definition ([`tables::Tables::definition_for`]), else
/// the `--msg-path` directories and the bundled set (by the type's full
/// name: `pkg/Type` is looked up as `pkg/msg/Type`).
fn schema_for(
    t: &tables::Tables,
    topic: &tables::Topic,
    opts: &ReadOptions,
) -> std::result::Result<(String, Vec<u8>), String> {
    if let Some(d) = t.definition_for(&topic.type_name, topic.type_description_hash.as_deref()) {
        return Ok((d.encoding.clone(), d.text.clone().into_bytes()));
    }
    crate::msgdefs::schema_for(&topic.type_name, &opts.msg_path)
        .map(|text| ("ros2msg".to_owned(), text.into_bytes()))
        .map_err(|e| e.to_string())
}

/// The channel id of each topic (in `topics` order): the row id when every
/// id fits in a `u16`, else sequential in id order; refused past 65536 topics.
fn channel_ids(path: &Path, topics: &[tables::Topic]) -> Result<Vec<u16>> {
    if topics.len() > usize::from(u16::MAX) + 1 {
        return Err(db::error(
            path,
            "table `topics`",
            format!(
                "{} topics, more than the 65536 channels a log can have",
                topics.len()
            ),
        ));
    }
    if topics
        .iter()
        .all(|t| (0..=i64::from(u16::MAX)).contains(&t.id))
    {
        return Ok(topics.iter().map(|t| t.id as u16).collect());
    }
    Ok((0..topics.len()).map(|i| i as u16).collect())
}

fn fill_statistics(
    s: &mut FileSummary,
    conn: &rusqlite::Connection,
    topics: &[tables::Topic],
    ids: &[u16],
    issues: &mut Vec<IngestError>,
) {
    let stats = match tables::message_stats(conn, &s.path) {
        Ok((st, ordered)) => {
            s.stored_in_time_order = ordered;
            st
        }
        Err(e) => {
            issues.push(e);
            return;
        }
    };
    let st = &mut s.statistics;
    let mut range: Option<(u64, u64)> = None;
    let (mut bad_time, mut orphans) = (0u64, Vec::new());
    for (topic_id, ts) in &stats {
        bad_time += ts.bad_time;
        let good = ts.count.saturating_sub(ts.bad_time);
        let Some(k) = topics.iter().position(|t| t.id == *topic_id) else {
            orphans.push((*topic_id, ts.count));
            continue;
        };
        let Some(&cid) = ids.get(k) else { continue };
        *st.channel_message_counts.entry(cid).or_default() += good;
        st.message_count += good;
        if let Some((lo, hi)) = ts.range_ns {
            range = Some(range.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    }
    if let Some((lo, hi)) = range {
        st.message_start_time = lo;
        st.message_end_time = hi;
    }
    st.channel_count = s.channels.len() as u32;
    st.schema_count = s.schemas.len() as u16;
    st.metadata_count = s.metadata.len() as u32;
    for (topic_id, count) in orphans {
        s.lost.messages += count;
        let id = if topic_id == i64::MIN {
            "that is not an integer".to_owned()
        } else {
            topic_id.to_string()
        };
        issues.push(db::error(
            &s.path,
            "table `messages`",
            format!("{count} row(s) name topic_id {id}, which no `topics` row defines: not read"),
        ));
    }
    if bad_time > 0 {
        s.lost.messages += bad_time;
        issues.push(db::error(
            &s.path,
            "table `messages`",
            format!(
                "{bad_time} row(s) whose timestamp is NULL, negative or not an integer: not read"
            ),
        ));
    }
}

/// The messages of the file `summary` describes, in log-time order.
pub(crate) fn open_stream<'s>(
    summary: &'s FileSummary,
    opts: &ReadOptions,
) -> Result<Box<dyn RawStream + 's>> {
    Ok(Box::new(stream::SqliteStream::new(summary, opts)))
}
