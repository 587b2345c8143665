//! Kinematics of any arm from its URDF (`puma_analyze::chain`), checked
//! against Robotics Toolbox for Python and numpy: a UR5e (published
//! standard DH) and a Franka Panda (Franka's modified DH, flange d = 0.107)
//! written as URDF here; FK, the base-frame Jacobian, manipulability and
//! sigma_min at 100 random configurations equal RTB's to 1e-9, and the known
//! singular configurations are singular. A bag written by rosbags with
//! `/robot_description`, `/joint_states` and a controller state: `analyze
//! --json`'s tool-space error equals numpy's FK, its limits come from the
//! URDF and say so, and `figures` draws the chain's figures. Bad
//! descriptions cost the chain, not the joint analysis. A pumalab run: the
//! singularity numbers of the model and of its URDF chain agree.

#[path = "../../tests/support/python.rs"]
mod python;

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;

use puma_analyze::chain::{urdf, Chain};
use puma_analyze::ingest::Log;
use puma_analyze::runlog::{analyze_log, AnalyzeOptions};
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

const UR_NAMES: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];
const UR_D: [f64; 6] = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
const UR_A: [f64; 6] = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];
const UR_ALPHA: [f64; 6] = [PI / 2.0, 0.0, 0.0, PI / 2.0, -PI / 2.0, 0.0];
const PANDA_A: [f64; 7] = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
const PANDA_D: [f64; 7] = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
const PANDA_ALPHA: [f64; 7] = [
    0.0,
    -PI / 2.0,
    PI / 2.0,
    PI / 2.0,
    -PI / 2.0,
    PI / 2.0,
    PI / 2.0,
];

/// `<limit>` of joint i: (lower, upper, velocity, effort).
type LimitOf<'a> = &'a dyn Fn(usize) -> (f64, f64, f64, f64);

/// A URDF of revolute joints `names` with origins `origins` (xyz, rpy)
/// and a fixed `tool0` joint at `tail`.
fn urdf_of(
    robot: &str,
    names: &[String],
    origins: &[([f64; 3], [f64; 3])],
    tail: ([f64; 3], [f64; 3]),
    limit: LimitOf,
) -> String {
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"{robot}\">\n  <link name=\"base_link\"/>\n"
    );
    let o = |(x, r): ([f64; 3], [f64; 3])| {
        format!(
            "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
            x[0], x[1], x[2], r[0], r[1], r[2]
        )
    };
    let mut parent = "base_link".to_string();
    for (i, name) in names.iter().enumerate() {
        let child = format!("link{}", i + 1);
        let (lo, hi, v, e) = limit(i);
        let _ = writeln!(s, "  <link name=\"{child}\"/>\n  <joint name=\"{name}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{child}\"/>{}<axis xyz=\"0 0 1\"/><limit lower=\"{lo}\" upper=\"{hi}\" velocity=\"{v}\" effort=\"{e}\"/></joint>", o(origins[i]));
        parent = child;
    }
    let _ = writeln!(s, "  <link name=\"tool0\"/>\n  <joint name=\"tool0_joint\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tool0\"/>{}</joint>\n</robot>", o(tail));
    s
}

fn ur_limit(i: usize) -> (f64, f64, f64, f64) {
    (
        -2.0 * PI,
        2.0 * PI,
        if i < 3 { PI } else { 2.0 * PI },
        if i < 3 { 150.0 } else { 28.0 },
    )
}

/// The UR5e from standard DH: joint i's origin is row i-1's
/// Tz(d) Tx(a) Rx(alpha) (identity for joint 1), the tail row 6's.
fn ur5e_urdf(limit: LimitOf) -> String {
    let row = |i: usize| ([UR_A[i], 0.0, UR_D[i]], [UR_ALPHA[i], 0.0, 0.0]);
    let mut origins = vec![([0.0; 3], [0.0; 3])];
    origins.extend((0..5).map(row));
    let names: Vec<String> = UR_NAMES.iter().map(|s| s.to_string()).collect();
    urdf_of("ur5e", &names, &origins, row(5), limit)
}

/// The Panda from modified DH: joint i's origin is Rx(alpha_i) Tx(a_i) Tz(d_i), the flange Tz(0.107).
fn panda_urdf() -> String {
    let origins: Vec<_> = (0..7)
        .map(|i| {
            let (s, c) = PANDA_ALPHA[i].sin_cos();
            (
                [PANDA_A[i], -PANDA_D[i] * s, PANDA_D[i] * c],
                [PANDA_ALPHA[i], 0.0, 0.0],
            )
        })
        .collect();
    let names: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    urdf_of(
        "panda",
        &names,
        &origins,
        ([0.0, 0.0, 0.107], [0.0; 3]),
        &|_| (-2.8, 2.8, 2.1, 87.0),
    )
}

fn chain_of(text: &str, names: &[String]) -> Chain {
    let u = urdf::parse(text).unwrap();
    let (c, warnings) = Chain::build(&u, names, None).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(c.tip, "tool0");
    c
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Configurations of the UR5e where it is singular: the wrist (q5 = 0) and
/// the stretched elbow (q3 = 0).
const UR_SINGULAR: [[f64; 6]; 2] = [
    [0.4, -1.1, 1.3, -0.7, 0.0, 0.9],
    [0.4, -1.1, 0.0, -0.7, 1.2, 0.9],
];

#[test]
fn ur5e_and_panda_fk_jacobian_and_manipulability_equal_robotics_toolbox() {
    if !python::ready(&["roboticstoolbox", "numpy"]) {
        return;
    }
    let singular = serde_json::to_string(&UR_SINGULAR).unwrap();
    let out = python::command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/any_arm_rtb.py"
        ))
        .args(["7", "100", &singular])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let ur_names: Vec<String> = UR_NAMES.iter().map(|s| s.to_string()).collect();
    let panda_names: Vec<String> = (1..=7).map(|i| format!("panda_joint{i}")).collect();
    let ur = chain_of(&ur5e_urdf(&ur_limit), &ur_names);
    let panda = chain_of(&panda_urdf(), &panda_names);
    assert!(ur.plane.is_none() && panda.plane.is_none());
    for (key, chain, count) in [
        ("ur5e", &ur, 100),
        ("panda", &panda, 100),
        ("ur5e_singular", &ur, 2),
    ] {
        let arm = &v[key];
        let qs = arm["q"].as_array().unwrap();
        assert_eq!(qs.len(), count);
        for (k, q) in qs.iter().enumerate() {
            let q = nums(q);
            let t = chain.fk(&q).to_homogeneous();
            let t_rtb = nums(&arm["T"][k]);
            for r in 0..4 {
                for c in 0..4 {
                    let d = (t[(r, c)] - t_rtb[4 * r + c]).abs();
                    assert!(
                        d < 1e-9,
                        "{key} #{k}: T[{r}][{c}] {} vs RTB {}",
                        t[(r, c)],
                        t_rtb[4 * r + c]
                    );
                }
            }
            let j = chain.jacobian(&q);
            let j_rtb = nums(&arm["J"][k]);
            let n = q.len();
            for r in 0..6 {
                for c in 0..n {
                    assert!(
                        (j[(r, c)] - j_rtb[n * r + c]).abs() < 1e-9,
                        "{key} #{k}: J[{r}][{c}]"
                    );
                }
            }
            let m = chain.measures(&q);
            let m_rtb = arm["manipulability"][k].as_f64().unwrap();
            assert!(
                (m.manipulability - m_rtb).abs() < 1e-9,
                "{key} #{k}: manipulability {} vs RTB {m_rtb}",
                m.manipulability
            );
            let s_rtb = arm["sigma_min"][k].as_f64().unwrap();
            assert!(
                (m.sigma_min - s_rtb).abs() < 1e-9,
                "{key} #{k}: sigma_min {} vs {s_rtb}",
                m.sigma_min
            );
        }
    }
}

#[test]
fn ur5e_wrist_and_elbow_singularities_are_singular() {
    let names: Vec<String> = UR_NAMES.iter().map(|s| s.to_string()).collect();
    let ur = chain_of(&ur5e_urdf(&ur_limit), &names);
    for q in UR_SINGULAR {
        let m = ur.measures(&q);
        assert!(
            m.sigma_min < 1e-9 && m.manipulability < 1e-9,
            "{q:?}: {m:?}"
        );
        assert!(m.condition.is_infinite());
    }
    let m = ur.measures(&[0.4, -1.1, 1.3, -0.7, 1.2, 0.9]);
    assert!(m.sigma_min > 1e-3 && m.manipulability > 1e-4, "{m:?}");
}

#[test]
fn chains_refuse_what_they_cannot_follow_naming_the_joint_or_link() {
    let names: Vec<String> = UR_NAMES.iter().map(|s| s.to_string()).collect();
    let text = ur5e_urdf(&ur_limit);
    let u = urdf::parse(&text).unwrap();
    let mut other = names.clone();
    other[2] = "knee".into();
    let e = Chain::build(&u, &other, None).unwrap_err();
    assert!(e.contains("knee") && e.contains("not in the URDF"), "{e}");
    let mimic = text.replace(
        "<axis xyz=\"0 0 1\"/><limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" velocity=\"3.141592653589793\" effort=\"150\"/></joint>\n  <link name=\"link3\"/>",
        "<axis xyz=\"0 0 1\"/><mimic joint=\"shoulder_pan_joint\"/></joint>\n  <link name=\"link3\"/>",
    );
    assert_ne!(mimic, text);
    let e = Chain::build(&urdf::parse(&mimic).unwrap(), &names, None).unwrap_err();
    assert!(
        e.contains("shoulder_lift_joint") && e.contains("mimic"),
        "{e}"
    );
    // A branch: a second arm hanging off link2; its joint analyzed too.
    let branch = text.replace(
        "</robot>",
        "<link name=\"side\"/><joint name=\"side_joint\" type=\"revolute\"><parent link=\"link2\"/><child link=\"side\"/><axis xyz=\"0 0 1\"/></joint></robot>",
    );
    let mut with_side = names.clone();
    with_side.push("side_joint".into());
    let e = Chain::build(&urdf::parse(&branch).unwrap(), &with_side, None).unwrap_err();
    assert!(e.contains("branch"), "{e}");
    // The same URDF without the side joint analyzed: the chain goes to tool0.
    let (c, _) = Chain::build(&urdf::parse(&branch).unwrap(), &names, None).unwrap();
    assert_eq!(c.tip, "tool0");
    let e = Chain::build(&u, &names, Some("nowhere")).unwrap_err();
    assert!(e.contains("nowhere"), "{e}");
}

/// Runs the binary; (exit code, stdout JSON or Null, stderr).
fn run(args: &[&str]) -> (i32, Value, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    let v = serde_json::from_slice(&out.stdout).unwrap_or(Value::Null);
    (
        out.status.code().unwrap_or(-1),
        v,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A bag with `description` (or N bytes of it) on /robot_description; the script's JSON.
fn bag(dir: &Path, name: &str, description: &str, n_bytes: Option<usize>) -> (PathBuf, Value) {
    let desc = dir.join(format!("{name}.urdf"));
    std::fs::write(&desc, description).unwrap();
    let out_dir = dir.join(name);
    let mut cmd = python::command();
    cmd.arg(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/py/any_arm_bag.py"
    ))
    .arg(&out_dir)
    .arg(&desc);
    if let Some(n) = n_bytes {
        cmd.arg(n.to_string());
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (out_dir, serde_json::from_slice(&out.stdout).unwrap())
}

#[test]
fn a_ur5e_bag_gets_tool_space_error_limits_and_figures_from_its_urdf() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (path, expect) = bag(dir.path(), "ur5e", &ur5e_urdf(&ur_limit), None);
    let (code, v, err) = run(&["analyze", "--json", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let tool = v["tracking"]["tool"].as_array().expect("tracking.tool");
    let axes: Vec<&str> = tool.iter().map(|t| t["axis"].as_str().unwrap()).collect();
    assert_eq!(axes, ["x", "y", "z", "position", "orientation"]);
    for t in tool {
        let axis = t["axis"].as_str().unwrap();
        let e = &expect["tool"][axis];
        assert_eq!(t["samples"], e["samples"], "{axis}");
        for k in ["rms", "mean", "std", "max_abs", "final"] {
            let (got, want) = (t[k].as_f64().unwrap(), e[k].as_f64().unwrap());
            assert!(
                (got - want).abs() < 1e-9,
                "{axis} {k}: {got} vs numpy {want}"
            );
        }
    }
    assert!(expect["tool"]["position"]["rms"].as_f64().unwrap() > 1e-3);
    for k in ["q_min", "q_max", "qd_max", "tau_max"] {
        assert_eq!(v["limits_source"][k], "urdf", "{k}");
    }
    assert_eq!(v["limits_source"]["qdd_max"], Value::Null);
    assert_eq!(
        nums(&v["limits"]["qd_max"]),
        (0..6).map(|i| ur_limit(i).2).collect::<Vec<_>>()
    );
    assert_eq!(
        nums(&v["limits"]["tau_max"]),
        (0..6).map(|i| ur_limit(i).3).collect::<Vec<_>>()
    );
    assert_eq!(v["kinematics"]["tip"], "tool0");
    assert_eq!(v["kinematics"]["root"], "base_link");
    let s = &v["singularity"];
    assert_eq!(s["source"], "urdf");
    assert_eq!(s["rows"], 6);
    assert_eq!(s["svd_every_samples"], 10, "the resolution is stated");
    assert!(
        s["min_sigma"].as_f64().unwrap() > 0.0
            && s["time_below_threshold_s"].as_f64().unwrap() == 0.0
    );
    // A threshold above every sigma_min: the whole run (3 s) is below it.
    let (_, v, _) = run(&[
        "analyze",
        "--json",
        "--sigma-min",
        "100",
        path.to_str().unwrap(),
    ]);
    let below = v["singularity"]["time_below_threshold_s"].as_f64().unwrap();
    assert!((below - 3.0).abs() < 0.1 + 1e-9, "{below}");
    // A flag beats the URDF, and says so.
    let (_, v, _) = run(&["analyze", "--json", "--qd-max", "1", path.to_str().unwrap()]);
    assert_eq!(v["limits_source"]["qd_max"], "flag");
    assert_eq!(v["limits_source"]["tau_max"], "urdf");
    // The text output has the table.
    let out = Command::new(BIN)
        .args(["analyze", path.to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Tool-space tracking error from the URDF chain of tool0 in base_link"),
        "{text}"
    );
    assert!(text.contains("Limits from: q_min urdf"), "{text}");
    assert!(
        text.contains("for 0 s (singular values on every 10th sample)"),
        "{text}"
    );
    let figs = dir.path().join("figs");
    let (code, v, err) = run(&[
        "figures",
        "--json",
        "-o",
        figs.to_str().unwrap(),
        path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let files: Vec<&str> = v["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["file"].as_str().unwrap())
        .collect();
    for kind in ["singularity", "tool_path_xy", "tool_path_xz"] {
        let f = format!("ur5e_{kind}.png");
        assert!(files.contains(&f.as_str()), "{f} not in {files:?}");
        let bytes = std::fs::read(figs.join(&f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5000, "{f}");
    }
}

#[test]
fn bad_descriptions_cost_the_chain_not_the_joint_analysis() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let good = ur5e_urdf(&ur_limit);
    let cycle = "<robot name=\"c\"><link name=\"a\"/><link name=\"b\"/>\
        <joint name=\"shoulder_pan_joint\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/></joint>\
        <joint name=\"back\" type=\"fixed\"><parent link=\"b\"/><child link=\"a\"/></joint></robot>"
        .to_string();
    let entities = "<?xml version=\"1.0\"?><!DOCTYPE robot [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;\"><!ENTITY c \"&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;\">]><robot name=\"&c;\"/>".to_string();
    // (name, description, or its size in bytes; exit status, words of the warning)
    type Case<'a> = (&'a str, String, Option<usize>, i32, &'a [&'a str]);
    let cases: [Case; 6] = [
        (
            "malformed",
            good[..good.len() / 2].to_string(),
            None,
            4,
            &["/robot_description", "not well-formed"],
        ),
        (
            "no_joints",
            good.replace("wrist_2_joint", "wrist_two"),
            None,
            0,
            &["wrist_2_joint", "not in the URDF"],
        ),
        (
            "zero_limit",
            good.replacen("velocity=\"3.141592653589793\"", "velocity=\"0\"", 1),
            None,
            0,
            &[
                "joint shoulder_pan_joint",
                "velocity limit 0 is not positive",
            ],
        ),
        ("cycle", cycle, None, 0, &["cycle", "link"]),
        (
            "entities",
            entities,
            None,
            4,
            &["/robot_description", "DTD"],
        ),
        (
            "big",
            String::new(),
            Some(200 << 20),
            4,
            &["/robot_description", "more than the 16777216"],
        ),
    ];
    for (name, text, n_bytes, want_code, words) in cases {
        let (path, _) = bag(dir.path(), name, &text, n_bytes);
        let t0 = std::time::Instant::now();
        let (code, v, err) = run(&["analyze", "--json", path.to_str().unwrap()]);
        let took = t0.elapsed();
        assert_eq!(code, want_code, "{name}: {err}");
        let warnings: Vec<&str> = v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|w| w.as_str())
            .collect();
        assert!(
            warnings.iter().any(|w| words.iter().all(|x| w.contains(x))),
            "{name}: no warning with {words:?} in {warnings:?}"
        );
        assert_eq!(
            v["tracking"]["joint"].as_array().unwrap().len(),
            6,
            "{name}"
        );
        if name == "zero_limit" {
            let qd = &v["limits"]["qd_max"];
            assert_eq!(qd[0], Value::Null, "the zero limit is not used: {qd}");
            assert_eq!(qd[1].as_f64(), Some(PI));
        }
        if name == "big" {
            assert!(took.as_secs() < 30, "{took:?}");
            let _ = std::fs::remove_dir_all(&path);
        }
    }
    // A --urdf file over the limit is an error naming it, before it is read.
    let big = dir.path().join("big.urdf");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(200 << 20).unwrap();
    let (path, _) = bag(dir.path(), "flag", &good, None);
    let (code, _, err) = run(&[
        "analyze",
        "--urdf",
        big.to_str().unwrap(),
        path.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("big.urdf") && err.contains("more than"),
        "{err}"
    );
}

#[test]
fn a_pumalab_run_has_the_same_singularity_numbers_from_its_model_and_its_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let s = pumalab::scenario::Scenario::load("proj2_tuned", &[]).unwrap();
    let path = dir.path().join("run.mcap");
    pumalab::record::record_to_path(
        &s,
        &path,
        pumalab::record::RecordOptions::default(),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    let urdf_path = dir.path().join("puma.urdf");
    std::fs::write(&urdf_path, pumalab::urdf::to_urdf(&s.model)).unwrap();
    let log = Log::open(&path).unwrap();
    let (model_run, _) = analyze_log(&log, &AnalyzeOptions::default()).unwrap();
    let opts = AnalyzeOptions {
        urdf: Some(urdf_path),
        ..AnalyzeOptions::default()
    };
    let (chain_run, _) = analyze_log(&log, &opts).unwrap();
    let (a, b) = (
        model_run.analysis.singularity.as_ref().unwrap(),
        chain_run.analysis.singularity.as_ref().unwrap(),
    );
    assert_eq!((a.source.as_str(), b.source.as_str()), ("model", "urdf"));
    assert_eq!(b.rows, 3, "pumalab's chain is planar");
    assert_eq!(chain_run.kinematics.as_ref().unwrap().tip, "tool0");
    for (what, x, y) in [
        (
            "min manipulability",
            a.min_manipulability,
            b.min_manipulability,
        ),
        ("t at it", a.t_min_manipulability, b.t_min_manipulability),
        ("min sigma", a.min_sigma, b.min_sigma),
        ("t at it", a.t_min_sigma, b.t_min_sigma),
        (
            "time below",
            a.time_below_threshold_s,
            b.time_below_threshold_s,
        ),
    ] {
        assert!((x - y).abs() < 1e-9, "{what}: model {x} vs URDF chain {y}");
    }
    assert!(a.min_manipulability > 0.0 && a.min_sigma > 0.0);
    // The run has pose topics: no tool-space error from FK.
    assert!(chain_run.analysis.tracking.tool.is_empty());
    assert!(!chain_run.analysis.tracking.operational.is_empty());
}

/// The figures' spec of kind `kind` (time-series panels).
fn planned_lines<'a>(
    plan: &'a [puma_analyze::report::figures::Planned],
    kind: &str,
) -> &'a puma_analyze::figures::Figure {
    use puma_analyze::report::figures::FigureSpec;
    let p = plan
        .iter()
        .find(|p| p.file.ends_with(&format!("_{kind}.png")))
        .unwrap_or_else(|| panic!("no {kind} figure"));
    match &p.spec {
        FigureSpec::Lines(f) => f,
        FigureSpec::Xy(_) => panic!("{kind} is an x-y plot"),
    }
}

#[test]
fn a_ur5e_bags_figures_draw_the_limits_analyze_resolved_with_its_joint_names() {
    use puma_analyze::figures::{plot_height, MIN_PLOT_HEIGHT};
    use puma_analyze::report::figures::plan_run_figures;
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = bag(dir.path(), "ur5e", &ur5e_urdf(&ur_limit), None);
    let log = Log::open(&path).unwrap();
    let with_series = |o: AnalyzeOptions| AnalyzeOptions {
        series_columns: Some(1500),
        ..o
    };
    let (report, run) = analyze_log(&log, &with_series(AnalyzeOptions::default())).unwrap();
    let run = run.unwrap();
    assert_eq!(
        run.limits, report.limits,
        "the figures' limits are analyze's"
    );
    let plan = plan_run_figures(&run, Some(&report.analysis)).unwrap();
    // URDF velocity limits: pi for the first three joints, 2 pi for the wrist.
    let vel = &planned_lines(&plan, "velocity_acceleration").panels[0];
    let ys: Vec<f64> = vel.hlines.iter().map(|h| h.y).collect();
    assert_eq!(ys, [PI, -PI, 2.0 * PI, -2.0 * PI]);
    assert!(
        vel.hlines[0].label.contains("elbow_joint"),
        "{:?}",
        vel.hlines
    );
    let labels: Vec<&str> = vel.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(
        labels,
        UR_NAMES
            .iter()
            .flat_map(|n| [format!("qdot({n})"), format!("qdot_d({n})")])
            .collect::<Vec<_>>()
    );
    for (j, p) in planned_lines(&plan, "torques").panels.iter().enumerate() {
        assert_eq!(p.hlines[0].y, ur_limit(j).3, "{}", p.title);
        assert_eq!(
            p.series[0].label,
            format!("tau_cmd({}) (commanded)", UR_NAMES[j])
        );
    }
    let err = planned_lines(&plan, "joint_error");
    assert!(plot_height(err) >= MIN_PLOT_HEIGHT && err.height > 1000);
    for p in &plan {
        assert!(!p.caption.contains("unknown"), "{}", p.caption);
    }
    // A flag beats the URDF in the figures too; --joints names the legends.
    let opts = with_series(AnalyzeOptions {
        joints: Some(vec!["elbow_joint".into(), "wrist_1_joint".into()]),
        limits: puma_analyze::metrics::Limits {
            qd_max: Some(vec![1.0]),
            ..Default::default()
        },
        ..AnalyzeOptions::default()
    });
    let (report, run) = analyze_log(&log, &opts).unwrap();
    assert_eq!(
        report.limits_source.qd_max,
        Some(puma_analyze::runlog::LimitSource::Flag)
    );
    let plan = plan_run_figures(&run.unwrap(), Some(&report.analysis)).unwrap();
    let vel = &planned_lines(&plan, "velocity_acceleration").panels[0];
    let ys: Vec<f64> = vel.hlines.iter().map(|h| h.y).collect();
    assert_eq!(ys, [1.0, -1.0]);
    let labels: Vec<&str> = vel.series.iter().map(|s| s.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "qdot(elbow_joint)",
            "qdot_d(elbow_joint)",
            "qdot(wrist_1_joint)",
            "qdot_d(wrist_1_joint)"
        ]
    );
    let torques = planned_lines(&plan, "torques");
    assert_eq!(torques.panels[1].hlines[0].y, ur_limit(3).3);
}

#[test]
fn the_fleet_tables_any_arm_columns_are_analyze_jsons_values() {
    use polars::prelude::{AnyValue, DataType};
    use polars_io::prelude::{ParquetReader, SerReader};
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let runs = dir.path().join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    bag(&runs, "ur5e", &ur5e_urdf(&ur_limit), None);
    let s = pumalab::scenario::Scenario::load("proj1", &[]).unwrap();
    pumalab::record::record_to_path(
        &s,
        &runs.join("proj1.mcap"),
        pumalab::record::RecordOptions::default(),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    let table = dir.path().join("runs.parquet");
    let (code, v, err) = run(&[
        "analyze",
        "--json",
        "--sigma-min",
        "0.2",
        "--qdd-max",
        "5",
        "--table",
        table.to_str().unwrap(),
        runs.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let df = ParquetReader::new(std::fs::File::open(&table).unwrap())
        .finish()
        .unwrap();
    let reports = v.as_array().unwrap();
    assert_eq!(df.height(), reports.len());
    let tool = |r: &Value, axis: &str, k: &str| {
        r["tracking"]["tool"]
            .as_array()
            .and_then(|t| t.iter().find(|t| t["axis"] == axis))
            .map_or(Value::Null, |t| t[k].clone())
    };
    type Want = Box<dyn Fn(&Value) -> Value>;
    let float_cols: Vec<(&str, Want)> = vec![
        (
            "tool_position_rms_m",
            Box::new(move |r| tool(r, "position", "rms")),
        ),
        (
            "tool_position_max_m",
            Box::new(move |r| tool(r, "position", "max_abs")),
        ),
        (
            "tool_orientation_rms_rad",
            Box::new(move |r| tool(r, "orientation", "rms")),
        ),
        (
            "tool_orientation_max_rad",
            Box::new(move |r| tool(r, "orientation", "max_abs")),
        ),
        (
            "min_manipulability",
            Box::new(|r| r["singularity"]["min_manipulability"].clone()),
        ),
        (
            "t_min_manipulability_s",
            Box::new(|r| r["singularity"]["t_min_manipulability"].clone()),
        ),
        (
            "min_sigma",
            Box::new(|r| r["singularity"]["min_sigma"].clone()),
        ),
        (
            "t_min_sigma_s",
            Box::new(|r| r["singularity"]["t_min_sigma"].clone()),
        ),
        (
            "max_condition",
            Box::new(|r| r["singularity"]["max_condition"].clone()),
        ),
        (
            "sigma_min_threshold",
            Box::new(|r| r["singularity"]["sigma_threshold"].clone()),
        ),
        (
            "time_below_sigma_min_s",
            Box::new(|r| r["singularity"]["time_below_threshold_s"].clone()),
        ),
    ];
    let source = df.column("source").unwrap();
    let mut non_null = 0;
    for (i, r) in reports.iter().enumerate() {
        assert_eq!(
            source.get(i).unwrap(),
            AnyValue::String(r["source"].as_str().unwrap())
        );
        for (name, want) in &float_cols {
            let c = df.column(name).unwrap();
            assert_eq!(c.dtype(), &DataType::Float64, "{name}");
            // serde_json parses floats to within an ulp or so (no
            // float_roundtrip feature): equal to 1e-15 relative.
            match (c.get(i).unwrap(), want(r)) {
                (AnyValue::Float64(x), w) => {
                    assert!(x.is_finite(), "{name}: {x} (a NaN is a null)");
                    let w = w.as_f64().unwrap_or_else(|| panic!("{name}: {x} vs {w}"));
                    assert!(
                        (x - w).abs() <= 1e-15 * w.abs(),
                        "{name} of {}: {x} vs {w}",
                        r["source"]
                    );
                    non_null += 1;
                }
                (AnyValue::Null, w) => assert_eq!(w, Value::Null, "{name} of {}", r["source"]),
                (other, _) => panic!("{name}: {other:?}"),
            }
        }
        for (name, want) in [
            ("singularity_source", r["singularity"]["source"].clone()),
            ("limits_source_q_min", r["limits_source"]["q_min"].clone()),
            ("limits_source_q_max", r["limits_source"]["q_max"].clone()),
            ("limits_source_qd_max", r["limits_source"]["qd_max"].clone()),
            (
                "limits_source_qdd_max",
                r["limits_source"]["qdd_max"].clone(),
            ),
            (
                "limits_source_qddd_max",
                r["limits_source"]["qddd_max"].clone(),
            ),
            (
                "limits_source_tau_max",
                r["limits_source"]["tau_max"].clone(),
            ),
        ] {
            let c = df.column(name).unwrap();
            assert_eq!(c.dtype(), &DataType::String, "{name}");
            let got = match c.get(i).unwrap() {
                AnyValue::String(s) => Value::from(s),
                AnyValue::Null => Value::Null,
                other => panic!("{name}: {other:?}"),
            };
            assert_eq!(got, want, "{name} of {}", r["source"]);
        }
    }
    // Both kinds of run are there: the bag with its URDF, pumalab's with metadata.
    let sources: Vec<&Value> = reports
        .iter()
        .map(|r| &r["limits_source"]["qd_max"])
        .collect();
    assert!(sources.contains(&&Value::from("urdf")) && sources.contains(&&Value::from("metadata")));
    assert!(reports
        .iter()
        .all(|r| r["limits_source"]["qdd_max"] == "flag"));
    assert!(
        reports.iter().any(|r| r["tracking"]["tool"].is_null()),
        "proj1 has no tool error"
    );
    assert!(non_null >= 2 * 8, "{non_null}");
    let below = reports
        .iter()
        .map(|r| r["singularity"]["time_below_threshold_s"].as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(below > 0.0, "a threshold some run crosses: {below}");
}
