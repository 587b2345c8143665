//! `puma-analyze convert`: every log it reads as one MCAP file that Python's
//! `mcap` with `mcap-ros1-support` / `mcap-ros2-support` decodes whole, and
//! on which `analyze` gives the numbers it gives on the input. Also the
//! output rules: the input is never written, an existing output is kept
//! without `--force`, a failed conversion leaves nothing behind, and a
//! damaged input converts what can be read with status 4.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

fn analyze_bin() -> Command {
    Command::new(BIN)
}

fn run(args: &[&str]) -> Output {
    analyze_bin().args(args).output().unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A pumalab recording (proj2_tuned, 10 s) at `path`.
fn record(path: &Path) {
    record_at(path, 1_700_000_000_000_000_000);
}

/// A pumalab recording starting at `t0_ns`.
fn record_at(path: &Path, t0_ns: u64) {
    let sc = pumalab::scenario::Scenario::load("proj2_tuned", &[]).unwrap();
    pumalab::record::record_to_path(
        &sc,
        path,
        pumalab::record::RecordOptions::default().start_time_ns(t0_ns),
        false,
        &std::sync::atomic::AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
}

/// `analyze --json` without the fields that name the file.
fn analysis(path: &Path) -> Value {
    let o = run(&["analyze", "--json", s(path)]);
    assert!(
        o.status.success(),
        "analyze {}: {}",
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    let mut v: Value = serde_json::from_slice(&o.stdout).unwrap();
    if let Some(m) = v.as_object_mut() {
        m.remove("source");
        m.remove("name");
    }
    v
}

/// What Python reads of an MCAP file (`py/convert_check.py`), `None` when
/// the packages are missing outside CI.
fn python_view(path: &Path) -> Option<Value> {
    if !python::ready(&["mcap", "mcap_ros1", "mcap_ros2"]) {
        return None;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/convert_check.py");
    let o = python::command().arg(script).arg(path).output().unwrap();
    assert!(
        o.status.success(),
        "convert_check.py {}: {}",
        path.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    Some(serde_json::from_slice(&o.stdout).unwrap())
}

fn convert(input: &Path, output: &Path, extra: &[&str]) -> (Output, Value) {
    let mut args = vec!["convert", s(input), "-o", s(output), "--json"];
    args.extend_from_slice(extra);
    let o = run(&args);
    let v = serde_json::from_slice(&o.stdout).unwrap_or(Value::Null);
    (o, v)
}

fn info(path: &Path) -> Value {
    let o = run(&["info", "--json", s(path)]);
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn an_mcap_recording_converts_to_the_same_messages_and_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    record(&input);
    let before = std::fs::read(&input).unwrap();
    let out = dir.path().join("out/converted.mcap");
    let (o, r) = convert(&input, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&input).unwrap(), before, "input changed");
    let i_in = info(&input);
    let i_out = info(&out);
    assert_eq!(r["messages"], i_in["messages"]);
    assert_eq!(i_out["messages"], i_in["messages"]);
    assert_eq!(i_out["topics"], i_in["topics"]);
    assert_eq!(r["profile"], "ros2");
    assert_eq!(r["attachments"], 2, "{r}");
    assert_eq!(r["partial"], false);
    assert_eq!(analysis(&out), analysis(&input));
    if let Some(py) = python_view(&out) {
        assert_eq!(py["profile"], "ros2");
        assert_eq!(py["has_summary"], true);
        assert_eq!(py["compressions"], serde_json::json!(["zstd"]));
        assert_eq!(py["decoded"], i_in["messages"]);
        let py_in = python_view(&input).unwrap();
        assert_eq!(
            py["digest"], py_in["digest"],
            "message bytes or order differ"
        );
    }
}

#[test]
fn a_split_bag_directory_becomes_one_file_in_reading_order() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    // Two splits: the same run recorded twice, the second later in time.
    record_at(&bag.join("bag_0.mcap"), 1_700_000_000_000_000_000);
    record_at(&bag.join("bag_1.mcap"), 1_700_000_100_000_000_000);
    let out = dir.path().join("one.mcap");
    let (o, r) = convert(&bag, &out, &["--topic", "/joint_states", "--topic", "/tf"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let i_out = info(&out);
    let topics: Vec<&str> = i_out["topics"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["topic"].as_str().unwrap())
        .collect();
    assert_eq!(topics, ["/joint_states", "/tf"]);
    let i_in = info(&bag);
    let count = |v: &Value, topic: &str| -> u64 {
        v["topics"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|t| t["topic"] == topic)
            .map(|t| t["count"].as_u64().unwrap())
            .sum()
    };
    for t in ["/joint_states", "/tf"] {
        assert_eq!(count(&i_out, t), count(&i_in, t), "{t}");
    }
    assert_eq!(
        r["messages"].as_u64().unwrap(),
        count(&i_in, "/joint_states") + count(&i_in, "/tf")
    );
    if let Some(py) = python_view(&out) {
        assert_eq!(py["decoded"], r["messages"]);
    }
}

#[test]
fn convert_never_writes_over_its_input_or_an_existing_output() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    record(&input);
    let before = std::fs::read(&input).unwrap();
    // Over the input, also with --force and through another spelling.
    for target in [input.clone(), dir.path().join("./run.mcap")] {
        let (o, _) = convert(&input, &target, &["--force"]);
        assert_eq!(o.status.code(), Some(1));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("refusing to write over the input"), "{err}");
    }
    assert_eq!(std::fs::read(&input).unwrap(), before);
    // An existing output is kept without --force, replaced with it.
    let out = dir.path().join("out.mcap");
    std::fs::write(&out, b"keep me").unwrap();
    let (o, _) = convert(&input, &out, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("exists"));
    assert_eq!(std::fs::read(&out).unwrap(), b"keep me");
    let (o, _) = convert(&input, &out, &["--force"]);
    assert!(o.status.success());
    assert_eq!(info(&out)["messages"], info(&input)["messages"]);
    // A topic not in the log: an error naming it, and no file left behind.
    let missing = dir.path().join("missing.mcap");
    let (o, _) = convert(&input, &missing, &["--topic", "/nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nope"));
    assert!(!missing.exists());
    let leftovers: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.to_string_lossy().contains(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_truncated_input_converts_what_can_be_read_with_status_4() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("run.mcap");
    record(&input);
    let bytes = std::fs::read(&input).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = dir.path().join("from_cut.mcap");
    let (o, r) = convert(&cut, &out, &[]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(r["partial"], true);
    let n = r["messages"].as_u64().unwrap();
    assert!(n > 0);
    assert!(n < info(&input)["messages"].as_u64().unwrap());
    assert!(String::from_utf8_lossy(&o.stderr).contains("truncated"));
    // The output itself is whole.
    let i = info(&out);
    assert_eq!(i["partial"], false);
    assert_eq!(i["messages"].as_u64().unwrap(), n);
    if let Some(py) = python_view(&out) {
        assert_eq!(py["decoded"].as_u64().unwrap(), n);
    }
}

/// Runs `py/sqlite_bags.py ARGS` (rosbags' sqlite3 fixtures), `None` when
/// Python's packages are missing outside CI.
fn sqlite_fixtures(args: &[&str]) -> Option<String> {
    if !python::ready(&["rosbags", "numpy", "yaml", "mcap", "mcap_ros2", "mcap_ros1"]) {
        return None;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/sqlite_bags.py");
    let o = python::command().arg(script).args(args).output().unwrap();
    assert!(
        o.status.success(),
        "sqlite_bags.py {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    Some(String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn sqlite3_bags_convert_with_the_ros2_profile_and_every_message_decodes() {
    let dir = tempfile::tempdir().unwrap();
    if sqlite_fixtures(&["make", s(dir.path())]).is_none() {
        return;
    }
    // Iron-style (definitions in the bag), Humble-style (none: the bundled
    // Jazzy set), a split bag.
    for bag in ["v9", "humble", "split"] {
        let input = dir.path().join(bag);
        let out = dir.path().join(format!("{bag}.mcap"));
        let (o, r) = convert(&input, &out, &[]);
        assert!(
            o.status.success(),
            "{bag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(r["input_format"], "sqlite3");
        assert_eq!(r["profile"], "ros2");
        let i_in = info(&input);
        assert_eq!(r["messages"], i_in["messages"], "{bag}");
        let py = python_view(&out).unwrap();
        assert_eq!(py["profile"], "ros2");
        assert_eq!(
            py["decoded"], i_in["messages"],
            "{bag}: Python decodes every message"
        );
        assert_eq!(py["compressions"], serde_json::json!(["zstd"]));
        // The bag's own metadata comes along where it has one.
        if bag == "v9" {
            assert!(
                py["metadata"].get("rosbag2").is_some(),
                "{}",
                py["metadata"]
            );
        }
        // cat gives the same values from the MCAP as from the bag.
        let cat = |p: &Path| run(&["cat", s(p)]).stdout;
        assert!(cat(&out) == cat(&input), "{bag}: cat differs");
    }
    // A custom type: skipped (named, status 4) without its definition,
    // converted with --msg-path.
    let custom = dir.path().join("custom");
    let out = dir.path().join("custom.mcap");
    let (o, r) = convert(&custom, &out, &[]);
    assert_eq!(
        o.status.code(),
        Some(4),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let skipped = r["skipped_topics"].as_object().unwrap();
    assert_eq!(skipped.len(), 1, "{r}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("--msg-path"));
    let msgs = dir.path().join("custom_msgs");
    let o = run(&[
        "--msg-path",
        s(&msgs),
        "convert",
        s(&custom),
        "-o",
        s(&out),
        "--force",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let py = python_view(&out).unwrap();
    assert_eq!(py["decoded"], info(&custom)["messages"]);
}

#[test]
fn analyze_of_a_converted_sqlite3_bag_equals_analyze_of_the_bag() {
    let dir = tempfile::tempdir().unwrap();
    if sqlite_fixtures(&["joints", s(dir.path()), "3000"]).is_none() {
        return;
    }
    let input = dir.path().join("joints_db3");
    let out = dir.path().join("joints.mcap");
    let (o, _) = convert(&input, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = analysis(&input);
    assert_eq!(analysis(&out), a);
    assert_eq!(analysis(&dir.path().join("joints_mcap")), a);
}
