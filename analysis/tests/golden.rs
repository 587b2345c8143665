//! Golden outputs: what `puma-analyze` writes for a fixed set of logs,
//! compared byte for byte with the files under `tests/golden/`, so that a
//! refactor that changes any output (a number, a warning, a column, a
//! byte of a converted MCAP) fails here, naming the case and the file.
//!
//! The logs (a `#[test]` per group, or per few groups):
//! - `builtin/`: every built-in scenario (`puma-record --all`) recorded
//!   with the default [`RecordOptions`] (start stamp 0, what
//!   `puma-record --start-time 0` writes), so the recorder is covered too;
//! - the bags the Python scripts of `tests/py/` write, one group each:
//!   `compressed/` (rosbag2's own compression, both storages, file and
//!   message modes, bag directories and bare `.db3.zstd`/`.mcap.zstd`),
//!   `sqlite/` (bag versions 9 and 8, Humble without definitions, split,
//!   WAL, a bare `.db3`, a custom type on `--msg-path`, JointState with a
//!   controller state in sqlite3 and MCAP), `ros1/` (chunks uncompressed,
//!   bz2, lz4, unindexed, small, empty, a `/robot_description`),
//!   `same_joints/` (one joint set as ROS 1, sqlite3 and MCAP bags),
//!   `service_events/`, `any_arm/` (a UR5e's driver), `foreign/` (three
//!   foreign robots), `ingest/` (many Jazzy types; plain, zstd, split),
//!   `layouts/` (five of the Python `mcap` writer's layouts: unchunked,
//!   no index, no statistics, no summary channels...), `export_shapes/`
//!   (messages that change shape, undecodable ones). Those bags are
//!   byte-identical from run to run (checked when these files were made:
//!   every script run twice, the trees compared). The groups follow
//!   `tests/support/python.rs`: skipped with one line without the
//!   packages, required under CI. Not covered: the Foxy-era bag, which
//!   `rosbag2_layouts.rs` builds in Rust, not a script.
//!
//! Each case (one log) runs `analyze --json`, `export --json` (Parquet and
//! CSV) and `convert --json`. Its golden directory
//! `tests/golden/GROUP/CASE/` holds:
//! - `digests.txt`: every output, one line each, `NAME BYTES SHA256`;
//! - the text outputs themselves, for a readable diff: each command's
//!   stdout (`analyze.json`, `export-parquet.json`, `export-csv.json`,
//!   `convert.json`), `status.txt` (each command's exit status and stderr),
//!   each export's `manifest.json`, and the CSV tables of at most 16 KiB
//!   (`TEXT_MAX_BYTES`);
//! - larger CSV tables, the Parquet tables and `convert.mcap` as their
//!   digest only (the repository stays small).
//!
//! Normalisation: the commands run in the case's scratch directory and are
//! given relative paths (`out/parquet`, `out/convert.mcap`), so no temporary
//! path reaches an output. One normalisation remains, in stdout and stderr
//! only: the scratch directory's absolute path, should a message print it,
//! reads `$WORK`. Nothing else is normalised: binary outputs are compared
//! as they are.
//!
//! Regenerate after an intended change with
//! `PUMALAB_BLESS=1 cargo test -p puma-analyze --test golden`: each case
//! then runs twice and is written only if both runs give the same bytes
//! (a flaky golden is refused, naming the file); by default the test only
//! compares.

#[path = "../../tests/support/python.rs"]
mod python;

#[path = "../../tests/support/golden.rs"]
mod harness;

use std::path::Path;
use std::process::Stdio;
use std::sync::atomic::AtomicBool;

use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::{Scenario, BUILTIN_SCENARIOS};

use harness::{case, check_group, Case};

const PY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py");

/// Runs `tests/py/SCRIPT ARGS` in `work` (its stdout, the scripts'
/// manifests, is not needed; its stderr goes to the test's); panics if it
/// fails.
fn py(work: &Path, script: &str, args: &[&str]) {
    let mut cmd = python::command();
    cmd.current_dir(work)
        .arg(Path::new(PY).join(script))
        .args(args);
    let status = cmd.stdout(Stdio::null()).status().expect("run python");
    assert!(
        status.success(),
        "{script} {args:?}: {status} (stderr above)"
    );
}

fn scratch() -> tempfile::TempDir {
    tempfile::tempdir().expect("tempdir")
}

#[test]
fn builtin_runs() {
    let work = scratch();
    let mut cases = Vec::new();
    for (name, _) in BUILTIN_SCENARIOS {
        let s = Scenario::load(name, &[]).expect("built-in scenario");
        let file = format!("{name}.mcap");
        let stop = AtomicBool::new(false);
        record_to_path(
            &s,
            &work.path().join(&file),
            RecordOptions::default(),
            false,
            &stop,
            &mut |_, _| {},
        )
        .expect("record");
        cases.push(case(name, &file));
    }
    check_group("builtin", work.path(), &cases);
}

/// The group of the bags that `scripts` (each `tests/py/SCRIPT ARGS`, run
/// in the scratch directory) write, when `modules` import.
fn python_group(group: &str, modules: &[&str], scripts: &[(&str, &[&str])], cases: Vec<Case>) {
    if !python::ready(modules) {
        return;
    }
    let work = scratch();
    for (script, args) in scripts {
        py(work.path(), script, args);
    }
    check_group(group, work.path(), &cases);
}

/// Cases named NAME for the inputs `PREFIX/NAME`.
fn cases_under(prefix: &str, names: &[&str]) -> Vec<Case> {
    names
        .iter()
        .map(|n| case(n, &format!("{prefix}/{n}")))
        .collect()
}

#[test]
fn compressed_bags() {
    let mut cases = cases_under(
        "c",
        &[
            "sqlite3_none",
            "sqlite3_file",
            "sqlite3_message",
            "mcap_none",
            "mcap_file",
            "mcap_message",
        ],
    );
    cases.push(case(
        "bare_db3_zstd",
        "c/sqlite3_file/sqlite3_file.db3.zstd",
    ));
    cases.push(case("bare_mcap_zstd", "c/mcap_file/mcap_file.mcap.zstd"));
    let make: &[&str] = &["make", "c"];
    python_group(
        "compressed",
        &["rosbags", "numpy", "yaml", "mcap"],
        &[("compressed_bags.py", make)],
        cases,
    );
}

#[test]
fn sqlite_bags() {
    let mut cases = cases_under("s", &["v9", "v8", "humble", "split", "wal"]);
    cases.push(case("bare_db3", "s/v9/v9.db3"));
    let mut custom = case("custom", "s/custom");
    custom.flags = vec!["--msg-path".into(), "s/custom_msgs".into()];
    cases.push(custom);
    cases.extend(cases_under("j", &["joints_db3", "joints_mcap"]));
    python_group(
        "sqlite",
        &["rosbags", "numpy", "yaml"],
        &[
            ("sqlite_bags.py", &["make", "s"]),
            ("sqlite_bags.py", &["joints", "j", "2000"]),
        ],
        cases,
    );
}

#[test]
fn ros1_bags() {
    let mut cases: Vec<Case> = ["none", "bz2", "lz4", "unindexed", "small", "empty"]
        .iter()
        .map(|n| case(n, &format!("r/{n}.bag")))
        .collect();
    cases.push(case("big_description", "big_description.bag"));
    python_group(
        "ros1",
        &["rosbags", "numpy"],
        &[
            ("ros1_fixtures.py", &["r"]),
            ("big_description.py", &["big_description.bag", "4096"]),
        ],
        cases,
    );
}

#[test]
fn same_joints_in_every_format() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let cases = vec![
        case("ros1", "j/joints.bag"),
        case("db3", "j/joints_db3"),
        case("mcap", "j/joints_mcap"),
    ];
    let work = scratch();
    std::fs::create_dir(work.path().join("j")).expect("mkdir j");
    py(work.path(), "same_joints.py", &["j", "2000"]);
    check_group("same_joints", work.path(), &cases);
}

/// Three groups from one scratch directory: robots other than the Puma
/// (a UR5e's driver, three foreign robots) and service events.
#[test]
fn other_robots_and_services() {
    if !python::ready(&["rosbags", "mcap", "numpy"]) {
        return;
    }
    let work = scratch();
    let scripts: [(&str, &[&str]); 5] = [
        ("any_arm_bag.py", &["ur5e", "-"]),
        ("foreign_sinusoids.py", &["sinusoids"]),
        ("foreign_periodic.py", &["periodic"]),
        ("foreign_two_states.py", &["two_states"]),
        ("service_events.py", &["services.mcap", "expected.json"]),
    ];
    for (script, args) in scripts {
        py(work.path(), script, args);
    }
    let foreign = cases_under(".", &["sinusoids", "periodic", "two_states"]);
    check_group("any_arm", work.path(), &[case("ur5e", "ur5e")]);
    check_group("foreign", work.path(), &foreign);
    check_group(
        "service_events",
        work.path(),
        &[case("services", "services.mcap")],
    );
}

#[test]
fn ingest_fixtures() {
    python_group(
        "ingest",
        &["rosbags", "numpy", "yaml"],
        &[("ingest_fixtures.py", &["i"])],
        cases_under("i", &["plain", "zstd", "split"]),
    );
}

#[test]
fn mcap_layouts() {
    let names = [
        "inorder-unchunked-idx_none",
        "reversed-lz4-one-idx_none",
        "shuffled-zstd-tiny-idx_none-nostats-nooffsets-nochannels",
        "actual_first-none-one-idx_all",
        "inorder-zstd-small-idx_attachment_metadata",
    ];
    let cases = names
        .iter()
        .map(|n| case(n, &format!("l/{n}.mcap")))
        .collect();
    python_group(
        "layouts",
        &["mcap", "rosbags", "numpy"],
        &[("layouts.py", &["l"])],
        cases,
    );
}

#[test]
fn export_shapes() {
    python_group(
        "export_shapes",
        &["rosbags", "numpy"],
        &[("export_shapes.py", &["shapes"])],
        vec![case("shapes", "shapes")],
    );
}
