//! The metric tables of one run as Markdown, shared by `analyze` (text
//! output) and `report` (REPORT.md), so both print the same numbers from the
//! same [`RunReport`]. Numbers have 4 significant digits ([`num`]).

use std::fmt::Write;

use crate::metrics::limits::Violation;
use crate::metrics::moves::TfRow;
use crate::metrics::stats::ErrorStats;
use crate::metrics::{Peak, SingularityReport, Tracking};
use crate::runlog::{LimitsSource, RunReport};

/// A number with 4 significant digits: fixed for 1e-3 <= |v| < 1e4,
/// scientific otherwise; `-` for a missing (NaN) value.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        return "-".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf".into() } else { "-inf".into() };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e4).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

/// "10th ", "2nd ", ... with a space; nothing for 1 ("on every sample").
pub(crate) fn nth(n: u64) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    if n == 1 {
        String::new()
    } else {
        format!("{n}{suffix} ")
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".into(), num)
}

fn table(out: &mut String, head: &[&str], rows: &[Vec<String>]) {
    let _ = writeln!(out, "| {} |", head.join(" | "));
    let _ = writeln!(
        out,
        "|{}|",
        head.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for r in rows {
        let _ = writeln!(out, "| {} |", r.join(" | "));
    }
    out.push('\n');
}

/// Why a lag column shows `-`: one line per signal without a lag.
fn lag_notes<'a>(out: &mut String, stats: impl Iterator<Item = (&'a String, &'a ErrorStats)>) {
    let notes: Vec<String> = stats
        .filter_map(|(name, s)| s.lag_reason.as_ref().map(|why| format!("{name}: {why}")))
        .collect();
    if !notes.is_empty() {
        let _ = writeln!(out, "No lag for {}.\n", notes.join("; "));
    }
}

/// The columns of an error-statistics table.
const STATS_HEAD: [&str; 8] = [
    "",
    "RMS",
    "mean",
    "std",
    "max abs",
    "t at max [s]",
    "final",
    "lag [s]",
];

/// The row of one signal's error statistics under [`STATS_HEAD`].
fn stats_row(name: &str, s: &ErrorStats) -> Vec<String> {
    vec![
        name.to_string(),
        num(s.rms),
        num(s.mean),
        num(s.std),
        num(s.max_abs),
        num(s.t_max_abs),
        num(s.r#final),
        opt(s.lag_s),
    ]
}

/// Tracking, violations, peaks, t_f and singularity tables of one run.
pub fn metric_tables(r: &RunReport) -> String {
    let mut out = String::new();
    let a = &r.analysis;
    tracking_tables(&mut out, &a.tracking);
    violations_table(&mut out, &a.violations);
    if !a.peaks.is_empty() {
        peaks_table(&mut out, &r.joints, &a.peaks);
    }
    if !a.tf.is_empty() {
        tf_table(&mut out, &a.tf);
    }
    if !a.tracking.tool.is_empty() {
        tool_table(&mut out, r);
    }
    singularity_line(&mut out, a.singularity.as_ref());
    limits_source_line(&mut out, &r.limits_source);
    if !a.warnings.is_empty() {
        out.push_str("Warnings:\n\n");
        for w in &a.warnings {
            let _ = writeln!(out, "- {w}");
        }
        out.push('\n');
    }
    out
}

/// The joint and operational tracking errors, each table with its lag notes.
fn tracking_tables(out: &mut String, t: &Tracking) {
    if !t.joint.is_empty() {
        out.push_str("Joint tracking error e = q_d - q [rad]:\n\n");
        table(
            out,
            &STATS_HEAD,
            &t.joint
                .iter()
                .map(|s| stats_row(&s.name, s))
                .collect::<Vec<_>>(),
        );
        lag_notes(out, t.joint.iter().map(|s| (&s.name, s)));
    }
    if !t.operational.is_empty() {
        out.push_str("Operational tracking error e = x_d - x [m, m, rad]:\n\n");
        table(
            out,
            &STATS_HEAD,
            &t.operational
                .iter()
                .map(|s| stats_row(&s.axis, &s.stats))
                .collect::<Vec<_>>(),
        );
        lag_notes(out, t.operational.iter().map(|s| (&s.axis, &s.stats)));
    }
}

/// The limit violations, or the line that there are none.
fn violations_table(out: &mut String, violations: &[Violation]) {
    if violations.is_empty() {
        out.push_str("Limit violations: none.\n\n");
        return;
    }
    out.push_str("Limit violations:\n\n");
    let rows: Vec<_> = violations.iter().map(violation_row).collect();
    table(
        out,
        &[
            "joint",
            "kind",
            "limit",
            "peak",
            "peak/limit",
            "samples",
            "duration [s]",
            "intervals",
            "first [s]",
            "first intervals [s]",
        ],
        &rows,
    );
}

/// One violation's row: its first three intervals, and how many more.
fn violation_row(v: &Violation) -> Vec<String> {
    let iv: Vec<String> = v
        .intervals
        .iter()
        .take(3)
        .map(|[a, b]| format!("[{}, {}]", num(*a), num(*b)))
        .collect();
    let more = if v.n_intervals > 3 {
        format!(" +{}", v.n_intervals - 3)
    } else {
        String::new()
    };
    vec![
        v.joint.clone(),
        format!("{:?}", v.kind).to_lowercase(),
        num(v.limit),
        num(v.peak),
        num(v.peak_ratio),
        v.samples.to_string(),
        num(v.duration_s),
        v.n_intervals.to_string(),
        num(v.first_s),
        format!("{}{more}", iv.join(" ")),
    ]
}

/// Each joint's peak use of its velocity, acceleration and torque limits.
fn peaks_table(out: &mut String, joints: &[String], peaks: &[Peak]) {
    out.push_str("Peak use of each limit (|value| / limit):\n\n");
    let kinds = ["velocity", "acceleration", "torque"];
    let mut rows = Vec::new();
    for j in joints {
        let mut row = vec![j.clone()];
        for k in kinds {
            row.push(
                peaks
                    .iter()
                    .find(|p| &p.joint == j && format!("{:?}", p.kind).to_lowercase() == k)
                    .map_or("-".into(), |p| {
                        format!("{} / {} = {}", num(p.peak), num(p.limit), num(p.share))
                    }),
            );
        }
        rows.push(row);
    }
    table(
        out,
        &[
            "joint",
            "velocity [rad/s]",
            "acceleration [rad/s^2]",
            "torque [N m]",
        ],
        &rows,
    );
}

/// The reference's rest-to-rest moves and their minimum times.
fn tf_table(out: &mut String, tf: &[TfRow]) {
    out.push_str("Rest-to-rest moves of the reference and their minimum times [s] (* marks the binding joint; - for a joint that does not move):\n\n");
    let rows: Vec<_> = tf
        .iter()
        .map(|t| {
            vec![
                t.move_index.to_string(),
                format!("{}{}", t.joint, if t.binding_joint { " *" } else { "" }),
                num(t.dq),
                num(t.tf_vel),
                num(t.tf_acc),
                t.binding.map_or_else(|| "-".into(), |b| b.to_string()),
                num(t.tf_min),
                num(t.tf_recorded),
                num(t.margin),
                num(t.tf_trapezoid),
                num(t.tf_quintic),
                opt(t.tf_jerk_limited),
                num(t.peak_qd_share),
                num(t.peak_qdd_share),
            ]
        })
        .collect();
    table(
        out,
        &[
            "move",
            "joint",
            "dq [rad]",
            "t_f,vel",
            "t_f,acc",
            "binding",
            "t_f,min",
            "recorded",
            "margin",
            "trapezoid",
            "quintic",
            "jerk-limited",
            "peak qd/qd_max",
            "peak qdd/qdd_max",
        ],
        &rows,
    );
}

/// The tool-space tracking error from the URDF chain, with its lag notes
/// (of the single axes).
fn tool_table(out: &mut String, r: &RunReport) {
    let tool = &r.analysis.tracking.tool;
    let frame = r
        .kinematics
        .as_ref()
        .map_or(String::new(), |k| format!(" of {} in {}", k.tip, k.root));
    let _ = writeln!(
        out,
        "Tool-space tracking error from the URDF chain{frame}, e = FK(q_d) - FK(q) [m; orientation: rad]:\n"
    );
    table(
        out,
        &STATS_HEAD,
        &tool
            .iter()
            .map(|s| stats_row(&s.axis, &s.stats))
            .collect::<Vec<_>>(),
    );
    lag_notes(
        out,
        tool.iter()
            .filter(|s| s.axis.len() == 1)
            .map(|s| (&s.axis, &s.stats)),
    );
}

/// The singularity proximity line: of the planar model, of the URDF chain,
/// or why there is none.
fn singularity_line(out: &mut String, singularity: Option<&SingularityReport>) {
    match singularity {
        Some(s) if s.source == "model" => {
            let _ = writeln!(out, "Singularity proximity: min |det J| = {} m^2 at t = {} s; min sigma(J) = {} at t = {} s; sigma(J) < {} for {} s (singular values on every {}sample).\n", num(s.min_manipulability), num(s.t_min_manipulability), num(s.min_sigma), num(s.t_min_sigma), num(s.sigma_threshold), num(s.time_below_threshold_s), nth(s.svd_every_samples));
        }
        Some(s) => {
            let _ = writeln!(out, "Singularity proximity (URDF chain, {} x n Jacobian): min manipulability = {} at t = {} s; min sigma(J) = {} at t = {} s; max condition number {}; sigma(J) < {} for {} s (singular values on every {}sample).\n", s.rows, num(s.min_manipulability), num(s.t_min_manipulability), num(s.min_sigma), num(s.t_min_sigma), s.max_condition.map_or("inf".into(), num), num(s.sigma_threshold), num(s.time_below_threshold_s), nth(s.svd_every_samples));
        }
        None => out.push_str("Singularity proximity: not computed (no planar 3-joint model and no URDF chain in the log; pass --model or --urdf).\n\n"),
    }
}

/// Where each limit kind came from, when any did.
fn limits_source_line(out: &mut String, src: &LimitsSource) {
    let sources: Vec<String> = [
        ("q_min", src.q_min),
        ("q_max", src.q_max),
        ("qd_max", src.qd_max),
        ("qdd_max", src.qdd_max),
        ("qddd_max", src.qddd_max),
        ("tau_max", src.tau_max),
    ]
    .iter()
    .filter_map(|(k, s)| s.map(|s| format!("{k} {}", format!("{s:?}").to_lowercase())))
    .collect();
    if !sources.is_empty() {
        let _ = writeln!(out, "Limits from: {}.\n", sources.join(", "));
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn nth_says_every_nth_sample() {
        assert_eq!(super::nth(1), "");
        assert_eq!(super::nth(10), "10th ");
        assert_eq!(super::nth(2), "2nd ");
        assert_eq!(super::nth(12), "12th ");
    }

    use super::num;

    #[test]
    fn four_significant_digits() {
        assert_eq!(num(2.59), "2.590");
        assert_eq!(num(0.012345), "0.01235");
        assert_eq!(num(1234.5), "1234");
        assert_eq!(num(1.2345e-5), "1.234e-5");
        assert_eq!(num(f64::NAN), "-");
        assert_eq!(num(-156.4), "-156.4");
    }
}
