//! The limits and checks every reader of the log takes ([`ReadOptions`]),
//! and the options that only one format uses, passed to it alone.

/// Default of [`ReadOptions::scratch_bytes`]: 8 GiB.
pub const DEFAULT_SCRATCH_BYTES: u64 = 8 << 30;

/// Limits and checks for reading.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ReadOptions {
    /// Check chunk and summary CRCs (default true).
    pub verify_crcs: bool,
    /// Largest record (or uncompressed chunk, or message decompressed
    /// from rosbag2's message compression) read into memory; larger ones
    /// are reported and skipped (default 1 GiB).
    pub max_record_bytes: u64,
    /// Memory in bytes for the messages held at once (each one's data plus a
    /// small fixed overhead) to sort the messages outside chunks of a file that
    /// has them out of log-time order in more runs than are merged at once
    /// (default 64 MiB): such a file is read in one pass per this many bytes
    /// of them.
    pub sort_bytes: u64,
    /// Chunks of an MCAP file read, decompressed and indexed ahead by a
    /// worker thread while the caller consumes the ones before (default 2
    /// on a machine with more than one core, else 0: no worker). The
    /// messages and every count are the same either way.
    pub read_ahead: usize,
    /// Directories searched for `.msg` definitions (`DIR/<pkg>/msg/<Type>.msg`
    /// or `DIR/<pkg>/<Type>.msg`), before the bundled Jazzy set, for bags
    /// that keep none (rosbag2 sqlite3, Humble and earlier). MCAP files
    /// carry their schemas and do not use it.
    pub msg_path: Vec<std::path::PathBuf>,
    /// Most bytes of one private temporary copy in the system's temporary
    /// directory (a split rosbag2 compressed whole, decompressed; a WAL
    /// database with its `-wal`, copied to read the WAL without a `-shm`;
    /// see `scratch`). Default [`DEFAULT_SCRATCH_BYTES`] (8 GiB).
    pub scratch_bytes: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            verify_crcs: true,
            max_record_bytes: 1 << 30,
            sort_bytes: 64 << 20,
            read_ahead: if std::thread::available_parallelism().map_or(1, |n| n.get()) > 1 {
                2
            } else {
                0
            },
            msg_path: Vec::new(),
            scratch_bytes: DEFAULT_SCRATCH_BYTES,
        }
    }
}

impl ReadOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self::default()
    }

    /// Check CRCs or not.
    pub fn verify_crcs(mut self, verify: bool) -> Self {
        self.verify_crcs = verify;
        self
    }

    /// Set the record size limit.
    pub fn max_record_bytes(mut self, bytes: u64) -> Self {
        self.max_record_bytes = bytes;
        self
    }

    /// Set the read-ahead depth (0: no worker thread).
    pub fn read_ahead(mut self, chunks: usize) -> Self {
        self.read_ahead = chunks;
        self
    }

    /// Also search `dir` for message definitions (after those added before).
    pub fn msg_path(mut self, dir: impl Into<std::path::PathBuf>) -> Self {
        self.msg_path.push(dir.into());
        self
    }

    /// Set the size limit of a private temporary copy.
    pub fn scratch_bytes(mut self, bytes: u64) -> Self {
        self.scratch_bytes = bytes;
        self
    }

    /// Set the memory for sorting unordered messages outside chunks.
    pub fn sort_bytes(mut self, bytes: u64) -> Self {
        self.sort_bytes = bytes;
        self
    }
}
