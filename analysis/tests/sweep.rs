//! Tests of `puma-analyze sweep` and `compare`, through the built binary.
//!
//! One small sweep (2 kp x 2 kv on proj2_tuned, 1 s each) is recorded once
//! per test binary ([`fixture`]) and checked against a brute force that
//! records and analyzes each combination itself through the libraries;
//! `compare` is checked against `analyze --json` of the same files.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use polars::prelude::DataType;
use polars_io::prelude::ParquetReader;
use polars_io::SerReader;
use puma_analyze::ingest::Log;
use puma_analyze::metrics::limits::LimitKind;
use puma_analyze::runlog::{analyze_log, AnalyzeOptions};
use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
const KP: [&str; 2] = ["[26400,22400,1700]", "[99400,65400,33400]"];
const KV: [&str; 2] = ["[140,80,80]", "[1240,1240,140]"];
const START_S: f64 = 1_704_067_200.0;

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Out {
    let o = Command::new(BIN)
        .args(args)
        .output()
        .expect("run puma-analyze");
    Out {
        code: o.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

/// Equal up to serde_json's float parsing (not exact to the last bit
/// without its float_roundtrip feature).
fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= 1e-12 * x.abs().max(y.abs())
}

fn json_of(o: &Out) -> Value {
    assert_eq!(o.code, 0, "stderr: {}", o.stderr);
    serde_json::from_str(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", o.stdout))
}

/// A scratch directory under Cargo's target/tmp, removed when dropped.
fn scratch() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("sweep-test-")
        .tempdir_in(env!("CARGO_TARGET_TMPDIR"))
        .expect("scratch dir")
}

fn grid_args(dir: &Path, jobs: &str) -> Vec<String> {
    let mut a: Vec<String> = ["sweep", "proj2_tuned", "--set", "duration=1.0", "--grid"]
        .map(String::from)
        .to_vec();
    a.push(format!("kp={}", KP.join(";")));
    a.push("--grid".into());
    // The other separator, to cover both.
    a.push(format!("kv={}", KV.join(",")));
    a.extend([
        "--jobs".into(),
        jobs.into(),
        "--json".into(),
        "-o".into(),
        dir.display().to_string(),
    ]);
    a
}

struct Fixture {
    dir: PathBuf,
    json: Value,
}

/// The 2 x 2 sweep, recorded once per test process with 2 jobs, into
/// target/tmp/sweep-fixture-PID (a static is never dropped, so the
/// directories of processes that are gone are removed here instead).
fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
        for e in std::fs::read_dir(tmp).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if let Some(pid) = name.strip_prefix("sweep-fixture-") {
                if Path::new("/proc/self").exists() && !Path::new("/proc").join(pid).exists() {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let dir = tmp.join(format!("sweep-fixture-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let args = grid_args(&dir, "2");
        let json = json_of(&run(&args.iter().map(String::as_str).collect::<Vec<_>>()));
        Fixture { dir, json }
    })
}

#[test]
fn sweep_picks_the_same_best_gains_as_a_brute_force() {
    let f = fixture();
    let tmp = scratch();
    let dir = tmp.path();
    let mut best: Option<(f64, String, String)> = None;
    let mut rms_all = Vec::new();
    for kp in KP {
        for kv in KV {
            let overrides = vec![
                "duration=1.0".to_string(),
                format!("gains.kp={kp}"),
                format!("gains.kv={kv}"),
            ];
            let s = Scenario::load("proj2_tuned", &overrides).unwrap();
            let path = dir.join(format!("{}.mcap", rms_all.len()));
            let opts = RecordOptions::default().start_time_ns((START_S * 1e9) as u64);
            record_to_path(&s, &path, opts, false, &Default::default(), &mut |_, _| {}).unwrap();
            let (r, _) =
                analyze_log(&Log::open(&path).unwrap(), &AnalyzeOptions::default()).unwrap();
            let axis = |a: &str| {
                r.analysis
                    .tracking
                    .operational
                    .iter()
                    .find(|o| o.axis == a)
                    .unwrap()
                    .stats
                    .rms
            };
            let rms = (axis("x").powi(2) + axis("y").powi(2)).sqrt();
            rms_all.push(rms);
            let torque_ok = r
                .analysis
                .violations
                .iter()
                .all(|v| v.kind != LimitKind::Torque);
            if torque_ok && best.as_ref().is_none_or(|b| rms < b.0) {
                best = Some((
                    rms,
                    r.parameters["gains.kp"].clone(),
                    r.parameters["gains.kv"].clone(),
                ));
            }
        }
    }
    let (rms, kp, kv) = best.expect("a combination within the torque limits");
    let b = &f.json["best"];
    assert_eq!(
        b["gains_kp"],
        serde_json::from_str::<Value>(&kp).unwrap(),
        "{b}"
    );
    assert_eq!(
        b["gains_kv"],
        serde_json::from_str::<Value>(&kv).unwrap(),
        "{b}"
    );
    assert!(
        close(b["metrics"]["rms_error"].as_f64().unwrap(), rms),
        "{b}"
    );
    // Every run's error is the brute force's, in grid order (last axis fastest).
    let rows = f.json["rows"].as_array().unwrap();
    assert_eq!(rows.len(), rms_all.len());
    for (r, want) in rows.iter().zip(&rms_all) {
        assert!(
            close(r["metrics"]["rms_error"].as_f64().unwrap(), *want),
            "{r}"
        );
    }
    // The one named in SWEEP.md too.
    let md = std::fs::read_to_string(f.dir.join("SWEEP.md")).unwrap();
    assert!(
        md.contains(&format!("**Run {:03}**", b["run"].as_u64().unwrap())),
        "{md}"
    );
}

#[test]
fn sweep_table_has_one_row_per_combination() {
    let f = fixture();
    let file = std::fs::File::open(f.dir.join("sweep.parquet")).unwrap();
    let df = ParquetReader::new(file).finish().unwrap();
    assert_eq!(df.height(), KP.len() * KV.len());
    let names: Vec<String> = df
        .get_column_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let want = [
        "run",
        "file",
        "kp",
        "kv",
        "gains_kp",
        "gains_kv",
        "status",
        "within_limits",
        "pareto",
        "best",
        "rms_error",
        "max_abs_error",
        "rms_position",
        "max_abs_position",
        "rms_x",
        "max_abs_y",
        "rms_joint",
        "max_abs_joint",
    ];
    for c in want
        .iter()
        .map(|s| s.to_string())
        .chain((1..=3).flat_map(|k| {
            [
                format!("rms_q{k}"),
                format!("max_abs_q{k}"),
                format!("peak_torque_share_q{k}"),
            ]
        }))
        .chain(
            [
                "peak_torque_share",
                "violations",
                "violation_samples",
                "violation_samples_torque",
            ]
            .map(String::from),
        )
    {
        assert!(names.contains(&c), "{c} not in {names:?}");
    }
    assert_eq!(df.column("rms_error").unwrap().dtype(), &DataType::Float64);
    assert_eq!(df.column("violations").unwrap().dtype(), &DataType::UInt64);
    // Each combination once, in grid order.
    let col = |n: &str| -> Vec<String> {
        let c = df.column(n).unwrap().str().unwrap();
        (0..c.len())
            .map(|i| c.get(i).unwrap().to_string())
            .collect()
    };
    let pairs: Vec<(String, String)> = col("gains_kp").into_iter().zip(col("gains_kv")).collect();
    let mut expect = Vec::new();
    for kp in KP {
        for kv in KV {
            let fmt = |v: &str| {
                serde_json::to_string(&serde_json::from_str::<Vec<f64>>(v).unwrap()).unwrap()
            };
            expect.push((fmt(kp), fmt(kv)));
        }
    }
    assert_eq!(pairs, expect);
    for file in col("file") {
        assert!(f.dir.join(&file).is_file(), "{file}");
    }
    let best = df.column("best").unwrap().bool().unwrap().clone();
    let best: Vec<bool> = (0..best.len()).map(|i| best.get(i).unwrap()).collect();
    assert_eq!(best.iter().filter(|b| **b).count(), 1);
    let csv = std::fs::read_to_string(f.dir.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + df.height());
    assert!(f.dir.join("sweep_tradeoff.png").is_file());
}

#[test]
fn sweep_is_reproducible_whatever_the_jobs() {
    let f = fixture();
    let tmp = scratch();
    let dir = tmp.path().join("out");
    let args = grid_args(&dir, "1");
    json_of(&run(&args.iter().map(String::as_str).collect::<Vec<_>>()));
    for name in ["sweep.csv", "runs/000.mcap", "runs/003.mcap"] {
        assert!(
            std::fs::read(dir.join(name)).unwrap() == std::fs::read(f.dir.join(name)).unwrap(),
            "{name} differs between --jobs 1 and 2"
        );
    }
}

#[test]
fn sweep_does_not_overwrite_without_force() {
    let f = fixture();
    let args = grid_args(&f.dir, "1");
    let o = run(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.code, 1);
    assert!(o.stderr.contains("--force"), "{}", o.stderr);
}

#[test]
fn every_proj2_run_exceeds_the_planner_limits() {
    // Why --limits defaults to torque: the start transient of every proj2
    // run exceeds the model's acceleration limit, so `all` finds no best.
    let tmp = scratch();
    let dir = tmp.path().join("out");
    let d = dir.display().to_string();
    let j = json_of(&run(&[
        "sweep",
        "proj2_tuned",
        "--set",
        "duration=0.2",
        "--grid",
        "kp_scale=0.5,1",
        "--limits",
        "all",
        "--json",
        "-o",
        &d,
    ]));
    assert!(j["best"].is_null(), "{}", j["best"]);
    assert!(j["rows"].as_array().unwrap().iter().all(|r| r["metrics"]
        ["violation_samples_acceleration"]
        .as_u64()
        .unwrap()
        > 0));
    let bad = run(&[
        "sweep",
        "proj2_tuned",
        "--grid",
        "gains.kpp=1",
        "-o",
        &d,
        "--force",
    ]);
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("run 000") && bad.stderr.contains("kpp"),
        "{}",
        bad.stderr
    );
}

#[test]
fn analyze_tables_a_directory_of_recordings() {
    let f = fixture();
    let tmp = scratch();
    let table = tmp.path().join("runs.parquet");
    let o = run(&[
        "analyze",
        &f.dir.join("runs").display().to_string(),
        "--table",
        &table.display().to_string(),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let df = ParquetReader::new(std::fs::File::open(&table).unwrap())
        .finish()
        .unwrap();
    assert_eq!(df.height(), 4);
}

fn find<'a>(v: &'a Value, key: &str, name: &str) -> &'a Value {
    v.as_array()
        .unwrap()
        .iter()
        .find(|x| x[key] == name)
        .unwrap_or_else(|| panic!("no {key} = {name}"))
}

#[test]
fn compare_differences_are_those_of_analyze() {
    let f = fixture();
    let (a, b) = (f.dir.join("runs/000.mcap"), f.dir.join("runs/003.mcap"));
    let (a, b) = (a.display().to_string(), b.display().to_string());
    let ja = json_of(&run(&["analyze", &a, "--json"]));
    let jb = json_of(&run(&["analyze", &b, "--json"]));
    let tmp = scratch();
    let figs = tmp.path();
    let c = json_of(&run(&[
        "compare",
        &a,
        &b,
        "--json",
        "-o",
        &figs.display().to_string(),
    ]));
    let metric = |name: &str| find(&c["metrics"], "metric", name);
    let mut checked = 0;
    let mut check = |name: &str, of: &dyn Fn(&Value) -> f64| {
        let (va, vb) = (of(&ja), of(&jb));
        let m = metric(name);
        // Against vb - va, to the error of the two parses.
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * va.abs().max(vb.abs());
        assert!(close(m["values"][0].as_f64().unwrap(), va), "{name}: {m}");
        assert!(close(m["values"][1].as_f64().unwrap(), vb), "{name}: {m}");
        assert!(
            close(m["differences"][0].as_f64().unwrap(), vb - va),
            "{name}: {m} vs {}",
            vb - va
        );
        checked += 1;
    };
    for k in 0..3 {
        check(&format!("rms_q{}", k + 1), &|j| {
            j["tracking"]["joint"][k]["rms"].as_f64().unwrap()
        });
        check(&format!("max_abs_q{}", k + 1), &|j| {
            j["tracking"]["joint"][k]["max_abs"].as_f64().unwrap()
        });
        let joint = format!("q{}", k + 1);
        check(&format!("peak_torque_share_q{}", k + 1), &|j| {
            j["peaks"]
                .as_array()
                .unwrap()
                .iter()
                .find(|p| p["joint"] == joint.as_str() && p["kind"] == "torque")
                .unwrap()["share"]
                .as_f64()
                .unwrap()
        });
    }
    for axis in ["x", "y", "alpha"] {
        check(&format!("rms_{axis}"), &|j| {
            find(&j["tracking"]["operational"], "axis", axis)["rms"]
                .as_f64()
                .unwrap()
        });
    }
    check("violations", &|j| {
        j["violations"].as_array().unwrap().len() as f64
    });
    check("violation_samples", &|j| {
        j["violations"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v["samples"].as_f64().unwrap())
            .sum()
    });
    assert_eq!(checked, 14);
    for name in [
        "compare_joint_angles.png",
        "compare_torques.png",
        "compare_xy_path.png",
    ] {
        let bytes = std::fs::read(figs.join(name)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{name}");
    }
    let md = run(&["compare", &a, &b]);
    assert_eq!(md.code, 0);
    assert!(
        md.stdout.contains("| metric | unit | A | B | B - A |"),
        "{}",
        md.stdout
    );
    let one = run(&["compare", &a]);
    assert_eq!(one.code, 1);
}
