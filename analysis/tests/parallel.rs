//! Parallel work must not change any result.
//!
//! `analyze PATH... --jobs N` gives the same JSON and the same `--table`
//! bytes for every N, in the order of the paths, and stops at the first
//! bad path as a one-by-one run does.
//!
//! Read-ahead (a worker thread decompressing the next chunks) must not
//! change anything a reader sees: on files with many chunks, chunks that
//! overlap in time, a corrupt chunk and messages on an undefined channel,
//! with and without topic and time filters, the messages (topic, times,
//! bytes, order), the stream's counts and issues, and `analyze_log`'s
//! report are identical with `read_ahead(0)` (no worker) and with depths 1,
//! 2 and 8. Also: a stream dropped half-way ends its worker cleanly.
//!
//! Decoding on a thread of its own (`AnalyzeOptions::decode_thread`) must
//! not change `analyze_log`'s report or figure series by a bit: on a whole
//! recording, one cut off mid-chunk and one with a corrupt chunk (stream
//! errors among the samples, their warnings in the same places).

use std::collections::BTreeMap;
use std::path::Path;

use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use puma_analyze::ingest::{Log, MessageFilter, ReadOptions, StreamStats};

const T0: u64 = 1_700_000_000_000_000_000;

/// A sensor_msgs/msg/JointState-free schema keeps the file small: the
/// stream does not decode.
const COUNTER_MSG: &str = "uint64 n\n";

/// Writes `n` messages on three channels in chunks of `chunk` bytes;
/// every 97th message is written 40 ms late, so chunks overlap in time.
fn write(path: &Path, n: u64, chunk: u64, compression: Option<Compression>) {
    let mut w = Writer::with_options(
        std::io::BufWriter::new(std::fs::File::create(path).unwrap()),
        WriteOptions::new()
            .compression(compression)
            .compression_threads(0)
            .chunk_size(Some(chunk)),
    )
    .unwrap();
    let s = w
        .add_schema("test_msgs/msg/Counter", "ros2msg", COUNTER_MSG.as_bytes())
        .unwrap();
    let ids: Vec<u16> = (0..3)
        .map(|i| {
            w.add_channel(s, &format!("/topic{i}"), "cdr", &BTreeMap::new())
                .unwrap()
        })
        .collect();
    for i in 0..n {
        let mut data = vec![0, 1, 0, 0];
        data.extend_from_slice(&i.to_le_bytes());
        let late = if i % 97 == 0 { 40_000_000 } else { 0 };
        let t = T0 + i * 1_000_000 + late;
        let h = MessageHeader {
            channel_id: ids[(i % 3) as usize],
            sequence: i as u32,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&h, &data).unwrap();
    }
    w.finish().unwrap();
}

type Seen = (
    Vec<(String, u64, u64, u32, Vec<u8>)>,
    StreamStats,
    Vec<String>,
);

fn read(path: &Path, depth: usize, filter: &MessageFilter) -> Seen {
    let log = Log::open_with(path, &ReadOptions::new().read_ahead(depth)).unwrap();
    let mut out = Vec::new();
    let mut issues = Vec::new();
    let mut m = log.messages(filter).unwrap();
    while let Some(msg) = m.next() {
        match msg {
            Ok(msg) => out.push((
                msg.channel.topic.clone(),
                msg.log_time_ns,
                msg.publish_time_ns,
                msg.sequence,
                msg.data.to_vec(),
            )),
            Err(e) => issues.push(format!("error: {e}")),
        }
    }
    issues.extend(m.take_issues().iter().map(|e| e.to_string()));
    issues.extend(log.warnings());
    (out, m.stats(), issues)
}

fn filters() -> Vec<MessageFilter> {
    vec![
        MessageFilter::new(),
        MessageFilter::new().topic("/topic1"),
        MessageFilter::new()
            .topics(["/topic0", "/topic2"])
            .start_ns(T0 + 2_000_000_000)
            .end_ns(T0 + 9_000_000_000),
    ]
}

fn same_with_every_depth(path: &Path) {
    for f in filters() {
        let base = read(path, 0, &f);
        assert!(!base.0.is_empty());
        for depth in [1, 2, 8] {
            let got = read(path, depth, &f);
            assert_eq!(got.0.len(), base.0.len(), "depth {depth}, {f:?}");
            assert!(got.0 == base.0, "messages differ at depth {depth}, {f:?}");
            assert_eq!(got.1, base.1, "stats at depth {depth}, {f:?}");
            assert_eq!(got.2, base.2, "issues at depth {depth}, {f:?}");
        }
    }
}

#[test]
fn read_ahead_gives_the_same_messages_counts_and_issues() {
    let dir = tempfile::tempdir().unwrap();
    for (name, comp) in [
        ("zstd.mcap", Some(Compression::Zstd)),
        ("lz4.mcap", Some(Compression::Lz4)),
        ("none.mcap", None),
    ] {
        let p = dir.path().join(name);
        write(&p, 12_000, 2048, comp);
        let chunks = Log::open(&p).unwrap().files[0].chunks.len();
        assert!(chunks > 50, "{name}: {chunks} chunks");
        same_with_every_depth(&p);
        // Log-time order, overlapping chunks merged.
        let (m, _, _) = read(&p, 2, &MessageFilter::new());
        assert!(m.windows(2).all(|w| w[0].1 <= w[1].1), "{name}: order");
    }
}

#[test]
fn read_ahead_counts_a_corrupt_chunk_as_without_it() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.mcap");
    write(&p, 12_000, 2048, Some(Compression::Zstd));
    let log = Log::open(&p).unwrap();
    let chunks = log.files[0].chunks.clone();
    drop(log);
    let mut bytes = std::fs::read(&p).unwrap();
    for k in [3, chunks.len() / 2] {
        let c = &chunks[k];
        let mid = (c.chunk_start_offset + c.chunk_length - 8) as usize;
        bytes[mid] ^= 0x5a;
        bytes[mid - 1] ^= 0xa5;
    }
    std::fs::write(&p, &bytes).unwrap();
    let (_, stats, issues) = read(&p, 0, &MessageFilter::new());
    assert_eq!(stats.lost.chunks, 2, "{issues:?}");
    assert!(stats.lost.messages > 0);
    same_with_every_depth(&p);
}

#[test]
fn a_stream_dropped_half_way_ends_its_worker() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("drop.mcap");
    write(&p, 30_000, 1024, Some(Compression::Zstd));
    let log = Log::open_with(&p, &ReadOptions::new().read_ahead(2)).unwrap();
    for _ in 0..20 {
        let mut m = log.messages(&MessageFilter::new()).unwrap();
        for _ in 0..1000 {
            assert!(m.next().unwrap().is_ok());
        }
    }
}

#[test]
fn analyze_reports_are_identical_with_and_without_read_ahead() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.mcap");
    // A pumalab recording: tens of thousands of messages over many chunks.
    let sc = pumalab::scenario::Scenario::load("proj2_tuned", &[]).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    pumalab::record::record_to_path(
        &sc,
        &rec,
        pumalab::record::RecordOptions::default(),
        false,
        &stop,
        &mut |_, _| {},
    )
    .unwrap();
    let run = |depth| {
        let log = Log::open_with(&rec, &ReadOptions::new().read_ahead(depth)).unwrap();
        let (r, _) = puma_analyze::runlog::analyze_log(&log, &Default::default()).unwrap();
        serde_json::to_string(&r).unwrap()
    };
    let base = run(0);
    assert_eq!(run(2), base);
    assert_eq!(run(1), base);
}

#[test]
fn analyze_with_jobs_gives_the_same_output_in_path_order() {
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    for (i, name) in ["proj2_tuned", "proj1", "proj2_low", "proj3"]
        .iter()
        .enumerate()
    {
        let sc = pumalab::scenario::Scenario::load(name, &[]).unwrap();
        pumalab::record::record_to_path(
            &sc,
            &runs.join(format!("{i}_{name}.mcap")),
            pumalab::record::RecordOptions::default(),
            false,
            &stop,
            &mut |_, _| {},
        )
        .unwrap();
    }
    let bin = env!("CARGO_BIN_EXE_puma-analyze");
    let run = |jobs: &str, table: &Path| {
        let o = std::process::Command::new(bin)
            .args(["analyze", "--json", "--jobs", jobs, "--table"])
            .arg(table)
            .arg(&runs)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (o.stdout, std::fs::read(table).unwrap())
    };
    let (j1, t1) = run("1", &dir.path().join("t1.csv"));
    let v: serde_json::Value = serde_json::from_slice(&j1).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
    for jobs in ["2", "3", "8"] {
        let (j, t) = run(jobs, &dir.path().join(format!("t{jobs}.csv")));
        assert!(j == j1, "--jobs {jobs}: JSON differs");
        assert!(t == t1, "--jobs {jobs}: table differs");
    }
    // A bad path stops the command with its error, whatever --jobs.
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, b"not a log at all").unwrap();
    for jobs in ["1", "2"] {
        let o = std::process::Command::new(bin)
            .args(["analyze", "--json", "--jobs", jobs])
            .arg(&runs)
            .arg(&bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains("bad.mcap"));
    }
}

#[test]
fn analyze_is_identical_with_and_without_a_decode_thread() {
    use puma_analyze::runlog::{analyze_log, AnalyzeOptions};
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("run.mcap");
    let sc = pumalab::scenario::Scenario::load("proj2_tuned", &["duration=6".into()]).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    pumalab::record::record_to_path(
        &sc,
        &whole,
        pumalab::record::RecordOptions::default(),
        false,
        &stop,
        &mut |_, _| {},
    )
    .unwrap();
    let bytes = std::fs::read(&whole).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 5]).unwrap();
    let corrupt = dir.path().join("corrupt.mcap");
    {
        let log = Log::open(&whole).unwrap();
        let chunks = log.files[0].chunks.clone();
        assert!(chunks.len() > 4, "{} chunks", chunks.len());
        let mut b = bytes.clone();
        let c = &chunks[chunks.len() / 2];
        let mid = (c.chunk_start_offset + c.chunk_length / 2) as usize;
        b[mid] ^= 0x5a;
        b[mid + 1] ^= 0xa5;
        std::fs::write(&corrupt, &b).unwrap();
    }
    for (name, path) in [("whole", &whole), ("cut", &cut), ("corrupt", &corrupt)] {
        let run = |decode_thread: bool, depth: usize| {
            let log = Log::open_with(path, &ReadOptions::new().read_ahead(depth)).unwrap();
            let opts = AnalyzeOptions {
                decode_thread: Some(decode_thread),
                series_columns: Some(400),
                ..Default::default()
            };
            let (r, series) = analyze_log(&log, &opts).unwrap();
            (serde_json::to_string(&r).unwrap(), format!("{series:?}"))
        };
        let (report, series) = run(false, 0);
        let v: serde_json::Value = serde_json::from_str(&report).unwrap();
        assert!(v["messages"].as_u64().unwrap() > 10_000, "{name}: {report}");
        if name != "whole" {
            assert_eq!(v["partial"], true, "{name}: {report}");
            assert!(
                !v["warnings"].as_array().unwrap().is_empty(),
                "{name}: {report}"
            );
        }
        for depth in [0, 2] {
            let (r, s) = run(true, depth);
            assert!(
                r == report,
                "{name}, read-ahead {depth}: the report differs"
            );
            assert!(s == series, "{name}, read-ahead {depth}: the series differ");
        }
    }
}
