//! What a path names: a bare file (`.mcap`, `.bag`, `.db3`: the format is
//! told by its first bytes), or a rosbag2 bag directory (or its
//! `metadata.yaml`): the `.mcap` or `.db3` splits (or `.mcap.zstd`,
//! `.db3.zstd`: rosbag2's whole-file compression, read through `scratch`),
//! read in the order the metadata lists them; without usable metadata, the
//! storage files in natural order, `bag_2` before `bag_10`.

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::error::{IngestError, Result};
use super::scratch::CompressionMode;

/// The parts of a rosbag2 `metadata.yaml` that the reader uses or shows.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(default)]
pub struct BagInfo {
    /// Metadata format version.
    pub version: u32,
    /// Storage plugin (`mcap`, `sqlite3`).
    pub storage_identifier: String,
    /// The splits, relative to the bag directory, in order.
    pub relative_file_paths: Vec<String>,
    /// Message count the recorder wrote down.
    pub message_count: u64,
    /// `file`, `message` or empty.
    pub compression_mode: String,
    /// `zstd` or empty.
    pub compression_format: String,
    /// ROS distribution (version 6 and later).
    pub ros_distro: String,
}

#[derive(Deserialize)]
struct MetadataFile {
    rosbag2_bagfile_information: BagInfo,
}

/// What was opened.
#[derive(Debug, Clone)]
pub enum Input {
    /// One MCAP file.
    File(PathBuf),
    /// A rosbag2 bag directory.
    Bag {
        /// The directory.
        dir: PathBuf,
        /// Its `metadata.yaml`, if it could be read.
        info: Option<BagInfo>,
        /// The MCAP files, in reading order.
        files: Vec<PathBuf>,
    },
}

impl Input {
    /// The MCAP files to read, in order.
    pub fn files(&self) -> Vec<PathBuf> {
        match self {
            Input::File(p) => vec![p.clone()],
            Input::Bag { files, .. } => files.clone(),
        }
    }
}

/// Resolve `path`; non-fatal problems (fallbacks) go to `issues`.
pub(crate) fn resolve(path: &Path, issues: &mut Vec<IngestError>) -> Result<Input> {
    let meta = std::fs::metadata(path).map_err(|e| IngestError::io(path, e))?;
    let is_metadata_file = path.file_name().is_some_and(|n| n == "metadata.yaml");
    if !meta.is_dir() && !is_metadata_file {
        return Ok(Input::File(path.to_owned()));
    }
    // A bag's metadata.yaml stands for its directory, as for `ros2 bag info`.
    let dir = if is_metadata_file {
        match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
            _ => PathBuf::from("."),
        }
    } else {
        path.to_owned()
    };
    let mut found = storage_files(&dir)?;
    found.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    let meta_path = dir.join("metadata.yaml");
    let info = match std::fs::read_to_string(&meta_path) {
        Ok(text) => match serde_saphyr::from_str::<MetadataFile>(&text) {
            Ok(m) => Some(m.rosbag2_bagfile_information),
            Err(e) => {
                issues.push(IngestError::BagMetadata {
                    path: meta_path.clone(),
                    reason: format!("not a rosbag2 metadata file ({e}); reading the .mcap and .db3 files in name order"),
                });
                None
            }
        },
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if !found.is_empty() {
                issues.push(IngestError::BagMetadata {
                    path: meta_path.clone(),
                    reason: "missing; reading the .mcap and .db3 files in name order".into(),
                });
            }
            None
        }
        Err(e) => {
            issues.push(IngestError::BagMetadata {
                path: meta_path.clone(),
                reason: format!("unreadable ({e}); reading the .mcap and .db3 files in name order"),
            });
            None
        }
    };
    let files = match &info {
        Some(bag) => listed_files(&dir, &meta_path, bag, &found, issues)?,
        None => found,
    };
    if files.is_empty() {
        return Err(IngestError::NoMcapFiles { dir });
    }
    Ok(Input::Bag { dir, info, files })
}

fn listed_files(
    dir: &Path,
    meta_path: &Path,
    bag: &BagInfo,
    found: &[PathBuf],
    issues: &mut Vec<IngestError>,
) -> Result<Vec<PathBuf>> {
    let storage = bag.storage_identifier.as_str();
    if !storage.is_empty() && storage != "mcap" && storage != "sqlite3" {
        return Err(IngestError::UnsupportedBag {
            path: dir.to_owned(),
            reason: format!("storage `{storage}`: mcap and sqlite3 bags are read"),
        });
    }
    let format = bag.compression_format.as_str();
    if compression_mode(&bag.compression_mode).is_some()
        && !format.is_empty()
        && !format.eq_ignore_ascii_case("zstd")
    {
        return Err(IngestError::UnsupportedBag {
            path: dir.to_owned(),
            reason: format!(
                "compression format `{format}` ({} mode): zstd is read",
                bag.compression_mode
            ),
        });
    }
    let mut files = Vec::new();
    for rel in &bag.relative_file_paths {
        let p = dir.join(rel);
        if p.is_file() {
            files.push(p);
        } else {
            issues.push(IngestError::BagMetadata {
                path: meta_path.to_owned(),
                reason: format!("lists `{rel}`, which is not in the bag; reading the other files"),
            });
        }
    }
    for f in found {
        if !files.iter().any(|p| same_file(p, f)) {
            issues.push(IngestError::BagMetadata {
                path: meta_path.to_owned(),
                reason: format!("does not list `{}`; it is not read", f.display()),
            });
        }
    }
    if files.is_empty() && bag.relative_file_paths.is_empty() {
        issues.push(IngestError::BagMetadata {
            path: meta_path.to_owned(),
            reason: "lists no files; reading the .mcap and .db3 files in name order".into(),
        });
        return Ok(found.to_vec());
    }
    Ok(files)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// rosbag2's `compression_mode` (`file`, `message`; any case), or `None`
/// (empty, `none`, or unknown).
pub(crate) fn compression_mode(mode: &str) -> Option<CompressionMode> {
    if mode.eq_ignore_ascii_case("file") {
        Some(CompressionMode::File)
    } else if mode.eq_ignore_ascii_case("message") {
        Some(CompressionMode::Message)
    } else {
        None
    }
}

/// The `compression_mode` of a file's own `rosbag2` metadata (the
/// `serialized_metadata` text rosbag2 keeps in MCAP files and the sqlite3
/// `metadata` table: a `rosbag2_bagfile_information` body).
pub(crate) fn serialized_compression_mode(text: &str) -> Option<CompressionMode> {
    let info: BagInfo = serde_saphyr::from_str(text).ok()?;
    compression_mode(&info.compression_mode)
}

/// The files of a bag directory a storage plugin wrote: `*.mcap` and
/// `*.db3`, and the same compressed whole (`*.mcap.zstd`, `*.db3.zstd`).
fn storage_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(|e| IngestError::io(dir, e))? {
        let entry = entry.map_err(|e| IngestError::io(dir, e))?;
        let p = entry.path();
        let name = p
            .file_name()
            .map(|n| n.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let is_storage = [".mcap", ".db3", ".mcap.zstd", ".db3.zstd"]
            .iter()
            .any(|e| name.ends_with(e));
        if is_storage && p.is_file() {
            out.push(p);
        }
    }
    Ok(out)
}

/// Compare with runs of digits as numbers: `bag_2` < `bag_10`.
pub(crate) fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut a, mut b) = (a.as_bytes(), b.as_bytes());
    loop {
        match (a.first(), b.first()) {
            (None, None) => return Ordering::Equal,
            (None, _) => return Ordering::Less,
            (_, None) => return Ordering::Greater,
            (Some(x), Some(y)) if x.is_ascii_digit() && y.is_ascii_digit() => {
                let da = a.iter().take_while(|c| c.is_ascii_digit()).count();
                let db = b.iter().take_while(|c| c.is_ascii_digit()).count();
                let (na, nb) = (trim_zeros(&a[..da]), trim_zeros(&b[..db]));
                let ord = na
                    .len()
                    .cmp(&nb.len())
                    .then_with(|| na.cmp(nb))
                    .then_with(|| da.cmp(&db));
                if ord != Ordering::Equal {
                    return ord;
                }
                a = &a[da..];
                b = &b[db..];
            }
            (Some(x), Some(y)) => {
                if x != y {
                    return x.cmp(y);
                }
                a = &a[1..];
                b = &b[1..];
            }
        }
    }
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let n = d.iter().take_while(|&&c| c == b'0').count();
    &d[n..]
}

#[cfg(test)]
mod tests {
    use super::natural_cmp;
    use std::cmp::Ordering;

    #[test]
    fn natural_order_puts_2_before_10() {
        let mut v = vec!["bag_10.mcap", "bag_2.mcap", "bag_1.mcap", "bag_0.mcap"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap", "bag_10.mcap"]);
        assert_eq!(natural_cmp("a01", "a1"), Ordering::Greater);
    }
}
