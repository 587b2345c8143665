//! Results must not depend on how a file is laid out. Python's `mcap`
//! writer (`py/layouts.py`) writes one set of joint messages, whose
//! tracking error is known in closed form, in every layout it can: zstd,
//! lz4 or no compression, chunked or not, chunks of a few messages or of
//! all, every index type on its own and none, with and without statistics,
//! summary offsets and the schemas and channels repeated in the summary,
//! and the messages in log-time order, all of one topic first (either
//! topic), in reverse and shuffled. On every layout `info --json`, `cat`
//! and `analyze --json` must give what they give on the canonical one (the
//! writer's defaults, in order): the same counts, the same messages in
//! log-time order, the same analysis to the last bit, and those numbers
//! must be the closed-form ones.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;
use std::sync::Mutex;

use puma_analyze::ingest::{Log, MessageFilter, ReadOptions};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

/// Writes every layout into `dir`; the manifest, `None` when Python's
/// packages are missing outside CI.
fn write_layouts(dir: &Path) -> Option<Value> {
    if !python::ready(&["mcap", "rosbags", "numpy"]) {
        return None;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/layouts.py");
    let out = python::command().arg(script).arg(dir).output().unwrap();
    assert!(
        out.status.success(),
        "layouts.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(serde_json::from_slice(&out.stdout).expect("manifest"))
}

struct Outcome {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str], path: &str) -> Outcome {
    let out = Command::new(BIN)
        .args(args)
        .arg(path)
        .output()
        .expect("running puma-analyze");
    Outcome {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// What the three commands say about one file.
struct Results {
    /// `info --json`: messages, then per topic its count.
    counts: (u64, BTreeMap<String, u64>),
    /// `cat`'s lines, sorted (the order is checked on its own).
    cat: Vec<String>,
    /// `analyze --json` without `source` and `name` (the file's).
    analysis: Value,
}

/// Runs the commands on `path`: the results and what is wrong with them
/// on their own (exit status, stderr, order), or only what is wrong.
fn results(path: &str) -> Result<(Results, Vec<String>), Vec<String>> {
    let mut problems = Vec::new();
    let mut check = |what: &str, o: &Outcome| {
        if o.code != 0 {
            problems.push(format!("{what}: exit status {}", o.code));
        }
        if !o.stderr.is_empty() {
            problems.push(format!("{what}: stderr: {}", o.stderr.trim()));
        }
    };
    let info = run(&["info", "--json"], path);
    check("info", &info);
    let cat = run(&["cat"], path);
    check("cat", &cat);
    let analyze = run(&["analyze", "--json"], path);
    check("analyze", &analyze);
    let info: Value = serde_json::from_str(&info.stdout).map_err(|e| vec![format!("info: {e}")])?;
    let counts = (
        info["messages"].as_u64().unwrap_or(0),
        info["topics"]
            .as_array()
            .into_iter()
            .flatten()
            .map(|t| {
                (
                    t["topic"].as_str().unwrap_or("").to_owned(),
                    t["count"].as_u64().unwrap_or(0),
                )
            })
            .collect(),
    );
    if info["partial"] != false || info["issues"] != Value::Array(Vec::new()) {
        problems.push(format!(
            "info: partial {}, issues {}",
            info["partial"], info["issues"]
        ));
    }
    let lines: Vec<String> = cat.stdout.lines().map(str::to_owned).collect();
    let times: Vec<u64> = lines
        .iter()
        .map(|l| {
            serde_json::from_str::<Value>(l).expect("NDJSON")["log_time"]
                .as_u64()
                .unwrap()
        })
        .collect();
    if let Some(w) = times.windows(2).position(|w| w[1] < w[0]) {
        problems.push(format!(
            "cat: not in log-time order: line {} has {}, line {} has {}",
            w + 1,
            times[w],
            w + 2,
            times[w + 1]
        ));
    }
    let mut sorted = lines;
    sorted.sort();
    let mut analysis: Value = serde_json::from_str(&analyze.stdout)
        .map_err(|e| vec![format!("analyze: {e}: {}", analyze.stderr)])?;
    let obj = analysis.as_object_mut().unwrap();
    obj.remove("source");
    obj.remove("name");
    let r = Results {
        counts,
        cat: sorted,
        analysis,
    };
    Ok((r, problems))
}

/// The differences between two JSON values, as paths.
fn diff(a: &Value, b: &Value, at: &str, out: &mut Vec<String>) {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys().filter(|k| !x.contains_key(*k))) {
                diff(
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                    &format!("{at}.{k}"),
                    out,
                );
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                diff(p, q, &format!("{at}[{i}]"), out);
            }
        }
        _ if a != b => out.push(format!("{at}: {a} here, {b} in the canonical layout")),
        _ => {}
    }
}

#[test]
fn every_layout_of_the_python_writer_gives_the_same_results() {
    let dir = tempfile::Builder::new()
        .prefix("layouts-")
        .tempdir()
        .unwrap();
    let Some(manifest) = write_layouts(dir.path()) else {
        return;
    };
    let layouts = manifest["layouts"].as_object().unwrap();
    let canonical = &layouts[manifest["canonical"].as_str().unwrap()];
    let want = match results(canonical["file"].as_str().unwrap()) {
        Ok((r, p)) if p.is_empty() => r,
        Ok((_, p)) | Err(p) => panic!("the canonical layout: {}", p.join("\n")),
    };

    // The canonical layout is right: the counts, and the closed form.
    let n = manifest["n"].as_u64().unwrap();
    let (actual, reference) = (
        manifest["actual"].as_str().unwrap(),
        manifest["reference"].as_str().unwrap(),
    );
    assert_eq!(want.counts.0, manifest["messages"].as_u64().unwrap());
    assert_eq!(
        want.counts.1,
        BTreeMap::from([(actual.to_owned(), n), (reference.to_owned(), n)])
    );
    assert_eq!(want.cat.len() as u64, 2 * n);
    let a = &want.analysis;
    assert_eq!(a["topics"]["actual"], actual);
    assert_eq!(a["topics"]["reference"], reference);
    assert_eq!(a["messages"], 2 * n);
    assert_eq!(a["warnings"], Value::Array(Vec::new()));
    let dt = 1.0 / manifest["rate"].as_f64().unwrap();
    for (joint, e) in manifest["expected"].as_object().unwrap() {
        let got = a["tracking"]["joint"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["name"] == joint.as_str())
            .unwrap_or_else(|| panic!("no joint {joint}"));
        let f = |k: &str| got[k].as_f64().unwrap();
        let close = |k: &str| {
            let (g, w) = (f(k), e[k].as_f64().unwrap());
            assert!(
                (g - w).abs() <= 1e-9 * w.abs(),
                "{joint} {k}: {g}, closed form {w}"
            );
        };
        close("rms");
        close("max_abs");
        assert!(f("mean").abs() < 1e-12, "{joint} mean {}", f("mean"));
        assert!(
            (f("lag_s") - e["lag_s"].as_f64().unwrap()).abs() < 0.1 * dt,
            "{joint} lag {}",
            f("lag_s")
        );
        assert_eq!(got["samples"], e["samples"], "{joint}");
    }

    // Every layout gives the same.
    let names: Vec<&String> = layouts.keys().collect();
    let failures = Mutex::new(Vec::new());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(&name) = names.get(i) else { break };
                let path = layouts[name]["file"].as_str().unwrap();
                let mut problems = match results(path) {
                    Ok((got, mut p)) => {
                        if got.counts != want.counts {
                            p.push(format!(
                                "info: counts {:?}, canonical {:?}",
                                got.counts, want.counts
                            ));
                        }
                        if got.cat != want.cat {
                            let differ = got
                                .cat
                                .iter()
                                .zip(&want.cat)
                                .filter(|(x, y)| x != y)
                                .count();
                            p.push(format!(
                                "cat: {} lines ({differ} of them differ), canonical {}",
                                got.cat.len(),
                                want.cat.len()
                            ));
                        }
                        diff(&got.analysis, &want.analysis, "analyze", &mut p);
                        p
                    }
                    Err(p) => p,
                };
                problems.truncate(12);
                if !problems.is_empty() {
                    failures
                        .lock()
                        .unwrap()
                        .push(format!("{name}:\n  {}", problems.join("\n  ")));
                }
            });
        }
    });
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} of {} layouts differ from the canonical one:\n{}",
        failures.len(),
        names.len(),
        failures.join("\n")
    );
}

/// Messages outside chunks that are not in log-time order and fall into
/// more runs than are merged at once are read in passes over the file,
/// each holding at most `ReadOptions::sort_bytes` of messages: with a tiny
/// window, many passes, and still every message once, in log-time order.
#[test]
fn unordered_messages_outside_chunks_are_sorted_in_bounded_windows() {
    let dir = tempfile::Builder::new()
        .prefix("layouts-")
        .tempdir()
        .unwrap();
    let Some(manifest) = write_layouts(dir.path()) else {
        return;
    };
    let layouts = &manifest["layouts"];
    let read = |name: &str, opts: &ReadOptions| {
        let log = Log::open_with(layouts[name]["file"].as_str().unwrap(), opts).unwrap();
        let mut stream = log.messages(&MessageFilter::new()).unwrap();
        let mut got = Vec::new();
        while let Some(m) = stream.next() {
            let m = m.unwrap();
            got.push((m.log_time_ns, m.channel.topic.clone(), m.data.to_vec()));
        }
        assert!(stream.take_issues().is_empty(), "{name}");
        (got, stream.stats())
    };
    let (want, stats) = read(manifest["canonical"].as_str().unwrap(), &ReadOptions::new());
    assert_eq!(stats.sort_passes, 0);
    let mut want_sorted = want.clone();
    want_sorted.sort();
    for name in [
        "shuffled-unchunked-idx_all",
        "reversed-unchunked-idx_none",
        "shuffled-unchunked-idx_all-nostats-nooffsets-noschemas-nochannels",
    ] {
        for (window, passes) in [(1u64 << 30, 1..=1), (2048, 20..=u64::MAX)] {
            let (got, stats) = read(name, &ReadOptions::new().sort_bytes(window));
            assert!(
                passes.contains(&stats.sort_passes),
                "{name}, window {window}: {} passes",
                stats.sort_passes
            );
            assert!(
                got.windows(2).all(|w| w[0].0 <= w[1].0),
                "{name}, window {window}: not in log-time order"
            );
            let mut sorted = got;
            sorted.sort();
            assert_eq!(sorted, want_sorted, "{name}, window {window}");
        }
    }
    // All of one topic, then the other: two runs, merged in one pass.
    let (got, stats) = read("reference_first-unchunked-idx_all", &ReadOptions::new());
    assert_eq!(stats.sort_passes, 0);
    assert!(got.windows(2).all(|w| w[0].0 <= w[1].0));
    assert_eq!(got.len(), want.len());
}
