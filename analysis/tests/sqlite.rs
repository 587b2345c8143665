//! Tests of the rosbag2 sqlite3 reader (`ingest::sqlite`), the bundled
//! message definitions and `--msg-path`.
//!
//! Fixtures are written by Python rosbags (tests/py/sqlite_bags.py: bag
//! versions 8 and 9, a Humble-style bag without definitions, a split bag, a
//! custom type, a WAL database) and, for the broken inputs, by SQLite itself
//! through rusqlite; rosbags' Reader and deserializer are the independent
//! reference. Python tests follow `tests/support/python.rs`.

use std::collections::BTreeMap;
use std::path::Path;

use puma_analyze::ingest::{Log, MessageFilter, ReadOptions};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("sqlite-test-")
        .tempdir()
        .expect("temp dir")
}

#[path = "../../tests/support/cli.rs"]
mod cli;
use cli::run;

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

fn py(args: &[&str]) -> Option<String> {
    if !python::ready(&["rosbags", "numpy", "yaml"]) {
        return None;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/sqlite_bags.py");
    let out = python::command()
        .arg(script)
        .args(args)
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "sqlite_bags.py {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The rosbags fixtures in a fresh temp dir.
fn fixtures() -> Option<tempfile::TempDir> {
    let dir = tmp();
    py(&["make", s(dir.path())])?;
    Some(dir)
}

/// (topic, log time, data hex) of every message `Log` streams.
fn stream(path: &Path, opts: &ReadOptions, filter: &MessageFilter) -> Vec<(String, u64, String)> {
    let log = Log::open_with(path, opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut m = log.messages(filter).expect("messages");
    let mut out = Vec::new();
    while let Some(x) = m.next() {
        let x = x.expect("message");
        let hex: String = x.data.iter().map(|b| format!("{b:02x}")).collect();
        out.push((x.channel.topic.clone(), x.log_time_ns, hex));
    }
    assert!(m.take_issues().is_empty(), "{}", path.display());
    out
}

fn rosbags_read(bag: &Path, extra: &[&str]) -> Vec<(String, u64, String)> {
    let mut a = vec!["read", s(bag)];
    a.extend_from_slice(extra);
    let v: Vec<(String, u64, String)> =
        serde_json::from_str(&py(&a).expect("python")).expect("json");
    v
}

/// Log::open + messages() give exactly what rosbags' Reader gives, in its
/// order (ties in row order), for bag versions 8 and 9, a Humble-style bag,
/// a split bag, a WAL database; with topic and time filters.
#[test]
fn messages_equal_rosbags_reader_with_filters() {
    let Some(dir) = fixtures() else { return };
    let opts = ReadOptions::default();
    for bag in ["v9", "v8", "humble", "split", "wal"] {
        let p = dir.path().join(bag);
        let ours = stream(&p, &opts, &MessageFilter::new());
        let theirs = rosbags_read(&p, &[]);
        assert!(ours.len() > 100, "{bag}");
        assert_eq!(ours, theirs, "{bag}");
    }
    let p = dir.path().join("v9");
    let all = rosbags_read(&p, &[]);
    let (t0, t1) = (all[50].1, all[300].1);
    let f = MessageFilter::new()
        .topic("/joint_states")
        .topic("/tf")
        .start_ns(t0)
        .end_ns(t1);
    let ours = stream(&p, &opts, &f);
    let (a, b) = (t0.to_string(), t1.to_string());
    let theirs = rosbags_read(
        &p,
        &[
            "--topic",
            "/joint_states",
            "--topic",
            "/tf",
            "--start",
            &a,
            "--end",
            &b,
        ],
    );
    assert!(!ours.is_empty() && ours.len() < all.len() / 2);
    assert_eq!(ours, theirs);
    // The bare .db3 reads the same as its directory.
    assert_eq!(stream(&p.join("v9.db3"), &opts, &MessageFilter::new()), all);
}

/// `cat` of every message equals rosbags' deserialization, field by field:
/// Iron-style definitions, Humble-style bundled definitions, and a custom
/// type through --msg-path (without it: listed, reported, not decoded).
#[test]
fn cat_equals_rosbags_deserialization() {
    let Some(dir) = fixtures() else { return };
    let check = |bag: &Path, extra: &[&str]| {
        let mut a = extra.to_vec();
        a.extend(["cat", s(bag)]);
        let r = run(&a);
        assert_eq!(r.code, 0, "{}", r.stderr);
        let cat = dir.path().join("cat.ndjson");
        std::fs::write(&cat, &r.stdout).unwrap();
        let out = py(&["compare-cat", s(bag), s(&cat)]).expect("python");
        let v: Value = serde_json::from_str(&out).unwrap();
        assert!(v["compared"].as_u64().unwrap() > 50, "{out}");
    };
    check(&dir.path().join("v9"), &[]);
    check(&dir.path().join("humble"), &[]);
    check(&dir.path().join("split"), &[]);
    let custom = dir.path().join("custom");
    let msgs = dir.path().join("custom_msgs");
    check(&custom, &["--msg-path", s(&msgs)]);
    // Without --msg-path: the topic is listed, one issue names it and the
    // type, its messages are not printed (exit 4, as for a channel of an
    // encoding cat does not decode).
    let r = run(&["cat", s(&custom)]);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert!(
        r.stderr.contains("/thing")
            && r.stderr
                .contains("no definition for my_pkg/msg/Thing; pass --msg-path DIR"),
        "{}",
        r.stderr
    );
    assert!(!r.stdout.contains("\"/thing\"") && r.stdout.contains("/chatter"));
    let r = run(&["info", "--json", s(&custom)]);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert!(v["topics"]
        .as_array()
        .unwrap()
        .iter()
        .any(|t| t["topic"] == "/thing" && t["count"] == 25));
}

/// `info --json` on a bag and its bare .db3: storage, topics, types, counts
/// and duration as rosbags reads them.
#[test]
fn info_lists_storage_topics_types_counts_and_duration() {
    let Some(dir) = fixtures() else { return };
    for bag in ["v9", "humble", "split"] {
        let p = dir.path().join(bag);
        let all = rosbags_read(&p, &[]);
        let mut counts: BTreeMap<String, u64> = BTreeMap::new();
        for (t, _, _) in &all {
            *counts.entry(t.clone()).or_default() += 1;
        }
        let r = run(&["info", "--json", s(&p)]);
        assert_eq!(r.code, 0, "{bag}: {}", r.stderr);
        let v: Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(v["bag"]["storage_identifier"], "sqlite3");
        assert!(v["files"][0]["library"]
            .as_str()
            .unwrap()
            .starts_with("rosbag2 sqlite3"));
        assert_eq!(v["messages"].as_u64().unwrap(), all.len() as u64);
        let (lo, hi) = (
            all.iter().map(|m| m.1).min().unwrap(),
            all.iter().map(|m| m.1).max().unwrap(),
        );
        assert_eq!(v["duration_ns"].as_u64().unwrap(), hi - lo, "{bag}");
        let topics: BTreeMap<String, u64> = v["topics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| {
                (
                    t["topic"].as_str().unwrap().to_owned(),
                    t["count"].as_u64().unwrap(),
                )
            })
            .collect();
        assert_eq!(topics, counts, "{bag}");
        let types: Vec<&str> = v["topics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["type"].as_str().unwrap())
            .collect();
        assert!(
            types.contains(&"control_msgs/msg/JointTrajectoryControllerState")
                && types.contains(&"tf2_msgs/msg/TFMessage")
        );
    }
    let db = dir.path().join("v9/v9.db3");
    let r = run(&["info", "--json", s(&db)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["messages"], 400);
}

/// Every file's bytes and the listing of the bag directory, before and after.
fn snapshot(dir: &Path) -> Vec<(String, u64, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap_or_default();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                bytes.len() as u64,
                bytes,
            )
        })
        .collect();
    v.sort();
    v
}

/// No file of the bag directory changes and none appears: journal, WAL
/// database (with and without its -wal/-shm), a read-only directory.
#[test]
fn reading_never_writes_beside_the_bag() {
    let Some(dir) = fixtures() else { return };
    for bag in ["v9", "wal", "humble", "split"] {
        let p = dir.path().join(bag);
        let before = snapshot(&p);
        for cmd in [&["info"][..], &["cat"], &["analyze", "--json"]] {
            let mut a = cmd.to_vec();
            a.push(s(&p));
            let r = run(&a);
            assert!(
                r.code == 0 || cmd[0] == "analyze",
                "{bag} {cmd:?}: {}",
                r.stderr
            );
        }
        assert_eq!(snapshot(&p), before, "{bag}");
    }
    // A read-only directory (chmod 555) reads the same.
    let ro = dir.path().join("v9");
    let expected = run(&["cat", s(&ro)]).stdout;
    set_mode(&ro, 0o555);
    let r = run(&["cat", s(&ro)]);
    set_mode(&ro, 0o755);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(r.stdout, expected);
}

fn set_mode(p: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// `analyze --json` of a sqlite3 bag of joint data equals that of the same
/// data written as MCAP by rosbags.
#[test]
fn analyze_of_sqlite_equals_analyze_of_mcap() {
    let dir = tmp();
    if py(&["joints", s(dir.path()), "3000"]).is_none() {
        return;
    }
    let db3 = run(&["analyze", "--json", s(&dir.path().join("joints_db3"))]);
    let mcap = run(&["analyze", "--json", s(&dir.path().join("joints_mcap"))]);
    assert_eq!(db3.code, mcap.code, "{}\n{}", db3.stderr, mcap.stderr);
    let mut a: Value = serde_json::from_str(&db3.stdout).unwrap();
    let mut b: Value = serde_json::from_str(&mcap.stdout).unwrap();
    assert_eq!(a["topics"]["actual"], "/controller_state");
    assert!(
        a["messages"].as_u64().unwrap() >= 300
            && a["tracking"]["joint"][0]["rms"].as_f64().unwrap() > 0.0
    );
    // Paths differ; every number must not.
    strip_paths(&mut a);
    strip_paths(&mut b);
    assert_eq!(a, b);
}

fn strip_paths(v: &mut Value) {
    match v {
        Value::String(s) if s.contains("joints_db3") || s.contains("joints_mcap") => {
            *s = String::new()
        }
        Value::Array(a) => a.iter_mut().for_each(strip_paths),
        Value::Object(o) => o.values_mut().for_each(strip_paths),
        _ => {}
    }
}

/// The schema text built from the bundled files equals rosbags'
/// `generate_msgdef` for every bundled type (the recorder's hand-written
/// files included).
#[test]
fn bundled_schema_texts_equal_rosbags() {
    let names: Vec<&str> = puma_analyze::msgdefs::bundled_names().collect();
    let Some(out) = py(&{
        let mut a = vec!["schema-texts"];
        a.extend(&names);
        a
    }) else {
        return;
    };
    let theirs: BTreeMap<String, String> = serde_json::from_str(&out).unwrap();
    assert_eq!(theirs.len(), names.len());
    for n in names {
        let ours = puma_analyze::msgdefs::schema_for(n, &[]).unwrap();
        assert_eq!(ours, theirs[n], "{n}");
    }
}

// ---------------------------------------------------------------------------
// Broken inputs, written with SQLite itself (no Python needed).

/// std_msgs/String `s` as little-endian CDR.
fn string_cdr(s: &str) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend(((s.len() + 1) as u32).to_le_bytes());
    v.extend(s.as_bytes());
    v.push(0);
    v
}

/// A rosbag2 (Iron tables) database at `dir/name` with `/chatter` (topic
/// id 1) and `n` messages 1 ms apart; `sql` runs after.
fn make_db(dir: &Path, name: &str, n: usize, sql: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (4, 'jazzy');
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
         INSERT INTO topics VALUES (1, '/chatter', 'std_msgs/msg/String', 'cdr', '', '');
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    for i in 0..n {
        tx.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
            rusqlite::params![
                1_000_000_000i64 + i as i64 * 1_000_000,
                string_cdr(&format!("message {i} {}", "x".repeat(i % 50)))
            ],
        )
        .unwrap();
    }
    tx.commit().unwrap();
    c.execute_batch(sql).unwrap();
    drop(c);
    p
}

fn cat_count(stdout: &str) -> usize {
    stdout.lines().filter(|l| l.contains("/chatter")).count()
}

#[test]
fn a_sqlite_file_without_rosbag2_tables_is_refused_naming_file_and_table() {
    let dir = tmp();
    let p = make_db(dir.path(), "other.db3", 3, "DROP TABLE topics;");
    let (code, _, err) = bin_run(&["info", s(&p)]);
    assert_eq!(code, 1);
    assert!(
        err.contains("other.db3")
            && err.contains("table `topics`")
            && err.contains("not a rosbag2 database"),
        "{err}"
    );
    let mut garbage = b"SQLite format 3\0".to_vec();
    garbage.extend((0..8192u32).map(|i| (i * 7 + 3) as u8));
    let g = dir.path().join("garbage.db3");
    std::fs::write(&g, garbage).unwrap();
    let (code, _, err) = bin_run(&["cat", s(&g)]);
    assert_eq!(code, 1);
    assert!(
        err.contains("garbage.db3") && err.contains("sqlite3 bag"),
        "{err}"
    );
}

/// Rows naming no topic and rows with a NULL or negative timestamp are
/// counted, reported once per kind naming file and table, and skipped;
/// the rest is read; exit 4.
#[test]
fn orphan_rows_and_bad_timestamps_are_counted_and_skipped() {
    let dir = tmp();
    let p = make_db(
        dir.path(),
        "bad_rows.db3",
        20,
        "INSERT INTO messages (topic_id, timestamp, data) VALUES (99, 1000000001, x'00010000');
         INSERT INTO messages (topic_id, timestamp, data) VALUES (99, 1000000002, x'00010000');
         INSERT INTO messages (topic_id, timestamp, data) VALUES (1, NULL, x'00010000');
         INSERT INTO messages (topic_id, timestamp, data) VALUES (1, -5, x'00010000');",
    );
    let (code, out, err) = bin_run(&["info", s(&p)]);
    assert_eq!(code, 4, "{out}{err}");
    assert!(
        err.contains("bad_rows.db3") && err.contains("2 row(s) name topic_id 99"),
        "{err}"
    );
    assert!(
        err.contains("2 row(s) whose timestamp is NULL, negative"),
        "{err}"
    );
    let (code, out, _) = bin_run(&["cat", s(&p)]);
    assert_eq!(code, 4);
    assert_eq!(cat_count(&out), 20);
    let log = Log::open(&p).unwrap();
    assert_eq!(log.lost().messages, 4);
    assert_eq!(log.message_count(), 20);
}

/// A blob shorter than its type: the decoder's issue names the topic and
/// the log time; the other messages are printed.
#[test]
fn a_short_blob_is_a_decode_issue_naming_topic_and_time() {
    let dir = tmp();
    let p = make_db(
        dir.path(),
        "short.db3",
        5,
        "UPDATE messages SET data = x'000100000900' WHERE id = 3;",
    );
    let (code, out, err) = bin_run(&["cat", s(&p)]);
    assert_eq!(code, 4, "{err}");
    assert_eq!(cat_count(&out), 4);
    assert!(
        err.contains("/chatter") && err.contains("1002000000 ns"),
        "{err}"
    );
}

/// A database cut off: what can be read is, the error names the file and
/// the last good timestamp (or the table), exit 4; never a panic.
#[test]
fn a_truncated_database_gives_what_it_can() {
    let dir = tmp();
    let p = make_db(dir.path(), "cut.db3", 4000, "");
    let bytes = std::fs::read(&p).unwrap();
    for keep in [bytes.len() / 2, bytes.len() / 5, 3000] {
        std::fs::write(&p, &bytes[..keep]).unwrap();
        let (code, out, err) = bin_run(&["cat", s(&p)]);
        assert!(code == 4 || code == 1, "cut at {keep}: {code} {err}");
        assert!(
            err.contains("cut.db3") && !err.contains("panicked"),
            "{err}"
        );
        assert!(cat_count(&out) < 4000, "cut at {keep}");
    }
}

/// A database another connection holds an exclusive lock on: a clear error
/// naming the file, after the busy timeout, not a read of half-written
/// pages. A read-only database file reads as any other.
#[test]
fn a_locked_database_is_refused_and_a_read_only_one_read() {
    let dir = tmp();
    let p = make_db(dir.path(), "locked.db3", 10, "");
    let c = rusqlite::Connection::open(&p).unwrap();
    c.execute_batch(
        "BEGIN EXCLUSIVE; INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 5, x'00');",
    )
    .unwrap();
    let (code, _, err) = bin_run(&["info", s(&p)]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("locked.db3") && err.contains("database is locked"),
        "{err}"
    );
    c.execute_batch("ROLLBACK").unwrap();
    drop(c);
    set_mode(&p, 0o444);
    let (code, out, err) = bin_run(&["cat", s(&p)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(cat_count(&out), 10);
}

fn bin_run(args: &[&str]) -> (i32, String, String) {
    let r = run(args);
    (r.code, r.stdout, r.stderr)
}

/// Messages come in (timestamp, id) order whether the rows are stored in
/// time order (read in storage order), out of it (read through
/// `timestamp_idx`), or out of it without the index; ties in row order;
/// also with a time filter. The expected order is the table's rows sorted
/// here.
#[test]
fn messages_come_in_time_order_however_the_rows_are_stored() {
    let dir = tmp();
    let late = "INSERT INTO messages (topic_id, timestamp, data) VALUES
          (1, 1000000000, x'000100000200000041000000'),
          (1, 1005000000, x'000100000200000042000000'),
          (1, 1005000000, x'000100000200000043000000'),
          (1, 999999999, x'000100000200000044000000');";
    let cases = [
        ("ordered.db3", ""),
        ("unordered.db3", late),
        ("no_index.db3", "DROP INDEX timestamp_idx;"),
    ];
    for (name, sql) in cases {
        let sql = if name == "no_index.db3" {
            format!("{late} {sql}")
        } else {
            sql.to_owned()
        };
        let p = make_db(dir.path(), name, 40, &sql);
        let c = rusqlite::Connection::open(&p).unwrap();
        let mut rows: Vec<(i64, i64, Vec<u8>)> = c
            .prepare("SELECT id, timestamp, data FROM messages")
            .unwrap()
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)))
            .unwrap()
            .map(Result::unwrap)
            .collect();
        drop(c);
        rows.sort_by_key(|(id, t, _)| (*t, *id));
        let hex = |d: &[u8]| d.iter().map(|b| format!("{b:02x}")).collect::<String>();
        let want: Vec<(String, u64, String)> = rows
            .iter()
            .map(|(_, t, d)| ("/chatter".to_owned(), *t as u64, hex(d)))
            .collect();
        let opts = ReadOptions::default();
        assert_eq!(stream(&p, &opts, &MessageFilter::new()), want, "{name}");
        let (a, b) = (1_004_000_000u64, 1_010_000_000u64);
        let f = MessageFilter::new().start_ns(a).end_ns(b);
        let part: Vec<_> = want
            .iter()
            .filter(|m| m.1 >= a && m.1 < b)
            .cloned()
            .collect();
        assert!(part.len() >= 5, "{name}");
        assert_eq!(stream(&p, &opts, &f), part, "{name}, filtered");
    }
}
