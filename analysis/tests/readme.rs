//! The README's "Fleet-scale analysis" examples run on a table that
//! `analyze DIR --table` writes, so the README cannot drift from the
//! table's columns: the section's ```sh block writes the table from
//! recorded built-in runs, its polars block (```python, `import polars`)
//! must leave non-empty DataFrames `summary` and `arms`, and each of its
//! ```sql blocks must return rows from DuckDB. The runs are built-in
//! pumalab runs and a UR5e bag with its URDF (`py/any_arm_bag.py`), so the
//! any-arm columns (tool-space error, singularity, limit sources) are
//! queried on real values. The Spark block (```python, `pyspark`) is run
//! by `python/tests/test_spark.py` (a `local[2]` session needs Java), not
//! here. The Rust block is `ignore`d by rustdoc and not compiled here either.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;

#[path = "../../tests/support/python.rs"]
mod python;

const README: &str = include_str!("../../README.md");
const SECTION: &str = "## Fleet-scale analysis";

/// The fenced code blocks of the README's level-2 section `heading` (up to
/// the next level-2 heading), as (info string, body).
fn blocks(readme: &str, heading: &str) -> Vec<(String, String)> {
    let start = readme
        .lines()
        .position(|l| l.trim_end() == heading)
        .unwrap_or_else(|| panic!("README.md has no section {heading:?}"));
    let mut out = Vec::new();
    let mut open: Option<(String, String)> = None;
    for line in readme.lines().skip(start + 1) {
        match &mut open {
            None if line.starts_with("## ") => break,
            None => {
                if let Some(info) = line.strip_prefix("```") {
                    open = Some((info.trim().to_string(), String::new()));
                }
            }
            Some(_) if line.trim_end() == "```" => out.extend(open.take()),
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
        }
    }
    assert!(
        open.is_none(),
        "README.md: a code block of {heading:?} is not closed"
    );
    out
}

/// The one block of the section in `lang` whose body contains `marker`.
fn block<'a>(blocks: &'a [(String, String)], lang: &str, marker: &str) -> &'a str {
    let found: Vec<&str> = blocks
        .iter()
        .filter(|(info, body)| info == lang && body.contains(marker))
        .map(|(_, body)| body.as_str())
        .collect();
    assert_eq!(
        found.len(),
        1,
        "README.md's {SECTION:?} must hold one ```{lang} block with {marker:?}; found {}: {blocks:#?}",
        found.len()
    );
    found[0]
}

fn record(name: &str, sets: &[&str], dir: &Path) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = pumalab::scenario::Scenario::load(name, &sets).unwrap();
    pumalab::record::record_to_path(
        &s,
        &dir.join(format!("{name}.mcap")),
        pumalab::record::RecordOptions::default().start_time_ns(1_700_000_000_000_000_000),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
}

/// Runs `harness` with the snippet's file as its argument in `dir`;
/// returns stdout, failing with the snippet and stderr.
fn run_python(dir: &Path, harness: &str, what: &str, snippet: &str) -> String {
    let file = dir.join(format!("{what}.snippet"));
    std::fs::write(&file, snippet).unwrap();
    let o = python::command()
        .arg("-c")
        .arg(harness)
        .arg(&file)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "README.md's {what} example failed:\n{snippet}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const POLARS_HARNESS: &str = r#"
import sys
import polars as pl
ns = {}
exec(compile(open(sys.argv[1]).read(), "README.md (polars)", "exec"), ns)
summary = ns.get("summary")
assert isinstance(summary, pl.DataFrame), f"summary is {type(summary)}"
assert summary.height > 0, f"summary is empty: {summary}"
arms = ns.get("arms")
assert isinstance(arms, pl.DataFrame), f"arms is {type(arms)}"
assert arms.height > 0, f"arms is empty: {arms}"
print(summary.height)
"#;

const DUCKDB_HARNESS: &str = r#"
import sys
import duckdb
rows = duckdb.sql(open(sys.argv[1]).read()).fetchall()
assert rows, "the query returned no rows"
print(len(rows))
"#;

#[test]
fn the_fleet_examples_run_on_a_table_that_analyze_writes() {
    let blocks = blocks(README, SECTION);
    // Found before Python is asked for, so a missing block fails everywhere.
    let sh = block(&blocks, "sh", "--table");
    let polars = block(&blocks, "python", "import polars");
    let sql: Vec<&str> = blocks
        .iter()
        .filter(|(info, _)| info == "sql")
        .map(|(_, body)| body.as_str())
        .collect();
    assert!(
        sql.iter().any(|q| q.contains("FROM 'tables/*.parquet'"))
            && sql.iter().any(|q| q.contains("time_below_sigma_min_s")),
        "README.md's {SECTION:?} must query the tables and their singularity columns in DuckDB: {sql:?}"
    );
    block(&blocks, "python", "pyspark"); // present; run by python/tests/test_spark.py
    if !python::ready(&["polars", "duckdb", "rosbags", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // The sh block: `puma-analyze analyze RUNS/ --table tables/X.parquet`,
    // run as written with RUNS holding a few recorded built-in runs.
    let words: Vec<&str> = sh.split_whitespace().collect();
    let runs = words
        .iter()
        .position(|w| *w == "analyze")
        .and_then(|i| words.get(i + 1))
        .unwrap_or_else(|| panic!("README.md's sh block names no runs directory: {sh}"));
    let runs = dir.join(runs);
    std::fs::create_dir_all(&runs).unwrap();
    std::fs::create_dir_all(dir.join("tables")).unwrap();
    record("proj1", &[], &runs);
    record("proj2_tuned", &["duration=2.0"], &runs);
    record("proj2_high", &["duration=2.0"], &runs);
    let o = python::command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/any_arm_bag.py"
        ))
        .arg(runs.join("ur5e"))
        .arg("-")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bin = Path::new(env!("CARGO_BIN_EXE_puma-analyze"));
    let path = std::env::join_paths(std::iter::once(bin.parent().unwrap().to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    let o = Command::new("sh")
        .arg("-c")
        .arg(sh)
        .env("PATH", path)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "README.md's sh example failed:\n{sh}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let tables: Vec<_> = std::fs::read_dir(dir.join("tables"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "parquet"))
        .collect();
    assert_eq!(tables.len(), 1, "the sh example wrote {tables:?}");
    let n: usize = run_python(dir, POLARS_HARNESS, "polars", polars)
        .trim()
        .parse()
        .unwrap();
    assert!(n > 0);
    for (i, q) in sql.iter().enumerate() {
        let n: usize = run_python(dir, DUCKDB_HARNESS, &format!("DuckDB_{i}"), q)
            .trim()
            .parse()
            .unwrap();
        assert!(n > 0);
    }
}
