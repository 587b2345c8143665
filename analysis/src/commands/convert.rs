//! `convert IN -o OUT.mcap [--topic T]... [--force] [--json]`: any log
//! (ROS 1 bag, rosbag2 sqlite3 or MCAP bag, bare file or bag directory) as
//! one MCAP file, as `mcap convert` does (see [`crate::convert`]). The
//! report goes to stderr (stdout as JSON with `--json`); status 4 when part
//! of IN is not in OUT (damage, or topics without a definition).

use std::io::Write;
use std::path::PathBuf;

use super::{human_bytes, Context, Status};
use crate::convert::{convert_with_progress, ConvertOptions};

/// Arguments of `convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// The log: a .bag (ROS 1), .db3 or .mcap file, or a rosbag2 bag directory.
    pub input: PathBuf,
    /// The MCAP file to write (zstd chunks, indexed, with a summary).
    #[arg(long, short)]
    pub output: PathBuf,
    /// Convert only this topic (repeat for more; default: every topic).
    #[arg(long = "topic", value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Run `convert`.
pub fn run(args: &ConvertArgs, ctx: &Context) -> anyhow::Result<Status> {
    let opts = ConvertOptions {
        force: args.force,
        topics: args.topics.clone(),
        read: ctx.read.clone(),
    };
    let pb = super::progress::bar(
        0,
        ctx.quiet,
        "convert [{elapsed_precise}] [{bar:30}] {pos}/{len} messages, ETA {eta}",
    );
    let r = convert_with_progress(&args.input, &args.output, &opts, &mut |done, total| {
        pb.set_length(total);
        pb.set_position(done);
    });
    pb.finish_and_clear();
    let r = r?;
    for w in &r.warnings {
        ctx.warn(w);
    }
    ctx.note(format!(
        "converted {} message(s) on {} channel(s) with {} schema(s), {} metadata record(s) and {} attachment(s) from {} ({}) into {} ({}, profile `{}`, {} chunk(s))",
        r.messages,
        r.channels,
        r.schemas,
        r.metadata,
        r.attachments,
        r.input.display(),
        r.input_format,
        r.output.display(),
        human_bytes(r.output_size_bytes),
        r.profile,
        r.chunks,
    ));
    if !r.lost.is_empty() {
        ctx.note(format!(
            "lost: {} corrupt chunk(s) with {} message(s)",
            r.lost.chunks, r.lost.messages
        ));
    }
    if args.json {
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        serde_json::to_writer_pretty(&mut out, &r)?;
        writeln!(out)?;
    }
    Ok(Status::partial_if(r.partial))
}
