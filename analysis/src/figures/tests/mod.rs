//! Render tests: every figure kind is drawn to a temporary directory, the
//! PNG decoded and checked for size, content and drawn text.
//!
//! Set `PUMA_FIGURE_SAMPLES=/some/dir` to keep the PNGs for inspection.

mod lines;
mod shapes;
mod ticks;

use std::path::{Path, PathBuf};

/// Where a test writes: `$PUMA_FIGURE_SAMPLES` if set, else a temp dir.
pub(super) struct Out {
    _tmp: Option<tempfile::TempDir>,
    dir: PathBuf,
}

impl Out {
    pub(super) fn new() -> Out {
        match std::env::var_os("PUMA_FIGURE_SAMPLES") {
            Some(d) => {
                let dir = PathBuf::from(d);
                std::fs::create_dir_all(&dir).expect("create sample dir");
                Out { _tmp: None, dir }
            }
            None => {
                let tmp = tempfile::tempdir().expect("temp dir");
                let dir = tmp.path().to_path_buf();
                Out {
                    _tmp: Some(tmp),
                    dir,
                }
            }
        }
    }

    pub(super) fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

/// A decoded RGB image.
pub(super) struct Img {
    w: u32,
    h: u32,
    rgb: Vec<u8>,
}

impl Img {
    pub(super) fn load(path: &Path) -> Img {
        let file = std::fs::File::open(path).expect("open png");
        let mut reader = png::Decoder::new(file).read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("png frame");
        let channels = info.color_type.samples();
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        let rgb = buf[..info.buffer_size()]
            .chunks(channels)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        Img {
            w: info.width,
            h: info.height,
            rgb,
        }
    }

    pub(super) fn px(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * self.w + x) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    pub(super) fn luma_variance(&self) -> f64 {
        let l: Vec<f64> = self
            .rgb
            .chunks(3)
            .map(|p| 0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2]))
            .collect();
        let mean = l.iter().sum::<f64>() / l.len() as f64;
        l.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / l.len() as f64
    }

    /// Near-black pixels in rows `y0..y1` (text is drawn in near-black).
    pub(super) fn dark_in_rows(&self, y0: u32, y1: u32) -> usize {
        (y0..y1.min(self.h))
            .flat_map(|y| (0..self.w).map(move |x| (x, y)))
            .filter(|&(x, y)| self.px(x, y).iter().all(|&c| c < 80))
            .count()
    }

    /// Pixels within `tol` of colour `c`, with their bounding box.
    pub(super) fn color(&self, c: plotters::style::RGBColor, tol: i32) -> (usize, [u32; 4]) {
        self.color_left_of(c, tol, self.w)
    }

    /// As [`Img::color`], for columns left of `x_max` only.
    pub(super) fn color_left_of(
        &self,
        c: plotters::style::RGBColor,
        tol: i32,
        x_max: u32,
    ) -> (usize, [u32; 4]) {
        let mut n = 0;
        let mut bb = [u32::MAX, u32::MAX, 0, 0];
        for y in 0..self.h {
            for x in 0..x_max.min(self.w) {
                let p = self.px(x, y);
                let d = [c.0, c.1, c.2]
                    .iter()
                    .zip(p)
                    .map(|(&a, b)| (i32::from(a) - i32::from(b)).abs())
                    .max();
                if d.unwrap_or(255) <= tol {
                    n += 1;
                    bb = [bb[0].min(x), bb[1].min(y), bb[2].max(x), bb[3].max(y)];
                }
            }
        }
        (n, bb)
    }
}

/// Size, non-blankness and a drawn title.
pub(super) fn check_png(path: &Path, w: u32, h: u32) -> Img {
    let img = Img::load(path);
    assert_eq!((img.w, img.h), (w, h), "{}", path.display());
    assert!(
        img.luma_variance() > 100.0,
        "{} looks blank",
        path.display()
    );
    let title_band = (63.0 * f64::from(h) / 1000.0) as u32;
    assert!(
        img.dark_in_rows(0, title_band) > 300,
        "{}: no title text",
        path.display()
    );
    img
}

pub(super) fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}
