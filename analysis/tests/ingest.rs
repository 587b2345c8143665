//! Tests of `puma_analyze::ingest` and the `info`, `cat` and `recover`
//! subcommands.
//!
//! Fixtures are written in memory with the mcap crate's writer (zstd, lz4,
//! uncompressed, chunked and not, overlapping chunks) and with Python
//! rosbags (tests/py/ingest_fixtures.py); Python's mcap and mcap-ros2
//! readers are the independent reference (tests/py/ingest_check.py). Without
//! those Python packages the Python tests follow the one policy of
//! `tests/support/python.rs` (skipped with a line, required under CI).
//!
//! Each test gets its own temp dir. The built binary is run for the CLI
//! behaviour (exit statuses, messages).

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::{Cursor, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use mcap::records::{op, MessageHeader, Metadata, Record};
use mcap::{Attachment, Compression, WriteOptions, Writer};
use puma_analyze::ingest::{Log, MessageFilter, ReadOptions, RecoverOptions};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

// ---------------------------------------------------------------------------
// Harness.

const T0: u64 = 1_700_000_000_000_000_000;

fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("ingest-test-")
        .tempdir()
        .expect("temp dir")
}

#[path = "../../tests/support/cli.rs"]
mod cli;
use cli::{run, Run, BIN};

fn run_p(args: &[&str], paths: &[&Path]) -> Run {
    let mut all: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    all.extend(paths.iter().map(|p| p.display().to_string()));
    let refs: Vec<&str> = all.iter().map(String::as_str).collect();
    run(&refs)
}

fn info_json(path: &Path) -> (i32, Value) {
    let r = run_p(&["info", "--json"], &[path]);
    let v: Value = serde_json::from_str(&r.stdout)
        .unwrap_or_else(|e| panic!("info --json: {e}\n{}\n{}", r.stdout, r.stderr));
    (r.code, v)
}

fn cat_lines(args: &[&str], path: &Path) -> (Run, Vec<Value>) {
    let mut a = vec!["cat".to_owned(), path.display().to_string()];
    a.extend(args.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    let r = run(&refs);
    let lines = r
        .stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("NDJSON line"))
        .collect();
    (r, lines)
}

fn py_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py")
}

/// Run a Python helper; `None` when Python's packages are missing outside
/// CI (the policy of `tests/support/python.rs`).
fn py(script: &str, args: &[&str]) -> Option<String> {
    if !python::ready(&["rosbags", "mcap", "mcap_ros2", "numpy", "yaml"]) {
        return None;
    }
    let out = python::command()
        .arg(py_dir().join(script))
        .args(args)
        .output()
        .expect("python3");
    assert!(
        out.status.success(),
        "{script} {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Write the rosbags fixtures into `dir`; returns their manifest.
fn rosbags_fixtures(dir: &Path) -> Option<Value> {
    let out = py("ingest_fixtures.py", &[dir.to_str().unwrap()])?;
    Some(serde_json::from_str(&out).expect("manifest"))
}

// ---------------------------------------------------------------------------
// Fixtures written with the mcap crate.

/// A made-up ros2msg type and its CDR encoding.
const COUNTER_MSG: &str = "uint32 n\nfloat64 x\nstring label\n";

fn counter_cdr(n: u32, x: f64, label: &str) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend_from_slice(&n.to_le_bytes());
    b.extend_from_slice(&[0; 4]);
    b.extend_from_slice(&x.to_le_bytes());
    b.extend_from_slice(&(label.len() as u32 + 1).to_le_bytes());
    b.extend_from_slice(label.as_bytes());
    b.push(0);
    b
}

/// What a fixture holds.
struct Plan {
    /// (topic index, log time) per message, in write order.
    messages: Vec<(usize, u64)>,
    /// Finish the chunk after these message indexes.
    flush_after: Vec<usize>,
}

const TOPICS: [&str; 3] = ["/counter", "/status", "/other"];

fn write_fixture(opts: WriteOptions, plan: &Plan, extras: bool) -> Vec<u8> {
    let mut w =
        Writer::with_options(Cursor::new(Vec::new()), opts.profile("ros2")).expect("writer");
    let s = w
        .add_schema("test_msgs/msg/Counter", "ros2msg", COUNTER_MSG.as_bytes())
        .unwrap();
    let js = w
        .add_schema("Status", "jsonschema", br#"{"type":"object"}"#)
        .unwrap();
    let c0 = w
        .add_channel(s, TOPICS[0], "cdr", &BTreeMap::new())
        .unwrap();
    let c1 = w
        .add_channel(js, TOPICS[1], "json", &BTreeMap::new())
        .unwrap();
    let c2 = w
        .add_channel(
            s,
            TOPICS[2],
            "cdr",
            &BTreeMap::from([("k".to_owned(), "v".to_owned())]),
        )
        .unwrap();
    let ids = [c0, c1, c2];
    if extras {
        w.write_metadata(&Metadata {
            name: "run".into(),
            metadata: BTreeMap::from([
                ("scenario".into(), "circle".into()),
                ("seed".into(), "7".into()),
            ]),
        })
        .unwrap();
        w.attach(&Attachment {
            log_time: T0,
            create_time: T0,
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: Cow::Owned(b"name = \"circle\"\n".repeat(10)),
        })
        .unwrap();
    }
    for (i, &(topic, t)) in plan.messages.iter().enumerate() {
        let data = match topic {
            1 => format!(r#"{{"i":{i},"ok":true}}"#).into_bytes(),
            _ => counter_cdr(i as u32, i as f64 * 0.25, &format!("m{i}")),
        };
        let h = MessageHeader {
            channel_id: ids[topic],
            sequence: i as u32,
            log_time: t,
            publish_time: t + 1,
        };
        w.write_to_known_channel(&h, &data).unwrap();
        if plan.flush_after.contains(&i) {
            w.flush().unwrap();
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// `n` messages, 1 ms apart, cycling through the topics.
fn simple_plan(n: usize) -> Plan {
    Plan {
        messages: (0..n).map(|i| (i % 3, T0 + i as u64 * 1_000_000)).collect(),
        flush_after: vec![],
    }
}

fn small_chunks() -> WriteOptions {
    WriteOptions::new()
        .chunk_size(Some(4096))
        .compression_threads(0)
}

fn write_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The records of a file: (offset, opcode, total length), up to the data end.
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() {
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, opcode, 9 + len));
        if opcode == op::DATA_END {
            break;
        }
        pos += 9 + len;
    }
    out
}

/// Messages in the chunk record at `rec` (prefix included).
fn chunk_messages(rec: &[u8]) -> usize {
    match mcap::parse_record(rec[0], &rec[9..]).unwrap() {
        Record::Chunk { header, data } => mcap::read::ChunkReader::new(header, &data)
            .unwrap()
            .filter(|r| matches!(r, Ok(Record::Message { .. })))
            .count(),
        _ => panic!("not a chunk"),
    }
}

/// Messages the mcap crate reads from a whole file (strict: end magic,
/// known channels); panics on any error.
fn mcap_count(bytes: &[u8]) -> usize {
    let mut n = 0;
    for m in mcap::MessageStream::new(bytes).unwrap() {
        m.unwrap();
        n += 1;
    }
    n
}

/// All messages through the library, as (topic, log time).
fn stream_all(path: &Path, filter: &MessageFilter) -> Vec<(String, u64)> {
    let log = Log::open(path).unwrap();
    let mut m = log.messages(filter).unwrap();
    let mut out = Vec::new();
    while let Some(msg) = m.next() {
        let msg = msg.unwrap();
        out.push((msg.channel.topic.clone(), msg.log_time_ns));
    }
    out
}

// ---------------------------------------------------------------------------
// info.

#[test]
fn info_counts_topics_times_and_compression_match_what_was_written() {
    let dir = tmp();
    for (name, compression, chunked) in [
        ("zstd.mcap", Some(Compression::Zstd), true),
        ("lz4.mcap", Some(Compression::Lz4), true),
        ("none.mcap", None, true),
        ("unchunked.mcap", None, false),
    ] {
        let bytes = write_fixture(
            small_chunks().compression(compression).use_chunks(chunked),
            &simple_plan(900),
            true,
        );
        let path = write_file(dir.path(), name, &bytes);
        let (code, v) = info_json(&path);
        assert_eq!(code, 0, "{name}: {v}");
        assert_eq!(v["messages"], 900, "{name}");
        assert_eq!(v["start"]["ns"], T0);
        assert_eq!(v["end"]["ns"], T0 + 899 * 1_000_000);
        assert_eq!(v["start"]["iso"], "2023-11-14T22:13:20.000000000Z");
        assert_eq!(v["duration_ns"], 899_000_000u64);
        let topics = v["topics"].as_array().unwrap();
        assert_eq!(topics.len(), 3);
        for t in topics {
            assert_eq!(t["count"], 300, "{name} {t}");
            let rate = t["rate_hz"].as_f64().unwrap();
            assert!((rate - 300.0 / 0.899).abs() < 1e-9, "{rate}");
        }
        let status = topics.iter().find(|t| t["topic"] == "/status").unwrap();
        assert_eq!(status["type"], "Status");
        assert_eq!(status["message_encoding"], "json");
        assert_eq!(status["schema_encoding"], "jsonschema");
        let comp = v["compression"].as_array().unwrap();
        if chunked {
            assert_eq!(comp.len(), 1, "{name}: {comp:?}");
            let expect = match compression {
                Some(Compression::Zstd) => "zstd",
                Some(Compression::Lz4) => "lz4",
                None => "none",
            };
            assert_eq!(comp[0]["compression"], expect);
            assert!(comp[0]["chunks"].as_u64().unwrap() > 3);
        } else {
            assert!(comp.is_empty());
        }
        assert_eq!(v["metadata"][0]["name"], "run");
        assert_eq!(v["metadata"][0]["entries"]["scenario"], "circle");
        assert_eq!(v["attachments"][0]["name"], "scenario.toml");
        assert_eq!(v["attachments"][0]["media_type"], "application/toml");
        assert_eq!(v["attachments"][0]["size_bytes"], 160);
        assert_eq!(v["files"][0]["source"], "index");
        // The text form says the same.
        let text = run_p(&["info"], &[&path]);
        assert_eq!(text.code, 0);
        assert!(text.stdout.contains("messages:    900"), "{}", text.stdout);
        assert!(text.stdout.contains("test_msgs/msg/Counter"));
        assert!(text.stdout.contains("(1700000000000000000)"));
    }
}

/// `info` must not read the data section of a file with a summary (it has
/// to be fast on hour-long files): with every chunk's bytes zeroed, it
/// still reports the same counts and succeeds.
#[test]
fn info_reads_the_summary_without_touching_the_data_section() {
    let dir = tmp();
    let mut bytes = write_fixture(small_chunks(), &simple_plan(3000), true);
    let recs = records(&bytes);
    let mut zeroed = 0;
    for &(off, opcode, len) in &recs {
        if opcode == op::CHUNK {
            bytes[off + 9 + 60..off + len].fill(0);
            zeroed += 1;
        }
    }
    assert!(zeroed > 10);
    let path = write_file(dir.path(), "zeroed.mcap", &bytes);
    let (code, v) = info_json(&path);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["messages"], 3000);
    assert_eq!(v["compression"][0]["chunks"], zeroed);
}

#[test]
fn info_on_a_bag_reads_splits_in_metadata_order() {
    let tmpdir = tmp();
    let dir = tmpdir.path();
    let Some(manifest) = rosbags_fixtures(dir) else {
        return;
    };
    let split = dir.join("split");
    let (code, v) = info_json(&split);
    assert_eq!(code, 0, "{v}");
    assert_eq!(v["kind"], "bag");
    let names: Vec<String> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| {
            Path::new(f["path"].as_str().unwrap())
                .file_name()
                .unwrap()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    assert_eq!(names, ["z_part.mcap", "a_part.mcap", "m_part.mcap"]);
    let m = &manifest["split"];
    assert_eq!(v["messages"], m["message_count"]);
    assert_eq!(v["start"]["ns"], m["start"]);
    assert_eq!(v["end"]["ns"], m["end"]);
    for (topic, t) in m["topics"].as_object().unwrap() {
        let got = v["topics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["topic"] == *topic)
            .unwrap();
        assert_eq!(got["count"], t["count"], "{topic}");
        assert_eq!(got["type"], t["type"], "{topic}");
    }
    // Its metadata.yaml stands for the bag.
    let (code, v2) = info_json(&split.join("metadata.yaml"));
    assert_eq!(code, 0);
    assert_eq!(v2["files"], v["files"]);
    // cat reads the splits in that order: log times never go back.
    let (r, lines) = cat_lines(&[], &split);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(lines.len() as u64, m["message_count"].as_u64().unwrap());
    let times: Vec<u64> = lines
        .iter()
        .map(|l| l["log_time"].as_u64().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(times[0], m["start"].as_u64().unwrap());
    for name in ["plain", "zstd"] {
        let (code, v) = info_json(&dir.join(name));
        assert_eq!(code, 0);
        assert_eq!(v["messages"], manifest[name]["message_count"]);
        assert_eq!(
            v["files"][0]["library"].as_str().unwrap().split('-').next(),
            Some("rosbags")
        );
        let comp = if name == "zstd" { "zstd" } else { "none" };
        assert_eq!(v["compression"][0]["compression"], comp);
        assert_eq!(v["metadata"][0]["name"], "rosbag2");
        assert!(v["metadata"][0]["entries"]["serialized_metadata"]
            .as_str()
            .unwrap()
            .contains("relative_file_paths"));
    }
}

#[test]
fn bag_without_metadata_reads_mcap_files_in_natural_order_with_a_warning() {
    let dir = tmp();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    // bag_10 holds the later messages; name order would put it first.
    let early = Plan {
        messages: (0..30).map(|i| (0, T0 + i)).collect(),
        flush_after: vec![],
    };
    let late = Plan {
        messages: (0..30).map(|i| (0, T0 + 1000 + i)).collect(),
        flush_after: vec![],
    };
    write_file(
        &bag,
        "bag_2.mcap",
        &write_fixture(small_chunks(), &early, false),
    );
    write_file(
        &bag,
        "bag_10.mcap",
        &write_fixture(small_chunks(), &late, false),
    );
    let (r, lines) = cat_lines(&[], &bag);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert!(
        r.stderr.contains("metadata.yaml") && r.stderr.contains("missing"),
        "{}",
        r.stderr
    );
    let times: Vec<u64> = lines
        .iter()
        .map(|l| l["log_time"].as_u64().unwrap())
        .collect();
    assert_eq!(
        times,
        (0..30)
            .map(|i| T0 + i)
            .chain((0..30).map(|i| T0 + 1000 + i))
            .collect::<Vec<_>>()
    );
    // A metadata.yaml that is not rosbag2's: the same fallback.
    std::fs::write(bag.join("metadata.yaml"), "just: [text").unwrap();
    let r = run_p(&["info"], &[&bag]);
    assert_eq!(r.code, 0);
    assert!(
        r.stderr.contains("not a rosbag2 metadata file"),
        "{}",
        r.stderr
    );
}

// ---------------------------------------------------------------------------
// cat.

#[test]
fn cat_matches_the_mcap_ros2_decoder_on_rosbags_files() {
    let out = tmp();
    let dir = out.path();
    let Some(_) = rosbags_fixtures(dir) else {
        return;
    };
    for name in ["plain", "zstd", "split"] {
        let input = dir.join(name);
        let (r, lines) = cat_lines(&[], &input);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        assert!(lines.len() >= 600);
        let ndjson = write_file(out.path(), &format!("{name}.ndjson"), r.stdout.as_bytes());
        let res = py(
            "ingest_check.py",
            &[
                "compare-cat",
                input.to_str().unwrap(),
                ndjson.to_str().unwrap(),
            ],
        )
        .unwrap();
        let v: Value = serde_json::from_str(&res).unwrap();
        assert_eq!(
            v["compared"].as_u64().unwrap(),
            lines.len() as u64,
            "{name}"
        );
    }
}

#[test]
fn cat_filters_by_topic_limit_and_time() {
    let out = tmp();
    let dir = out.path();
    let Some(manifest) = rosbags_fixtures(dir) else {
        return;
    };
    let input = dir.join("zstd");
    let start = manifest["zstd"]["start"].as_u64().unwrap();
    // Relative seconds, absolute Unix seconds, and RFC 3339 give the same window.
    let rel = ["--start", "0.25", "--end", "0.75"];
    let abs_start = format!(
        "{}.{:09}",
        (start + 250_000_000) / 1_000_000_000,
        (start + 250_000_000) % 1_000_000_000
    );
    let abs_end = format!(
        "{}.{:09}",
        (start + 750_000_000) / 1_000_000_000,
        (start + 750_000_000) % 1_000_000_000
    );
    let (r1, l1) = cat_lines(&rel, &input);
    let (r2, l2) = cat_lines(&["--start", &abs_start, "--end", &abs_end], &input);
    assert_eq!(r1.code, 0, "{}", r1.stderr);
    assert_eq!(r2.code, 0, "{}", r2.stderr);
    assert_eq!(l1, l2);
    assert!(!l1.is_empty());
    for l in &l1 {
        let t = l["log_time"].as_u64().unwrap();
        assert!(t >= start + 250_000_000 && t < start + 750_000_000);
    }
    let ndjson = write_file(out.path(), "window.ndjson", r1.stdout.as_bytes());
    let s = (start + 250_000_000).to_string();
    let e = (start + 750_000_000).to_string();
    py(
        "ingest_check.py",
        &[
            "compare-cat",
            input.to_str().unwrap(),
            ndjson.to_str().unwrap(),
            "--start",
            &s,
            "--end",
            &e,
        ],
    );

    let (r, lines) = cat_lines(
        &["--topic", "/imu", "--topic", "/big", "--limit", "25"],
        &input,
    );
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(lines.len(), 25);
    assert!(lines
        .iter()
        .all(|l| l["topic"] == "/imu" || l["topic"] == "/big"));
    let ndjson = write_file(out.path(), "topics.ndjson", r.stdout.as_bytes());
    py(
        "ingest_check.py",
        &[
            "compare-cat",
            input.to_str().unwrap(),
            ndjson.to_str().unwrap(),
            "--topic",
            "/imu",
            "--topic",
            "/big",
            "--limit",
            "25",
        ],
    );
    let iso = run_p(
        &["cat", "--start", "2023-11-14T22:13:20.5Z", "-n", "1"],
        &[&input],
    );
    let first: Value = serde_json::from_str(iso.stdout.lines().next().unwrap()).unwrap();
    assert!(first["log_time"].as_u64().unwrap() >= T0 + 500_000_000);
}

#[test]
fn cat_decodes_cdr_and_json_channels_of_the_mcap_writer() {
    let dir = tmp();
    let path = write_file(
        dir.path(),
        "f.mcap",
        &write_fixture(small_chunks(), &simple_plan(30), false),
    );
    let (r, lines) = cat_lines(&[], &path);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(lines.len(), 30);
    assert_eq!(
        lines[0],
        serde_json::json!({"log_time": T0, "topic": "/counter", "type": "test_msgs/msg/Counter",
            "message": {"n": 0, "x": 0.0, "label": "m0"}})
    );
    assert_eq!(lines[1]["message"], serde_json::json!({"i": 1, "ok": true}));
    assert_eq!(lines[1]["type"], "Status");
    assert_eq!(lines[5]["message"]["x"], 1.25);
}

/// Chunks whose time ranges overlap (and messages out of order inside a
/// chunk) come out merged in log-time order.
#[test]
fn overlapping_chunks_and_unsorted_chunks_come_out_in_log_time_order() {
    let dir = tmp();
    // Chunk A: t = 0, 10, ..., 990; chunk B: 5, 15, ..., 995; chunk C: the
    // same as A shifted by 2, written backwards; then loose-free D after all.
    let mut messages = Vec::new();
    for i in 0..100u64 {
        messages.push((0, T0 + i * 10));
    }
    for i in 0..100u64 {
        messages.push((1, T0 + i * 10 + 5));
    }
    for i in (0..100u64).rev() {
        messages.push((2, T0 + i * 10 + 2));
    }
    for i in 0..50u64 {
        messages.push((0, T0 + 2000 + i));
    }
    let plan = Plan {
        messages,
        flush_after: vec![99, 199, 299],
    };
    for compression in [Some(Compression::Zstd), Some(Compression::Lz4), None] {
        let bytes = write_fixture(
            WriteOptions::new()
                .chunk_size(None)
                .compression(compression),
            &plan,
            false,
        );
        assert_eq!(
            records(&bytes).iter().filter(|r| r.1 == op::CHUNK).count(),
            4
        );
        let path = write_file(dir.path(), "overlap.mcap", &bytes);
        let got = stream_all(&path, &MessageFilter::new());
        let mut want: Vec<u64> = plan.messages.iter().map(|m| m.1).collect();
        want.sort();
        assert_eq!(got.iter().map(|m| m.1).collect::<Vec<_>>(), want);
        let (r, lines) = cat_lines(&[], &path);
        assert_eq!(r.code, 0);
        assert_eq!(
            lines
                .iter()
                .map(|l| l["log_time"].as_u64().unwrap())
                .collect::<Vec<_>>(),
            want
        );
        // With a topic filter and a window.
        let f = MessageFilter::new()
            .topic("/other")
            .start_ns(T0 + 500)
            .end_ns(T0 + 700);
        let got = stream_all(&path, &f);
        assert_eq!(got.len(), 20);
        assert!(got.windows(2).all(|w| w[0].1 < w[1].1));
    }
}

/// Messages outside chunks (an unchunked file, with a summary, and a file
/// mixing both) are found and merged in.
#[test]
fn loose_messages_are_read_with_and_without_chunks() {
    let dir = tmp();
    let plan = simple_plan(200);
    let unchunked = write_fixture(WriteOptions::new().use_chunks(false), &plan, true);
    let path = write_file(dir.path(), "loose.mcap", &unchunked);
    let got = stream_all(&path, &MessageFilter::new());
    assert_eq!(got.len(), 200);
    assert_eq!(got[199].1, T0 + 199 * 1_000_000);
    let only = stream_all(&path, &MessageFilter::new().topic("/status"));
    assert_eq!(only.len(), 67);
    // Truncated: scanned, still read.
    let cut = write_file(
        dir.path(),
        "loose-cut.mcap",
        &unchunked[..unchunked.len() * 2 / 3],
    );
    let (code, v) = info_json(&cut);
    assert_eq!(code, 4);
    assert_eq!(v["files"][0]["source"], "scan");
    let n = v["messages"].as_u64().unwrap();
    assert!(n > 100 && n < 200, "{n}");
    assert_eq!(stream_all(&cut, &MessageFilter::new()).len() as u64, n);
}

/// A header record whose opcode, length or both are overwritten (with
/// 0xFF, zeros or another value), in a file with chunks, without, and
/// without a summary: the issue names the header at offset 8, the log is
/// partial, and every message is still read (the records after the header
/// are found after a body shaped like a header's). A file cut inside its
/// header is truncated, not a damaged header.
#[test]
fn a_damaged_header_is_reported_and_costs_no_message() {
    let dir = tmp();
    let plan = simple_plan(300);
    let files = [
        ("chunked", write_fixture(small_chunks(), &plan, true)),
        (
            "unchunked",
            write_fixture(WriteOptions::new().use_chunks(false), &plan, true),
        ),
        (
            "no summary",
            write_fixture(small_chunks().emit_summary_records(false), &plan, true),
        ),
    ];
    let damage: [(&str, fn(&mut [u8])); 5] = [
        ("opcode and length 0xFF", |b| b[8..17].fill(0xff)),
        ("opcode and length 0", |b| b[8..17].fill(0)),
        ("opcode only", |b| b[8] = 0x42),
        ("length only, too long", |b| {
            b[9..17].copy_from_slice(&1000u64.to_le_bytes())
        }),
        ("length only, too short", |b| {
            b[9..17].copy_from_slice(&3u64.to_le_bytes())
        }),
    ];
    for (kind, bytes) in &files {
        assert_eq!(bytes[8], op::HEADER);
        for (what, f) in damage {
            let mut b = bytes.clone();
            f(&mut b);
            let path = write_file(dir.path(), "header.mcap", &b);
            let log = Log::open(&path).unwrap();
            let issues: Vec<String> = log.all_issues().map(|e| e.to_string()).collect();
            assert!(
                issues
                    .iter()
                    .any(|i| i.contains("bad header record at offset 8: ")),
                "{kind}, {what}: {issues:?}"
            );
            assert!(log.is_partial(), "{kind}, {what}");
            assert_eq!(log.message_count(), 300, "{kind}, {what}");
            assert_eq!(
                stream_all(&path, &MessageFilter::new()).len(),
                300,
                "{kind}, {what}"
            );
        }
        // Cut inside the header: truncated, no word of a damaged header.
        let path = write_file(dir.path(), "cut.mcap", &bytes[..20]);
        let log = Log::open(&path).unwrap();
        assert!(log.files[0].truncation.is_some(), "{kind}");
        assert!(
            log.all_issues()
                .all(|e| !e.to_string().contains("bad header record")),
            "{kind}"
        );
    }
}

/// Writers may leave parts out of the summary (statistics, chunk indexes,
/// channels or schemas only in the data, no message indexes, no CRCs):
/// every message is still counted and read, in order.
#[test]
fn files_with_partial_summaries_are_read_in_full() {
    let dir = tmp();
    let variants: Vec<(&str, WriteOptions)> = vec![
        ("no summary", small_chunks().emit_summary_records(false)),
        ("no statistics", small_chunks().emit_statistics(false)),
        ("no chunk index", small_chunks().emit_chunk_indexes(false)),
        (
            "channels only in the data",
            small_chunks().repeat_channels(false),
        ),
        (
            "schemas only in the data",
            small_chunks().repeat_schemas(false),
        ),
        (
            "no message indexes",
            small_chunks().emit_message_indexes(false),
        ),
        (
            "no summary offsets",
            small_chunks().emit_summary_offsets(false),
        ),
        (
            "no CRCs",
            small_chunks()
                .calculate_chunk_crcs(false)
                .calculate_summary_section_crc(false)
                .calculate_data_section_crc(false),
        ),
    ];
    let want: Vec<u64> = (0..900).map(|i| T0 + i * 1_000_000).collect();
    for (name, opts) in variants {
        let path = write_file(
            dir.path(),
            "partial.mcap",
            &write_fixture(opts, &simple_plan(900), true),
        );
        let (code, v) = info_json(&path);
        assert_eq!(code, 0, "{name}: {v}");
        assert_eq!(v["messages"], 900, "{name}");
        assert!(v["chunks"].as_u64().unwrap() > 3, "{name}: {v}");
        for t in v["topics"].as_array().unwrap() {
            assert_eq!(t["count"], 300, "{name}: {t}");
            assert_ne!(t["type"], Value::Null, "{name}: {t}");
        }
        let got = stream_all(&path, &MessageFilter::new());
        assert_eq!(got.iter().map(|m| m.1).collect::<Vec<_>>(), want, "{name}");
        let (r, lines) = cat_lines(&["--topic", "/counter"], &path);
        assert_eq!(r.code, 0, "{name}: {}", r.stderr);
        assert_eq!(lines.len(), 300, "{name}");
        assert!(r.stderr.is_empty(), "{name}: {}", r.stderr);
    }
}

#[test]
fn cat_with_a_topic_not_in_the_log_fails_listing_the_topics() {
    let dir = tmp();
    let path = write_file(
        dir.path(),
        "f.mcap",
        &write_fixture(small_chunks(), &simple_plan(10), false),
    );
    let r = run_p(&["cat", "--topic", "/nope"], &[&path]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("/nope") && r.stderr.contains("/counter, /other, /status"),
        "{}",
        r.stderr
    );
    assert!(r.stdout.is_empty());
}

#[test]
fn cat_into_a_closed_pipe_exits_quietly() {
    let dir = tmp();
    let path = write_file(
        dir.path(),
        "f.mcap",
        &write_fixture(small_chunks(), &simple_plan(30_000), false),
    );
    let mut child = Command::new(BIN)
        .args(["cat", path.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn undecodable_channels_are_reported_once_and_skipped() {
    let dir = tmp();
    let mut w = Writer::with_options(Cursor::new(Vec::new()), WriteOptions::new()).unwrap();
    let proto = w.add_schema("pkg.Msg", "protobuf", b"\x0a\x00").unwrap();
    let bad = w
        .add_schema("pkg/msg/Bad", "ros2msg", b"not_a_type field\n")
        .unwrap();
    let good = w
        .add_schema("test_msgs/msg/Counter", "ros2msg", COUNTER_MSG.as_bytes())
        .unwrap();
    let cp = w
        .add_channel(proto, "/proto", "protobuf", &BTreeMap::new())
        .unwrap();
    let cb = w
        .add_channel(bad, "/bad_schema", "cdr", &BTreeMap::new())
        .unwrap();
    let cg = w
        .add_channel(good, "/good", "cdr", &BTreeMap::new())
        .unwrap();
    for i in 0..10u64 {
        for (c, data) in [
            (cp, vec![1u8, 2]),
            (cb, counter_cdr(1, 1.0, "x")),
            (cg, counter_cdr(i as u32, 0.5, "ok")),
        ] {
            let h = MessageHeader {
                channel_id: c,
                sequence: 0,
                log_time: T0 + i,
                publish_time: T0 + i,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
    }
    // A message too short for its schema.
    let h = MessageHeader {
        channel_id: cg,
        sequence: 0,
        log_time: T0 + 20,
        publish_time: 0,
    };
    w.write_to_known_channel(&h, &[0, 1, 0, 0, 1]).unwrap();
    w.finish().unwrap();
    let path = write_file(dir.path(), "mixed.mcap", &w.into_inner().into_inner());
    let (r, lines) = cat_lines(&[], &path);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert_eq!(lines.len(), 10);
    assert!(lines.iter().all(|l| l["topic"] == "/good"));
    assert_eq!(r.stderr.matches("`/proto`").count(), 1, "{}", r.stderr);
    assert!(r.stderr.contains("protobuf"));
    assert_eq!(r.stderr.matches("`/bad_schema`").count(), 1, "{}", r.stderr);
    assert!(
        r.stderr.contains("message at log time 1700000000000000020"),
        "{}",
        r.stderr
    );
    let ok = run_p(&["cat", "--topic", "/good", "-n", "10"], &[&path]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
}

// ---------------------------------------------------------------------------
// recover.

/// Cut a small file at every record boundary and inside every chunk:
/// recover keeps exactly the messages of the complete chunks (and, from the
/// chunk the cut falls in, the complete message records written of it:
/// counted exactly for uncompressed chunks, at most that chunk's messages
/// for zstd), and writes a valid MCAP that the mcap crate and Python's
/// mcap reader (CRCs validated) read in full.
#[test]
fn recover_keeps_every_message_of_every_complete_chunk() {
    let dir = tmp();
    for compression in [Some(Compression::Zstd), None] {
        let bytes = write_fixture(
            small_chunks().compression(compression),
            &simple_plan(400),
            true,
        );
        recover_at_every_cut(dir.path(), &bytes, compression.is_none());
    }
    let bytes = write_fixture(small_chunks(), &simple_plan(400), true);
    let input = dir.path().join("cut.mcap");
    let output = dir.path().join("out.mcap");
    // The whole file recovers to all its messages, exit 0.
    std::fs::write(&input, &bytes).unwrap();
    let r = run_p(&["recover", "--force", "--json", "-o"], &[&output, &input]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    assert_eq!(v["messages"], 400);
    assert_eq!(v["bytes_lost"], 0);
    assert_eq!(v["attachments"], 1);
    assert_eq!(v["metadata"], 1);
    // A cut file: exit 4, and the report says what was lost.
    std::fs::write(&input, &bytes[..bytes.len() / 2]).unwrap();
    let r = run_p(&["recover", "--force", "-o"], &[&output, &input]);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert!(
        r.stderr.contains("recovered") && r.stderr.contains("byte(s) at the end"),
        "{}",
        r.stderr
    );
    assert!(r.stderr.contains("truncated at byte"), "{}", r.stderr);
}

fn recover_at_every_cut(dir: &Path, bytes: &[u8], exact_salvage: bool) {
    let recs = records(&bytes);
    assert!(recs.iter().filter(|r| r.1 == op::CHUNK).count() >= 5);
    let mut cuts: Vec<usize> = recs.iter().map(|r| r.0).collect();
    for &(off, opcode, len) in &recs {
        if opcode == op::CHUNK {
            cuts.extend([off + 1, off + 9, off + 30, off + len / 2, off + len - 1]);
        }
    }
    cuts.extend([bytes.len() - 1, bytes.len(), 8, 9]);
    let expected = |cut: usize| -> usize {
        recs.iter()
            .filter(|&&(off, opcode, len)| opcode == op::CHUNK && off + len <= cut)
            .map(|&(off, _, len)| chunk_messages(&bytes[off..off + len]))
            .sum()
    };
    let input = dir.join("cut.mcap");
    let output = dir.join("out.mcap");
    let mut validated = 0;
    for (i, &cut) in cuts.iter().enumerate() {
        std::fs::write(&input, &bytes[..cut]).unwrap();
        let report =
            puma_analyze::ingest::recover(&input, &output, &RecoverOptions::new().force(true))
                .unwrap();
        // The chunk the cut falls in, and the messages salvaged from it.
        let cut_chunk = recs
            .iter()
            .find(|r| r.1 == op::CHUNK && r.0 + 9 < cut && cut < r.0 + r.2);
        let salvaged = report.salvaged_messages as usize;
        match cut_chunk {
            None => assert_eq!(salvaged, 0, "cut at {cut}"),
            Some(&(off, _, len)) => {
                assert!(
                    salvaged <= chunk_messages(&bytes[off..off + len]),
                    "cut at {cut}"
                );
                if exact_salvage {
                    // Records start after the 40-byte header of an uncompressed chunk.
                    let body = &bytes[(off + 9 + 40).min(cut)..cut];
                    assert_eq!(salvaged, complete_messages(body), "cut at {cut}");
                }
            }
        }
        let want = expected(cut) + salvaged;
        assert_eq!(report.messages as usize, want, "cut at {cut}");
        // Lost: from the start of the record the cut falls in (nothing
        // when it falls on a boundary or after the data section).
        let inside = recs
            .iter()
            .find(|r| r.0 < cut && cut < r.0 + r.2)
            .map_or(0, |r| cut - r.0);
        let lost = if cut < 8 { cut } else { inside };
        assert_eq!(report.bytes_lost as usize, lost, "cut at {cut}");
        let out = std::fs::read(&output).unwrap();
        let n = mcap_count(&out);
        assert_eq!(n, want, "cut at {cut}");
        let summary = mcap::Summary::read(&out).unwrap().unwrap();
        assert_eq!(summary.stats.unwrap().message_count as usize, want);
        // The attachment and metadata records survive when complete.
        let complete = |opcode| {
            recs.iter()
                .filter(|r| r.1 == opcode && r.0 + r.2 <= cut)
                .count()
        };
        assert_eq!(
            summary.attachment_indexes.len(),
            complete(op::ATTACHMENT),
            "cut at {cut}"
        );
        assert_eq!(
            summary.metadata_indexes.len(),
            complete(op::METADATA),
            "cut at {cut}"
        );
        if i % 7 == 0 && validated < 8 {
            validated += 1;
            let Some(res) = py("ingest_check.py", &["validate", output.to_str().unwrap()]) else {
                continue;
            };
            let v: Value = serde_json::from_str(&res).unwrap();
            assert_eq!(
                v["messages"].as_u64().unwrap() as usize,
                want,
                "cut at {cut}: {v}"
            );
            assert_eq!(v["messages_linear"].as_u64().unwrap() as usize, want);
        }
    }
}

/// Complete message records at the start of a chunk's records.
fn complete_messages(mut b: &[u8]) -> usize {
    let mut n = 0;
    while b.len() >= 9 {
        let len = u64::from_le_bytes(b[1..9].try_into().unwrap()) as usize;
        if b.len() - 9 < len {
            break;
        }
        n += usize::from(b[0] == op::MESSAGE);
        b = &b[9 + len..];
    }
    n
}

/// A writer that streams its chunks (the mcap crate's, pumalab's recorder)
/// leaves, when killed, a chunk whose length fields are still the
/// placeholder u64::MAX: recover keeps the complete records written of it
/// (of a zstd chunk: up to its last complete zstd block, 128 KiB of records).
#[test]
fn recover_salvages_the_chunk_a_killed_streaming_writer_left() {
    let dir = tmp();
    let opts = WriteOptions::new().compression_threads(0);
    let bytes = write_fixture(opts, &simple_plan(40_000), false);
    let recs = records(&bytes);
    let chunks: Vec<_> = recs.iter().filter(|r| r.1 == op::CHUNK).copied().collect();
    assert!(chunks.len() >= 3);
    let (off, _, len) = chunks[1];
    let before: usize = chunks[..1]
        .iter()
        .map(|&(o, _, l)| chunk_messages(&bytes[o..o + l]))
        .sum();
    let in_chunk = chunk_messages(&bytes[off..off + len]);
    let mut cut = bytes[..off + len * 3 / 5].to_vec();
    cut[off + 1..off + 9].copy_from_slice(&u64::MAX.to_le_bytes());
    let body = off + 9;
    cut[body + 16..body + 24].copy_from_slice(&u64::MAX.to_le_bytes());
    cut[body + 24..body + 28].copy_from_slice(&u32::MAX.to_le_bytes());
    cut[body + 36..body + 44].copy_from_slice(&u64::MAX.to_le_bytes());
    let input = write_file(dir.path(), "killed.mcap", &cut);
    let output = dir.path().join("recovered.mcap");
    let r = run_p(&["recover", "--json", "-o"], &[&output, &input]);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert!(
        r.stderr.contains("its length was never written"),
        "{}",
        r.stderr
    );
    let v: Value = serde_json::from_str(&r.stdout).unwrap();
    let salvaged = v["salvaged_messages"].as_u64().unwrap() as usize;
    assert!(
        salvaged > in_chunk / 3 && salvaged < in_chunk,
        "{salvaged} of {in_chunk}"
    );
    assert_eq!(v["messages"].as_u64().unwrap() as usize, before + salvaged);
    assert_eq!(
        mcap_count(&std::fs::read(&output).unwrap()),
        before + salvaged
    );
    // They are the first messages of the original, in order.
    let got: Vec<u64> = stream_all(&output, &MessageFilter::new())
        .iter()
        .map(|m| m.1)
        .collect();
    let want: Vec<u64> = (0..(before + salvaged) as u64)
        .map(|i| T0 + i * 1_000_000)
        .collect();
    assert_eq!(got, want);
    // info and cat on the killed file itself do not use the unverified part.
    let (code, info) = info_json(&input);
    assert_eq!(code, 4);
    assert_eq!(info["messages"].as_u64().unwrap() as usize, before);
}

#[test]
fn recover_a_killed_rosbags_recording() {
    let out = tmp();
    let dir = out.path();
    let Some(_) = rosbags_fixtures(dir) else {
        return;
    };
    let src = std::fs::read(dir.join("plain/plain.mcap")).unwrap();
    let recs = records(&src);
    let first_chunk_end = recs
        .iter()
        .find(|r| r.1 == op::CHUNK)
        .map(|r| r.0 + r.2)
        .unwrap();
    let input = write_file(out.path(), "killed.mcap", &src[..first_chunk_end + 100]);
    let output = out.path().join("recovered.mcap");
    let r = run_p(&["recover", "-o"], &[&output, &input]);
    assert_eq!(r.code, 4, "{}", r.stderr);
    let want =
        chunk_messages(&src[recs.iter().find(|r| r.1 == op::CHUNK).unwrap().0..first_chunk_end]);
    let v: Value = serde_json::from_str(
        &py("ingest_check.py", &["validate", output.to_str().unwrap()]).unwrap(),
    )
    .unwrap();
    assert_eq!(v["messages"].as_u64().unwrap() as usize, want);
    // What was recovered decodes as the original did.
    let (r, lines) = cat_lines(&[], &output);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(lines.len(), want);
    let ndjson = write_file(out.path(), "rec.ndjson", r.stdout.as_bytes());
    py(
        "ingest_check.py",
        &[
            "compare-cat",
            output.to_str().unwrap(),
            ndjson.to_str().unwrap(),
        ],
    );
}

#[test]
fn recover_refuses_to_write_over_its_input_or_an_existing_output() {
    let dir = tmp();
    let bytes = write_fixture(small_chunks(), &simple_plan(50), false);
    let input = write_file(dir.path(), "in.mcap", &bytes);
    let r = run_p(&["recover", "-o"], &[&input, &input]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("refusing to write over the input"),
        "{}",
        r.stderr
    );
    // The same file by another path, even with --force.
    let other = dir.path().join(".").join("in.mcap");
    let r = run_p(&["recover", "--force", "-o"], &[&other, &input]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    let link = dir.path().join("link.mcap");
    std::fs::hard_link(&input, &link).unwrap();
    let r = run_p(&["recover", "--force", "-o"], &[&link, &input]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("refusing"), "{}", r.stderr);
    assert_eq!(std::fs::read(&input).unwrap(), bytes);
    // An existing output needs --force.
    let out = write_file(dir.path(), "out.mcap", b"keep me");
    let r = run_p(&["recover", "-o"], &[&out, &input]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("exists; pass --force"), "{}", r.stderr);
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
    let r = run_p(&["recover", "--force", "-o"], &[&out, &input]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(mcap_count(&std::fs::read(&out).unwrap()), 50);
    // No temporary files are left behind.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        left.iter().all(|n| !n.to_string_lossy().ends_with(".tmp")),
        "{left:?}"
    );
}

// ---------------------------------------------------------------------------
// Bad input.

#[test]
fn bad_inputs_give_clear_errors_with_the_documented_statuses() {
    let dir = tmp();
    let empty = write_file(dir.path(), "empty.mcap", b"");
    for cmd in ["info", "cat"] {
        let r = run_p(&[cmd], &[&empty]);
        assert_eq!(r.code, 1, "{cmd}");
        assert!(
            r.stderr.contains("empty.mcap") && r.stderr.contains("empty file"),
            "{}",
            r.stderr
        );
    }
    let png = write_file(
        dir.path(),
        "image.mcap",
        b"\x89PNG\r\n\x1a\n0000000000000000",
    );
    let r = run_p(&["info"], &[&png]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("image.mcap") && r.stderr.contains("not an MCAP file: bad magic"),
        "{}",
        r.stderr
    );
    let r = run_p(&["recover", "-o"], &[&dir.path().join("o.mcap"), &png]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("bad magic"), "{}", r.stderr);
    let mut sqlite = b"SQLite format 3\0".to_vec();
    sqlite.resize(4096, 0);
    let db3 = write_file(dir.path(), "bag_0.db3", &sqlite);
    // SQLite's magic, then zeros: read as a database, refused as one that
    // is not rosbag2's (no tables), naming the file.
    let r = run_p(&["info"], &[&db3]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("bag_0.db3") && r.stderr.contains("sqlite3 bag"),
        "{}",
        r.stderr
    );
    let nodata = dir.path().join("nodata");
    std::fs::create_dir(&nodata).unwrap();
    std::fs::write(nodata.join("notes.txt"), "x").unwrap();
    let r = run_p(&["info"], &[&nodata]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("no .mcap or .db3 files"), "{}", r.stderr);
    let r = run_p(&["info"], &[&dir.path().join("missing.mcap")]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("missing.mcap"), "{}", r.stderr);
    let r = run(&["info"]);
    assert_eq!(r.code, 2, "usage error");
    let r = run(&["frobnicate"]);
    assert_eq!(r.code, 2);
    let r = run(&["--help"]);
    assert_eq!(r.code, 0);
    assert!(
        r.stdout.contains("Exit codes:") && r.stdout.contains("4  partial result"),
        "{}",
        r.stdout
    );
    // Only the magic: truncated, nothing to show, exit 4.
    let magic = write_file(dir.path(), "magic.mcap", &mcap::MAGIC[..5]);
    let r = run_p(&["info"], &[&magic]);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert!(r.stdout.contains("inside the start magic"), "{}", r.stdout);
}

/// A flipped bit in a chunk: the chunk is skipped with an error naming the
/// file, offset and CRCs; every other message still comes out; status 4.
#[test]
fn a_corrupt_chunk_is_skipped_and_counted() {
    let dir = tmp();
    let mut bytes = write_fixture(small_chunks().compression(None), &simple_plan(600), false);
    let recs = records(&bytes);
    let chunks: Vec<_> = recs.iter().filter(|r| r.1 == op::CHUNK).collect();
    let &&(off, _, len) = &chunks[2];
    let lost = chunk_messages(&bytes[off..off + len]);
    bytes[off + len - 10] ^= 0x40;
    let path = write_file(dir.path(), "flipped.mcap", &bytes);
    let (r, lines) = cat_lines(&[], &path);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert_eq!(lines.len(), 600 - lost);
    assert!(
        r.stderr.contains(&format!(
            "flipped.mcap: CRC mismatch in chunk at offset {off}: expected "
        )),
        "{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(&format!(
            "1 corrupt chunk(s) skipped, {lost} message(s) lost"
        )),
        "{}",
        r.stderr
    );
    // With a topic filter the loss is counted for that topic only.
    let log = Log::open(&path).unwrap();
    let mut m = log
        .messages(&MessageFilter::new().topic("/status"))
        .unwrap();
    let mut n = 0;
    while let Some(x) = m.next() {
        x.unwrap();
        n += 1;
    }
    let stats = m.stats();
    assert_eq!(stats.lost.chunks, 1);
    assert_eq!(n as u64 + stats.lost.messages, 200);
    // Cut off too, so it is scanned: info finds and counts the bad chunk.
    let cut = write_file(dir.path(), "flipped-cut.mcap", &bytes[..chunks[4].0 + 20]);
    let (code, v) = info_json(&cut);
    assert_eq!(code, 4);
    assert_eq!(v["lost"]["chunks"], 1);
    assert_eq!(v["lost"]["messages"], lost);
    assert!(v["issues"][0]
        .as_str()
        .unwrap()
        .contains("CRC mismatch in chunk at offset"));
    // zstd: a flipped byte breaks decompression or the CRC, never a panic.
    let mut z = write_fixture(small_chunks(), &simple_plan(600), false);
    let (zoff, _, zlen) = *records(&z).iter().find(|r| r.1 == op::CHUNK).unwrap();
    z[zoff + zlen / 2] ^= 0xff;
    let zpath = write_file(dir.path(), "z.mcap", &z);
    let (r, lines) = cat_lines(&[], &zpath);
    assert_eq!(r.code, 4, "{}", r.stderr);
    assert!(lines.len() < 600 && lines.len() > 400);
    assert!(
        r.stderr.contains(&format!("chunk at offset {zoff}")),
        "{}",
        r.stderr
    );
}

/// Strings in records that are not UTF-8 are shown with U+FFFD.
#[test]
fn non_utf8_topic_names_are_handled() {
    let dir = tmp();
    let opts = small_chunks()
        .compression(None)
        .calculate_chunk_crcs(false)
        .calculate_summary_section_crc(false);
    let mut bytes = write_fixture(opts, &simple_plan(30), false);
    let needle = b"/counter";
    let mut patched = 0;
    let mut i = 0;
    while i + needle.len() <= bytes.len() {
        if &bytes[i..i + needle.len()] == needle {
            bytes[i + 1] = 0xff;
            patched += 1;
        }
        i += 1;
    }
    assert!(patched >= 2);
    let path = write_file(dir.path(), "utf8.mcap", &bytes);
    let (code, v) = info_json(&path);
    assert_eq!(code, 0, "{v}");
    assert!(
        v["topics"]
            .as_array()
            .unwrap()
            .iter()
            .any(|t| t["topic"] == "/\u{fffd}ounter"),
        "{v}"
    );
    let (r, lines) = cat_lines(&["--topic", "/\u{fffd}ounter"], &path);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_eq!(lines.len(), 10);
}

/// Random damage (truncation, flipped bytes, garbage lengths) never panics
/// or hangs: every read ends with an error or a partial result.
#[test]
fn damaged_files_never_panic() {
    let dir = tmp();
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rand = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let bases = [
        write_fixture(small_chunks(), &simple_plan(120), true),
        write_fixture(
            small_chunks().compression(Some(Compression::Lz4)),
            &simple_plan(120),
            true,
        ),
        write_fixture(
            WriteOptions::new().use_chunks(false),
            &simple_plan(60),
            true,
        ),
    ];
    let path = dir.path().join("fuzz.mcap");
    let out = dir.path().join("fuzz-out.mcap");
    for round in 0..300 {
        let base = &bases[round % bases.len()];
        let mut b = base.clone();
        match rand() % 4 {
            0 => b.truncate((rand() as usize) % b.len()),
            1 => {
                for _ in 0..1 + rand() % 8 {
                    let i = (rand() as usize) % b.len();
                    b[i] = rand() as u8;
                }
            }
            2 => {
                // A huge length in a record header.
                let recs = records(&b);
                let r = recs[(rand() as usize) % recs.len()];
                b[r.0 + 1..r.0 + 9].copy_from_slice(&(rand() | 1 << 40).to_le_bytes());
            }
            _ => {
                let i = (rand() as usize) % b.len();
                let j = (i + (rand() as usize) % 64).min(b.len());
                b[i..j].fill(0xff);
            }
        }
        std::fs::write(&path, &b).unwrap();
        let opts = ReadOptions::new().max_record_bytes(1 << 24);
        if let Ok(log) = Log::open_with(&path, &opts) {
            let _ = puma_analyze::commands::info::report(&log);
            let mut m = log.messages(&MessageFilter::new()).unwrap();
            let mut n = 0;
            while let Some(x) = m.next() {
                if x.is_err() {
                    break;
                }
                n += 1;
                assert!(n <= 1000, "more messages than written");
            }
        }
        let _ = puma_analyze::ingest::recover(&path, &out, &RecoverOptions::new().force(true));
    }
}

// ---------------------------------------------------------------------------
// Throughput (informal):
//   cargo test --release -p puma-analyze --test ingest -- --ignored --nocapture
// Writes an hour at 1 kHz (3.6 M messages of 119 B, zstd, 1 MiB chunks, half
// the bytes random so that zstd has work to do), then times `Log::open`
// (the summary) and a raw read of every message, and reports the peak
// resident memory of the read (VmHWM, reset before it).

fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

#[test]
#[ignore]
fn bench_raw_read_throughput() {
    let dir = tmp();
    let path = dir.path().join("bench.mcap");
    let n = 3_600_000u64;
    let t = std::time::Instant::now();
    let mut w = Writer::with_options(
        std::io::BufWriter::new(std::fs::File::create(&path).unwrap()),
        WriteOptions::new()
            .compression_threads(0)
            .chunk_size(Some(1 << 20)),
    )
    .unwrap();
    let s = w
        .add_schema("test_msgs/msg/Counter", "ros2msg", COUNTER_MSG.as_bytes())
        .unwrap();
    let ids: Vec<u16> = (0..4)
        .map(|i| {
            w.add_channel(s, &format!("/topic{i}"), "cdr", &BTreeMap::new())
                .unwrap()
        })
        .collect();
    let mut data = vec![0u8; 119];
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for i in 0..n {
        for k in 0..7 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            data[8 * k..8 * k + 8].copy_from_slice(&x.to_le_bytes());
        }
        data[60..68].copy_from_slice(&i.to_le_bytes());
        let h = MessageHeader {
            channel_id: ids[(i % 4) as usize],
            sequence: i as u32,
            log_time: T0 + i * 1_000_000,
            publish_time: T0 + i * 1_000_000,
        };
        w.write_to_known_channel(&h, &data).unwrap();
    }
    w.finish().unwrap();
    drop(w);
    let size = std::fs::metadata(&path).unwrap().len();
    println!(
        "wrote {n} messages, {:.1} MB, in {:.1} s",
        size as f64 / 1e6,
        t.elapsed().as_secs_f64()
    );
    for round in 0..3 {
        reset_peak_rss();
        let t = std::time::Instant::now();
        let log = Log::open(&path).unwrap();
        let t_open = t.elapsed();
        assert_eq!(log.message_count(), n);
        let t = std::time::Instant::now();
        let mut m = log.messages(&MessageFilter::new()).unwrap();
        let mut count = 0u64;
        let mut bytes = 0usize;
        while let Some(x) = m.next() {
            let x = x.unwrap();
            count += 1;
            bytes += x.data.len();
        }
        let dt = t.elapsed().as_secs_f64();
        assert_eq!(count, n);
        println!(
            "round {round}: open (summary) {:.1} ms; read {count} messages ({bytes} B) in {dt:.3} s: {:.2} M msg/s; peak RSS {} KiB",
            t_open.as_secs_f64() * 1e3,
            count as f64 / dt / 1e6,
            peak_rss_kib().unwrap_or(0)
        );
        let t = std::time::Instant::now();
        let mut m = log
            .messages(&MessageFilter::new().topic("/topic1"))
            .unwrap();
        let mut c = 0;
        while let Some(x) = m.next() {
            x.unwrap();
            c += 1;
        }
        println!(
            "  one topic of four: {c} in {:.3} s",
            t.elapsed().as_secs_f64()
        );
    }
    let t = std::time::Instant::now();
    let r = run_p(&["info", "--json"], &[&path]);
    assert_eq!(r.code, 0);
    println!(
        "info --json (process): {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
}
