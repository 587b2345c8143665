//! Golden outputs: what `puma-analyze` writes for a fixed set of logs,
//! compared byte for byte with the files under `tests/golden/`, so that a
//! refactor that changes any output (a number, a warning, a column, a
//! byte of a converted MCAP) fails here, naming the case and the file.
//!
//! The logs:
//! - `builtin/`: every built-in scenario (`puma-record --all`) recorded
//!   with the default [`RecordOptions`] (start stamp 0, what
//!   `puma-record --start-time 0` writes), so the recorder is covered too;
//! - the bags the Python scripts of `tests/py/` write (one group each:
//!   rosbag2 MCAP and sqlite3 bags and bare files, rosbag2's compression,
//!   ROS 1 bags, service events, another arm, foreign robots, MCAP
//!   layouts). Their bags are byte-identical from run to run (checked:
//!   every script generated twice, compared with `cmp`). They follow
//!   `tests/support/python.rs`: skipped with one line without the
//!   packages, required under CI.
//!
//! Each case (one log) runs `analyze --json`, `export --json` (Parquet and
//! CSV) and `convert --json`. Its golden directory
//! `tests/golden/GROUP/CASE/` holds:
//! - `digests.txt`: every output, one line each, `NAME BYTES SHA256`;
//! - the text outputs themselves, for a readable diff: each command's
//!   stdout (`analyze.json`, `export-parquet.json`, `export-csv.json`,
//!   `convert.json`), `status.txt` (each command's exit status and stderr),
//!   each export's `manifest.json`, and the CSV tables of at most
//!   [`TEXT_MAX_BYTES`];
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

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::{Scenario, BUILTIN_SCENARIOS};

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden");
const PY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py");

/// CSV tables up to this size (bytes) are stored whole; larger ones as
/// their digest.
const TEXT_MAX_BYTES: usize = 16 * 1024;

/// Differences shown at most per group (the rest are counted).
const SHOW_MAX: usize = 20;

/// Whether this run rewrites the golden files (`PUMALAB_BLESS=1`).
fn blessing() -> bool {
    std::env::var("PUMALAB_BLESS").is_ok_and(|v| v == "1")
}

/// One log: its case name, its path relative to the scratch directory and
/// the flags every command gets after the log (`--msg-path DIR`).
struct Case {
    name: String,
    input: String,
    flags: Vec<String>,
}

fn case(name: &str, input: &str) -> Case {
    Case {
        name: name.into(),
        input: input.into(),
        flags: Vec::new(),
    }
}

/// A case's outputs: name (`/`-separated, relative) -> bytes.
type Outputs = BTreeMap<String, Vec<u8>>;

/// The commands of a case: (name of its stdout file, arguments).
fn commands(c: &Case) -> Vec<(&'static str, Vec<String>)> {
    let with = |args: &[&str]| -> Vec<String> {
        let mut v = vec![args[0].to_string(), c.input.clone()];
        v.extend(args[1..].iter().map(|a| a.to_string()));
        v.extend(c.flags.iter().cloned());
        v
    };
    vec![
        ("analyze", with(&["analyze", "--json"])),
        (
            "export-parquet",
            with(&["export", "-o", "out/parquet", "--json"]),
        ),
        (
            "export-csv",
            with(&["export", "-o", "out/csv", "--format", "csv", "--json"]),
        ),
        (
            "convert",
            with(&["convert", "-o", "out/convert.mcap", "--json"]),
        ),
    ]
}

/// `text` with `work`'s absolute path (as given and canonical) as `$WORK`.
fn normalise(bytes: &[u8], work: &Path) -> Vec<u8> {
    let mut text = String::from_utf8_lossy(bytes).into_owned();
    let canonical = work.canonicalize().unwrap_or_else(|_| work.to_path_buf());
    for p in [canonical, work.to_path_buf()] {
        text = text.replace(&p.display().to_string(), "$WORK");
    }
    text.into_bytes()
}

/// Runs the case's commands in `work` and gathers what they wrote.
fn run_case(work: &Path, c: &Case) -> Outputs {
    let out = work.join("out");
    if out.exists() {
        std::fs::remove_dir_all(&out).expect("clear out/");
    }
    std::fs::create_dir(&out).expect("create out/");
    let mut outputs = Outputs::new();
    let mut status = String::new();
    for (name, args) in commands(c) {
        let o = Command::new(BIN)
            .current_dir(work)
            .args(&args)
            .output()
            .expect("run puma-analyze");
        let code = o.status.code().map_or("killed".into(), |c| c.to_string());
        status.push_str(&format!("$ puma-analyze {}\nexit {code}\n", args.join(" ")));
        status.push_str(&String::from_utf8_lossy(&normalise(&o.stderr, work)));
        outputs.insert(format!("{name}.json"), normalise(&o.stdout, work));
    }
    outputs.insert("status.txt".into(), status.into_bytes());
    gather(&out, &out, &mut outputs);
    outputs
}

/// Every file under `dir`, by its path relative to `root`.
fn gather(root: &Path, dir: &Path, outputs: &mut Outputs) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read out/")
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            gather(root, &p, outputs);
        } else {
            let rel = p.strip_prefix(root).expect("under out/");
            let name = rel.to_string_lossy().replace('\\', "/");
            outputs.insert(name, std::fs::read(&p).expect("read output"));
        }
    }
}

/// Whether an output is kept whole in the golden directory.
fn stored_as_text(name: &str, bytes: &[u8]) -> bool {
    name.ends_with(".json")
        || name == "status.txt"
        || (name.ends_with(".csv") && bytes.len() <= TEXT_MAX_BYTES)
}

fn sha256_hex(bytes: &[u8]) -> String {
    hmac_sha256::Hash::hash(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `digests.txt`: `NAME BYTES SHA256` per output, in name order.
fn digests(outputs: &Outputs) -> String {
    outputs
        .iter()
        .map(|(n, b)| format!("{n} {} {}\n", b.len(), sha256_hex(b)))
        .collect()
}

/// Rewrites `dir` with the case's outputs.
fn bless(dir: &Path, outputs: &Outputs) {
    if dir.exists() {
        std::fs::remove_dir_all(dir).expect("clear the golden case");
    }
    std::fs::create_dir_all(dir).expect("create the golden case");
    std::fs::write(dir.join("digests.txt"), digests(outputs)).expect("write digests.txt");
    for (name, bytes) in outputs {
        if stored_as_text(name, bytes) {
            let p = dir.join(name);
            std::fs::create_dir_all(p.parent().expect("parent")).expect("create dir");
            std::fs::write(&p, bytes).expect("write golden file");
        }
    }
}

/// The first line where `golden` and `now` differ, shown.
fn first_difference(golden: &str, now: &str) -> String {
    let (mut g, mut n) = (golden.lines(), now.lines());
    for line in 1.. {
        match (g.next(), n.next()) {
            (Some(a), Some(b)) if a == b => continue,
            (Some(a), Some(b)) => return format!("line {line}:\n  golden: {a}\n  now:    {b}"),
            (Some(a), None) => return format!("line {line}: missing now (golden: {a})"),
            (None, Some(b)) => return format!("line {line}: extra now: {b}"),
            (None, None) => break,
        }
    }
    "the same lines, different line endings".into()
}

/// What differs between the golden case in `dir` and `outputs`.
fn compare(label: &str, dir: &Path, outputs: &Outputs) -> Vec<String> {
    let Ok(index) = std::fs::read_to_string(dir.join("digests.txt")) else {
        return vec![format!(
            "{label}: no golden outputs ({}/digests.txt)",
            dir.display()
        )];
    };
    let mut golden: BTreeMap<&str, (&str, &str)> = BTreeMap::new();
    for line in index.lines() {
        let mut f = line.rsplitn(3, ' ');
        let (Some(sha), Some(len), Some(name)) = (f.next(), f.next(), f.next()) else {
            return vec![format!("{label}/digests.txt: bad line {line:?}")];
        };
        golden.insert(name, (len, sha));
    }
    let mut problems = Vec::new();
    for (name, bytes) in outputs {
        let Some((len, sha)) = golden.get(name.as_str()) else {
            problems.push(format!(
                "{label}/{name}: new output, not in the golden files"
            ));
            continue;
        };
        let (now_len, now_sha) = (bytes.len().to_string(), sha256_hex(bytes));
        if (len, sha) == (&now_len.as_str(), &now_sha.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(dir.join(name)).ok();
        match (text, std::str::from_utf8(bytes)) {
            (Some(g), Ok(n)) => problems.push(format!(
                "{label}/{name} differs at {}",
                first_difference(&g, n)
            )),
            _ => problems.push(format!(
                "{label}/{name} differs: golden {len} bytes sha256 {sha}, now {now_len} bytes sha256 {now_sha}"
            )),
        }
    }
    for name in golden.keys().filter(|n| !outputs.contains_key(**n)) {
        problems.push(format!(
            "{label}/{name}: in the golden files, not written now"
        ));
    }
    problems
}

/// Runs every case of `group` (logs under `work`) and compares it with
/// the golden files, or rewrites them under `PUMALAB_BLESS=1`.
fn check_group(group: &str, work: &Path, cases: &[Case]) {
    let group_dir = Path::new(GOLDEN).join(group);
    let mut problems = Vec::new();
    for c in cases {
        let label = format!("{group}/{}", c.name);
        let dir = group_dir.join(&c.name);
        let outputs = run_case(work, c);
        if blessing() {
            let again = run_case(work, c);
            let flaky: Vec<&String> = outputs
                .keys()
                .chain(again.keys())
                .filter(|k| outputs.get(*k) != again.get(*k))
                .collect();
            assert!(
                flaky.is_empty(),
                "{label}: not deterministic (two runs differ in {flaky:?}); not blessed"
            );
            bless(&dir, &outputs);
        } else {
            problems.extend(compare(&label, &dir, &outputs));
        }
    }
    if blessing() {
        let keep: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
        for e in std::fs::read_dir(&group_dir).expect("golden group dir") {
            let e = e.expect("dir entry");
            if !keep.contains(&e.file_name().to_string_lossy().as_ref()) {
                std::fs::remove_dir_all(e.path()).expect("remove a stale golden case");
            }
        }
        return;
    }
    if !problems.is_empty() {
        let shown = problems.len().min(SHOW_MAX);
        panic!(
            "{} output(s) differ from tests/golden/{group} (if the change is intended: \
             PUMALAB_BLESS=1 cargo test -p puma-analyze --test golden):\n{}{}",
            problems.len(),
            problems[..shown].join("\n"),
            if problems.len() > shown {
                format!("\n... and {} more", problems.len() - shown)
            } else {
                String::new()
            }
        );
    }
}

/// Runs `tests/py/SCRIPT ARGS` in `work`; panics with its stderr if it fails.
fn py(work: &Path, script: &str, args: &[&str]) {
    let o = python::command()
        .current_dir(work)
        .arg(Path::new(PY).join(script))
        .args(args)
        .output()
        .expect("run python");
    assert!(
        o.status.success(),
        "{script} {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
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

#[test]
fn service_events() {
    python_group(
        "service_events",
        &["rosbags", "mcap", "numpy"],
        &[("service_events.py", &["services.mcap", "expected.json"])],
        vec![case("services", "services.mcap")],
    );
}

#[test]
fn another_arm() {
    python_group(
        "any_arm",
        &["rosbags", "numpy"],
        &[("any_arm_bag.py", &["ur5e", "-"])],
        vec![case("ur5e", "ur5e")],
    );
}

#[test]
fn foreign_robots() {
    python_group(
        "foreign",
        &["rosbags", "numpy"],
        &[
            ("foreign_sinusoids.py", &["sinusoids"]),
            ("foreign_periodic.py", &["periodic"]),
            ("foreign_two_states.py", &["two_states"]),
        ],
        cases_under(".", &["sinusoids", "periodic", "two_states"]),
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
