//! `cargo bench -p puma-analyze --bench singularity [-- FILE]`: what the
//! singular values of J on every sample cost against the whole `analyze`,
//! all in the same run (interleaved, best of `PUMALAB_BENCH_REPEAT`,
//! default 3). Without FILE, the read bench's 20-minute proj2_tuned
//! recording (`target/bench/p2_20min.mcap`, recorded once).
//!
//! Cases: `analyze_log` of the file (the default: read-ahead, decode
//! thread; it computes the SVD on every sample), and the singularity
//! tracker alone over as many samples as the file has actual joint states,
//! with the SVD on every sample and on every 10th (the old stride), for
//! pumalab's planar model (3 x 3) and a UR5e chain from its URDF (6 x 6).
//! Prints a Markdown table for BENCHMARKS.md: the added cost of every
//! sample over every 10th, as a share of the whole analyze time.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use puma_analyze::chain::{urdf, Chain};
use puma_analyze::ingest::{Log, ReadOptions};
use puma_analyze::metrics::{Kinematics, SingularityTracker};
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

const UR: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// The UR5e from its standard DH table as URDF: joint i's origin is row
/// i-1's Tz(d) Tx(a) Rx(alpha), tool0 row 6's.
fn ur5e() -> Chain {
    use std::f64::consts::FRAC_PI_2;
    let d = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
    let a = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];
    let alpha = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
    let origin = |i: usize| {
        format!(
            "<origin xyz=\"{} 0 {}\" rpy=\"{} 0 0\"/>",
            a[i], d[i], alpha[i]
        )
    };
    let mut s = String::from("<robot name=\"ur5e\"><link name=\"base_link\"/>");
    let mut parent = "base_link".to_string();
    for (i, name) in UR.iter().enumerate() {
        let o = if i == 0 {
            "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>".to_string()
        } else {
            origin(i - 1)
        };
        s += &format!("<link name=\"link{i}\"/><joint name=\"{name}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"link{i}\"/>{o}<axis xyz=\"0 0 1\"/></joint>");
        parent = format!("link{i}");
    }
    s += &format!("<link name=\"tool0\"/><joint name=\"tool0_joint\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tool0\"/>{}</joint></robot>", origin(5));
    let u = urdf::parse(&s).expect("URDF");
    let names: Vec<String> = UR.iter().map(|s| s.to_string()).collect();
    Chain::build(&u, &names, None).expect("chain").0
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
    let load_before = loadavg();
    let log = Log::open_with(&file, &ReadOptions::new()).expect("open");
    let (report, _) = analyze_log(&log, &AnalyzeOptions::default()).expect("analyze");
    let samples = report
        .topics
        .actual
        .as_ref()
        .and_then(|t| log.channels.iter().find(|c| &c.topic == t))
        .map_or(0, |c| c.message_count);
    let model = pumalab::model::Model::builtin("puma560_planar").expect("model");
    let chain = ur5e();
    let analyze = || {
        let log = Log::open_with(&file, &ReadOptions::new()).expect("open");
        let (r, _) = analyze_log(&log, &AnalyzeOptions::default()).expect("analyze");
        std::hint::black_box(&r);
    };
    // A smooth sweep through the workspace at 1 kHz, q of `n` joints.
    let track = |kin: &dyn Fn() -> Kinematics, n: usize, every: u64| {
        let mut tr = SingularityTracker::with_svd_every(kin(), 0.01, every);
        let mut q = vec![0.0; n];
        for k in 0..samples {
            let t = k as f64 * 1e-3;
            for (j, v) in q.iter_mut().enumerate() {
                *v = 0.3 + (0.1 * t * (j + 1) as f64).sin();
            }
            std::hint::black_box(tr.push(t, &q));
        }
        std::hint::black_box(tr.finish());
    };
    type Case<'a> = (&'a str, Box<dyn Fn() + 'a>);
    let m = || Kinematics::Model(Box::new(model.clone()));
    let c = || Kinematics::Chain(Box::new(chain.clone()));
    let cases: Vec<Case> = vec![
        (
            "`analyze_log` of the file (default options)",
            Box::new(analyze),
        ),
        (
            "tracker, planar model 3 x 3, SVD on every sample",
            Box::new(|| track(&m, 3, 1)),
        ),
        (
            "tracker, planar model 3 x 3, SVD on every 10th",
            Box::new(|| track(&m, 3, 10)),
        ),
        (
            "tracker, UR5e chain 6 x 6, SVD on every sample",
            Box::new(|| track(&c, 6, 1)),
        ),
        (
            "tracker, UR5e chain 6 x 6, SVD on every 10th",
            Box::new(|| track(&c, 6, 10)),
        ),
    ];
    let mut best = vec![f64::INFINITY; cases.len()];
    for _ in 0..repeat {
        for (i, (_, f)) in cases.iter().enumerate() {
            let t = Instant::now();
            f();
            best[i] = best[i].min(t.elapsed().as_secs_f64());
        }
    }
    println!(
        "file: {} ({} actual samples); best of {repeat}; load average {load_before} before, {} after\n",
        file.display(),
        samples,
        loadavg()
    );
    println!("| case | wall s | ns per sample |");
    println!("|---|---|---|");
    for (i, (name, _)) in cases.iter().enumerate() {
        println!(
            "| {name} | {:.3} | {:.0} |",
            best[i],
            best[i] / samples.max(1) as f64 * 1e9
        );
    }
    let whole = best[0];
    for (what, every, tenth) in [("planar model", 1, 2), ("UR5e chain", 3, 4)] {
        let added = best[every] - best[tenth];
        println!(
            "\n{what}: the SVD on every sample instead of every 10th adds {:.3} s = {:.1} % of the whole analyze time ({:.0} ns per sample, {:.2} % of real time at 1 kHz)",
            added,
            100.0 * added / whole,
            added / samples.max(1) as f64 * 1e9,
            100.0 * added / (samples.max(1) as f64 * 1e-3)
        );
    }
}
