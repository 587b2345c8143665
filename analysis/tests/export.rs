//! `export`'s fast CDR path (values read straight from the bytes into the
//! column builders) against the generic path (every message decoded into a
//! value tree, then flattened), kept behind the hidden `--generic` switch:
//! on a pumalab recording of more than one batch and on a rosbags bag whose
//! messages change shape (joint names, lengths, a duplicated name, empty
//! arrays, byte blobs, nested labels, text, bools, non-finite floats,
//! messages that do not decode, a column first seen after the first batch),
//! both paths write the same files for Parquet and CSV: the same bytes, the
//! same frames read back (column names and order, dtypes, values, row
//! order), the same `--json` report and the same warnings. The generic
//! path runs on one thread and the fast path splits the topics over
//! workers (on a machine of more than one core), so this also checks that
//! the split changes nothing.

#[path = "../../tests/support/python.rs"]
mod python;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use polars::prelude::*;
use polars_io::prelude::*;
use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

/// What one export run gave: exit code, `--json` output, stderr, with the
/// output directory's name replaced by `OUT`.
#[derive(Debug, PartialEq)]
struct Run {
    code: Option<i32>,
    json: String,
    stderr: String,
}

fn export(input: &Path, out: &Path, format: &str, generic: bool) -> Run {
    let mut cmd = Command::new(BIN);
    cmd.arg("export")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(["--format", format, "--json"]);
    if generic {
        cmd.arg("--generic");
    }
    let o = cmd.output().expect("running puma-analyze export");
    let o_s = out.display().to_string();
    let clean = |b: &[u8]| String::from_utf8_lossy(b).replace(&o_s, "OUT");
    Run {
        code: o.status.code(),
        json: clean(&o.stdout),
        stderr: clean(&o.stderr),
    }
}

/// `dir/run.mcap`: `seconds` of proj2_tuned, recorded with `options`.
fn record(dir: &Path, seconds: u32, options: RecordOptions) -> PathBuf {
    let s = Scenario::load("proj2_tuned", &[format!("duration={seconds}")]).unwrap();
    let rec = dir.join("run.mcap");
    record_to_path(
        &s,
        &rec,
        options,
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    rec
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn read(path: &Path, format: &str) -> DataFrame {
    let file = std::fs::File::open(path).unwrap();
    match format {
        "parquet" => ParquetReader::new(file).finish().unwrap(),
        _ => CsvReadOptions::default()
            .with_has_header(true)
            .with_infer_schema_length(None)
            .into_reader_with_file_handle(file)
            .finish()
            .unwrap(),
    }
}

/// Exports `input` both ways in `format`; asserts the outputs are the same
/// and returns the fast path's directory with its frames.
fn both_ways(input: &Path, tmp: &Path, format: &str) -> (PathBuf, Vec<(String, DataFrame)>) {
    let generic = tmp.join(format!("generic-{format}"));
    let fast = tmp.join(format!("fast-{format}"));
    let g = export(input, &generic, format, true);
    let f = export(input, &fast, format, false);
    assert_eq!(g, f, "the --json report, warnings or exit code differ");
    let names = files(&generic);
    assert_eq!(names, files(&fast), "different files");
    assert!(!names.is_empty());
    let mut frames = Vec::new();
    for n in &names {
        let (a, b) = (generic.join(n), fast.join(n));
        let (fa, fb) = (read(&a, format), read(&b, format));
        assert_eq!(fa.schema(), fb.schema(), "{n}: columns or dtypes differ");
        assert_eq!(fa.height(), fb.height(), "{n}: rows differ");
        assert!(fa.equals_missing(&fb), "{n}: values differ");
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{n}: the files' bytes differ"
        );
        frames.push((n.clone(), fb));
    }
    (fast, frames)
}

#[test]
fn fast_path_exports_a_pumalab_recording_as_the_generic_path_does() {
    let tmp = tempfile::tempdir().unwrap();
    // 70 s at 1 kHz: 70 001 rows a topic, more than one batch.
    let rec = record(
        tmp.path(),
        70,
        RecordOptions::default().start_time_ns(1_700_000_000_000_000_000),
    );
    for format in ["parquet", "csv"] {
        let (_, frames) = both_ways(&rec, tmp.path(), format);
        let (_, js) = frames
            .iter()
            .find(|(n, _)| n.starts_with("joint_states."))
            .expect("a joint_states table");
        assert_eq!(js.height(), 70_001);
        let dtype = |c: &str| js.column(c).unwrap().dtype().clone();
        assert_eq!(dtype("t_s"), DataType::Float64);
        assert_eq!(dtype("position.q1"), DataType::Float64);
        assert_eq!(dtype("name.2"), DataType::String);
        if format == "parquet" {
            // CSV reads integers back as i64 whatever they were written from.
            assert_eq!(dtype("log_time_ns"), DataType::UInt64);
            assert_eq!(dtype("header.stamp.sec"), DataType::Int64);
            assert_eq!(dtype("header.stamp.nanosec"), DataType::UInt64);
        }
    }
}

#[test]
fn fast_path_exports_a_foreign_bag_of_changing_shapes_as_the_generic_path_does() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("shapes");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/export_shapes.py");
    let o = python::command().arg(script).arg(&bag).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for format in ["parquet", "csv"] {
        let (dir, frames) = both_ways(&bag, tmp.path(), format);
        let names: Vec<&str> = frames.iter().map(|(n, _)| n.as_str()).collect();
        let ext = format;
        for t in ["flag", "img", "js", "multi", "str", "tf"] {
            assert!(
                names.contains(&format!("{t}.{ext}").as_str()),
                "{t}: {names:?}"
            );
        }
        assert!(
            !dir.join(format!("bad.{ext}")).exists(),
            "no message of /bad decodes"
        );
        let frame = |t: &str| {
            &frames
                .iter()
                .find(|(n, _)| n == &format!("{t}.{ext}"))
                .unwrap()
                .1
        };
        let js = frame("js");
        assert_eq!(js.height(), 70_000);
        let cols: Vec<String> = js
            .get_column_names()
            .iter()
            .map(|c| c.to_string())
            .collect();
        for c in [
            "position.a",
            "position.b",
            "position.c",
            "velocity.c",
            "name.2",
        ] {
            assert!(cols.contains(&c.to_string()), "{c} not in {cols:?}");
        }
        assert!(
            !cols.iter().any(|c| c.ends_with(".d") || c == "name.3"),
            "a column first seen after the first batch is dropped: {cols:?}"
        );
        assert_eq!(
            frame("str").height(),
            630,
            "every 10th /str message is cut short"
        );
        assert!(frame("img")
            .get_column_names()
            .iter()
            .any(|c| c.as_str() == "data.len"));
        assert!(frame("multi")
            .get_column_names()
            .iter()
            .any(|c| c.as_str() == "layout.dim.1.label"));
    }
}

/// A table that cannot be put in place (a non-empty directory where the
/// file goes) stops the export with status 1 naming that file, whichever
/// worker thread owned its topic, and the others are not left waiting.
#[test]
fn a_table_that_cannot_be_renamed_into_place_fails_the_export_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let rec = record(tmp.path(), 2, RecordOptions::default());
    let out = tmp.path().join("out");
    let blocker = out.join("joint_states.parquet");
    std::fs::create_dir_all(&blocker).unwrap();
    std::fs::write(blocker.join("keep"), b"user data").unwrap();
    let o = Command::new(BIN)
        .arg("export")
        .arg(&rec)
        .arg("-o")
        .arg(&out)
        .arg("--force")
        .output()
        .expect("running puma-analyze export");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("{}: renaming into place", blocker.display())),
        "{stderr}"
    );
    assert_eq!(std::fs::read(blocker.join("keep")).unwrap(), b"user data");
    // No temporary file is left beside the tables.
    let partial: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".partial"))
        .collect();
    assert!(partial.is_empty(), "{partial:?}");
}
