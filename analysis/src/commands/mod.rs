//! The subcommands of `puma-analyze`, one file each (see [`crate::cli`]),
//! and what they share, so that no command imports another: the
//! [`Context`] of global flags, the [`Status`] a command ends with, the
//! flags of a run ([`RunArgs`]), the expansion of directories into runs
//! ([`expand_paths`]), printing to stdout ([`print_stdout`],
//! [`is_broken_pipe`]) and the formatting of times and sizes.

pub mod analyze;
pub mod cat;
pub mod compare;
pub mod convert;
pub mod export;
pub mod figures;
pub mod fleet_table;
pub mod info;
pub mod interrupt;
pub mod progress;
pub mod recover;
pub mod report;
pub mod sweep;

use std::fmt::Display;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use chrono::DateTime;

use crate::metrics::Limits;
use crate::runlog::AnalyzeOptions;
use anyhow::{bail, Context as _, Result};

/// The flags that `analyze` and `compare` share: which channels hold the
/// run's actual and reference joint states and tool poses (by default
/// chosen from the file's parameters, then by name and type), and the bound
/// of the lag search.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct TopicArgs {
    /// Actual joint-state topic (JointState, JointTrajectory or JointTrajectoryControllerState).
    #[arg(long, value_name = "TOPIC")]
    pub actual: Option<String>,
    /// Joint reference topic.
    #[arg(long, value_name = "TOPIC")]
    pub reference: Option<String>,
    /// Actual tool pose topic (geometry_msgs/msg/PoseStamped).
    #[arg(long, value_name = "TOPIC")]
    pub pose: Option<String>,
    /// Desired tool pose topic (geometry_msgs/msg/PoseStamped).
    #[arg(long, value_name = "TOPIC")]
    pub pose_reference: Option<String>,
    /// Largest |lag| searched, s (default: the smallest of 1 s, a quarter of
    /// the reference's dominant period and a quarter of the run).
    ///
    /// The lag of the actual behind the reference (lag_s, positive: the
    /// actual lags) is the shift that maximises their correlation within
    /// +-SECONDS, refined to a fraction of a sample; of peaks as high as the
    /// best (a periodic signal's peaks repeat every period) the one nearest zero.
    /// The quarter period of the default is where the reference's
    /// autocorrelation first reaches zero; a bound given here is still at
    /// most a quarter of the run. The lag is null, with lag_reason saying why, when
    /// a signal does not move, when the correlation peaks below 0.5, or
    /// when the best correlation lies at the bound.
    #[arg(long, value_name = "SECONDS", value_parser = positive_seconds)]
    pub max_lag: Option<f64>,
}

/// A positive, finite number of seconds.
fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is not a positive number of seconds")),
        Err(e) => Err(e.to_string()),
    }
}

impl TopicArgs {
    /// Analysis options with these topics and everything else at its default.
    pub fn options(&self) -> AnalyzeOptions {
        AnalyzeOptions {
            actual: self.actual.clone(),
            reference: self.reference.clone(),
            pose: self.pose.clone(),
            pose_reference: self.pose_reference.clone(),
            max_lag_s: self.max_lag,
            ..AnalyzeOptions::default()
        }
    }
}

/// The flags that say what a run is, shared by `analyze`, `compare` and
/// `figures`: its topics, the joints analyzed, their limits, the model and
/// the robot description.
///
/// Limits, per kind: a flag, else the file's pumalab metadata, else the
/// URDF's `<limit>` (`--urdf`, else the log's `/robot_description`):
/// lower/upper (not for continuous joints), velocity, effort as the torque
/// limit; `analyze --json` says in `limits_source` where each came from.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunArgs {
    /// Which topics hold the run (default: chosen from the file).
    #[command(flatten)]
    pub topics: TopicArgs,
    /// Joints to analyze, comma-separated (default: the file's, or the actual topic's first message).
    #[arg(long, value_delimiter = ',')]
    pub joints: Option<Vec<String>>,
    /// Lower joint limits, rad (one for all or one per joint, comma-separated; default: the file's metadata, else the URDF).
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "RAD"
    )]
    pub q_min: Option<Vec<f64>>,
    /// Upper joint limits, rad.
    #[arg(
        long,
        value_delimiter = ',',
        allow_hyphen_values = true,
        value_name = "RAD"
    )]
    pub q_max: Option<Vec<f64>>,
    /// Velocity limits, rad/s.
    #[arg(long, value_delimiter = ',', value_name = "RAD_PER_S")]
    pub qd_max: Option<Vec<f64>>,
    /// Acceleration limits, rad/s^2.
    #[arg(long, value_delimiter = ',', value_name = "RAD_PER_S2")]
    pub qdd_max: Option<Vec<f64>>,
    /// Jerk limits for the jerk-limited minimum time, rad/s^3 (default: 10 x qdd_max per s).
    #[arg(long, value_delimiter = ',', value_name = "RAD_PER_S3")]
    pub qddd_max: Option<Vec<f64>>,
    /// Torque limits, N m.
    #[arg(long, value_delimiter = ',', value_name = "NM")]
    pub tau_max: Option<Vec<f64>>,
    /// Model for singularity measures (built-in name or TOML file) when the log carries none.
    #[arg(long)]
    pub model: Option<String>,
    /// URDF file of the arm, instead of the log's /robot_description: its chain gives the
    /// singularity measures and, for logs without pose topics, the tool-space error and path
    /// (FK of q and q_d); its <limit>s the limits no flag or metadata gives. Singularity
    /// measures come from --model, else --urdf, else the model attachment, else /robot_description.
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<std::path::PathBuf>,
    /// Tip link of the URDF chain (default: the end of the chain through the analyzed joints,
    /// continued through fixed joints, e.g. tool0).
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// Threshold of the smallest singular value of J: the time spent below it is reported.
    #[arg(long, value_name = "THRESHOLD", default_value_t = crate::metrics::singularity::DEFAULT_SIGMA_MIN, value_parser = positive_number)]
    pub sigma_min: f64,
}

/// A positive, finite number.
fn positive_number(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is not a positive number")),
        Err(e) => Err(e.to_string()),
    }
}

impl RunArgs {
    /// The library options these flags ask for.
    pub fn options(&self) -> Result<AnalyzeOptions> {
        let check =
            |name: &str, v: &Option<Vec<f64>>, positive: bool| -> Result<Option<Vec<f64>>> {
                if let Some(v) = v {
                    if let Some(x) = v
                        .iter()
                        .find(|x| !x.is_finite() || (positive && **x <= 0.0))
                    {
                        bail!(
                            "--{name}: {x} is not a {}number",
                            if positive { "positive " } else { "finite " }
                        );
                    }
                }
                Ok(v.clone())
            };
        Ok(AnalyzeOptions {
            joints: self.joints.clone(),
            limits: Limits {
                q_min: check("q-min", &self.q_min, false)?,
                q_max: check("q-max", &self.q_max, false)?,
                qd_max: check("qd-max", &self.qd_max, true)?,
                qdd_max: check("qdd-max", &self.qdd_max, true)?,
                qddd_max: check("qddd-max", &self.qddd_max, true)?,
                tau_max: check("tau-max", &self.tau_max, true)?,
            },
            model: self.model.clone(),
            urdf: self.urdf.clone(),
            tip: self.tip.clone(),
            sigma_threshold: Some(self.sigma_min),
            series_columns: None,
            ..self.topics.options()
        })
    }
}

/// Global flags, passed to every command.
#[derive(Debug, Clone, Default)]
pub struct Context {
    /// Suppress warnings.
    pub quiet: bool,
    /// How logs are opened (`--msg-path`): every `Log::open_with` of a command.
    pub read: crate::ingest::ReadOptions,
    /// Where warnings go instead of stderr, when set (an embedding such as
    /// the Python bindings, which hands them to its own warning system).
    pub collect: Option<Warnings>,
}

/// The warnings of a command, collected in the order they were made
/// (shared between threads: a command may warn from its workers).
#[derive(Debug, Clone, Default)]
pub struct Warnings(std::sync::Arc<std::sync::Mutex<Vec<String>>>);

impl Warnings {
    /// Adds one.
    pub fn push(&self, msg: String) {
        self.0.lock().unwrap_or_else(|e| e.into_inner()).push(msg);
    }

    /// Those collected so far, removed.
    pub fn take(&self) -> Vec<String> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl Context {
    /// Print a warning on stderr unless quiet (or collect it, see
    /// [`Context::collect`]).
    pub fn warn(&self, msg: impl Display) {
        if let Some(c) = &self.collect {
            c.push(msg.to_string());
        } else if !self.quiet {
            let _ = writeln!(std::io::stderr(), "warning: {msg}");
        }
    }

    /// Print a note (a summary line) on stderr unless quiet.
    pub fn note(&self, msg: impl Display) {
        if !self.quiet {
            let _ = writeln!(std::io::stderr(), "{msg}");
        }
    }
}

/// How a command that ran to its end went (errors are `Err`, status
/// [`EXIT_ERROR`]); the exit codes are listed in [`crate::cli`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Exit 0.
    Success,
    /// Exit 3: a limit was violated.
    Violation,
    /// Exit 4: part of the input could not be read.
    Partial,
}

/// Exit status for errors.
pub const EXIT_ERROR: u8 = 1;

impl Status {
    /// The process exit status.
    pub fn code(self) -> u8 {
        match self {
            Status::Success => 0,
            Status::Violation => 3,
            Status::Partial => 4,
        }
    }

    /// `Partial` if `partial`, else `Success`.
    pub fn partial_if(partial: bool) -> Self {
        if partial {
            Status::Partial
        } else {
            Status::Success
        }
    }
}

impl From<Status> for ExitCode {
    fn from(s: Status) -> Self {
        ExitCode::from(s.code())
    }
}

/// Whether `err` comes from writing to a closed pipe (directly, or
/// through serde_json's writer).
pub fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            || c.downcast_ref::<serde_json::Error>()
                .is_some_and(|e| e.io_error_kind() == Some(std::io::ErrorKind::BrokenPipe))
    })
}

/// Writes `text` to stdout; a closed pipe is an error the CLI ends quietly on.
pub fn print_stdout(text: &str) -> Result<()> {
    let mut o = std::io::stdout().lock();
    o.write_all(text.as_bytes())?;
    o.flush()?;
    Ok(())
}

/// Expands directories: a bag directory (with metadata.yaml) is one run;
/// another directory contributes its log files (`.mcap`, `.bag`, `.db3`,
/// each one run) and bag directories, in name order.
pub fn expand_paths(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() && !p.join("metadata.yaml").exists() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .with_context(|| p.display().to_string())?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|e| {
                    (e.is_file()
                        && e.extension()
                            .is_some_and(|x| x == "mcap" || x == "bag" || x == "db3"))
                        || (e.is_dir() && e.join("metadata.yaml").exists())
                })
                .collect();
            found.sort();
            if found.is_empty() {
                // Let the ingest layer say what is wrong with it.
                out.push(p.clone());
            }
            out.extend(found);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

/// A Unix time in ns as ISO 8601 UTC with nanoseconds
/// (`2024-05-01T12:00:00.000000000Z`).
pub fn iso8601_ns(t_ns: u64) -> String {
    let secs = (t_ns / 1_000_000_000) as i64;
    let nanos = (t_ns % 1_000_000_000) as u32;
    match DateTime::from_timestamp(secs, nanos) {
        Some(t) => t.format("%Y-%m-%dT%H:%M:%S%.9fZ").to_string(),
        None => format!("{t_ns} ns"),
    }
}

/// A duration in ns as seconds with 9 decimals.
pub fn seconds_ns(d_ns: u64) -> String {
    format!("{}.{:09}", d_ns / 1_000_000_000, d_ns % 1_000_000_000)
}

/// A byte count for people: `512 B`, `1.5 KiB`, `20.0 MiB`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [&str; 5] = ["KiB", "MiB", "GiB", "TiB", "PiB"];
    if n < 1024 {
        return format!("{n} B");
    }
    let mut v = n as f64 / 1024.0;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats() {
        assert_eq!(iso8601_ns(0), "1970-01-01T00:00:00.000000000Z");
        assert_eq!(
            iso8601_ns(1_700_000_000_123_456_789),
            "2023-11-14T22:13:20.123456789Z"
        );
        assert_eq!(seconds_ns(1_500_000_001), "1.500000001");
        assert_eq!(human_bytes(1536), "1.5 KiB");
        assert_eq!(human_bytes(10), "10 B");
    }
}
