//! rosbag2's message compression (`compression_mode: message`, Foxy to
//! Humble): each message's data is one zstd frame. [`super::Messages`]
//! decompresses those of `cdr` channels as it hands them out, so every
//! command above sees plain CDR.
//!
//! Told per message, by the zstd frame magic (`28 B5 2F FD`) where the CDR
//! encapsulation header should be: a CDR header starts with a 0 byte, so
//! the two cannot be confused, and a bare `.db3` without its
//! `metadata.yaml` is read the same. Other encodings are left alone (a
//! ROS 1 or protobuf message may start with any bytes).
//!
//! Bounded: the output grows only with the bytes zstd really produces (the
//! frame's declared content size reserves nothing), up to
//! [`super::ReadOptions::max_record_bytes`]; a frame that would give more,
//! or is damaged, is an error the stream reports as damage, naming the
//! file, topic and message, and skips.

use std::io::Read;

use super::scratch::ZSTD_MAGIC;

/// Whether a message of a channel with `encoding` holding `data` is a
/// zstd frame to decompress.
pub(crate) fn is_compressed(encoding: &str, data: &[u8]) -> bool {
    encoding == "cdr" && data.starts_with(&ZSTD_MAGIC)
}

/// A reused decompression context and output buffer.
#[derive(Default)]
pub(crate) struct Frames {
    ctx: Option<zstd::zstd_safe::DCtx<'static>>,
    pub(crate) out: Vec<u8>,
}

impl Frames {
    /// Decompress `src` (one or more zstd frames) into `self.out`, at most
    /// `limit` bytes; why not, as a sentence.
    pub(crate) fn decompress(&mut self, src: &[u8], limit: u64) -> Result<(), String> {
        self.out.clear();
        if self.ctx.is_none() {
            self.ctx = Some(
                zstd::zstd_safe::DCtx::try_create()
                    .ok_or_else(|| "zstd: cannot allocate a decompression context".to_owned())?,
            );
        }
        let Some(ctx) = self.ctx.as_mut() else {
            return Err("zstd: no decompression context".into());
        };
        let _ = ctx.reset(zstd::zstd_safe::ResetDirective::SessionOnly);
        let mut dec = zstd::stream::read::Decoder::with_context(src, ctx);
        let n = (&mut dec)
            .take(limit.saturating_add(1))
            .read_to_end(&mut self.out)
            .map_err(|e| format!("damaged zstd frame: {e}"))?;
        if n as u64 > limit {
            self.out.clear();
            return Err(format!(
                "the zstd frame decompresses to more than the limit of {limit} bytes for one message"
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_decompress_within_the_limit_and_damage_is_an_error() {
        let plain: Vec<u8> = (0..5000u32).flat_map(|i| (i % 7).to_le_bytes()).collect();
        let z = zstd::bulk::compress(&plain, 3).unwrap();
        assert!(is_compressed("cdr", &z) && !is_compressed("ros1", &z));
        assert!(!is_compressed("cdr", &[0, 1, 0, 0, 0x28, 0xb5]));
        let mut f = Frames::default();
        f.decompress(&z, 1 << 20).unwrap();
        assert_eq!(f.out, plain);
        // Again with the same context.
        f.decompress(&z, plain.len() as u64).unwrap();
        assert_eq!(f.out, plain);
        let e = f.decompress(&z, plain.len() as u64 - 1).unwrap_err();
        assert!(e.contains("more than the limit of 19999 bytes"), "{e}");
        let mut bad = z.clone();
        let k = bad.len() / 2;
        bad[k] ^= 0xff;
        bad.truncate(bad.len() - 3);
        let e = f.decompress(&bad, 1 << 20).unwrap_err();
        assert!(e.starts_with("damaged zstd frame"), "{e}");
        // A lying content size reserves nothing up front.
        let mut big = zstd::bulk::compress(&vec![0u8; 1 << 20], 3).unwrap();
        big.truncate(12);
        assert!(f.decompress(&big, 1 << 30).is_err());
        assert!(f.out.capacity() < 1 << 20);
    }
}
