//! The I/O adapter of every format: a file read through a buffer, by offset, with every
//! length checked against the file size before anything is allocated.
//! Never memory-mapped: resident memory stays bounded by the largest record
//! held at once. A file read from a private decompressed copy
//! ([`Scratch::Unlinked`]) is read through a view of that handle, under the
//! split's own name in every message.

use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

use super::error::{Cut, IngestError, Result};
use super::scratch::{Scratch, View};

const BUF_BYTES: usize = 64 * 1024;

/// What a [`BagFile`] reads: the file itself, or a view of its private copy.
enum Backing {
    File(File),
    View(View),
}

impl Read for Backing {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Backing::File(f) => f.read(buf),
            Backing::View(v) => v.read(buf),
        }
    }
}

impl Seek for Backing {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        match self {
            Backing::File(f) => f.seek(to),
            Backing::View(v) => v.seek(to),
        }
    }
}

/// An open file of any format (MCAP, ROS 1 bag; sqlite3 for its first
/// bytes), read by offset through a buffer.
pub(crate) struct BagFile {
    path: PathBuf,
    r: BufReader<Backing>,
    len: u64,
    /// Offset of the next byte `r` returns.
    pos: u64,
}

impl BagFile {
    pub(crate) fn open(path: &Path) -> Result<Self> {
        Self::open_in(path, None)
    }

    /// Open `path`, or, when it has one, its private copy `scratch`
    /// (errors still name `path`).
    pub(crate) fn open_in(path: &Path, scratch: Option<&Scratch>) -> Result<Self> {
        let io = |e| IngestError::io(path, e);
        let (backing, len) = match scratch {
            Some(Scratch::Unlinked(f)) => {
                let v = View::of(f).map_err(io)?;
                let len = v.len();
                (Backing::View(v), len)
            }
            Some(s @ Scratch::Dir { .. }) => {
                let p = s.db_path().unwrap_or(path);
                let file = File::open(p).map_err(io)?;
                let len = file.metadata().map_err(io)?.len();
                (Backing::File(file), len)
            }
            None => {
                let file = File::open(path).map_err(io)?;
                let len = file.metadata().map_err(io)?.len();
                (Backing::File(file), len)
            }
        };
        Ok(BagFile {
            path: path.to_owned(),
            r: BufReader::with_capacity(BUF_BYTES, backing),
            len,
            pos: 0,
        })
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    pub(crate) fn len(&self) -> u64 {
        self.len
    }

    fn err(&self, e: std::io::Error) -> IngestError {
        IngestError::io(&self.path, e)
    }

    /// Move to `offset`, keeping the buffer when the target is close ahead.
    pub(crate) fn seek(&mut self, offset: u64) -> Result<()> {
        if offset == self.pos {
            return Ok(());
        }
        let delta = offset as i128 - self.pos as i128;
        if (0..BUF_BYTES as i128).contains(&delta) {
            self.r
                .seek_relative(delta as i64)
                .map_err(|e| self.err(e))?;
        } else {
            self.r
                .seek(SeekFrom::Start(offset))
                .map_err(|e| self.err(e))?;
        }
        self.pos = offset;
        Ok(())
    }

    /// Read exactly `buf.len()` bytes at the current position.
    pub(crate) fn read_exact(&mut self, buf: &mut [u8]) -> Result<()> {
        self.r.read_exact(buf).map_err(|e| self.err(e))?;
        self.pos += buf.len() as u64;
        Ok(())
    }

    /// Read `len` bytes at the current position into `buf` (resized). The
    /// caller has checked `len` against the file size.
    pub(crate) fn read_vec(&mut self, len: u64, buf: &mut Vec<u8>) -> Result<()> {
        let n = usize::try_from(len)
            .map_err(|_| self.err(std::io::Error::other("length exceeds memory")))?;
        buf.clear();
        buf.resize(n, 0);
        self.read_exact(buf)
    }

    pub(crate) fn read_at(&mut self, offset: u64, buf: &mut [u8]) -> Result<()> {
        self.seek(offset)?;
        self.read_exact(buf)
    }

    pub(crate) fn truncated(&self, cut: Cut) -> IngestError {
        IngestError::Truncated {
            path: self.path.clone(),
            at: self.len,
            cut,
        }
    }
}
