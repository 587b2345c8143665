//! The shipped DejaVu Sans faces, embedded in the binary and registered with
//! plotters as `"sans-serif"` (regular and bold) once per process.
//!
//! plotters is built without font-kit, so no system font is ever looked up;
//! the TTF files and their licence live in `data/fonts/`.

use std::sync::OnceLock;

use plotters::style::{register_font, FontStyle};

/// DejaVu Sans regular (Bitstream Vera licence, `data/fonts/LICENSE-DejaVu.txt`).
pub(crate) static REGULAR: &[u8] = include_bytes!("../../../data/fonts/DejaVuSans.ttf");
/// DejaVu Sans bold.
pub(crate) static BOLD: &[u8] = include_bytes!("../../../data/fonts/DejaVuSans-Bold.ttf");

/// Registers both faces on first call; later calls return the first result.
///
/// Returns `false` if a face could not be parsed (which would be a build
/// problem: the bytes are embedded at compile time).
pub(crate) fn ensure_registered() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        register_font("sans-serif", FontStyle::Normal, REGULAR).is_ok()
            && register_font("sans-serif", FontStyle::Bold, BOLD).is_ok()
    })
}
