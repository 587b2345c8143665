//! Runs the Python interop checks in `tests/interop/` and fails with their
//! output when they fail:
//!
//! - `check_recordings.py`: every built-in recording read by `mcap` +
//!   `mcap-ros2-support` and by `rosbags` (ROS 2 Jazzy), the structural
//!   checks of `mcap_doctor.py`, the values recomputed from the model, and
//!   `puma-analyze cat` compared message by message when it has `cat`;
//! - `check_msgdefs.py`: the schema texts and CDR bytes of `pumalab::ros2`
//!   against rosbags and mcap-ros2-support.
//!
//! They need `python3` with the packages of `.ci/requirements.txt`. Without
//! them the tests are skipped with a message on a developer's machine, and
//! FAIL under CI (`CI` set) or with `PUMALAB_REQUIRE_PY=1` (`.ci/run` sets
//! both); `PUMALAB_SKIP_PY=1` skips them anyway.
//!
//! Cargo is run from here to build what the scripts need in the profile of
//! this test (`puma-analyze`; the dump of `ros2::tests`), so a run of this
//! test alone checks current code; under `cargo test --workspace` those
//! builds are already fresh.

#[path = "interop/cargo.rs"]
mod cargo;

use std::path::Path;
use std::process::{Command, Output, Stdio};

use cargo::{cargo, puma_analyze, REPO};
const PY_MODULES: &str = "import mcap, mcap_ros2, rosbags, zstandard, numpy";

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// Whether the Python checks can run; panics with what is missing under CI
/// or `PUMALAB_REQUIRE_PY=1`, and otherwise says so and returns false.
fn python_ready() -> bool {
    let required =
        std::env::var_os("CI").is_some() || std::env::var_os("PUMALAB_REQUIRE_PY").is_some();
    let skip = std::env::var("PUMALAB_SKIP_PY").is_ok_and(|v| v == "1") || !required;
    let probe = Command::new(python()).args(["-c", PY_MODULES]).output();
    let problem = match probe {
        Ok(o) if o.status.success() => return true,
        Ok(o) => format!(
            "{} cannot import the packages: {}",
            python(),
            String::from_utf8_lossy(&o.stderr).trim()
        ),
        Err(e) => format!("cannot run {}: {e}", python()),
    };
    if skip {
        eprintln!("SKIPPED: the Python interop checks ({problem}); `python3 -m pip install -r .ci/requirements.txt` enables them");
        return false;
    }
    panic!(
        "the Python interop checks need python3 with mcap, mcap-ros2-support and rosbags: {problem}\n\
         install them with `python3 -m pip install -r .ci/requirements.txt`, \
         or set PUMALAB_SKIP_PY=1 to skip these tests"
    );
}

fn text(o: &Output) -> String {
    format!(
        "--- stdout\n{}\n--- stderr\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn run_python(script: &str, args: &[&std::ffi::OsStr]) -> Output {
    let path = Path::new(REPO).join("tests/interop").join(script);
    let o = Command::new(python())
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
    if !python_ready() {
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
    if !python_ready() {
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
