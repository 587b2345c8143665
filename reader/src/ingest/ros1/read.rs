//! Top-level records of a ROS 1 bag read from the file: one record's
//! lengths and header, checked against the bytes the file has and
//! [`crate::ingest::options::ReadOptions::max_record_bytes`] before anything is
//! read into memory, and the search for the next record after a damaged
//! one (`resync`).

use super::records::{self, OP_CHUNK, OP_CHUNK_INFO, OP_INDEX_DATA};
use crate::ingest::error::{Cut, Result};
use crate::ingest::file::BagFile;

/// A record whose lengths and header have been read (the header is in the
/// caller's buffer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Head {
    /// Where the record starts (its header length field).
    pub offset: u64,
    pub op: u8,
    /// Where its data starts.
    pub data_pos: u64,
    pub data_len: u32,
}

impl Head {
    /// Where the next record starts.
    pub fn end(&self) -> u64 {
        self.data_pos + u64::from(self.data_len)
    }
}

/// Why a record could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Fault {
    /// Its lengths run past the end of the file (a cut-off file, or a
    /// damaged length).
    Cut(Cut),
    /// Its lengths fit the file but the record is unusable; `end` is
    /// where it ends when its lengths can be believed.
    Bad {
        op: u8,
        reason: String,
        end: Option<u64>,
    },
}

fn u32_le(b: [u8; 4]) -> u32 {
    u32::from_le_bytes(b)
}

/// Read the lengths and header of the record at `offset` into `header`.
/// `Err` only for I/O errors.
pub(super) fn read_head(
    file: &mut BagFile,
    offset: u64,
    limit: u64,
    header: &mut Vec<u8>,
) -> Result<std::result::Result<Head, Fault>> {
    let left = file.len().saturating_sub(offset);
    let cut = |op: Option<u8>, declared_len: Option<u64>| {
        Ok(Err(Fault::Cut(Cut::Ros1Record {
            offset,
            op,
            declared_len,
        })))
    };
    if left < 4 {
        return cut(None, None);
    }
    let mut l = [0u8; 4];
    file.read_at(offset, &mut l)?;
    let hl = u64::from(u32_le(l));
    if hl > left - 4 {
        return cut(None, Some(hl + 8));
    }
    if hl > limit {
        return Ok(Err(Fault::Bad {
            op: 0,
            reason: format!("its header declares {hl} bytes, above the limit of {limit}"),
            end: None,
        }));
    }
    file.read_vec(hl, header)?;
    let op = records::op(header);
    let after = left - 4 - hl;
    if after < 4 {
        return cut(op.as_ref().ok().copied(), None);
    }
    file.read_exact(&mut l)?;
    let dl = u32_le(l);
    if u64::from(dl) > after - 4 {
        return cut(op.as_ref().ok().copied(), Some(hl + 8 + u64::from(dl)));
    }
    let data_pos = offset + 8 + hl;
    let end = data_pos + u64::from(dl);
    match op {
        Ok(op) => Ok(Ok(Head {
            offset,
            op,
            data_pos,
            data_len: dl,
        })),
        Err(reason) => Ok(Err(Fault::Bad {
            op: 0,
            reason: format!("its header does not parse: {reason}"),
            end: Some(end),
        })),
    }
}

/// Read the data of `head` into `buf`, refusing more than `limit` bytes.
pub(super) fn read_data(
    file: &mut BagFile,
    head: &Head,
    limit: u64,
    buf: &mut Vec<u8>,
) -> Result<std::result::Result<(), String>> {
    if u64::from(head.data_len) > limit {
        return Ok(Err(format!(
            "its data declares {} bytes, above the limit of {limit}",
            head.data_len
        )));
    }
    file.seek(head.data_pos)?;
    file.read_vec(u64::from(head.data_len), buf)?;
    Ok(Ok(()))
}

/// Fields a record header may hold before its `op` field (bytes).
const MAX_BEFORE_OP: usize = 256;
const WINDOW: usize = 64 * 1024;
/// `field_len = 4`, `op=`: the start of an `op` field.
const OP_FIELD: [u8; 7] = [4, 0, 0, 0, b'o', b'p', b'='];

/// The offset of the first record at or after `from` that reads as a
/// chunk, index data or chunk info record (the top-level records that can
/// follow damage: connection and message data records also occur inside
/// uncompressed chunks), or `None` when there is none before the end.
pub(super) fn resync(file: &mut BagFile, from: u64, limit: u64) -> Result<Option<u64>> {
    let len = file.len();
    let mut window = Vec::new();
    let mut header = Vec::new();
    // Hits at or after this offset have not been tried yet.
    let mut new_from = from;
    let field = OP_FIELD.len() + 1;
    while new_from + field as u64 <= len {
        let start = new_from
            .saturating_sub((4 + MAX_BEFORE_OP) as u64)
            .max(from);
        let n = (len - start).min(WINDOW as u64);
        file.seek(start)?;
        file.read_vec(n, &mut window)?;
        let mut i = (new_from - start) as usize;
        while let Some(k) = find(window.get(i..).unwrap_or(&[]), &OP_FIELD) {
            let hit = i + k;
            i = hit + 1;
            let Some(&op) = window.get(hit + OP_FIELD.len()) else {
                break;
            };
            if !matches!(op, OP_CHUNK | OP_INDEX_DATA | OP_CHUNK_INFO) {
                continue;
            }
            // The header starts (with its length) at most MAX_BEFORE_OP
            // bytes before the `op` field, all of it in the window.
            for s in hit.saturating_sub(4 + MAX_BEFORE_OP)..=hit.saturating_sub(4) {
                if s + 4 > hit {
                    break;
                }
                let hl =
                    u32::from_le_bytes([window[s], window[s + 1], window[s + 2], window[s + 3]])
                        as usize;
                if hl > WINDOW || s + 4 + hl < hit + field {
                    continue;
                }
                let at = start + s as u64;
                if plausible(file, at, limit, &mut header)? {
                    return Ok(Some(at));
                }
            }
        }
        // Every hit whose op field ends inside the window has been tried.
        let next = start + n + 1 - field as u64;
        if start + n >= len || next <= new_from {
            break;
        }
        new_from = next;
    }
    Ok(None)
}

/// Whether a whole, well-formed chunk, index data or chunk info header
/// starts at `at`.
fn plausible(file: &mut BagFile, at: u64, limit: u64, header: &mut Vec<u8>) -> Result<bool> {
    let Ok(head) = read_head(file, at, limit, header)? else {
        return Ok(false);
    };
    Ok(match head.op {
        OP_CHUNK => records::chunk_header(header)
            .is_ok_and(|c| matches!(c.compression.as_str(), "none" | "bz2" | "lz4")),
        OP_INDEX_DATA => records::index_data_header(header).is_ok_and(|(_, count)| {
            u64::from(count) * records::INDEX_ENTRY as u64 == u64::from(head.data_len)
        }),
        OP_CHUNK_INFO => records::chunk_info_header(header).is_ok_and(|h| {
            u64::from(h.count) * records::CHUNK_INFO_ENTRY as u64 == u64::from(head.data_len)
        }),
        _ => false,
    })
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}
