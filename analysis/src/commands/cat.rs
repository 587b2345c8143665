//! `cat PATH [--topic T]... [--start S] [--end S] [--limit N]`: decoded
//! messages as NDJSON, one line per message, in log-time order:
//!
//! ```text
//! {"log_time":<ns>,"topic":"/joint_states","type":"sensor_msgs/msg/JointState","message":{...}}
//! ```
//!
//! `type` is the schema name (null without one); `message` follows the JSON
//! conventions of [`crate::cdr`] (NaN and infinities as strings, `uint8[]`
//! as arrays of numbers).
//!
//! Times `S`: a number of seconds (decimals allowed, exact to the ns) is
//! relative to the log's first message when below 1e9 and a Unix time when
//! at or above 1e9 (1e9 s is 2001-09-09); an RFC 3339 time
//! (`2024-05-01T12:00:00.5Z`) is absolute. `--start` is inclusive, `--end`
//! exclusive. `--limit` counts printed lines.
//!
//! A topic that is not in the log is an error (status 1) listing the
//! topics that are. Messages of channels that cannot be decoded are skipped
//! with one warning per channel; the status is then 4, as for a truncated
//! or corrupt input.

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context as _;

use super::{is_broken_pipe, Context, Status};
use crate::ingest::{Decoders, Log, MessageFilter};

/// Warnings printed per channel for messages that fail to decode.
const DECODE_WARNINGS_PER_CHANNEL: u64 = 3;

/// A time given on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeArg {
    /// Seconds after the log's first message, in ns.
    Relative(u64),
    /// Unix time in ns.
    Absolute(u64),
}

impl TimeArg {
    /// As a Unix time, given the log's first message time.
    pub fn resolve(self, log_start_ns: u64) -> u64 {
        match self {
            TimeArg::Relative(d) => log_start_ns.saturating_add(d),
            TimeArg::Absolute(t) => t,
        }
    }
}

/// Parse a `--start`/`--end` value (see the [module docs](self)).
pub fn parse_time(s: &str) -> Result<TimeArg, String> {
    let s = s.trim();
    if s.contains('T') || s.contains(':') {
        let t = chrono::DateTime::parse_from_rfc3339(s)
            .map_err(|e| format!("`{s}`: not an RFC 3339 time: {e}"))?;
        let ns = t
            .timestamp_nanos_opt()
            .filter(|&n| n >= 0)
            .ok_or_else(|| format!("`{s}`: outside 1970-2262"))?;
        return Ok(TimeArg::Absolute(ns as u64));
    }
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    let bad = || format!("`{s}`: expected seconds (e.g. 1.5 or 1714564800.25) or an RFC 3339 time");
    if int.is_empty() && frac.is_empty()
        || !int.bytes().all(|b| b.is_ascii_digit())
        || !frac.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(bad());
    }
    if frac.len() > 9 {
        return Err(format!("`{s}`: more than 9 decimals (ns resolution)"));
    }
    let secs: u64 = if int.is_empty() {
        0
    } else {
        int.parse().map_err(|_| bad())?
    };
    let nanos: u64 = if frac.is_empty() {
        0
    } else {
        format!("{frac:0<9}").parse().map_err(|_| bad())?
    };
    let ns = secs
        .checked_mul(1_000_000_000)
        .and_then(|n| n.checked_add(nanos))
        .ok_or_else(|| format!("`{s}`: too large"))?;
    Ok(if secs >= 1_000_000_000 {
        TimeArg::Absolute(ns)
    } else {
        TimeArg::Relative(ns)
    })
}

/// Arguments of `cat`.
#[derive(Debug, clap::Args)]
pub struct CatArgs {
    /// A log: an .mcap, .db3 (rosbag2 sqlite3) or .bag (ROS 1) file, or a
    /// rosbag2 bag directory (mcap or sqlite3 storage).
    pub path: PathBuf,
    /// Only this topic (repeat for several).
    #[arg(long = "topic", short = 't', value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// First log time to print (inclusive): seconds from the log's start,
    /// a Unix time in seconds (>= 1e9), or an RFC 3339 time.
    #[arg(long, value_parser = parse_time, value_name = "S")]
    pub start: Option<TimeArg>,
    /// Log time to stop at (exclusive), as for --start.
    #[arg(long, value_parser = parse_time, value_name = "S")]
    pub end: Option<TimeArg>,
    /// Print at most N messages.
    #[arg(long, short = 'n', value_name = "N")]
    pub limit: Option<u64>,
}

/// Writes messages as `cat`'s lines (without the newline), keeping each
/// channel's fixed part once made.
pub struct Lines {
    /// Per channel: the bytes after the log time, up to the message.
    prefixes: Vec<Option<Vec<u8>>>,
}

impl Lines {
    /// For the channels of `log`.
    pub fn new(log: &Log) -> Self {
        Lines {
            prefixes: vec![None; log.channels.len()],
        }
    }

    /// Writes one message: `{"log_time":..,"topic":..,"type":..,"message":..}`.
    pub fn write(
        &mut self,
        out: &mut impl Write,
        channel: &crate::ingest::Channel,
        log_time_ns: u64,
        value: &impl serde::Serialize,
    ) -> std::io::Result<()> {
        if self.prefixes.len() <= channel.id {
            self.prefixes.resize(channel.id + 1, None);
        }
        let prefix = self.prefixes[channel.id].get_or_insert_with(|| {
            let mut p = b",\"topic\":".to_vec();
            let _ = serde_json::to_writer(&mut p, &channel.topic);
            p.extend_from_slice(b",\"type\":");
            let _ = serde_json::to_writer(&mut p, &channel.type_name());
            p.extend_from_slice(b",\"message\":");
            p
        });
        write!(out, "{{\"log_time\":{log_time_ns}")?;
        out.write_all(prefix)?;
        serde_json::to_writer(&mut *out, value)?;
        out.write_all(b"}")
    }
}

/// What [`lines`] printed.
#[derive(Debug, Clone, Copy)]
pub struct Printed {
    /// Lines given out.
    pub lines: u64,
    /// Whether part of the log could not be read or decoded.
    pub partial: bool,
}

/// Run `cat`.
pub fn run(args: &CatArgs, ctx: &Context) -> anyhow::Result<Status> {
    let log = Log::open_with(&args.path, &ctx.read)?;
    let t0 = log.time_range_ns().map_or(0, |r| r.0);
    let mut filter = MessageFilter::new().topics(args.topics.iter().cloned());
    filter.start_ns = args.start.map(|t| t.resolve(t0));
    filter.end_ns = args.end.map(|t| t.resolve(t0));
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::with_capacity(1 << 16, stdout.lock());
    let printed = lines(&log, &filter, args.limit, ctx, &mut |line| {
        out.write_all(line)?;
        out.write_all(b"\n")?;
        Ok(())
    })
    .and_then(|p| {
        out.flush()?;
        Ok(p)
    });
    match printed {
        Ok(p) => Ok(Status::partial_if(p.partial)),
        Err(e) if is_broken_pipe(&e) => Ok(Status::Success),
        Err(e) => Err(e).context("cat"),
    }
}

/// Every message `filter` selects (at most `limit`), decoded, as `cat`'s
/// line (without the newline) given to `emit`, in log-time order; what
/// could not be read or decoded is warned. An `Err` of `emit` stops it.
pub fn lines(
    log: &Log,
    filter: &MessageFilter,
    limit: Option<u64>,
    ctx: &Context,
    emit: &mut dyn FnMut(&[u8]) -> anyhow::Result<()>,
) -> anyhow::Result<Printed> {
    for w in log.warnings() {
        ctx.warn(w);
    }
    let mut messages = log.messages(filter)?;
    let mut decoders = Decoders::new();
    let mut lines = Lines::new(log);
    let mut line = Vec::with_capacity(256);
    let mut failures = vec![0u64; log.channels.len()];
    let (mut printed, mut skipped) = (0u64, 0u64);
    while limit.is_none_or(|l| printed < l) {
        let Some(m) = messages.next() else { break };
        let m = m?;
        let channel = m.channel;
        match decoders.decode(channel, m.log_time_ns, m.data) {
            Ok(Some(value)) => {
                line.clear();
                lines.write(&mut line, channel, m.log_time_ns, &value)?;
                emit(&line)?;
                printed += 1;
            }
            Ok(None) => skipped += 1,
            Err(e) => {
                skipped += 1;
                if let Some(n) = failures.get_mut(channel.id) {
                    *n += 1;
                    if *n <= DECODE_WARNINGS_PER_CHANNEL {
                        ctx.warn(e);
                    }
                }
            }
        }
        for issue in decoders.take_issues() {
            ctx.warn(issue);
        }
        for issue in messages.take_issues() {
            ctx.warn(issue);
        }
    }
    for issue in messages.take_issues() {
        ctx.warn(issue);
    }
    let stats = messages.stats();
    let lost = log.lost().messages + stats.lost.messages;
    let lost_chunks = log.lost().chunks + stats.lost.chunks;
    if skipped > 0 {
        ctx.warn(format!(
            "{skipped} message(s) not printed: they do not decode"
        ));
    }
    if lost_chunks > 0 {
        ctx.warn(format!(
            "{lost_chunks} corrupt chunk(s) skipped, {lost} message(s) lost"
        ));
    }
    Ok(Printed {
        lines: printed,
        partial: skipped > 0 || log.is_partial() || !stats.lost.is_empty(),
    })
}
