//! The generic figures of every run, one function per family: joint
//! angles, torques, joint errors, velocities and accelerations, the tool
//! pose against its reference and its error, the x-y path, and from a URDF
//! chain the singularity measures over time and the tool path FK(q)
//! against FK(q_d); then the scenario's own ([`super::scenario`]).
//! [`run_figures`] calls each in turn: a new family is one function here
//! and one line there.

use std::path::Path;

use pumalab::sim::Trajectory;

use super::chain::{singularity_figure, tool_path_figures};
use super::joints::{joint_error_figure, joint_panels, torque_figure};
use super::scenario::{cubic_profile, timing_law};
use super::{
    focus_range, gains_caption, gains_sentence, joint_sym, limit_lines, scaled, series, short, Out,
    Planned, Rendered, Result,
};
use crate::figures::{Figure, HLine, LinePlot, Series, SeriesStyle, XyPlot, XySeries};
use crate::metrics::Analysis;
use crate::series::RunData;

/// The generic set plus the scenario's own figures, into `dir`, named
/// `{stem}_{kind}.png` (`stem`: the run's from [`super::super::run_stems`]).
pub fn run_figures(
    run: &RunData,
    analysis: Option<&Analysis>,
    dir: &Path,
    stem: &str,
) -> Result<Vec<Rendered>> {
    let mut out = Out {
        dir,
        run: &run.name,
        stem,
        done: Vec::new(),
        plan: None,
    };
    all_figures(run, analysis, &mut out)?;
    Ok(out.done)
}

/// What [`run_figures`] would write, without rendering: each figure's
/// file, caption and spec (legends, limit lines, size).
pub fn plan_run_figures(run: &RunData, analysis: Option<&Analysis>) -> Result<Vec<Planned>> {
    let mut out = Out {
        dir: Path::new(""),
        run: &run.name,
        stem: &run.name,
        done: Vec::new(),
        plan: Some(Vec::new()),
    };
    all_figures(run, analysis, &mut out)?;
    Ok(out.plan.unwrap_or_default())
}

fn all_figures(run: &RunData, analysis: Option<&Analysis>, out: &mut Out) -> Result<()> {
    let gains = gains_sentence(run);
    // The limits analyze resolved (flag, metadata, URDF): the same here.
    let lim = &run.limits;
    joint_angles_figure(run, analysis, &gains, out)?;
    torque_figure(run, analysis, lim.tau_max.as_deref(), &gains, out)?;
    joint_error_figure(run, analysis, &gains, out)?;
    velocity_acceleration_figure(run, &gains, out)?;
    operational_figure(run, &gains, out)?;
    position_error_figure(run, analysis, &gains, out)?;
    xy_path_figure(run, &gains, out)?;
    singularity_figure(run, analysis, &gains, out)?;
    tool_path_figures(run, analysis, &gains, out)?;
    // Scenario-specific figures.
    if run.name == "cubic_test" {
        cubic_profile(run, out, lim.qd_max.as_deref(), lim.qdd_max.as_deref())?;
    }
    timing_law(run, out)?;
    Ok(())
}

/// Joint angles against their references (B1: with the via points).
fn joint_angles_figure(
    run: &RunData,
    analysis: Option<&Analysis>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    // Joint angles against their references (B1: with the via points).
    let mut angles = joint_panels(run, "q", Some("q_d"), "q", "rad", None, "");
    if let Some(Trajectory::Spline(sp)) = run.scenario.as_ref().map(|s| &s.trajectory) {
        if sp.times.len() > 2 {
            for (j, p) in angles.iter_mut().enumerate() {
                p.series.push(
                    Series::new(
                        "via points",
                        sp.times.clone(),
                        sp.points.iter().map(|q| q[j]).collect(),
                    )
                    .style(SeriesStyle::Markers)
                    .color(3),
                );
            }
        }
    }
    if !angles.is_empty() {
        // Where q and q_d coincide to the pixel, the caption gives the error.
        let err = analysis
            .filter(|a| !a.tracking.joint.is_empty())
            .map(|a| {
                format!(
                    " Peak tracking error abs(q_d - q): {}.",
                    a.tracking
                        .joint
                        .iter()
                        .map(|e| format!("{} {} rad", e.name, short(e.max_abs)))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
            .unwrap_or_default();
        out.figure(
            "joint_angles",
            Figure::new(
                format!("{}: joint angles q and references q_d", run.name),
                angles,
            ),
            format!("Joint angles (solid) and their references (dashed, on top).{err}{gains}"),
        )?;
    }
    Ok(())
}

/// The limit lines of a panel of all joints: ±limit once where the joints
/// share it, else one pair per value, naming its joints; with the largest
/// limit (for the panel's range). Joints without a limit (inf) draw none.
fn joints_limit_lines(
    run: &RunData,
    lsym: &str,
    lim: Option<&[f64]>,
    unit: &str,
) -> (Vec<HLine>, Option<f64>) {
    let Some(lim) = lim else {
        return (Vec::new(), None);
    };
    // Distinct finite values in joint order, each with its joints.
    let mut groups: Vec<(f64, Vec<usize>)> = Vec::new();
    for (j, &l) in lim.iter().enumerate().filter(|(_, l)| l.is_finite()) {
        match groups
            .iter_mut()
            .find(|g| (g.0 - l).abs() <= 1e-12 * l.abs())
        {
            Some(g) => g.1.push(j),
            None => groups.push((l, vec![j])),
        }
    }
    let largest = groups.iter().map(|g| g.0).reduce(f64::max);
    let all = groups.len() == 1 && groups[0].1.len() == run.joints.len();
    if all {
        return (limit_lines(lsym, largest, unit), largest);
    }
    let lines = groups
        .iter()
        .flat_map(|(l, joints)| {
            let names: Vec<&str> = joints
                .iter()
                .filter_map(|&j| run.joints.get(j).map(String::as_str))
                .collect();
            limit_lines(&format!("{lsym} of {}", names.join(", ")), Some(*l), unit)
        })
        .collect();
    (lines, largest)
}

/// Joint velocities and accelerations with their limits.
fn velocity_acceleration_figure(run: &RunData, gains: &str, out: &mut Out) -> Result<()> {
    let mut va = Vec::new();
    let mut clipped = false;
    for (what, sym, actual, reference, lim, unit, lsym) in [
        (
            "velocities",
            "qdot",
            "qd",
            "qd_d",
            run.limits.qd_max.as_deref(),
            "rad/s",
            "qd_max",
        ),
        (
            "accelerations",
            "qddot",
            "qdd",
            "qdd_d",
            run.limits.qdd_max.as_deref(),
            "rad/s²",
            "qdd_max",
        ),
    ] {
        let mut s = Vec::new();
        for j in 0..run.joints.len() {
            let k = j + 1;
            s.extend(series(
                run,
                &format!("{actual}{k}"),
                &joint_sym(run, sym, j, ""),
                SeriesStyle::Solid,
                j,
            ));
            s.extend(series(
                run,
                &format!("{reference}{k}"),
                &joint_sym(run, sym, j, "_d"),
                SeriesStyle::Dashed,
                j,
            ));
        }
        if s.is_empty() {
            continue;
        }
        let (hlines, largest) = joints_limit_lines(run, lsym, lim, unit);
        let y_range = focus_range(&s, largest);
        clipped |= y_range.is_some();
        va.push(LinePlot {
            title: format!("joint {what} {sym}"),
            x_label: "t [s]".into(),
            y_label: format!("{sym} [{unit}]"),
            series: s,
            hlines,
            y_range,
            ..LinePlot::default()
        });
    }
    if !va.is_empty() {
        out.figure("velocity_acceleration", Figure::new(format!("{}: joint velocities and accelerations with limits", run.name), va), format!("Joint velocities and accelerations (solid: actual; dashed, darker, on top: reference) with the limits.{}{gains}", if clipped { " A start-up transient far beyond the references and limits runs off scale; its extremes are written in the panel." } else { "" }))?;
    }

    Ok(())
}

/// The operational axes x, y, alpha and their errors.
const AXES: [(&str, &str, &str); 3] = [("x", "x", "m"), ("y", "y", "m"), ("alpha", "alpha", "rad")];

/// The tool pose against its reference (pose topics).
fn operational_figure(run: &RunData, gains: &str, out: &mut Out) -> Result<()> {
    let axes = AXES;
    let op: Vec<LinePlot> = axes
        .iter()
        .filter_map(|(k, sym, unit)| {
            let a = series(run, k, &format!("{sym} (actual)"), SeriesStyle::Solid, 0)?;
            let mut s = Vec::new();
            s.extend(series(
                run,
                &format!("{k}_d"),
                &format!("{sym}_d (reference)"),
                SeriesStyle::Dashed,
                1,
            ));
            s.push(a);
            Some(LinePlot {
                title: format!("{sym} and {sym}_d"),
                x_label: "t [s]".into(),
                y_label: format!("{sym} [{unit}]"),
                series: s,
                ..LinePlot::default()
            })
        })
        .collect();
    if !op.is_empty() {
        out.figure("operational", Figure::new(format!("{}: tool pose against its reference (display frame)", run.name), op), format!("Desired (dashed, on top) and reached (solid) tool pose x, y, alpha in the display frame (y up); the position_error figure shows their difference.{gains}"))?;
    }
    Ok(())
}

/// The operational tracking error (pose topics).
fn position_error_figure(
    run: &RunData,
    analysis: Option<&Analysis>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    let axes = AXES;
    // Errors in mm and mrad: tick labels stay short.
    let milli = |unit: &str| if unit == "m" { "mm" } else { "mrad" };
    let errs: Vec<LinePlot> = axes
        .iter()
        .filter_map(|(k, sym, unit)| {
            let s = scaled(
                series(
                    run,
                    &format!("e_{k}"),
                    &format!("e_{sym}"),
                    SeriesStyle::Solid,
                    2,
                )?,
                1e3,
            );
            Some(LinePlot {
                title: format!("e_{sym} = {sym}_d - {sym}"),
                x_label: "t [s]".into(),
                y_label: format!("e_{sym} [{}]", milli(unit)),
                series: vec![s],
                ..LinePlot::default()
            })
        })
        .collect();
    if !errs.is_empty() {
        let unit_of = |axis: &str| axes.iter().find(|a| a.0 == axis).map_or("", |a| milli(a.2));
        let rms = analysis
            .map(|a| {
                a.tracking
                    .operational
                    .iter()
                    .map(|o| {
                        format!(
                            "{} {} {}",
                            o.axis,
                            short(1e3 * o.stats.rms),
                            unit_of(&o.axis)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default();
        out.figure(
            "position_error",
            Figure::new(format!("{}: operational tracking error", run.name), errs),
            format!("Tracking error e = x_d - x per axis, in mm and mrad. RMS: {rms}.{gains}"),
        )?;
    }
    Ok(())
}

/// The x-y path of the tool (pose topics).
fn xy_path_figure(run: &RunData, gains: &str, out: &mut Out) -> Result<()> {
    if let Some((x, y)) = &run.path {
        let mut series = Vec::new();
        if let Some((xd, yd)) = &run.path_desired {
            series.push(XySeries {
                label: "desired path".into(),
                x: xd.clone(),
                y: yd.clone(),
                style: SeriesStyle::Dashed,
                color: Some(1),
            });
        }
        series.push(XySeries {
            label: "tool path".into(),
            x: x.clone(),
            y: y.clone(),
            style: SeriesStyle::Solid,
            color: Some(0),
        });
        // Where the tool starts and ends (one marker when they coincide, as on a closed circle).
        let finite: Vec<(f64, f64)> = x
            .iter()
            .zip(y)
            .map(|(a, b)| (*a, *b))
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect();
        if let (Some(&s), Some(&e)) = (finite.first(), finite.last()) {
            let closed = (s.0 - e.0).hypot(s.1 - e.1) < 2e-3;
            series.push(XySeries {
                label: if closed {
                    "start = end".into()
                } else {
                    "start".into()
                },
                x: vec![s.0],
                y: vec![s.1],
                style: SeriesStyle::Markers,
                color: Some(2),
            });
            if !closed {
                series.push(XySeries {
                    label: "end".into(),
                    x: vec![e.0],
                    y: vec![e.1],
                    style: SeriesStyle::Markers,
                    color: Some(6),
                });
            }
        }
        let plot = XyPlot {
            title: format!("{}: tool path in the x-y plane (display frame)", run.name),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series,
            caption: gains_caption(run),
            ..XyPlot::default()
        };
        out.xy(
            "xy_path",
            plot,
            format!("The tool's path (solid) against the desired one (dashed, on top).{gains}"),
        )?;
    }

    Ok(())
}
