//! `cargo bench -p puma-analyze --bench read [-- FILE]`: reading and
//! analyzing one log, every variant in the same run (interleaved, best of
//! `PUMALAB_BENCH_REPEAT`, default 3), with ratios against the mcap
//! crate's own single-thread `MessageStream` over the same bytes (the
//! reading floor). Without FILE, a 20-minute proj2_tuned recording
//! (8.6 M messages) is recorded once into `target/bench/`.
//!
//! Prints a Markdown table for BENCHMARKS.md, with the load average.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use puma_analyze::ingest::{Log, MessageFilter, ReadOptions};
use puma_analyze::runlog::{analyze_log, AnalyzeOptions};

fn default_file() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/bench");
    let path = dir.join("p2_20min.mcap");
    if !path.exists() {
        std::fs::create_dir_all(&dir).expect("target/bench");
        let sc = pumalab::scenario::Scenario::load("proj2_tuned", &["duration=1200".into()])
            .expect("scenario");
        eprintln!("recording {} ...", path.display());
        pumalab::record::record_to_path(
            &sc,
            &path,
            pumalab::record::RecordOptions::default(),
            false,
            &AtomicBool::new(false),
            &mut |_, _| {},
        )
        .expect("record");
    }
    path
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn main() {
    let file = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map(PathBuf::from)
        .unwrap_or_else(default_file);
    let repeat: usize = std::env::var("PUMALAB_BENCH_REPEAT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let bytes = std::fs::read(&file).expect("read the file");
    let load_before = loadavg();

    type Case<'a> = (&'a str, Box<dyn Fn() -> u64 + 'a>);
    let stream_floor = || {
        let mut n = 0u64;
        for m in mcap::MessageStream::new(&bytes).expect("mcap") {
            m.expect("message");
            n += 1;
        }
        n
    };
    let log_messages = |depth: usize| {
        let file = &file;
        move || {
            let log = Log::open_with(file, &ReadOptions::new().read_ahead(depth)).expect("open");
            let mut m = log.messages(&MessageFilter::new()).expect("stream");
            let mut n = 0u64;
            while let Some(x) = m.next() {
                x.expect("message");
                n += 1;
            }
            n
        }
    };
    let analyze = |depth: usize, decode_thread: bool| {
        let file = &file;
        move || {
            let log = Log::open_with(file, &ReadOptions::new().read_ahead(depth)).expect("open");
            let opts = AnalyzeOptions {
                decode_thread: Some(decode_thread),
                ..Default::default()
            };
            let (r, _) = analyze_log(&log, &opts).expect("analyze");
            std::hint::black_box(&r);
            log.message_count()
        }
    };
    let cases: Vec<Case> = vec![
        (
            "mcap `MessageStream` over the bytes in memory (floor)",
            Box::new(stream_floor),
        ),
        (
            "`Log::messages`, every message, no read-ahead",
            Box::new(log_messages(0)),
        ),
        (
            "`Log::messages`, every message, read-ahead 2",
            Box::new(log_messages(2)),
        ),
        (
            "`analyze_log`, no read-ahead, no decode thread (one core)",
            Box::new(analyze(0, false)),
        ),
        (
            "`analyze_log`, read-ahead 2, no decode thread",
            Box::new(analyze(2, false)),
        ),
        (
            "`analyze_log`, no read-ahead, decode thread",
            Box::new(analyze(0, true)),
        ),
        (
            "`analyze_log`, read-ahead 2, decode thread (the default)",
            Box::new(analyze(2, true)),
        ),
    ];
    let mut best = vec![f64::INFINITY; cases.len()];
    let mut counts = vec![0u64; cases.len()];
    for _ in 0..repeat {
        for (i, (_, f)) in cases.iter().enumerate() {
            let t = Instant::now();
            counts[i] = f();
            best[i] = best[i].min(t.elapsed().as_secs_f64());
        }
    }
    println!(
        "file: {} ({} bytes, {} messages); best of {repeat}; load average {load_before} before, {} after\n",
        file.display(),
        bytes.len(),
        counts[0],
        loadavg()
    );
    println!("| variant | wall s | M msg/s (file) | floor / variant |");
    println!("|---|---|---|---|");
    for (i, (name, _)) in cases.iter().enumerate() {
        println!(
            "| {name} | {:.3} | {:.2} | {:.2} |",
            best[i],
            counts[0] as f64 / best[i] / 1e6,
            best[0] / best[i]
        );
    }
}
