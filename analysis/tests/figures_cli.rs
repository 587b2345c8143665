//! `puma-analyze figures` on bags pumalab did not write and on damaged
//! files: it takes `analyze`'s topic flags, says what its torque data is
//! (commanded torque, applied torque, measured effort), draws the joint
//! tracking error of runs without tool poses, and reports damage on stderr,
//! in its JSON and in its exit status.

use std::path::Path;
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

fn figures(input: &Path, out: &Path, flags: &[&str]) -> (Output, Value) {
    let o = Command::new(BIN)
        .arg("figures")
        .arg(input)
        .arg("-o")
        .arg(out)
        .arg("--json")
        .args(flags)
        .output()
        .expect("running puma-analyze figures");
    let v = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "figures --json printed no JSON ({e}):\n{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        )
    });
    (o, v)
}

/// The caption of the figure whose file ends in `_{kind}.png`.
fn caption<'a>(v: &'a Value, kind: &str) -> Option<&'a str> {
    v["figures"]
        .as_array()?
        .iter()
        .find(|f| {
            f["file"]
                .as_str()
                .is_some_and(|n| n.ends_with(&format!("_{kind}.png")))
        })
        .and_then(|f| f["caption"].as_str())
}

fn record(name: &str, dir: &Path) -> std::path::PathBuf {
    use pumalab::record::{record_to_path, RecordOptions};
    let s = pumalab::scenario::Scenario::load(name, &[]).unwrap();
    let path = dir.join(format!("{name}.mcap"));
    let opts = RecordOptions::default().start_time_ns(1_700_000_000_000_000_000);
    record_to_path(
        &s,
        &path,
        opts,
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    path
}

#[test]
fn figures_of_a_bag_with_two_joint_state_topics_follow_the_topic_flags() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("bag");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/py/foreign_two_states.py"
    );
    let o = python::command().arg(script).arg(&bag).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p: Value = serde_json::from_slice(&o.stdout).unwrap();
    let errors: Vec<f64> = p["E"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_f64().unwrap())
        .collect();
    let names: Vec<&str> = p["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();

    let as_analyzed = ["--actual", "/arm/state", "--reference", "/arm/target"];
    let (o, v) = figures(&bag, &tmp.path().join("a"), &as_analyzed);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The effort of the JointState topic is measured, not commanded.
    let torques = caption(&v, "torques").expect("a torque figure");
    assert!(torques.starts_with("Measured joint effort."), "{torques}");
    assert!(!torques.contains("ommanded"), "{torques}");
    // No tool pose: the joint tracking error figure, with the RMS of
    // e_q = q_d - q, which the bag holds constant at E.
    let err = caption(&v, "joint_error").expect("a joint_error figure");
    for (name, e) in names.iter().zip(&errors) {
        let want = format!("{name} {} mrad", (1e3 * e.abs()).round());
        assert!(err.contains(&want), "{want} not in {err}");
    }
    assert!(caption(&v, "position_error").is_none());
    assert!(tmp.path().join("a/bag_joint_error.png").is_file());

    // The roles swapped: the actual topic has no effort, so no torque figure.
    let swapped = ["--actual", "/arm/target", "--reference", "/arm/state"];
    let (o, v) = figures(&bag, &tmp.path().join("b"), &swapped);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(caption(&v, "torques").is_none(), "{v:#}");
    assert!(caption(&v, "joint_error").is_some());

    // A topic that is not there is named.
    let o = Command::new(BIN)
        .arg("figures")
        .arg(&bag)
        .args(["-o"])
        .arg(tmp.path().join("c"))
        .args(["--actual", "/nope"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nope"));
}

#[test]
fn a_pumalab_run_keeps_its_commanded_torque_figure_and_no_joint_error_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = record("proj2_tuned", tmp.path());
    let (o, v) = figures(&rec, &tmp.path().join("f"), &[]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let torques = caption(&v, "torques").expect("a torque figure");
    assert!(
        torques.starts_with("Commanded joint torques with their limits (dashed)."),
        "{torques}"
    );
    assert!(caption(&v, "position_error").is_some());
    assert!(caption(&v, "joint_error").is_none());
    assert_eq!(v["partial"], false);
    assert_eq!(v["warnings"], serde_json::json!([]));
}

#[test]
fn figures_of_a_file_with_a_damaged_header_say_so_and_exit_4() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = record("proj1", tmp.path());
    let mut bytes = std::fs::read(&rec).unwrap();
    bytes[8..17].fill(0xFF);
    let bad = tmp.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let (o, v) = figures(&bad, &tmp.path().join("f"), &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("bad header record at offset 8"), "{stderr}");
    assert_eq!(v["partial"], true);
    let warnings = v["warnings"].to_string();
    assert!(
        warnings.contains("bad header record at offset 8"),
        "{warnings}"
    );
    assert!(
        caption(&v, "joint_angles").is_some(),
        "the figures are still drawn"
    );
}

/// Records `seconds` of proj2_tuned at `path`.
fn record_at(path: &Path, seconds: u32) {
    use pumalab::record::{record_to_path, RecordOptions};
    let s =
        pumalab::scenario::Scenario::load("proj2_tuned", &[format!("duration={seconds}")]).unwrap();
    let opts = RecordOptions::default().start_time_ns(1_700_000_000_000_000_000);
    record_to_path(
        &s,
        path,
        opts,
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
}

/// Two logs of one name (`a/run.mcap` and `b/run.mcap`, both recordings
/// of proj2_tuned) once drew their figures into the same files, the second
/// replacing the first, while the JSON and CAPTIONS.md listed both.
#[test]
fn two_logs_of_one_name_get_figures_of_their_own() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a/run.mcap"), tmp.path().join("b/run.mcap"));
    record_at(&a, 2);
    record_at(&b, 3);
    let out = tmp.path().join("f");
    let o = Command::new(BIN)
        .arg("figures")
        .arg(&a)
        .arg(&b)
        .arg("-o")
        .arg(&out)
        .arg("--json")
        .output()
        .expect("running puma-analyze figures");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let files: Vec<&str> = v["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["file"].as_str().unwrap())
        .collect();
    let lower: std::collections::BTreeSet<String> =
        files.iter().map(|f| f.to_lowercase()).collect();
    assert_eq!(lower.len(), files.len(), "a file listed twice: {files:?}");
    let captions = std::fs::read_to_string(out.join("CAPTIONS.md")).unwrap();
    for f in &files {
        assert!(out.join(f).is_file(), "{f}");
        assert!(
            captions.contains(&format!("| {f} |")),
            "{f} not in CAPTIONS.md"
        );
    }
    // Which stem is which run, in input order; the figures of each differ.
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let stem = |i: usize| runs[i]["stem"].as_str().unwrap();
    assert_eq!(runs[0]["source"], a.display().to_string());
    assert_eq!(runs[1]["source"], b.display().to_string());
    assert_eq!(runs[0]["name"], "proj2_tuned");
    assert_eq!(runs[1]["name"], "proj2_tuned");
    assert_ne!(stem(0).to_lowercase(), stem(1).to_lowercase());
    let torques = |i: usize| std::fs::read(out.join(format!("{}_torques.png", stem(i)))).unwrap();
    assert!(
        torques(0) != torques(1),
        "the two runs' torque figures are one"
    );
    assert!(files.contains(&format!("{}_torques.png", stem(0)).as_str()));
    assert!(files.contains(&format!("{}_torques.png", stem(1)).as_str()));
    // The same names on a second run.
    let again = Command::new(BIN)
        .arg("figures")
        .arg(&a)
        .arg(&b)
        .arg("-o")
        .arg(tmp.path().join("f2"))
        .arg("--json")
        .output()
        .unwrap();
    let w: Value = serde_json::from_slice(&again.stdout).unwrap();
    assert_eq!(w["runs"], v["runs"]);
    assert_eq!(w["figures"].as_array().unwrap().len(), files.len());
}
