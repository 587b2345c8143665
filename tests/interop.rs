//! Runs the Python interop checks in `tests/interop/` and fails with their
//! output when they fail:
//!
//! - `check_recordings.py`: every built-in recording read by `mcap` +
//!   `mcap-ros2-support` and by `rosbags` (ROS 2 Jazzy), the structural
//!   checks of `mcap_doctor.py`, the values recomputed from the model, and
//!   `puma-analyze cat` compared message by message when it has `cat`;
//! - `check_msgdefs.py`: the schema texts and CDR bytes of `pumalab::ros2`
//!   against rosbags and mcap-ros2-support;
//! - `check_urdf.py`: the URDF on `/robot_description` loaded by yourdfpy,
//!   whose forward kinematics must give the recorded `/tf` and
//!   `pumalab::kinematics::link_frames` at random configurations.
//!
//! They need `python3` with the packages of `.ci/requirements.txt`; without
//! them they follow the one policy of `support/python.rs` (skipped with a
//! line saying so on a developer's machine, required under CI).
//!
//! Cargo is run from here to build what the scripts need in the profile of
//! this test (`puma-analyze`; the dump of `ros2::tests`), so a run of this
//! test alone checks current code; under `cargo test --workspace` those
//! builds are already fresh.

#[path = "interop/cargo.rs"]
mod cargo;
#[path = "support/python.rs"]
mod python;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use cargo::{cargo, puma_analyze, REPO};
/// What the scripts import.
const PY_MODULES: &[&str] = &["mcap", "mcap_ros2", "rosbags", "zstandard", "numpy"];

fn text(o: &Output) -> String {
    format!(
        "--- stdout\n{}\n--- stderr\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn run_python(script: &str, args: &[&std::ffi::OsStr]) -> Output {
    let path = Path::new(REPO).join("tests/interop").join(script);
    let o = python::command()
        .arg(&path)
        .args(args)
        .current_dir(REPO)
        .stdin(Stdio::null())
        .output()
        .expect("running python3");
    // Shown with --nocapture, and on failure below.
    println!("{}", text(&o));
    o
}

#[test]
fn python_readers_accept_every_builtin_recording_and_agree_with_pumalab() {
    if !python::ready(PY_MODULES) {
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pumalab-interop-")
        .tempdir()
        .expect("temp dir");
    let dir = tmp.path().join("runs");
    let o = Command::new(env!("CARGO_BIN_EXE_puma-record"))
        .args(["--all", "--start-time", "1700000000", "--quiet", "-o"])
        .arg(&dir)
        .stdin(Stdio::null())
        .output()
        .expect("running puma-record");
    assert!(
        o.status.success(),
        "puma-record --all failed:\n{}",
        text(&o)
    );
    let analyze = puma_analyze();
    let o = run_python(
        "check_recordings.py",
        &[
            dir.as_os_str(),
            "--puma-analyze".as_ref(),
            analyze.as_os_str(),
        ],
    );
    assert!(
        o.status.success(),
        "check_recordings.py failed (exit {}):\n{}",
        o.status,
        text(&o)
    );
    // It checked the files that --all wrote, not none of them.
    let stdout = String::from_utf8_lossy(&o.stdout);
    let n = std::fs::read_dir(&dir)
        .expect("listing the recordings")
        .count();
    assert!(
        n >= 7 && stdout.contains(&format!("checked {n} recordings: {n} ok")),
        "check_recordings.py said:\n{stdout}"
    );
}

#[test]
fn schema_texts_and_cdr_bytes_match_rosbags_and_mcap_ros2() {
    if !python::ready(PY_MODULES) {
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pumalab-msgdefs-")
        .tempdir()
        .expect("temp dir");
    let o = cargo(
        "test",
        &[
            "-p",
            "pumalab",
            "--lib",
            "--",
            "ros2::tests::dump_msgdefs_for_python_check",
            "--exact",
        ],
    )
    .env("PUMALAB_DUMP_MSGDEFS", tmp.path())
    .output()
    .expect("running cargo test");
    assert!(o.status.success(), "the dump (cargo test -p pumalab --lib ros2::tests::dump_msgdefs_for_python_check) failed:\n{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("1 passed"),
        "the dump test did not run:\n{}",
        text(&o)
    );
    let o = run_python("check_msgdefs.py", &[tmp.path().as_os_str()]);
    assert!(
        o.status.success(),
        "check_msgdefs.py failed (exit {}):\n{}",
        o.status,
        text(&o)
    );
}

/// What check_urdf.py imports.
const PY_URDF_MODULES: &[&str] = &["yourdfpy", "mcap", "mcap_ros2"];

/// `pumalab::kinematics::link_frames` of every built-in model at 100
/// random configurations, as check_urdf.py reads them: {model name:
/// [{"q": [..], "frames": {link: 4x4 rows}}]}.
fn random_link_frames() -> serde_json::Value {
    use pumalab::model::{JointVector, Model, BUILTIN_MODELS};
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(0x12);
    let mut out = serde_json::Map::new();
    for (name, _) in BUILTIN_MODELS {
        let model = Model::builtin(name).expect("built-in model");
        let cases: Vec<serde_json::Value> = (0..100)
            .map(|_| {
                let q = JointVector::from_fn(|i, _| {
                    let [lo, hi] = model.links[i].range;
                    rng.random_range(lo..hi)
                });
                let frames = pumalab::kinematics::link_frames(&model, &q);
                let by_link: serde_json::Map<String, serde_json::Value> =
                    pumalab::record::frames::LINKS
                        .iter()
                        .zip(frames.iter())
                        .map(|(link, f)| {
                            let m = f.to_homogeneous();
                            let rows: Vec<Vec<f64>> = (0..4)
                                .map(|r| (0..4).map(|c| m[(r, c)]).collect())
                                .collect();
                            (link.to_string(), serde_json::json!(rows))
                        })
                        .collect();
                serde_json::json!({ "q": [q[0], q[1], q[2]], "frames": by_link })
            })
            .collect();
        out.insert(name.to_string(), serde_json::Value::Array(cases));
    }
    serde_json::Value::Object(out)
}

#[test]
fn yourdfpy_reads_robot_description_and_its_kinematics_are_the_recorded_tf() {
    if !python::ready(PY_URDF_MODULES) {
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("pumalab-urdf-")
        .tempdir()
        .expect("temp dir");
    let mut files = Vec::new();
    for (scenario, set) in [
        ("proj2_tuned", "duration=2"),
        ("proj1", "model=\"puma560_planar_no_gripper\""),
    ] {
        let out = tmp.path().join(format!("{scenario}.mcap"));
        let o = Command::new(env!("CARGO_BIN_EXE_puma-record"))
            .args([
                scenario,
                "--start-time",
                "1700000000",
                "--quiet",
                "--set",
                set,
            ])
            .args(["--set", "duration=2", "-o"])
            .arg(&out)
            .stdin(Stdio::null())
            .output()
            .expect("running puma-record");
        assert!(
            o.status.success(),
            "puma-record {scenario} failed:\n{}",
            text(&o)
        );
        files.push(out);
    }
    let frames = tmp.path().join("frames.json");
    std::fs::write(&frames, random_link_frames().to_string()).expect("writing frames.json");
    let mut args: Vec<&std::ffi::OsStr> = files.iter().map(|f| f.as_os_str()).collect();
    args.extend(["--frames".as_ref(), frames.as_os_str()]);
    let o = run_python("check_urdf.py", &args);
    assert!(
        o.status.success(),
        "check_urdf.py failed (exit {}):\n{}",
        o.status,
        text(&o)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("checked 2 recordings: 2 ok")
            && stdout.matches("and 100 random configurations").count() == 2,
        "check_urdf.py said:\n{stdout}"
    );
}
