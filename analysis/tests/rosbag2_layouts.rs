//! rosbag2 sqlite3 bags laid out as rosbag2's own storage plugin writes
//! them, which the Python writers do not: the databases are made here with
//! rosbag2's exact `CREATE TABLE` statements (`SqliteStorage::initialize`,
//! schema version 4, and the two tables of Dashing to Foxy).
//!
//! - Service events (Iron and later): `message_definitions` keys the
//!   definition of `pkg/srv/Name_Event` under the service `pkg/srv/Name`,
//!   with the topic's `type_description_hash`. `cat` of the database prints
//!   what `cat` of the same topics in MCAP prints, and what rosbags reads
//!   back (tests/py/service_events.py).
//! - Type names of the oldest bags (`pkg/Type`): found in the bundled set
//!   and on `--msg-path`, printed as the bag spells them, and picked by
//!   `analyze` by type; values as rosbags reads them (tests/py/foxy_bag.py).
//!
//! Python tests follow `tests/support/python.rs`.

#[path = "../../tests/support/python.rs"]
mod python;

#[path = "../../tests/support/cli.rs"]
mod cli;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use cli::run;
use puma_analyze::ingest::{Log, MessageFilter};
use pumalab::ros2::cdr::CdrWriter;
use pumalab::ros2::sensor_msgs::JointState;
use pumalab::ros2::std_msgs::Header;
use serde_json::Value as J;

/// rosbag2's schema version 4 (Iron and later), statement for statement
/// as `SqliteStorage::initialize` runs them, then its schema row.
const IRON_TABLES: &str = "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL,type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY,topic_type TEXT NOT NULL,encoding TEXT NOT NULL,encoded_message_definition TEXT NOT NULL,type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema (schema_version, ros_distro) VALUES (4, 'jazzy');";

/// Foxy's two tables (no `schema`, `metadata`, `message_definitions`, no
/// `type_description_hash`).
const FOXY_TABLES: &str = "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);";

/// One topic of a database: name, type, hash (Iron only).
struct Topic<'a> {
    name: &'a str,
    type_name: &'a str,
    hash: &'a str,
}

/// A rosbag2 database at `path`: `tables`, the topics (ids 1, 2, ... in
/// order), the `message_definitions` rows `(topic_type, text, hash)` when
/// `tables` has that table, and `(topic index, log time ns, data)` rows
/// inserted as rosbag2's writer does.
fn make_db(
    path: &Path,
    tables: &str,
    topics: &[Topic],
    defs: &[(&str, &str, &str)],
    messages: &[(usize, i64, Vec<u8>)],
) {
    let c = rusqlite::Connection::open(path).expect("create db");
    c.execute_batch(tables).expect("tables");
    let iron = tables.contains("message_definitions");
    for t in topics {
        if iron {
            c.execute(
                "INSERT INTO topics(name, type, serialization_format, offered_qos_profiles, type_description_hash) VALUES (?, ?, ?, ?, ?)",
                rusqlite::params![t.name, t.type_name, "cdr", "", t.hash],
            )
        } else {
            c.execute(
                "INSERT INTO topics(name, type, serialization_format, offered_qos_profiles) VALUES (?, ?, ?, ?)",
                rusqlite::params![t.name, t.type_name, "cdr", ""],
            )
        }
        .expect("topic row");
    }
    for (ty, text, hash) in defs {
        c.execute(
            "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, type_description_hash) VALUES (?, ?, ?, ?)",
            rusqlite::params![ty, "ros2msg", text, hash],
        )
        .expect("definition row");
    }
    let tx = c.unchecked_transaction().expect("transaction");
    for (k, t, data) in messages {
        tx.execute(
            "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?);",
            rusqlite::params![t, *k as i64 + 1, data],
        )
        .expect("message row");
    }
    tx.commit().expect("commit");
}

/// An MCAP of the same topics: `(topic, schema name, schema text)` and
/// `(topic index, log time ns, data)`.
fn make_mcap(path: &Path, topics: &[(&str, &str, &str)], messages: &[(usize, i64, Vec<u8>)]) {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .create(Cursor::new(Vec::new()))
        .expect("writer");
    let mut ids = Vec::new();
    for (topic, name, text) in topics {
        let sid = w
            .add_schema(name, "ros2msg", text.as_bytes())
            .expect("schema");
        ids.push(
            w.add_channel(sid, topic, "cdr", &BTreeMap::new())
                .expect("channel"),
        );
    }
    for (i, (k, t, data)) in messages.iter().enumerate() {
        let h = mcap::records::MessageHeader {
            channel_id: ids[*k],
            sequence: i as u32,
            log_time: *t as u64,
            publish_time: *t as u64,
        };
        w.write_to_known_channel(&h, data).expect("message");
    }
    w.finish().expect("finish");
    std::fs::write(path, w.into_inner().into_inner()).expect("write mcap");
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `cat`'s lines as JSON.
fn lines(stdout: &str) -> Vec<J> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

const ADD_SRV: &str = "int64 a\nint64 b\n---\nint64 sum\n";
const STRING_HASH: &str = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18";
const ADD_HASH: &str = "RIHS01_7f9ca6f3e1d2bb95e1a2f5d4f0c6d3b2a1908f7e6d5c4b3a2918f7e6d5c4b3a2";

/// An `example_interfaces/srv/AddTwoInts_Event` in CDR (little endian):
/// ServiceEventInfo, then `request[<=1]`, `response[<=1]`.
fn add_event(kind: u8, seq: i64, req: Option<(i64, i64)>, sum: Option<i64>) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.write_u8(kind);
    w.write_i32(1_700_000_000 + seq as i32);
    w.write_u32(kind as u32 * 1000);
    for b in 0..16u8 {
        w.write_u8(b.wrapping_mul(17).wrapping_add(seq as u8));
    }
    w.write_i64(seq);
    w.write_sequence_len(usize::from(req.is_some()));
    if let Some((a, b)) = req {
        w.write_i64(a);
        w.write_i64(b);
    }
    w.write_sequence_len(usize::from(sum.is_some()));
    if let Some(x) = sum {
        w.write_i64(x);
    }
    w.finish().expect("cdr").to_vec()
}

fn string_msg(text: &str) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.write_string(text);
    w.finish().expect("cdr").to_vec()
}

/// Eight service events (two calls, each seen as request sent, request
/// received, response sent, response received) and three strings.
fn service_bag_messages() -> Vec<(usize, i64, Vec<u8>)> {
    let mut out = Vec::new();
    let mut t = 1_700_000_000_000_000_000i64;
    for (seq, (a, b)) in [(1i64, (2i64, 3i64)), (2, (-(1 << 60), 7))] {
        for (kind, req, sum) in [
            (0u8, true, false),
            (1, true, false),
            (2, false, true),
            (3, true, true),
        ] {
            t += 1_000_000;
            let ev = add_event(kind, seq, req.then_some((a, b)), sum.then_some(a + b));
            out.push((1, t, ev));
        }
        t += 500_000;
        out.push((0, t, string_msg(&format!("call {seq}"))));
    }
    out.push((0, t + 1, string_msg("done")));
    out
}

#[test]
fn service_events_decode_from_rosbag2s_message_definitions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("bag_with_topics_and_service_events_0.db3");
    let mcap = dir.path().join("bag_with_topics_and_service_events_0.mcap");
    let messages = service_bag_messages();
    make_db(
        &db,
        IRON_TABLES,
        &[
            Topic {
                name: "/chatter",
                type_name: "std_msgs/msg/String",
                hash: STRING_HASH,
            },
            Topic {
                name: "/add_two_ints/_service_event",
                type_name: "example_interfaces/srv/AddTwoInts_Event",
                hash: ADD_HASH,
            },
        ],
        // As rosbag2 writes them: the service event's row under the service.
        &[
            ("std_msgs/msg/String", "string data\n", STRING_HASH),
            ("example_interfaces/srv/AddTwoInts", ADD_SRV, ADD_HASH),
        ],
        &messages,
    );
    make_mcap(
        &mcap,
        &[
            ("/chatter", "std_msgs/msg/String", "string data\n"),
            (
                "/add_two_ints/_service_event",
                "example_interfaces/srv/AddTwoInts_Event",
                ADD_SRV,
            ),
        ],
        &messages,
    );
    let from_db = run(&["cat", s(&db)]);
    assert_eq!(from_db.code, 0, "{}", from_db.stderr);
    assert!(from_db.stderr.is_empty(), "{}", from_db.stderr);
    let from_mcap = run(&["cat", s(&mcap)]);
    assert_eq!(from_mcap.code, 0, "{}", from_mcap.stderr);
    let (a, b) = (lines(&from_db.stdout), lines(&from_mcap.stdout));
    assert_eq!(a.len(), 11);
    assert_eq!(a, b, "sqlite3 and MCAP decode the same");
    let events: Vec<&J> = a
        .iter()
        .filter(|l| l["topic"] == "/add_two_ints/_service_event")
        .collect();
    assert_eq!(events.len(), 8);
    assert_eq!(events[0]["type"], "example_interfaces/srv/AddTwoInts_Event");
    // The values written, field by field.
    let e = &events[3]["message"];
    assert_eq!(e["info"]["event_type"], 3);
    assert_eq!(e["info"]["sequence_number"], 1);
    assert_eq!(e["info"]["stamp"]["sec"], 1_700_000_001);
    assert_eq!(e["request"][0]["a"], 2);
    assert_eq!(e["request"][0]["b"], 3);
    assert_eq!(e["response"][0]["sum"], 5);
    let e = &events[6]["message"];
    assert_eq!(e["request"], J::Array(vec![]));
    assert_eq!(e["response"][0]["sum"], -(1i64 << 60) + 7);
    assert_eq!(events[4]["message"]["info"]["client_gid"][1], 19);
}

/// Where the bag's rows can only be matched by hash, by name or by service.
#[test]
fn definitions_are_found_by_hash_then_type_then_service() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("lookup.db3");
    let messages = service_bag_messages();
    make_db(
        &db,
        IRON_TABLES,
        &[
            // Found by its hash only: the row's name is a placeholder.
            Topic {
                name: "/chatter",
                type_name: "std_msgs/msg/String",
                hash: STRING_HASH,
            },
            // No hash (a writer that computes none): found by the service.
            Topic {
                name: "/add_two_ints/_service_event",
                type_name: "example_interfaces/srv/AddTwoInts_Event",
                hash: "",
            },
        ],
        &[
            ("renamed/msg/Thing", "string data\n", STRING_HASH),
            // A type rosbag2 could not find while recording: no definition.
            ("example_interfaces/srv/AddTwoInts_Event", "", ""),
            ("example_interfaces/srv/AddTwoInts", ADD_SRV, ""),
        ],
        &messages,
    );
    let out = run(&["cat", s(&db)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let got = lines(&out.stdout);
    assert_eq!(got.len(), 11);
    assert_eq!(got[4]["message"]["data"], "call 1");
    assert_eq!(got[3]["message"]["response"][0]["sum"], 5);
}

/// A service event with no row in `message_definitions` still says what is
/// missing, naming the type as the bag has it.
#[test]
fn a_service_event_without_a_definition_names_its_type() {
    let dir = tempfile::tempdir().expect("tempdir");
    let db = dir.path().join("nodef.db3");
    make_db(
        &db,
        IRON_TABLES,
        &[
            Topic {
                name: "/chatter",
                type_name: "std_msgs/msg/String",
                hash: STRING_HASH,
            },
            Topic {
                name: "/add_two_ints/_service_event",
                type_name: "example_interfaces/srv/AddTwoInts_Event",
                hash: ADD_HASH,
            },
        ],
        &[("std_msgs/msg/String", "string data\n", STRING_HASH)],
        &service_bag_messages(),
    );
    let out = run(&["cat", s(&db)]);
    assert_eq!(out.code, 4, "{}", out.stderr);
    assert_eq!(lines(&out.stdout).len(), 3);
    assert!(
        out.stderr
            .contains("example_interfaces/srv/AddTwoInts_Event")
            && out.stderr.contains("/add_two_ints/_service_event"),
        "{}",
        out.stderr
    );
}

/// service_events.py's MCAP (events rosbags serialized) as rosbag2 would
/// have stored it in sqlite3: `cat` prints rosbags' values, as it does for
/// the MCAP.
#[test]
fn rosbags_service_events_in_sqlite3_read_as_rosbags_reads_them() {
    if !python::ready(&["rosbags", "mcap", "numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = dir.path().join("services.mcap");
    let expected = dir.path().join("expected.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/service_events.py");
    let status = python::command()
        .arg(script)
        .arg(&mcap)
        .arg(&expected)
        .status()
        .expect("python runs");
    assert!(status.success(), "{script} failed");
    let expected: BTreeMap<String, J> =
        serde_json::from_str(&std::fs::read_to_string(&expected).expect("expected")).expect("JSON");
    // The MCAP's decodable topics, their schemas and messages.
    let log = Log::open(&mcap).expect("open mcap");
    let mut topics: Vec<(String, String, String)> = Vec::new();
    for ch in &log.channels {
        if !expected.contains_key(&ch.topic) {
            continue;
        }
        let schema = ch.schema.as_ref().expect("schema");
        let text = String::from_utf8(schema.data.to_vec()).expect("utf-8");
        topics.push((ch.topic.clone(), schema.name.clone(), text));
    }
    let mut messages = Vec::new();
    let mut stream = log.messages(&MessageFilter::new()).expect("messages");
    while let Some(m) = stream.next() {
        let m = m.expect("message");
        if let Some(k) = topics.iter().position(|t| t.0 == m.channel.topic) {
            messages.push((k, m.log_time_ns as i64, m.data.to_vec()));
        }
    }
    let hashes: Vec<String> = (0..topics.len())
        .map(|k| format!("RIHS01_{:064x}", k + 1))
        .collect();
    let db_topics: Vec<Topic> = topics
        .iter()
        .zip(&hashes)
        .map(|((name, ty, _), h)| Topic {
            name,
            type_name: ty,
            hash: h,
        })
        .collect();
    // rosbag2's keys: a service event's row under its service.
    let keys: Vec<String> = topics
        .iter()
        .map(|(_, ty, _)| ty.strip_suffix("_Event").unwrap_or(ty).to_owned())
        .collect();
    let defs: Vec<(&str, &str, &str)> = topics
        .iter()
        .zip(&keys)
        .zip(&hashes)
        .map(|(((_, _, text), key), h)| (key.as_str(), text.as_str(), h.as_str()))
        .collect();
    let db = dir.path().join("services.db3");
    make_db(&db, IRON_TABLES, &db_topics, &defs, &messages);
    let out = run(&["cat", s(&db)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let mut got: BTreeMap<String, Vec<J>> = BTreeMap::new();
    for l in lines(&out.stdout) {
        let topic = l["topic"].as_str().expect("topic").to_owned();
        assert_eq!(l["type"], expected[&topic]["type"], "{topic}");
        got.entry(topic).or_default().push(l["message"].clone());
    }
    assert_eq!(got.len(), 4);
    for (topic, want) in &expected {
        let want = want["messages"].as_array().expect("messages");
        assert_eq!(
            got.get(topic).map(Vec::as_slice),
            Some(&want[..]),
            "{topic}"
        );
    }
    assert_eq!(got["/add_two_ints/_service_event"].len(), 12);
}

// ---------------------------------------------------------------------------
// Dashing to Foxy: `pkg/Type`.

/// test_msgs/msg/BasicTypes as test_msgs defines it.
const BASIC_TYPES_MSG: &str = "bool bool_value\nbyte byte_value\nchar char_value\nfloat32 float32_value\nfloat64 float64_value\nint8 int8_value\nuint8 uint8_value\nint16 int16_value\nuint16 uint16_value\nint32 int32_value\nuint32 uint32_value\nint64 int64_value\nuint64 uint64_value\n";

fn basic_types(i: u8) -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.write_bool(i % 2 == 1);
    w.write_u8(i);
    w.write_u8(b'a' + i);
    w.write_f32(f32::from(i) * 0.25);
    w.write_f64(-f64::from(i) / 1024.0);
    w.write_i8(-(i as i8));
    w.write_u8(200 + i);
    w.write_i16(-300 * i16::from(i));
    w.write_u16(60_000 + u16::from(i));
    w.write_i32(-100_000 * i32::from(i));
    w.write_u32(4_000_000_000 + u32::from(i));
    w.write_i64(-(1i64 << 40) * i64::from(i));
    w.write_u64(u64::MAX - u64::from(i));
    w.finish().expect("cdr").to_vec()
}

const JOINTS: [&str; 3] = ["shoulder", "elbow", "wrist"];

fn joint_state(t_ns: i64) -> Vec<u8> {
    let s = t_ns as f64 * 1e-9;
    let msg = JointState {
        header: Header::new(t_ns as u64, ""),
        name: JOINTS.iter().map(|j| j.to_string()).collect(),
        position: (0..3).map(|k| (s * (k as f64 + 1.0)).sin()).collect(),
        velocity: (0..3)
            .map(|k| (k as f64 + 1.0) * (s * (k as f64 + 1.0)).cos())
            .collect(),
        effort: vec![0.0; 3],
    };
    let mut w = CdrWriter::new();
    w.encode(&msg).expect("cdr").to_vec()
}

struct Foxy {
    dir: tempfile::TempDir,
    bag: PathBuf,
    msgs: PathBuf,
}

/// A Foxy bag (`foxy/foxy_0.db3`, metadata.yaml version 4): 5
/// `test_msgs/BasicTypes` (on `--msg-path`) and 2 s of
/// `sensor_msgs/JointState` at 100 Hz (bundled).
fn foxy() -> Foxy {
    let dir = tempfile::tempdir().expect("tempdir");
    let bag = dir.path().join("foxy");
    std::fs::create_dir(&bag).expect("bag dir");
    let msgs = dir.path().join("share");
    std::fs::create_dir_all(msgs.join("test_msgs/msg")).expect("msg dir");
    std::fs::write(msgs.join("test_msgs/msg/BasicTypes.msg"), BASIC_TYPES_MSG).expect("msg");
    let t0 = 1_600_000_000_000_000_000i64;
    let mut messages = Vec::new();
    for i in 0..200 {
        let t = t0 + i * 10_000_000;
        messages.push((1, t, joint_state(t)));
        if i % 40 == 5 {
            messages.push((0, t + 1, basic_types((i / 40) as u8)));
        }
    }
    make_db(
        &bag.join("foxy_0.db3"),
        FOXY_TABLES,
        &[
            Topic {
                name: "/test_topic",
                type_name: "test_msgs/BasicTypes",
                hash: "",
            },
            Topic {
                name: "/joint_states",
                type_name: "sensor_msgs/JointState",
                hash: "",
            },
        ],
        &[],
        &messages,
    );
    let end = t0 + 199 * 10_000_000 + 1;
    std::fs::write(
        bag.join("metadata.yaml"),
        format!(
            "rosbag2_bagfile_information:\n  version: 4\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - foxy_0.db3\n  duration:\n    nanoseconds: {}\n  starting_time:\n    nanoseconds_since_epoch: {t0}\n  message_count: 205\n  topics_with_message_count:\n    - topic_metadata:\n        name: /test_topic\n        type: test_msgs/BasicTypes\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: 5\n    - topic_metadata:\n        name: /joint_states\n        type: sensor_msgs/JointState\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: 200\n  compression_format: \"\"\n  compression_mode: \"\"\n",
            end - t0
        ),
    )
    .expect("metadata.yaml");
    Foxy { dir, bag, msgs }
}

#[test]
fn foxy_type_names_are_found_and_printed_as_the_bag_has_them() {
    let fx = foxy();
    let out = run(&["cat", "--msg-path", s(&fx.msgs), s(&fx.bag)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let got = lines(&out.stdout);
    assert_eq!(got.len(), 205);
    let basic: Vec<&J> = got.iter().filter(|l| l["topic"] == "/test_topic").collect();
    assert_eq!(basic.len(), 5);
    assert!(basic.iter().all(|l| l["type"] == "test_msgs/BasicTypes"));
    let m = &basic[2]["message"];
    assert_eq!(m["uint64_value"], u64::MAX - 2);
    assert_eq!(m["int16_value"], -600);
    assert_eq!(m["char_value"], u32::from(b'c'));
    assert_eq!(m["float32_value"], 0.5);
    let js = got
        .iter()
        .find(|l| l["topic"] == "/joint_states")
        .expect("joint states");
    assert_eq!(js["type"], "sensor_msgs/JointState");
    assert_eq!(js["message"]["name"][2], "wrist");
    // The same with the database alone (no metadata.yaml).
    let db = fx.bag.join("foxy_0.db3");
    let out = run(&["cat", "--msg-path", s(&fx.msgs), s(&db)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    assert_eq!(lines(&out.stdout).len(), 205);
    // Without the custom definition: the bundled type still reads.
    let out = run(&["cat", s(&db)]);
    assert_eq!(out.code, 4);
    assert_eq!(lines(&out.stdout).len(), 200);
    assert!(
        out.stderr.contains("test_msgs/BasicTypes"),
        "{}",
        out.stderr
    );
    // info: the bag's spelling.
    let out = run(&["info", "--json", s(&fx.bag)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let text = out.stdout;
    assert!(text.contains("\"sensor_msgs/JointState\""), "{text}");
    assert!(!text.contains("sensor_msgs/msg/JointState"), "{text}");
}

#[test]
fn analyze_picks_a_foxy_joint_state_topic_by_type() {
    let fx = foxy();
    let out = run(&["analyze", "--json", s(&fx.bag)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let v: J = serde_json::from_str(&out.stdout).expect("analyze --json");
    let text = v.to_string();
    assert!(text.contains("\"/joint_states\""), "{text}");
    for j in JOINTS {
        assert!(text.contains(&format!("\"{j}\"")), "{j}: {text}");
    }
}

/// rosbags reads the same Foxy bag (its metadata.yaml version 4) to the
/// same values.
#[test]
fn foxy_bag_reads_as_rosbags_reads_it() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let fx = foxy();
    let out = run(&["cat", "--msg-path", s(&fx.msgs), s(&fx.bag)]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    let cat = fx.dir.path().join("cat.ndjson");
    std::fs::write(&cat, &out.stdout).expect("cat output");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/foxy_bag.py");
    let py = python::command()
        .arg(script)
        .arg(&fx.bag)
        .arg(&cat)
        .arg(fx.msgs.join("test_msgs/msg/BasicTypes.msg"))
        .output()
        .expect("python runs");
    assert!(
        py.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&py.stdout),
        String::from_utf8_lossy(&py.stderr)
    );
    let v: J = serde_json::from_slice(&py.stdout).expect("json");
    assert_eq!(v["compared"], 205);
}
