//! The joint-space figures of a run: the per-joint panels of a signal and
//! its reference, the torques with their limits, and the joint tracking
//! errors of runs without tool poses.

use super::{joint_axis, joint_sym, limit_lines, numbered, scaled, series, short, Out, Result};
use crate::figures::{Figure, LinePlot, Series, SeriesStyle};
use crate::metrics::Analysis;
use crate::series::RunData;

pub(super) fn joint_panels(
    run: &RunData,
    actual: &str,
    reference: Option<&str>,
    sym: &str,
    unit: &str,
    lim: Option<&[f64]>,
    lim_sym: &str,
) -> Vec<LinePlot> {
    let mut panels = Vec::new();
    for (j, name) in run.joints.iter().enumerate() {
        let k = j + 1;
        let mut s: Vec<Series> = Vec::new();
        if let Some(r) = reference.and_then(|r| {
            series(
                run,
                &format!("{r}{k}"),
                &format!("{} (reference)", joint_sym(run, sym, j, "_d")),
                SeriesStyle::Dashed,
                1,
            )
        }) {
            s.push(r);
        }
        let label = if s.is_empty() {
            joint_sym(run, sym, j, "")
        } else {
            format!("{} (actual)", joint_sym(run, sym, j, ""))
        };
        if let Some(a) = series(run, &format!("{actual}{k}"), &label, SeriesStyle::Solid, 0) {
            s.push(a);
        }
        if s.is_empty() {
            continue;
        }
        panels.push(LinePlot {
            title: format!("joint {k} ({name})"),
            x_label: "t [s]".into(),
            y_label: joint_axis(run, sym, j, unit),
            series: s,
            hlines: limit_lines(lim_sym, lim.and_then(|l| l.get(j).copied()), unit),
            ..LinePlot::default()
        });
    }
    panels
}

/// The joint torques with their limits, said for what they are: a pumalab
/// run's commanded torques (its applied torques where none was commanded);
/// in another bag the commanded torque its reference carries and the
/// measured effort of its joint states, each named, both where both exist.
pub(super) fn torque_figure(
    run: &RunData,
    analysis: Option<&Analysis>,
    tau_max: Option<&[f64]>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    let has = |p: &str| run.signal(&format!("{p}1")).is_some();
    let pumalab_run = !run.parameters.is_empty();
    let commanded = has("tau_cmd");
    let measured = has("tau") && !(pumalab_run && commanded);
    let (measured_sym, measured_what) = if pumalab_run {
        ("tau", "applied")
    } else {
        ("effort", "measured")
    };
    let mut panels = Vec::new();
    for (j, name) in run.joints.iter().enumerate() {
        let k = j + 1;
        let mut s: Vec<Series> = Vec::new();
        if commanded {
            let label = format!("{} (commanded)", joint_sym(run, "tau_cmd", j, ""));
            s.extend(series(
                run,
                &format!("tau_cmd{k}"),
                &label,
                SeriesStyle::Solid,
                0,
            ));
        }
        if measured {
            let label = format!("{} ({measured_what})", joint_sym(run, measured_sym, j, ""));
            let style = if commanded {
                SeriesStyle::Dashed
            } else {
                SeriesStyle::Solid
            };
            s.extend(series(run, &format!("tau{k}"), &label, style, 1));
        }
        if s.is_empty() {
            continue;
        }
        let sym = if commanded { "tau_cmd" } else { measured_sym };
        panels.push(LinePlot {
            title: format!("joint {k} ({name})"),
            x_label: "t [s]".into(),
            y_label: joint_axis(run, sym, j, "N·m"),
            series: s,
            hlines: limit_lines("tau_max", tau_max.and_then(|l| l.get(j).copied()), "N·m"),
            ..LinePlot::default()
        });
    }
    if panels.is_empty() {
        return Ok(());
    }
    let what = match (commanded, measured) {
        (true, true) => "commanded torques and measured effort".to_string(),
        (true, false) => "commanded torques".to_string(),
        _ if pumalab_run => "applied torques".to_string(),
        _ => "measured joint effort".to_string(),
    };
    let title = if tau_max.is_some() {
        format!("{}: {what} and limits", run.name)
    } else {
        format!("{}: {what}", run.name)
    };
    let peaks = analysis.map(|a| {
        a.peaks
            .iter()
            .filter(|p| p.kind == crate::metrics::limits::LimitKind::Torque)
            .map(|p| format!("{} {:.0} %", p.joint, 100.0 * p.share))
            .collect::<Vec<_>>()
            .join(", ")
    });
    let noun = match (commanded, measured) {
        (true, true) => "Commanded joint torques and measured joint effort",
        (true, false) => "Commanded joint torques",
        _ if pumalab_run => "Applied joint torques",
        _ => "Measured joint effort",
    };
    let cap = format!(
        "{noun}{}.{gains}{}",
        if tau_max.is_some() {
            " with their limits (dashed)"
        } else {
            ""
        },
        peaks
            .filter(|p| !p.is_empty())
            .map(|p| format!(" Peak torque / limit: {p}."))
            .unwrap_or_default()
    );
    out.figure("torques", Figure::new(title, panels), cap)
}

/// The joint tracking errors e_q = q_d - q over time, in mrad, for runs
/// without tool poses (whose position_error figure shows the tool's).
pub(super) fn joint_error_figure(
    run: &RunData,
    analysis: Option<&Analysis>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    if run.signal("e_x").is_some() {
        return Ok(());
    }
    let panels: Vec<LinePlot> = run
        .joints
        .iter()
        .enumerate()
        .filter_map(|(j, name)| {
            let k = j + 1;
            let label = joint_sym(run, "e_q", j, "");
            let s = scaled(
                series(run, &format!("e_q{k}"), &label, SeriesStyle::Solid, 2)?,
                1e3,
            );
            let definition = if numbered(run, j) {
                format!("e_q{k} = q{k}_d - q{k}")
            } else {
                "e_q = q_d - q".to_string()
            };
            Some(LinePlot {
                title: format!("joint {k} ({name}): {definition}"),
                x_label: "t [s]".into(),
                y_label: joint_axis(run, "e_q", j, "mrad"),
                series: vec![s],
                ..LinePlot::default()
            })
        })
        .collect();
    if panels.is_empty() {
        return Ok(());
    }
    let rms = analysis
        .map(|a| {
            let each: Vec<String> = a
                .tracking
                .joint
                .iter()
                .map(|e| format!("{} {} mrad", e.name, short(1e3 * e.rms)))
                .collect();
            format!(" RMS: {}.", each.join(", "))
        })
        .unwrap_or_default();
    out.figure(
        "joint_error",
        Figure::new(format!("{}: joint tracking error", run.name), panels),
        format!("Joint tracking error e_q = q_d - q per joint, in mrad.{rms}{gains}"),
    )
}
