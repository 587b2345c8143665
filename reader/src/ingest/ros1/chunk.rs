//! A ROS 1 chunk's records from its stored bytes (no I/O): decompression
//! (`none`, `bz2`, `lz4`: LZ4 *frames*, as roslz4 and rosbags write them)
//! into a reused buffer, the output bounded by the chunk header's `size`
//! (itself checked against the record size limit first), and the walk over
//! the records inside that finds the message data records.

use std::io::Read;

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

/// Output room to reserve up front for `compressed` bytes (a 32:1 ratio):
/// beyond that the output grows only as the decoder produces it, so a
/// lying `size` costs no memory.
fn plausible(compressed: usize) -> usize {
    compressed.saturating_mul(32).saturating_add(64 * 1024)
}

/// Decompress `src` (a chunk's data) into `out` (cleared first), to
/// exactly `size` bytes or an error; `limit` bounds `size`. Uncompressed
/// chunks are not copied: `Ok(false)` means use `src`.
pub(super) fn decompress(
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
    let size = size as usize;
    out.clear();
    match compression {
        Compression::None => {
            if src.len() != size {
                return Err(format!(
                    "uncompressed chunk holds {} bytes, its header says {size}",
                    src.len()
                ));
            }
            return Ok(false);
        }
        Compression::Lz4 => {
            out.reserve(size.min(plausible(src.len())));
            // LZ4 frames (roslz4 and rosbags write one), decoded by liblz4
            // until the input ends; one byte more than `size` is an error.
            let mut input = src;
            while !input.is_empty() {
                let mut dec =
                    lz4::Decoder::new(input).map_err(|e| format!("lz4 init failed: {e}"))?;
                let want = (size - out.len().min(size)) as u64 + 1;
                (&mut dec)
                    .take(want)
                    .read_to_end(out)
                    .map_err(|e| format!("lz4 decompression failed: {e}"))?;
                if out.len() > size {
                    break;
                }
                let (rest, res) = dec.finish();
                res.map_err(|e| format!("lz4 decompression failed: {e}"))?;
                if rest.len() >= input.len() {
                    break;
                }
                input = rest;
            }
        }
        Compression::Bz2 => {
            out.reserve(size.min(plausible(src.len())));
            let mut dec = bzip2::read::BzDecoder::new(src);
            (&mut dec)
                .take(size64 + 1)
                .read_to_end(out)
                .map_err(|e| format!("bz2 decompression failed: {e}"))?;
        }
    }
    if out.len() > size {
        return Err(format!(
            "{} chunk decompresses to more than the {size} bytes its header says",
            compression.mcap_name()
        ));
    }
    if out.len() != size {
        return Err(format!(
            "decompressed to {} bytes, its header says {size}",
            out.len()
        ));
    }
    Ok(true)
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn data() -> Vec<u8> {
        (0..50_000u32)
            .flat_map(|i| (i % 251).to_le_bytes())
            .collect()
    }

    #[test]
    fn bz2_and_lz4_frames_round_trip_bounded_by_size() {
        let plain = data();
        let mut bz = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
        bz.write_all(&plain).expect("bz2");
        let bz = bz.finish().expect("bz2");
        let mut lz = lz4::EncoderBuilder::new().build(Vec::new()).expect("lz4");
        lz.write_all(&plain).expect("lz4");
        let (lz, res) = lz.finish();
        res.expect("lz4");
        let size = plain.len() as u32;
        let mut out = Vec::new();
        for (c, src) in [(Compression::Bz2, &bz), (Compression::Lz4, &lz)] {
            assert_eq!(decompress(c, src, size, 1 << 30, &mut out), Ok(true));
            assert_eq!(out, plain);
            // A header that says less or more than the data holds.
            assert!(
                decompress(c, src, size - 1, 1 << 30, &mut out).is_err(),
                "{c:?}"
            );
            assert!(decompress(c, src, size + 1, 1 << 30, &mut out).is_err());
            // A size above the limit is refused before anything is read.
            let e = decompress(c, src, u32::MAX, 1 << 20, &mut out).expect_err("limit");
            assert!(e.contains("above the limit"), "{e}");
            assert!(out.capacity() < 64 << 20);
            // Cut-off and flipped input.
            assert!(decompress(c, &src[..src.len() / 2], size, 1 << 30, &mut out).is_err());
        }
        assert_eq!(
            decompress(Compression::None, &plain, size, 1 << 30, &mut out),
            Ok(false)
        );
        assert!(decompress(Compression::None, &plain, size + 1, 1 << 30, &mut out).is_err());
    }

    #[test]
    fn walk_finds_messages_and_stops_at_bad_records() {
        fn rec(out: &mut Vec<u8>, fields: &[(&str, &[u8])], body: &[u8]) {
            let mut h = Vec::new();
            for (n, v) in fields {
                h.extend_from_slice(&((n.len() + 1 + v.len()) as u32).to_le_bytes());
                h.extend_from_slice(n.as_bytes());
                h.push(b'=');
                h.extend_from_slice(v);
            }
            out.extend_from_slice(&(h.len() as u32).to_le_bytes());
            out.extend_from_slice(&h);
            out.extend_from_slice(&(body.len() as u32).to_le_bytes());
            out.extend_from_slice(body);
        }
        let t = [1u32.to_le_bytes(), 2u32.to_le_bytes()].concat();
        let mut d = Vec::new();
        rec(
            &mut d,
            &[
                ("op", &[OP_MESSAGE]),
                ("conn", &3u32.to_le_bytes()),
                ("time", &t),
            ],
            b"hello",
        );
        rec(
            &mut d,
            &[("op", &[OP_CONNECTION]), ("conn", &3u32.to_le_bytes())],
            b"",
        );
        let mut seen = Vec::new();
        walk(&d, |i| {
            if let Item::Message(m) = i {
                seen.push(m)
            }
        })
        .expect("walks");
        assert_eq!(seen.len(), 1);
        let m = seen[0];
        assert_eq!((m.conn, m.time_ns), (3, 1_000_000_002));
        assert_eq!(&d[m.off as usize..(m.off + m.len) as usize], b"hello");
        // A message without its time field is an error naming the byte.
        let mut bad = d.clone();
        rec(
            &mut bad,
            &[("op", &[OP_MESSAGE]), ("conn", &3u32.to_le_bytes())],
            b"x",
        );
        let e = walk(&bad, |_| {}).expect_err("no time");
        assert!(e.contains(&format!("byte {}", d.len())), "{e}");
    }
}
