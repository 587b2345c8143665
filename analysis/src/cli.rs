//! The `puma-analyze` command line, parsed: the clap definitions, the
//! global flags as the commands' [`Context`] ([`Cli::context`]) and what
//! each command writes ([`Command::output`], for the line of an
//! interrupted run). Each subcommand lives in its own file under
//! [`crate::commands`] with an `XArgs` struct and a `run(args, ctx)`
//! function returning a [`crate::commands::Status`]; adding one is a
//! variant in [`Command`] and an arm in `main.rs`'s dispatch.
//!
//! # Exit codes
//!
//! | code | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | error: bad input (not a log, missing topic, ...), I/O |
//! | 2 | usage: bad arguments (from clap) |
//! | 3 | a limit was violated (`analyze --fail-on-violation`) |
//! | 4 | partial result: the output is complete for what could be read, but part of the input could not be (truncated file, corrupt chunks, messages that do not decode) |
//! | 130, 143 | stopped by SIGINT, SIGTERM: nothing more written, no temporary file left (see [`crate::commands::interrupt`]) |
//!
//! A closed stdout (`puma-analyze cat ... | head`) ends the command quietly
//! with status 0.

use clap::{Parser, Subcommand};

use crate::commands::{self, Context};

/// The exit-code table, shown at the end of `--help`.
pub const EXIT_CODES_HELP: &str = "\
Exit codes:
  0  success
  1  error: bad input (not a log, missing topic, ...), I/O
  2  usage: bad arguments
  3  a limit was violated (analyze --fail-on-violation)
  4  partial result: part of the input could not be read (truncated file,
     corrupt chunks, undecodable messages); what could be read was output
  130  stopped by SIGINT (Ctrl-C), 143 by SIGTERM: one line says what was not
     written; no temporary file is left, older files are as they were";

/// Inspect, decode, analyze, export and plot robot logs (pumalab's and any
/// other), without ROS: MCAP files, rosbag2 bag directories (mcap or sqlite3
/// storage), bare .db3 files and ROS 1 .bag files.
#[derive(Debug, Parser)]
#[command(name = "puma-analyze", version, about, after_help = EXIT_CODES_HELP)]
pub struct Cli {
    /// Do not print warnings on stderr (errors are still printed).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Also look for ROS 2 message definitions in DIR (repeatable; searched
    /// in order, before the bundled Jazzy set): `DIR/<pkg>/msg/<Type>.msg`
    /// (a ROS `share/` directory) or `DIR/<pkg>/<Type>.msg`. For rosbag2
    /// sqlite3 bags that keep no definitions (Humble and earlier); MCAP
    /// files and ROS 1 bags carry their own.
    #[arg(long = "msg-path", value_name = "DIR", global = true)]
    pub msg_path: Vec<std::path::PathBuf>,
    /// Most bytes of one private temporary copy made to read a file, in
    /// the system's temporary directory (TMPDIR): a split rosbag2
    /// compressed whole (`.mcap.zstd`, `.db3.zstd`), decompressed; a WAL
    /// database without its -shm, copied with its -wal. Suffixes K, M, G
    /// (powers of 1024). Default 8G.
    #[arg(long = "scratch-limit", value_name = "BYTES", global = true, value_parser = parse_bytes)]
    pub scratch_limit: Option<u64>,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)]
pub enum Command {
    /// Show what a log holds: files, times, topics, compression, metadata,
    /// attachments (from the summary; a truncated file is scanned).
    #[command(after_help = EXIT_CODES_HELP)]
    Info(commands::info::InfoArgs),
    /// Print decoded messages as NDJSON, one line per message.
    #[command(after_help = EXIT_CODES_HELP)]
    Cat(commands::cat::CatArgs),
    /// Any log (ROS 1 bag, rosbag2 sqlite3 or MCAP) as one indexed MCAP file, bytes copied.
    #[command(after_help = EXIT_CODES_HELP)]
    Convert(commands::convert::ConvertArgs),
    /// Rewrite what can be read of a damaged MCAP file as a valid, indexed one.
    #[command(after_help = EXIT_CODES_HELP)]
    Recover(commands::recover::RecoverArgs),
    /// Tracking error, limit violations, t_f and singularity proximity of runs.
    #[command(after_help = EXIT_CODES_HELP)]
    Analyze(commands::analyze::AnalyzeArgs),
    /// Each topic as a table (Parquet or CSV), arrays flattened into named columns.
    #[command(after_help = EXIT_CODES_HELP)]
    Export(commands::export::ExportArgs),
    /// Render the report's figures of runs as PNG.
    #[command(after_help = EXIT_CODES_HELP)]
    Figures(commands::figures::FiguresArgs),
    /// The main job: record the built-in runs (or take --runs), analyze, plot, write REPORT.md.
    #[command(after_help = EXIT_CODES_HELP)]
    Report(commands::report::ReportArgs),
    /// Record every combination of a grid of scenario values (gains, ...), analyze them, pick the best.
    #[command(after_help = EXIT_CODES_HELP, after_long_help = commands::sweep::GRID_HELP)]
    Sweep(commands::sweep::SweepArgs),
    /// Runs' metrics side by side with their differences; overlay figures with -o.
    #[command(after_help = EXIT_CODES_HELP)]
    Compare(commands::compare::CompareArgs),
}

/// Exit status for usage errors.
pub const EXIT_USAGE: u8 = 2;

impl Cli {
    /// The global flags, as every command gets them.
    pub fn context(&self) -> Context {
        Context {
            quiet: self.quiet,
            read: crate::ingest::ReadOptions {
                msg_path: self.msg_path.clone(),
                scratch_bytes: self
                    .scratch_limit
                    .unwrap_or(crate::ingest::DEFAULT_SCRATCH_BYTES),
                ..Default::default()
            },
            collect: None,
        }
    }
}

impl Command {
    /// What the command writes to files, as the line of an interrupted run
    /// names it ([`crate::commands::interrupt::stopped_line`]); `None` for a
    /// command that only prints.
    pub fn output(&self) -> Option<String> {
        let d = |p: &std::path::Path| p.display().to_string();
        match self {
            Command::Convert(a) => Some(d(&a.output)),
            Command::Recover(a) => Some(d(&a.output)),
            Command::Export(a) => Some(format!("the tables of {} in {}", d(&a.path), d(&a.output))),
            Command::Figures(a) => Some(format!("the figures in {}", d(&a.output))),
            Command::Report(a) => Some(format!("the report in {}", d(&a.output))),
            Command::Sweep(a) => a
                .output
                .as_deref()
                .map(|o| format!("the sweep in {}", d(o))),
            Command::Analyze(a) => a.table.as_deref().map(d),
            Command::Compare(a) => a
                .output
                .as_deref()
                .map(|o| format!("the figures in {}", d(o))),
            Command::Info(_) | Command::Cat(_) => None,
        }
    }
}

/// A byte count: digits, optionally followed by K, M or G (powers of 1024).
fn parse_bytes(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let (digits, shift) = match t.char_indices().last() {
        Some((i, 'k' | 'K')) => (&t[..i], 10),
        Some((i, 'm' | 'M')) => (&t[..i], 20),
        Some((i, 'g' | 'G')) => (&t[..i], 30),
        _ => (t, 0),
    };
    let n: u64 = digits
        .parse()
        .map_err(|_| format!("`{s}` is no byte count (digits, then optionally K, M or G)"))?;
    n.checked_mul(1u64 << shift)
        .ok_or_else(|| format!("`{s}` is more bytes than fit in 64 bits"))
}
