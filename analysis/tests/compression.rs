//! rosbag2's own compression (`ros2 bag record --compression-mode
//! file|message --compression-format zstd`, Foxy to Humble), in both
//! storages:
//!
//! - built here without Python (message-compressed `.db3` without its
//!   `metadata.yaml`; whole-file compressed `.db3.zstd` and `.mcap.zstd`
//!   splits in a bag): every message read equals the plain one, nothing is
//!   written beside the bag and nothing is left in the temporary directory,
//!   the size limit of the private copy is enforced and named;
//! - written by Python rosbags (tests/py/compressed_bags.py: the same
//!   messages in all six kinds) and checked against rosbags' own reading
//!   for `cat`, the stream, `info`, `analyze`, `export` and `convert` (read
//!   back by Python `mcap`). Python tests follow `tests/support/python.rs`.
//!
//! Damaged frames are rows of `tests/broken_inputs.rs`.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;
use std::process::Command;

use mcap::records::MessageHeader;
use mcap::WriteOptions;
use puma_analyze::ingest::{CompressionMode, Log, MessageFilter, ReadOptions};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

#[path = "../../tests/support/cli.rs"]
mod cli;

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("compression-test-")
        .tempdir()
        .expect("temp dir")
}

fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// `puma-analyze ARGS` with `TMPDIR` set to `tmpdir`.
fn run_in(tmpdir: &Path, args: &[&str]) -> cli::Run {
    let out = Command::new(cli::BIN)
        .args(args)
        .env("TMPDIR", tmpdir)
        .output()
        .expect("run puma-analyze");
    cli::Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Names and bytes of every file in `dir`.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, std::fs::read(&p).unwrap_or_default())
        })
        .collect();
    v.sort();
    v
}

/// std_msgs/String `text` as little-endian CDR.
fn string_cdr(text: &str) -> Vec<u8> {
    let mut v = vec![0, 1, 0, 0];
    v.extend(((text.len() + 1) as u32).to_le_bytes());
    v.extend(text.as_bytes());
    v.push(0);
    v
}

const N: usize = 50;
const T0: u64 = 1_700_000_000_000_000_000;

/// The plain messages every fixture holds: (log time, CDR).
fn plain() -> Vec<(u64, Vec<u8>)> {
    (0..N)
        .map(|i| {
            let text = format!("message {i} {}", "abc".repeat(i % 17));
            (T0 + i as u64 * 1_000_000, string_cdr(&text))
        })
        .collect()
}

fn zstd(data: &[u8]) -> Vec<u8> {
    zstd::bulk::compress(data, 3).unwrap()
}

/// A rosbag2 (Iron tables) database at `path` with [`plain`] on
/// `/chatter`, each message's data a zstd frame when `per_message`.
fn make_db(path: &Path, per_message: bool) {
    let c = rusqlite::Connection::open(path).unwrap();
    c.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (4, 'humble');
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
         INSERT INTO topics VALUES (1, '/chatter', 'std_msgs/msg/String', 'cdr', '', '');
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    for (t, data) in plain() {
        let data = if per_message { zstd(&data) } else { data };
        tx.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
            rusqlite::params![t as i64, data],
        )
        .unwrap();
    }
    tx.commit().unwrap();
}

/// An MCAP file (zstd chunks, as rosbag2 writes) of [`plain`] on
/// `/chatter`, each message's data a zstd frame when `per_message`.
fn make_mcap(per_message: bool) -> Vec<u8> {
    let mut w = WriteOptions::new()
        .profile("ros2")
        .chunk_size(Some(512))
        .create(Cursor::new(Vec::new()))
        .unwrap();
    let sid = w
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data")
        .unwrap();
    let cid = w
        .add_channel(sid, "/chatter", "cdr", &BTreeMap::new())
        .unwrap();
    for (k, (t, data)) in plain().into_iter().enumerate() {
        let data = if per_message { zstd(&data) } else { data };
        let h = MessageHeader {
            channel_id: cid,
            sequence: k as u32,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&h, &data).unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// A bag directory `dir` whose `metadata.yaml` names `file`, in `storage`
/// with rosbag2's `mode` (`file`, `message`).
fn write_metadata(dir: &Path, storage: &str, file: &str, mode: &str) {
    let yaml = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {storage}\n  \
         relative_file_paths:\n    - {file}\n  message_count: {N}\n  \
         compression_format: zstd\n  compression_mode: {mode}\n"
    );
    std::fs::write(dir.join("metadata.yaml"), yaml).unwrap();
}

/// (log time, data) of every message the library streams, and its issues.
fn stream(path: &Path, opts: &ReadOptions) -> (Vec<(u64, Vec<u8>)>, Vec<String>) {
    let log = Log::open_with(path, opts).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut m = log.messages(&MessageFilter::new()).unwrap();
    let mut out = Vec::new();
    while let Some(x) = m.next() {
        let x = x.unwrap();
        out.push((x.log_time_ns, x.data.to_vec()));
    }
    let issues = m.take_issues().iter().map(|e| e.to_string()).collect();
    (out, issues)
}

/// `cat`'s `/chatter` texts.
fn cat_texts(stdout: &str) -> Vec<String> {
    stdout
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            v["message"]["data"].as_str().unwrap().to_owned()
        })
        .collect()
}

fn expected_texts() -> Vec<String> {
    (0..N)
        .map(|i| format!("message {i} {}", "abc".repeat(i % 17)))
        .collect()
}

/// A message-compressed `.db3` alone (no `metadata.yaml`, no metadata
/// table) and in MCAP: told by the frame magic, every message decompressed
/// to the plain bytes; `info` says message mode for the database (its
/// first row), `cat` gives every text; nothing written beside the file.
#[test]
fn message_compressed_files_read_every_message_decompressed() {
    let dir = tmp();
    let scratch = tmp();
    let db = dir.path().join("bare.db3");
    make_db(&db, true);
    let mcap = dir.path().join("frames.mcap");
    std::fs::write(&mcap, make_mcap(true)).unwrap();
    let before = snapshot(dir.path());
    for p in [&db, &mcap] {
        let (got, issues) = stream(p, &ReadOptions::default());
        assert!(issues.is_empty(), "{issues:?}");
        assert_eq!(got, plain(), "{}", p.display());
        let r = run_in(scratch.path(), &["cat", s(p)]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert_eq!(cat_texts(&r.stdout), expected_texts());
    }
    let r = run_in(scratch.path(), &["info", "--json", s(&db)]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["rosbag2_compression"]["mode"], "message", "{v}");
    assert_eq!(v["rosbag2_compression"]["format"], "zstd");
    let log = Log::open(&db).unwrap();
    assert_eq!(log.compression(), Some(CompressionMode::Message));
    assert_eq!(snapshot(dir.path()), before);
    assert!(snapshot(scratch.path()).is_empty());
}

/// Whole-file compressed splits (`NAME_0.db3.zstd`, `NAME_0.mcap.zstd`,
/// `metadata.yaml` `compression_mode: file`), and a bare `.mcap.zstd`:
/// read from a private decompressed copy by every command, the same
/// messages as the plain files; the bag directory unchanged and the
/// temporary directory empty after each command (the MCAP copy never has
/// a name, the database's directory is removed).
#[test]
fn file_compressed_splits_read_from_a_private_copy_and_leave_nothing() {
    let dir = tmp();
    let scratch = tmp();
    let db_bag = dir.path().join("db_bag");
    std::fs::create_dir(&db_bag).unwrap();
    let plain_db = dir.path().join("plain.db3");
    make_db(&plain_db, false);
    std::fs::write(
        db_bag.join("db_bag_0.db3.zstd"),
        zstd(&std::fs::read(&plain_db).unwrap()),
    )
    .unwrap();
    write_metadata(&db_bag, "sqlite3", "db_bag_0.db3.zstd", "file");
    let mcap_bag = dir.path().join("mcap_bag");
    std::fs::create_dir(&mcap_bag).unwrap();
    std::fs::write(
        mcap_bag.join("mcap_bag_0.mcap.zstd"),
        zstd(&make_mcap(false)),
    )
    .unwrap();
    write_metadata(&mcap_bag, "mcap", "mcap_bag_0.mcap.zstd", "file");
    let bare = dir.path().join("bare.mcap.zstd");
    std::fs::write(&bare, zstd(&make_mcap(false))).unwrap();
    for bag in [&db_bag, &mcap_bag, &bare] {
        let shown = bag.file_name().unwrap().to_string_lossy().into_owned();
        let parent = if bag.is_dir() {
            bag.as_path()
        } else {
            dir.path()
        };
        let before = snapshot(parent);
        let (got, issues) = stream(bag, &ReadOptions::default());
        assert!(issues.is_empty(), "{shown}: {issues:?}");
        assert_eq!(got, plain(), "{shown}");
        let log = Log::open(bag).unwrap();
        assert_eq!(log.compression(), Some(CompressionMode::File), "{shown}");
        assert!(log.files[0].path.to_string_lossy().ends_with(".zstd"));
        drop(log);
        let r = run_in(scratch.path(), &["cat", s(bag)]);
        assert_eq!(r.code, 0, "{shown}: {}", r.stderr);
        assert_eq!(cat_texts(&r.stdout), expected_texts(), "{shown}");
        assert!(
            snapshot(scratch.path()).is_empty(),
            "{shown}: cat left files"
        );
        let r = run_in(scratch.path(), &["info", "--json", s(bag)]);
        assert_eq!(r.code, 0, "{shown}: {}", r.stderr);
        let v: Value = serde_json::from_str(&r.stdout).unwrap();
        assert_eq!(v["rosbag2_compression"]["mode"], "file", "{shown}: {v}");
        assert_eq!(v["files"][0]["rosbag2_compression"]["mode"], "file");
        assert_eq!(v["messages"], N);
        let r = run_in(scratch.path(), &["info", s(bag)]);
        assert!(
            r.stdout.contains("compression: zstd, file mode"),
            "{}",
            r.stdout
        );
        let out = dir.path().join(format!("{shown}.converted.mcap"));
        let r = run_in(scratch.path(), &["convert", s(bag), "-o", s(&out)]);
        assert_eq!(r.code, 0, "{shown}: {}", r.stderr);
        let (back, _) = stream(&out, &ReadOptions::default());
        assert_eq!(back, plain(), "{shown}: converted");
        assert_eq!(Log::open(&out).unwrap().compression(), None);
        std::fs::remove_file(&out).unwrap();
        assert!(snapshot(scratch.path()).is_empty(), "{shown}: left files");
        assert_eq!(snapshot(parent), before, "{shown}: written beside the bag");
    }
}

/// A split that decompresses to more than `--scratch-limit` is refused,
/// naming the split and the limit; a temporary directory that cannot be
/// written is named too. Nothing is left behind either way.
#[test]
fn the_private_copy_is_bounded_and_its_failures_named() {
    let dir = tmp();
    let scratch = tmp();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    assert!(make_mcap(false).len() > 1024);
    std::fs::write(bag.join("bag_0.mcap.zstd"), zstd(&make_mcap(false))).unwrap();
    write_metadata(&bag, "mcap", "bag_0.mcap.zstd", "file");
    let r = run_in(scratch.path(), &["--scratch-limit", "1K", "cat", s(&bag)]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("bag_0.mcap.zstd")
            && r.stderr.contains("more than the limit of 1024 bytes")
            && r.stderr.contains("--scratch-limit"),
        "{}",
        r.stderr
    );
    let r = run_in(scratch.path(), &["--scratch-limit", "4X", "cat", s(&bag)]);
    assert_eq!(r.code, 2, "{}", r.stderr);
    assert!(r.stderr.contains("`4X` is no byte count"), "{}", r.stderr);
    let missing = scratch.path().join("not-there");
    let r = run_in(&missing, &["cat", s(&bag)]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("bag_0.mcap.zstd") && r.stderr.contains("private temporary file"),
        "{}",
        r.stderr
    );
    let opts = ReadOptions::default().scratch_bytes(make_mcap(false).len() as u64);
    assert_eq!(stream(&bag, &opts).0, plain(), "exactly at the limit");
    assert!(snapshot(scratch.path()).is_empty());
}

// ---------------------------------------------------------------------------
// Against Python rosbags.

fn py(script: &str, args: &[&str]) -> String {
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(script);
    let out = python::command()
        .arg(script)
        .args(args)
        .output()
        .expect("python");
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

/// Removes the paths (which differ between the bags) from a JSON report.
fn strip_paths(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.retain(|k, _| {
                !["path", "log", "input", "files", "name", "source"].contains(&k.as_str())
            });
            m.values_mut().for_each(strip_paths);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_paths),
        _ => {}
    }
}

/// The tables `export` wrote into `dir`, by file name (the manifest, which
/// names the source bag, is compared apart).
fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    snapshot(dir)
        .into_iter()
        .filter(|(name, _)| name != "manifest.json")
        .collect()
}

/// `export`'s manifest in `dir` without its `source` (the bag's path).
fn manifest_of(dir: &Path) -> Value {
    let text =
        std::fs::read_to_string(dir.join("manifest.json")).expect("export writes manifest.json");
    let mut v: Value = serde_json::from_str(&text).expect("manifest.json is JSON");
    v.as_object_mut().map(|o| o.remove("source"));
    v
}

/// The six bags rosbags writes (sqlite3 and mcap storage; compression
/// none, file, message) read as rosbags reads them: the stream's bytes
/// equal rosbags' Reader's (which decompresses), `cat` equals rosbags'
/// deserialization field by field, `info` says the mode, `analyze --json`
/// and the `export` tables equal those of the uncompressed bag, and
/// `convert` writes a plain MCAP whose messages Python `mcap` reads back
/// as rosbags does, with zstd chunks.
#[test]
fn every_kind_reads_as_rosbags_reads_it() {
    if !python::ready(&["rosbags", "numpy", "yaml", "mcap"]) {
        return;
    }
    let dir = tmp();
    let scratch = tmp();
    let man: Value =
        serde_json::from_str(&py("compressed_bags.py", &["make", s(dir.path())])).unwrap();
    for plugin in ["sqlite3", "mcap"] {
        let none = dir.path().join(format!("{plugin}_none"));
        let reference = run_in(scratch.path(), &["analyze", "--json", s(&none)]);
        assert_eq!(reference.code, 0, "{}", reference.stderr);
        let mut reference: Value = serde_json::from_str(&reference.stdout).unwrap();
        strip_paths(&mut reference);
        let none_tables = dir.path().join(format!("{plugin}_none.tables"));
        let r = run_in(
            scratch.path(),
            &["export", s(&none), "-o", s(&none_tables), "--format", "csv"],
        );
        assert_eq!(r.code, 0, "{}", r.stderr);
        for mode in ["none", "file", "message"] {
            let name = format!("{plugin}_{mode}");
            let bag = dir.path().join(&name);
            let before = snapshot(&bag);
            let expected: Vec<(String, u64, String)> =
                serde_json::from_str(&py("sqlite_bags.py", &["read", s(&bag)])).unwrap();
            assert_eq!(
                expected.len() as u64,
                man[&name]["messages"].as_u64().unwrap()
            );
            let log = Log::open(&bag).unwrap();
            let mut m = log.messages(&MessageFilter::new()).unwrap();
            let mut got = Vec::new();
            while let Some(x) = m.next() {
                let x = x.unwrap();
                got.push((x.channel.topic.clone(), x.log_time_ns, hex(x.data)));
            }
            assert!(m.take_issues().is_empty(), "{name}");
            assert_eq!(
                got, expected,
                "{name}: the stream differs from rosbags' Reader"
            );
            drop(m);
            drop(log);

            let cat = run_in(scratch.path(), &["cat", s(&bag)]);
            assert_eq!(cat.code, 0, "{name}: {}", cat.stderr);
            let cat_file = dir.path().join(format!("{name}.ndjson"));
            std::fs::write(&cat_file, &cat.stdout).unwrap();
            let cmp: Value = serde_json::from_str(&py(
                "sqlite_bags.py",
                &["compare-cat", s(&bag), s(&cat_file)],
            ))
            .unwrap();
            assert_eq!(
                cmp["compared"].as_u64(),
                Some(expected.len() as u64),
                "{name}"
            );

            let info = run_in(scratch.path(), &["info", "--json", s(&bag)]);
            assert_eq!(info.code, 0, "{name}: {}", info.stderr);
            let v: Value = serde_json::from_str(&info.stdout).unwrap();
            let want = if mode == "none" {
                Value::Null
            } else {
                Value::from(mode)
            };
            assert_eq!(v["rosbag2_compression"]["mode"], want, "{name}: {v}");
            assert_eq!(
                v["bag"]["compression_mode"],
                if mode == "none" { "" } else { mode }
            );
            assert_eq!(v["messages"].as_u64(), Some(expected.len() as u64));

            let a = run_in(scratch.path(), &["analyze", "--json", s(&bag)]);
            assert_eq!(a.code, 0, "{name}: {}", a.stderr);
            let mut a: Value = serde_json::from_str(&a.stdout).unwrap();
            strip_paths(&mut a);
            assert_eq!(
                a, reference,
                "{name}: analyze differs from the uncompressed bag's"
            );

            let tables = dir.path().join(format!("{name}.export"));
            let r = run_in(
                scratch.path(),
                &["export", s(&bag), "-o", s(&tables), "--format", "csv"],
            );
            assert_eq!(r.code, 0, "{name}: {}", r.stderr);
            assert_eq!(files_of(&tables), files_of(&none_tables), "{name}: export");
            assert_eq!(
                manifest_of(&tables),
                manifest_of(&none_tables),
                "{name}: manifest"
            );

            let out = dir.path().join(format!("{name}.converted.mcap"));
            let r = run_in(scratch.path(), &["convert", s(&bag), "-o", s(&out)]);
            assert_eq!(r.code, 0, "{name}: {}", r.stderr);
            let back: Vec<(String, u64, String)> =
                serde_json::from_str(&py("compressed_bags.py", &["mcap-read", s(&out)])).unwrap();
            assert_eq!(
                back, expected,
                "{name}: convert's output, read by Python mcap"
            );
            let info = run_in(scratch.path(), &["info", "--json", s(&out)]);
            let v: Value = serde_json::from_str(&info.stdout).unwrap();
            assert_eq!(v["rosbag2_compression"], Value::Null, "{name}: {v}");
            assert_eq!(v["compression"][0]["compression"], "zstd", "{name}: chunks");

            assert_eq!(snapshot(&bag), before, "{name}: written beside the bag");
            assert!(
                snapshot(scratch.path()).is_empty(),
                "{name}: temporary files left"
            );
        }
    }
}
