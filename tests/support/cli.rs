//! Running `puma-analyze` from a test of the analysis crate: the exit
//! status and both outputs as text. Included with `#[path]` (each test
//! file is a crate of its own), like `python.rs`.

#![allow(dead_code)]

use std::process::Command;

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

/// What one run gave.
pub struct Run {
    /// Exit status (-1 when killed by a signal).
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `puma-analyze ARGS`.
pub fn run(args: &[&str]) -> Run {
    let out = Command::new(BIN)
        .args(args)
        .output()
        .expect("run puma-analyze");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
