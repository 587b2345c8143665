//! `puma-analyze report`: pumalab's main job. Records every built-in
//! scenario (through the recorder library) into `OUT/runs/`, or takes the
//! recordings in `--runs DIR`, analyzes each, renders all figures into
//! `OUT/figures/` and writes `OUT/REPORT.md` (and `OUT/analysis.json`, the
//! `analyze --json` of every run). It never overwrites a file it did not
//! write (see [`crate::report::Manifest`]).

use std::path::{Path, PathBuf};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context as _, Result};

use super::{expand_paths, Context, Status};
use crate::atomic;
use crate::report::{analyze_runs, captions_markdown, render_all, report_markdown, Manifest};
use crate::runlog::AnalyzeOptions;

/// Arguments of `report`.
#[derive(Debug, Clone, clap::Args)]
pub struct ReportArgs {
    /// Use the logs in this directory (.mcap, .bag (ROS 1) or .db3 files, or
    /// rosbag2 bag directories with mcap or sqlite3 storage) instead of
    /// recording the built-in scenarios.
    #[arg(long, value_name = "DIR")]
    pub runs: Option<PathBuf>,
    /// Output directory.
    #[arg(short, long, default_value = "report")]
    pub output: PathBuf,
    /// First stamp of the recordings, Unix seconds (default: now).
    #[arg(long, value_name = "SECONDS")]
    pub start_time: Option<f64>,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

fn bar(len: u64, quiet: bool) -> indicatif::ProgressBar {
    super::progress::bar(len, quiet, "{prefix:>10} [{bar:30}] {pos}/{len} {msg}")
}

/// Runs `report`.
pub fn run(args: &ReportArgs, ctx: &Context) -> Result<Status> {
    let started = Instant::now();
    let out = &args.output;
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let mut manifest = Manifest::load(out)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let paths: Vec<PathBuf> = match &args.runs {
        Some(dir) => {
            let p = expand_paths(std::slice::from_ref(dir))?;
            if p.is_empty() || (p.len() == 1 && p[0] == *dir && !dir.join("metadata.yaml").exists())
            {
                bail!(
                    "{}: no logs in it (.mcap, .bag or .db3 files, or bag directories)",
                    dir.display()
                );
            }
            p
        }
        None => record_builtins(out, &mut manifest, args, jobs, ctx)?,
    };
    for rel in ["figures/CAPTIONS.md", "REPORT.md", "analysis.json"] {
        manifest.claim(out, rel)?;
    }
    let b = bar(paths.len() as u64, ctx.quiet);
    b.set_prefix("analyze");
    let runs = analyze_runs(&paths, &AnalyzeOptions::default(), &ctx.read, jobs, &|p| {
        b.set_message(
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        );
        b.inc(1);
    })?;
    b.finish_and_clear();
    let fig_dir = out.join("figures");
    std::fs::create_dir_all(&fig_dir).with_context(|| fig_dir.display().to_string())?;
    // Render into a staging directory, then move each figure into place
    // only if the name is free or ours.
    let staging = tempfile::Builder::new()
        .prefix(".staging.")
        .tempdir_in(&fig_dir)
        .with_context(|| fig_dir.display().to_string())?;
    let b = bar(1, ctx.quiet);
    b.set_prefix("figures");
    b.set_message("rendering");
    let figs = render_all(&runs, staging.path(), jobs)?;
    b.finish_and_clear();
    for f in &figs {
        manifest.claim(out, &format!("figures/{}", f.file))?;
    }
    for f in &figs {
        std::fs::rename(staging.path().join(&f.file), fig_dir.join(&f.file))
            .with_context(|| format!("moving {} into {}", f.file, fig_dir.display()))?;
    }
    atomic::write(
        &fig_dir.join("CAPTIONS.md"),
        captions_markdown(&figs).as_bytes(),
    )?;
    let all: Vec<_> = runs.iter().map(|r| &r.report).collect();
    atomic::write(
        &out.join("analysis.json"),
        serde_json::to_string_pretty(&all)?.as_bytes(),
    )?;
    atomic::write(
        &out.join("REPORT.md"),
        report_markdown(&runs, &figs, "figures").as_bytes(),
    )?;
    manifest.save()?;
    ctx.note(format!(
        "{}: {} runs, {} figures in {:.1} s",
        out.join("REPORT.md").display(),
        runs.len(),
        figs.len(),
        started.elapsed().as_secs_f64()
    ));
    Ok(Status::Success)
}

fn record_builtins(
    out: &Path,
    manifest: &mut Manifest,
    args: &ReportArgs,
    jobs: usize,
    ctx: &Context,
) -> Result<Vec<PathBuf>> {
    use pumalab::record::{record_to_path, RecordOptions};
    use pumalab::scenario::{Scenario, BUILTIN_SCENARIOS};
    let start_ns = match args.start_time {
        Some(s) if s.is_finite() && (0.0..4.0e9).contains(&s) => (s * 1e9).round() as u64,
        Some(s) => bail!("--start-time {s}: expected Unix seconds between 0 and 4e9"),
        None => SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64),
    };
    let runs_dir = out.join("runs");
    std::fs::create_dir_all(&runs_dir).with_context(|| runs_dir.display().to_string())?;
    let mut jobs_list = Vec::new();
    for (name, _) in BUILTIN_SCENARIOS {
        let rel = format!("runs/{name}.mcap");
        manifest.claim(out, &rel)?;
        jobs_list.push((Scenario::load(name, &[])?, out.join(rel)));
    }
    let b = bar(jobs_list.len() as u64, ctx.quiet);
    b.set_prefix("record");
    let next = std::sync::atomic::AtomicUsize::new(0);
    let errors = std::sync::Mutex::new(Vec::new());
    // Ctrl-C (see `pumalab::cancel`) stops the recordings, which are then not written.
    let stop = pumalab::cancel::flag();
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, jobs_list.len()) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some((sc, path)) = jobs_list.get(i) else {
                    break;
                };
                if pumalab::cancel::is_requested() {
                    break;
                }
                // The manifest says these are ours: replace them.
                let r = record_to_path(
                    sc,
                    path,
                    RecordOptions::default().start_time_ns(start_ns),
                    true,
                    stop,
                    &mut |_, _| {},
                );
                if let Err(e) = r {
                    if let Ok(mut v) = errors.lock() {
                        v.push((i, e));
                    }
                }
                b.set_message(sc.name.clone());
                b.inc(1);
            });
        }
    });
    b.finish_and_clear();
    pumalab::cancel::check()?;
    let mut errors = errors.into_inner().unwrap_or_default();
    errors.sort_by_key(|(i, _)| *i);
    let paths: Vec<&Path> = jobs_list.iter().map(|(_, p)| p.as_path()).collect();
    if let Some(message) = recording_failures(&errors, &paths) {
        bail!(message);
    }
    manifest.save()?;
    Ok(jobs_list.into_iter().map(|(_, p)| p).collect())
}

/// One message for the recordings that failed (`(index into paths,
/// error)`), or `None` when none did. Runs that failed for one cause (a
/// full disk, say) are reported once, with the first file; other failures
/// each with its file.
fn recording_failures(
    errors: &[(usize, pumalab::error::Error)],
    paths: &[&Path],
) -> Option<String> {
    use pumalab::error::Error;
    // (the message, naming its file; the cause, without the file)
    let said: Vec<(String, String)> = errors
        .iter()
        .map(|(i, e)| match e {
            Error::Io { error, .. } => (e.to_string(), error.to_string()),
            e => (format!("{}: {e}", paths[*i].display()), e.to_string()),
        })
        .collect();
    let (first, cause) = said.first()?;
    if said.len() > 1 && said.iter().all(|(_, c)| c == cause) {
        let runs = paths.len();
        let which = if said.len() == runs {
            format!("all {runs} recordings")
        } else {
            format!("{} of {runs} recordings", said.len())
        };
        return Some(format!("{which} failed for one cause, first {first}"));
    }
    let each: Vec<&str> = said.iter().map(|(m, _)| m.as_str()).collect();
    Some(format!("recording failed: {}", each.join("; ")))
}
