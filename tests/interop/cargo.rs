//! Running cargo from a test, in the test's own profile: for the binaries
//! of other packages (`puma-analyze`), which `CARGO_BIN_EXE_*` does not
//! name, and for the dump of `pumalab::ros2`'s unit tests. Shared by
//! `tests/interop.rs` and `tests/record.rs`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The workspace root.
pub const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// `cargo SUBCOMMAND` with this test's profile (the directory the binaries
/// under test were built in names it; `debug` is the dev profile), then ARGS.
pub fn cargo(subcommand: &str, args: &[&str]) -> Command {
    let mut c = Command::new(option_env!("CARGO").unwrap_or("cargo"));
    c.arg(subcommand).current_dir(REPO).stdin(Stdio::null());
    let exe = Path::new(env!("CARGO_BIN_EXE_puma-record"));
    match exe
        .parent()
        .and_then(Path::file_name)
        .and_then(|n| n.to_str())
    {
        Some("debug") | None => {}
        Some("release") => {
            c.arg("--release");
        }
        Some(profile) => {
            c.args(["--profile", profile]);
        }
    }
    c.args(args);
    c
}

/// Builds the `puma-analyze` binary (a no-op when it is fresh, as under
/// `cargo test --workspace`) and returns its path.
pub fn puma_analyze() -> PathBuf {
    let o = cargo(
        "build",
        &[
            "-p",
            "puma-analyze",
            "--bin",
            "puma-analyze",
            "--message-format=json",
        ],
    )
    .output()
    .expect("running cargo build");
    assert!(
        o.status.success(),
        "cargo build -p puma-analyze failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let exe = String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .find_map(|m| {
            let is_bin =
                m["reason"] == "compiler-artifact" && m["target"]["name"] == "puma-analyze";
            m["executable"]
                .as_str()
                .filter(|_| is_bin)
                .map(PathBuf::from)
        });
    exe.expect("cargo reported no puma-analyze executable")
}
