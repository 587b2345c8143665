//! `info`'s text output: the [`InfoReport`] as labelled lines (`storage:`,
//! `chunks:`, ...), then its topics, metadata and attachments as indented
//! lists, then what could not be read.

use std::io::{Result, Write};

use super::{InfoReport, TopicInfo};
use crate::commands::{human_bytes, seconds_ns};
use crate::ingest::{CompressionMode, Format, SummarySource};

/// One `key:` line, the values aligned.
fn label(out: &mut dyn Write, k: &str, v: &str) -> Result<()> {
    writeln!(out, "{:<13}{v}", format!("{k}:"))
}

/// Print the report as text.
pub(super) fn print(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    print_storage(out, r)?;
    print_files(out, r)?;
    label(out, "messages", &r.messages.to_string())?;
    label(out, "duration", &format!("{} s", seconds_ns(r.duration_ns)))?;
    if let (Some(s), Some(e)) = (&r.start, &r.end) {
        label(out, "start", &format!("{} ({})", s.iso, s.ns))?;
        label(out, "end", &format!("{} ({})", e.iso, e.ns))?;
    }
    print_chunks(out, r)?;
    print_topics(out, r)?;
    print_metadata(out, r)?;
    if !r.attachments.is_empty() {
        writeln!(out, "attachments ({}):", r.attachments.len())?;
        for a in &r.attachments {
            writeln!(
                out,
                "  {}  {}  {}",
                a.name,
                a.media_type,
                human_bytes(a.size_bytes)
            )?;
        }
    }
    print_damage(out, r)
}

/// The path, the storage, the bag's metadata and rosbag2's compression.
fn print_storage(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    label(out, "path", &r.path.display().to_string())?;
    label(
        out,
        "storage",
        match r.storage {
            Format::Mcap => "mcap",
            Format::Ros1 => "ros1 (ROS 1 bag, format 2.0)",
            Format::Sqlite3 => "sqlite3 (rosbag2)",
        },
    )?;
    if let Some(bag) = &r.bag {
        let get = |k: &str| bag.get(k).cloned().unwrap_or_default();
        let distro = get("ros_distro");
        let distro = if distro.is_empty() {
            String::new()
        } else {
            format!(", ROS {distro}")
        };
        label(
            out,
            "bag",
            &format!(
                "rosbag2 v{}, storage {}{distro}",
                get("version"),
                get("storage_identifier")
            ),
        )?;
    }
    if let Some(c) = r.rosbag2_compression {
        label(
            out,
            "compression",
            &match c.mode {
                CompressionMode::File => format!(
                    "{}, file mode (rosbag2: each split one {0} stream, read from a private decompressed copy)",
                    c.format
                ),
                CompressionMode::Message => format!(
                    "{}, message mode (rosbag2: each message one {0} frame, decompressed as read)",
                    c.format
                ),
            },
        )?;
    }
    Ok(())
}

/// The size of one file, or the files of a bag one a line; the first
/// file's profile; whether a file was scanned.
fn print_files(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    if r.files.len() == 1 && r.kind == "file" {
        let f = &r.files[0];
        label(
            out,
            "size",
            &format!("{} ({} bytes)", human_bytes(f.size_bytes), f.size_bytes),
        )?;
    } else {
        label(
            out,
            "files",
            &format!("{} ({} total)", r.files.len(), human_bytes(r.size_bytes)),
        )?;
        for f in &r.files {
            let name = f
                .path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            writeln!(
                out,
                "  {name}  {}  {} messages",
                human_bytes(f.size_bytes),
                f.messages
            )?;
        }
    }
    if let Some(f) = r.files.first() {
        let lib = if f.library.is_empty() {
            String::new()
        } else {
            format!(" (library: {})", f.library)
        };
        label(
            out,
            "profile",
            &format!(
                "{}{lib}",
                if f.profile.is_empty() {
                    "-"
                } else {
                    &f.profile
                }
            ),
        )?;
    }
    if r.files.iter().any(|f| f.source == SummarySource::Scan) {
        label(out, "summary", "none usable: read by scanning the data")?;
    }
    Ok(())
}

/// The chunks by compression with their sizes, or their count alone.
fn print_chunks(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    let indexed: u64 = r.compression.iter().map(|c| c.chunks).sum();
    if indexed > 0 {
        let by = r
            .compression
            .iter()
            .map(|c| format!("{} {}", c.compression, c.chunks))
            .collect::<Vec<_>>()
            .join(", ");
        let comp: u64 = r.compression.iter().map(|c| c.compressed_bytes).sum();
        let unc: u64 = r.compression.iter().map(|c| c.uncompressed_bytes).sum();
        let pct = if unc > 0 {
            format!(" ({:.1}%)", 100.0 * comp as f64 / unc as f64)
        } else {
            String::new()
        };
        label(
            out,
            "chunks",
            &format!(
                "{}: {by}; {} compressed, {} uncompressed{pct}",
                r.chunks,
                human_bytes(comp),
                human_bytes(unc)
            ),
        )
    } else if r.chunks > 0 {
        label(out, "chunks", &format!("{} (no chunk index)", r.chunks))
    } else {
        label(out, "chunks", "0")
    }
}

/// The topics in aligned columns: topic, type, count, rate, encodings.
fn print_topics(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    writeln!(out, "topics ({}):", r.topics.len())?;
    let width = |f: &dyn Fn(&TopicInfo) -> usize| r.topics.iter().map(f).max().unwrap_or(0);
    let w_topic = width(&|t| t.topic.chars().count());
    let w_type = width(&|t| t.type_name.as_deref().unwrap_or("-").chars().count());
    let w_count = width(&|t| t.count.to_string().len());
    for t in &r.topics {
        let rate = t.rate_hz.map_or("-".to_owned(), |h| format!("{h:.2} Hz"));
        let enc = format!(
            "{}/{}",
            t.message_encoding,
            t.schema_encoding.as_deref().unwrap_or("-")
        );
        writeln!(
            out,
            "  {:<w_topic$}  {:<w_type$}  {:>w_count$} msgs  {rate:>12}  {enc}",
            t.topic,
            t.type_name.as_deref().unwrap_or("-"),
            t.count
        )?;
    }
    Ok(())
}

/// The metadata records, short values in full, long ones by their size.
fn print_metadata(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    if r.metadata.is_empty() {
        return Ok(());
    }
    writeln!(out, "metadata ({}):", r.metadata.len())?;
    for m in &r.metadata {
        let entries = m
            .entries
            .iter()
            .map(|(k, v)| {
                if v.len() <= 40 && !v.contains('\n') {
                    format!("{k}={v}")
                } else {
                    format!("{k} ({})", human_bytes(v.len() as u64))
                }
            })
            .collect::<Vec<_>>()
            .join(", ");
        writeln!(out, "  {}: {entries}", m.name)?;
    }
    Ok(())
}

/// Where files are cut off, and what could not be read.
fn print_damage(out: &mut impl Write, r: &InfoReport) -> Result<()> {
    for f in &r.files {
        if let Some(t) = &f.truncation {
            label(out, "truncated", t)?;
        }
    }
    if !r.lost.is_empty() {
        let unc = if r.lost.chunks_uncounted > 0 {
            format!(" ({} chunk(s) not counted)", r.lost.chunks_uncounted)
        } else {
            String::new()
        };
        label(
            out,
            "lost",
            &format!(
                "{} corrupt chunk(s), {} message(s){unc}",
                r.lost.chunks, r.lost.messages
            ),
        )?;
    }
    Ok(())
}
