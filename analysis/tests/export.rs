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
    let mut names = files(&generic);
    assert_eq!(names, files(&fast), "different files");
    // The manifest is the same, and is no table.
    let manifest = |d: &Path| std::fs::read(d.join("manifest.json")).unwrap();
    assert!(
        manifest(&generic) == manifest(&fast),
        "the manifests differ"
    );
    names.retain(|n| n != "manifest.json");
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

/// A 300-character topic.
fn long_topic() -> String {
    format!("/{}", "t".repeat(299))
}

/// `dir/names.mcap`: `std_msgs/msg/String` messages on topics with awkward
/// names, the `i`-th topic holding `i + 1` messages whose `data` is the
/// topic's name, so a table says which topic it holds.
fn awkward_bag(dir: &Path, topics: &[&str]) -> PathBuf {
    use std::collections::BTreeMap;
    let path = dir.join("names.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    let s = w
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data\n")
        .unwrap();
    let t0 = 1_700_000_000_000_000_000u64;
    let mut seq = 0;
    for (i, topic) in topics.iter().enumerate() {
        let id = w.add_channel(s, topic, "cdr", &BTreeMap::new()).unwrap();
        let mut data = vec![0, 1, 0, 0];
        data.extend_from_slice(&(topic.len() as u32 + 1).to_le_bytes());
        data.extend_from_slice(topic.as_bytes());
        data.push(0);
        for _ in 0..=i {
            seq += 1;
            let t = t0 + seq as u64 * 1_000_000;
            let h = mcap::records::MessageHeader {
                channel_id: id,
                sequence: seq,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&h, &data).unwrap();
        }
    }
    w.finish().unwrap();
    path
}

/// Exports `topics` (an [`awkward_bag`]) as CSV into `dir/out` with
/// `--json`; asserts exit 0 and that every topic has its own table, named
/// one-to-one ignoring case, holding its own rows, listed alike in the
/// `--json` output and in `manifest.json`. Returns the topic -> file map.
fn export_awkward(dir: &Path, topics: &[&str]) -> std::collections::BTreeMap<String, String> {
    let bag = awkward_bag(dir, topics);
    let out = dir.join("out");
    let o = Command::new(BIN)
        .arg("export")
        .arg(&bag)
        .arg("-o")
        .arg(&out)
        .args(["--format", "csv", "--json"])
        .output()
        .expect("running puma-analyze export");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let listed = json["files"].as_array().unwrap();
    assert_eq!(listed.len(), topics.len(), "{json:#}");
    let mut map = std::collections::BTreeMap::new();
    let mut lower = std::collections::BTreeSet::new();
    for f in listed {
        let topic = f["topic"].as_str().unwrap();
        let path = PathBuf::from(f["file"].as_str().unwrap());
        assert_eq!(path.parent(), Some(out.as_path()), "{}", path.display());
        let file = path.file_name().unwrap().to_str().unwrap();
        let i = topics.iter().position(|x| *x == topic).unwrap();
        assert_eq!(f["rows"], (i + 1) as u64, "{topic}");
        // The file holds its topic's rows.
        let df = read(&path, "csv");
        assert_eq!(df.height(), i + 1, "{file}");
        let data = df.column("data").unwrap().str().unwrap().get(0);
        assert_eq!(data, Some(topic), "{file} holds another topic's rows");
        assert!(
            lower.insert(file.to_lowercase()),
            "{file}: taken twice ignoring case"
        );
        assert!(
            file.len() + ".XXXXXX.partial".len() <= 255,
            "{file}: {} bytes",
            file.len()
        );
        map.insert(topic.to_string(), file.to_string());
    }
    for f in listed {
        assert_eq!(f["type"], "std_msgs/msg/String");
    }
    // The manifest says the same, naming each file relative to itself.
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["format"], "csv");
    assert_eq!(manifest["source"], bag.display().to_string());
    let tables = manifest["tables"].as_array().unwrap();
    assert_eq!(tables.len(), listed.len(), "{manifest:#}");
    for (t, f) in tables.iter().zip(listed) {
        assert_eq!(t["topic"], f["topic"]);
        assert_eq!(t["rows"], f["rows"]);
        assert_eq!(t["type"], f["type"]);
        let topic = t["topic"].as_str().unwrap();
        assert_eq!(t["file"].as_str(), Some(map[topic].as_str()));
    }
    let mut want: Vec<String> = map.values().cloned().collect();
    want.push("manifest.json".into());
    want.sort();
    assert_eq!(
        files(&out),
        want,
        "files other than the tables and the manifest"
    );
    map
}

/// `/a/b` and `/a_b` once both became `a_b.csv`: the second replaced the
/// first, and the summary listed both as written.
#[test]
fn topics_of_one_plain_name_get_one_table_each() {
    let tmp = tempfile::tempdir().unwrap();
    let map = export_awkward(tmp.path(), &["/a/b", "/a_b", "/c"]);
    assert_ne!(map["/a/b"], map["/a_b"]);
    // What collides with nothing keeps its plain name.
    assert_eq!(map["/c"], "c.csv");
}

/// `/a/B` and `/a/b` are one file on a case-insensitive file system.
#[test]
fn topics_that_differ_only_in_case_get_names_that_differ_ignoring_case() {
    let tmp = tempfile::tempdir().unwrap();
    let map = export_awkward(tmp.path(), &["/a/B", "/a/b"]);
    assert_ne!(map["/a/B"].to_lowercase(), map["/a/b"].to_lowercase());
}

/// A 300-character topic once failed the whole export with "File name too
/// long (os error 36)" after the other tables were written.
#[test]
fn a_topic_longer_than_a_file_name_gets_a_table_within_the_limit() {
    let tmp = tempfile::tempdir().unwrap();
    let long = long_topic();
    let map = export_awkward(tmp.path(), &["/a_b", &long]);
    assert_eq!(map["/a_b"], "a_b.csv");
    assert!(map[&long].starts_with("tttt"), "{}", map[&long]);
}

/// Every awkward name at once, `/../../up` staying inside `-o`; the names
/// are the same on every run (the second with `--force`), and a run
/// without it refuses to replace the tables or the manifest.
#[test]
fn awkward_topics_stay_inside_the_output_with_the_same_names_every_run() {
    let tmp = tempfile::tempdir().unwrap();
    let long = long_topic();
    let topics = ["/a/b", "/a_b", "/a/B", &long, "/../../up", "/manifest"];
    let first = export_awkward(tmp.path(), &topics);
    assert_eq!(first["/../../up"], "______up.csv");
    assert_eq!(first["/manifest"], "manifest.csv");
    // Nothing beside the output directory.
    assert_eq!(files(tmp.path()), ["names.mcap", "out"]);
    let bag = tmp.path().join("names.mcap");
    let out = tmp.path().join("out");
    let again = |force: bool| {
        let mut c = Command::new(BIN);
        c.arg("export")
            .arg(&bag)
            .arg("-o")
            .arg(&out)
            .args(["--format", "csv"]);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let o = again(false);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("exists; pass --force"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let before = std::fs::read(out.join("manifest.json")).unwrap();
    let o = again(true);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(out.join("manifest.json")).unwrap(), before);
}
