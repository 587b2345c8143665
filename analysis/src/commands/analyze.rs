//! `puma-analyze analyze PATH...`: tracking error, limit violations, t_f and
//! singularity proximity of each run, as tables or JSON; with several runs
//! (files, bag directories, or directories of them) and `--table`, one
//! Parquet/CSV row per run for fleet-scale queries ([`super::fleet_table`]).

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Result;

use super::{expand_paths, Context, RunArgs, Status};
use crate::ingest::Log;
use crate::runlog::{analyze_log, AnalyzeOptions, RunReport};

/// The `--table` writer.
pub use super::fleet_table::write_table;

/// Arguments of `analyze`.
#[derive(Debug, Clone, clap::Args)]
pub struct AnalyzeArgs {
    /// Logs: MCAP files, ROS 1 bags, rosbag2 .db3 files or bag directories
    /// (mcap or sqlite3), or directories holding any of them.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Print JSON (an object for one run, an array for several).
    #[arg(long)]
    pub json: bool,
    /// Write one row per run to this Parquet (.parquet) or CSV (.csv) file.
    #[arg(long, value_name = "FILE")]
    pub table: Option<PathBuf>,
    /// Topics, joints, limits and model.
    #[command(flatten)]
    pub run: RunArgs,
    /// Exit with status 3 when any limit is violated.
    #[arg(long)]
    pub fail_on_violation: bool,
    /// Logs analyzed at once (default: the number of cores). One log at a
    /// time is decoded on a thread of its own beside its statistics; logs
    /// side by side take one thread each. The output is the same, in the
    /// order of the paths, whatever the number.
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub jobs: Option<u32>,
}

impl AnalyzeArgs {
    /// The library options these flags ask for.
    pub fn options(&self) -> Result<AnalyzeOptions> {
        self.run.options()
    }
}

/// Analyzes every path on up to `jobs` threads; the results in the order
/// of `paths` (each the path and its report, or the error that stops the
/// command: the first in that order, as if they were read one by one);
/// `done` is called after each.
fn analyze_all<'p>(
    paths: &'p [PathBuf],
    opts: &AnalyzeOptions,
    ctx: &Context,
    jobs: usize,
    done: &(dyn Fn() + Sync),
) -> Vec<Result<(&'p PathBuf, RunReport)>> {
    let jobs = jobs.clamp(1, paths.len().max(1));
    // With logs on several threads the cores are taken: no decode thread
    // per log on top.
    let opts = &AnalyzeOptions {
        decode_thread: opts.decode_thread.or((jobs > 1).then_some(false)),
        ..opts.clone()
    };
    let one = |p: &'p PathBuf| -> Result<(&'p PathBuf, RunReport)> {
        pumalab::cancel::check()?;
        let log = Log::open_with(p, &ctx.read)?;
        let (r, _) = analyze_log(&log, opts)?;
        done();
        Ok((p, r))
    };
    if jobs == 1 {
        let mut out = Vec::new();
        for p in paths {
            let r = one(p);
            let stop = r.is_err();
            out.push(r);
            if stop {
                break;
            }
        }
        return out;
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let slots: Vec<std::sync::Mutex<Option<Result<(&PathBuf, RunReport)>>>> =
        paths.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(p) = paths.get(i) else { break };
                let r = one(p);
                if let Ok(mut slot) = slots[i].lock() {
                    *slot = Some(r);
                }
            });
        }
    });
    let mut out = Vec::new();
    for slot in slots {
        let r = slot
            .into_inner()
            .ok()
            .flatten()
            .unwrap_or_else(|| Err(anyhow::anyhow!("an analysis thread stopped")));
        let stop = r.is_err();
        out.push(r);
        if stop {
            break;
        }
    }
    out
}

/// Runs `analyze`.
pub fn run(args: &AnalyzeArgs, ctx: &Context) -> Result<Status> {
    let reports = reports(args, ctx)?;
    // The table first: a reader that closes stdout early (`| head`) must
    // not cost it.
    if let Some(t) = &args.table {
        write_table(&reports, t)?;
        ctx.note(format!("wrote {} ({} runs)", t.display(), reports.len()));
    }
    let mut out = std::io::stdout().lock();
    if args.json {
        let v = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])?
        } else {
            serde_json::to_string_pretty(&reports)?
        };
        writeln!(out, "{v}")?;
    } else {
        for r in &reports {
            writeln!(out, "{}", text(r))?;
        }
    }
    let violated = reports.iter().any(|r| !r.analysis.violations.is_empty());
    let partial = reports.iter().any(|r| r.partial);
    Ok(if args.fail_on_violation && violated {
        Status::Violation
    } else {
        Status::partial_if(partial)
    })
}

/// The report of every run of `args.paths` (directories expanded), in
/// their order, with a progress bar unless quiet; each run's warnings are
/// warned, prefixed by its path. The first run that fails stops it.
pub fn reports(args: &AnalyzeArgs, ctx: &Context) -> Result<Vec<RunReport>> {
    reports_with(args, ctx, None)
}

/// [`reports`], each log decoded on a thread of its own beside its
/// statistics or not (`decode_thread`; default: when logs are not
/// analyzed side by side). A worker of a cluster analyzing one log per
/// core takes `Some(false)`, as `--jobs` > 1 does.
pub fn reports_with(
    args: &AnalyzeArgs,
    ctx: &Context,
    decode_thread: Option<bool>,
) -> Result<Vec<RunReport>> {
    let opts = AnalyzeOptions {
        decode_thread,
        ..args.options()?
    };
    let paths = expand_paths(&args.paths)?;
    let jobs = args
        .jobs
        .map(|j| j as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // One log: its messages; several: the logs.
    let (opts, pb) = if paths.len() == 1 {
        let pb = super::progress::bar(
            0,
            ctx.quiet,
            "analyze [{elapsed_precise}] [{bar:30}] {pos}/{len} messages, ETA {eta}",
        );
        let b = pb.clone();
        let progress = crate::runlog::Progress(std::sync::Arc::new(move |done, total| {
            b.set_length(total);
            b.set_position(done);
        }));
        let opts = AnalyzeOptions {
            progress: Some(progress),
            ..opts
        };
        (opts, pb)
    } else {
        let pb = super::progress::bar(
            paths.len() as u64,
            ctx.quiet,
            "analyze [{elapsed_precise}] [{bar:30}] {pos}/{len} logs, ETA {eta}",
        );
        (opts, pb)
    };
    let results = analyze_all(&paths, &opts, ctx, jobs, &|| {
        if paths.len() > 1 {
            pb.inc(1)
        }
    });
    pb.finish_and_clear();
    let mut reports = Vec::new();
    for r in results {
        let (p, r) = r?;
        let prefix = p.display().to_string();
        for w in &r.analysis.warnings {
            if w.starts_with(&prefix) {
                ctx.warn(w);
            } else {
                ctx.warn(format!("{prefix}: {w}"));
            }
        }
        reports.push(r);
    }
    Ok(reports)
}

/// The human-readable summary of one run.
pub fn text(r: &RunReport) -> String {
    let mut s = format!("# {} ({})\n\n", r.name, r.source);
    s.push_str(&format!(
        "{} s, {} messages; actual {}, reference {}, pose {}, desired pose {}\n\n",
        crate::report::tables::num(r.duration_s),
        r.messages,
        r.topics.actual.as_deref().unwrap_or("-"),
        r.topics.reference.as_deref().unwrap_or("-"),
        r.topics.pose.as_deref().unwrap_or("-"),
        r.topics.pose_reference.as_deref().unwrap_or("-")
    ));
    s.push_str(&crate::report::tables::metric_tables(r));
    s
}
