//! The report's figures, built from logs: [`RunData`] (and each run's
//! [`Analysis`]) in, PNG files out through the primitives of
//! [`crate::figures`]. File names say what a figure shows; [`Rendered`]
//! maps each to the lab report's figure numbering where it has one.
//!
//! Every run gets the generic set (joint angles against their references,
//! torques with limits, velocities and accelerations with limits, and where
//! the log has operational topics: x, y, alpha against references, the
//! position error and the x-y path); some scenarios add their own (the via
//! points of B1, the single-joint cubic test, proj3's timing law); a run
//! with singularity measures gets them over time, and one with a URDF chain
//! and no pose topics the tool path from FK.
//!
//! Here: the shared helpers, the configuration, t_f and trade-off figures.
//! A run's families: [`run`] (one function each, called by
//! [`run_figures`]), [`joints`], [`chain`], [`scenario`].

mod chain;
mod joints;
mod run;
mod scenario;

use std::path::Path;

use pumalab::kinematics::{self, display_from_base};
use pumalab::model::{JointVector, Model};

use crate::figures::{
    render_arm, render_bars, render_figure, render_scatter, render_xy, ArmDrawing, Arrow, BarChart,
    BarGroup, Figure, FigureError, HLine, Polyline, ScatterPlot, ScatterPoint, Series, SeriesStyle,
    VLine, XyPlot,
};
use crate::metrics::Analysis;
use crate::series::RunData;

/// One written figure.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Rendered {
    /// File name, relative to the figures directory.
    pub file: String,
    /// What it shows.
    pub caption: String,
    /// The lab report's figure it reproduces, if any ("Figure 13").
    pub report_figure: Option<String>,
}

/// The lab report's figure numbers by (scenario, figure kind).
const REPORT_FIGURES: &[(&str, &str, &str)] = &[
    ("config_i", "unit_rate_velocities", "Figure 2"),
    ("config_ii", "unit_rate_velocities", "Figure 3"),
    ("config_iii", "unit_rate_velocities", "Figure 4"),
    ("b1_via_spline", "joint_angles", "Figure 5"),
    ("cubic_test", "profile", "Figures 6-7"),
    ("proj1", "joint_angles", "Figure 8"),
    ("proj1", "torques", "Figure 9"),
    ("proj1", "velocity_acceleration", "Figure 10"),
    ("proj2_tuned", "operational", "Figure 11"),
    ("proj2_tuned", "joint_angles", "Figure 12"),
    ("proj2_tuned", "torques", "Figure 13"),
    ("proj2_tuned", "position_error", "Figure 14"),
    ("proj2_tuned", "xy_path", "Figure 15"),
    ("proj2_low", "operational", "Figure 16a"),
    ("proj2_low", "position_error", "Figure 16b"),
    ("proj2_high", "operational", "Figure 17a"),
    ("proj2_high", "position_error", "Figure 17b"),
    ("proj2_low", "torques", "Figure 18a"),
    ("proj2_high", "torques", "Figure 18b"),
    ("proj3", "timing_law", "Figure 19"),
    ("proj3", "xy_path", "Figure 20a"),
    ("proj3", "torques", "Figure 20b"),
];

fn report_figure(run: &str, kind: &str) -> Option<String> {
    REPORT_FIGURES
        .iter()
        .find(|(r, k, _)| *r == run && *k == kind)
        .map(|(_, _, f)| f.to_string())
}

type Result<T> = std::result::Result<T, FigureError>;

pub use run::{plan_run_figures, run_figures};

fn series(
    run: &RunData,
    name: &str,
    label: &str,
    style: SeriesStyle,
    color: usize,
) -> Option<Series> {
    run.signal(name).map(|s| {
        Series::new(label, s.t.clone(), s.y.clone())
            .style(style)
            .color(color)
    })
}

fn limit_lines(label: &str, lim: Option<f64>, unit: &str) -> Vec<HLine> {
    match lim {
        Some(l) if l.is_finite() => vec![
            HLine {
                label: format!("{label} = ±{} {unit}", trimmed(&super::tables::num(l))),
                y: l,
            },
            HLine {
                label: format!("{label} = ±{} {unit}", trimmed(&super::tables::num(l))),
                y: -l,
            },
        ],
        _ => Vec::new(),
    }
}

/// `v` with 3 significant digits and no trailing zeros ("5", "0.0347",
/// "1.26e-7"), for captions and labels.
fn short(v: f64) -> String {
    if !v.is_finite() {
        return super::tables::num(v);
    }
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A plainly written number without trailing zeros ("89.40" -> "89.4").
fn trimmed(s: &str) -> String {
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

/// `v` with `decimals` decimals, never "-0.000".
fn fixed(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// `signal` scaled by `factor` (metres to millimetres, ...).
fn scaled(mut s: Series, factor: f64) -> Series {
    s.y.iter_mut().for_each(|v| *v *= factor);
    s
}

/// A y range around the references (dashed series) and the limit of a
/// panel, when the actual values reach more than twice as far beyond it as
/// the range is wide, but only briefly (a start-up transient: under 3 % of
/// the samples outside the range); `None` otherwise.
fn focus_range(series: &[Series], limit: Option<f64>) -> Option<(f64, f64)> {
    let bounds = |dashed: bool| {
        series
            .iter()
            .filter(|s| (s.style == SeriesStyle::Dashed) == dashed)
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| v.is_finite())
            .fold(None, |b: Option<(f64, f64)>, v| {
                Some(b.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
            })
    };
    let (mut lo, mut hi) = bounds(true)?;
    if let Some(l) = limit.filter(|l| l.is_finite()) {
        (lo, hi) = (lo.min(-l), hi.max(l));
    }
    let span = hi - lo;
    let (alo, ahi) = bounds(false)?;
    let range = (lo - 0.25 * span, hi + 0.25 * span);
    let actual = || {
        series
            .iter()
            .filter(|s| s.style != SeriesStyle::Dashed)
            .flat_map(|s| s.y.iter().copied())
            .filter(|v| v.is_finite())
    };
    let outside = actual().filter(|v| *v < range.0 || *v > range.1).count();
    let brief = (outside as f64) < 0.03 * actual().count() as f64;
    (span > 0.0 && brief && (alo < lo - 2.0 * span || ahi > hi + 2.0 * span)).then_some(range)
}

fn param_vec(run: &RunData, key: &str) -> Option<Vec<f64>> {
    run.parameters
        .get(key)
        .and_then(|v| serde_json::from_str(v).ok())
}

/// Gains as the report writes them under its figures; None where the log
/// says nothing of its controller (a bag pumalab did not write).
pub fn gains_caption(run: &RunData) -> Option<String> {
    let controller = run.parameters.get("controller").map(String::as_str);
    match (param_vec(run, "gains.kp"), param_vec(run, "gains.kv")) {
        (Some(kp), Some(kv)) if kp.iter().chain(&kv).any(|g| *g != 0.0) => {
            let f = |v: &[f64], p: &str| {
                v.iter()
                    .enumerate()
                    .map(|(i, g)| format!("{p}{} = {g}", i + 1))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            Some(format!(
                "{}: {} controller, {}, {}",
                run.name,
                controller.unwrap_or("?"),
                f(&kp, "kp"),
                f(&kv, "kv")
            ))
        }
        _ => controller.map(|c| format!("{}: {c} controller", run.name)),
    }
}

/// The gains as a caption's last sentence (" NAME: pd controller, ...."),
/// or nothing.
fn gains_sentence(run: &RunData) -> String {
    gains_caption(run)
        .map(|g| format!(" {g}."))
        .unwrap_or_default()
}

/// Whether joint `j` is named by its number, as pumalab's are (`q1`, ...).
fn numbered(run: &RunData, j: usize) -> bool {
    run.joints
        .get(j)
        .is_none_or(|name| *name == format!("q{}", j + 1))
}

/// A joint's symbol in legends: `sym`, the joint's number and `suffix`
/// where the joints are named by number (pumalab's `q1`: "qdot1_d"), else
/// `sym` and `suffix` of the joint's name as the bag or `--joints` names it
/// ("qdot_d(shoulder_pan_joint)").
fn joint_sym(run: &RunData, sym: &str, j: usize, suffix: &str) -> String {
    match run.joints.get(j) {
        Some(name) if !numbered(run, j) => format!("{sym}{suffix}({name})"),
        _ => format!("{sym}{}{suffix}", j + 1),
    }
}

/// A per-joint panel's y label: "q1 [rad]" for a joint named by number,
/// else "q [rad]" (the panel's title names the joint).
fn joint_axis(run: &RunData, sym: &str, j: usize, unit: &str) -> String {
    if numbered(run, j) {
        format!("{sym}{} [{unit}]", j + 1)
    } else {
        format!("{sym} [{unit}]")
    }
}

/// What a figure is made of, for callers that look at a figure's content
/// (legends, limit lines, size) rather than its pixels.
#[derive(Debug, Clone, PartialEq)]
pub enum FigureSpec {
    /// Time-series panels.
    Lines(Figure),
    /// An x-y plot.
    Xy(XyPlot),
}

/// One figure [`plan_run_figures`] would write: its file, caption and spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// File name, relative to the figures directory.
    pub file: String,
    /// What it shows.
    pub caption: String,
    /// The figure.
    pub spec: FigureSpec,
}

struct Out<'a> {
    dir: &'a Path,
    /// The run's name (what the titles say, and the lab report's key).
    run: &'a str,
    /// The run's file stem ([`crate::names`]).
    stem: &'a str,
    done: Vec<Rendered>,
    /// Where the specs go instead of being rendered (planning only).
    plan: Option<Vec<Planned>>,
}

impl Out<'_> {
    fn file(&self, kind: &str) -> (String, std::path::PathBuf) {
        let f = format!("{}_{kind}.png", self.stem);
        let p = self.dir.join(&f);
        (f, p)
    }

    /// Renders `spec` as `{run}_{kind}.png` (or plans it).
    fn write(&mut self, kind: &str, spec: FigureSpec, caption: String) -> Result<()> {
        let (f, p) = self.file(kind);
        if let Some(plan) = &mut self.plan {
            plan.push(Planned {
                file: f,
                caption,
                spec,
            });
            return Ok(());
        }
        match &spec {
            FigureSpec::Lines(fig) => render_figure(fig, &p)?,
            FigureSpec::Xy(plot) => render_xy(plot, &p)?,
        }
        self.done.push(Rendered {
            file: f,
            caption,
            report_figure: report_figure(self.run, kind),
        });
        Ok(())
    }

    fn figure(&mut self, kind: &str, fig: Figure, caption: String) -> Result<()> {
        self.write(kind, FigureSpec::Lines(fig), caption)
    }

    fn xy(&mut self, kind: &str, plot: XyPlot, caption: String) -> Result<()> {
        self.write(kind, FigureSpec::Xy(plot), caption)
    }
}

/// Figures 2-4: the arm at configurations i-iii of Section 1.5 with the
/// tool velocity each joint produces at unit rate, and the singularity
/// measures in the caption (display frame).
pub fn configuration_figures(model: &Model, dir: &Path) -> Result<Vec<Rendered>> {
    use std::f64::consts::FRAC_PI_2;
    let configs = [
        ("config_i", "i", JointVector::new(0.0, 0.0, -FRAC_PI_2)),
        (
            "config_ii",
            "ii",
            JointVector::new(-FRAC_PI_2, FRAC_PI_2, 0.1),
        ),
        (
            "config_iii",
            "iii",
            JointVector::new(-FRAC_PI_2, FRAC_PI_2, 0.0),
        ),
    ];
    let mut done = Vec::new();
    for (stem, roman, q) in configs {
        let pts = kinematics::joint_positions(model, &q)
            .map(|p| display_from_base(&nalgebra::Vector3::new(p.x, p.y, 0.0)));
        let tool = pts[3];
        let v = kinematics::unit_rate_velocities(model, &q).map(|c| display_from_base(&c));
        let s = kinematics::singularity(model, &q);
        let arrows = (0..3)
            .map(|j| Arrow {
                from: [tool.x, tool.y],
                vec: [v[j].x * 0.5, v[j].y * 0.5],
                label: format!(
                    "joint {}: ({}, {}) m/s",
                    j + 1,
                    fixed(v[j].x, 3),
                    fixed(v[j].y, 3)
                ),
                color: Some(j),
            })
            .collect();
        let verdict = if s.rank < 3 {
            "singular (rank 2)"
        } else {
            "regular (rank 3)"
        };
        let caption = vec![
            format!("q = ({:.4}, {:.4}, {:.4}) rad: {verdict}", q[0], q[1], q[2]),
            format!("det J = {}, manipulability = {}, sigma_min = {}, condition = {}", short(s.det), short(s.manipulability), short(s.sigma_min), if s.condition.is_finite() { format!("{:.1}", s.condition) } else { "inf".into() }),
            format!("arrows: J(q) e_j, the tool velocity of joint j alone at 1 rad/s, drawn as 0.5 s of travel; alphadot = {:.0}, {:.0}, {:.0} rad/s", v[0].z, v[1].z, v[2].z),
        ];
        let drawing = ArmDrawing {
            title: format!(
                "Configuration {roman}: tool velocity of each joint at unit rate (display frame)"
            ),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            links: pts.iter().map(|p| [p.x, p.y]).collect(),
            arrows,
            caption: caption.clone(),
            ..ArmDrawing::default()
        };
        let f = format!("{stem}_unit_rate_velocities.png");
        render_arm(&drawing, &dir.join(&f))?;
        done.push(Rendered {
            file: f,
            caption: caption.join("; "),
            report_figure: report_figure(stem, "unit_rate_velocities"),
        });
    }
    Ok(done)
}

/// t_f of each method side by side for one run's moves (the report lacks
/// it), as `{stem}_tf_methods.png`.
pub fn tf_methods_figure(
    name: &str,
    stem: &str,
    a: &Analysis,
    dir: &Path,
) -> Result<Option<Rendered>> {
    let rows: Vec<_> = a.tf.iter().filter(|r| r.move_index == 0).collect();
    if rows.is_empty() {
        return Ok(None);
    }
    let cats: Vec<String> = rows.iter().map(|r| r.joint.clone()).collect();
    let g = |label: &str, f: &dyn Fn(&crate::metrics::moves::TfRow) -> f64, c: usize| BarGroup {
        label: label.into(),
        values: rows.iter().map(|r| f(r)).collect(),
        color: Some(c),
    };
    let chart = BarChart {
        title: format!("{name}: minimum execution time t_f by method, per joint"),
        x_label: "joint".into(),
        y_label: "t_f [s]".into(),
        categories: cats,
        groups: vec![
            g("cubic: velocity bound", &|r| r.tf_vel, 0),
            g("cubic: acceleration bound", &|r| r.tf_acc, 1),
            g("trapezoid (LSPB)", &|r| r.tf_trapezoid, 2),
            g(
                "jerk-limited (Ruckig)",
                &|r| r.tf_jerk_limited.unwrap_or(f64::NAN),
                3,
            ),
            g("recorded", &|r| r.tf_recorded, 4),
        ],
        caption: Some(format!(
            "Binding: joint {} ({}), t_f,min = {:.3} s; recorded {:.3} s.",
            rows.iter()
                .find(|r| r.binding_joint)
                .map(|r| r.joint.as_str())
                .unwrap_or("?"),
            rows.iter()
                .find(|r| r.binding_joint)
                .and_then(|r| r.binding)
                .map(|b| b.to_string())
                .unwrap_or_default(),
            rows[0].tf_min,
            rows[0].tf_recorded
        )),
        ..BarChart::default()
    };
    let f = format!("{stem}_tf_methods.png");
    render_bars(&chart, &dir.join(&f))?;
    Ok(Some(Rendered { file: f, caption: "t_f per joint by method: the cubic's velocity and acceleration bounds, the trapezoid, the jerk-limited profile, and the recorded move.".into(), report_figure: None }))
}

/// One run on an error-against-torque trade-off plot.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffPoint {
    /// Written next to the point (may be empty).
    pub label: String,
    /// Peak |commanded torque| / limit, max over joints.
    pub peak_torque_share: f64,
    /// The error plotted (the unit of [`Tradeoff::y_label`]).
    pub error: f64,
    /// Drawn in colour when true, greyed out when it violates a limit.
    pub within_limits: bool,
}

/// A trade-off figure: error against peak torque share, the Pareto front
/// ([`crate::sweep::pareto_front`]) marked, violators greyed out.
#[derive(Debug, Clone, PartialEq)]
pub struct Tradeoff {
    /// File name without `.png`.
    pub file_stem: String,
    /// Figure title.
    pub title: String,
    /// y axis label with unit.
    pub y_label: String,
    /// Legend label of the points within their limits.
    pub within_label: String,
    /// Legend label of the greyed points.
    pub other_label: String,
    /// Text under the plot.
    pub caption: String,
    /// The runs.
    pub points: Vec<TradeoffPoint>,
}

/// Renders a [`Tradeoff`] into `dir`; None when fewer than two points are finite.
pub fn render_tradeoff(t: &Tradeoff, dir: &Path) -> Result<Option<Rendered>> {
    let pts: Vec<ScatterPoint> = t
        .points
        .iter()
        .map(|p| ScatterPoint {
            x: p.peak_torque_share,
            y: p.error,
            label: p.label.clone(),
            highlighted: p.within_limits,
        })
        .collect();
    if pts
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .count()
        < 2
    {
        return Ok(None);
    }
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| (p.x, p.y)).collect();
    let front = crate::sweep::pareto_front(&xy)
        .into_iter()
        .map(|i| xy[i])
        .collect();
    // Errors spanning more than a decade go on a log axis, or the small ones
    // all sit on zero.
    let ys: Vec<f64> = pts.iter().map(|p| p.y).filter(|y| y.is_finite()).collect();
    let (lo, hi) = ys.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &y| {
        (lo.min(y), hi.max(y))
    });
    let log_y = lo > 0.0 && hi / lo > 10.0;
    let plot = ScatterPlot {
        title: t.title.clone(),
        x_label: "peak |commanded torque| / limit (max over joints) [-]".into(),
        y_label: if log_y {
            format!("{}, log scale", t.y_label)
        } else {
            t.y_label.clone()
        },
        log_y,
        vlines: vec![VLine {
            label: "torque limit".into(),
            x: 1.0,
        }],
        points: pts,
        front: Some(Polyline {
            label: "Pareto front".into(),
            points: front,
        }),
        highlighted_label: t.within_label.clone(),
        other_label: t.other_label.clone(),
        caption: Some(t.caption.clone()),
        ..ScatterPlot::default()
    };
    let f = format!("{}.png", t.file_stem);
    render_scatter(&plot, &dir.join(&f))?;
    Ok(Some(Rendered { file: f, caption: format!("{} against peak torque share per run; the line is the Pareto front, greyed points violate a limit.", t.y_label), report_figure: None }))
}

/// RMS position error against peak |torque|/limit for a set of runs.
pub fn tradeoff_figure(
    file_stem: &str,
    title: &str,
    runs: &[(String, &Analysis)],
    dir: &Path,
) -> Result<Option<Rendered>> {
    let points = runs
        .iter()
        .filter_map(|(name, a)| {
            let ex = a
                .tracking
                .operational
                .iter()
                .find(|o| o.axis == "x")?
                .stats
                .rms;
            let ey = a
                .tracking
                .operational
                .iter()
                .find(|o| o.axis == "y")?
                .stats
                .rms;
            let share = a
                .peaks
                .iter()
                .filter(|p| p.kind == crate::metrics::limits::LimitKind::Torque)
                .map(|p| p.share)
                .fold(0.0, f64::max);
            let violates = a
                .violations
                .iter()
                .any(|v| v.kind == crate::metrics::limits::LimitKind::Torque);
            Some(TradeoffPoint {
                label: name.clone(),
                peak_torque_share: share,
                error: 1e3 * (ex * ex + ey * ey).sqrt(),
                within_limits: !violates,
            })
        })
        .collect();
    let t = Tradeoff {
        file_stem: file_stem.into(),
        title: title.into(),
        y_label: "RMS position error [mm]".into(),
        within_label: "within torque limits".into(),
        other_label: "violates a torque limit".into(),
        caption: "Each point is one run; RMS position error = sqrt(rms_x² + rms_y²); lower and further left is better.".into(),
        points,
    };
    Ok(render_tradeoff(&t, dir)?.map(|r| Rendered { caption: "RMS tracking error against peak torque share per gain set; greyed points violate a torque limit.".into(), ..r }))
}

#[cfg(test)]
mod tests;
