//! Reading one MCAP attachment's record through its summary index entry:
//! bounds checked against the file and a size limit before anything is
//! allocated, the record parsed (and its CRC checked) by the mcap crate.
//! Used by `runlog` (the model and scenario a pumalab run carries) and by
//! `convert` (attachments copied).

use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use mcap::records::AttachmentIndex;

/// The attachment `idx` points at in the MCAP file `path`, read whole (at
/// most `max_bytes`); `Err` says why not, without the path or name, which
/// the caller adds.
pub fn read_attachment(
    path: &Path,
    idx: &AttachmentIndex,
    max_bytes: u64,
) -> Result<mcap::Attachment<'static>, String> {
    if idx.length > max_bytes {
        return Err(format!(
            "{} bytes, more than the record limit of {max_bytes}",
            idx.length
        ));
    }
    let mut file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let len = file.metadata().map_err(|e| e.to_string())?.len();
    if idx
        .offset
        .checked_add(idx.length)
        .is_none_or(|end| end > len)
    {
        return Err("it runs past the end of the file".into());
    }
    file.seek(SeekFrom::Start(idx.offset))
        .map_err(|e| e.to_string())?;
    let mut buf = vec![0u8; idx.length as usize];
    file.read_exact(&mut buf).map_err(|e| e.to_string())?;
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
