//! Parsing MCAP record bodies from byte slices (no I/O).
//!
//! The parsers fill the `mcap` crate's record structs (their fields carry
//! the spec's names) but are written for hostile input: every length is
//! checked against the bytes that are left before anything is sliced or
//! allocated, strings that are not UTF-8 are decoded lossily (U+FFFD),
//! duplicate map keys keep the last value, and nothing panics.

use std::borrow::Cow;
use std::collections::BTreeMap;

use mcap::records::{
    AttachmentHeader, AttachmentIndex, Channel, ChunkHeader, ChunkIndex, Footer, Header,
    MessageHeader, Metadata, MetadataIndex, SchemaHeader, Statistics,
};

/// Size of a record's opcode and length prefix.
pub(crate) const RECORD_PREFIX: usize = 9;
/// Size of a message record's fixed fields.
pub(crate) const MESSAGE_HEADER: usize = 22;
/// The footer record's body length.
pub(crate) const FOOTER_BODY: usize = 20;

/// Why a record body did not parse.
pub(crate) type ParseError = String;

/// A cursor over a record body.
pub(crate) struct Bytes<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Bytes { buf, pos: 0 }
    }

    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    pub(crate) fn rest(&self) -> &'a [u8] {
        &self.buf[self.pos..]
    }

    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], ParseError> {
        let left = self.buf.len() - self.pos;
        if n > left {
            return Err(format!(
                "{what} needs {n} bytes at byte {}, {left} left",
                self.pos
            ));
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], ParseError> {
        let s = self.take(N, what)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub(crate) fn u16(&mut self, what: &str) -> Result<u16, ParseError> {
        Ok(u16::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn u32(&mut self, what: &str) -> Result<u32, ParseError> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    pub(crate) fn u64(&mut self, what: &str) -> Result<u64, ParseError> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    /// A `uint32` length-prefixed byte string.
    pub(crate) fn bytes32(&mut self, what: &str) -> Result<&'a [u8], ParseError> {
        let len = self.u32(what)? as usize;
        self.take(len, what)
    }

    /// A `uint32` length-prefixed string, lossily decoded.
    pub(crate) fn string(&mut self, what: &str) -> Result<String, ParseError> {
        Ok(lossy(self.bytes32(what)?))
    }

    /// A `Map<string, string>`.
    fn string_map(&mut self, what: &str) -> Result<BTreeMap<String, String>, ParseError> {
        let mut inner = Bytes::new(self.bytes32(what)?);
        let mut map = BTreeMap::new();
        while inner.pos < inner.buf.len() {
            let k = inner.string(what)?;
            let v = inner.string(what)?;
            map.insert(k, v);
        }
        Ok(map)
    }

    /// A `Map<uint16, uint64>`.
    fn u16_u64_map(&mut self, what: &str) -> Result<BTreeMap<u16, u64>, ParseError> {
        let raw = self.bytes32(what)?;
        if raw.len() % 10 != 0 {
            return Err(format!(
                "{what}: map of {} bytes is not a whole number of 10-byte entries",
                raw.len()
            ));
        }
        let mut inner = Bytes::new(raw);
        let mut map = BTreeMap::new();
        while inner.pos < inner.buf.len() {
            let k = inner.u16(what)?;
            let v = inner.u64(what)?;
            map.insert(k, v);
        }
        Ok(map)
    }
}

/// Bytes as a string, invalid UTF-8 replaced by U+FFFD.
pub(crate) fn lossy(b: &[u8]) -> String {
    match String::from_utf8_lossy(b) {
        Cow::Borrowed(s) => s.to_owned(),
        Cow::Owned(s) => s,
    }
}

/// Iterates the records of an in-memory byte range (a chunk's records or
/// the summary section): `(offset in the slice, opcode, body)`.
pub(crate) struct RecordIter<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> RecordIter<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        RecordIter { buf, pos: 0 }
    }
}

impl<'a> Iterator for RecordIter<'a> {
    type Item = Result<(usize, u8, &'a [u8]), ParseError>;

    fn next(&mut self) -> Option<Self::Item> {
        let left = self.buf.len() - self.pos;
        if left == 0 {
            return None;
        }
        let at = self.pos;
        if left < RECORD_PREFIX {
            self.pos = self.buf.len();
            return Some(Err(format!(
                "{left} stray bytes at byte {at}, less than a record header"
            )));
        }
        let opcode = self.buf[at];
        let mut len = [0u8; 8];
        len.copy_from_slice(&self.buf[at + 1..at + RECORD_PREFIX]);
        let len = u64::from_le_bytes(len);
        if len > (left - RECORD_PREFIX) as u64 {
            self.pos = self.buf.len();
            return Some(Err(format!(
                "record at byte {at} (opcode {opcode:#04x}) declares {len} bytes, {} left",
                left - RECORD_PREFIX
            )));
        }
        let start = at + RECORD_PREFIX;
        let end = start + len as usize;
        self.pos = end;
        Some(Ok((at, opcode, &self.buf[start..end])))
    }
}

pub(crate) fn header(body: &[u8]) -> Result<Header, ParseError> {
    let mut b = Bytes::new(body);
    Ok(Header {
        profile: b.string("profile")?,
        library: b.string("library")?,
    })
}

pub(crate) fn footer(body: &[u8]) -> Result<Footer, ParseError> {
    let mut b = Bytes::new(body);
    Ok(Footer {
        summary_start: b.u64("summary_start")?,
        summary_offset_start: b.u64("summary_offset_start")?,
        summary_crc: b.u32("summary_crc")?,
    })
}

pub(crate) fn schema(body: &[u8]) -> Result<(SchemaHeader, &[u8]), ParseError> {
    let mut b = Bytes::new(body);
    let header = SchemaHeader {
        id: b.u16("id")?,
        name: b.string("name")?,
        encoding: b.string("encoding")?,
    };
    let data = b.bytes32("data")?;
    Ok((header, data))
}

pub(crate) fn channel(body: &[u8]) -> Result<Channel, ParseError> {
    let mut b = Bytes::new(body);
    Ok(Channel {
        id: b.u16("id")?,
        schema_id: b.u16("schema_id")?,
        topic: b.string("topic")?,
        message_encoding: b.string("message_encoding")?,
        metadata: b.string_map("metadata")?,
    })
}

/// The fixed fields of a message record and its data. The hot path: no
/// allocation.
#[inline]
pub(crate) fn message(body: &[u8]) -> Option<(MessageHeader, &[u8])> {
    if body.len() < MESSAGE_HEADER {
        return None;
    }
    let u64_at = |i: usize| {
        let mut a = [0u8; 8];
        a.copy_from_slice(&body[i..i + 8]);
        u64::from_le_bytes(a)
    };
    let header = MessageHeader {
        channel_id: u16::from_le_bytes([body[0], body[1]]),
        sequence: u32::from_le_bytes([body[2], body[3], body[4], body[5]]),
        log_time: u64_at(6),
        publish_time: u64_at(14),
    };
    Some((header, &body[MESSAGE_HEADER..]))
}

/// A chunk's header and the byte range of its compressed records in `body`.
pub(crate) fn chunk(body: &[u8]) -> Result<(ChunkHeader, std::ops::Range<usize>), ParseError> {
    let mut b = Bytes::new(body);
    let header = ChunkHeader {
        message_start_time: b.u64("message_start_time")?,
        message_end_time: b.u64("message_end_time")?,
        uncompressed_size: b.u64("uncompressed_size")?,
        uncompressed_crc: b.u32("uncompressed_crc")?,
        compression: b.string("compression")?,
        compressed_size: b.u64("compressed_size")?,
    };
    let rest = b.rest();
    if header.compressed_size > rest.len() as u64 {
        return Err(format!(
            "compressed size {} exceeds the {} bytes left in the record",
            header.compressed_size,
            rest.len()
        ));
    }
    let start = b.pos();
    let end = start + header.compressed_size as usize;
    Ok((header, start..end))
}

/// A chunk's header from the start of a cut-off chunk body, and where its
/// records start; `None` if the header itself is incomplete.
pub(crate) fn chunk_header_prefix(body: &[u8]) -> Option<(ChunkHeader, usize)> {
    let mut b = Bytes::new(body);
    let header = ChunkHeader {
        message_start_time: b.u64("").ok()?,
        message_end_time: b.u64("").ok()?,
        uncompressed_size: b.u64("").ok()?,
        uncompressed_crc: b.u32("").ok()?,
        compression: b.string("").ok()?,
        compressed_size: b.u64("").ok()?,
    };
    Some((header, b.pos()))
}

/// A message index's channel and number of entries (the entries themselves
/// are not needed: the readers index chunks themselves).
pub(crate) fn message_index_count(body: &[u8]) -> Result<(u16, u64), ParseError> {
    let mut b = Bytes::new(body);
    let channel = b.u16("channel_id")?;
    let len = b.u32("records")?;
    if len % 16 != 0 || len as usize > b.rest().len() {
        return Err(format!(
            "records array of {len} bytes does not fit or is not a whole number of entries"
        ));
    }
    Ok((channel, u64::from(len / 16)))
}

/// Log times of a message index's entries, for counting messages in a range.
pub(crate) fn message_index_times(body: &[u8]) -> Result<(u16, Vec<u64>), ParseError> {
    let (channel, count) = message_index_count(body)?;
    let mut b = Bytes::new(&body[6..]);
    let mut times = Vec::with_capacity(count as usize);
    for _ in 0..count {
        times.push(b.u64("log_time")?);
        b.u64("offset")?;
    }
    Ok((channel, times))
}

pub(crate) fn chunk_index(body: &[u8]) -> Result<ChunkIndex, ParseError> {
    let mut b = Bytes::new(body);
    Ok(ChunkIndex {
        message_start_time: b.u64("message_start_time")?,
        message_end_time: b.u64("message_end_time")?,
        chunk_start_offset: b.u64("chunk_start_offset")?,
        chunk_length: b.u64("chunk_length")?,
        message_index_offsets: b.u16_u64_map("message_index_offsets")?,
        message_index_length: b.u64("message_index_length")?,
        compression: b.string("compression")?,
        compressed_size: b.u64("compressed_size")?,
        uncompressed_size: b.u64("uncompressed_size")?,
    })
}

/// An attachment's header fields, its data length and where the data
/// starts in the body. Works on a prefix of the body.
pub(crate) fn attachment_header(
    prefix: &[u8],
) -> Result<(AttachmentHeader, u64, usize), ParseError> {
    let mut b = Bytes::new(prefix);
    let header = AttachmentHeader {
        log_time: b.u64("log_time")?,
        create_time: b.u64("create_time")?,
        name: b.string("name")?,
        media_type: b.string("media_type")?,
    };
    let data_len = b.u64("data length")?;
    Ok((header, data_len, b.pos()))
}

pub(crate) fn attachment_index(body: &[u8]) -> Result<AttachmentIndex, ParseError> {
    let mut b = Bytes::new(body);
    Ok(AttachmentIndex {
        offset: b.u64("offset")?,
        length: b.u64("length")?,
        log_time: b.u64("log_time")?,
        create_time: b.u64("create_time")?,
        data_size: b.u64("data_size")?,
        name: b.string("name")?,
        media_type: b.string("media_type")?,
    })
}

pub(crate) fn statistics(body: &[u8]) -> Result<Statistics, ParseError> {
    let mut b = Bytes::new(body);
    Ok(Statistics {
        message_count: b.u64("message_count")?,
        schema_count: b.u16("schema_count")?,
        channel_count: b.u32("channel_count")?,
        attachment_count: b.u32("attachment_count")?,
        metadata_count: b.u32("metadata_count")?,
        chunk_count: b.u32("chunk_count")?,
        message_start_time: b.u64("message_start_time")?,
        message_end_time: b.u64("message_end_time")?,
        channel_message_counts: b.u16_u64_map("channel_message_counts")?,
    })
}

pub(crate) fn metadata(body: &[u8]) -> Result<Metadata, ParseError> {
    let mut b = Bytes::new(body);
    Ok(Metadata {
        name: b.string("name")?,
        metadata: b.string_map("metadata")?,
    })
}

pub(crate) fn metadata_index(body: &[u8]) -> Result<MetadataIndex, ParseError> {
    let mut b = Bytes::new(body);
    Ok(MetadataIndex {
        offset: b.u64("offset")?,
        length: b.u64("length")?,
        name: b.string("name")?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lossy_strings_and_short_bodies_do_not_panic() {
        let mut body = Vec::new();
        body.extend_from_slice(&3u32.to_le_bytes());
        body.extend_from_slice(b"a\xffb");
        body.extend_from_slice(&100u32.to_le_bytes());
        assert!(header(&body).is_err());
        let mut ok = body[..7].to_vec();
        ok.extend_from_slice(&0u32.to_le_bytes());
        assert_eq!(header(&ok).unwrap().profile, "a\u{fffd}b");
        for n in 0..ok.len() {
            let _ = header(&ok[..n]);
            let _ = chunk(&ok[..n]);
            let _ = attachment_header(&ok[..n]);
            let _ = statistics(&ok[..n]);
        }
        assert!(message(&[0; 21]).is_none());
    }

    #[test]
    fn record_iter_rejects_overlong_records() {
        let mut buf = vec![5u8];
        buf.extend_from_slice(&u64::MAX.to_le_bytes());
        let mut it = RecordIter::new(&buf);
        assert!(it.next().unwrap().is_err());
        assert!(it.next().is_none());
    }
}
