//! The report's figures of synthetic runs, checked on their specs
//! ([`plan_run_figures`]: legends, limit lines, captions, sizes) and, for
//! the sizes, on the PNGs: a bag's figures draw the limits the analysis
//! resolved and name its joints, say nothing of an unknown controller, and
//! keep readable panels for six and seven joints; pumalab's runs (joints
//! `q1`..`q3`) keep their legends and sizes.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use super::{plan_run_figures, run_figures, FigureSpec, Planned};
use crate::figures::{plot_height, Figure, MIN_PLOT_HEIGHT};
use crate::metrics::Limits;
use crate::series::{RunData, Signal};

const UR: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];

/// A run of `names` over 3 s at 100 Hz: q, q_d, qd, qd_d, e_q, tau per joint.
fn run_of(name: &str, names: &[&str], limits: Limits) -> RunData {
    let t: Vec<f64> = (0..=300).map(|i| f64::from(i) * 0.01).collect();
    let mut signals = BTreeMap::new();
    for k in 1..=names.len() {
        let w = 1.0 + 0.3 * k as f64;
        let sig = |f: &dyn Fn(f64) -> f64| Signal {
            t: t.clone(),
            y: t.iter().map(|&x| f(x)).collect(),
        };
        signals.insert(format!("q{k}"), sig(&|x| (w * x).sin()));
        signals.insert(format!("q_d{k}"), sig(&|x| (w * x).sin() + 0.01));
        signals.insert(format!("qd{k}"), sig(&|x| w * (w * x).cos()));
        signals.insert(format!("qd_d{k}"), sig(&|x| w * (w * x).cos()));
        signals.insert(format!("e_q{k}"), sig(&|x| 0.01 * (3.0 * x).sin()));
        signals.insert(format!("tau{k}"), sig(&|x| 10.0 * (w * x).sin()));
    }
    RunData {
        name: name.into(),
        joints: names.iter().map(|s| s.to_string()).collect(),
        limits,
        signals,
        duration_s: 3.0,
        ..RunData::default()
    }
}

fn lines<'a>(plan: &'a [Planned], kind: &str) -> &'a Figure {
    let p = plan
        .iter()
        .find(|p| p.file.ends_with(&format!("_{kind}.png")))
        .unwrap_or_else(|| panic!("no {kind} figure in {:?}", files(plan)));
    match &p.spec {
        FigureSpec::Lines(f) => f,
        FigureSpec::Xy(_) => panic!("{kind} is an x-y plot"),
    }
}

fn files(plan: &[Planned]) -> Vec<&str> {
    plan.iter().map(|p| p.file.as_str()).collect()
}

fn ys(h: &[crate::figures::HLine]) -> Vec<f64> {
    h.iter().map(|l| l.y).collect()
}

#[test]
fn a_bags_figures_draw_the_resolved_limits_and_name_its_joints() {
    let tau = vec![150.0, 150.0, 150.0, 28.0, 28.0, 28.0];
    let run = run_of(
        "ur5e_bag",
        &UR,
        Limits {
            qd_max: Some(vec![PI; 6]),
            tau_max: Some(tau.clone()),
            ..Limits::default()
        },
    );
    let plan = plan_run_figures(&run, None).unwrap();
    let va = lines(&plan, "velocity_acceleration");
    let vel = &va.panels[0];
    assert_eq!(ys(&vel.hlines), [PI, -PI]);
    assert_eq!(vel.hlines[0].label, "qd_max = ±3.142 rad/s");
    let labels: Vec<&str> = vel.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(labels[0], "qdot(shoulder_pan_joint)");
    assert_eq!(labels[1], "qdot_d(shoulder_pan_joint)");
    assert_eq!(labels[11], "qdot_d(wrist_3_joint)");
    assert!(!labels.iter().any(|l| l.contains("qdot1")), "{labels:?}");
    let torques = lines(&plan, "torques");
    for (j, p) in torques.panels.iter().enumerate() {
        assert_eq!(ys(&p.hlines), [tau[j], -tau[j]], "joint {j}");
        assert_eq!(p.series[0].label, format!("effort({}) (measured)", UR[j]));
    }
    let angles = lines(&plan, "joint_angles");
    assert_eq!(
        angles.panels[2].series[0].label,
        "q_d(elbow_joint) (reference)"
    );
    assert_eq!(angles.panels[2].y_label, "q [rad]");
    // Nothing is known of the controller: nothing is said.
    for p in &plan {
        assert!(!p.caption.contains("controller"), "{}", p.caption);
        assert!(!p.caption.contains(". ."), "{}", p.caption);
        assert!(p.caption.ends_with('.'), "{}", p.caption);
    }
}

#[test]
fn limits_that_differ_per_joint_are_drawn_per_value_naming_their_joints() {
    let run = run_of(
        "ur5e_bag",
        &UR,
        Limits {
            qd_max: Some(vec![PI, PI, PI, 2.0 * PI, 2.0 * PI, f64::INFINITY]),
            ..Limits::default()
        },
    );
    let plan = plan_run_figures(&run, None).unwrap();
    let vel = &lines(&plan, "velocity_acceleration").panels[0];
    assert_eq!(ys(&vel.hlines), [PI, -PI, 2.0 * PI, -2.0 * PI]);
    assert_eq!(
        vel.hlines[0].label,
        "qd_max of shoulder_pan_joint, shoulder_lift_joint, elbow_joint = ±3.142 rad/s"
    );
    assert_eq!(
        vel.hlines[2].label,
        "qd_max of wrist_1_joint, wrist_2_joint = ±6.283 rad/s"
    );
}

#[test]
fn six_and_seven_joint_figures_grow_to_keep_each_panel_readable() {
    let panda: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    let panda: Vec<&str> = panda.iter().map(String::as_str).collect();
    // PUMA_FIGURE_SAMPLES=DIR keeps the PNGs for a look.
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("PUMA_FIGURE_SAMPLES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&dir).unwrap();
    let mut heights = Vec::new();
    for (name, names) in [("ur5e_bag", &UR[..]), ("panda_bag", &panda[..])] {
        let run = run_of(name, names, Limits::default());
        let plan = plan_run_figures(&run, None).unwrap();
        for kind in ["joint_error", "joint_angles", "torques"] {
            let fig = lines(&plan, kind);
            assert_eq!(fig.panels.len(), names.len());
            let h = plot_height(fig);
            assert!(
                h >= MIN_PLOT_HEIGHT,
                "{name} {kind}: plots {h} px high in {} px",
                fig.height
            );
        }
        let fig = lines(&plan, "joint_error");
        assert!(fig.height > 1000, "{name}: {}", fig.height);
        heights.push(fig.height);
        // The PNG has the spec's size.
        let done = run_figures(&run, None, &dir, &run.name).unwrap();
        let png = done
            .iter()
            .find(|r| r.file.ends_with("_joint_error.png"))
            .unwrap();
        let file = std::fs::File::open(dir.join(&png.file)).unwrap();
        let info = png::Decoder::new(file).read_info().unwrap();
        assert_eq!(
            (info.info().width, info.info().height),
            (1600, fig.height),
            "{}",
            png.file
        );
    }
    assert!(heights[1] > heights[0], "{heights:?}");
}

#[test]
fn pumalab_runs_keep_their_legends_sizes_and_controller_line() {
    let mut run = run_of(
        "proj1",
        &["q1", "q2", "q3"],
        Limits {
            qd_max: Some(vec![PI / 4.0; 3]),
            ..Limits::default()
        },
    );
    run.parameters
        .insert("controller".into(), "pd_gravity".into());
    run.parameters
        .insert("gains.kp".into(), "[100.0, 100.0, 100.0]".into());
    run.parameters
        .insert("gains.kv".into(), "[20.0, 20.0, 20.0]".into());
    let plan = plan_run_figures(&run, None).unwrap();
    let va = lines(&plan, "velocity_acceleration");
    assert_eq!(va.height, 1000);
    let labels: Vec<&str> = va.panels[0]
        .series
        .iter()
        .map(|s| s.label.as_str())
        .collect();
    assert_eq!(&labels[..2], ["qdot1", "qdot1_d"]);
    assert_eq!(va.panels[0].hlines[0].label, "qd_max = ±0.7854 rad/s");
    let angles = lines(&plan, "joint_angles");
    assert_eq!(angles.height, 1000);
    assert_eq!(angles.panels[0].series[0].label, "q1_d (reference)");
    assert_eq!(angles.panels[0].y_label, "q1 [rad]");
    let err = lines(&plan, "joint_error");
    assert_eq!(err.panels[1].title, "joint 2 (q2): e_q2 = q2_d - q2");
    assert!(
        plan.iter().all(|p| p
            .caption
            .ends_with(" proj1: pd_gravity controller, kp1 = 100, kp2 = 100, kp3 = 100, kv1 = 20, kv2 = 20, kv3 = 20.")),
        "{:?}",
        plan.iter().map(|p| &p.caption).collect::<Vec<_>>()
    );
}
