//! One set of joint data in every format (`py/same_joints.py`, written by
//! Python rosbags: a ROS 1 bag with lz4 chunks, a rosbag2 sqlite3 bag and a
//! rosbag2 MCAP bag) must give the same analysis to the last bit, in every
//! format, after `convert` to MCAP, and in one `analyze DIR --table` over a
//! directory that mixes them. `convert`'s ROS 1 output must decode whole
//! with Python's `mcap-ros1-support`; `recover` says it repairs MCAP only.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The fixtures (N messages per topic), `None` without Python's packages
/// outside CI.
fn fixtures(n: usize) -> Option<tempfile::TempDir> {
    if !python::ready(&["rosbags", "numpy", "mcap", "mcap_ros1"]) {
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/same_joints.py");
    let o = python::command()
        .arg(script)
        .arg(dir.path())
        .arg(n.to_string())
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "same_joints.py: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(dir)
}

const TOPICS: [&str; 4] = [
    "--actual",
    "/joint_states",
    "--reference",
    "/joint_reference",
];

/// `analyze --json` of `path` without the fields naming the file.
fn analysis(path: &Path) -> Value {
    let mut args = vec!["analyze", "--json"];
    args.extend(TOPICS);
    args.push(s(path));
    let o = run(&args);
    assert!(
        o.status.success(),
        "analyze {}: {}",
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let mut v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let m = v.as_object_mut().unwrap();
    m.remove("source");
    m.remove("name");
    v
}

#[test]
fn the_same_joint_data_gives_the_same_numbers_in_every_format() {
    let Some(dir) = fixtures(3000) else { return };
    let d = dir.path();
    let mcap = analysis(&d.join("joints_mcap"));
    // Something was measured: the seeded errors are there.
    let rms = &mcap["tracking"]["joint"][0]["rms"];
    assert!(
        rms.as_f64().is_some_and(|x| x > 1e-4),
        "{}",
        mcap["tracking"]
    );
    assert_eq!(mcap["tracking"]["joint"].as_array().unwrap().len(), 3);
    assert_eq!(analysis(&d.join("joints_db3")), mcap, "sqlite3");
    assert_eq!(analysis(&d.join("joints.bag")), mcap, "ROS 1");
    for (input, out) in [("joints.bag", "bag.mcap"), ("joints_db3", "db3.mcap")] {
        let o = run(&["convert", s(&d.join(input)), "-o", s(&d.join(out))]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(analysis(&d.join(out)), mcap, "{input} converted");
    }
}

#[test]
fn a_ros1_bag_converts_to_an_mcap_that_python_decodes_whole() {
    let Some(dir) = fixtures(500) else { return };
    let d = dir.path();
    let out = d.join("bag.mcap");
    let o = run(&["convert", s(&d.join("joints.bag")), "-o", s(&out), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["profile"], "ros1");
    assert_eq!(r["input_format"], "ros1");
    assert_eq!(r["messages"], 1000);
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/convert_check.py");
    let o = python::command().arg(script).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let py: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(py["profile"], "ros1");
    assert_eq!(py["decoded"], 1000);
    assert_eq!(py["topics"]["/joint_states"], 500);
    // The schemas are the bag's ros1msg definitions, the bytes the bag's.
    let info: Value = serde_json::from_slice(&run(&["info", "--json", s(&out)]).stdout).unwrap();
    for t in info["topics"].as_array().unwrap() {
        assert_eq!(t["message_encoding"], "ros1");
        assert_eq!(t["schema_encoding"], "ros1msg");
    }
    let cat = |p: &Path| run(&["cat", s(p)]).stdout;
    assert!(
        cat(&out) == cat(&d.join("joints.bag")),
        "cat differs after convert"
    );
}

#[test]
fn a_directory_of_mixed_formats_is_one_table() {
    let Some(dir) = fixtures(1000) else { return };
    let d = dir.path();
    let runs = d.join("runs");
    std::fs::create_dir(&runs).unwrap();
    std::fs::rename(d.join("joints.bag"), runs.join("a_ros1.bag")).unwrap();
    std::fs::rename(d.join("joints_db3"), runs.join("b_sqlite3_bag")).unwrap();
    std::fs::rename(d.join("joints_mcap"), runs.join("c_mcap_bag")).unwrap();
    let db3 = std::fs::read_dir(runs.join("b_sqlite3_bag"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "db3"))
        .unwrap();
    std::fs::copy(&db3, runs.join("d_bare.db3")).unwrap();
    let table = d.join("runs.csv");
    let mut args = vec!["analyze", "--json", "--table", s(&table)];
    args.extend(TOPICS);
    args.push(s(&runs));
    let o = run(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        assert_eq!(r["tracking"], rows[0]["tracking"], "{}", r["source"]);
        assert_eq!(r["messages"], rows[0]["messages"], "{}", r["source"]);
    }
    let csv = std::fs::read_to_string(&table).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
}

#[test]
fn recover_says_it_repairs_mcap_only() {
    let Some(dir) = fixtures(50) else { return };
    let d = dir.path();
    let db3 = std::fs::read_dir(d.join("joints_db3"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "db3"))
        .unwrap();
    for (input, what) in [
        (d.join("joints.bag"), "a ROS 1 bag"),
        (db3, "a SQLite database"),
    ] {
        let o = run(&["recover", s(&input), "-o", s(&d.join("r.mcap"))]);
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(what) && err.contains("recover repairs MCAP files only"),
            "{err}"
        );
        assert!(err.contains("convert"), "{err}");
        assert!(!d.join("r.mcap").exists());
    }
}
