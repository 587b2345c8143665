//! `puma-analyze sweep SCENARIO --grid KEY=VALUES... -o DIR`: records every
//! combination of the grid (in parallel, through the recorder library) into
//! `DIR/runs/NNN.mcap`, analyzes each, and writes the table of swept values
//! against the metrics (`sweep.parquet`, `sweep.csv`), `SWEEP.md` and the
//! trade-off figure `sweep_tradeoff.png`, and names the best run. The grid
//! logic (expansion, best, Pareto front) is in [`crate::sweep`]; the table
//! and the JSON in `table`, `SWEEP.md` in `markdown`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::{anyhow, bail, Context as _, Result};
use indicatif::ProgressBar;
use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

use super::{print_stdout, Context, Status};
use crate::atomic;
use crate::ingest::Log;
use crate::report::figures::{render_tradeoff, Tradeoff, TradeoffPoint};
use crate::runlog::{analyze_log, AnalyzeOptions};
use crate::sweep::{self, Grid, Outcome, SweepFile};

mod markdown;
mod table;

use table::{Row, Summary};

/// Default `--start-time`: 2024-01-01T00:00:00Z, so a sweep is reproducible.
pub const DEFAULT_START_TIME_S: f64 = 1_704_067_200.0;

/// The files a sweep writes in DIR besides `runs/`.
pub const OUTPUTS: [&str; 4] = [
    "sweep.parquet",
    "sweep.csv",
    "SWEEP.md",
    "sweep_tradeoff.png",
];

/// `sweep --help`: the grid syntax.
pub const GRID_HELP: &str = "\
Grid (--grid KEY=VALUES, repeatable; the runs are every combination):
  KEY     a dotted scenario key, as in --set (gains.kp, duration,
          trajectory.timing.period, initial.elbow, ...), or a shorthand:
            kp, kv              gains.kp, gains.kv
            kp_scale, kv_scale  a factor on the scenario's kp or kv vector
                                (after the other overrides)
  VALUES  separated by ',' or ';' outside brackets; each a TOML value as in
          --set: a number, a [vector], a \"string\" (or a bare word)

  --grid kp_scale=0.25,0.5,1,2 --grid kv_scale=0.5,1,2             (12 runs)
  --grid 'kp=[800,600,200];[26400,22400,1700];[99400,65400,33400]'
  --grid 'kv=[40,40,40];[140,80,80]'                              (6 runs)

Sweep file (--sweep FILE.toml), the same in TOML; --grid flags add axes:
  scenario = \"proj2_tuned\"     # optional; the SCENARIO argument wins
  [set]                        # fixed overrides of every run (--set adds)
  duration = 5.0
  [grid]                       # each key: the array of values to try
  \"gains.kp\" = [[800, 600, 200], [26400, 22400, 1700]]
  kv_scale = [0.5, 1, 2]

Runs are numbered from 000 in grid order, the last axis varying fastest
(the file's axes in key order, then the --grid flags). DIR gets
runs/NNN.mcap, sweep.parquet and sweep.csv (one row per run: run, file,
one column per swept key, gains_kp, gains_kv, status, within_limits,
pareto, best, then the metrics: rms_error, max_abs_error, rms_position,
rms_x ..., rms_qK, max_abs_qK, peak_torque_share[_qK], violations,
violation_samples[_KIND], ...), SWEEP.md and sweep_tradeoff.png.

The best run has the lowest --minimize metric (default rms_error: RMS of
the tool's position error |e_xy| where the log has poses, else of the joint
error vector) among the runs that violate none of --limits (default torque:
the commanded torque stays within tau_max; the model's velocity and
acceleration limits are the trajectory planner's and the start transient
of every proj2 run exceeds them, see --limits all). A run that diverges is
kept in the table with status `diverged`.

Exit codes: 0 success (also when no run is within the limits: see `best`
in --json), 1 error (bad grid or scenario value, I/O; nothing is recorded
when a run's scenario is invalid), 2 usage.";

/// Arguments of `sweep`.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Scenario: a built-in name (puma-record --list) or a scenario file (default: the sweep file's).
    pub scenario: Option<String>,
    /// Values to sweep, KEY=V1,V2,... (repeatable; see below).
    #[arg(long, short = 'g', value_name = "KEY=VALUES")]
    pub grid: Vec<String>,
    /// A sweep file in TOML (tables set and grid, key scenario; see below).
    #[arg(long, value_name = "FILE")]
    pub sweep: Option<PathBuf>,
    /// Fixed override of every run, KEY=VALUE as in puma-record --set (repeatable).
    #[arg(long, value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output directory (created if missing).
    #[arg(short, long, value_name = "DIR", required_unless_present = "dry_run")]
    pub output: Option<PathBuf>,
    /// Runs recorded at once (default: the number of cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// First stamp of every recording, Unix seconds (fixed, so a sweep is reproducible).
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_START_TIME_S)]
    pub start_time: f64,
    /// The metric the best run minimizes (a column of sweep.parquet).
    #[arg(long, value_name = "METRIC", default_value = "rms_error")]
    pub minimize: String,
    /// Limits the best run must stay within: position, velocity, acceleration, torque (comma-separated) or all.
    #[arg(long, value_name = "KINDS", default_value = "torque")]
    pub limits: String,
    /// Replace the outputs of an earlier sweep in DIR.
    #[arg(long)]
    pub force: bool,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
    /// List the runs and their overrides, record nothing.
    #[arg(long)]
    pub dry_run: bool,
}

/// One run to record.
struct Job {
    label: String,
    scenario: Scenario,
    file: String,
}

/// The scenario and grid these flags (and the sweep file) ask for.
fn plan(args: &SweepArgs) -> Result<(String, Vec<String>, Grid)> {
    let file = match &args.sweep {
        Some(p) => {
            let text = std::fs::read_to_string(p).with_context(|| p.display().to_string())?;
            SweepFile::from_toml_str(&text, &p.display().to_string())?
        }
        None => SweepFile::default(),
    };
    let mut grid = file.grid;
    for a in Grid::from_args(&args.grid)?.axes {
        grid.push(a)?;
    }
    if grid.is_empty() {
        bail!("nothing to sweep: give --grid KEY=VALUES (or a sweep file with a [grid] table); see --help");
    }
    let Some(scenario) = args.scenario.clone().or(file.scenario) else {
        bail!("no scenario: name one (a built-in or a file), or put `scenario = \"...\"` in the sweep file");
    };
    let mut set = file.set;
    set.extend(args.set.iter().cloned());
    Ok((scenario, set, grid))
}

/// Loads (and so validates) the scenario of every run before any is recorded.
fn jobs_of(spec: &str, set: &[String], grid: &Grid) -> Result<Vec<Job>> {
    let n = grid.len()?;
    let width = (n.saturating_sub(1)).to_string().len().max(3);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let label = grid.label(i);
        let ctx = || format!("run {i:0width$} ({label})");
        let mut overrides = set.to_vec();
        overrides.extend(grid.set_overrides(i));
        let mut scenario = Scenario::load(spec, &overrides).with_context(ctx)?;
        let scales = grid
            .scale_overrides(
                i,
                scenario.gains.kp.as_slice(),
                scenario.gains.kv.as_slice(),
            )
            .with_context(ctx)?;
        if !scales.is_empty() {
            overrides.extend(scales);
            scenario = Scenario::load(spec, &overrides).with_context(ctx)?;
        }
        out.push(Job {
            label,
            scenario,
            file: format!("runs/{i:0width$}.mcap"),
        });
    }
    Ok(out)
}

fn bar(total: u64, quiet: bool) -> ProgressBar {
    let b = super::progress::bar(
        total,
        quiet,
        "{prefix} [{elapsed_precise}] [{bar:30}] {percent:>3}% {msg}, ETA {eta}",
    );
    b.set_prefix("sweep");
    b
}

/// Records and analyzes one run: its row, or the error that ends the sweep.
fn run_one(
    job: &Job,
    dir: &Path,
    opts: RecordOptions,
    force: bool,
    stop: &AtomicBool,
    bar: &ProgressBar,
    read: &crate::ingest::ReadOptions,
) -> Result<Row> {
    let path = dir.join(&job.file);
    let ticks = job.scenario.ticks();
    let mut last = 0;
    let recorded = record_to_path(&job.scenario, &path, opts, force, stop, &mut |done, _| {
        bar.inc(done.saturating_sub(last));
        last = done;
    });
    bar.inc(ticks.saturating_sub(last));
    let mut row = Row::new(job.file.clone(), &job.scenario);
    match recorded {
        Ok(_) => {}
        Err(pumalab::error::Error::NonFinite(what)) => {
            row.status = "diverged".into();
            row.error = Some(format!("non-finite value in {what}"));
            if force {
                // An earlier sweep's recording would not be this run's.
                let _ = std::fs::remove_file(&path);
            }
            bar.inc(ticks);
            return Ok(row);
        }
        Err(e) => {
            // The error names the file.
            return Err(anyhow!(e).context(format!("recording {}", job.label)));
        }
    }
    let log = Log::open_with(&path, read).with_context(|| path.display().to_string())?;
    let (report, _) = analyze_log(&log, &AnalyzeOptions::default())?;
    bar.inc(ticks);
    row.report = Some(report);
    Ok(row)
}

/// Runs `sweep`.
pub fn run(args: &SweepArgs, ctx: &Context) -> Result<Status> {
    let started = Instant::now();
    let (spec, set, grid) = plan(args)?;
    let limits = sweep::parse_limit_kinds(&args.limits)?;
    if !sweep::metric_names(3).contains(&args.minimize) {
        bail!(
            "--minimize {}: not a metric; the metrics are: {}",
            args.minimize,
            sweep::metric_names(3).join(", ")
        );
    }
    let jobs = jobs_of(&spec, &set, &grid)?;
    if args.dry_run {
        print_dry_run(&jobs, &grid)?;
        return Ok(Status::Success);
    }
    let threads = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        bail!("--jobs 0: give at least 1");
    }
    if !(args.start_time.is_finite() && (0.0..4.0e9).contains(&args.start_time)) {
        bail!(
            "--start-time {}: expected Unix seconds between 0 and 4e9",
            args.start_time
        );
    }
    let Some(dir) = &args.output else {
        bail!("give the output directory with -o DIR")
    };
    prepare_dir(dir, &jobs, args.force)?;
    let rows = record_all(&jobs, dir, args, threads, ctx)?;
    let summary = Summary::new(
        &spec,
        &set,
        &grid,
        rows,
        &args.minimize,
        &limits,
        args.start_time,
    );
    let mut warnings: Vec<&String> = summary
        .rows
        .iter()
        .filter_map(|r| r.report.as_ref())
        .flat_map(|r| &r.analysis.warnings)
        .collect();
    warnings.sort();
    warnings.dedup();
    for w in warnings {
        ctx.warn(w);
    }
    let figure = write_outputs(&summary, dir)?;
    print_result(&summary, dir, figure.as_deref(), args.json)?;
    let diverged = summary.rows.iter().filter(|r| r.report.is_none()).count();
    if diverged > 0 {
        ctx.warn(format!(
            "{diverged} of {} runs diverged (status `diverged` in the table)",
            summary.rows.len()
        ));
    }
    ctx.note(format!(
        "{} runs in {:.1} s on {} threads: {}",
        summary.rows.len(),
        started.elapsed().as_secs_f64(),
        threads.min(jobs.len()),
        dir.join("SWEEP.md").display()
    ));
    Ok(Status::Success)
}

/// `--dry-run`: each run's file, grid point and gains, one a line.
fn print_dry_run(jobs: &[Job], grid: &Grid) -> Result<()> {
    let mut out = String::new();
    for (i, j) in jobs.iter().enumerate() {
        let _ = writeln!(
            out,
            "{}\t{}\tkp {:?}\tkv {:?}",
            j.file,
            grid.label(i),
            j.scenario.gains.kp.as_slice(),
            j.scenario.gains.kv.as_slice()
        );
    }
    print_stdout(&out)
}

/// Refuses to replace an earlier sweep's outputs without `force`, then
/// creates `DIR/runs`.
fn prepare_dir(dir: &Path, jobs: &[Job], force: bool) -> Result<()> {
    if !force {
        let taken: Vec<String> = OUTPUTS
            .iter()
            .map(|s| s.to_string())
            .chain(jobs.iter().map(|j| j.file.clone()))
            .filter(|f| dir.join(f).exists())
            .collect();
        if let Some(first) = taken.first() {
            bail!("{}: exists ({} of the sweep's outputs do); pass --force to replace them, or choose another -o", dir.join(first).display(), taken.len());
        }
    }
    std::fs::create_dir_all(dir.join("runs"))
        .with_context(|| dir.join("runs").display().to_string())
}

/// Records and analyzes every run on `threads` workers, each taking the
/// next job; the rows in job order. The first error (or a cancel) stops
/// the workers and is returned.
fn record_all(
    jobs: &[Job],
    dir: &Path,
    args: &SweepArgs,
    threads: usize,
    ctx: &Context,
) -> Result<Vec<Row>> {
    let opts = RecordOptions::default().start_time_ns((args.start_time * 1e9).round() as u64);
    let total: u64 = jobs.iter().map(|j| 2 * j.scenario.ticks()).sum();
    let b = bar(total, ctx.quiet);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    // Ctrl-C (see `pumalab::cancel`) stops the recordings, which are then not written.
    let stop = pumalab::cancel::flag();
    let failed = AtomicBool::new(false);
    let slots: Vec<Mutex<Option<Result<Row>>>> = jobs.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|s| {
        for _ in 0..threads.clamp(1, jobs.len()) {
            s.spawn(|| loop {
                if failed.load(Ordering::Relaxed) || pumalab::cancel::is_requested() {
                    break;
                }
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let r = run_one(job, dir, opts, args.force, stop, &b, &ctx.read);
                failed.fetch_or(r.is_err(), Ordering::Relaxed);
                if let Ok(mut slot) = slots[i].lock() {
                    *slot = Some(r);
                }
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                b.set_message(format!("{n}/{} runs", jobs.len()));
            });
        }
    });
    b.finish_and_clear();
    pumalab::cancel::check()?;
    let mut rows = Vec::with_capacity(jobs.len());
    for slot in slots {
        match slot.into_inner().ok().flatten() {
            Some(r) => rows.push(r?),
            None if failed.load(Ordering::Relaxed) => continue,
            None => bail!("a worker thread failed"),
        }
    }
    if rows.len() < jobs.len() {
        bail!("the sweep stopped after an error");
    }
    Ok(rows)
}

/// Writes `sweep.parquet`, `sweep.csv`, the trade-off figure (removing an
/// earlier one when there is none) and `SWEEP.md`; returns the figure's
/// file name.
fn write_outputs(summary: &Summary, dir: &Path) -> Result<Option<String>> {
    let mut df = table::frame(summary)?;
    crate::export::write_frame(
        &mut df,
        &dir.join("sweep.parquet"),
        crate::export::Format::Parquet,
    )?;
    crate::export::write_frame(&mut df, &dir.join("sweep.csv"), crate::export::Format::Csv)?;
    let figure = tradeoff(summary, dir)?;
    if figure.is_none() {
        // Only reachable with --force (or on a fresh DIR): an earlier sweep's figure would not match.
        let stale = dir.join("sweep_tradeoff.png");
        if stale.exists() {
            std::fs::remove_file(&stale).with_context(|| stale.display().to_string())?;
        }
    }
    atomic::write(
        &dir.join("SWEEP.md"),
        markdown::markdown(summary, figure.as_deref()).as_bytes(),
    )?;
    Ok(figure)
}

/// Prints the `--json` document, or the best run's line and the files written.
fn print_result(summary: &Summary, dir: &Path, figure: Option<&str>, json: bool) -> Result<()> {
    let mut out = String::new();
    if json {
        let doc = table::json(summary, dir, figure);
        let _ = writeln!(out, "{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let _ = writeln!(out, "{}", summary.best_line());
        for f in OUTPUTS
            .iter()
            .filter(|f| **f != "sweep_tradeoff.png" || figure.is_some())
        {
            let _ = writeln!(out, "{}", dir.join(f).display());
        }
    }
    print_stdout(&out)
}

/// The trade-off figure: objective against peak torque share; returns its file name.
fn tradeoff(s: &Summary, dir: &Path) -> Result<Option<String>> {
    // Errors in mm and mrad, as the report's figures show them.
    let label = s.objective_label();
    let (scale, y_label) = if let Some(l) = label.strip_suffix("[m]") {
        (1e3, format!("{l}[mm]"))
    } else if let Some(l) = label.strip_suffix("[rad]") {
        (1e3, format!("{l}[mrad]"))
    } else {
        (1.0, label)
    };
    let points = s
        .rows
        .iter()
        .zip(&s.outcomes)
        .enumerate()
        .map(|(i, (r, o)): (usize, (&Row, &Outcome))| TradeoffPoint {
            label: if Some(i) == s.best {
                format!("{} (best)", r.run_name())
            } else if s.pareto.contains(&i) {
                r.run_name()
            } else {
                String::new()
            },
            peak_torque_share: o.peak_torque_share,
            error: scale * o.objective,
            within_limits: o.within_limits,
        })
        .collect();
    let limits = s
        .limits
        .iter()
        .map(|k| sweep::kind_name(*k))
        .collect::<Vec<_>>()
        .join(", ");
    let t = Tradeoff {
        file_stem: "sweep_tradeoff".into(),
        title: format!("Sweep of {}: {} against peak torque share, {} runs", s.scenario, s.objective, s.rows.len()),
        y_label,
        within_label: format!("within the {limits} limits"),
        other_label: format!("violates a {limits} limit"),
        caption: format!("Each point is one run (labels: the Pareto front, by run number); lower and further left is better. Swept: {}.", s.grid.axes.iter().map(|a| a.name.as_str()).collect::<Vec<_>>().join(", ")),
        points,
    };
    Ok(render_tradeoff(&t, dir)?.map(|r| r.file))
}
