//! Benchmark of the full servo loop (controller + saturation + RK4) for the
//! built-in scenarios; `cargo bench --bench sim`. Prints simulated time over
//! wall time (x real time) per scenario, best of several repetitions.

use std::time::Instant;

use pumalab::scenario::{Scenario, BUILTIN_SCENARIOS};

fn main() {
    let reps: usize = std::env::var("PUMALAB_BENCH_REPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    println!(
        "{:<16} {:>10} {:>12} {:>14} {:>12}",
        "scenario", "sim s", "best ms", "x real time", "ns / tick"
    );
    for (name, _) in BUILTIN_SCENARIOS {
        let s = match Scenario::load(name, &[]) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{name}: {e}");
                std::process::exit(1);
            }
        };
        let mut best = f64::INFINITY;
        let mut peak = [0.0f64; 3];
        for _ in 0..reps {
            let t0 = Instant::now();
            let mut sim = s.simulator();
            for _ in 0..s.ticks() {
                let smp = sim.step();
                for i in 0..3 {
                    peak[i] = peak[i].max(smp.tau_cmd[i].abs());
                }
            }
            best = best.min(t0.elapsed().as_secs_f64());
        }
        println!(
            "{:<16} {:>10.1} {:>12.3} {:>14.0} {:>12.0}   peak |tau_cmd| = {:.1}, {:.1}, {:.1} N m",
            name,
            s.duration_s,
            best * 1e3,
            s.duration_s / best,
            best * 1e9 / s.ticks() as f64,
            peak[0],
            peak[1],
            peak[2]
        );
    }
}
