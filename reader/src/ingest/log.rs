//! A log: one MCAP file or the splits of a bag, read in order as one, with
//! the channels of all files merged by topic, encoding and schema.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use super::contract::NO_CHANNEL;
use super::error::{IngestError, Result};
use super::file::BagFile;
use super::format::Format;
use super::mcap::layout::{self, Layout};
use super::options::ReadOptions;
use super::scratch::{self, CompressionMode, Scratch};
use super::source::{self, Input};
use super::summary::{FileSummary, Lost, Schema};

/// Index of a channel in [`Log::channels`].
pub type ChannelId = usize;

/// A channel of the log (the same topic, encoding and schema in several
/// files is one channel).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Channel {
    /// Index in [`Log::channels`].
    pub id: ChannelId,
    /// Topic name.
    pub topic: String,
    /// Message encoding, e.g. `cdr`.
    pub message_encoding: String,
    /// The schema, `None` when the channel has none or names a missing one.
    pub schema: Option<Arc<Schema>>,
    /// Schema id the channel names in its first file (0: no schema).
    pub schema_id: u16,
    /// Channel metadata (rosbag2: `offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
    /// Messages on this channel, from the statistics of every file.
    pub message_count: u64,
}

impl Channel {
    /// The schema name (the message type), if any.
    pub fn type_name(&self) -> Option<&str> {
        self.schema.as_ref().map(|s| s.name.as_str())
    }
}

/// An opened log.
#[derive(Debug)]
pub struct Log {
    /// The path as given.
    pub path: PathBuf,
    /// File or bag directory.
    pub input: Input,
    /// One summary per file read, in reading order.
    pub files: Vec<FileSummary>,
    /// Channels of all files.
    pub channels: Vec<Channel>,
    /// Problems with the input as a whole (bag metadata, unreadable splits).
    pub issues: Vec<IngestError>,
    pub(crate) options: ReadOptions,
    /// Per file: channel id to index in `channels` (or [`NO_CHANNEL`]).
    pub(crate) channel_maps: Vec<Vec<u32>>,
    /// Whether a split named by the input could not be read at all.
    pub(crate) files_missing: bool,
    /// Per file: what its data section holds beyond its summary, found
    /// when its messages are first streamed.
    pub(crate) layouts: Vec<OnceLock<Layout>>,
}

impl Log {
    /// Open `path` (an `.mcap` file or a bag directory) with default options.
    pub fn open(path: impl AsRef<Path>) -> Result<Log> {
        Log::open_with(path, &ReadOptions::default())
    }

    /// The limits and checks this log is read with.
    pub fn options(&self) -> &ReadOptions {
        &self.options
    }

    /// Open `path`, reading every file's summary (or scanning files without one).
    pub fn open_with(path: impl AsRef<Path>, options: &ReadOptions) -> Result<Log> {
        let path = path.as_ref();
        let mut issues = Vec::new();
        let input = source::resolve(path, &mut issues)?;
        let mut files_missing = issues.iter().any(|e| matches!(e, IngestError::BagMetadata { reason, .. } if reason.starts_with("lists `")));
        let mut files = Vec::new();
        let is_bag = matches!(input, Input::Bag { .. });
        for f in input.files() {
            match summarize_file(&f, options) {
                Ok(s) => files.push(s),
                Err(e) if is_bag && !matches!(e, IngestError::Io { .. }) => {
                    files_missing = true;
                    issues.push(e);
                }
                Err(e) => return Err(e),
            }
        }
        if files.is_empty() {
            if let Some(e) = issues.pop() {
                return Err(e);
            }
        }
        let layouts = files.iter().map(|_| OnceLock::new()).collect();
        let mut log = Log {
            path: path.to_owned(),
            input,
            files,
            layouts,
            channels: Vec::new(),
            issues,
            options: options.clone(),
            channel_maps: Vec::new(),
            files_missing,
        };
        log.note_message_compression();
        log.merge_channels();
        log.check_bag_counts();
        Ok(log)
    }

    /// Mark the files whose messages rosbag2 compressed one by one, as the
    /// bag's `metadata.yaml` or the file's own `rosbag2` metadata says
    /// (the stream tells each message by its zstd magic either way).
    fn note_message_compression(&mut self) {
        let bag_says = match &self.input {
            Input::Bag { info: Some(i), .. } => source::compression_mode(&i.compression_mode),
            _ => None,
        };
        for f in &mut self.files {
            if f.compression.is_some() {
                continue;
            }
            let file_says = f
                .metadata
                .iter()
                .filter(|m| m.name == "rosbag2")
                .filter_map(|m| m.metadata.get("serialized_metadata"))
                .find_map(|text| source::serialized_compression_mode(text));
            f.compression = file_says
                .or(bag_says)
                .filter(|m| *m == CompressionMode::Message);
        }
    }

    fn merge_channels(&mut self) {
        for f in &self.files {
            let max_id = f.channels.keys().next_back().copied().unwrap_or(0) as usize;
            let mut map = vec![NO_CHANNEL; max_id + 1];
            for (&id, c) in &f.channels {
                let schema = if c.schema_id == 0 {
                    None
                } else {
                    f.schemas.get(&c.schema_id).cloned()
                };
                let same = |l: &Channel| {
                    l.topic == c.topic
                        && l.message_encoding == c.message_encoding
                        && l.metadata == c.metadata
                        && l.schema.as_deref().map(|s| (&s.name, &s.encoding, &s.data))
                            == schema.as_deref().map(|s| (&s.name, &s.encoding, &s.data))
                };
                let idx = match self.channels.iter().position(same) {
                    Some(i) => i,
                    None => {
                        self.channels.push(Channel {
                            id: self.channels.len(),
                            topic: c.topic.clone(),
                            message_encoding: c.message_encoding.clone(),
                            schema,
                            schema_id: c.schema_id,
                            metadata: c.metadata.clone(),
                            message_count: 0,
                        });
                        self.channels.len() - 1
                    }
                };
                self.channels[idx].message_count += f
                    .statistics
                    .channel_message_counts
                    .get(&id)
                    .copied()
                    .unwrap_or(0);
                map[id as usize] = idx as u32;
            }
            self.channel_maps.push(map);
        }
    }

    fn check_bag_counts(&mut self) {
        let Input::Bag {
            dir,
            info: Some(info),
            ..
        } = &self.input
        else {
            return;
        };
        let total = self.message_count();
        if info.message_count != 0 && info.message_count != total && !self.is_partial() {
            self.issues.push(IngestError::BagMetadata {
                path: dir.join("metadata.yaml"),
                reason: format!(
                    "says {} messages, the files hold {total}",
                    info.message_count
                ),
            });
        }
    }

    /// rosbag2's compression of the log's files: the mode of the first
    /// file that has one (a bag has one mode for all its splits).
    pub fn compression(&self) -> Option<CompressionMode> {
        self.files.iter().find_map(|f| f.compression)
    }

    /// Messages in all files (from their statistics).
    pub fn message_count(&self) -> u64 {
        self.files.iter().map(|f| f.statistics.message_count).sum()
    }

    /// First and last log time over all files, `None` without messages.
    pub fn time_range_ns(&self) -> Option<(u64, u64)> {
        self.files
            .iter()
            .filter_map(|f| f.time_range_ns())
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    }

    /// Sum of the file sizes.
    pub fn size_bytes(&self) -> u64 {
        self.files.iter().map(|f| f.size_bytes).sum()
    }

    /// Topic names, sorted, without repeats.
    pub fn topics(&self) -> Vec<String> {
        let mut t: Vec<String> = self.channels.iter().map(|c| c.topic.clone()).collect();
        t.sort();
        t.dedup();
        t
    }

    /// What the files' summaries found unreadable.
    pub fn lost(&self) -> Lost {
        let mut l = Lost::default();
        for f in &self.files {
            l.add(&f.lost);
        }
        l
    }

    /// Whether only part of the log could be read as it says: a file is
    /// truncated or missing, a chunk is corrupt, or any other issue is
    /// damage ([`IngestError::is_damage`]: a record that does not parse, as
    /// a damaged header; a channel id defined twice, whose messages can't
    /// be told apart; ...). Every command exits with the partial-result
    /// status (4) then.
    pub fn is_partial(&self) -> bool {
        self.files_missing
            || self.files.iter().any(|f| {
                f.truncation.is_some() || !f.lost.is_empty() || f.has_conflicting_channels()
            })
            || self.all_issues().any(IngestError::is_damage)
    }

    /// Every issue: the input's, then each file's.
    pub fn all_issues(&self) -> impl Iterator<Item = &IngestError> {
        self.issues
            .iter()
            .chain(self.files.iter().flat_map(|f| f.issues.iter()))
    }

    /// What opening the log found wrong, as the sentences every command
    /// reports, on stderr and in its JSON (`warnings`, `issues`), whatever
    /// its output: the input's issues, then each file's issues and where it
    /// is cut off. The one place where a log's issues become warnings.
    pub fn warnings(&self) -> Vec<String> {
        let mut out: Vec<String> = self.issues.iter().map(|e| e.to_string()).collect();
        for f in &self.files {
            out.extend(f.issues.iter().map(|e| e.to_string()));
            out.extend(f.truncation_error().map(|e| e.to_string()));
        }
        out
    }

    /// The layout of file `fi`, walked once.
    pub(crate) fn layout(&self, fi: usize) -> Result<&Layout> {
        if let Some(l) = self.layouts[fi].get() {
            return Ok(l);
        }
        let l = layout::discover(&self.files[fi], &self.options)?;
        Ok(self.layouts[fi].get_or_init(|| l))
    }
}

/// The summary of one file, read from the private copy it needs, if any
/// (a split rosbag2 compressed whole; a WAL database without its `-shm`),
/// with what making the copy found first among its issues.
fn summarize_file(path: &Path, options: &ReadOptions) -> Result<FileSummary> {
    #[cfg(feature = "sqlite")]
    let wal = super::sqlite::wal_without_shm(path)?;
    #[cfg(not(feature = "sqlite"))]
    let wal = None;
    let prepared = scratch::prepare(path, wal, options)?;
    let copy = prepared.scratch.map(Arc::new);
    let mut s = match summarize_format(path, copy.as_deref(), options) {
        Ok(s) => s,
        // Nothing readable decompressed: the damage is the reason.
        Err(e) => return Err(prepared.issues.into_iter().next().unwrap_or(e)),
    };
    s.scratch = copy;
    s.compression = prepared.compression.or(s.compression);
    s.issues.splice(0..0, prepared.issues);
    Ok(s)
}

/// One file's summary, read by its format's reader: the format is told by
/// the first bytes (see [`Format::sniff`]); MCAP is the default, whose
/// reader names a file that is none of the three.
fn summarize_format(
    path: &Path,
    scratch: Option<&Scratch>,
    options: &ReadOptions,
) -> Result<FileSummary> {
    let mut file = BagFile::open_in(path, scratch)?;
    if file.len() == 0 {
        return Err(IngestError::EmptyFile {
            path: path.to_owned(),
        });
    }
    let mut head = vec![0u8; file.len().min(16) as usize];
    file.read_at(0, &mut head)?;
    #[cfg(not(all(feature = "ros1", feature = "sqlite")))]
    let not_built = |format, feature| IngestError::FormatNotBuilt {
        path: path.to_owned(),
        format,
        feature,
    };
    match Format::sniff(&head) {
        #[cfg(feature = "ros1")]
        Some(Format::Ros1) => super::ros1::summarize(path, scratch, options),
        #[cfg(not(feature = "ros1"))]
        Some(Format::Ros1) => Err(not_built("ROS 1 bag", "ros1")),
        #[cfg(feature = "sqlite")]
        Some(Format::Sqlite3) => super::sqlite::summarize(path, scratch, options),
        #[cfg(not(feature = "sqlite"))]
        Some(Format::Sqlite3) => Err(not_built("sqlite3", "sqlite")),
        _ => super::mcap::summary::summarize(file, &head, options),
    }
}

/// In a build without a format, its files are refused naming the feature.
#[cfg(all(test, not(all(feature = "ros1", feature = "sqlite"))))]
mod tests {
    use super::*;

    fn open_err(name: &str, head: &[u8]) -> IngestError {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let path = dir.path().join(name);
        let mut bytes = head.to_vec();
        bytes.resize(4096, 0);
        std::fs::write(&path, bytes).expect("writing the input");
        match Log::open(&path) {
            Ok(_) => panic!("{name}: opened without its format's feature"),
            Err(e) => e,
        }
    }

    #[cfg(not(feature = "sqlite"))]
    #[test]
    fn a_db3_names_the_sqlite_feature() {
        let e = open_err("bag.db3", b"SQLite format 3\0");
        assert!(
            matches!(
                e,
                IngestError::FormatNotBuilt {
                    feature: "sqlite",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("bag.db3") && !e.is_damage(), "{e}");
    }

    #[cfg(not(feature = "ros1"))]
    #[test]
    fn a_ros1_bag_names_the_ros1_feature() {
        let e = open_err("run.bag", b"#ROSBAG V2.0\n");
        assert!(
            matches!(
                e,
                IngestError::FormatNotBuilt {
                    feature: "ros1",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("run.bag") && !e.is_damage(), "{e}");
    }
}
