//! Reading rosbag2 sqlite3 databases (.db3): the [`super::format`] contract for this format.
//! (Skeleton: the reader lands with issue 11.)

use std::path::Path;

use super::error::{IngestError, Result};
use super::format::RawStream;
use super::summary::FileSummary;
use super::ReadOptions;

/// The summary of the file at `path`.
pub(crate) fn summarize(path: &Path, _opts: &ReadOptions) -> Result<FileSummary> {
    Err(IngestError::UnsupportedBag {
        path: path.to_owned(),
        reason: "rosbag2 sqlite3 databases (.db3) are not read yet".into(),
    })
}

/// The messages of the file `summary` describes, in log-time order.
pub(crate) fn open_stream<'s>(
    summary: &'s FileSummary,
    _opts: &ReadOptions,
) -> Result<Box<dyn RawStream + 's>> {
    Err(IngestError::UnsupportedBag {
        path: summary.path.clone(),
        reason: "rosbag2 sqlite3 databases (.db3) are not read yet".into(),
    })
}
