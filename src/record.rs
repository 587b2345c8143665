//! The recorder: writes a simulated run as a ROS 2 bag in one MCAP file
//! (profile `ros2`, CDR messages with `ros2msg` schemas, zstd chunks, full
//! summary), with the run's parameters as a metadata record and the
//! scenario and model files as attachments, so a file is enough to
//! reproduce and analyze its run.
//!
//! [`Recorder`] encodes samples into any `Write + Seek`; [`record_to_path`]
//! adds the file handling: a temporary file beside the target, renamed on
//! success, no overwrite without `force`, and a finished (valid) file when
//! the run is stopped early.
//!
//! Topics (display frame `world`, y up; joint frames from the DH table):
//!
//! | topic | type | content |
//! |---|---|---|
//! | `/joint_states` | sensor_msgs/msg/JointState | q, qdot, applied torque |
//! | `/joint_reference` | trajectory_msgs/msg/JointTrajectory | one point (time_from_start 0: it holds at the header stamp): q_d, qdot_d, qddot_d, commanded torque |
//! | `/joint_actual` | trajectory_msgs/msg/JointTrajectory | one point: q, qdot, qddot (simulator), applied torque |
//! | `/ee_pose`, `/ee_pose_desired` | geometry_msgs/msg/PoseStamped | (x, y, 0), yaw alpha |
//! | `/ee_twist`, `/ee_twist_desired` | geometry_msgs/msg/TwistStamped | (xdot, ydot, 0), (0, 0, alphadot) |
//! | `/tf` | tf2_msgs/msg/TFMessage | base_link -> link1 -> link2 -> link3 -> tool0, at `tf_rate_hz` |
//! | `/tf_static` | tf2_msgs/msg/TFMessage | world -> base_link (Table 1's frame, y down) |
//! | `/clock` | rosgraph_msgs/msg/Clock | simulation time, at `clock_rate_hz` |
//! | `/robot_description` | std_msgs/msg/String | the model as URDF ([`crate::urdf`]), once at the start, transient local |
//!
//! Every stamp and log time is `start_time_ns` + simulation time.

use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use mcap::records::MessageHeader;
use mcap::{Attachment, Compression, WriteOptions, Writer};
use nalgebra::{Isometry3, UnitQuaternion};

use crate::atomic::{AtomicFile, Replace};
use crate::error::{Error, Result};
use crate::kinematics::link_transforms;
use crate::ros2::builtin_interfaces::{Duration, Time};
use crate::ros2::geometry_msgs::{
    Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Twist, TwistStamped, Vector3,
};
use crate::ros2::rosgraph_msgs::Clock;
use crate::ros2::sensor_msgs::JointState;
use crate::ros2::std_msgs::{Header, String as StringMsg};
use crate::ros2::tf2_msgs::TFMessage;
use crate::ros2::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use crate::ros2::{CdrWriter, RosMessage, MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::scenario::{Scenario, TimingInfo};
use crate::sim::Sample;

/// pumalab's version, recorded in every file.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Name of the metadata record with the run's parameters.
pub const METADATA_NAME: &str = "pumalab";

/// Topic names, as recorded.
pub mod topics {
    /// sensor_msgs/msg/JointState.
    pub const JOINT_STATES: &str = "/joint_states";
    /// trajectory_msgs/msg/JointTrajectory: the reference and commanded torque.
    pub const JOINT_REFERENCE: &str = "/joint_reference";
    /// trajectory_msgs/msg/JointTrajectory: the actual state with qddot.
    pub const JOINT_ACTUAL: &str = "/joint_actual";
    /// geometry_msgs/msg/PoseStamped, actual.
    pub const EE_POSE: &str = "/ee_pose";
    /// geometry_msgs/msg/PoseStamped, desired.
    pub const EE_POSE_DESIRED: &str = "/ee_pose_desired";
    /// geometry_msgs/msg/TwistStamped, actual.
    pub const EE_TWIST: &str = "/ee_twist";
    /// geometry_msgs/msg/TwistStamped, desired.
    pub const EE_TWIST_DESIRED: &str = "/ee_twist_desired";
    /// tf2_msgs/msg/TFMessage.
    pub const TF: &str = "/tf";
    /// tf2_msgs/msg/TFMessage, transient local.
    pub const TF_STATIC: &str = "/tf_static";
    /// rosgraph_msgs/msg/Clock.
    pub const CLOCK: &str = "/clock";
    /// std_msgs/msg/String: the URDF, once, transient local (as
    /// robot_state_publisher offers it).
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
}

/// Frame ids.
pub mod frames {
    /// The display frame (y up): Foxglove's fixed frame.
    pub const WORLD: &str = "world";
    /// Table 1's base frame {0} (y along gravity, down).
    pub const BASE: &str = "base_link";
    /// Link frames 1..3 and the tool frame E.
    pub const LINKS: [&str; 4] = ["link1", "link2", "link3", "tool0"];
}

/// Recording settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Stamp of simulation time 0, ns since the Unix epoch.
    pub start_time_ns: u64,
    /// Rate of `/tf`, Hz (decimated from the servo rate).
    pub tf_rate_hz: f64,
    /// Rate of `/clock`, Hz.
    pub clock_rate_hz: f64,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// zstd level (0: the library default).
    pub zstd_level: u32,
    /// zstd worker threads for the writer's chunks (0, the default:
    /// compress in the writing thread). The file decodes to the same
    /// records either way; its bytes depend on this setting. Measured
    /// slower, not faster (`cargo bench --bench record`, BENCHMARKS.md):
    /// the writer ends every chunk's zstd frame before going on, so the
    /// workers never overlap the simulation.
    pub compression_threads: u32,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            start_time_ns: 0,
            tf_rate_hz: 50.0,
            clock_rate_hz: 100.0,
            chunk_size: 1 << 20,
            zstd_level: 1,
            compression_threads: 0,
        }
    }
}

impl RecordOptions {
    /// Sets the start stamp.
    pub fn start_time_ns(mut self, ns: u64) -> Self {
        self.start_time_ns = ns;
        self
    }
}

/// The QoS profile rosbag2 records, in the integer form Humble parses.
fn qos_yaml(transient_local: bool) -> String {
    let (history, depth, durability) = if transient_local {
        (1, 1, 1)
    } else {
        (3, 0, 2)
    };
    let inf = "\n    sec: 9223372036\n    nsec: 854775807";
    format!(
        "- history: {history}\n  depth: {depth}\n  reliability: 1\n  durability: {durability}\n  deadline:{inf}\n  lifespan:{inf}\n  liveliness: 1\n  liveliness_lease_duration:{inf}\n  avoid_ros_namespace_conventions: false"
    )
}

struct Channels {
    joint_states: u16,
    joint_reference: u16,
    joint_actual: u16,
    ee_pose: u16,
    ee_pose_desired: u16,
    ee_twist: u16,
    ee_twist_desired: u16,
    tf: u16,
    tf_static: u16,
    clock: u16,
    robot_description: u16,
}

/// Writes samples of one run into an MCAP writer.
pub struct Recorder<W: Write + Seek> {
    out: Output<W>,
    ch: Channels,
    start_ns: u64,
    rate_hz: f64,
    tf_every: u64,
    clock_every: u64,
    tick: u64,
    model: crate::model::Model,
    js: JointState,
    reference: JointTrajectory,
    actual: JointTrajectory,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RecordSummary {
    /// Where it was written.
    pub path: Option<PathBuf>,
    /// Servo ticks recorded.
    pub ticks: u64,
    /// Messages written.
    pub messages: u64,
    /// Simulated time recorded, s.
    pub duration_s: f64,
    /// Whether the run was stopped before its end.
    pub interrupted: bool,
    /// File size, bytes.
    pub bytes: u64,
}

fn rec_err(e: impl std::fmt::Display) -> Error {
    Error::Record(e.to_string())
}

/// An MCAP writer's error: its I/O errors keep the OS error (a full disk
/// says "No space left on device"), for [`record_to_path`] to name the file.
fn mcap_err(e: mcap::McapError) -> Error {
    match e {
        mcap::McapError::Io(error) => Error::Write(error),
        e => Error::Record(e.to_string()),
    }
}

fn json<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// The run's parameters, as the `pumalab` metadata record holds them
/// (values are JSON where they are not plain strings).
pub fn run_parameters(s: &Scenario, opts: &RecordOptions) -> BTreeMap<String, String> {
    let m = &s.model;
    let v3 = |v: &nalgebra::Vector3<f64>| json(&[v[0], v[1], v[2]]);
    let mut p = BTreeMap::new();
    let mut put = |k: &str, v: String| {
        p.insert(k.to_string(), v);
    };
    put("pumalab_version", VERSION.into());
    put("scenario", s.name.clone());
    put("description", s.description.clone());
    put("scenario_source", s.source.clone());
    put("overrides", json(&s.overrides));
    put("controller", s.controller.name().into());
    put(
        "gain_space",
        if s.controller.is_operational() {
            "operational (x, y, alpha; display frame)"
        } else {
            "joint"
        }
        .into(),
    );
    put("gains.kp", v3(&s.gains.kp));
    put("gains.kv", v3(&s.gains.kv));
    put("model", m.name.clone());
    put("joint_names", json(&m.joint_names()));
    put("limits.qd_max_radps", v3(&m.qd_max()));
    put("limits.qdd_max_radps2", v3(&m.qdd_max()));
    put("limits.tau_max_nm", v3(&m.tau_max()));
    put("limits.q_min_rad", v3(&m.q_min()));
    put("limits.q_max_rad", v3(&m.q_max()));
    put("servo_rate_hz", s.options.servo_rate_hz.to_string());
    put("substeps", s.options.substeps.to_string());
    put("duration_s", s.duration_s.to_string());
    put("start_time_ns", opts.start_time_ns.to_string());
    put("initial.q_rad", v3(&s.q0));
    put("initial.qd_radps", v3(&s.qd0));
    for (k, v) in trajectory_parameters(s) {
        put(k, v);
    }
    put("topics", topics_parameter());
    put(
        "frames",
        "operational values in the display frame `world` (y up); joint values in rad".into(),
    );
    p
}

/// The trajectory's kind, its timing (`tf.*`: how the final time was
/// chosen) and, for a circle, its centre and radius.
fn trajectory_parameters(s: &Scenario) -> Vec<(&'static str, String)> {
    let mut p = Vec::new();
    let mut put = |k: &'static str, v: String| p.push((k, v));
    let kind = match &s.trajectory {
        crate::sim::Trajectory::Hold(_) => "hold",
        crate::sim::Trajectory::Spline(sp) if sp.times.len() == 2 => "cubic",
        crate::sim::Trajectory::Spline(_) => "via_spline",
        crate::sim::Trajectory::Circle { .. } => "circle",
    };
    put("trajectory.kind", kind.into());
    match &s.timing {
        Some(TimingInfo::Cubic(mt)) => {
            put("tf.method", "cubic rest-to-rest".into());
            put("tf.tf_s", mt.tf.to_string());
            put("tf.tf_min_s", mt.tf_min.to_string());
            put("tf.margin", mt.margin.to_string());
            put(
                "tf.binding_joint",
                s.model.links[mt.binding_joint].name.clone(),
            );
            put("tf.binding", mt.binding.to_string());
            put("tf.joints", json(&mt.joints));
        }
        Some(TimingInfo::Blend {
            beta_total,
            beta_dd_max,
            tf_min,
            tf,
            tb,
            cruise_rate,
        }) => {
            put("tf.method", "parabolic blend".into());
            put("tf.tf_s", tf.to_string());
            put("tf.tf_min_s", tf_min.to_string());
            put("tf.tb_s", tb.to_string());
            put("tf.beta_total_rad", beta_total.to_string());
            put("tf.beta_dd_max_radps2", beta_dd_max.to_string());
            put("tf.cruise_rate_radps", cruise_rate.to_string());
        }
        None => {}
    }
    if let crate::sim::Trajectory::Circle { path, .. } = &s.trajectory {
        put("circle.centre_m", json(&[path.centre.x, path.centre.y]));
        put("circle.radius_m", path.radius.to_string());
    }
    p
}

/// The `topics` parameter: each role's `topic|type`, as JSON.
fn topics_parameter() -> String {
    let t = |a: &str, b: &str| format!("{a}|{b}");
    json(&BTreeMap::from([
        (
            "actual",
            t(topics::JOINT_STATES, "sensor_msgs/msg/JointState"),
        ),
        (
            "actual_full",
            t(topics::JOINT_ACTUAL, "trajectory_msgs/msg/JointTrajectory"),
        ),
        (
            "reference",
            t(
                topics::JOINT_REFERENCE,
                "trajectory_msgs/msg/JointTrajectory",
            ),
        ),
        ("pose", t(topics::EE_POSE, "geometry_msgs/msg/PoseStamped")),
        (
            "pose_desired",
            t(topics::EE_POSE_DESIRED, "geometry_msgs/msg/PoseStamped"),
        ),
        (
            "twist",
            t(topics::EE_TWIST, "geometry_msgs/msg/TwistStamped"),
        ),
        (
            "twist_desired",
            t(topics::EE_TWIST_DESIRED, "geometry_msgs/msg/TwistStamped"),
        ),
    ]))
}

fn transform_of(iso: &Isometry3<f64>) -> Transform {
    let t = iso.translation.vector;
    let q: &UnitQuaternion<f64> = &iso.rotation;
    Transform {
        translation: Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        },
        rotation: Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    }
}

impl Channels {
    /// Adds the schema and channel of every topic, in the order of the
    /// module's table.
    fn add<W: Write + Seek>(w: &mut Writer<W>) -> Result<Self> {
        Ok(Channels {
            joint_states: add_channel::<JointState>(w, topics::JOINT_STATES, false)?,
            joint_reference: add_channel::<JointTrajectory>(w, topics::JOINT_REFERENCE, false)?,
            joint_actual: add_channel::<JointTrajectory>(w, topics::JOINT_ACTUAL, false)?,
            ee_pose: add_channel::<PoseStamped>(w, topics::EE_POSE, false)?,
            ee_pose_desired: add_channel::<PoseStamped>(w, topics::EE_POSE_DESIRED, false)?,
            ee_twist: add_channel::<TwistStamped>(w, topics::EE_TWIST, false)?,
            ee_twist_desired: add_channel::<TwistStamped>(w, topics::EE_TWIST_DESIRED, false)?,
            tf: add_channel::<TFMessage>(w, topics::TF, false)?,
            tf_static: add_channel::<TFMessage>(w, topics::TF_STATIC, true)?,
            clock: add_channel::<Clock>(w, topics::CLOCK, false)?,
            robot_description: add_channel::<StringMsg>(w, topics::ROBOT_DESCRIPTION, true)?,
        })
    }
}

/// Adds the schema of `M` and a channel on `topic` with rosbag2's QoS
/// (`transient_local` for latched topics); returns the channel id.
fn add_channel<M: RosMessage>(
    writer: &mut Writer<impl Write + Seek>,
    topic: &str,
    transient_local: bool,
) -> Result<u16> {
    let sid = writer
        .add_schema(M::TYPE_NAME, SCHEMA_ENCODING, M::schema_text().as_bytes())
        .map_err(mcap_err)?;
    let md = BTreeMap::from([(
        "offered_qos_profiles".to_string(),
        qos_yaml(transient_local),
    )]);
    writer
        .add_channel(sid, topic, MESSAGE_ENCODING, &md)
        .map_err(mcap_err)
}

/// The MCAP writer with the recording's profile, library and chunking.
fn open_writer<W: Write + Seek>(w: W, opts: &RecordOptions) -> Result<Writer<W>> {
    WriteOptions::new()
        .profile("ros2")
        .library(format!("pumalab {VERSION} (mcap-rs)"))
        .compression(Some(Compression::Zstd))
        .compression_level(opts.zstd_level)
        .compression_threads(opts.compression_threads)
        .chunk_size(Some(opts.chunk_size))
        .create(w)
        .map_err(mcap_err)
}

/// Writes what makes the file reproduce its run: the `rosbag2` and
/// `pumalab` metadata records, then the scenario and model files as
/// attachments stamped `start_time_ns`.
fn write_run_records<W: Write + Seek>(
    writer: &mut Writer<W>,
    scenario: &Scenario,
    opts: &RecordOptions,
) -> Result<()> {
    writer
        .write_metadata(&mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("ROS_DISTRO".to_string(), "jazzy".to_string())]),
        })
        .map_err(mcap_err)?;
    writer
        .write_metadata(&mcap::records::Metadata {
            name: METADATA_NAME.into(),
            metadata: run_parameters(scenario, opts),
        })
        .map_err(mcap_err)?;
    let t0 = opts.start_time_ns;
    for (name, text) in [
        ("scenario.toml", &scenario.scenario_toml),
        ("model.toml", &scenario.model_toml),
    ] {
        let a = Attachment {
            log_time: t0,
            create_time: t0,
            name: name.into(),
            media_type: "application/toml".into(),
            data: std::borrow::Cow::Borrowed(text.as_bytes()),
        };
        writer.attach(&a).map_err(mcap_err)?;
    }
    Ok(())
}

/// The MCAP writer and what it counts: each channel's sequence number and
/// the messages written, with the one CDR buffer every message reuses.
struct Output<W: Write + Seek> {
    writer: Writer<W>,
    seq: BTreeMap<u16, u32>,
    cdr: CdrWriter,
    messages: u64,
}

impl<W: Write + Seek> Output<W> {
    /// Writes `msg` on `channel`, logged and published at `stamp_ns`.
    fn put<M: RosMessage>(&mut self, channel: u16, stamp_ns: u64, msg: &M) -> Result<()> {
        let seq = self.seq.entry(channel).or_insert(0);
        *seq += 1;
        let header = MessageHeader {
            channel_id: channel,
            sequence: *seq,
            log_time: stamp_ns,
            publish_time: stamp_ns,
        };
        let data = self.cdr.encode(msg).map_err(rec_err)?;
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(mcap_err)?;
        self.messages += 1;
        Ok(())
    }
}

/// Replaces the values of `v` with those of `x`, keeping its allocation.
fn fill(v: &mut Vec<f64>, x: &nalgebra::Vector3<f64>) {
    v.clear();
    v.extend_from_slice(x.as_slice());
}

/// Fills the one point of `m` (stamped `stamp`) with positions,
/// velocities, accelerations and efforts.
fn fill_point(m: &mut JointTrajectory, stamp: Time, values: [&nalgebra::Vector3<f64>; 4]) {
    m.header.stamp = stamp;
    let p = &mut m.points[0];
    let [q, qd, qdd, tau] = values;
    fill(&mut p.positions, q);
    fill(&mut p.velocities, qd);
    fill(&mut p.accelerations, qdd);
    fill(&mut p.effort, tau);
}

/// A stamped pose in the display frame at (x, y, 0), yaw `x[2]`.
fn pose_stamped(header: &Header, x: &nalgebra::Vector3<f64>) -> PoseStamped {
    PoseStamped {
        header: header.clone(),
        pose: Pose {
            position: Point {
                x: x[0],
                y: x[1],
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(x[2]),
        },
    }
}

/// A stamped twist in the display frame: linear (xdot, ydot, 0), angular
/// (0, 0, alphadot).
fn twist_stamped(header: &Header, v: &nalgebra::Vector3<f64>) -> TwistStamped {
    TwistStamped {
        header: header.clone(),
        twist: Twist {
            linear: Vector3 {
                x: v[0],
                y: v[1],
                z: 0.0,
            },
            angular: Vector3 {
                x: 0.0,
                y: 0.0,
                z: v[2],
            },
        },
    }
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a recording of `scenario` into `w`: header, schemas, channels,
    /// metadata, attachments, `/tf_static` and `/robot_description`.
    pub fn new(w: W, scenario: &Scenario, opts: RecordOptions) -> Result<Self> {
        let mut writer = open_writer(w, &opts)?;
        let ch = Channels::add(&mut writer)?;
        write_run_records(&mut writer, scenario, &opts)?;
        let t0 = opts.start_time_ns;
        let names: Vec<String> = scenario.model.joint_names().to_vec();
        let point = JointTrajectoryPoint {
            positions: vec![0.0; 3],
            velocities: vec![0.0; 3],
            accelerations: vec![0.0; 3],
            effort: vec![0.0; 3],
            time_from_start: Duration::default(),
        };
        let traj = JointTrajectory {
            header: Header::new(t0, ""),
            joint_names: names.clone(),
            points: vec![point],
        };
        let rate = scenario.options.servo_rate_hz;
        let every = |hz: f64| ((rate / hz).round() as u64).max(1);
        let mut rec = Recorder {
            out: Output {
                writer,
                seq: BTreeMap::new(),
                cdr: CdrWriter::with_capacity(512),
                messages: 0,
            },
            ch,
            start_ns: t0,
            rate_hz: rate,
            tf_every: every(opts.tf_rate_hz),
            clock_every: every(opts.clock_rate_hz),
            tick: 0,
            model: scenario.model.clone(),
            js: JointState {
                header: Header::new(t0, ""),
                name: names,
                position: vec![0.0; 3],
                velocity: vec![0.0; 3],
                effort: vec![0.0; 3],
            },
            reference: traj.clone(),
            actual: traj,
        };
        rec.write_latched(t0)?;
        Ok(rec)
    }

    /// Writes the transient-local topics, once at `t0`: `/tf_static` and
    /// `/robot_description`.
    fn write_latched(&mut self, t0: u64) -> Result<()> {
        // world (display, y up) -> base_link (Table 1, y down): a half turn about x.
        let base = Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::PI),
        );
        let stat = TFMessage {
            transforms: vec![TransformStamped {
                header: Header::new(t0, frames::WORLD),
                child_frame_id: frames::BASE.into(),
                transform: transform_of(&base),
            }],
        };
        self.out.put(self.ch.tf_static, t0, &stat)?;
        let description = StringMsg {
            data: crate::urdf::to_urdf(&self.model),
        };
        self.out.put(self.ch.robot_description, t0, &description)
    }

    /// Records one servo tick. Samples must come in tick order from t = 0.
    pub fn write_sample(&mut self, s: &Sample) -> Result<()> {
        let ns = self.start_ns + (self.tick as f64 * 1e9 / self.rate_hz).round() as u64;
        let stamp = Time::from_nanos(ns);
        self.js.header.stamp = stamp;
        fill(&mut self.js.position, &s.q);
        fill(&mut self.js.velocity, &s.qd);
        fill(&mut self.js.effort, &s.tau);
        self.out.put(self.ch.joint_states, ns, &self.js)?;
        let r = &s.reference;
        fill_point(
            &mut self.reference,
            stamp,
            [&r.q, &r.qd, &r.qdd, &s.tau_cmd],
        );
        self.out.put(self.ch.joint_reference, ns, &self.reference)?;
        fill_point(&mut self.actual, stamp, [&s.q, &s.qd, &s.qdd, &s.tau]);
        self.out.put(self.ch.joint_actual, ns, &self.actual)?;
        let header = Header {
            stamp,
            frame_id: frames::WORLD.into(),
        };
        self.out
            .put(self.ch.ee_pose, ns, &pose_stamped(&header, &s.x))?;
        let desired = pose_stamped(&header, &r.x);
        self.out.put(self.ch.ee_pose_desired, ns, &desired)?;
        self.out
            .put(self.ch.ee_twist, ns, &twist_stamped(&header, &s.xd))?;
        let desired = twist_stamped(&header, &r.xd);
        self.out.put(self.ch.ee_twist_desired, ns, &desired)?;
        if self.tick % self.tf_every == 0 {
            self.put_tf(ns, stamp, &s.q)?;
        }
        if self.tick % self.clock_every == 0 {
            self.out.put(self.ch.clock, ns, &Clock { clock: stamp })?;
        }
        self.tick += 1;
        Ok(())
    }

    /// Writes `/tf`: base_link -> link1 -> ... -> tool0 at the joint angles
    /// `q` (rad), stamped `stamp`.
    fn put_tf(&mut self, ns: u64, stamp: Time, q: &nalgebra::Vector3<f64>) -> Result<()> {
        let rel = link_transforms(&self.model, q);
        let mut transforms = Vec::with_capacity(rel.len());
        for (i, t) in rel.iter().enumerate() {
            let parent = if i == 0 {
                frames::BASE
            } else {
                frames::LINKS[i - 1]
            };
            transforms.push(TransformStamped {
                header: Header {
                    stamp,
                    frame_id: parent.into(),
                },
                child_frame_id: frames::LINKS[i].into(),
                transform: transform_of(t),
            });
        }
        self.out.put(self.ch.tf, ns, &TFMessage { transforms })
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.out.messages
    }

    /// Writes the summary and footer; returns the inner writer.
    pub fn finish(mut self) -> Result<W> {
        self.out.writer.finish().map_err(mcap_err)?;
        Ok(self.out.writer.into_inner())
    }
}

/// What stops a recording early.
#[derive(Debug, Default)]
pub struct StopFlag {
    /// Set (by a signal handler, say) to stop after the current tick.
    pub stop: std::sync::Arc<AtomicBool>,
}

/// Records `scenario` to `path`: writes a temporary file beside it
/// (`NAME.XXXXXX.partial`), renames it on success, and refuses to replace an
/// existing file unless `force`. `progress` gets the ticks done so far. When
/// `stop` is set the run ends after the current tick and the file is still
/// finished and renamed (`interrupted` in the summary).
pub fn record_to_path(
    scenario: &Scenario,
    path: &Path,
    opts: RecordOptions,
    force: bool,
    stop: &AtomicBool,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<RecordSummary> {
    if path.is_dir() {
        return Err(Error::Record(format!(
            "{}: is a directory; give a file name ending in .mcap",
            path.display()
        )));
    }
    if path.exists() && !force {
        return Err(Error::Record(format!(
            "{}: exists; pass --force to overwrite it",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let io = |source: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        error: source,
    };
    std::fs::create_dir_all(&dir).map_err(|source| Error::Io {
        path: dir.clone(),
        error: source,
    })?;
    let out = AtomicFile::new(path)?;
    // Errors of the writer name the file.
    let at_path = |e: Error| match e {
        Error::Write(error) => io(error),
        e => e,
    };
    let buf = std::io::BufWriter::with_capacity(1 << 20, out.try_clone()?);
    let mut rec = Recorder::new(buf, scenario, opts).map_err(at_path)?;
    let mut sim = scenario.simulator();
    let total = scenario.ticks();
    let mut ticks = 0;
    let mut interrupted = false;
    while ticks < total {
        if ticks % 64 == 0 {
            if stop.load(Ordering::Relaxed) {
                interrupted = true;
                break;
            }
            progress(ticks, total);
        }
        let s = sim.step();
        if !s.q.iter().chain(s.qd.iter()).all(|v| v.is_finite()) {
            return Err(Error::NonFinite(format!("the simulated state at t = {} s (the run diverged; lower the gains or raise substeps)", s.t)));
        }
        rec.write_sample(&s).map_err(at_path)?;
        ticks += 1;
    }
    progress(ticks, total);
    let messages = rec.messages();
    let buf = rec.finish().map_err(at_path)?;
    buf.into_inner().map_err(|e| io(e.into_error()))?;
    let bytes = out.commit(Replace::when(force))?;
    Ok(RecordSummary {
        path: Some(path.to_path_buf()),
        ticks,
        messages,
        duration_s: ticks.saturating_sub(1) as f64 / scenario.options.servo_rate_hz,
        interrupted,
        bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, SeekFrom};

    /// A file system that fills up after `room` bytes.
    struct FullAfter {
        inner: Cursor<Vec<u8>>,
        room: u64,
    }

    impl Write for FullAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.inner.position() + buf.len() as u64 > self.room {
                return Err(std::io::Error::from_raw_os_error(28));
            }
            self.inner.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullAfter {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.inner.seek(pos)
        }
    }

    #[test]
    fn a_full_disk_is_reported_with_the_os_error() {
        let scenario = Scenario::load("proj2_tuned", &[]).unwrap();
        let w = FullAfter {
            inner: Cursor::new(Vec::new()),
            room: 200_000,
        };
        let opts = RecordOptions::default().start_time_ns(1_700_000_000_000_000_000);
        let mut sim = scenario.simulator();
        let result = Recorder::new(w, &scenario, opts).and_then(|mut rec| {
            for _ in 0..scenario.ticks() {
                rec.write_sample(&sim.step())?;
            }
            rec.finish().map(drop)
        });
        let err = result.expect_err("200 kB cannot hold the run");
        match &err {
            Error::Write(e) => assert_eq!(e.raw_os_error(), Some(28), "{err}"),
            e => panic!("not the OS error: {e:?}"),
        }
        assert!(
            err.to_string()
                .contains("No space left on device (os error 28)"),
            "{err}"
        );
    }
}
