//! Atomic PNG output: every figure is drawn into a temporary `.png` beside
//! the target ([`pumalab::atomic`]) and renamed over it only when drawing
//! and encoding succeeded.
//!
//! This module owns the canvas (white, fonts registered) and the mapping of
//! plotters' errors to [`FigureError`]; what is drawn is up to the caller.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{font, FigureError, Result};

/// The drawing surface handed to figure code.
pub(crate) type Canvas<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Smallest accepted width and height in pixels.
pub(crate) const MIN_SIDE: u32 = 200;

/// A drawing failure inside figure code, carried up to [`render_png`].
#[derive(Debug)]
pub(crate) struct DrawError(pub(crate) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// Result of figure drawing code.
pub(crate) type DrawResult<T = ()> = std::result::Result<T, DrawError>;

/// Checks the canvas size before any file is touched.
pub(crate) fn check_size(path: &Path, width: u32, height: u32) -> Result<()> {
    if width < MIN_SIDE || height < MIN_SIDE {
        return Err(FigureError::TooSmall {
            path: path.to_path_buf(),
            width,
            height,
            min: MIN_SIDE,
        });
    }
    Ok(())
}

/// Draws a `width` x `height` PNG with `draw` and moves it to `path`.
///
/// The canvas is filled white first. On any error the temporary file is
/// removed and `path` is left untouched.
pub(crate) fn render_png(
    path: &Path,
    width: u32,
    height: u32,
    draw: impl FnOnce(&Canvas<'_>) -> DrawResult,
) -> Result<()> {
    check_size(path, width, height)?;
    if !font::ensure_registered() {
        return Err(FigureError::Font {
            path: path.to_path_buf(),
        });
    }
    // Drawn in memory, then encoded into the atomic output here, so that a
    // failing write (a full disk) is an I/O error naming the file.
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    let drawn = (|| -> DrawResult {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    drawn.map_err(|DrawError(message)| FigureError::Draw {
        path: path.to_path_buf(),
        message,
    })?;
    let tmp = pumalab::atomic::AtomicFile::new(path)?;
    let write_err = |error| FigureError::Write {
        path: path.to_path_buf(),
        error,
    };
    encode_png(tmp.file(), width, height, &pixels).map_err(write_err)?;
    tmp.commit(pumalab::atomic::Replace::Yes)?;
    Ok(())
}

/// Writes 8-bit RGB `pixels` as a PNG to `out`.
fn encode_png(out: &std::fs::File, width: u32, height: u32, pixels: &[u8]) -> std::io::Result<()> {
    let as_io = |e: png::EncodingError| match e {
        png::EncodingError::IoError(e) => e,
        e => std::io::Error::other(e.to_string()),
    };
    let mut buf = std::io::BufWriter::new(out);
    let mut encoder = png::Encoder::new(&mut buf, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(as_io)?;
    writer.write_image_data(pixels).map_err(as_io)?;
    writer.finish().map_err(as_io)?;
    std::io::Write::flush(&mut buf)
}
