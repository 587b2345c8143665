//! Benchmark of recording (simulate + encode + write) a long proj2 run to
//! MCAP, against the bare simulation of the same run as the baseline
//! measured in the same process: `cargo bench --bench record`.
//! PUMALAB_BENCH_SECONDS sets the simulated duration (default 3600 s).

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
    let path = dir.path().join("bench.mcap");
    let t1 = Instant::now();
    let summary = record_to_path(
        &s,
        &path,
        RecordOptions::default().start_time_ns(1_700_000_000_000_000_000),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    );
    let rec_s = t1.elapsed().as_secs_f64();
    let summary = match summary {
        Ok(x) => x,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    println!("proj2_tuned, {secs} s simulated at 1 kHz (checksum {chk:.3})");
    println!(
        "  simulate only:         {sim_s:8.2} s  ({:.0}x real time)",
        secs / sim_s
    );
    println!(
        "  simulate+encode+write: {rec_s:8.2} s  ({:.0}x real time), {:.2} M msg/s",
        secs / rec_s,
        summary.messages as f64 / rec_s / 1e6
    );
    println!(
        "  recording / simulation wall-time ratio: {:.2}",
        rec_s / sim_s
    );
    println!(
        "  messages: {}, file: {:.1} MB ({:.1} MB per simulated hour)",
        summary.messages,
        summary.bytes as f64 / 1e6,
        summary.bytes as f64 / 1e6 * 3600.0 / secs
    );
}
