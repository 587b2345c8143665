//! Running `puma-record` in a temporary directory of its own (ripgrep's
//! `rgtest!` idea: every test gets one), and waiting for it or signalling it.

use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

/// A temporary directory to run `puma-record` in (ripgrep's `rgtest!` idea:
/// every test gets its own).
pub struct Dir {
    tmp: tempfile::TempDir,
}

/// What one run of `puma-record` did.
pub struct Run {
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    pub fn from(o: Output) -> Run {
        Run {
            status: o.status,
            stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        }
    }

    pub fn code(&self) -> Option<i32> {
        self.status.code()
    }

    /// Panics with the run's output unless it exited 0.
    pub fn ok(self) -> Run {
        assert!(
            self.status.success(),
            "puma-record failed ({}):\nstdout:\n{}\nstderr:\n{}",
            self.status,
            self.stdout,
            self.stderr
        );
        self
    }
}

impl Dir {
    pub fn new() -> Dir {
        Dir {
            tmp: tempfile::Builder::new()
                .prefix("pumalab-record-test-")
                .tempdir()
                .expect("creating a temp dir"),
        }
    }

    pub fn path(&self, name: &str) -> PathBuf {
        self.tmp.path().join(name)
    }

    pub fn command(&self, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_puma-record"));
        c.args(args)
            .current_dir(self.tmp.path())
            .stdin(Stdio::null());
        c
    }

    /// Runs `puma-record ARGS` in this directory and waits for it.
    pub fn record(&self, args: &[&str]) -> Run {
        Run::from(self.command(args).output().expect("running puma-record"))
    }

    /// Starts `puma-record ARGS` in this directory.
    pub fn spawn(&self, args: &[&str]) -> Child {
        self.command(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting puma-record")
    }

    /// File names in `sub` (relative to this directory), sorted.
    pub fn entries(&self, sub: &str) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path(sub))
            .expect("listing the test dir")
            .map(|e| {
                e.expect("reading a dir entry")
                    .file_name()
                    .to_string_lossy()
                    .into_owned()
            })
            .collect();
        names.sort();
        names
    }

    pub fn read(&self, name: &str) -> Vec<u8> {
        std::fs::read(self.path(name)).unwrap_or_else(|e| panic!("reading {name}: {e}"))
    }
}

/// Waits up to `limit` for `child`; kills it and panics past that.
pub fn wait_with_timeout(mut child: Child, limit: Duration) -> Run {
    let t0 = Instant::now();
    loop {
        if child.try_wait().expect("waiting for puma-record").is_some() {
            return Run::from(child.wait_with_output().expect("collecting output"));
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let r = Run::from(child.wait_with_output().expect("collecting output"));
            panic!(
                "puma-record still running after {limit:?}; stderr:\n{}",
                r.stderr
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits up to `limit` for the temporary file of `target` (`TARGET.XXXXXX.partial`)
/// to hold at least `bytes`; returns its name.
pub fn wait_for_partial(d: &Dir, target: &str, bytes: u64, limit: Duration) -> String {
    let t0 = Instant::now();
    loop {
        let found = d
            .entries(".")
            .into_iter()
            .find(|n| n.starts_with(&format!("{target}.")) && n.ends_with(".partial"));
        if let Some(name) = found {
            if std::fs::metadata(d.path(&name))
                .map(|m| m.len())
                .unwrap_or(0)
                >= bytes
            {
                return name;
            }
        }
        assert!(
            t0.elapsed() < limit,
            "no {target}.XXXXXX.partial of {bytes} bytes after {limit:?}: {:?}",
            d.entries(".")
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Sends `signal` (a name: INT, TERM) to `child`.
pub fn send_signal(child: &Child, signal: &str) {
    let st = Command::new("kill")
        .args(["-s", signal, &child.id().to_string()])
        .status()
        .expect("running kill");
    assert!(st.success(), "kill -s {signal} failed");
}
