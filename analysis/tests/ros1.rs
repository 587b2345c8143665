//! Tests of the ROS 1 bag reader (`puma_analyze::ingest`, format 2.0)
//! against Python rosbags, the independent implementation: bags written by
//! rosbags' Writer (tests/py/ros1_fixtures.py: none, bz2 and lz4 chunks,
//! four connections with two on one topic, many small chunks that overlap
//! in time, an unindexed bag) and read back by its Reader
//! (tests/py/ros1_check.py) must give the same messages, in log-time
//! order, with topic and time filters, and `info --json` the same topics,
//! types, counts and duration.
//!
//! Then broken input, made by patching those bags: cut at every byte,
//! corrupt bz2 and lz4 chunks, a header length of 0xFFFFFFF0, damaged
//! connection records. Nothing may panic; what can be read is, the rest is
//! reported with the file and offset and makes the result partial (exit 4).
//! A counting allocator checks that no length field sizes an allocation.
//!
//! Without rosbags the tests follow the one policy of
//! `tests/support/python.rs` (skipped with a line, required under CI).

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

use puma_analyze::ingest::{Cut, IngestError, Log, MessageFilter, StreamStats, SummarySource};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

// ---------------------------------------------------------------------------
// The largest single allocation of the test binary.

struct Counting;
static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LARGEST.fetch_max(new, Ordering::Relaxed);
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// No allocation of the binary so far exceeded this (the fixtures are
/// under 100 KiB; a length field believed would ask for 4 GiB).
const ALLOC_CAP: usize = 64 << 20;

// ---------------------------------------------------------------------------
// Harness.

/// The fixtures, written once per test binary; `None` without rosbags.
fn fixtures() -> Option<&'static (PathBuf, Value)> {
    static F: OnceLock<(tempfile::TempDir, PathBuf, Value)> = OnceLock::new();
    if !python::ready(&["rosbags", "numpy"]) {
        return None;
    }
    let f = F.get_or_init(|| {
        let dir = tempfile::Builder::new()
            .prefix("ros1-test-")
            .tempdir()
            .expect("tmp");
        let out = python::command()
            .arg(py("ros1_fixtures.py"))
            .arg(dir.path())
            .output()
            .expect("run ros1_fixtures.py");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let manifest = serde_json::from_slice(&out.stdout).expect("manifest");
        let path = dir.path().to_owned();
        (dir, path, manifest)
    });
    // The static keeps the dir alive; hand out the path and manifest.
    static OUT: OnceLock<(PathBuf, Value)> = OnceLock::new();
    Some(OUT.get_or_init(|| (f.1.clone(), f.2.clone())))
}

fn py(script: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/py")
        .join(script)
}

/// rosbags' view of `bag` (see ros1_check.py).
fn reference(bag: &Path, args: &[&str]) -> Value {
    let out = python::command()
        .arg(py("ros1_check.py"))
        .arg(bag)
        .args(args)
        .output()
        .expect("run ros1_check.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("reference json")
}

type Msg = (String, u64, String);

fn ref_messages(v: &Value) -> Vec<Msg> {
    v["messages"]
        .as_array()
        .expect("messages")
        .iter()
        .map(|m| {
            (
                m[0].as_str().expect("topic").to_owned(),
                m[1].as_u64().expect("time"),
                m[2].as_str().expect("hex").to_owned(),
            )
        })
        .collect()
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// Every message `filter` selects, the stream's counts and its issues.
fn read_all(log: &Log, filter: &MessageFilter) -> (Vec<Msg>, StreamStats, Vec<IngestError>) {
    let mut out = Vec::new();
    let mut issues = Vec::new();
    let mut m = log.messages(filter).expect("stream");
    while let Some(msg) = m.next() {
        let msg = msg.expect("message");
        out.push((msg.channel.topic.clone(), msg.log_time_ns, hex(msg.data)));
        issues.extend(m.take_issues());
    }
    issues.extend(m.take_issues());
    (out, m.stats(), issues)
}

fn run(args: &[&str], path: &Path) -> (i32, String, String) {
    let out = Command::new(BIN)
        .args(args)
        .arg(path)
        .output()
        .expect("run puma-analyze");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn sorted_by_time(m: &[Msg]) -> bool {
    m.windows(2).all(|w| w[0].1 <= w[1].1)
}

/// A copy of fixture `name` with `patch` applied, in a fresh temp dir.
fn patched(dir: &Path, name: &str, out: &Path, patch: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut b = std::fs::read(dir.join(name)).expect("read fixture");
    patch(&mut b);
    std::fs::write(out, &b).expect("write patched");
    out.to_owned()
}

fn u32_at(b: &[u8], at: usize) -> usize {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes")) as usize
}

/// Where the data of the record at `at` starts.
fn data_start(b: &[u8], at: usize) -> usize {
    at + 8 + u32_at(b, at)
}

fn chunks(manifest: &Value, bag: &str) -> Vec<u64> {
    manifest[bag]["chunks"]
        .as_array()
        .expect("chunks")
        .iter()
        .map(|v| v.as_u64().expect("offset"))
        .collect()
}

// ---------------------------------------------------------------------------
// Against rosbags.

#[test]
fn every_compression_reads_as_rosbags_does() {
    let Some((dir, manifest)) = fixtures() else {
        return;
    };
    let want = ref_messages(&reference(&dir.join("none.bag"), &[]));
    assert_eq!(want.len(), 400);
    for (bag, name) in [("none.bag", ""), ("bz2.bag", "bz2"), ("lz4.bag", "lz4")] {
        let path = dir.join(bag);
        let log = Log::open(&path).expect("open");
        let f = &log.files[0];
        assert_eq!(f.source, SummarySource::Index, "{bag}");
        assert!(!log.is_partial(), "{bag}: {:?}", log.warnings());
        assert_eq!(f.chunks.len(), chunks(manifest, bag).len(), "{bag}");
        assert!(f.chunks.iter().all(|c| c.compression == name), "{bag}");
        assert!(f.chunks.iter().all(|c| !c.message_index_offsets.is_empty()));
        // Four connections: four channels, two of them on /status.
        assert_eq!(log.channels.len(), 4);
        let status: Vec<_> = log
            .channels
            .iter()
            .filter(|c| c.topic == "/status")
            .collect();
        assert_eq!(status.len(), 2);
        let callers: BTreeSet<_> = status
            .iter()
            .map(|c| c.metadata["callerid"].as_str())
            .collect();
        assert_eq!(callers, BTreeSet::from(["/alpha", "/beta"]));
        let js = log
            .channels
            .iter()
            .find(|c| c.topic == "/joint_states")
            .expect("js");
        assert_eq!(js.type_name(), Some("sensor_msgs/JointState"));
        assert_eq!(js.message_encoding, "ros1");
        let schema = js.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "ros1msg");
        assert!(String::from_utf8_lossy(&schema.data).contains("MSG: std_msgs/Header"));
        assert!(js.metadata["md5sum"].len() == 32);
        let cmd = log
            .channels
            .iter()
            .find(|c| c.topic == "/cmd_vel")
            .expect("cmd");
        assert_eq!(cmd.metadata.get("latching").map(String::as_str), Some("1"));
        // The chunks overlap in time: the stream merges them.
        let mut spans: Vec<_> = f
            .chunks
            .iter()
            .map(|c| (c.message_start_time, c.message_end_time))
            .collect();
        spans.sort();
        assert!(
            spans.windows(2).any(|w| w[1].0 <= w[0].1),
            "{bag}: no overlap"
        );
        let (got, stats, issues) = read_all(&log, &MessageFilter::new());
        assert!(issues.is_empty(), "{bag}: {issues:?}");
        assert_eq!(got, want, "{bag}");
        assert!(sorted_by_time(&got));
        assert_eq!(stats.chunks_read as usize, f.chunks.len());
        assert!(stats.lost.is_empty());
        assert_eq!(log.message_count(), 400);
    }
}

#[test]
fn topic_and_time_filters_match_rosbags() {
    let Some((dir, manifest)) = fixtures() else {
        return;
    };
    let path = dir.join("lz4.bag");
    let log = Log::open(&path).expect("open");
    let (t0, t1) = log.time_range_ns().expect("range");
    let (a, b) = (t0 + 100_000_000, t0 + 250_000_000);
    let cases: Vec<(Vec<&str>, Option<u64>, Option<u64>)> = vec![
        (vec!["/status"], None, None),
        (vec!["/joint_states", "/cmd_vel"], Some(a), None),
        (vec![], Some(a), Some(b)),
        (vec!["/status"], None, Some(b)),
        (vec![], Some(t1), None),
        (vec![], Some(t1 + 1), None),
    ];
    for (topics, start, stop) in cases {
        let mut args: Vec<String> = Vec::new();
        let mut filter = MessageFilter::new().topics(topics.iter().copied());
        for t in &topics {
            args.extend(["--topic".into(), t.to_string()]);
        }
        if let Some(s) = start {
            args.extend(["--start".into(), s.to_string()]);
            filter = filter.start_ns(s);
        }
        if let Some(e) = stop {
            args.extend(["--stop".into(), e.to_string()]);
            filter = filter.end_ns(e);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let want = ref_messages(&reference(&path, &args));
        let (got, stats, _) = read_all(&log, &filter);
        assert_eq!(got, want, "{args:?}");
        if stop == Some(b) && topics.is_empty() {
            assert!(stats.chunks_skipped > 0, "a time range skips chunks unread");
            assert!((stats.chunks_read as usize) < chunks(manifest, "lz4.bag").len());
        }
    }
}

#[test]
fn unindexed_bag_is_scanned_whole_and_partial() {
    let Some((dir, _)) = fixtures() else { return };
    let want = ref_messages(&reference(&dir.join("none.bag"), &[]));
    let path = dir.join("unindexed.bag");
    let log = Log::open(&path).expect("open");
    let f = &log.files[0];
    assert_eq!(f.source, SummarySource::Scan);
    assert!(
        matches!(f.truncation, Some(Cut::Ros1Index { .. })),
        "{:?}",
        f.truncation
    );
    assert!(log.is_partial());
    assert_eq!(log.message_count(), 400);
    assert_eq!(log.channels.len(), 4);
    let (got, _, issues) = read_all(&log, &MessageFilter::new());
    assert!(issues.is_empty(), "{issues:?}");
    assert_eq!(got, want);
    let (code, _, stderr) = run(&["info"], &path);
    assert_eq!(code, 4, "{stderr}");
    assert!(
        stderr.contains("index") && stderr.contains("unindexed.bag"),
        "{stderr}"
    );
}

#[test]
fn info_json_shows_what_rosbags_sees() {
    let Some((dir, _)) = fixtures() else { return };
    for bag in ["none.bag", "bz2.bag", "lz4.bag", "empty.bag"] {
        let path = dir.join(bag);
        let r = reference(&path, &[]);
        let (code, stdout, stderr) = run(&["info", "--json"], &path);
        assert_eq!(code, 0, "{bag}: {stderr}");
        let v: Value = serde_json::from_str(&stdout).expect("info json");
        assert_eq!(v["messages"], r["message_count"], "{bag}");
        for (topic, t) in r["topics"].as_object().expect("topics") {
            let rows: Vec<&Value> = v["topics"]
                .as_array()
                .expect("topics")
                .iter()
                .filter(|x| x["topic"] == *topic)
                .collect();
            assert!(!rows.is_empty(), "{bag}: {topic}");
            let count: u64 = rows
                .iter()
                .map(|x| x["count"].as_u64().expect("count"))
                .sum();
            assert_eq!(Some(count), t["count"].as_u64(), "{bag}: {topic}");
            for x in rows {
                assert_eq!(x["type"], t["types"][0], "{bag}: {topic}");
            }
        }
        if let (Some(s), Some(e)) = (r["start_ns"].as_u64(), r["end_ns"].as_u64()) {
            assert_eq!(v["duration_ns"].as_u64(), Some(e - s), "{bag}");
            assert_eq!(v["start"]["ns"].as_u64(), Some(s));
        }
    }
}

// ---------------------------------------------------------------------------
// Broken input.

#[test]
fn cut_at_every_byte_reads_what_is_there() {
    let Some((dir, manifest)) = fixtures() else {
        return;
    };
    let full = std::fs::read(dir.join("small.bag")).expect("small");
    let all: BTreeSet<Msg> = ref_messages(&reference(&dir.join("small.bag"), &[]))
        .into_iter()
        .collect();
    let tmp = tempfile::tempdir().expect("tmp");
    let path = tmp.path().join("cut.bag");
    let index_pos = manifest["small.bag"]["index_pos"]
        .as_u64()
        .expect("index_pos") as usize;
    let first_chunk_end = chunks(manifest, "small.bag")[1] as usize;
    for cut in 13..full.len() {
        std::fs::write(&path, &full[..cut]).expect("write cut");
        let log = match Log::open(&path) {
            Ok(l) => l,
            Err(e) => panic!("cut at {cut}: {e}"),
        };
        assert!(log.is_partial(), "cut at {cut}: not partial");
        let (got, stats, _) = read_all(&log, &MessageFilter::new());
        assert!(sorted_by_time(&got), "cut at {cut}");
        assert!(
            got.iter().all(|m| all.contains(m)),
            "cut at {cut}: a message rosbags does not have"
        );
        assert_eq!(got.len() as u64, log.message_count(), "cut at {cut}");
        assert!(stats.lost.is_empty(), "cut at {cut}");
        if cut >= first_chunk_end {
            assert!(!got.is_empty(), "cut at {cut}: the first chunk is whole");
        }
        if cut >= index_pos {
            // Every chunk is whole; only the index is cut.
            assert_eq!(got.len(), all.len(), "cut at {cut}");
        }
        let w = log.warnings().join("\n");
        assert!(w.contains("cut.bag"), "cut at {cut}: {w}");
    }
    // The binary at the record boundaries and inside records.
    let mut points: Vec<usize> = vec![13, 17, 100, 4109, index_pos, index_pos + 9, full.len() - 1];
    for c in chunks(manifest, "small.bag") {
        points.extend([c as usize, c as usize + 1, c as usize + 60]);
    }
    for cut in points {
        std::fs::write(&path, &full[..cut]).expect("write cut");
        for cmd in [&["info"][..], &["info", "--json"], &["cat"]] {
            let (code, _, stderr) = run(cmd, &path);
            assert_eq!(code, 4, "{cmd:?} cut at {cut}: {stderr}");
            assert!(stderr.contains("cut.bag"), "{cmd:?} cut at {cut}: {stderr}");
        }
    }
    // Shorter than the magic: not a bag.
    std::fs::write(&path, &full[..12]).expect("write");
    assert!(Log::open(&path).is_err());
    assert!(LARGEST.load(Ordering::Relaxed) < ALLOC_CAP);
}

/// The corrupt chunk is the second; its messages are counted as lost.
fn check_corrupt_chunk(
    dir: &Path,
    manifest: &Value,
    bag: &str,
    flip: impl Fn(&mut Vec<u8>, usize),
) {
    let tmp = tempfile::tempdir().expect("tmp");
    let at = chunks(manifest, bag)[1];
    let lost = manifest[bag]["chunk_messages"][at.to_string()]
        .as_u64()
        .expect("count");
    let path = patched(dir, bag, &tmp.path().join(bag), |b| flip(b, at as usize));
    let want = ref_messages(&reference(&dir.join(bag), &[]));
    let log = Log::open(&path).expect("open");
    let (got, stats, issues) = read_all(&log, &MessageFilter::new());
    assert_eq!(stats.lost.chunks, 1, "{bag}");
    assert_eq!(stats.lost.messages, lost, "{bag}");
    assert_eq!(got.len() as u64, want.len() as u64 - lost, "{bag}");
    assert!(got.iter().all(|m| want.contains(m)), "{bag}");
    assert!(
        issues
            .iter()
            .any(|e| matches!(e, IngestError::BadChunk { offset, .. } if *offset == at)),
        "{bag}: {issues:?}"
    );
    let (code, _, stderr) = run(&["cat"], &path);
    assert_eq!(code, 4, "{bag}: {stderr}");
    assert!(stderr.contains(&format!("offset {at}")), "{bag}: {stderr}");
}

#[test]
fn corrupt_bz2_and_lz4_chunks_cost_only_their_messages() {
    let Some((dir, manifest)) = fixtures() else {
        return;
    };
    // bz2: bytes flipped mid-stream (its block CRC fails).
    check_corrupt_chunk(dir, manifest, "bz2.bag", |b, at| {
        let d = data_start(b, at);
        for x in &mut b[d + 300..d + 316] {
            *x ^= 0x5A;
        }
    });
    // lz4: the frame descriptor flipped (its header checksum fails).
    check_corrupt_chunk(dir, manifest, "lz4.bag", |b, at| {
        let d = data_start(b, at);
        b[d + 5] ^= 0x30;
    });
    // none: the size in the chunk header disagrees with its data.
    check_corrupt_chunk(dir, manifest, "none.bag", |b, at| {
        let d = data_start(b, at);
        let len = u32_at(b, d - 4) as u32 + 1;
        let h = &mut b[at + 4..d - 4];
        let k = h
            .windows(5)
            .position(|w| w == b"size=")
            .expect("size field")
            + 5;
        h[k..k + 4].copy_from_slice(&len.to_le_bytes());
    });
    assert!(LARGEST.load(Ordering::Relaxed) < ALLOC_CAP);
}

#[test]
fn huge_header_length_costs_one_chunk() {
    let Some((dir, manifest)) = fixtures() else {
        return;
    };
    let want = ref_messages(&reference(&dir.join("none.bag"), &[]));
    let at = chunks(manifest, "none.bag")[2] as usize;
    let lost = manifest["none.bag"]["chunk_messages"][at.to_string()]
        .as_u64()
        .expect("n");
    let tmp = tempfile::tempdir().expect("tmp");
    for bag in ["none.bag", "unindexed.bag"] {
        let path = patched(dir, bag, &tmp.path().join(bag), |b| {
            b[at..at + 4].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes())
        });
        let log = Log::open(&path).expect("open");
        let f = &log.files[0];
        assert_eq!(f.source, SummarySource::Scan, "{bag}");
        assert!(log.is_partial());
        assert_eq!(
            f.lost.messages, lost,
            "{bag}: counted from its index data records"
        );
        let w = log.warnings().join("\n");
        assert!(w.contains(&format!("offset {at}")), "{bag}: {w}");
        let (got, _, _) = read_all(&log, &MessageFilter::new());
        assert_eq!(got.len() as u64, 400 - lost, "{bag}");
        assert!(got.iter().all(|m| want.contains(m)));
        let (code, _, stderr) = run(&["info"], &path);
        assert_eq!(code, 4, "{stderr}");
    }
    // The bag header's length: the records after it are still found.
    let path = patched(dir, "none.bag", &tmp.path().join("head.bag"), |b| {
        b[13..17].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes())
    });
    let log = Log::open(&path).expect("open");
    assert!(log.is_partial());
    assert_eq!(log.message_count(), 400);
    assert!(
        log.files[0].truncation.is_none(),
        "the index records are there"
    );
    assert!(LARGEST.load(Ordering::Relaxed) < ALLOC_CAP);
}

/// Replace the `nth` (from the end when negative) `type=` of a connection
/// of `ty` with an unknown field name.
fn damage_connection(b: &mut [u8], ty: &str, from_end: bool) {
    let pat = format!("type={ty}");
    let hits: Vec<usize> = b
        .windows(pat.len())
        .enumerate()
        .filter(|(_, w)| *w == pat.as_bytes())
        .map(|(i, _)| i)
        .collect();
    let i = if from_end {
        *hits.last().expect("hit")
    } else {
        hits[0]
    };
    b[i + 1] = b'z';
}

#[test]
fn damaged_connection_records() {
    let Some((dir, _)) = fixtures() else { return };
    let want = ref_messages(&reference(&dir.join("none.bag"), &[]));
    let tmp = tempfile::tempdir().expect("tmp");
    // In the index: scanned instead; the chunks define every connection.
    let path = patched(dir, "none.bag", &tmp.path().join("index.bag"), |b| {
        damage_connection(b, "geometry_msgs/Twist", true)
    });
    let log = Log::open(&path).expect("open");
    assert_eq!(log.files[0].source, SummarySource::Scan);
    assert!(log.is_partial());
    let (got, _, _) = read_all(&log, &MessageFilter::new());
    assert_eq!(got, want);
    let w = log.warnings().join("\n");
    assert!(w.contains("connection record at offset"), "{w}");
    // In the chunk of an unindexed bag: that connection's messages only.
    let path = patched(dir, "unindexed.bag", &tmp.path().join("chunk.bag"), |b| {
        damage_connection(b, "geometry_msgs/Twist", false)
    });
    let log = Log::open(&path).expect("open");
    let f = &log.files[0];
    assert_eq!(log.channels.len(), 3);
    assert_eq!(f.lost.messages, 80);
    assert!(f
        .issues
        .iter()
        .any(|e| matches!(e, IngestError::UnknownChannel { count: 80, .. })));
    let (got, stats, _) = read_all(&log, &MessageFilter::new());
    let rest: Vec<Msg> = want.iter().filter(|m| m.0 != "/cmd_vel").cloned().collect();
    assert_eq!(got, rest);
    assert_eq!(stats.lost.messages, 80);
    let (code, _, stderr) = run(&["info"], &path);
    assert_eq!(code, 4, "{stderr}");
}

// ---------------------------------------------------------------------------
// Speed (run by hand: see the report in BENCHMARKS.md).

/// `ROS1_BENCH_BAG=path cargo test --release -p puma-analyze --test ros1 --
/// --ignored --nocapture raw_read_speed`: every message of the bag, raw.
#[test]
#[ignore]
fn raw_read_speed() {
    let Some(path) = std::env::var_os("ROS1_BENCH_BAG") else {
        eprintln!("set ROS1_BENCH_BAG");
        return;
    };
    let t = std::time::Instant::now();
    let log = Log::open(&path).expect("open");
    let opened = t.elapsed();
    let mut m = log.messages(&MessageFilter::new()).expect("stream");
    let (mut n, mut bytes) = (0u64, 0u64);
    while let Some(msg) = m.next() {
        let msg = msg.expect("message");
        n += 1;
        bytes += msg.data.len() as u64;
    }
    let s = t.elapsed().as_secs_f64();
    eprintln!(
        "{n} messages ({bytes} bytes) in {s:.3} s (open {:.3} s): {:.2} M msg/s",
        opened.as_secs_f64(),
        n as f64 / s / 1e6
    );
    assert_eq!(n, log.message_count());
}
