//! The one policy for the tests that run Python (the interop checks against
//! `mcap`, `mcap-ros2-support`, `rosbags` and the rest of
//! `.ci/requirements.txt`), shared by every test file of both crates that
//! runs Python (`#[path]`-included):
//!
//! - **required** under CI (`CI` set) or with `PUMALAB_REQUIRE_PY=1`
//!   (`.ci/run` sets it): a missing package fails the test, naming it;
//! - **skipped** elsewhere: a check whose packages are missing returns early
//!   and prints one line on the terminal (past the test harness's capture)
//!   naming the test, the missing packages and the command that installs
//!   them.
//!
//! `PYTHON` names the interpreter (default `python3`).

#![allow(dead_code)] // each test file uses its own part

use std::collections::HashMap;
use std::io::Write as _;
use std::process::Command;
use std::sync::{Mutex, OnceLock};

/// How the packages are installed, said in every skip and failure.
pub const INSTALL: &str = "python3 -m pip install -r .ci/requirements.txt";

/// The pip package that provides an import name.
fn pip_name(module: &str) -> &str {
    match module {
        "mcap_ros2" => "mcap-ros2-support",
        "mcap_ros1" => "mcap-ros1-support",
        "yaml" => "PyYAML",
        "roboticstoolbox" => "roboticstoolbox-python",
        m if m.starts_with("rosidl_adapter") => "ros-jazzy-rosidl-adapter",
        m => m.split('.').next().unwrap_or(m),
    }
}

/// The interpreter the checks run (`PYTHON`, default `python3`).
pub fn exe() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// A command running the interpreter.
pub fn command() -> Command {
    Command::new(exe())
}

/// Whether the Python checks must run (CI, or `PUMALAB_REQUIRE_PY=1`).
pub fn required() -> bool {
    std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false" && v != "0")
        || std::env::var("PUMALAB_REQUIRE_PY").is_ok_and(|v| v == "1")
}

/// What keeps `modules` from importing: `None` when they all import, else
/// the missing pip packages (or why the interpreter does not run). Probed
/// once per set of modules and test binary.
pub fn missing(modules: &[&str]) -> Option<String> {
    static PROBES: OnceLock<Mutex<HashMap<Vec<String>, Option<String>>>> = OnceLock::new();
    let key: Vec<String> = modules.iter().map(|m| m.to_string()).collect();
    let probes = PROBES.get_or_init(Default::default);
    if let Some(known) = probes.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return known.clone();
    }
    let script = "import importlib, sys\n\
                  for m in sys.argv[1:]:\n    \
                      try:\n        importlib.import_module(m)\n    \
                      except Exception:\n        print(m)\n";
    let probe = command().arg("-c").arg(script).args(modules).output();
    let result = match probe {
        Ok(o) if o.status.success() => {
            let stdout = String::from_utf8_lossy(&o.stdout);
            let lacking: Vec<&str> = stdout.lines().map(|m| pip_name(m.trim())).collect();
            (!lacking.is_empty()).then(|| format!("{} lacks {}", exe(), lacking.join(", ")))
        }
        Ok(o) => Some(format!(
            "{} failed: {}",
            exe(),
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Err(e) => Some(format!("cannot run {}: {e}", exe())),
    };
    probes
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, result.clone());
    result
}

/// Whether the calling test can run its Python check with `modules`
/// importable. When they are not: under CI it panics naming what is
/// missing; elsewhere it prints the one skip line and returns false.
pub fn ready(modules: &[&str]) -> bool {
    let Some(problem) = missing(modules) else {
        return true;
    };
    let test = std::thread::current()
        .name()
        .unwrap_or("a Python check")
        .to_owned();
    if required() {
        panic!("{test} needs Python packages: {problem}; install them with `{INSTALL}`");
    }
    // Once per test, written to the process's stderr directly, so that the
    // harness's capture of passing tests does not hide it.
    static SAID: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut said = SAID.lock().unwrap_or_else(|e| e.into_inner());
    if said.contains(&test) {
        return false;
    }
    said.push(test.clone());
    let _ = writeln!(
        std::io::stderr().lock(),
        "SKIPPED {test}: {problem}; `{INSTALL}` enables it (required under CI)"
    );
    false
}
