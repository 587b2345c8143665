//! The tables of a rosbag2 sqlite3 database, as they are: which exist (from
//! `sqlite_master`, never guessed from a version), the `topics` rows, the
//! `message_definitions` rows, `schema` and `metadata`, and the per-topic
//! counts and time range of `messages`. Bad rows are issues, not errors.
//!
//! Also finds a topic's row of `message_definitions` as rosbag2 writes it
//! ([`Tables::definition_for`]): by the topic's `type_description_hash`,
//! else by its type (`pkg/Type` and `pkg/msg/Type` alike), else, for a
//! service event type `pkg/srv/Name_Event`, under the service `pkg/srv/Name`.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use rusqlite::types::ValueRef;
use rusqlite::Connection;

use super::db::error;
use crate::ingest::error::IngestError;

/// One `topics` row.
#[derive(Debug, Clone)]
pub(super) struct Topic {
    pub id: i64,
    pub name: String,
    pub type_name: String,
    pub serialization_format: String,
    pub offered_qos_profiles: Option<String>,
    pub type_description_hash: Option<String>,
}

/// One `message_definitions` row.
#[derive(Debug, Clone)]
pub(super) struct Definition {
    pub encoding: String,
    pub text: String,
    /// `type_description_hash` (`RIHS01_...`), where the row has one.
    pub hash: Option<String>,
}

impl Definition {
    /// Whether the row holds a definition the decoders can be given: rosbag2
    /// writes encoding `unknown` and an empty text for a type it could not
    /// find while recording.
    fn usable(&self) -> bool {
        matches!(self.encoding.as_str(), "ros2msg" | "ros2idl") && !self.text.is_empty()
    }
}

/// Per `topic_id` of `messages`: rows, rows whose timestamp is not a
/// non-negative integer, and the good rows' time range (ns; `None` without
/// good rows).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct TopicStats {
    pub count: u64,
    pub bad_time: u64,
    pub range_ns: Option<(u64, u64)>,
}

/// What the database holds besides its messages.
#[derive(Debug, Default)]
pub(super) struct Tables {
    pub names: Vec<String>,
    pub topics: Vec<Topic>,
    /// By `topic_type` as a full name ([`crate::msgdefs::full_name`]); the
    /// first row of a name counts.
    pub definitions: BTreeMap<String, Definition>,
    /// `schema`: (schema_version, ros_distro).
    pub schema: Option<(i64, String)>,
    /// `metadata`: the last row's metadata text.
    pub metadata: Option<String>,
    pub has_timestamp_index: bool,
}

impl Tables {
    pub fn has(&self, table: &str) -> bool {
        self.names.iter().any(|n| n == table)
    }

    /// The usable definition of a topic of type `type_name` whose row in
    /// `topics` has `hash`, found as rosbag2 writes it: the one row that
    /// carries the same hash (several rows with one hash, as a writer with
    /// placeholder hashes makes, say nothing), else the row of the type,
    /// else, for `pkg/srv/Name_Event`, the row of the service `pkg/srv/Name`
    /// (rosbag2 keys a service event topic's definition, the `.srv` text,
    /// by the service).
    pub fn definition_for(&self, type_name: &str, hash: Option<&str>) -> Option<&Definition> {
        if let Some(h) = hash.filter(|h| !h.is_empty()) {
            let mut same = self
                .definitions
                .values()
                .filter(|d| d.hash.as_deref() == Some(h) && d.usable());
            if let (Some(d), None) = (same.next(), same.next()) {
                return Some(d);
            }
        }
        let full = crate::msgdefs::full_name(type_name);
        if let Some(d) = self.definitions.get(full.as_ref()).filter(|d| d.usable()) {
            return Some(d);
        }
        let service = full
            .strip_suffix("_Event")
            .filter(|s| s.split('/').nth(1) == Some("srv"))?;
        self.definitions.get(service).filter(|d| d.usable())
    }
}

pub(super) fn text(v: ValueRef<'_>) -> Option<String> {
    match v {
        ValueRef::Text(t) | ValueRef::Blob(t) => Some(String::from_utf8_lossy(t).into_owned()),
        ValueRef::Integer(i) => Some(i.to_string()),
        _ => None,
    }
}

/// The columns of `table`.
fn columns(conn: &Connection, path: &Path, table: &str) -> Result<Vec<String>, IngestError> {
    let what = format!("table `{table}`");
    let mut st = conn
        .prepare(&format!("PRAGMA table_info(\"{table}\")"))
        .map_err(|e| error(path, &what, e))?;
    let mut rows = st.query([]).map_err(|e| error(path, &what, e))?;
    let mut out = Vec::new();
    while let Some(r) = rows.next().map_err(|e| error(path, &what, e))? {
        if let Some(name) = r.get_ref(1).ok().and_then(text) {
            out.push(name);
        }
    }
    Ok(out)
}

fn require(path: &Path, table: &str, cols: &[String], wanted: &[&str]) -> Result<(), IngestError> {
    for c in wanted {
        if !cols.iter().any(|x| x == c) {
            return Err(error(
                path,
                format!("table `{table}`"),
                format!("no column `{c}` (it has {})", cols.join(", ")),
            ));
        }
    }
    Ok(())
}

/// Reads everything but `messages`. `Err` when the file is no SQLite
/// database or lacks `topics`/`messages`; bad rows go to `issues`.
pub(super) fn read(
    conn: &Connection,
    path: &Path,
    issues: &mut Vec<IngestError>,
) -> Result<Tables, IngestError> {
    let mut t = Tables::default();
    {
        let what = "the database (sqlite_master)";
        let mut st = conn
            .prepare("SELECT type, name, tbl_name FROM sqlite_master")
            .map_err(|e| error(path, what, e))?;
        let mut rows = st.query([]).map_err(|e| error(path, what, e))?;
        while let Some(r) = rows.next().map_err(|e| error(path, what, e))? {
            let field = |i| r.get_ref(i).ok().and_then(text).unwrap_or_default();
            let (kind, name, table) = (field(0), field(1), field(2));
            match kind.as_str() {
                "table" => t.names.push(name),
                "index" if name == "timestamp_idx" && table == "messages" => {
                    t.has_timestamp_index = true
                }
                _ => {}
            }
        }
    }
    for required in ["topics", "messages"] {
        if !t.has(required) {
            let has = if t.names.is_empty() {
                "no tables".to_owned()
            } else {
                t.names.join(", ")
            };
            return Err(error(
                path,
                format!("table `{required}`"),
                format!("missing: not a rosbag2 database (it has {has})"),
            ));
        }
    }
    let cols = columns(conn, path, "messages")?;
    require(
        path,
        "messages",
        &cols,
        &["id", "topic_id", "timestamp", "data"],
    )?;
    read_topics(conn, path, &mut t, issues)?;
    if t.has("message_definitions") {
        read_definitions(conn, path, &mut t, issues);
    }
    if t.has("schema") {
        let q = conn.query_row(
            "SELECT schema_version, ros_distro FROM schema LIMIT 1",
            [],
            |r| {
                let v = r
                    .get_ref(0)
                    .ok()
                    .and_then(|v| v.as_i64().ok())
                    .unwrap_or(-1);
                Ok((v, r.get_ref(1).ok().and_then(text).unwrap_or_default()))
            },
        );
        match q {
            Ok(s) => t.schema = Some(s),
            Err(rusqlite::Error::QueryReturnedNoRows) => {}
            Err(e) => issues.push(error(path, "table `schema`", e)),
        }
    }
    if t.has("metadata") {
        let q = conn.query_row(
            "SELECT metadata FROM metadata ORDER BY id DESC LIMIT 1",
            [],
            |r| Ok(r.get_ref(0).ok().and_then(text)),
        );
        match q {
            Ok(m) => t.metadata = m,
            Err(rusqlite::Error::QueryReturnedNoRows) => {}
            Err(e) => issues.push(error(path, "table `metadata`", e)),
        }
    }
    Ok(t)
}

fn read_topics(
    conn: &Connection,
    path: &Path,
    t: &mut Tables,
    issues: &mut Vec<IngestError>,
) -> Result<(), IngestError> {
    let what = "table `topics`";
    let cols = columns(conn, path, "topics")?;
    require(
        path,
        "topics",
        &cols,
        &["id", "name", "type", "serialization_format"],
    )?;
    let opt = |c: &str| {
        if cols.iter().any(|x| x == c) {
            c.to_owned()
        } else {
            "NULL".to_owned()
        }
    };
    let sql = format!(
        "SELECT id, name, type, serialization_format, {}, {} FROM topics ORDER BY id",
        opt("offered_qos_profiles"),
        opt("type_description_hash")
    );
    let mut st = conn.prepare(&sql).map_err(|e| error(path, what, e))?;
    let mut rows = st.query([]).map_err(|e| error(path, what, e))?;
    loop {
        let r = match rows.next() {
            Ok(Some(r)) => r,
            Ok(None) => break,
            Err(e) => {
                issues.push(error(path, what, e));
                break;
            }
        };
        let get = |i| r.get_ref(i).ok().and_then(text);
        let id = r.get_ref(0).ok().and_then(|v| v.as_i64().ok());
        let (Some(id), Some(name), Some(type_name)) = (id, get(1), get(2)) else {
            issues.push(error(
                path,
                what,
                format!(
                    "a row without an integer id, a name or a type (id {}): skipped",
                    get(0).unwrap_or_else(|| "NULL".into())
                ),
            ));
            continue;
        };
        t.topics.push(Topic {
            id,
            name,
            type_name,
            serialization_format: get(3).unwrap_or_default(),
            offered_qos_profiles: get(4),
            type_description_hash: get(5),
        });
    }
    Ok(())
}

fn read_definitions(conn: &Connection, path: &Path, t: &mut Tables, issues: &mut Vec<IngestError>) {
    let what = "table `message_definitions`";
    let hash = match columns(conn, path, "message_definitions") {
        Ok(cols) if cols.iter().any(|c| c == "type_description_hash") => "type_description_hash",
        Ok(_) => "NULL",
        Err(e) => {
            issues.push(e);
            return;
        }
    };
    let sql = format!("SELECT topic_type, encoding, encoded_message_definition, {hash} FROM message_definitions ORDER BY id");
    let result = (|| -> rusqlite::Result<()> {
        let mut st = conn.prepare(&sql)?;
        let mut rows = st.query([])?;
        while let Some(r) = rows.next()? {
            let get = |i| r.get_ref(i).ok().and_then(text);
            let Some(name) = get(0) else { continue };
            let key = crate::msgdefs::full_name(&name).into_owned();
            t.definitions.entry(key).or_insert(Definition {
                encoding: get(1).unwrap_or_default(),
                text: get(2).unwrap_or_default(),
                hash: get(3).filter(|h| !h.is_empty()),
            });
        }
        Ok(())
    })();
    if let Err(e) = result {
        issues.push(error(path, what, e));
    }
}

/// Whether `messages.id` is the table's rowid (`id INTEGER PRIMARY KEY`, as
/// rosbag2 writes it): then `ORDER BY id` is the table's own order and an
/// `id` range is a seek.
pub(super) fn id_is_rowid(conn: &Connection) -> bool {
    let q = || -> rusqlite::Result<bool> {
        let mut st = conn.prepare("PRAGMA table_info(\"messages\")")?;
        let mut rows = st.query([])?;
        let (mut pk, mut id_pk) = (0, false);
        while let Some(r) = rows.next()? {
            if r.get_ref(5)?.as_i64().unwrap_or(0) > 0 {
                pk += 1;
                id_pk = r.get_ref(1).ok().and_then(text).as_deref() == Some("id")
                    && r.get_ref(2)
                        .ok()
                        .and_then(text)
                        .is_some_and(|t| t.eq_ignore_ascii_case("INTEGER"));
            }
        }
        Ok(pk == 1 && id_pk)
    };
    q().unwrap_or(false)
}

/// Per-topic counts and time range of `messages`, and whether the good
/// timestamps are non-decreasing in `id` order (only claimed when `id` is
/// the rowid): one sequential scan of `topic_id, timestamp` in `id` order
/// (the table's own order: SQLite reads only the rows' first columns,
/// never the blobs), aggregated here. A `GROUP BY` in SQL sorts every row
/// in a temporary B-tree, and its `CASE` per row cost more than the scan:
/// 3x the time on a 2.4 M-row bag. Two threads scanning halves of the
/// table (by `id` range) contended in the kernel (futex and scheduler
/// time, also without SQLite's memory statistics) and took twice the CPU
/// for no gain (BENCHMARKS.md, "Every format").
/// A `topic_id` that is no integer (it can name no topic) is `i64::MIN`.
pub(super) fn message_stats(
    conn: &Connection,
    path: &Path,
) -> Result<(BTreeMap<i64, TopicStats>, bool), IngestError> {
    let what = "table `messages` (counting)";
    let rowid = id_is_rowid(conn);
    let mut st = conn
        .prepare("SELECT topic_id, timestamp FROM messages NOT INDEXED ORDER BY id")
        .map_err(|e| error(path, what, e))?;
    let mut rows = st.query([]).map_err(|e| error(path, what, e))?;
    // Topics in first-seen order, found by a linear search while there are
    // few (no hashing per row), through a map when there are many.
    let mut stats: Vec<(i64, TopicStats)> = Vec::new();
    let mut slot: HashMap<i64, usize> = HashMap::new();
    let (mut ordered, mut latest) = (rowid, 0u64);
    while let Some(r) = rows.next().map_err(|e| error(path, what, e))? {
        let id = match r.get_ref(0) {
            Ok(ValueRef::Integer(i)) => i,
            _ => i64::MIN,
        };
        let k = if stats.len() <= 16 {
            stats.iter().position(|(c, _)| *c == id)
        } else {
            slot.get(&id).copied()
        };
        let k = k.unwrap_or_else(|| {
            stats.push((id, TopicStats::default()));
            slot.insert(id, stats.len() - 1);
            stats.len() - 1
        });
        let s = &mut stats[k].1;
        s.count += 1;
        match r.get_ref(1) {
            Ok(ValueRef::Integer(t)) if t >= 0 => {
                let t = t as u64;
                ordered &= t >= latest;
                latest = t;
                s.range_ns = Some(s.range_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            _ => s.bad_time += 1,
        }
    }
    Ok((stats.into_iter().collect(), ordered))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn def(text: &str, hash: &str) -> Definition {
        Definition {
            encoding: if text.is_empty() {
                "unknown"
            } else {
                "ros2msg"
            }
            .into(),
            text: text.into(),
            hash: Some(hash.to_owned()).filter(|h| !h.is_empty()),
        }
    }

    fn tables(rows: &[(&str, &str, &str)]) -> Tables {
        let mut t = Tables::default();
        for (name, text, hash) in rows {
            t.definitions
                .entry(crate::msgdefs::full_name(name).into_owned())
                .or_insert(def(text, hash));
        }
        t
    }

    #[test]
    fn a_definition_is_found_by_hash_type_or_service() {
        let t = tables(&[
            ("a/msg/A", "int8 a\n", "H1"),
            ("b/B", "int8 b\n", "H2"),
            ("c/msg/C", "int8 c\n", "SAME"),
            ("d/msg/D", "int8 d\n", "SAME"),
            ("s/srv/S", "int8 x\n---\nint8 y\n", "H3"),
            ("u/msg/U", "", "H4"),
        ]);
        let text = |ty: &str, h: Option<&str>| t.definition_for(ty, h).map(|d| d.text.as_str());
        // By hash, whatever the row's name.
        assert_eq!(text("x/msg/Renamed", Some("H1")), Some("int8 a\n"));
        // A hash two rows share says nothing: the name decides.
        assert_eq!(text("d/msg/D", Some("SAME")), Some("int8 d\n"));
        assert_eq!(text("e/msg/E", Some("SAME")), None);
        // Both spellings of a name.
        assert_eq!(text("b/msg/B", None), Some("int8 b\n"));
        assert_eq!(text("a/A", Some("")), Some("int8 a\n"));
        // A service event under its service, by hash or by name.
        assert_eq!(text("s/srv/S_Event", Some("H3")), text("s/srv/S", None));
        assert_eq!(text("s/srv/S_Event", None), Some("int8 x\n---\nint8 y\n"));
        assert_eq!(
            text("s/msg/S_Event", None),
            None,
            "only services have events"
        );
        assert_eq!(text("s/srv/S_Request", None), None);
        // A row rosbag2 wrote without a definition is none.
        assert_eq!(text("u/msg/U", Some("H4")), None);
    }
}
