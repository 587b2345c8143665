//! `recover IN -o OUT [--force] [--json]`: like `mcap recover`, rewrite what
//! can be read of a damaged MCAP file (a recording cut off by a killed
//! recorder, corrupt chunks) as a valid, indexed MCAP: every intact chunk's
//! messages and the messages outside chunks, with the schemas, channels,
//! metadata and attachments that survived, in zstd chunks with message
//! indexes, summary and statistics.
//!
//! OUT is written to a temporary file in its directory and renamed into
//! place. IN is never written: OUT naming the same file (also through a
//! link) is refused, and an existing OUT is only replaced with `--force`.
//! The report goes to stderr (to stdout as JSON with `--json`). Status 4
//! when part of IN was lost (cut off or corrupt), 0 when it was whole.

use std::io::Write;
use std::path::PathBuf;

use super::{human_bytes, Context, Status};
use crate::ingest::{recover, RecoverOptions};

/// Arguments of `recover`.
#[derive(Debug, clap::Args)]
pub struct RecoverArgs {
    /// The damaged .mcap file.
    pub input: PathBuf,
    /// Where to write the recovered file.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `recover`.
pub fn run(args: &RecoverArgs, ctx: &Context) -> anyhow::Result<Status> {
    let opts = RecoverOptions::new().force(args.force);
    let r = recover(&args.input, &args.output, &opts)?;
    for issue in &r.issues {
        ctx.warn(issue);
    }
    if let Some(t) = &r.truncation {
        ctx.warn(t);
    }
    ctx.note(format!(
        "recovered {} message(s) ({} outside chunks), {} channel(s), {} schema(s), {} intact chunk(s) read, {} metadata, {} attachment(s) into {} ({})",
        r.messages,
        r.loose_messages,
        r.channels,
        r.schemas,
        r.chunks_read,
        r.metadata,
        r.attachments,
        r.output.display(),
        human_bytes(r.output_size_bytes),
    ));
    let unc = if r.lost.chunks_uncounted > 0 {
        format!(" ({} chunk(s) not counted)", r.lost.chunks_uncounted)
    } else {
        String::new()
    };
    if r.salvaged_messages > 0 {
        ctx.note(format!(
            "{} of them salvaged from the chunk the input is cut off in (complete records; unverified, its CRC cannot be checked)",
            r.salvaged_messages
        ));
    }
    ctx.note(format!(
        "lost: {} byte(s) at the end of {} bytes, {} corrupt chunk(s) with {} message(s){unc}",
        r.bytes_lost, r.input_size_bytes, r.lost.chunks, r.lost.messages
    ));
    if args.json {
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        serde_json::to_writer_pretty(&mut out, &r)?;
        writeln!(out)?;
    }
    Ok(Status::partial_if(
        r.bytes_lost > 0 || !r.lost.is_empty() || r.truncation.is_some(),
    ))
}
