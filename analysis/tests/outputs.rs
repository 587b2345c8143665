//! What every output of `puma-analyze` looks like on disk: the mode of each
//! kind of file (recordings, REPORT.md, analysis.json, CAPTIONS.md, PNGs,
//! export tables, `--table`, sweep outputs, recovered logs) follows the
//! umask like any file the user creates, nothing `.partial` is left behind,
//! and a full file system (a 2 MB tmpfs in a private mount namespace) fails
//! every command with exit 1, the file's path and the OS error said once.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
const START: &str = "1700000000";

fn text(o: &Output) -> String {
    format!(
        "--- stdout\n{}\n--- stderr\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `puma-analyze ARGS` under `umask`.
fn run_with_umask(umask: u32, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("umask {umask:03o} && exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args)
        .output()
        .expect("running puma-analyze under sh")
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("listing an output directory") {
        let p = e.expect("a directory entry").path();
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

#[cfg(unix)]
#[test]
fn every_output_kind_has_the_mode_the_umask_gives() {
    use std::os::unix::fs::PermissionsExt;
    for umask in [0o022, 0o027, 0o077] {
        let tmp = tempfile::tempdir().unwrap();
        let d = |p: &str| tmp.path().join(p).display().to_string();
        let run = |args: &[&str]| {
            let o = run_with_umask(umask, args);
            assert!(o.status.success(), "{args:?}:\n{}", text(&o));
        };
        // Recordings, figures, CAPTIONS.md, REPORT.md, analysis.json, the manifest.
        run(&["report", "-o", &d("report"), "--start-time", START, "-q"]);
        let rec = d("report/runs/proj2_tuned.mcap");
        run(&[
            "export",
            &rec,
            "-o",
            &d("parquet"),
            "--format",
            "parquet",
            "-q",
        ]);
        run(&["export", &rec, "-o", &d("csv"), "--format", "csv", "-q"]);
        run(&["figures", &rec, "-o", &d("figures"), "-q"]);
        run(&["recover", &rec, "-o", &d("recovered.mcap"), "-q"]);
        run(&[
            "analyze",
            &d("report/runs"),
            "--table",
            &d("tables/t.parquet"),
            "-q",
        ]);
        run(&[
            "analyze",
            &d("report/runs"),
            "--table",
            &d("tables/t.csv"),
            "-q",
        ]);
        run(&[
            "sweep",
            "proj1",
            "--grid",
            "kp_scale=0.5,1",
            "-o",
            &d("sweep"),
            "-q",
        ]);

        let mut files = Vec::new();
        files_under(tmp.path(), &mut files);
        let want = 0o666 & !umask;
        let mut kinds = std::collections::BTreeSet::new();
        for f in &files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            assert!(!name.contains(".partial"), "left behind: {}", f.display());
            let mode = std::fs::metadata(f).unwrap().permissions().mode() & 0o777;
            assert_eq!(
                mode,
                want,
                "umask {umask:03o}: {} is {mode:03o}",
                f.display()
            );
            kinds.insert(match name.rsplit_once('.') {
                Some((_, ext)) => ext.to_owned(),
                None => name.clone(),
            });
        }
        for kind in [
            "mcap",
            "png",
            "md",
            "json",
            "parquet",
            "csv",
            "pumalab-report",
        ] {
            assert!(kinds.contains(kind), "no .{kind} output checked: {kinds:?}");
        }
        for f in [
            "report/REPORT.md",
            "report/analysis.json",
            "report/figures/CAPTIONS.md",
            "sweep/SWEEP.md",
            "sweep/sweep.parquet",
        ] {
            assert!(tmp.path().join(f).is_file(), "{f} not written");
        }
    }
}

/// Runs `puma-analyze ARGS` (`@FULL` in an argument stands for a fresh 2 MB
/// tmpfs) in a private mount namespace; `None` when this machine lets no
/// user mount one (`unshare` missing or user namespaces off).
fn on_full_disk(args: &[&str]) -> Option<Output> {
    let full = tempfile::tempdir().unwrap();
    let args: Vec<String> = args
        .iter()
        .map(|a| a.replace("@FULL", &full.path().display().to_string()))
        .collect();
    let o = Command::new("unshare")
        .args(["--user", "--map-root-user", "--mount", "sh", "-c"])
        .arg("mount -t tmpfs -o size=2m tmpfs \"$0\" || exit 99; shift; \"$@\"; rc=$?; ls -A \"$0\" | grep -q partial && exit 98; exit $rc")
        .arg(full.path())
        .arg("--")
        .arg(BIN)
        .args(&args)
        .output()
        .ok()?;
    (o.status.code() != Some(99)).then_some(o)
}

#[test]
fn a_full_disk_fails_each_command_with_the_path_and_the_os_error_once() {
    let src = tempfile::tempdir().unwrap();
    let input = src.path().join("runs");
    let o = Command::new(BIN)
        .args(["report", "-o"])
        .arg(src.path())
        .args(["--start-time", START, "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let rec = input.join("proj2_tuned.mcap").display().to_string();
    let runs = input.display().to_string();
    let cases: [(&[&str], &str); 6] = [
        (
            &["report", "-o", "@FULL/report", "--start-time", START, "-q"],
            "@FULL/report/runs/",
        ),
        (
            &[
                "sweep",
                "proj1",
                "--grid",
                "kp_scale=0.5,1,2",
                "-o",
                "@FULL/sweep",
                "-q",
            ],
            "@FULL/sweep/runs/",
        ),
        (
            &["export", &rec, "-o", "@FULL/t", "--format", "csv", "-q"],
            "@FULL/t/",
        ),
        (
            &["recover", &rec, "-o", "@FULL/r.mcap", "-q"],
            "@FULL/r.mcap",
        ),
        (&["figures", &rec, "-o", "@FULL/f", "-q"], "@FULL/f/"),
        (
            &["report", "--runs", &runs, "-o", "@FULL/rep", "-q"],
            "@FULL/rep/",
        ),
    ];
    for (args, names) in cases {
        let Some(o) = on_full_disk(args) else {
            use std::io::Write as _;
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED a_full_disk_fails_each_command...: no user may mount a tmpfs here (unshare --user --map-root-user --mount)"
            );
            return;
        };
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{args:?}: a partial file left, or not exit 1:\n{}",
            text(&o)
        );
        let os = "No space left on device (os error 28)";
        assert_eq!(
            stderr.matches(os).count(),
            1,
            "{args:?}: the OS error once:\n{stderr}"
        );
        let dir = names.split("@FULL").nth(1).unwrap();
        assert!(
            stderr.contains(dir),
            "{args:?}: names no file under {dir}:\n{stderr}"
        );
        assert!(
            !stderr.contains("I/O error from writing"),
            "{args:?}:\n{stderr}"
        );
    }
}

/// A reader that closes stdout early (`| head`) ends the command quietly,
/// with exit 0 and no panic, and costs no file output.
#[test]
fn a_reader_that_closes_stdout_early_ends_each_command_quietly() {
    use std::process::Stdio;
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .args(["report", "-o"])
        .arg(tmp.path())
        .args(["--start-time", START, "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let rec = tmp.path().join("runs/proj1.mcap").display().to_string();
    let table = tmp.path().join("t.parquet").display().to_string();
    let figs = tmp.path().join("f").display().to_string();
    let cases: [&[&str]; 5] = [
        &["analyze", &rec],
        &["analyze", &rec, "--json", "--table", &table],
        &["cat", &rec],
        &["figures", &rec, "-o", &figs, "--json"],
        &["info", &rec, "--json"],
    ];
    for args in cases {
        let mut child = Command::new(BIN)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is written
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(Path::new(&table).is_file(), "the table is written first");
}
