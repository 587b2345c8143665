//! A ROS 1 chunk's records from its stored bytes (no I/O): decompression
//! (`none`, `bz2`, `lz4`: LZ4 *frames*, as roslz4 and rosbags write them)
//! into a reused buffer, the output bounded by the chunk header's `size`
//! (itself checked against the record size limit first), and the walk over
//! the records inside that finds the message data records.

use std::io::Read;

use mcap::records::ChunkHeader;

use super::super::chunk::{ChunkFault, Decompressor};
use super::records::{self, RecordIter, OP_CONNECTION, OP_MESSAGE};

/// A chunk's compression, from its header's `compression` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Compression {
    None,
    Bz2,
    Lz4,
}

impl Compression {
    pub(super) fn parse(s: &str) -> Option<Self> {
        match s {
            "none" => Some(Compression::None),
            "bz2" => Some(Compression::Bz2),
            "lz4" => Some(Compression::Lz4),
            _ => None,
        }
    }

    /// The MCAP name `info` shows (`""` for none).
    pub(super) fn mcap_name(self) -> &'static str {
        match self {
            Compression::None => "",
            Compression::Bz2 => "bz2",
            Compression::Lz4 => "lz4",
        }
    }
}

/// Decompress `src` (a chunk's data) into `out` (cleared first), to
/// exactly `size` bytes or an error; `limit` bounds `size`. Uncompressed
/// chunks are not copied: `Ok(false)` means use `src`.
pub(super) fn decompress(
    d: &mut Decompressor,
    compression: Compression,
    src: &[u8],
    size: u32,
    limit: u64,
    out: &mut Vec<u8>,
) -> Result<bool, String> {
    let size64 = u64::from(size);
    if size64 > limit {
        return Err(format!(
            "declared uncompressed size {size} is above the limit of {limit} bytes"
        ));
    }
    match compression {
        Compression::None | Compression::Lz4 => {
            // The MCAP reader's: the empty string is none, and lz4 is read
            // as LZ4 frames (one or more) through liblz4, bounded by `size`.
            let header = ChunkHeader {
                message_start_time: 0,
                message_end_time: 0,
                uncompressed_size: size64,
                uncompressed_crc: 0,
                compressed_size: src.len() as u64,
                compression: compression.mcap_name().to_owned(),
            };
            d.decompress(&header, src, limit, out).map_err(|f| match f {
                ChunkFault::Bad(reason) => reason,
                ChunkFault::UnknownCompression(c) => format!("unknown compression `{c}`"),
                ChunkFault::Crc { .. } => "CRC mismatch".to_owned(),
            })
        }
        Compression::Bz2 => {
            let size = size as usize;
            out.clear();
            // Room for a plausible ratio up front; beyond that the output
            // grows only as bzip2 produces it.
            out.reserve(size.min(src.len().saturating_mul(32).saturating_add(64 * 1024)));
            let mut dec = bzip2::read::BzDecoder::new(src);
            (&mut dec)
                .take(size64)
                .read_to_end(out)
                .map_err(|e| format!("bz2 decompression failed: {e}"))?;
            if out.len() == size && dec.read(&mut [0u8; 1]).is_ok_and(|k| k > 0) {
                return Err(format!(
                    "bz2 chunk decompresses to more than the {size} bytes its header says"
                ));
            }
            if out.len() != size {
                return Err(format!(
                    "decompressed to {} bytes, header says {size}",
                    out.len()
                ));
            }
            Ok(true)
        }
    }
}

/// One message data record of a chunk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Msg {
    /// Where the message bytes start in the chunk's records.
    pub off: u32,
    pub len: u32,
    pub conn: u32,
    pub time_ns: u64,
}

/// What a chunk's records hold besides messages.
pub(super) enum Item<'a> {
    Message(Msg),
    /// A connection record: where it starts in the chunk, header, data.
    Connection(usize, &'a [u8], &'a [u8]),
}

/// Walk a chunk's records (`data`, at most 4 GiB), calling `f` for each
/// message data and connection record; other records are passed over.
/// `Err` (naming the byte in the chunk) at the first record that does not
/// frame or whose header does not parse.
pub(super) fn walk<'a>(data: &'a [u8], mut f: impl FnMut(Item<'a>)) -> Result<(), String> {
    if u32::try_from(data.len()).is_err() {
        return Err("chunk records above 4 GiB".into());
    }
    for rec in RecordIter::new(data) {
        let (at, header, body) = rec?;
        let c = records::common(header)
            .map_err(|e| format!("record at byte {at} of the chunk: {e}"))?;
        match c.op {
            Some(OP_MESSAGE) => {
                let (Some(conn), Some(time_ns)) = (c.conn, c.time_ns) else {
                    return Err(format!(
                        "message data record at byte {at} of the chunk: no `conn` or `time` field"
                    ));
                };
                // Past the two length fields and the header; below 4 GiB
                // (checked above).
                let off = (at + 8 + header.len()) as u32;
                f(Item::Message(Msg {
                    off,
                    len: body.len() as u32,
                    conn,
                    time_ns,
                }));
            }
            Some(OP_CONNECTION) => f(Item::Connection(at, header, body)),
            _ => {}
        }
    }
    Ok(())
}
