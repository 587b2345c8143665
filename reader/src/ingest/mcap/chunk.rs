//! Chunk contents from byte slices (no I/O): decompression (zstd, lz4,
//! none) into a reused buffer, the CRC check, and the framing of the
//! records inside.

use std::io::Read;
use std::path::Path;

use mcap::records::{op, ChunkHeader};

use super::records::{self, RecordIter};
use crate::ingest::error::IngestError;

/// Why a chunk's contents cannot be used.
#[derive(Debug)]
pub(crate) enum ChunkFault {
    /// Compression other than zstd, lz4 or none.
    UnknownCompression(String),
    /// Anything else, as a sentence.
    Bad(String),
    /// CRC of the uncompressed records differs from the stored one.
    Crc { expected: u32, actual: u32 },
}

impl ChunkFault {
    /// The error this fault is for the chunk record at `offset` in the
    /// file at `path`.
    pub(crate) fn at(self, path: &Path, offset: u64) -> IngestError {
        let path = path.to_owned();
        match self {
            ChunkFault::UnknownCompression(compression) => IngestError::UnknownCompression {
                path,
                offset,
                compression,
            },
            ChunkFault::Bad(reason) => IngestError::BadChunk {
                path,
                offset,
                reason,
            },
            ChunkFault::Crc { expected, actual } => IngestError::ChunkCrc {
                path,
                offset,
                expected,
                actual,
            },
        }
    }
}

/// Decompressors, reused from chunk to chunk.
pub(crate) struct Decompressor {
    zstd: Option<zstd::bulk::Decompressor<'static>>,
}

impl Decompressor {
    pub(crate) fn new() -> Self {
        Decompressor { zstd: None }
    }

    /// Decompress `src` into `out` (cleared first), checking the declared
    /// uncompressed size against `limit` and the output. Uncompressed chunks
    /// are not copied: the caller uses `src` when this returns `Ok(false)`.
    pub(crate) fn decompress(
        &mut self,
        header: &ChunkHeader,
        src: &[u8],
        limit: u64,
        out: &mut Vec<u8>,
    ) -> Result<bool, ChunkFault> {
        let size = header.uncompressed_size;
        if size > limit {
            return Err(ChunkFault::Bad(format!(
                "declared uncompressed size {size} is above the limit of {limit} bytes"
            )));
        }
        let size = size as usize;
        match header.compression.as_str() {
            "" => {
                if src.len() != size {
                    return Err(ChunkFault::Bad(format!(
                        "uncompressed chunk holds {} bytes, header says {size}",
                        src.len()
                    )));
                }
                Ok(false)
            }
            "zstd" => {
                self.zstd_into(src, size, out)?;
                Ok(true)
            }
            "lz4" => {
                lz4_into(src, size, out)?;
                Ok(true)
            }
            other => Err(ChunkFault::UnknownCompression(other.to_owned())),
        }
    }

    /// Decompress the zstd chunk `src` into `out`, `size` bytes as its
    /// header says.
    fn zstd_into(&mut self, src: &[u8], size: usize, out: &mut Vec<u8>) -> Result<(), ChunkFault> {
        if self.zstd.is_none() {
            let d = zstd::bulk::Decompressor::new()
                .map_err(|e| ChunkFault::Bad(format!("zstd init failed: {e}")))?;
            self.zstd = Some(d);
        }
        let Some(d) = self.zstd.as_mut() else {
            return Err(ChunkFault::Bad("zstd unavailable".into()));
        };
        // Decompress in one call into room for a plausible ratio. A chunk
        // that needs more room (or a corrupt one) is streamed instead, so
        // that the output grows only with the bytes zstd really produces: a
        // lying size then costs neither memory nor address space.
        let first = size.min(plausible(src.len()));
        out.clear();
        out.reserve(first);
        match d.decompress_to_buffer(src, out) {
            Ok(n) => {
                check_size(n, size)?;
                return Ok(());
            }
            Err(e) if first == size => {
                return Err(ChunkFault::Bad(format!("zstd decompression failed: {e}")))
            }
            Err(_) => {}
        }
        out.clear();
        let mut dec = zstd::stream::read::Decoder::with_buffer(src)
            .map_err(|e| ChunkFault::Bad(format!("zstd init failed: {e}")))?;
        (&mut dec)
            .take(size as u64)
            .read_to_end(out)
            .map_err(|e| ChunkFault::Bad(format!("zstd decompression failed: {e}")))?;
        if out.len() == size && dec.read(&mut [0u8; 1]).is_ok_and(|k| k > 0) {
            return Err(ChunkFault::Bad(format!(
                "zstd chunk decompresses to more than the {size} bytes its header says"
            )));
        }
        check_size(out.len(), size)?;
        Ok(())
    }
}

/// Decompress the lz4 chunk `src` into `out`, `size` bytes as its header
/// says.
fn lz4_into(src: &[u8], size: usize, out: &mut Vec<u8>) -> Result<(), ChunkFault> {
    out.clear();
    out.reserve(size.min(plausible(src.len())));
    let mut input = src;
    // A chunk may hold several lz4 frames: decode them all, up to one byte
    // more than the declared size (more is an error, never silently cut off).
    while !input.is_empty() {
        let mut dec = lz4::Decoder::new(input)
            .map_err(|e| ChunkFault::Bad(format!("lz4 init failed: {e}")))?;
        let want = (size - out.len().min(size)) as u64 + 1;
        (&mut dec)
            .take(want)
            .read_to_end(out)
            .map_err(|e| ChunkFault::Bad(format!("lz4 decompression failed: {e}")))?;
        if out.len() > size {
            break;
        }
        let (rest, res) = dec.finish();
        res.map_err(|e| ChunkFault::Bad(format!("lz4 decompression failed: {e}")))?;
        if rest.len() >= input.len() {
            break;
        }
        input = rest;
    }
    if out.len() > size {
        return Err(ChunkFault::Bad(format!(
            "lz4 chunk decompresses to more than the {size} bytes its header says"
        )));
    }
    check_size(out.len(), size)?;
    Ok(())
}

/// Output room to reserve up front for `compressed` bytes (a 32:1 ratio).
fn plausible(compressed: usize) -> usize {
    compressed.saturating_mul(32).saturating_add(64 * 1024)
}

fn check_size(n: usize, size: usize) -> Result<(), ChunkFault> {
    if n != size {
        return Err(ChunkFault::Bad(format!(
            "decompressed to {n} bytes, header says {size}"
        )));
    }
    Ok(())
}

/// Check the CRC of a chunk's uncompressed records (0 means not stored).
pub(crate) fn check_crc(header: &ChunkHeader, data: &[u8]) -> Result<(), ChunkFault> {
    if header.uncompressed_crc == 0 {
        return Ok(());
    }
    let actual = crc32fast::hash(data);
    if actual != header.uncompressed_crc {
        return Err(ChunkFault::Crc {
            expected: header.uncompressed_crc,
            actual,
        });
    }
    Ok(())
}

/// Walk the records of a chunk once, checking framing and message headers;
/// returns the number of message records.
pub(crate) fn validate(data: &[u8]) -> Result<u64, ChunkFault> {
    let mut messages = 0u64;
    for rec in RecordIter::new(data) {
        let (at, opcode, body) = rec.map_err(ChunkFault::Bad)?;
        match opcode {
            op::MESSAGE => {
                if records::message(body).is_none() {
                    return Err(ChunkFault::Bad(format!(
                        "message record at byte {at} of the chunk is too short"
                    )));
                }
                messages += 1;
            }
            op::SCHEMA => {
                records::schema(body)
                    .map_err(|e| ChunkFault::Bad(format!("schema record at byte {at}: {e}")))?;
            }
            op::CHANNEL => {
                records::channel(body)
                    .map_err(|e| ChunkFault::Bad(format!("channel record at byte {at}: {e}")))?;
            }
            _ => {}
        }
    }
    Ok(messages)
}

/// Messages in a chunk's records, counted leniently (for reporting what a
/// corrupt chunk held): stops at the first framing error.
pub(crate) fn count_messages_lenient(data: &[u8], mut keep: impl FnMut(u16, u64) -> bool) -> u64 {
    let mut n = 0;
    for rec in RecordIter::new(data) {
        let Ok((_, opcode, body)) = rec else { break };
        if opcode == op::MESSAGE {
            if let Some((h, _)) = records::message(body) {
                if keep(h.channel_id, h.log_time) {
                    n += 1;
                }
            }
        }
    }
    n
}

/// Decompress as much of a cut-off chunk's records as the bytes allow, up
/// to `limit` bytes of output, into `out`; `Some(false)` when the chunk is
/// not compressed (use `src`), `None` when nothing can be decoded.
pub(crate) fn decompress_prefix(
    compression: &str,
    src: &[u8],
    limit: u64,
    out: &mut Vec<u8>,
) -> Option<bool> {
    out.clear();
    let mut reader: Box<dyn Read + '_> = match compression {
        "" => return Some(false),
        "zstd" => Box::new(zstd::stream::read::Decoder::with_buffer(src).ok()?),
        "lz4" => Box::new(lz4::Decoder::new(src).ok()?),
        _ => return None,
    };
    let mut piece = vec![0u8; 64 * 1024];
    while (out.len() as u64) < limit {
        let want = piece.len().min((limit - out.len() as u64) as usize);
        match reader.read(&mut piece[..want]) {
            Ok(0) | Err(_) => break,
            Ok(n) => out.extend_from_slice(&piece[..n]),
        }
    }
    (!out.is_empty()).then_some(true)
}

/// Length of the longest prefix of `data` made of complete records whose
/// message records are well formed.
pub(crate) fn complete_prefix(data: &[u8]) -> usize {
    let mut end = 0;
    for rec in RecordIter::new(data) {
        let Ok((at, opcode, body)) = rec else { break };
        if opcode == op::MESSAGE && records::message(body).is_none() {
            break;
        }
        end = at + super::records::RECORD_PREFIX + body.len();
    }
    end
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    fn lz4_header(uncompressed_size: u64) -> ChunkHeader {
        ChunkHeader {
            message_start_time: 0,
            message_end_time: 0,
            uncompressed_size,
            uncompressed_crc: 0,
            compression: "lz4".into(),
            compressed_size: 0,
        }
    }

    #[test]
    fn lz4_output_must_match_the_declared_size() {
        let plain: Vec<u8> = (0..10_000u32).map(|i| (i % 251) as u8).collect();
        let mut enc = lz4::EncoderBuilder::new().build(Vec::new()).expect("lz4");
        enc.write_all(&plain).expect("lz4");
        let (frame, res) = enc.finish();
        res.expect("lz4");
        // Two frames back to back, as a chunk may hold.
        let two = [frame.clone(), frame.clone()].concat();
        let mut d = Decompressor::new();
        let mut out = Vec::new();
        let n = plain.len() as u64;
        assert!(d
            .decompress(&lz4_header(n), &frame, u64::MAX, &mut out)
            .expect("exact"));
        assert_eq!(out, plain);
        assert!(d
            .decompress(&lz4_header(2 * n), &two, u64::MAX, &mut out)
            .expect("two"));
        assert_eq!(out.len(), plain.len() * 2);
        for (declared, input) in [(n - 1, &frame), (n, &two), (n + 1, &frame)] {
            let e = d
                .decompress(&lz4_header(declared), input, u64::MAX, &mut out)
                .expect_err("a size that lies");
            let ChunkFault::Bad(msg) = e else {
                panic!("not Bad: {e:?}")
            };
            assert!(msg.contains(&declared.to_string()), "{msg}");
        }
    }
}
