//! The machinery of `analysis/tests/golden.rs` (whose module doc says
//! what is stored, how it is normalised and how to bless): run a case's
//! commands in its scratch directory, gather what they wrote, compare it
//! with its golden directory or rewrite that. Included with `#[path]`, like
//! `python.rs`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/golden");

/// CSV tables up to this size (bytes) are stored whole; larger ones as
/// their digest.
const TEXT_MAX_BYTES: usize = 16 * 1024;

/// Differences shown at most per group (the rest are counted).
const SHOW_MAX: usize = 20;

/// Whether this run rewrites the golden files (`PUMALAB_BLESS=1`).
fn blessing() -> bool {
    std::env::var("PUMALAB_BLESS").is_ok_and(|v| v == "1")
}

/// One log: its case name, its path relative to the scratch directory and
/// the flags every command gets after the log (`--msg-path DIR`).
pub struct Case {
    pub name: String,
    pub input: String,
    pub flags: Vec<String>,
}

pub fn case(name: &str, input: &str) -> Case {
    Case {
        name: name.into(),
        input: input.into(),
        flags: Vec::new(),
    }
}

/// A case's outputs: name (`/`-separated, relative) -> bytes.
type Outputs = BTreeMap<String, Vec<u8>>;

/// The commands of a case: (name of its stdout file, arguments).
fn commands(c: &Case) -> Vec<(&'static str, Vec<String>)> {
    let with = |args: &[&str]| -> Vec<String> {
        let mut v = vec![args[0].to_string(), c.input.clone()];
        v.extend(args[1..].iter().map(|a| a.to_string()));
        v.extend(c.flags.iter().cloned());
        v
    };
    vec![
        ("analyze", with(&["analyze", "--json"])),
        (
            "export-parquet",
            with(&["export", "-o", "out/parquet", "--json"]),
        ),
        (
            "export-csv",
            with(&["export", "-o", "out/csv", "--format", "csv", "--json"]),
        ),
        (
            "convert",
            with(&["convert", "-o", "out/convert.mcap", "--json"]),
        ),
    ]
}

/// `text` with `work`'s absolute path (as given and canonical) as `$WORK`.
fn normalise(bytes: &[u8], work: &Path) -> Vec<u8> {
    let mut text = String::from_utf8_lossy(bytes).into_owned();
    let canonical = work.canonicalize().unwrap_or_else(|_| work.to_path_buf());
    for p in [canonical, work.to_path_buf()] {
        text = text.replace(&p.display().to_string(), "$WORK");
    }
    text.into_bytes()
}

/// Runs the case's commands in `work` and gathers what they wrote.
fn run_case(work: &Path, c: &Case) -> Outputs {
    let out = work.join("out");
    if out.exists() {
        std::fs::remove_dir_all(&out).expect("clear out/");
    }
    std::fs::create_dir(&out).expect("create out/");
    let mut outputs = Outputs::new();
    let mut status = String::new();
    for (name, args) in commands(c) {
        let o = Command::new(BIN)
            .current_dir(work)
            .args(&args)
            .output()
            .expect("run puma-analyze");
        let code = o.status.code().map_or("killed".into(), |c| c.to_string());
        status.push_str(&format!("$ puma-analyze {}\nexit {code}\n", args.join(" ")));
        status.push_str(&String::from_utf8_lossy(&normalise(&o.stderr, work)));
        outputs.insert(format!("{name}.json"), normalise(&o.stdout, work));
    }
    outputs.insert("status.txt".into(), status.into_bytes());
    gather(&out, &out, &mut outputs);
    outputs
}

/// Every file under `dir`, by its path relative to `root`.
fn gather(root: &Path, dir: &Path, outputs: &mut Outputs) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .expect("read out/")
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            gather(root, &p, outputs);
        } else {
            let rel = p.strip_prefix(root).expect("under out/");
            let name = rel.to_string_lossy().replace('\\', "/");
            outputs.insert(name, std::fs::read(&p).expect("read output"));
        }
    }
}

/// Whether an output is kept whole in the golden directory.
fn stored_as_text(name: &str, bytes: &[u8]) -> bool {
    name.ends_with(".json")
        || name == "status.txt"
        || (name.ends_with(".csv") && bytes.len() <= TEXT_MAX_BYTES)
}

fn sha256_hex(bytes: &[u8]) -> String {
    hmac_sha256::Hash::hash(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// `digests.txt`: `NAME BYTES SHA256` per output, in name order.
fn digests(outputs: &Outputs) -> String {
    outputs
        .iter()
        .map(|(n, b)| format!("{n} {} {}\n", b.len(), sha256_hex(b)))
        .collect()
}

/// Rewrites `dir` with the case's outputs.
fn bless(dir: &Path, outputs: &Outputs) {
    if dir.exists() {
        std::fs::remove_dir_all(dir).expect("clear the golden case");
    }
    std::fs::create_dir_all(dir).expect("create the golden case");
    std::fs::write(dir.join("digests.txt"), digests(outputs)).expect("write digests.txt");
    for (name, bytes) in outputs {
        if stored_as_text(name, bytes) {
            let p = dir.join(name);
            std::fs::create_dir_all(p.parent().expect("parent")).expect("create dir");
            std::fs::write(&p, bytes).expect("write golden file");
        }
    }
}

/// The first line where `golden` and `now` differ, shown.
fn first_difference(golden: &str, now: &str) -> String {
    let (mut g, mut n) = (golden.lines(), now.lines());
    for line in 1.. {
        match (g.next(), n.next()) {
            (Some(a), Some(b)) if a == b => continue,
            (Some(a), Some(b)) => return format!("line {line}:\n  golden: {a}\n  now:    {b}"),
            (Some(a), None) => return format!("line {line}: missing now (golden: {a})"),
            (None, Some(b)) => return format!("line {line}: extra now: {b}"),
            (None, None) => break,
        }
    }
    "the same lines, different line endings".into()
}

/// What differs between the golden case in `dir` and `outputs`.
fn compare(label: &str, dir: &Path, outputs: &Outputs) -> Vec<String> {
    let Ok(index) = std::fs::read_to_string(dir.join("digests.txt")) else {
        return vec![format!(
            "{label}: no golden outputs ({}/digests.txt)",
            dir.display()
        )];
    };
    let mut golden: BTreeMap<&str, (&str, &str)> = BTreeMap::new();
    for line in index.lines() {
        let mut f = line.rsplitn(3, ' ');
        let (Some(sha), Some(len), Some(name)) = (f.next(), f.next(), f.next()) else {
            return vec![format!("{label}/digests.txt: bad line {line:?}")];
        };
        golden.insert(name, (len, sha));
    }
    let mut problems = Vec::new();
    for (name, bytes) in outputs {
        let Some((len, sha)) = golden.get(name.as_str()) else {
            problems.push(format!(
                "{label}/{name}: new output, not in the golden files"
            ));
            continue;
        };
        let (now_len, now_sha) = (bytes.len().to_string(), sha256_hex(bytes));
        let digest_same = (len, sha) == (&now_len.as_str(), &now_sha.as_str());
        // A file kept whole is compared itself (so a hand edit of it shows),
        // and its line in digests.txt too.
        if stored_as_text(name, bytes) {
            let golden_text = std::fs::read(dir.join(name)).unwrap_or_default();
            if golden_text != *bytes {
                problems.push(format!(
                    "{label}/{name} differs at {}",
                    first_difference(
                        &String::from_utf8_lossy(&golden_text),
                        &String::from_utf8_lossy(bytes)
                    )
                ));
            } else if !digest_same {
                problems.push(format!(
                    "{label}/digests.txt: the line of {name} does not match {name}"
                ));
            }
        } else if !digest_same {
            problems.push(format!(
                "{label}/{name} differs: golden {len} bytes sha256 {sha}, now {now_len} bytes sha256 {now_sha}"
            ));
        }
    }
    for name in golden.keys().filter(|n| !outputs.contains_key(**n)) {
        problems.push(format!(
            "{label}/{name}: in the golden files, not written now"
        ));
    }
    problems
}

/// Runs every case of `group` (logs under `work`) and compares it with
/// the golden files, or rewrites them under `PUMALAB_BLESS=1`.
pub fn check_group(group: &str, work: &Path, cases: &[Case]) {
    let group_dir = Path::new(GOLDEN).join(group);
    let mut problems = Vec::new();
    for c in cases {
        let label = format!("{group}/{}", c.name);
        let dir = group_dir.join(&c.name);
        let outputs = run_case(work, c);
        if blessing() {
            let again = run_case(work, c);
            let flaky: Vec<&String> = outputs
                .keys()
                .chain(again.keys())
                .filter(|k| outputs.get(*k) != again.get(*k))
                .collect();
            assert!(
                flaky.is_empty(),
                "{label}: not deterministic (two runs differ in {flaky:?}); not blessed"
            );
            bless(&dir, &outputs);
        } else {
            problems.extend(compare(&label, &dir, &outputs));
        }
    }
    if blessing() {
        let keep: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
        for e in std::fs::read_dir(&group_dir).expect("golden group dir") {
            let e = e.expect("dir entry");
            if !keep.contains(&e.file_name().to_string_lossy().as_ref()) {
                std::fs::remove_dir_all(e.path()).expect("remove a stale golden case");
            }
        }
        return;
    }
    if !problems.is_empty() {
        let shown = problems.len().min(SHOW_MAX);
        panic!(
            "{} output(s) differ from tests/golden/{group} (if the change is intended: \
             PUMALAB_BLESS=1 cargo test -p puma-analyze --test golden):\n{}{}",
            problems.len(),
            problems[..shown].join("\n"),
            if problems.len() > shown {
                format!("\n... and {} more", problems.len() - shown)
            } else {
                String::new()
            }
        );
    }
}
