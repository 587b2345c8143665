//! The Python package (`python/`), tested from the README's one test
//! command: this test builds its wheel with maturin in the profile this
//! suite was built in (`maturin build --profile dev`, into the same target
//! directory, so nothing but the extension itself is compiled again),
//! installs it into a temporary virtualenv that sees the interpreter's own
//! packages (pyarrow, polars, ray, dask, pyspark...), and runs the pytest
//! suite `python/tests/` there against the binaries of this build
//! (`PUMALAB_BIN_DIR`: `puma-record` makes the recordings, `puma-analyze`
//! gives the outputs each result is compared with).
//!
//! The policy is `tests/support/python.rs`': without maturin or pytest the
//! test is skipped with one line (required under CI); inside pytest each
//! engine's tests skip, or fail under `PUMALAB_REQUIRE_PY=1`, when the
//! engine is not installed.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "../../tests/support/python.rs"]
mod python;

/// The directory of this build's binaries (`target/debug`).
fn bin_dir() -> PathBuf {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_puma-analyze"));
    exe.parent().map(Path::to_path_buf).unwrap_or_default()
}

/// The workspace root.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// The cargo profile of the directory `bins` (`debug` is `dev`).
fn profile(bins: &Path) -> String {
    match bins.file_name().and_then(|n| n.to_str()) {
        Some("debug") | None => "dev".into(),
        Some(p) => p.into(),
    }
}

/// Runs `cmd`, panicking with its output when it fails.
fn run(what: &str, cmd: &mut Command) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run {cmd:?}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{what} failed ({}):\n--- stdout\n{stdout}\n--- stderr\n{stderr}",
        out.status
    );
    stdout
}

/// Builds `puma-record` when this suite did not (a test run of one crate).
fn ensure_recorder(bins: &Path) {
    if bins.join("puma-record").exists() {
        return;
    }
    let target = bins.parent().unwrap_or(bins);
    run(
        "cargo build --bin puma-record",
        Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
            .current_dir(root())
            .env("CARGO_TARGET_DIR", target)
            .args([
                "build",
                "-p",
                "pumalab",
                "--bin",
                "puma-record",
                "--profile",
            ])
            .arg(profile(bins)),
    );
}

#[test]
fn the_python_package_passes_its_tests() {
    if !python::ready(&["maturin", "pytest"]) {
        return;
    }
    let bins = bin_dir();
    ensure_recorder(&bins);
    let target = bins.parent().unwrap_or(&bins).to_path_buf();
    let tmp = tempfile::tempdir().expect("a temporary directory");
    let wheels = tmp.path().join("wheels");
    let t0 = std::time::Instant::now();
    run(
        "maturin build",
        python::command()
            .current_dir(root())
            .env("CARGO_TARGET_DIR", &target)
            .args(["-m", "maturin", "build", "--quiet", "--profile"])
            .arg(profile(&bins))
            .args(["-m", "python/Cargo.toml", "--interpreter"])
            .arg(python::exe())
            .arg("--out")
            .arg(&wheels),
    );
    let built = t0.elapsed();
    let wheel = std::fs::read_dir(&wheels)
        .expect("maturin's output directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "whl"))
        .expect("a wheel");
    let venv = tmp.path().join("venv");
    run(
        "python3 -m venv",
        python::command()
            .args(["-m", "venv", "--system-site-packages"])
            .arg(&venv),
    );
    let py = venv.join("bin").join("python");
    run(
        "pip install the wheel",
        Command::new(&py)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--no-deps",
                "--disable-pip-version-check",
            ])
            .arg(&wheel),
    );
    let t1 = std::time::Instant::now();
    // The tree is not written to: no bytecode, no pytest cache, temporary
    // files under `tmp`.
    let out = run(
        "pytest python/tests",
        // Not run from python/: its source package (without the built
        // extension) would shadow the installed one.
        Command::new(&py)
            .current_dir(tmp.path())
            .env("PUMALAB_BIN_DIR", &bins)
            .env(
                "PUMALAB_REQUIRE_PY",
                if python::required() { "1" } else { "0" },
            )
            .env("PYTHONDONTWRITEBYTECODE", "1")
            .env("PYSPARK_PYTHON", &py)
            .env("PYSPARK_DRIVER_PYTHON", &py)
            .args(["-m", "pytest", "-q", "-p", "no:cacheprovider", "-rs"])
            .arg("--basetemp")
            .arg(tmp.path().join("pytest"))
            .arg("--rootdir")
            .arg(root().join("python"))
            .arg(root().join("python").join("tests")),
    );
    eprintln!(
        "python package: wheel built in {:.0} s, pytest in {:.0} s\n{}",
        built.as_secs_f64(),
        t1.elapsed().as_secs_f64(),
        out.lines().last().unwrap_or_default()
    );
    assert!(
        !out.contains("SKIPPED") || !python::required(),
        "tests were skipped under CI:\n{out}"
    );
}
