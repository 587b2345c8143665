//! Arm drawings ([`ArmDrawing`], [`render_arm`]): a planar arm as thick
//! links with joint circles on a hatched, labelled base, the tool point
//! labelled, and arrows such as the tool velocity each joint produces at
//! unit rate, on equal scales.

use std::path::Path;

use plotters::prelude::*;

use plotters::style::text_anchor::HPos;

use super::draw::{self, Occupancy};
use super::layout::{self, Chart};
use super::legend::{LegendEntry, Swatch};
use super::output::{render_png, Canvas, DrawResult};
use super::style::{color, finite_bounds, font, Sizes, INK, MUTED};
use super::xy::{equal_aspect_chart, Frame};
use super::{FigureError, Result, DEFAULT_HEIGHT, DEFAULT_WIDTH};

/// An arrow in data units: from `from` along `vec`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Arrow {
    /// Tail position, in m (display frame, y up).
    pub from: [f64; 2],
    /// Arrow vector, drawn in the same units as positions.
    pub vec: [f64; 2],
    /// Legend label.
    pub label: String,
    /// Index into [`PALETTE`](super::PALETTE); `None` uses the arrow's position.
    pub color: Option<usize>,
}

/// A planar arm: links as thick segments, joints as circles, and arrows
/// (e.g. the end-effector velocity each joint produces at unit rate).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmDrawing {
    /// Figure title.
    pub title: String,
    /// x axis label with unit, e.g. `"x [m]"`.
    pub x_label: String,
    /// y axis label with unit, e.g. `"y [m]"`.
    pub y_label: String,
    /// Joint positions from the base to the tool, in m (display frame, y up).
    pub links: Vec<[f64; 2]>,
    /// Arrows, listed in the legend.
    pub arrows: Vec<Arrow>,
    /// Lines of text written under the drawing.
    pub caption: Vec<String>,
    /// Width in pixels (default 1600).
    pub width: u32,
    /// Height in pixels (default 1000).
    pub height: u32,
}

impl Default for ArmDrawing {
    fn default() -> Self {
        ArmDrawing {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            links: Vec::new(),
            arrows: Vec::new(),
            caption: Vec::new(),
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
        }
    }
}

/// A pixel position.
type Px = (i32, i32);

/// Link colour of arm drawings.
const LINK: RGBColor = RGBColor(95, 105, 120);

/// Renders `arm` to a PNG at `path` (atomically).
pub fn render_arm(arm: &ArmDrawing, path: &Path) -> Result<()> {
    if arm.links.is_empty() {
        return Err(FigureError::Empty {
            path: path.to_path_buf(),
            reason: format!("arm drawing {:?} has no joint positions", arm.title),
        });
    }
    render_png(path, arm.width, arm.height, |root| {
        let sizes = Sizes::new(arm.width, arm.height);
        let width = sizes.px(4.0);
        let entries: Vec<LegendEntry> = arm
            .arrows
            .iter()
            .enumerate()
            .map(|(i, a)| LegendEntry {
                label: a.label.clone(),
                swatch: Swatch::Arrow {
                    color: color(a.color.unwrap_or(i)),
                    width,
                },
            })
            .collect();
        let pts = arm.links.iter().copied().chain(
            arm.arrows
                .iter()
                .flat_map(|a| [a.from, [a.from[0] + a.vec[0], a.from[1] + a.vec[1]]]),
        );
        let pts: Vec<[f64; 2]> = pts
            .filter(|p| p[0].is_finite() && p[1].is_finite())
            .collect();
        let xb = finite_bounds(pts.iter().map(|p| p[0]));
        let yb = finite_bounds(pts.iter().map(|p| p[1]));
        let labels = (arm.x_label.as_str(), arm.y_label.as_str());
        let frame = Frame {
            title: &arm.title,
            labels,
            caption: &arm.caption,
            entries: &entries,
            pad_px: sizes.px(90),
        };
        equal_aspect_chart(root, &frame, (xb, yb), &sizes, |area, chart| {
            draw_arm(area, chart, arm, &sizes)
        })
    })
}

fn draw_arm(
    area: &Canvas<'_>,
    chart: &mut Chart<'_, '_>,
    arm: &ArmDrawing,
    sizes: &Sizes,
) -> DrawResult {
    let joints: Vec<(f64, f64)> = arm
        .links
        .iter()
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .map(|p| draw::clamp_in(chart, (p[0], p[1])))
        .collect();
    let Some(&base) = joints.first() else {
        return Ok(());
    };
    let under_base = draw_base(chart, base, sizes)?;
    chart.draw_series(LineSeries::new(
        joints.clone(),
        LINK.stroke_width(sizes.px(14.0)),
    ))?;
    let r = sizes.px(11.0);
    let n = joints.len();
    for &j in joints.iter().take(if n > 1 { n - 1 } else { n }) {
        chart.draw_series(std::iter::once(Circle::new(j, r, WHITE.filled())))?;
        chart.draw_series(std::iter::once(Circle::new(
            j,
            r,
            INK.stroke_width(sizes.px(3.0)),
        )))?;
    }
    let mut drawn = Occupancy::default();
    let px_joints: Vec<(i32, i32)> = joints
        .iter()
        .map(|&j| draw::to_px(area, chart, j))
        .collect();
    drawn.add_polyline(&px_joints);
    draw_arrows(area, chart, arm, sizes, &mut drawn)?;
    // The tool point on top of the arrows' tails.
    if n > 1 {
        let tool = px_joints[n - 1];
        area.draw(&Circle::new(tool, sizes.px(9.0), INK.filled()))?;
        area.draw(&Circle::new(
            tool,
            sizes.px(9.0),
            WHITE.stroke_width(sizes.px(2.0)),
        ))?;
    }
    draw_names(area, &px_joints, under_base, &drawn, sizes)
}

/// The base: a triangle under the first joint on a hatched ground line;
/// returns how far below the joint the hatching reaches, px.
fn draw_base(chart: &mut Chart<'_, '_>, base: (f64, f64), sizes: &Sizes) -> DrawResult<i32> {
    let (b, g) = (sizes.px(30.0) as i32, sizes.px(44.0) as i32);
    let h = (b as f64 * 1.2) as i32;
    let tri = Polygon::new(vec![(0, 0), (-b, h), (b, h)], LINK.mix(0.6).filled());
    chart
        .plotting_area()
        .draw(&(EmptyElement::at(base) + tri))?;
    let ground = PathElement::new(vec![(-g, h), (g, h)], LINK.stroke_width(sizes.px(3.0)));
    chart
        .plotting_area()
        .draw(&(EmptyElement::at(base) + ground))?;
    for k in 0..7 {
        let x = -g + k * (2 * g) / 6;
        let hatch = PathElement::new(
            vec![(x, h), (x - b / 2, h + b / 2)],
            LINK.stroke_width(sizes.px(2.0)),
        );
        chart
            .plotting_area()
            .draw(&(EmptyElement::at(base) + hatch))?;
    }
    Ok(h + b / 2)
}

/// The arrows, longest first so collinear ones (a singular configuration)
/// all show their heads; a zero arrow is a ring at its tail. Each is noted
/// in `drawn`.
fn draw_arrows(
    area: &Canvas<'_>,
    chart: &Chart<'_, '_>,
    arm: &ArmDrawing,
    sizes: &Sizes,
    drawn: &mut Occupancy,
) -> DrawResult {
    let head = f64::from(sizes.px(22.0));
    // (index, tail, tip) in pixels.
    let mut arrows: Vec<(usize, Px, Px)> = arm
        .arrows
        .iter()
        .enumerate()
        .filter_map(|(i, a)| {
            let tip = (a.from[0] + a.vec[0], a.from[1] + a.vec[1]);
            [a.from[0], a.from[1], tip.0, tip.1]
                .iter()
                .all(|v| v.is_finite())
                .then(|| {
                    let p0 = draw::to_px(area, chart, (a.from[0], a.from[1]));
                    (i, p0, draw::to_px(area, chart, tip))
                })
        })
        .collect();
    let len = |&(_, p, q): &(usize, Px, Px)| {
        (i64::from(q.0 - p.0).pow(2) + i64::from(q.1 - p.1).pow(2)) as u64
    };
    arrows.sort_by_key(|a| std::cmp::Reverse(len(a)));
    for &(i, p0, p1) in &arrows {
        let c = color(arm.arrows[i].color.unwrap_or(i));
        drawn.add_polyline(&[p0, p1]);
        if !draw::arrow(area, p0, p1, c, sizes.px(4.0), head)? {
            // A zero arrow (singular direction): a ring at its tail.
            area.draw(&Circle::new(
                p0,
                sizes.px(9.0),
                c.stroke_width(sizes.px(3.0)),
            ))?;
        }
    }
    Ok(())
}

/// "base" under the hatching (`under_base` px below the first joint),
/// "tool" next to the tool where it hides the least of what is `drawn`.
fn draw_names(
    area: &Canvas<'_>,
    px_joints: &[Px],
    under_base: i32,
    drawn: &Occupancy,
    sizes: &Sizes,
) -> DrawResult {
    let style = font(sizes.caption, true).color(&MUTED);
    let (bx, by) = px_joints[0];
    let (_, th) = layout::text_size(area, "base", &style);
    let below = by + under_base + sizes.px(6.0) as i32 + th as i32 / 2;
    layout::text_at(area, "base", &style, (bx, below), HPos::Center)?;
    let n = px_joints.len();
    if n > 1 {
        let (tx, ty) = px_joints[n - 1];
        let (tw, th) = layout::text_size(area, "tool", &style);
        let (tw, th) = (tw as i32, th as i32);
        let d = sizes.px(16.0) as i32;
        let candidates = [
            (tx - tw / 2, ty - d - th / 2),
            (tx - d - tw, ty - d),
            (tx - d - tw, ty + d),
            (tx + d, ty - d),
            (tx + d, ty + d),
            (tx - tw / 2, ty + d + th / 2),
        ];
        let best = candidates
            .into_iter()
            .min_by_key(|&(x, cy)| {
                drawn.hits((x - 4, cy - th / 2 - 4, x + tw + 4, cy + th / 2 + 4))
            })
            .unwrap_or(candidates[0]);
        layout::text_at(area, "tool", &style, best, HPos::Left)?;
    }
    Ok(())
}
