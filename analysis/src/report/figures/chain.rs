//! The figures of a run with a URDF chain: the singularity measures over
//! time (manipulability, sigma_min with the `--sigma-min` threshold), and
//! the tool path FK(q) against FK(q_d) in the x-y and x-z planes of the
//! chain's root frame (logs without pose topics).

use super::{gains_caption, series, short, Out, Result};
use crate::figures::{Figure, HLine, LinePlot, SeriesStyle, XyPlot, XySeries};
use crate::metrics::Analysis;
use crate::series::RunData;

/// Manipulability and sigma_min over time, with the threshold (runs with
/// singularity measures: a model or a URDF chain).
pub(super) fn singularity_figure(
    run: &RunData,
    analysis: Option<&Analysis>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    let Some(m) = series(
        run,
        "manipulability",
        "manipulability",
        SeriesStyle::Solid,
        0,
    ) else {
        return Ok(());
    };
    let sing = analysis.and_then(|a| a.singularity.as_ref());
    let mut panels = vec![LinePlot {
        title: "manipulability".into(),
        x_label: "t [s]".into(),
        y_label: "manipulability".into(),
        series: vec![m],
        ..LinePlot::default()
    }];
    if let Some(s) = series(run, "sigma_min", "sigma_min(J)", SeriesStyle::Solid, 2) {
        panels.push(LinePlot {
            title: "smallest singular value of J".into(),
            x_label: "t [s]".into(),
            y_label: "sigma_min".into(),
            series: vec![s],
            hlines: sing
                .map(|s| HLine {
                    label: format!("threshold {}", short(s.sigma_threshold)),
                    y: s.sigma_threshold,
                })
                .into_iter()
                .collect(),
            ..LinePlot::default()
        });
    }
    let cap = match sing {
        Some(s) => format!(
            "Manipulability and smallest singular value of J ({} x n, from the {}) over time; min manipulability {} at t = {} s, min sigma {} at t = {} s, {} s below the threshold {} (singular values on every {}sample).{gains}",
            s.rows,
            if s.source == "model" { "model" } else { "URDF chain" },
            short(s.min_manipulability),
            short(s.t_min_manipulability),
            short(s.min_sigma),
            short(s.t_min_sigma),
            short(s.time_below_threshold_s),
            short(s.sigma_threshold),
            super::super::tables::nth(s.svd_every_samples)
        ),
        None => format!("Manipulability and smallest singular value of J over time.{gains}"),
    };
    out.figure(
        "singularity",
        Figure::new(format!("{}: singularity proximity", run.name), panels),
        cap,
    )
}

/// The tool path from FK in the x-y and x-z planes, actual against desired.
pub(super) fn tool_path_figures(
    run: &RunData,
    analysis: Option<&Analysis>,
    gains: &str,
    out: &mut Out,
) -> Result<()> {
    let Some(actual) = &run.tool_path else {
        return Ok(());
    };
    let rms = analysis
        .and_then(|a| a.tracking.tool.iter().find(|t| t.axis == "position"))
        .map(|p| format!(" RMS position error {} mm.", short(1e3 * p.stats.rms)))
        .unwrap_or_default();
    for (kind, plane, (i, j), labels) in [
        ("tool_path_xy", "x-y", (0, 1), ("x [m]", "y [m]")),
        ("tool_path_xz", "x-z", (0, 2), ("x [m]", "z [m]")),
    ] {
        let mut s = Vec::new();
        if let Some(d) = &run.tool_path_desired {
            s.push(XySeries {
                label: "desired FK(q_d)".into(),
                x: d[i].clone(),
                y: d[j].clone(),
                style: SeriesStyle::Dashed,
                color: Some(1),
            });
        }
        s.push(XySeries {
            label: "actual FK(q)".into(),
            x: actual[i].clone(),
            y: actual[j].clone(),
            style: SeriesStyle::Solid,
            color: Some(0),
        });
        let plot = XyPlot {
            title: format!(
                "{}: tool path in the {plane} plane (URDF root frame)",
                run.name
            ),
            x_label: labels.0.into(),
            y_label: labels.1.into(),
            series: s,
            caption: gains_caption(run),
            ..XyPlot::default()
        };
        out.xy(
            kind,
            plot,
            format!(
                "The tool path from the URDF chain's forward kinematics, FK(q) (solid) against FK(q_d) (dashed), {plane} projection.{rms}{gains}"
            ),
        )?;
    }
    Ok(())
}
