//! `analyze` on pumalab recordings: the numbers it reads back from the MCAP
//! file equal those computed directly from the in-memory simulation of the
//! same scenario, and the t_f table reproduces proj1's bounds.

use std::sync::atomic::AtomicBool;

use puma_analyze::ingest::Log;
use puma_analyze::metrics::limits::LimitKind;
use puma_analyze::runlog::{analyze_log, AnalyzeOptions, RunReport};
use pumalab::record::{record_to_path, RecordOptions};
use pumalab::scenario::Scenario;

fn record(name: &str, sets: &[&str], dir: &std::path::Path) -> (Scenario, std::path::PathBuf) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let s = Scenario::load(name, &sets).unwrap();
    let path = dir.join(format!("{name}.mcap"));
    record_to_path(
        &s,
        &path,
        RecordOptions::default().start_time_ns(1_700_000_000_000_000_000),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    (s, path)
}

fn analyze(path: &std::path::Path) -> RunReport {
    let log = Log::open(path).unwrap();
    analyze_log(&log, &AnalyzeOptions::default()).unwrap().0
}

#[test]
fn joint_tracking_statistics_equal_the_in_memory_run() {
    let dir = tempfile::tempdir().unwrap();
    let (s, path) = record("proj1", &[], dir.path());
    let r = analyze(&path);
    let run = s.run();
    for j in 0..3 {
        let e: Vec<f64> = run.iter().map(|x| x.reference.q[j] - x.q[j]).collect();
        let n = e.len() as f64;
        let rms = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        let mean = e.iter().sum::<f64>() / n;
        let (imax, max) =
            e.iter().enumerate().fold(
                (0, 0.0f64),
                |b, (i, v)| if v.abs() > b.1 { (i, v.abs()) } else { b },
            );
        let st = &r.analysis.tracking.joint[j];
        assert_eq!(st.samples, run.len() as u64);
        assert!(
            (st.rms - rms).abs() <= 1e-12 * rms.max(1e-300),
            "joint {j}: {} vs {rms}",
            st.rms
        );
        assert!((st.mean - mean).abs() <= 1e-9 * rms);
        assert_eq!(st.max_abs, max);
        assert!((st.t_max_abs - run[imax].t).abs() < 1e-9);
        assert_eq!(st.r#final, *e.last().unwrap());
    }
    // The singularity measure along the run: min |det J| over the samples.
    let want = run
        .iter()
        .map(|x| {
            pumalab::kinematics::jacobian(&s.model, &x.q)
                .determinant()
                .abs()
        })
        .fold(f64::INFINITY, f64::min);
    let got = r.analysis.singularity.as_ref().unwrap().min_manipulability;
    assert!((got - want).abs() <= 1e-12 * want, "{got} vs {want}");
}

#[test]
fn proj1_tf_table_reproduces_the_reports_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let (_, path) = record("proj1", &[], dir.path());
    let r = analyze(&path);
    let rows: Vec<_> = r.analysis.tf.iter().filter(|t| t.move_index == 0).collect();
    assert_eq!(rows.len(), 3, "{:?}", r.analysis.tf);
    let q3 = rows.iter().find(|t| t.binding_joint).unwrap();
    assert_eq!(q3.joint, "q3");
    assert_eq!(
        q3.binding,
        Some(pumalab::trajectory::timing::Bound::Acceleration)
    );
    assert!((q3.tf_vel - 2.03).abs() < 0.005 && (q3.tf_acc - 2.47).abs() < 0.005);
    assert!((q3.dq + 1.061).abs() < 1e-12);
    // Recorded: 1.05 t_f,min, to one servo period.
    assert!(
        (q3.tf_recorded - 1.05 * q3.tf_min).abs() <= 1.001e-3,
        "{}",
        q3.tf_recorded
    );
    assert!((q3.margin - 0.05).abs() < 1e-3);
    // The reference's peak acceleration is 6 dq / t_f^2 = qdd_max / 1.05^2.
    assert!(
        (q3.peak_qdd_ref_share - 1.0 / 1.05f64.powi(2)).abs() < 1e-6,
        "{}",
        q3.peak_qdd_ref_share
    );
    assert!(q3.tf_trapezoid < q3.tf_min && q3.tf_quintic > q3.tf_min);
    let jl = q3.tf_jerk_limited.unwrap();
    assert!(jl > q3.tf_trapezoid, "{jl}");
}

#[test]
fn high_gains_violate_the_torque_limits_and_tuned_gains_do_not() {
    let dir = tempfile::tempdir().unwrap();
    let (s, path) = record("proj2_high", &["duration=2.0"], dir.path());
    let r = analyze(&path);
    let run = s.run();
    let lim = s.model.tau_max();
    let tau: Vec<_> = r
        .analysis
        .violations
        .iter()
        .filter(|v| v.kind == LimitKind::Torque)
        .collect();
    assert!(!tau.is_empty());
    for v in &tau {
        let j = s
            .model
            .joint_names()
            .iter()
            .position(|n| *n == v.joint)
            .unwrap();
        let over = run.iter().filter(|x| x.tau_cmd[j].abs() > lim[j]).count() as u64;
        assert_eq!(v.samples, over, "{}", v.joint);
        let peak =
            run.iter()
                .map(|x| x.tau_cmd[j])
                .fold(0.0f64, |a, b| if b.abs() > a.abs() { b } else { a });
        assert_eq!(v.peak, peak);
    }
    let (_, path) = record("proj2_tuned", &["duration=2.0"], dir.path());
    let r = analyze(&path);
    assert!(
        r.analysis
            .violations
            .iter()
            .all(|v| v.kind != LimitKind::Torque),
        "{:?}",
        r.analysis.violations
    );
    assert_eq!(r.analysis.tracking.operational.len(), 3);
}

#[test]
fn low_gains_lag_behind_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (_, low) = record("proj2_low", &[], dir.path());
    let (_, tuned) = record("proj2_tuned", &[], dir.path());
    let lag = |p: &std::path::Path| {
        analyze(p).analysis.tracking.operational[0]
            .stats
            .lag_s
            .unwrap()
    };
    let (l, t) = (lag(&low), lag(&tuned));
    assert!(l > 0.0 && l > 5.0 * t.abs(), "low {l} s, tuned {t} s");
}

/// Every built-in run: each joint's and axis's lag is either null with the
/// reason or finite within the search bound, and proj2_low's joint lags
/// are those the estimate gave before the search was bounded (issue 14).
#[test]
fn every_builtin_runs_lags_are_within_their_bound_or_null_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    for (name, _) in pumalab::scenario::BUILTIN_SCENARIOS {
        let (_, path) = record(name, &[], dir.path());
        let r = analyze(&path);
        let joints = r.analysis.tracking.joint.iter();
        let axes = r.analysis.tracking.operational.iter().map(|a| &a.stats);
        for s in joints.chain(axes) {
            let what = format!("{name} {}", s.name);
            match (s.lag_s, &s.lag_reason) {
                (Some(lag), None) => {
                    let bound = s.lag_bound_s.unwrap();
                    assert!(
                        lag.is_finite() && lag.abs() < bound,
                        "{what}: {lag} vs {bound}"
                    );
                    assert!(bound <= 1.0 && bound <= r.duration_s / 4.0 + 1e-3, "{what}");
                }
                (None, Some(why)) => assert!(!why.is_empty(), "{what}"),
                other => panic!("{what}: {other:?}"),
            }
        }
        if *name == "proj2_low" {
            let lags: Vec<f64> = r
                .analysis
                .tracking
                .joint
                .iter()
                .map(|s| s.lag_s.unwrap())
                .collect();
            for (got, before) in lags.iter().zip([0.051856, 0.008025, 0.037959]) {
                assert!((got - before).abs() < 5e-5, "{lags:?}");
            }
        }
    }
}
