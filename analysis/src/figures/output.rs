//! Atomic PNG output: every figure is drawn into a temporary `.png` next to
//! the target and renamed over it only when drawing and encoding succeeded.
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
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => Path::new(".").to_path_buf(),
    };
    let stem = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "figure".to_owned());
    // The `.png` suffix tells plotters' encoder which format to write.
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{stem}."))
        .suffix(".png")
        .tempfile_in(&dir)
        .map_err(|source| FigureError::TempFile {
            path: path.to_path_buf(),
            dir: dir.clone(),
            source,
        })?;
    let drawn = (|| -> DrawResult {
        let root = BitMapBackend::new(tmp.path(), (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(&root)?;
        root.present()?;
        Ok(())
    })();
    drawn.map_err(|DrawError(message)| FigureError::Draw {
        path: path.to_path_buf(),
        message,
    })?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        // tempfile creates 0600; a report figure is ordinary output.
        let _ = std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path).map_err(|e| FigureError::Persist {
        path: path.to_path_buf(),
        source: e.error,
    })?;
    Ok(())
}
