//! `SWEEP.md`: what was swept and how to reproduce it, the best run (or
//! the one closest to the limits), the trade-off figure and one table row
//! per run, all from the sweep's [`Summary`].

use std::fmt::Write as _;

use super::table::{metric, text, Summary};
use crate::report::tables::num;
use crate::sweep;

/// SWEEP.md.
pub fn markdown(s: &Summary, figure: Option<&str>) -> String {
    let mut md = String::new();
    header(&mut md, s);
    best(&mut md, s);
    if let Some(f) = figure {
        let _ = writeln!(md, "## Trade-off\n\n![{f}]({f})\n\n*{} against the peak |commanded torque| / limit of each run; the line joins the Pareto front, greyed points violate a {} limit.*\n", s.objective_label(), s.limits_text());
    }
    runs(&mut md, s);
    md
}

/// The title, the runs' count and grid, the command that reproduces them,
/// the scenario and the rule that picks the best run.
fn header(md: &mut String, s: &Summary) {
    let diverged = s.rows.iter().filter(|r| r.report.is_none()).count();
    let sizes = s
        .grid
        .axes
        .iter()
        .map(|a| format!("{} {}", a.values.len(), a.name))
        .collect::<Vec<_>>()
        .join(" x ");
    let _ = writeln!(md, "# Sweep of {}\n", s.scenario);
    let _ = writeln!(md, "{} runs ({sizes}), recorded and analyzed by puma-analyze {}{}. Every number is computed from the recordings in `runs/` (the table of all of them: `sweep.parquet`, `sweep.csv`).\n", s.rows.len(), env!("CARGO_PKG_VERSION"), if diverged > 0 { format!("; {diverged} diverged") } else { String::new() });
    let _ = writeln!(md, "Reproduce with:\n\n```sh\n{}\n```\n", s.command_line());
    if let Some(rep) = s.rows.iter().find_map(|r| r.report.as_ref()) {
        let p = &rep.parameters;
        let get = |k: &str| p.get(k).map(String::as_str).unwrap_or("-");
        let _ = writeln!(
            md,
            "- scenario: {} ({}), controller {}, gains act on: {}",
            rep.name,
            get("scenario_source"),
            get("controller"),
            get("gain_space")
        );
        let _ = writeln!(
            md,
            "- duration {} s at {} Hz; torque limits tau_max = {} N m",
            get("duration_s"),
            get("servo_rate_hz"),
            get("limits.tau_max_nm")
        );
    }
    let _ = writeln!(
        md,
        "- fixed overrides: {}",
        if s.set.is_empty() {
            "none".into()
        } else {
            s.set
                .iter()
                .map(|o| format!("`{o}`"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    let _ = writeln!(
        md,
        "- best run: the lowest `{}` ({}) among the runs that violate no {} limit\n",
        s.objective,
        s.objective_label(),
        s.limits_text()
    );
}

/// "## Best": the best run's grid point, gains and metrics, or, when no run
/// stays within the limits, the one with the lowest peak torque share.
fn best(md: &mut String, s: &Summary) {
    let _ = writeln!(md, "## Best\n");
    let Some(i) = s.best else {
        let _ = writeln!(md, "No run stays within the {} limits.\n", s.limits_text());
        let closest = (0..s.rows.len())
            .filter(|&i| s.outcomes[i].peak_torque_share.is_finite())
            .min_by(|&a, &b| {
                s.outcomes[a]
                    .peak_torque_share
                    .total_cmp(&s.outcomes[b].peak_torque_share)
            });
        if let Some(i) = closest {
            let _ = writeln!(
                md,
                "The lowest peak torque share is run {}'s ({}): {}.\n",
                s.rows[i].run_name(),
                s.grid.label(i),
                num(s.outcomes[i].peak_torque_share)
            );
        }
        return;
    };
    let (r, m) = (&s.rows[i], &s.metrics[i]);
    let _ = writeln!(md, "**Run {}**: {}.\n", r.run_name(), s.grid.label(i));
    let _ = writeln!(md, "- gains: kp = {}, kv = {}", r.gains_kp, r.gains_kv);
    let _ = writeln!(
        md,
        "- {} = {}; max_abs_error = {}",
        s.objective,
        num(s.outcomes[i].objective),
        metric(m, "max_abs_error").map_or("-".into(), num)
    );
    let per_joint: Vec<String> = m
        .iter()
        .filter(|x| x.name.starts_with("peak_torque_share_q"))
        .map(|x| {
            format!(
                "{} {}",
                &x.name["peak_torque_share_".len()..],
                x.value.map_or("-".into(), num)
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "- peak |tau|/limit = {} (per joint: {})",
        num(s.outcomes[i].peak_torque_share),
        per_joint.join(", ")
    );
    let _ = writeln!(
        md,
        "- limits violated (any kind): {} (joint, limit) pairs, {} samples\n",
        metric(m, "violations").unwrap_or(0.0),
        metric(m, "violation_samples").unwrap_or(0.0)
    );
}

/// "## Runs": one row per run, its grid point, status and metrics, the
/// best run and the Pareto front marked.
fn runs(md: &mut String, s: &Summary) {
    let _ = writeln!(md, "## Runs\n");
    let samples_name: Vec<String> = s
        .limits
        .iter()
        .map(|k| format!("violation_samples_{}", sweep::kind_name(*k)))
        .collect();
    let mut head: Vec<String> = vec!["run".into()];
    head.extend(s.grid.axes.iter().map(|a| a.name.clone()));
    head.extend(
        [
            "status",
            &s.objective,
            "max_abs_error",
            "peak_torque_share",
            "violations",
            &format!("samples outside {} limits", s.limits_text()),
            "",
        ]
        .map(String::from),
    );
    let _ = writeln!(
        md,
        "| {} |\n|{}|",
        head.join(" | "),
        head.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for (i, r) in s.rows.iter().enumerate() {
        let m = &s.metrics[i];
        let mut cells = vec![r.run_name()];
        cells.extend(s.grid.point(i).into_iter().map(text));
        let outside: f64 = samples_name.iter().filter_map(|n| metric(m, n)).sum();
        let mark = if s.best == Some(i) {
            "**best**"
        } else if s.pareto.contains(&i) {
            "front"
        } else {
            ""
        };
        cells.extend([
            r.status.clone(),
            num(s.outcomes[i].objective),
            metric(m, "max_abs_error").map_or("-".into(), num),
            num(s.outcomes[i].peak_torque_share),
            metric(m, "violations").map_or("-".into(), |v| v.to_string()),
            if r.report.is_some() {
                outside.to_string()
            } else {
                "-".into()
            },
            mark.into(),
        ]);
        let _ = writeln!(
            md,
            "| {} |",
            cells
                .iter()
                .map(|c| c.replace('|', "/"))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }
    md.push('\n');
}
