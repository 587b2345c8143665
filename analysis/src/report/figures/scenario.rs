//! The figures of particular scenarios: the single-joint cubic test's
//! profile and proj3's timing law beta(t), betadot(t).

use super::{limit_lines, series, short, Out, Result};
use crate::figures::{Figure, LinePlot, SeriesStyle, VLine};
use crate::series::RunData;

/// The moving joint of a single-joint test: the one whose reference spans most.
fn moving_joint(run: &RunData) -> Option<usize> {
    (1..=run.joints.len())
        .filter_map(|k| {
            run.signal(&format!("q_d{k}")).map(|s| {
                (
                    k,
                    s.y.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b))
                        - s.y.iter().fold(f64::INFINITY, |a, b| a.min(*b)),
                )
            })
        })
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

pub(super) fn cubic_profile(
    run: &RunData,
    out: &mut Out,
    qd_max: Option<&[f64]>,
    qdd_max: Option<&[f64]>,
) -> Result<()> {
    let Some(k) = moving_joint(run) else {
        return Ok(());
    };
    let name = run.joints.get(k - 1).cloned().unwrap_or_default();
    let mut panels = Vec::new();
    for (sym, r, a, unit, lim, lsym) in [
        ("q", "q_d", "q", "rad", None, ""),
        ("qdot", "qd_d", "qd", "rad/s", qd_max, "qd_max"),
        ("qddot", "qdd_d", "qdd", "rad/s²", qdd_max, "qdd_max"),
    ] {
        let mut s = Vec::new();
        s.extend(series(
            run,
            &format!("{r}{k}"),
            &format!("{sym}_test (reference)"),
            SeriesStyle::Dashed,
            1,
        ));
        s.extend(series(
            run,
            &format!("{a}{k}"),
            &format!("{sym} (actual)"),
            SeriesStyle::Solid,
            0,
        ));
        panels.push(LinePlot {
            title: format!("{sym}(t) of joint {k} ({name})"),
            x_label: "t [s]".into(),
            y_label: format!("{sym} [{unit}]"),
            series: s,
            hlines: limit_lines(lsym, lim.and_then(|l| l.get(k - 1).copied()), unit),
            ..LinePlot::default()
        });
    }
    let tf = run.parameters.get("tf.tf_s").cloned().unwrap_or_default();
    out.figure("profile", Figure::new(format!("{}: rest-to-rest cubic of joint {k}, t_f = {tf} s", run.name), panels), format!("The rest-to-rest cubic: position, velocity with qd_max, acceleration with qdd_max; t_f = {tf} s from both bounds."))
}

/// beta(t) and betadot(t), recovered from the desired pose and twist of
/// the log (the `beta_d` and `betadot_d` signals of [`RunData`]).
pub(super) fn timing_law(run: &RunData, out: &mut Out) -> Result<()> {
    let Some(beta) = series(run, "beta_d", "beta (from x_d, y_d)", SeriesStyle::Solid, 0) else {
        return Ok(());
    };
    // Single-series panels have no legend: the titles say what is plotted.
    let mut panels = vec![LinePlot {
        title: "beta(t), the angle along the circle, from x_d and y_d".into(),
        x_label: "t [s]".into(),
        y_label: "beta [rad]".into(),
        series: vec![beta],
        ..LinePlot::default()
    }];
    if let Some(bd) = series(
        run,
        "betadot_d",
        "betadot = |xdot_d| / r",
        SeriesStyle::Solid,
        1,
    ) {
        panels.push(LinePlot {
            title: "betadot(t) = |xdot_d| / r".into(),
            x_label: "t [s]".into(),
            y_label: "betadot [rad/s]".into(),
            series: vec![bd],
            ..LinePlot::default()
        });
    }
    let tb: Option<f64> = run.parameters.get("tf.tb_s").and_then(|v| v.parse().ok());
    let tf: Option<f64> = run.parameters.get("tf.tf_s").and_then(|v| v.parse().ok());
    for p in &mut panels {
        if let (Some(tb), Some(tf)) = (tb, tf) {
            p.vlines = vec![
                VLine {
                    label: format!("t_b = {} s", short(tb)),
                    x: tb,
                },
                VLine {
                    label: format!("t_f - t_b = {} s", short(tf - tb)),
                    x: tf - tb,
                },
            ];
        }
    }
    let cap = match (tb, tf) {
        (Some(tb), Some(tf)) => format!(
            "The timing law along the circle, from the logged reference: t_b = {} s, t_f = {} s.",
            short(tb),
            short(tf)
        ),
        _ => "The timing law along the circle, from the logged reference (constant rate).".into(),
    };
    out.figure(
        "timing_law",
        Figure::new(
            format!("{}: timing law beta(t), betadot(t)", run.name),
            panels,
        ),
        cap,
    )
}
