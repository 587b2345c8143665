//! The flat scalar metrics of a run (name, unit, value), shared by
//! `sweep.parquet` and `compare`, and the limit kinds a best run must
//! respect. Computed from a [`RunReport`], no I/O.

use serde::Serialize;

use super::{Result, SweepError};
use crate::metrics::limits::LimitKind;
use crate::runlog::RunReport;

/// The limit kinds of `--limits` (`torque`, `velocity,torque`, `all`).
pub fn parse_limit_kinds(text: &str) -> Result<Vec<LimitKind>> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let kinds: &[LimitKind] = match part {
            "position" => &[LimitKind::Position],
            "velocity" => &[LimitKind::Velocity],
            "acceleration" => &[LimitKind::Acceleration],
            "torque" => &[LimitKind::Torque],
            "all" => &[
                LimitKind::Position,
                LimitKind::Velocity,
                LimitKind::Acceleration,
                LimitKind::Torque,
            ],
            other => return Err(SweepError::LimitKind(other.into())),
        };
        for k in kinds {
            if !out.contains(k) {
                out.push(*k);
            }
        }
    }
    if out.is_empty() {
        return Err(SweepError::LimitKind(text.into()));
    }
    Ok(out)
}

/// A limit kind's name (`torque`).
pub fn kind_name(k: LimitKind) -> &'static str {
    match k {
        LimitKind::Position => "position",
        LimitKind::Velocity => "velocity",
        LimitKind::Acceleration => "acceleration",
        LimitKind::Torque => "torque",
    }
}

/// Whether the run violated none of the limits of `kinds`.
pub fn within_limits(r: &RunReport, kinds: &[LimitKind]) -> bool {
    !r.analysis
        .violations
        .iter()
        .any(|v| kinds.contains(&v.kind))
}

/// One scalar metric of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metric {
    /// Column name (`rms_error`, `peak_torque_share_q2`).
    pub name: String,
    /// Unit (`m`, `rad`, `-` for ratios and counts).
    pub unit: &'static str,
    /// A count (an integer column).
    pub integer: bool,
    /// The value; None where the log has no such data.
    pub value: Option<f64>,
}

type Getter = Box<dyn Fn(&RunReport) -> Option<f64>>;

fn max_of(it: impl Iterator<Item = f64>) -> Option<f64> {
    it.fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
}

fn axis_stats<'a>(r: &'a RunReport, axis: &str) -> Option<&'a crate::metrics::stats::ErrorStats> {
    r.analysis
        .tracking
        .operational
        .iter()
        .find(|o| o.axis == axis)
        .map(|o| &o.stats)
}

fn rms_position(r: &RunReport) -> Option<f64> {
    let (x, y) = (axis_stats(r, "x")?.rms, axis_stats(r, "y")?.rms);
    Some((x * x + y * y).sqrt())
}

fn max_abs_position(r: &RunReport) -> Option<f64> {
    Some(axis_stats(r, "x")?.max_abs.max(axis_stats(r, "y")?.max_abs))
}

fn rms_joint(r: &RunReport) -> Option<f64> {
    let j = &r.analysis.tracking.joint;
    (!j.is_empty()).then(|| j.iter().map(|s| s.rms * s.rms).sum::<f64>().sqrt())
}

fn max_abs_joint(r: &RunReport) -> Option<f64> {
    max_of(r.analysis.tracking.joint.iter().map(|s| s.max_abs))
}

fn peak_share(r: &RunReport, kind: LimitKind, joint: Option<usize>) -> Option<f64> {
    let name = match joint {
        Some(j) => Some(r.joints.get(j)?),
        None => None,
    };
    max_of(
        r.analysis
            .peaks
            .iter()
            .filter(|p| p.kind == kind && name.is_none_or(|n| &p.joint == n))
            .map(|p| p.share),
    )
}

/// A metric's name, unit, whether it is a count, and how it is read from a run.
type Spec = (String, &'static str, bool, Getter);

fn add(s: &mut Vec<Spec>, name: String, unit: &'static str, integer: bool, get: Getter) {
    s.push((name, unit, integer, get));
}

fn specs(n_joints: usize) -> Vec<Spec> {
    let mut s = Vec::new();
    tracking_specs(&mut s, n_joints);
    limit_specs(&mut s, n_joints);
    add(
        &mut s,
        "min_manipulability".into(),
        "m^2",
        false,
        Box::new(|r| {
            r.analysis
                .singularity
                .as_ref()
                .map(|s| s.min_manipulability)
        }),
    );
    s
}

/// The tracking errors: the headline error, the tool's position and axes,
/// the joints together and each joint (with its lag).
fn tracking_specs(s: &mut Vec<Spec>, n_joints: usize) {
    add(
        s,
        "rms_error".into(),
        "m|rad",
        false,
        Box::new(|r| rms_position(r).or_else(|| rms_joint(r))),
    );
    add(
        s,
        "max_abs_error".into(),
        "m|rad",
        false,
        Box::new(|r| max_abs_position(r).or_else(|| max_abs_joint(r))),
    );
    add(s, "rms_position".into(), "m", false, Box::new(rms_position));
    add(
        s,
        "max_abs_position".into(),
        "m",
        false,
        Box::new(max_abs_position),
    );
    for (axis, unit) in [("x", "m"), ("y", "m"), ("alpha", "rad")] {
        add(
            s,
            format!("rms_{axis}"),
            unit,
            false,
            Box::new(move |r| axis_stats(r, axis).map(|s| s.rms)),
        );
        add(
            s,
            format!("max_abs_{axis}"),
            unit,
            false,
            Box::new(move |r| axis_stats(r, axis).map(|s| s.max_abs)),
        );
    }
    add(s, "rms_joint".into(), "rad", false, Box::new(rms_joint));
    add(
        s,
        "max_abs_joint".into(),
        "rad",
        false,
        Box::new(max_abs_joint),
    );
    for j in 0..n_joints {
        let k = j + 1;
        add(
            s,
            format!("rms_q{k}"),
            "rad",
            false,
            Box::new(move |r| r.analysis.tracking.joint.get(j).map(|s| s.rms)),
        );
        add(
            s,
            format!("max_abs_q{k}"),
            "rad",
            false,
            Box::new(move |r| r.analysis.tracking.joint.get(j).map(|s| s.max_abs)),
        );
        add(
            s,
            format!("lag_q{k}_s"),
            "s",
            false,
            Box::new(move |r| r.analysis.tracking.joint.get(j).and_then(|s| s.lag_s)),
        );
    }
}

/// The peak shares of each limit (max over the joints, then per joint) and
/// the violations (all, then per kind).
fn limit_specs(s: &mut Vec<Spec>, n_joints: usize) {
    for kind in [
        LimitKind::Torque,
        LimitKind::Velocity,
        LimitKind::Acceleration,
    ] {
        let kn = kind_name(kind);
        add(
            s,
            format!("peak_{kn}_share"),
            "-",
            false,
            Box::new(move |r| peak_share(r, kind, None)),
        );
        for j in 0..n_joints {
            add(
                s,
                format!("peak_{kn}_share_q{}", j + 1),
                "-",
                false,
                Box::new(move |r| peak_share(r, kind, Some(j))),
            );
        }
    }
    add(
        s,
        "violations".into(),
        "-",
        true,
        Box::new(|r| Some(r.analysis.violations.len() as f64)),
    );
    add(
        s,
        "violation_samples".into(),
        "-",
        true,
        Box::new(|r| Some(r.analysis.violations.iter().map(|v| v.samples).sum::<u64>() as f64)),
    );
    for kind in [
        LimitKind::Position,
        LimitKind::Velocity,
        LimitKind::Acceleration,
        LimitKind::Torque,
    ] {
        add(
            s,
            format!("violation_samples_{}", kind_name(kind)),
            "-",
            true,
            Box::new(move |r| {
                Some(
                    r.analysis
                        .violations
                        .iter()
                        .filter(|v| v.kind == kind)
                        .map(|v| v.samples)
                        .sum::<u64>() as f64,
                )
            }),
        );
    }
}

/// The metric names for runs of `n_joints` joints, in table order.
///
/// `rms_error` (and `max_abs_error`) is the headline error: of the tool's
/// position |e_xy| (`rms_position` = sqrt(rms_x^2 + rms_y^2)) where the log
/// has poses, else of the joint error vector (`rms_joint` = sqrt(sum of
/// rms_qk^2)). `peak_torque_share` is the peak |commanded torque| / limit,
/// max over the joints; `violations` counts (joint, limit) pairs violated.
pub fn metric_names(n_joints: usize) -> Vec<String> {
    specs(n_joints).into_iter().map(|(n, ..)| n).collect()
}

/// The metric columns for runs of `n_joints` joints, without values.
pub fn metric_columns(n_joints: usize) -> Vec<Metric> {
    specs(n_joints)
        .into_iter()
        .map(|(name, unit, integer, _)| Metric {
            name,
            unit,
            integer,
            value: None,
        })
        .collect()
}

/// The metrics of one run, in [`metric_names`] order (non-finite values are None).
pub fn run_metrics(r: &RunReport, n_joints: usize) -> Vec<Metric> {
    specs(n_joints)
        .into_iter()
        .map(|(name, unit, integer, get)| Metric {
            name,
            unit,
            integer,
            value: get(r).filter(|v| v.is_finite()),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_kinds() {
        assert_eq!(parse_limit_kinds("torque").unwrap(), [LimitKind::Torque]);
        assert_eq!(parse_limit_kinds("all").unwrap().len(), 4);
        assert_eq!(
            parse_limit_kinds("torque, velocity,torque").unwrap(),
            [LimitKind::Torque, LimitKind::Velocity]
        );
        assert!(parse_limit_kinds("speed").is_err());
        assert!(parse_limit_kinds("").is_err());
    }

    #[test]
    fn metric_names_are_unique() {
        let n = metric_names(3);
        let mut u = n.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), n.len());
        assert_eq!(n[0], "rms_error");
        assert!(n.contains(&"peak_torque_share_q3".to_string()));
    }
}
