//! The README's "Fleet-scale analysis" examples run on a table that
//! `analyze DIR --table` writes, so the README cannot drift from the
//! table's columns: the section's ```sh block writes the table from
//! recorded built-in runs, its polars block (```python, `import polars`)
//! must leave a non-empty DataFrame `summary`, and its ```sql block must
//! return rows from DuckDB. The Spark block (```python, `pyspark`) is not
//! run: there is no Java or Spark here. The Rust block is `ignore`d by
//! rustdoc and not compiled here either.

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
    let sql = block(&blocks, "sql", "FROM 'tables/*.parquet'");
    block(&blocks, "python", "pyspark"); // present, not run: no Java or Spark here
    if !python::ready(&["polars", "duckdb"]) {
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
    let n: usize = run_python(dir, DUCKDB_HARNESS, "DuckDB", sql)
        .trim()
        .parse()
        .unwrap();
    assert!(n > 0);
}
