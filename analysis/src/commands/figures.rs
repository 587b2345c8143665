//! `puma-analyze figures PATH... -o DIR`: the report's figures of each run
//! (and the comparisons between runs), rendered from the logs, with a
//! caption list (`CAPTIONS.md`) mapping file names to the lab report's
//! figure numbers.

use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Result;

use super::{expand_paths, Context, RunArgs, Status};
use crate::atomic;
use crate::report::{analyze_runs, captions_markdown, render_all};

/// Arguments of `figures`.
#[derive(Debug, Clone, clap::Args)]
pub struct FiguresArgs {
    /// Logs: MCAP files, ROS 1 bags, rosbag2 .db3 files or bag directories
    /// (mcap or sqlite3), or directories holding any of them.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Output directory (created if missing); figures in it are replaced.
    #[arg(short, long, default_value = "figures")]
    pub output: PathBuf,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Print JSON: the figures (file, caption, report figure), the `runs`
    /// (source, name and the stem their figures are named after), `partial`
    /// and the `warnings`.
    #[arg(long)]
    pub json: bool,
    /// Topics, joints, limits and model, as for `analyze`.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Runs `figures`.
pub fn run(args: &FiguresArgs, ctx: &Context) -> Result<Status> {
    let out = render(args, ctx)?;
    let mut stdout = std::io::stdout().lock();
    if args.json {
        writeln!(stdout, "{}", serde_json::to_string_pretty(&out)?)?;
    } else {
        for f in out["figures"].as_array().into_iter().flatten() {
            let file = f["file"].as_str().unwrap_or_default();
            writeln!(stdout, "{}", args.output.join(file).display())?;
        }
    }
    ctx.note(format!(
        "{} figures in {}",
        out["figures"].as_array().map_or(0, |f| f.len()),
        args.output.display()
    ));
    Ok(Status::partial_if(out["partial"] == true))
}

/// Renders the figures and `CAPTIONS.md` into `args.output`, and returns
/// what `--json` prints: `{"figures", "runs", "partial", "warnings"}`.
pub fn render(args: &FiguresArgs, ctx: &Context) -> Result<serde_json::Value> {
    let paths = expand_paths(&args.paths)?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let runs = analyze_runs(&paths, &args.run.options()?, &ctx.read, jobs, &|_| {})?;
    // What could not be read is said (stderr and JSON), as by `analyze`,
    // and makes the result partial.
    let warnings: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            let source = &r.report.source;
            r.report
                .analysis
                .warnings
                .iter()
                .map(move |w| format!("{source}: {w}"))
        })
        .collect();
    warnings.iter().for_each(|w| ctx.warn(w));
    let partial = runs.iter().any(|r| r.report.partial);
    let figs = render_all(&runs, &args.output, jobs)?;
    atomic::write(
        &args.output.join("CAPTIONS.md"),
        captions_markdown(&figs).as_bytes(),
    )?;
    // Which run each stem is: figures are named `{stem}_{kind}.png`.
    let named: Vec<_> = runs
        .iter()
        .zip(crate::report::run_stems(&runs))
        .map(|(r, stem)| serde_json::json!({"source": r.report.source, "name": r.report.name, "stem": stem}))
        .collect();
    Ok(
        serde_json::json!({ "figures": figs, "runs": named, "partial": partial, "warnings": warnings }),
    )
}
