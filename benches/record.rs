//! Benchmark of recording (simulate + encode + write) a long proj2 run to
//! MCAP, against the bare simulation of the same run as the baseline
//! measured in the same process: `cargo bench --bench record`.
//! PUMALAB_BENCH_SECONDS sets the simulated duration (default 3600 s).
//! The recording is made three times, with the writer's zstd on 0 (in the
//! writing thread, the default), 1 and 2 worker threads (issue 13, goal 5).

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

fn main() {
    let secs: f64 = std::env::var("PUMALAB_BENCH_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3600.0);
    let s = match Scenario::load("proj2_tuned", &[format!("duration={secs}")]) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let t0 = Instant::now();
    let mut sim = s.simulator();
    let mut chk = 0.0;
    for _ in 0..s.ticks() {
        chk += sim.step().tau[0];
    }
    let sim_s = t0.elapsed().as_secs_f64();
    let dir = tempfile::tempdir().expect("temp dir");
    // The writer's zstd on 0 (in the writing thread), 1 and 2 worker
    // threads, one after the other in this run.
    let mut results = Vec::new();
    for threads in [0u32, 1, 2] {
        let path = dir.path().join(format!("bench{threads}.mcap"));
        let t1 = Instant::now();
        let summary = record_to_path(
            &s,
            &path,
            RecordOptions {
                compression_threads: threads,
                ..RecordOptions::default().start_time_ns(1_700_000_000_000_000_000)
            },
            false,
            &AtomicBool::new(false),
            &mut |_, _| {},
        );
        let rec_s = t1.elapsed().as_secs_f64();
        match summary {
            Ok(x) => results.push((threads, rec_s, x)),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        }
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "proj2_tuned, {secs} s simulated at 1 kHz (checksum {chk:.3}); load average {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "  simulate only:         {sim_s:8.2} s  ({:.0}x real time)",
        secs / sim_s
    );
    let base = results[0].1;
    for (threads, rec_s, summary) in &results {
        println!(
            "  simulate+encode+write, {threads} zstd worker(s): {rec_s:8.2} s  ({:.0}x real time), {:.2} M msg/s, {:.2}x the writing-thread zstd, recording / simulation {:.2}, file {:.1} MB",
            secs / rec_s,
            summary.messages as f64 / rec_s / 1e6,
            base / rec_s,
            rec_s / sim_s,
            summary.bytes as f64 / 1e6
        );
    }
    let summary = &results[0].2;
    println!(
        "  messages: {}, file: {:.1} MB ({:.1} MB per simulated hour)",
        summary.messages,
        summary.bytes as f64 / 1e6,
        summary.bytes as f64 / 1e6 * 3600.0 / secs
    );
}
