//! Figure rendering primitives: plain data in, PNG file out.
//!
//! This module owns the look of every figure in a report: layout, fonts
//! (DejaVu Sans shipped in `data/fonts/` and embedded in the binary, so no
//! system font is needed), the colour palette, legends, dashed limit lines,
//! min/max decimation of long series, and atomic PNG writing. It knows
//! nothing about MCAP, ROS or robots: callers turn logs into the plain types
//! below ([`Figure`] of [`LinePlot`] panels, [`XyPlot`], [`ArmDrawing`],
//! [`ScatterPlot`], [`BarChart`]) and choose titles, labels and units.
//!
//! Every `render_*` function draws into a temporary file next to the target
//! and renames it into place only when drawing succeeded, so a report
//! directory never holds a half-written PNG.

mod arm;
mod bars;
mod decimate;
mod draw;
mod font;
mod layout;
mod legend;
mod output;
mod panel;
mod plot;
mod scatter;
mod style;
mod text;
mod xy;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

pub use arm::{render_arm, ArmDrawing, Arrow};
pub use bars::{render_bars, BarChart, BarGroup};
pub use decimate::{decimate_minmax, thin_polyline};
pub use plot::{
    plot_height, render_figure, Figure, HLine, LinePlot, Series, SeriesStyle, VLine,
    MIN_PLOT_HEIGHT,
};
pub use scatter::{render_scatter, Polyline, ScatterPlot, ScatterPoint};
pub use style::PALETTE;
pub use xy::{render_xy, XyPlot, XySeries};

/// Default figure width in pixels.
pub const DEFAULT_WIDTH: u32 = 1600;
/// Default figure height in pixels.
pub const DEFAULT_HEIGHT: u32 = 1000;

/// Why a figure could not be written. Every variant names the output file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// The requested canvas is too small to lay out a figure.
    #[error("{path}: figure size {width}x{height} px is too small (minimum {min}x{min})")]
    TooSmall {
        /// The output file.
        path: PathBuf,
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// Smallest accepted width and height in pixels.
        min: u32,
    },
    /// A series has different numbers of abscissae and ordinates.
    #[error("{path}: series {series:?} has {x_len} x values but {y_len} y values")]
    LengthMismatch {
        /// The output file.
        path: PathBuf,
        /// Label of the offending series.
        series: String,
        /// Number of x (or t) values.
        x_len: usize,
        /// Number of y values.
        y_len: usize,
    },
    /// The figure has nothing to draw (for instance a [`Figure`] without panels).
    #[error("{path}: nothing to draw: {reason}")]
    Empty {
        /// The output file.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The embedded font could not be parsed (a build problem, not an input one).
    #[error("{path}: the embedded DejaVu Sans font could not be loaded")]
    Font {
        /// The output file.
        path: PathBuf,
    },
    /// The PNG could not be written (the OS error says why).
    #[error("{}: writing: {error}", path.display())]
    Write {
        /// The output file.
        path: PathBuf,
        /// What the OS said.
        error: std::io::Error,
    },
    /// The temporary file beside the output could not be created, synced
    /// or moved into place.
    #[error(transparent)]
    Output(#[from] pumalab::atomic::AtomicError),
    /// plotters failed while drawing or encoding the PNG.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// The output file.
        path: PathBuf,
        /// plotters' description of the failure.
        message: String,
    },
}

/// Result of rendering a figure.
pub type Result<T, E = FigureError> = std::result::Result<T, E>;
