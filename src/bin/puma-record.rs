//! `puma-record`: simulate a scenario and record the run as a ROS 2 MCAP bag.
//! Wiring only: arguments, signals and the progress bar; the work is
//! [`pumalab::record::record_to_path`].

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{bail, Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pumalab::error::Error;
use pumalab::model::{Model, BUILTIN_MODELS};
use pumalab::record::{record_to_path, RecordOptions, RecordSummary};
use pumalab::scenario::{Scenario, BUILTIN_SCENARIOS};

const EXIT_CODES: &str = "\
Exit status:
  0    the run was recorded
  1    bad scenario, bad --set, unreadable input, or a write error (nothing is left under the target name)
  2    bad command line
  130  stopped by SIGINT (Ctrl-C): the file is finished and valid, with what was simulated
  143  stopped by SIGTERM: likewise

A killed process (SIGKILL, power loss) leaves NAME.mcap.XXXXXX.partial beside the
target; `puma-analyze recover` turns it into a valid file.";

/// Simulate a scenario of the planar Puma and record the run as a ROS 2 bag (MCAP).
#[derive(Debug, Parser)]
#[command(name = "puma-record", version, after_help = EXIT_CODES)]
struct Args {
    /// Scenario file path, or a built-in name (see --list).
    #[arg(required_unless_present_any = ["all", "list", "urdf"])]
    scenario: Option<String>,
    /// Output file (default: NAME.mcap in the current directory); with --all, a directory.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Override a scenario value: KEY is its dotted key, VALUE TOML (e.g. gains.kp=[800,600,200]).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Record every built-in scenario into the -o directory.
    #[arg(long, conflicts_with = "scenario")]
    all: bool,
    /// List the built-in scenarios and exit.
    #[arg(long)]
    list: bool,
    /// Print the URDF of a model (built-in name or TOML path; default puma560_planar) and exit.
    #[arg(
        long,
        value_name = "MODEL",
        num_args = 0..=1,
        default_missing_value = "puma560_planar",
        conflicts_with_all = ["scenario", "all", "list"]
    )]
    urdf: Option<String>,
    /// Stamp of simulation time 0, Unix time in seconds (default: now). Fixed, it makes the output byte-identical.
    #[arg(long, value_name = "SECONDS")]
    start_time: Option<f64>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
    /// Print the summary of each recording as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar, no summary on stderr.
    #[arg(short, long)]
    quiet: bool,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let signal = Arc::new(AtomicUsize::new(0));
    match run(&args, &signal) {
        Ok(true) => {
            let code = match signal.load(Ordering::Relaxed) as i32 {
                signal_hook::consts::SIGTERM => 143,
                _ => 130,
            };
            ExitCode::from(code as u8)
        }
        Ok(false) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!(
                "puma-record: error: {}",
                pumalab::error::chain_message(e.chain())
            );
            ExitCode::from(1)
        }
    }
}

fn start_time_ns(arg: Option<f64>) -> Result<u64> {
    match arg {
        Some(s) if s.is_finite() && s >= 0.0 && s < 4.0e9 => Ok((s * 1e9).round() as u64),
        Some(s) => bail!("--start-time {s}: expected Unix seconds between 0 and 4e9"),
        None => Ok(SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0)),
    }
}

/// Returns whether a signal stopped the run.
fn run(args: &Args, signal: &Arc<AtomicUsize>) -> Result<bool> {
    if args.list {
        list_scenarios();
        return Ok(false);
    }
    if let Some(spec) = &args.urdf {
        print!("{}", pumalab::urdf::to_urdf(&urdf_model(spec)?));
        return Ok(false);
    }
    let stop = stop_on_signals(signal)?;
    let opts = RecordOptions::default().start_time_ns(start_time_ns(args.start_time)?);
    let scenarios = load_jobs(args)?;
    for (s, out) in &scenarios {
        let summary = record_one(s, out, opts, args, &stop)?;
        if args.json {
            println!("{}", serde_json::to_string(&summary)?);
        }
        if !args.quiet {
            eprintln!(
                "{}: {} {} ticks, {} messages, {:.3} s simulated, {:.1} MB",
                out.display(),
                if summary.interrupted {
                    "INTERRUPTED after"
                } else {
                    "recorded"
                },
                summary.ticks,
                summary.messages,
                summary.duration_s,
                summary.bytes as f64 / 1e6
            );
        }
        if summary.interrupted {
            let sig = if signal.load(Ordering::Relaxed) as i32 == signal_hook::consts::SIGTERM {
                "SIGTERM"
            } else {
                "SIGINT"
            };
            eprintln!("puma-record: stopped by {sig}: {} holds the first {:.3} s of {} and is a valid, finished file", out.display(), summary.duration_s, s.name);
            return Ok(true);
        }
    }
    Ok(false)
}

/// `--list`: each built-in scenario with its description.
fn list_scenarios() {
    for (name, text) in BUILTIN_SCENARIOS {
        let desc = text
            .lines()
            .find_map(|l| l.strip_prefix("description = "))
            .unwrap_or("")
            .trim_matches('"');
        println!("{name:<16} {desc}");
    }
}

/// The model `--urdf` names: a built-in name or a TOML path.
fn urdf_model(spec: &str) -> Result<Model> {
    if BUILTIN_MODELS.iter().any(|(n, _)| *n == spec) {
        return Ok(Model::builtin(spec)?);
    }
    Model::from_file(Path::new(spec)).with_context(|| {
        let names: Vec<&str> = BUILTIN_MODELS.iter().map(|(n, _)| *n).collect();
        format!(
            "--urdf {spec}: not a built-in model ({}) nor a readable model file",
            names.join(", ")
        )
    })
}

/// Installs the SIGINT and SIGTERM handlers: they store the signal in
/// `signal` and set the returned flag, which ends the run after its tick.
fn stop_on_signals(signal: &Arc<AtomicUsize>) -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let (stop, signal) = (stop.clone(), signal.clone());
        // SAFETY: the handler only stores into atomics, which is async-signal-safe.
        unsafe {
            signal_hook::low_level::register(sig, move || {
                signal.store(sig as usize, Ordering::Relaxed);
                stop.store(true, Ordering::Relaxed);
            })
        }
        .context("installing the signal handler")?;
    }
    Ok(stop)
}

/// The scenarios to record and their output files, all loaded and checked
/// (no existing output without `--force`) before anything is recorded.
fn load_jobs(args: &Args) -> Result<Vec<(Scenario, PathBuf)>> {
    let jobs: Vec<(String, PathBuf)> = if args.all {
        let dir = args.output.clone().unwrap_or_else(|| PathBuf::from("runs"));
        BUILTIN_SCENARIOS
            .iter()
            .map(|(n, _)| (n.to_string(), dir.join(format!("{n}.mcap"))))
            .collect()
    } else {
        let spec = args.scenario.clone().unwrap_or_default();
        let stem = Path::new(&spec)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or(spec.clone());
        vec![(
            spec,
            args.output
                .clone()
                .unwrap_or_else(|| PathBuf::from(format!("{stem}.mcap"))),
        )]
    };
    let scenarios: Vec<(Scenario, PathBuf)> = jobs
        .into_iter()
        .map(|(spec, out)| Ok((Scenario::load(&spec, &args.set)?, out)))
        .collect::<Result<_, pumalab::Error>>()?;
    for (s, out) in &scenarios {
        if out.exists() && !args.force {
            bail!(
                "{}: exists; pass --force to overwrite it (scenario {})",
                out.display(),
                s.name
            );
        }
    }
    Ok(scenarios)
}

fn record_one(
    s: &Scenario,
    out: &Path,
    opts: RecordOptions,
    args: &Args,
    stop: &AtomicBool,
) -> Result<RecordSummary> {
    let started = Instant::now();
    let mut bar: Option<ProgressBar> = None;
    let mut progress = |done: u64, total: u64| {
        if args.quiet {
            return;
        }
        if bar.is_none() && started.elapsed() > Duration::from_secs(1) {
            let b = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {percent}% sim, ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.set_message(s.name.clone());
            bar = Some(b);
        }
        if let Some(b) = &bar {
            b.set_position(done);
        }
    };
    let r = record_to_path(s, out, opts, args.force, stop, &mut progress).map_err(|e| match e {
        // The message names the file already.
        e @ (Error::Io { .. } | Error::Output(_)) => {
            anyhow::Error::new(e).context(format!("recording {}", s.name))
        }
        e => anyhow::Error::new(e).context(format!("recording {} to {}", s.name, out.display())),
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    r
}
