//! SIGINT and SIGTERM stop every command that writes cleanly: `export`,
//! `convert`, `recover`, `figures`, `report` and `sweep` are started on a
//! long recording (or a long grid), signalled once they have started
//! writing (a `.partial` file appeared) or reading, and must exit 130 or
//! 143 (not killed by the signal) with one line on stderr saying what was
//! not written, no `.partial` file anywhere in the output directory, and
//! the older output there byte for byte as it was.
//!
//! Also: `export` and `analyze DIR` draw no progress bar into a pipe.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
/// Seconds of the long recording: long enough that export and convert
/// take well over a second in a test build.
const LONG_S: u32 = 600;
const OLDER: &[u8] = b"an older output, to be left as it was\n";

/// The long recording, made once for every test of this file.
fn long_log() -> &'static Path {
    static LOG: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    &LOG.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let s = Scenario::load("proj1", &[format!("duration={LONG_S}")]).unwrap();
        let path = dir.path().join("long.mcap");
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
        (dir, path)
    })
    .1
}

/// Every file under `dir`, relative, sorted.
fn tree(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        let Ok(rd) = std::fs::read_dir(dir) else {
            return;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().display().to_string());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

fn partials(dir: &Path) -> Vec<String> {
    tree(dir)
        .into_iter()
        .filter(|f| f.contains(".partial"))
        .collect()
}

/// Waits until a `.partial` file is under `dir` (or `limit` passes).
fn wait_for_partial(child: &mut Child, dir: &Path, limit: Duration) {
    let t0 = Instant::now();
    while partials(dir).is_empty() {
        if let Ok(Some(st)) = child.try_wait() {
            panic!("the command ended ({st}) before writing a .partial file");
        }
        assert!(
            t0.elapsed() < limit,
            "no .partial file in {}",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(child: &Child, sig: &str) {
    let st = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .expect("running kill");
    assert!(st.success());
}

/// Sends `sig` once `ready` says the command is writing, then checks the
/// exit code, the one line, the directory and the older file.
fn stopped(args: &[&str], out: &Path, older: &Path, sig: &str, ready: impl FnOnce(&mut Child)) {
    std::fs::create_dir_all(older.parent().unwrap()).unwrap();
    std::fs::write(older, OLDER).unwrap();
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    ready(&mut child);
    let sent = Instant::now();
    signal(&child, sig);
    let o: Output = child.wait_with_output().unwrap();
    let took = sent.elapsed();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let want = if sig == "INT" { 130 } else { 143 };
    assert_eq!(
        o.status.code(),
        Some(want),
        "{args:?}: {} after SIG{sig}; stderr:\n{stderr}",
        o.status
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: stderr:\n{stderr}");
    assert!(
        lines[0].starts_with(&format!("puma-analyze: stopped by SIG{sig}: "))
            && lines[0].contains(" not written"),
        "{args:?}: {}",
        lines[0]
    );
    assert_eq!(partials(out), Vec::<String>::new(), "{args:?}: left behind");
    assert_eq!(
        std::fs::read(older).unwrap(),
        OLDER,
        "{args:?}: {}",
        older.display()
    );
    println!(
        "{args:?}: SIG{sig} -> exit {want} in {took:?}: {}",
        lines[0]
    );
}

#[test]
fn export_stops_cleanly_on_sigint_and_sigterm() {
    let log = long_log().to_str().unwrap();
    for sig in ["INT", "TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("tables");
        let older = out.join("joint_states.parquet");
        let args = ["export", log, "-o", out.to_str().unwrap(), "--force"];
        stopped(&args, &out, &older, sig, |c| {
            wait_for_partial(c, &out, Duration::from_secs(60));
            std::thread::sleep(Duration::from_millis(200));
            assert!(partials(&out).len() > 1, "{:?}", tree(&out));
        });
        // The older file is the only file.
        assert_eq!(tree(&out), ["joint_states.parquet"]);
    }
}

#[test]
fn convert_and_recover_stop_cleanly() {
    let log = long_log().to_str().unwrap();
    for (cmd, sig) in [("convert", "INT"), ("convert", "TERM"), ("recover", "INT")] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let older = out.join("out.mcap");
        let args = [cmd, log, "-o", older.to_str().unwrap(), "--force"];
        stopped(&args, &out, &older, sig, |c| {
            wait_for_partial(c, &out, Duration::from_secs(60));
            std::thread::sleep(Duration::from_millis(100));
        });
        assert_eq!(tree(&out), ["out.mcap"]);
    }
}

#[test]
fn figures_report_and_sweep_stop_cleanly() {
    let log = long_log().to_str().unwrap();
    // figures: signalled while it reads the run, before any figure.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("figs");
    let older = out.join("CAPTIONS.md");
    let args = ["figures", log, "-o", out.to_str().unwrap()];
    stopped(&args, &out, &older, "INT", |_| {
        std::thread::sleep(Duration::from_millis(300))
    });
    assert_eq!(tree(&out), ["CAPTIONS.md"]);

    // report: signalled while it records the built-in runs.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let older = out.join("REPORT.md");
    let args = [
        "report",
        "-o",
        out.to_str().unwrap(),
        "--start-time",
        "1700000000",
    ];
    stopped(&args, &out, &older, "TERM", |c| {
        wait_for_partial(c, &out, Duration::from_secs(60))
    });
    assert!(
        !tree(&out).iter().any(|f| f.contains("figures/")),
        "{:?}",
        tree(&out)
    );

    // sweep: signalled while it records the grid.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let older = out.join("SWEEP.md");
    let args = [
        "sweep",
        "proj1",
        "--grid",
        "duration=300,301,302,303",
        "-o",
        out.to_str().unwrap(),
        "--force",
    ];
    stopped(&args, &out, &older, "INT", |c| {
        wait_for_partial(c, &out, Duration::from_secs(60))
    });
    assert_eq!(tree(&out), ["SWEEP.md"]);
}

/// A piped stderr gets no bar: only the lines the commands print.
#[test]
fn no_progress_bar_into_a_pipe() {
    let log = long_log();
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("export")
        .arg(log)
        .arg("-o")
        .arg(dir.path().join("t"))
        .args(["--topic", "/joint_states"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].ends_with("rows from /joint_states"), "{stderr}");
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}'),
        "{stderr:?}"
    );

    // analyze DIR (two runs) and analyze of one log.
    let runs = tempfile::tempdir().unwrap();
    for name in ["a.mcap", "b.mcap"] {
        std::fs::copy(log, runs.path().join(name)).unwrap();
    }
    for path in [runs.path(), log] {
        let o = Command::new(BIN).arg("analyze").arg(path).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
