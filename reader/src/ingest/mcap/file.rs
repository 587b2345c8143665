//! MCAP records read from a [`BagFile`] by offset: the 9-byte record
//! prefix (opcode, body length) checked against the file size and a limit
//! before the body is allocated.

use super::super::error::{Cut, IngestError, Result};
use super::super::file::BagFile;
use super::records::RECORD_PREFIX;

impl BagFile {
    /// Read the record starting at `offset` whose body must fit in the file
    /// and in `limit`: returns its opcode, body in `buf`.
    pub(crate) fn read_record_at(
        &mut self,
        offset: u64,
        limit: u64,
        buf: &mut Vec<u8>,
    ) -> Result<u8> {
        let (opcode, len) = self.record_header_at(offset)?;
        if len > limit {
            return Err(IngestError::RecordTooLarge {
                path: self.path().to_owned(),
                offset,
                opcode,
                len,
                limit,
            });
        }
        self.read_vec(len, buf)?;
        Ok(opcode)
    }

    /// The opcode and body length of the record at `offset`, checked
    /// against the file size; leaves the position at the body.
    pub(crate) fn record_header_at(&mut self, offset: u64) -> Result<(u8, u64)> {
        let left = self.len().saturating_sub(offset);
        if left < RECORD_PREFIX as u64 {
            return Err(self.truncated(Cut::RecordHeader { offset }));
        }
        let mut pre = [0u8; RECORD_PREFIX];
        self.read_at(offset, &mut pre)?;
        let opcode = pre[0];
        let mut l = [0u8; 8];
        l.copy_from_slice(&pre[1..]);
        let len = u64::from_le_bytes(l);
        if len > left - RECORD_PREFIX as u64 {
            return Err(self.truncated(Cut::Record {
                offset,
                opcode,
                declared_len: len,
            }));
        }
        Ok((opcode, len))
    }
}
