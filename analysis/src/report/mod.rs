//! The report: analyze a set of runs (in parallel), render their figures and
//! the comparisons between them, and write REPORT.md with the scenario,
//! gains and limits of each run, the metric tables of `analyze` and the
//! figures inline. The figure specs are in [`figures`], the tables in
//! [`tables`]. [`Manifest`] remembers which files the report wrote, so it
//! never overwrites a file it did not write.

pub mod figures;
pub mod tables;

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context, Result};

use crate::ingest::Log;
use crate::runlog::{analyze_log, AnalyzeOptions, RunReport};
use crate::series::RunData;
use figures::Rendered;

/// Plot width in bins for the report's series.
pub const COLUMNS: usize = 1500;

/// A run analyzed, with its plot series.
pub struct AnalyzedRun {
    /// The analysis (what `analyze --json` prints).
    pub report: RunReport,
    /// The series for the figures.
    pub data: RunData,
}

/// Analyzes `paths` on up to `jobs` threads, in input order; `done` is
/// called after each run.
pub fn analyze_runs(
    paths: &[PathBuf],
    opts: &AnalyzeOptions,
    read: &crate::ingest::ReadOptions,
    jobs: usize,
    done: &(dyn Fn(&Path) + Sync),
) -> Result<Vec<AnalyzedRun>> {
    let opts = AnalyzeOptions {
        series_columns: Some(opts.series_columns.unwrap_or(COLUMNS)),
        ..opts.clone()
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<AnalyzedRun>>>> =
        paths.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, paths.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(p) = paths.get(i) else { break };
                if pumalab::cancel::is_requested() {
                    break;
                }
                let r = Log::open_with(p, read)
                    .map_err(anyhow::Error::from)
                    .and_then(|log| analyze_log(&log, &opts))
                    .and_then(|(report, data)| {
                        Ok(AnalyzedRun {
                            report,
                            data: data.ok_or_else(|| anyhow!("no series"))?,
                        })
                    });
                if let Ok(mut slot) = results[i].lock() {
                    *slot = Some(r);
                }
                done(p);
            });
        }
    });
    pumalab::cancel::check()?;
    results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .ok()
                .flatten()
                .unwrap_or_else(|| Err(anyhow!("a worker thread failed")))
        })
        .collect()
}

/// Each run's file stem: its name made one-to-one by [`crate::names`], the
/// log's path as given the key (two logs of one name, `a/run.mcap` and
/// `b/run.mcap` or two recordings of one scenario, get `run~1a2b3c4d` and
/// `run~5e6f7a8b`; a name of its own stays as it is).
pub fn run_stems(runs: &[AnalyzedRun]) -> Vec<String> {
    let entries: Vec<(&str, &str)> = runs
        .iter()
        .map(|r| (r.report.source.as_str(), r.report.name.as_str()))
        .collect();
    crate::names::unique_stems(&entries)
}

/// Renders every run's figures and the comparisons into `dir`, each run's
/// named after its stem ([`run_stems`]).
pub fn render_all(runs: &[AnalyzedRun], dir: &Path, jobs: usize) -> Result<Vec<Rendered>> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let stems = run_stems(runs);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let out: std::sync::Mutex<Vec<(usize, Result<Vec<Rendered>>)>> =
        std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, runs.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(r) = runs.get(i) else { break };
                if pumalab::cancel::is_requested() {
                    break;
                }
                let res = figures::run_figures(&r.data, Some(&r.report.analysis), dir, &stems[i])
                    .map_err(anyhow::Error::from);
                if let Ok(mut o) = out.lock() {
                    o.push((i, res));
                }
            });
        }
    });
    pumalab::cancel::check()?;
    let mut per_run = out
        .into_inner()
        .map_err(|_| anyhow!("a worker thread failed"))?;
    per_run.sort_by_key(|(i, _)| *i);
    let mut all = Vec::new();
    if let Some(model) = runs.iter().find_map(|r| r.data.model.as_ref()) {
        all.extend(figures::configuration_figures(model, dir)?);
    }
    for (_, r) in per_run {
        all.extend(r?);
    }
    for (r, stem) in runs.iter().zip(&stems) {
        if !r.report.analysis.tf.is_empty() && r.report.name == "proj1" {
            all.extend(figures::tf_methods_figure(
                &r.report.name,
                stem,
                &r.report.analysis,
                dir,
            )?);
        }
    }
    let proj2: Vec<(String, &crate::metrics::Analysis)> = runs
        .iter()
        .filter(|r| r.report.name.starts_with("proj2"))
        .map(|r| (r.report.name.clone(), &r.report.analysis))
        .collect();
    if proj2.len() >= 2 {
        all.extend(figures::tradeoff_figure(
            "proj2_gain_tradeoff",
            "proj2: RMS position error against peak torque share, per gain set",
            &proj2,
            dir,
        )?);
    }
    // No two figures share a file, on any file system.
    let mut taken = std::collections::BTreeMap::new();
    for f in &all {
        if let Some(other) = taken.insert(f.file.to_lowercase(), &f.file) {
            bail!(
                "two figures named {other} and {}: a figure was lost",
                f.file
            );
        }
    }
    Ok(all)
}

/// One figure of REPORT.md: the image, then its caption in italics,
/// led by the lab report's figure number where it has one.
fn figure_markdown(s: &mut String, f: &Rendered, figures_rel: &str) {
    let number = f
        .report_figure
        .as_deref()
        .map(|r| format!("{r}. "))
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "![{}]({figures_rel}/{})\n\n*{number}{}*\n",
        f.file, f.file, f.caption
    );
}

/// The caption list: file, the lab report's figure, caption.
pub fn captions_markdown(figs: &[Rendered]) -> String {
    let mut s = String::from("# Figures\n\n| file | lab report | caption |\n|---|---|---|\n");
    for f in figs {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            f.file,
            f.report_figure.as_deref().unwrap_or("-"),
            f.caption.replace('|', "\\|")
        );
    }
    s
}

/// REPORT.md: per run the scenario, gains, limits, tables and figures.
pub fn report_markdown(runs: &[AnalyzedRun], figs: &[Rendered], figures_rel: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# pumalab report\n");
    let _ = writeln!(s, "Generated by puma-analyze {} from {} recorded runs. Every number below is computed from the MCAP logs in `runs/` (the same numbers as `puma-analyze analyze --json`, printed to 4 significant digits); the figures are in `{figures_rel}/` and listed with the lab report's numbering in `{figures_rel}/CAPTIONS.md`.\n", env!("CARGO_PKG_VERSION"), runs.len());
    let _ = writeln!(s, "Frames: joint values in rad; operational values (x, y, alpha) in the display frame (y up). Torques in N m.\n");
    let general: Vec<_> = figs
        .iter()
        .filter(|f| f.file.starts_with("config_"))
        .collect();
    if !general.is_empty() {
        let _ = writeln!(s, "## Configurations i-iii (Section 1.5)\n");
        for f in general {
            figure_markdown(&mut s, f, figures_rel);
        }
    }
    let stems = run_stems(runs);
    for (r, stem) in runs.iter().zip(&stems) {
        let rep = &r.report;
        let p = &rep.parameters;
        let _ = writeln!(s, "## {}\n", rep.name);
        if let Some(d) = p.get("description") {
            let _ = writeln!(s, "{d}\n");
        }
        let _ = writeln!(
            s,
            "- log: `{}` ({} s, {} messages)",
            rep.source,
            tables::num(rep.duration_s),
            rep.messages
        );
        for (k, label) in [
            ("controller", "controller"),
            ("gains.kp", "kp"),
            ("gains.kv", "kv"),
            ("gain_space", "gains act on"),
            ("servo_rate_hz", "servo rate [Hz]"),
            ("tf.method", "timing"),
            ("tf.tf_s", "t_f [s]"),
            ("tf.tf_min_s", "t_f,min [s]"),
            ("tf.tb_s", "t_b [s]"),
        ] {
            if let Some(v) = p.get(k) {
                let _ = writeln!(s, "- {label}: {v}");
            }
        }
        let l = &rep.limits;
        let fmt = |v: &Option<Vec<f64>>| {
            v.as_ref().map_or("-".into(), |v| {
                v.iter()
                    .map(|x| tables::num(*x))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
        };
        let _ = writeln!(s, "- limits: qd_max [rad/s] {}; qdd_max [rad/s^2] {}; tau_max [N m] {}; range [rad] min {} / max {}\n", fmt(&l.qd_max), fmt(&l.qdd_max), fmt(&l.tau_max), fmt(&l.q_min), fmt(&l.q_max));
        s.push_str(&tables::metric_tables(rep));
        // A run's figures are those of its stem, not of a longer stem it
        // begins (`a` and `a_b`).
        for f in figs.iter().filter(|f| owner(&stems, &f.file) == Some(stem)) {
            figure_markdown(&mut s, f, figures_rel);
        }
    }
    let others: Vec<_> = figs
        .iter()
        .filter(|f| f.file.starts_with("proj2_gain"))
        .collect();
    if !others.is_empty() {
        let _ = writeln!(s, "## Comparisons\n");
        for f in others {
            figure_markdown(&mut s, f, figures_rel);
        }
    }
    s
}

/// The stem of `stems` that `file` (`{stem}_{kind}.png`) is named after:
/// the longest that it begins with and `_`.
fn owner<'s>(stems: &'s [String], file: &str) -> Option<&'s String> {
    stems
        .iter()
        .filter(|s| {
            file.strip_prefix(s.as_str())
                .is_some_and(|rest| rest.starts_with('_'))
        })
        .max_by_key(|s| s.len())
}

/// The files a report directory's earlier runs wrote (`.pumalab-report`),
/// so a new run replaces only those.
#[derive(Debug, Default)]
pub struct Manifest {
    path: PathBuf,
    files: BTreeSet<String>,
}

impl Manifest {
    /// Name of the manifest file in the report directory.
    pub const FILE: &'static str = ".pumalab-report";

    /// Loads the manifest of `dir` (empty when there is none).
    pub fn load(dir: &Path) -> Result<Self> {
        let path = dir.join(Self::FILE);
        let files = match std::fs::read_to_string(&path) {
            Ok(t) => serde_json::from_str::<BTreeSet<String>>(&t)
                .with_context(|| format!("{}: not a pumalab report manifest", path.display()))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => BTreeSet::new(),
            Err(e) => return Err(e).with_context(|| path.display().to_string()),
        };
        Ok(Manifest { path, files })
    }

    /// Checks that `rel` (relative to the report dir) may be written: it
    /// does not exist, or an earlier report wrote it.
    pub fn claim(&mut self, dir: &Path, rel: &str) -> Result<()> {
        if dir.join(rel).exists() && !self.files.contains(rel) {
            bail!("{}: exists and was not written by puma-analyze report; move it away or choose another -o", dir.join(rel).display());
        }
        self.files.insert(rel.to_string());
        Ok(())
    }

    /// Saves the manifest (atomically).
    pub fn save(&self) -> Result<()> {
        crate::atomic::write(
            &self.path,
            serde_json::to_string_pretty(&self.files)?.as_bytes(),
        )?;
        Ok(())
    }
}
