//! `analyze --table FILE`: one Parquet (or CSV) row per run for fleet-scale
//! queries: identification, gains, joint and operational tracking, peaks
//! and violations, and for any arm the tool-space error from its URDF
//! chain, singularity proximity and where each kind of limit came from.
//! Every value is the one `analyze --json` gives for the run; what a run
//! does not have (no URDF chain, no singularity measures, a non-finite
//! value, which JSON writes as null) is a null, never NaN.

use std::path::Path;

use anyhow::Result;
use polars::prelude::*;

use crate::runlog::{LimitSource, RunReport};

/// Writes [`frame`] to `path`: Parquet, or CSV for a `.csv` name.
pub fn write_table(reports: &[RunReport], path: &Path) -> Result<()> {
    let mut df = frame(reports)?;
    let format = if path.extension().is_some_and(|e| e == "csv") {
        crate::export::Format::Csv
    } else {
        crate::export::Format::Parquet
    };
    crate::export::write_frame(&mut df, path, format)
}

/// One row per run: identification, gains, tracking, peaks, violations,
/// the tool-space error, singularity proximity and where each limit came
/// from (see [`any_arm_columns`]). The `joint{k}` columns go up to the
/// largest joint count of the runs (null where a run has fewer).
pub fn frame(reports: &[RunReport]) -> Result<DataFrame> {
    frame_with_joints(reports, 0)
}

/// [`frame`] with `joint{k}` columns up to at least `joints` (a
/// dataset's schema before its rows: `frame_with_joints(&[], n)`).
pub fn frame_with_joints(reports: &[RunReport], joints: usize) -> Result<DataFrame> {
    let n_j = reports
        .iter()
        .map(|r| r.joints.len())
        .max()
        .unwrap_or(0)
        .max(joints);
    let col_s = |name: &str, f: &dyn Fn(&RunReport) -> Option<String>| -> Column {
        Series::new(name.into(), reports.iter().map(f).collect::<Vec<_>>()).into()
    };
    let col_f = |name: &str, f: &dyn Fn(&RunReport) -> Option<f64>| -> Column {
        Series::new(name.into(), reports.iter().map(f).collect::<Vec<_>>()).into()
    };
    let mut cols = vec![
        col_s("source", &|r| Some(r.source.clone())),
        col_s("name", &|r| Some(r.name.clone())),
        col_s("controller", &|r| r.parameters.get("controller").cloned()),
        col_s("gains_kp", &|r| r.parameters.get("gains.kp").cloned()),
        col_s("gains_kv", &|r| r.parameters.get("gains.kv").cloned()),
        col_f("duration_s", &|r| Some(r.duration_s)),
        Series::new(
            "start_ns".into(),
            reports.iter().map(|r| r.start_ns).collect::<Vec<_>>(),
        )
        .into(),
        Series::new(
            "messages".into(),
            reports.iter().map(|r| r.messages).collect::<Vec<_>>(),
        )
        .into(),
        Series::new(
            "violations".into(),
            reports
                .iter()
                .map(|r| r.analysis.violations.len() as u64)
                .collect::<Vec<_>>(),
        )
        .into(),
        Series::new(
            "violation_samples".into(),
            reports
                .iter()
                .map(|r| r.analysis.violations.iter().map(|v| v.samples).sum::<u64>())
                .collect::<Vec<_>>(),
        )
        .into(),
    ];
    for j in 0..n_j {
        let k = j + 1;
        cols.push(col_s(&format!("joint{k}"), &|r| r.joints.get(j).cloned()));
        cols.push(col_f(&format!("rms_q{k}"), &|r| {
            r.analysis.tracking.joint.get(j).map(|s| s.rms)
        }));
        cols.push(col_f(&format!("max_abs_q{k}"), &|r| {
            r.analysis.tracking.joint.get(j).map(|s| s.max_abs)
        }));
        cols.push(col_f(&format!("lag_q{k}_s"), &|r| {
            r.analysis.tracking.joint.get(j).and_then(|s| s.lag_s)
        }));
        for kind in ["velocity", "acceleration", "torque"] {
            cols.push(col_f(&format!("peak_{kind}_share_q{k}"), &|r| {
                let name = r.joints.get(j)?;
                r.analysis
                    .peaks
                    .iter()
                    .find(|p| &p.joint == name && format!("{:?}", p.kind).to_lowercase() == kind)
                    .map(|p| p.share)
            }));
        }
    }
    for axis in ["x", "y", "alpha"] {
        cols.push(col_f(&format!("rms_{axis}"), &|r| {
            r.analysis
                .tracking
                .operational
                .iter()
                .find(|o| o.axis == axis)
                .map(|o| o.stats.rms)
        }));
        cols.push(col_f(&format!("max_abs_{axis}"), &|r| {
            r.analysis
                .tracking
                .operational
                .iter()
                .find(|o| o.axis == axis)
                .map(|o| o.stats.max_abs)
        }));
    }
    cols.extend(any_arm_columns(reports));
    Ok(DataFrame::new(reports.len(), cols)?)
}

/// A finite value, else None (a null in the table, as in the JSON).
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// The columns of any arm, in this order:
///
/// - `tool_position_rms_m`, `tool_position_max_m` (the norm of FK(q_d) -
///   FK(q)), `tool_orientation_rms_rad`, `tool_orientation_max_rad` (Float64;
///   null without a URDF chain or with pose topics);
/// - `singularity_source` ("model" or "urdf"), `min_manipulability`,
///   `t_min_manipulability_s`, `min_sigma`, `t_min_sigma_s`, `max_condition`
///   (null when J lost rank), `sigma_min_threshold`,
///   `time_below_sigma_min_s` (Float64, times in s from the log's start;
///   null without singularity measures);
/// - `limits_source_{q_min,q_max,qd_max,qdd_max,qddd_max,tau_max}`
///   ("flag", "metadata", "urdf"; null: no such limit).
pub fn any_arm_columns(reports: &[RunReport]) -> Vec<Column> {
    let col_f = |name: &str, f: &dyn Fn(&RunReport) -> Option<f64>| -> Column {
        Series::new(
            name.into(),
            reports
                .iter()
                .map(|r| f(r).and_then(finite))
                .collect::<Vec<_>>(),
        )
        .into()
    };
    let col_s = |name: &str, f: &dyn Fn(&RunReport) -> Option<String>| -> Column {
        Series::new(name.into(), reports.iter().map(f).collect::<Vec<_>>()).into()
    };
    let tool = |r: &RunReport, axis: &str| {
        r.analysis
            .tracking
            .tool
            .iter()
            .find(|t| t.axis == axis)
            .map(|t| t.stats.clone())
    };
    let mut cols = vec![
        col_f("tool_position_rms_m", &|r| {
            tool(r, "position").map(|s| s.rms)
        }),
        col_f("tool_position_max_m", &|r| {
            tool(r, "position").map(|s| s.max_abs)
        }),
        col_f("tool_orientation_rms_rad", &|r| {
            tool(r, "orientation").map(|s| s.rms)
        }),
        col_f("tool_orientation_max_rad", &|r| {
            tool(r, "orientation").map(|s| s.max_abs)
        }),
        col_s("singularity_source", &|r| {
            r.analysis.singularity.as_ref().map(|s| s.source.clone())
        }),
    ];
    type Of = fn(&crate::metrics::SingularityReport) -> Option<f64>;
    let singular: [(&str, Of); 7] = [
        ("min_manipulability", |s| Some(s.min_manipulability)),
        ("t_min_manipulability_s", |s| Some(s.t_min_manipulability)),
        ("min_sigma", |s| Some(s.min_sigma)),
        ("t_min_sigma_s", |s| Some(s.t_min_sigma)),
        ("max_condition", |s| s.max_condition),
        ("sigma_min_threshold", |s| Some(s.sigma_threshold)),
        ("time_below_sigma_min_s", |s| Some(s.time_below_threshold_s)),
    ];
    for (name, of) in singular {
        cols.push(col_f(name, &|r| {
            r.analysis.singularity.as_ref().and_then(of)
        }));
    }
    type Source = fn(&crate::runlog::LimitsSource) -> Option<LimitSource>;
    let sources: [(&str, Source); 6] = [
        ("q_min", |s| s.q_min),
        ("q_max", |s| s.q_max),
        ("qd_max", |s| s.qd_max),
        ("qdd_max", |s| s.qdd_max),
        ("qddd_max", |s| s.qddd_max),
        ("tau_max", |s| s.tau_max),
    ];
    for (kind, of) in sources {
        cols.push(col_s(&format!("limits_source_{kind}"), &|r| {
            of(&r.limits_source).map(|s| s.as_str().to_string())
        }));
    }
    cols
}
