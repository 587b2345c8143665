//! The URDF of `pumalab::urdf` read back by another parser (`urdf-rs`):
//!
//! - its links, joints, limits and inertials are the model's, named as the
//!   frames on `/tf` and the joints in `/joint_states`;
//! - the forward kinematics composed here from the URDF's joint origins
//!   and axes (nalgebra `Isometry3`, nothing of `pumalab::kinematics`) is
//!   `kinematics::link_frames` at 100 random configurations, to 1e-9;
//! - a recording's `/robot_description` holds that URDF, once, at the
//!   start, transient local, and every `/tf` message of the recording is
//!   the URDF's forward kinematics at the recorded `/joint_states`
//!   positions, to 1e-9.

#[allow(dead_code)]
#[path = "record/read.rs"]
mod read;

use std::collections::BTreeMap;
use std::io::Cursor;

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};
use pumalab::kinematics::link_frames;
use pumalab::model::{JointVector, Model, BUILTIN_MODELS, N_JOINTS};
use pumalab::record::{frames, topics, RecordOptions, Recorder};
use pumalab::scenario::Scenario;
use pumalab::urdf::{to_urdf, TOOL_JOINT};
use rand::{Rng, SeedableRng};

const TOL: f64 = 1e-9;

/// A joint of the URDF as this test uses it.
struct UJoint {
    parent: String,
    child: String,
    origin: Isometry3<f64>,
    /// None for a fixed joint.
    axis: Option<Unit<Vector3<f64>>>,
}

/// The joints of `text` by name, and the root link.
fn parse(text: &str) -> (urdf_rs::Robot, BTreeMap<String, UJoint>) {
    let robot = urdf_rs::read_from_string(text).expect("urdf-rs parses the URDF");
    let joints = robot
        .joints
        .iter()
        .map(|j| {
            let (xyz, rpy) = (j.origin.xyz.0, j.origin.rpy.0);
            let origin = Isometry3::from_parts(
                Translation3::new(xyz[0], xyz[1], xyz[2]),
                UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
            );
            let axis = match j.joint_type {
                urdf_rs::JointType::Revolute => {
                    let a = j.axis.xyz.0;
                    Some(Unit::new_normalize(Vector3::new(a[0], a[1], a[2])))
                }
                urdf_rs::JointType::Fixed => None,
                ref t => panic!("joint {}: unexpected type {t:?}", j.name),
            };
            (
                j.name.clone(),
                UJoint {
                    parent: j.parent.link.clone(),
                    child: j.child.link.clone(),
                    origin,
                    axis,
                },
            )
        })
        .collect();
    (robot, joints)
}

/// The transform of one joint at position `q` (parent <- child).
fn joint_transform(j: &UJoint, q: f64) -> Isometry3<f64> {
    match &j.axis {
        Some(axis) => j.origin * UnitQuaternion::from_axis_angle(axis, q),
        None => j.origin,
    }
}

/// Every link's pose in `root` at joint positions `q` (by joint name),
/// composed by walking the tree from the root.
fn urdf_fk(
    joints: &BTreeMap<String, UJoint>,
    root: &str,
    q: &BTreeMap<String, f64>,
) -> BTreeMap<String, Isometry3<f64>> {
    let mut poses = BTreeMap::from([(root.to_string(), Isometry3::identity())]);
    loop {
        let mut grew = false;
        for (name, j) in joints {
            if poses.contains_key(&j.child) {
                continue;
            }
            if let Some(p) = poses.get(&j.parent).copied() {
                let qi = if j.axis.is_some() {
                    *q.get(name)
                        .unwrap_or_else(|| panic!("no position for joint {name}"))
                } else {
                    0.0
                };
                poses.insert(j.child.clone(), p * joint_transform(j, qi));
                grew = true;
            }
        }
        if !grew {
            return poses;
        }
    }
}

fn max_diff(a: &Isometry3<f64>, b: &Isometry3<f64>) -> f64 {
    (a.to_homogeneous() - b.to_homogeneous()).abs().max()
}

fn positions(model: &Model, q: &JointVector) -> BTreeMap<String, f64> {
    model
        .joint_names()
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), q[i]))
        .collect()
}

#[test]
fn urdf_of_every_builtin_model_has_the_models_names_limits_and_inertials() {
    for (name, _) in BUILTIN_MODELS {
        let model = Model::builtin(name).unwrap();
        let (robot, joints) = parse(&to_urdf(&model));
        assert_eq!(robot.name, model.name);
        let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        let mut want = vec![frames::BASE];
        want.extend(frames::LINKS);
        assert_eq!(links, want, "{name}: links are the /tf frames");
        let names = model.joint_names();
        for i in 0..N_JOINTS {
            let j = &joints[&names[i]];
            let parent = if i == 0 {
                frames::BASE
            } else {
                frames::LINKS[i - 1]
            };
            assert_eq!(
                (j.parent.as_str(), j.child.as_str()),
                (parent, frames::LINKS[i])
            );
            let axis = j.axis.expect("revolute");
            assert_eq!(axis.into_inner(), Vector3::z(), "{name} joint {i}: axis z");
            let u = robot.joints.iter().find(|u| u.name == names[i]).unwrap();
            let l = &model.links[i];
            assert_eq!(
                (
                    u.limit.lower,
                    u.limit.upper,
                    u.limit.effort,
                    u.limit.velocity
                ),
                (l.range[0], l.range[1], l.torque_limit, model.qd_max()[i]),
                "{name} joint {i}: limits read back exactly"
            );
            assert_eq!(
                u.dynamics.as_ref().map(|d| d.damping),
                Some(l.viscous_friction)
            );
            let link = &robot.links[i + 1];
            let inertial = &link.inertial;
            assert_eq!(inertial.mass.value, l.mass);
            assert_eq!(inertial.origin.xyz.0, [l.com, 0.0, 0.0]);
            assert_eq!(inertial.origin.rpy.0, [0.0; 3]);
            assert_eq!(inertial.inertia.izz, l.inertia);
            assert_eq!(link.visual.len(), 1, "{}", link.name);
            assert_eq!(link.collision.len(), 1, "{}", link.name);
            match &link.visual[0].geometry {
                urdf_rs::Geometry::Box { size } => {
                    assert_eq!(size.0[0], model.lengths()[i], "{}: box length", link.name)
                }
                g => panic!("{}: geometry {g:?}", link.name),
            }
        }
        let tool = &joints[TOOL_JOINT];
        assert!(tool.axis.is_none(), "the tool joint is fixed");
        assert_eq!(
            (tool.parent.as_str(), tool.child.as_str()),
            (frames::LINKS[2], frames::LINKS[3])
        );
        assert_eq!(joints.len(), N_JOINTS + 1);
    }
}

#[test]
fn urdf_forward_kinematics_is_kinematics_link_frames_at_100_random_configurations() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    for (name, _) in BUILTIN_MODELS {
        let model = Model::builtin(name).unwrap();
        let (_, joints) = parse(&to_urdf(&model));
        for k in 0..100 {
            // Over the joint ranges and a bit past them (the URDF's FK
            // does not clamp).
            let q = JointVector::from_fn(|i, _| {
                let [lo, hi] = model.links[i].range;
                rng.random_range(lo - 0.5..hi + 0.5)
            });
            let fk = urdf_fk(&joints, frames::BASE, &positions(&model, &q));
            let want = link_frames(&model, &q);
            for (i, frame) in frames::LINKS.iter().enumerate() {
                let d = max_diff(&fk[*frame], &want[i]);
                assert!(d < TOL, "{name} #{k} q = {q:?}: {frame} differs by {d}");
            }
        }
    }
}

/// TFMessage: (parent, child, transform) per entry.
fn decode_tf(data: &[u8]) -> Vec<(String, String, Isometry3<f64>)> {
    let mut c = read::Cdr::new(data);
    let n = c.u32();
    let out = (0..n)
        .map(|_| {
            c.time_ns();
            let (parent, child) = (c.string(), c.string());
            let t = [c.f64(), c.f64(), c.f64()];
            let [x, y, z, w] = [c.f64(), c.f64(), c.f64(), c.f64()];
            let r = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            (
                parent,
                child,
                Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), r),
            )
        })
        .collect();
    assert!(c.done(), "bytes left after the TFMessage");
    out
}

#[test]
fn a_recording_carries_its_urdf_and_its_tf_is_the_urdfs_forward_kinematics() {
    const START_NS: u64 = 1_700_000_000_000_000_000;
    for (spec, set) in [
        ("proj2_tuned", vec!["duration=1"]),
        ("proj3", vec!["duration=1"]),
        (
            "proj1",
            vec!["duration=1", "model=\"puma560_planar_no_gripper\""],
        ),
    ] {
        let set: Vec<String> = set.into_iter().map(String::from).collect();
        let scenario = Scenario::load(spec, &set).unwrap();
        if spec == "proj1" {
            assert_eq!(scenario.model.name, "puma560_planar_no_gripper");
        }
        let opts = RecordOptions::default().start_time_ns(START_NS);
        let mut rec = Recorder::new(Cursor::new(Vec::new()), &scenario, opts).unwrap();
        let mut sim = scenario.simulator();
        for _ in 0..scenario.ticks() {
            rec.write_sample(&sim.step()).unwrap();
        }
        let buf = rec.finish().unwrap().into_inner();
        let msgs = read::messages(&buf);

        let desc: Vec<&read::Msg> = read::on(&msgs, topics::ROBOT_DESCRIPTION).collect();
        assert_eq!(desc.len(), 1, "{spec}: one /robot_description");
        assert_eq!(desc[0].schema, "std_msgs/msg/String");
        assert_eq!(desc[0].log_time, START_NS, "{spec}: at the start");
        let mut c = read::Cdr::new(&desc[0].data);
        let text = c.string();
        assert!(c.done());
        assert_eq!(text, to_urdf(&scenario.model), "{spec}: the model's URDF");
        let summary = read::summary(&buf);
        let ch = summary
            .channels
            .values()
            .find(|c| c.topic == topics::ROBOT_DESCRIPTION)
            .unwrap();
        let qos = &ch.metadata["offered_qos_profiles"];
        for want in ["durability: 1", "reliability: 1", "history: 1", "depth: 1"] {
            assert!(
                qos.lines()
                    .any(|l| l.trim_start_matches("- ").trim() == want),
                "{spec}: /robot_description QoS lacks `{want}`:\n{qos}"
            );
        }

        let (_, joints) = parse(&text);
        let by_child: BTreeMap<&str, &UJoint> =
            joints.values().map(|j| (j.child.as_str(), j)).collect();
        let names = scenario.model.joint_names();
        let js: BTreeMap<u64, Vec<f64>> = read::on(&msgs, topics::JOINT_STATES)
            .map(|m| {
                let (_, _, name, position, _, _) = read::decode_joint_state(&m.data);
                assert_eq!(name, names.to_vec());
                (m.log_time, position)
            })
            .collect();
        let mut checked = 0;
        for m in read::on(&msgs, topics::TF) {
            let p = &js[&m.log_time];
            let q = JointVector::new(p[0], p[1], p[2]);
            let qs = positions(&scenario.model, &q);
            let fk = urdf_fk(&joints, frames::BASE, &qs);
            let tf = decode_tf(&m.data);
            assert_eq!(tf.len(), N_JOINTS + 1);
            let mut composed = BTreeMap::from([(frames::BASE.to_string(), Isometry3::identity())]);
            for (parent, child, t) in &tf {
                let j = by_child[child.as_str()];
                assert_eq!(&j.parent, parent, "{spec}: /tf parent of {child}");
                let qi = joints
                    .iter()
                    .find(|(_, u)| &u.child == child)
                    .and_then(|(n, u)| u.axis.map(|_| qs[n]))
                    .unwrap_or(0.0);
                let d = max_diff(t, &joint_transform(j, qi));
                assert!(
                    d < TOL,
                    "{spec} t = {}: {parent} -> {child} differs by {d}",
                    m.log_time
                );
                let pose = composed[parent] * t;
                let d = max_diff(&pose, &fk[child]);
                assert!(d < TOL, "{spec}: base_link -> {child} differs by {d}");
                composed.insert(child.clone(), pose);
            }
            checked += 1;
        }
        assert_eq!(checked, 51, "{spec}: /tf at 50 Hz for 1 s");
    }
}

#[test]
fn puma_record_urdf_prints_a_models_urdf_and_exits() {
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_puma-record"))
            .args(args)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdin(std::process::Stdio::null())
            .output()
            .expect("running puma-record")
    };
    let text = |o: &std::process::Output| String::from_utf8_lossy(&o.stdout).into_owned();
    let default = Model::puma560_planar();
    let o = run(&["--urdf"]);
    assert!(o.status.success(), "{o:?}");
    assert_eq!(text(&o), to_urdf(&default), "--urdf: the standard model");
    let other = Model::builtin("puma560_planar_no_gripper").unwrap();
    let o = run(&["--urdf", "puma560_planar_no_gripper"]);
    assert_eq!(text(&o), to_urdf(&other), "--urdf NAME");
    let o = run(&["--urdf", "data/models/puma560_planar_no_gripper.toml"]);
    assert_eq!(text(&o), to_urdf(&other), "--urdf PATH");
    let o = run(&["--urdf", "no_such_model"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no_such_model") && stderr.contains("puma560_planar"),
        "{stderr}"
    );
    assert!(o.stdout.is_empty());
    let o = run(&["--urdf", "puma560_planar", "proj1"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--urdf with a scenario is a usage error"
    );
}
