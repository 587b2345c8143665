//! Reading one MCAP attachment's record through its summary index entry:
//! bounds checked against the file and a size limit before anything is
//! allocated, the record parsed (and its CRC checked) by the mcap crate.
//! Used by `runlog` (the model and scenario a pumalab run carries) and by
//! `convert` (attachments copied).

use std::path::Path;

use mcap::records::AttachmentIndex;

use crate::ingest::file::BagFile;
use crate::ingest::summary::FileSummary;

/// The attachment `idx` points at in the MCAP file `path`, read whole (at
/// most `max_bytes`); `Err` says why not, without the path or name, which
/// the caller adds.
pub fn read_attachment(
    path: &Path,
    idx: &AttachmentIndex,
    max_bytes: u64,
) -> Result<mcap::Attachment<'static>, String> {
    let file = BagFile::open(path).map_err(|e| e.to_string())?;
    read_from(file, idx, max_bytes)
}

impl FileSummary {
    /// [`read_attachment`] of this file (from its private copy, if it is
    /// read from one).
    pub fn read_attachment(
        &self,
        idx: &AttachmentIndex,
        max_bytes: u64,
    ) -> Result<mcap::Attachment<'static>, String> {
        let file = self.open_file().map_err(|e| e.to_string())?;
        read_from(file, idx, max_bytes)
    }
}

fn read_from(
    mut file: BagFile,
    idx: &AttachmentIndex,
    max_bytes: u64,
) -> Result<mcap::Attachment<'static>, String> {
    if idx.length > max_bytes {
        return Err(format!(
            "{} bytes, more than the record limit of {max_bytes}",
            idx.length
        ));
    }
    if idx
        .offset
        .checked_add(idx.length)
        .is_none_or(|end| end > file.len())
    {
        return Err("it runs past the end of the file".into());
    }
    let mut buf = vec![0u8; idx.length as usize];
    file.read_at(idx.offset, &mut buf)
        .map_err(|e| e.to_string())?;
    let local = AttachmentIndex {
        offset: 0,
        ..idx.clone()
    };
    let a = mcap::read::attachment(&buf, &local).map_err(|e| e.to_string())?;
    Ok(mcap::Attachment {
        log_time: a.log_time,
        create_time: a.create_time,
        name: a.name,
        media_type: a.media_type,
        data: std::borrow::Cow::Owned(a.data.into_owned()),
    })
}
