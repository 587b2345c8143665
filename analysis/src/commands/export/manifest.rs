//! Where `export` puts each topic, and the manifest that says so.
//!
//! Each table is named by [`crate::names::unique_stems`] from its topic
//! (one-to-one ignoring case, within the file name limit, readable where
//! nothing collides: `/joint_states` -> `joint_states.parquet`), and
//! `manifest.json` beside the tables lists every table written:
//!
//! ```json
//! {"source": "run.mcap", "format": "parquet",
//!  "tables": [{"topic": "/a/b", "type": "std_msgs/msg/String",
//!              "file": "a_b~21a0f97a.parquet", "rows": 3}]}
//! ```
//!
//! `file` is relative to the manifest's directory; the tables are in topic
//! order, as in `export --json`'s `files`. A table is named `STEM.parquet`
//! or `STEM.csv`, so no table can take the manifest's name. It is written
//! atomically once every table is in place.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};

use crate::export::Format;
use crate::ingest::Channel;

/// The manifest's name in the output directory.
pub const FILE: &str = "manifest.json";

/// The file of each of `topics` in `dir` (the topics distinct); `Err` when
/// one, or the manifest, exists and `force` is not given.
pub(super) fn targets(
    dir: &Path,
    topics: &[String],
    format: Format,
    force: bool,
) -> Result<BTreeMap<String, PathBuf>> {
    let manifest = dir.join(FILE);
    if manifest.exists() && !force {
        bail!("{}: exists; pass --force to replace it", manifest.display());
    }
    let entries: Vec<(&str, &str)> = topics.iter().map(|t| (t.as_str(), t.as_str())).collect();
    let stems = crate::names::unique_stems(&entries);
    let mut targets = BTreeMap::new();
    for (t, stem) in topics.iter().zip(stems) {
        let p = dir.join(format!("{stem}.{}", format.extension()));
        if p.exists() && !force {
            bail!("{}: exists; pass --force to replace it", p.display());
        }
        targets.insert(t.clone(), p);
    }
    Ok(targets)
}

/// The message type of `topic`: its channels' type names, in channel
/// order, joined by `, ` where they differ; `None` without a schema.
pub(super) fn topic_type(channels: &[Channel], topic: &str) -> Option<String> {
    let mut names: Vec<&str> = Vec::new();
    for c in channels.iter().filter(|c| c.topic == topic) {
        if let Some(n) = c.type_name() {
            if !names.contains(&n) {
                names.push(n);
            }
        }
    }
    (!names.is_empty()).then(|| names.join(", "))
}

/// One table of the manifest.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct Table {
    /// The topic.
    pub topic: String,
    /// Its message type ([`topic_type`]).
    #[serde(rename = "type")]
    pub type_name: Option<String>,
    /// The file, relative to the manifest's directory.
    pub file: String,
    /// Rows written.
    pub rows: u64,
}

/// Writes `dir/manifest.json` (atomically, replacing an older one) for the
/// tables written from `source`.
pub(super) fn write(dir: &Path, source: &Path, format: Format, tables: &[Table]) -> Result<()> {
    let v = serde_json::json!({
        "source": source.display().to_string(),
        "format": format.extension(),
        "tables": tables,
    });
    let mut text = serde_json::to_string_pretty(&v)?;
    text.push('\n');
    crate::atomic::write(&dir.join(FILE), text.as_bytes())?;
    Ok(())
}
