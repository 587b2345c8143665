//! The ROS 2 message layer: message structs for the types pumalab records,
//! their CDR encoding, and the `ros2msg` schema texts that go with them.
//!
//! Owns:
//! - [`cdr`]: the CDR encoder, [`CdrWriter`];
//! - one module per ROS package with plain structs named and laid out as
//!   the ROS 2 Jazzy `.msg` files ([`builtin_interfaces`], [`std_msgs`],
//!   [`geometry_msgs`], [`sensor_msgs`], [`trajectory_msgs`], [`tf2_msgs`],
//!   [`rosgraph_msgs`]);
//! - [`msg`] (from `bag-reader`): the one message-definition grammar (`ros2msg`, ROS 1
//!   `ros1msg`, service texts) into a resolved [`msg::Schema`]; the
//!   recorder's schema texts and every decoder of `puma-analyze` (as
//!   `puma_analyze::ros2msg`) read definitions with it;
//! - [`schema`] (from `bag-reader`): schema texts built from `data/msgs/<pkg>/<Type>.msg` with
//!   that grammar, the same bytes Python `rosbags` generates, so `ros2 bag`,
//!   Foxglove, `rosbags` and `mcap-ros2-support` read the bags natively;
//! - the [`RosMessage`] trait tying a struct to its type name, schema text
//!   and encoding, implemented for every struct by one macro
//!   (`ros_message!`, in `macros.rs`).
//!
//! It does not write MCAP files (the recorder does, with [`MessageSchema`]
//! and [`CdrWriter::encode`]) and it does not decode messages (that is
//! `puma-analyze`'s job, with [`msg`]'s schemas).
//!
//! ```
//! use pumalab::ros2::{CdrWriter, RosMessage, sensor_msgs::JointState, std_msgs::Header};
//!
//! let msg = JointState {
//!     header: Header::new(1_500_000_000, ""),
//!     name: vec!["shoulder".into()],
//!     position: vec![0.25],
//!     ..Default::default()
//! };
//! let mut w = CdrWriter::new(); // reuse it for every message
//! let bytes = w.encode(&msg).expect("short sequences fit CDR");
//! assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
//! assert!(JointState::schema_text().starts_with("std_msgs/Header header\n"));
//! ```

#[macro_use]
mod macros;

pub mod builtin_interfaces;
pub mod cdr;
pub mod geometry_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod tf2_msgs;
pub mod trajectory_msgs;

/// The message-definition grammar and the schema texts live in the reader
/// crate, `bag-reader`, at the bottom of the workspace.
pub use bag_reader::{ros2msg as msg, schema};

pub use cdr::{CdrError, CdrWriter};
pub use schema::SchemaError;

/// MCAP schema encoding of the texts from [`RosMessage::schema_text`].
pub const SCHEMA_ENCODING: &str = "ros2msg";

/// MCAP message encoding of the bytes from [`CdrWriter`].
pub const MESSAGE_ENCODING: &str = "cdr";

/// A ROS 2 message type: its name, its schema text and its CDR encoding.
pub trait RosMessage {
    /// Full ROS 2 type name, e.g. `"sensor_msgs/msg/JointState"`; also the
    /// MCAP schema name.
    const TYPE_NAME: &'static str;

    /// The `ros2msg` schema text: this type's definition, then each
    /// dependency after a line of 80 `=` and `MSG: pkg/Type`. Built once.
    fn schema_text() -> &'static str;

    /// Appends this message's fields, in `.msg` order, to `w`.
    fn encode(&self, w: &mut CdrWriter);
}

/// What an MCAP Schema record needs for one message type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MessageSchema {
    /// Full type name, e.g. `"sensor_msgs/msg/JointState"`.
    pub name: &'static str,
    /// Always [`SCHEMA_ENCODING`].
    pub encoding: &'static str,
    /// The schema text.
    pub data: &'static str,
}

impl MessageSchema {
    /// The schema of `M`.
    pub fn of<M: RosMessage>() -> Self {
        Self {
            name: M::TYPE_NAME,
            encoding: SCHEMA_ENCODING,
            data: M::schema_text(),
        }
    }
}

/// The schemas of every message type this module defines, sorted by name.
pub fn message_schemas() -> Vec<MessageSchema> {
    vec![
        MessageSchema::of::<builtin_interfaces::Duration>(),
        MessageSchema::of::<builtin_interfaces::Time>(),
        MessageSchema::of::<geometry_msgs::Point>(),
        MessageSchema::of::<geometry_msgs::Pose>(),
        MessageSchema::of::<geometry_msgs::PoseStamped>(),
        MessageSchema::of::<geometry_msgs::Quaternion>(),
        MessageSchema::of::<geometry_msgs::Transform>(),
        MessageSchema::of::<geometry_msgs::TransformStamped>(),
        MessageSchema::of::<geometry_msgs::Twist>(),
        MessageSchema::of::<geometry_msgs::TwistStamped>(),
        MessageSchema::of::<geometry_msgs::Vector3>(),
        MessageSchema::of::<rosgraph_msgs::Clock>(),
        MessageSchema::of::<sensor_msgs::JointState>(),
        MessageSchema::of::<std_msgs::Header>(),
        MessageSchema::of::<std_msgs::String>(),
        MessageSchema::of::<tf2_msgs::TFMessage>(),
        MessageSchema::of::<trajectory_msgs::JointTrajectory>(),
        MessageSchema::of::<trajectory_msgs::JointTrajectoryPoint>(),
    ]
}

/// The schema of the type named `type_name` (`pkg/msg/Type`), if this
/// module defines it.
pub fn schema_for(type_name: &str) -> Option<MessageSchema> {
    message_schemas().into_iter().find(|s| s.name == type_name)
}

#[cfg(test)]
mod tests {
    use std::error::Error;
    use std::path::Path;

    use super::builtin_interfaces::{Duration, Time};
    use super::geometry_msgs::{
        Point, Pose, PoseStamped, Quaternion, Transform, TransformStamped, Twist, TwistStamped,
        Vector3,
    };
    use super::rosgraph_msgs::Clock;
    use super::sensor_msgs::JointState;
    use super::std_msgs::{Header, String as StringMsg};
    use super::tf2_msgs::TFMessage;
    use super::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
    use super::*;

    /// The JointState whose bytes `joint_state_bytes_follow_cdr_rules`
    /// spells out: odd-length frame_id, two names, an empty `velocity`.
    fn sample_joint_state() -> JointState {
        JointState {
            header: Header {
                stamp: Time {
                    sec: 1,
                    nanosec: 500_000_000,
                },
                frame_id: "base".into(),
            },
            name: vec!["q1".into(), "q2".into()],
            position: vec![0.5, -1.0],
            velocity: vec![],
            effort: vec![2.0],
        }
    }

    #[test]
    fn joint_state_bytes_follow_cdr_rules() {
        // Offsets are from the end of the 4-byte header.
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,                         // CDR_LE header
            0x01, 0x00, 0x00, 0x00,                         //  0: stamp.sec = 1
            0x00, 0x65, 0xCD, 0x1D,                         //  4: stamp.nanosec = 5e8
            0x05, 0x00, 0x00, 0x00,                         //  8: frame_id length 5 (with NUL)
            b'b', b'a', b's', b'e', 0x00,                   // 12: "base\0"
            0x00, 0x00, 0x00,                               // 17: pad to 20
            0x02, 0x00, 0x00, 0x00,                         // 20: name count 2
            0x03, 0x00, 0x00, 0x00, b'q', b'1', 0x00,       // 24: "q1\0"
            0x00,                                           // 31: pad to 32
            0x03, 0x00, 0x00, 0x00, b'q', b'2', 0x00,       // 32: "q2\0"
            0x00,                                           // 39: pad to 40
            0x02, 0x00, 0x00, 0x00,                         // 40: position count 2
            0x00, 0x00, 0x00, 0x00,                         // 44: pad to 48 (f64 aligns to 8)
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xE0, 0x3F, // 48: 0.5
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xF0, 0xBF, // 56: -1.0
            0x00, 0x00, 0x00, 0x00,                         // 64: velocity count 0, no pad
            0x01, 0x00, 0x00, 0x00,                         // 68: effort count 1
            0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x40, // 72: 2.0
        ];
        let mut w = CdrWriter::new();
        let got = w.encode(&sample_joint_state());
        assert_eq!(got, Ok(expected.as_slice()));
    }

    #[test]
    fn encoding_twice_with_one_writer_gives_the_same_bytes() {
        let mut w = CdrWriter::new();
        let first = w.encode(&sample_joint_state()).map(<[u8]>::to_vec);
        w.encode(&Clock::default()).ok();
        let second = w.encode(&sample_joint_state()).map(<[u8]>::to_vec);
        assert_eq!(first, second);
    }

    #[test]
    fn joint_state_schema_is_rosbags_jazzy_text() {
        // rosbags 0.11.9: get_typestore(Stores.ROS2_JAZZY)
        //     .generate_msgdef('sensor_msgs/msg/JointState', ros_version=2)[0]
        let expected = "std_msgs/Header header\nstring[] name\nfloat64[] position\n\
float64[] velocity\nfloat64[] effort\n\
================================================================================\n\
MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
================================================================================\n\
MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
        assert_eq!(JointState::schema_text(), expected);
    }

    #[test]
    fn tf_message_schema_lists_dependencies_depth_first() {
        // Header (and its Time) come before Transform's Vector3/Quaternion,
        // because TransformStamped uses the header first.
        let order: Vec<&str> = TFMessage::schema_text()
            .lines()
            .filter_map(|l| l.strip_prefix("MSG: "))
            .collect();
        assert_eq!(
            order,
            [
                "geometry_msgs/TransformStamped",
                "std_msgs/Header",
                "builtin_interfaces/Time",
                "geometry_msgs/Transform",
                "geometry_msgs/Vector3",
                "geometry_msgs/Quaternion",
            ]
        );
    }

    #[test]
    fn every_bundled_definition_has_a_message_type_and_back() {
        let mut from_types: Vec<&str> = message_schemas().iter().map(|s| s.name).collect();
        let mut from_files: Vec<&str> = schema::bundled_type_names().collect();
        from_types.sort_unstable();
        from_files.sort_unstable();
        assert_eq!(from_types, from_files);
        assert_eq!(
            schema_for("geometry_msgs/msg/Pose").map(|s| s.data),
            Some(Pose::schema_text())
        );
        assert_eq!(schema_for("geometry_msgs/msg/Nope"), None);
    }

    #[test]
    fn schema_texts_are_clean() {
        for s in message_schemas() {
            assert_eq!(s.encoding, "ros2msg");
            assert!(s.data.ends_with('\n'), "{}", s.name);
            assert!(!s.data.contains("\n\n"), "{}: blank line", s.name);
            assert!(!s.data.contains('#'), "{}: comment left in", s.name);
            assert!(
                !s.data.contains("/msg/"),
                "{}: pkg/msg/Type spelling",
                s.name
            );
        }
    }

    /// Throughput of encoding a 3-joint JointState, for a quick look:
    /// `cargo test -p pumalab --lib --release ros2 -- --ignored --nocapture`.
    #[test]
    #[ignore = "timing, not a check"]
    fn joint_state_encoding_throughput() {
        let mut msg = JointState {
            header: Header::new(0, ""),
            name: vec!["shoulder".into(), "elbow".into(), "wrist".into()],
            position: vec![0.0; 3],
            velocity: vec![0.0; 3],
            effort: vec![0.0; 3],
        };
        let mut w = CdrWriter::new();
        let n: u32 = 10_000_000;
        let start = std::time::Instant::now();
        let mut total = 0usize;
        for i in 0..n {
            msg.header.stamp = Time::from_nanos(u64::from(i) * 1_000_000);
            msg.position[0] = f64::from(i);
            total += w.encode(&msg).map_or(0, <[u8]>::len);
        }
        let secs = start.elapsed().as_secs_f64();
        println!(
            "{n} JointState encodes in {secs:.3} s: {:.1} ns each, {total} bytes",
            secs * 1e9 / f64::from(n)
        );
    }

    /// One encoded message and what a decoder must find in it.
    struct CdrCase {
        /// File stem in the dump.
        name: &'static str,
        /// Full ROS 2 type name.
        type_name: &'static str,
        /// The CDR bytes, header included.
        bytes: Vec<u8>,
        /// The field values, as JSON with the .msg field names.
        value: serde_json::Value,
    }

    /// Encodes `msg` as the case `name`.
    fn case<M: RosMessage + serde::Serialize>(
        name: &'static str,
        msg: &M,
    ) -> Result<CdrCase, Box<dyn Error>> {
        let mut w = CdrWriter::with_capacity(16);
        let bytes = w.encode(msg)?.to_vec();
        Ok(CdrCase {
            name,
            type_name: M::TYPE_NAME,
            bytes,
            value: serde_json::to_value(msg)?,
        })
    }

    /// One message per type, with values that exercise alignment (odd
    /// string lengths, empty and non-empty sequences) and exact floats.
    fn cdr_cases() -> Result<Vec<CdrCase>, Box<dyn Error>> {
        let header = |ns: u64, frame: &str| Header::new(ns, frame);
        let transform = |parent: &str, child: &str, x: f64, yaw: f64| TransformStamped {
            header: header(2_000_000_001, parent),
            child_frame_id: child.into(),
            transform: Transform {
                translation: Vector3 {
                    x,
                    y: -0.125,
                    z: 0.0,
                },
                rotation: Quaternion::from_yaw(yaw),
            },
        };
        let point = JointTrajectoryPoint {
            positions: vec![0.1, 0.2, 0.3],
            velocities: vec![],
            accelerations: vec![1e-300, -1e300, std::f64::consts::PI],
            effort: vec![],
            time_from_start: Duration::from_secs_f64(0.75),
        };
        Ok(vec![
            case("joint_state_by_hand", &sample_joint_state())?,
            case(
                "joint_state_full",
                &JointState {
                    header: header(3_000_000_007, ""),
                    name: vec!["shoulder".into(), "elbow".into(), "wrist".into()],
                    position: vec![0.1, -std::f64::consts::FRAC_PI_2, 3.0],
                    velocity: vec![0.0, -0.0, 1.0e-3],
                    effort: vec![12.5, -7.25, 0.333],
                },
            )?,
            case("joint_state_empty", &JointState::default())?,
            case(
                "joint_trajectory",
                &JointTrajectory {
                    header: header(5, "world"),
                    joint_names: vec!["a".into(), "bb".into(), "ccc".into()],
                    points: vec![
                        point.clone(),
                        JointTrajectoryPoint::default(),
                        point.clone(),
                    ],
                },
            )?,
            case("joint_trajectory_point", &point)?,
            case(
                "tf_message",
                &TFMessage {
                    transforms: vec![
                        transform("world", "link1", 0.45, 0.3),
                        transform("link1", "link_2", 0.4, -1.2),
                    ],
                },
            )?,
            case("transform_stamped", &transform("a", "b", 1.0, 2.0))?,
            case("transform", &transform("a", "b", 1.0, 2.0).transform)?,
            case(
                "pose_stamped",
                &PoseStamped {
                    header: header(7_500_000_000, "base_link"),
                    pose: Pose {
                        position: Point {
                            x: 0.5,
                            y: 0.25,
                            z: -0.0625,
                        },
                        orientation: Quaternion::from_yaw(0.7),
                    },
                },
            )?,
            case("pose", &Pose::default())?,
            case(
                "point",
                &Point {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0,
                },
            )?,
            case("quaternion", &Quaternion::default())?,
            case(
                "twist_stamped",
                &TwistStamped {
                    header: header(1, "tool"),
                    twist: Twist {
                        linear: Vector3 {
                            x: 0.1,
                            y: 0.2,
                            z: 0.0,
                        },
                        angular: Vector3 {
                            x: 0.0,
                            y: 0.0,
                            z: -0.9,
                        },
                    },
                },
            )?,
            case("twist", &Twist::default())?,
            case(
                "vector3",
                &Vector3 {
                    x: -1.0,
                    y: 0.0,
                    z: 1e-9,
                },
            )?,
            case("header", &header(123_456_789_012, "x"))?,
            case(
                "string",
                &StringMsg {
                    data: "<robot name=\"r&amp;d\">\n  é\n</robot>".into(),
                },
            )?,
            case("string_empty", &StringMsg::default())?,
            case("time", &Time::from_nanos(4_294_967_295_123))?,
            case("duration_negative", &Duration::from_nanos(-1_700_000_000))?,
            case(
                "clock",
                &Clock {
                    clock: Time::from_nanos(60_000_000_001),
                },
            )?,
        ])
    }

    /// File name of a type's schema text in the dump: `pkg__msg__Type.msg`.
    fn dump_name(type_name: &str) -> String {
        format!("{}.msg", type_name.replace('/', "__"))
    }

    /// With `PUMALAB_DUMP_MSGDEFS=<dir>`, writes what
    /// `tests/interop/check_msgdefs.py <dir>` compares against rosbags:
    /// `<dir>/<pkg>__msg__<Type>.msg` (schema texts),
    /// `<dir>/fixtures/` (normalizer fixtures: `.src` sources and their
    /// `.msg` texts) and `<dir>/cdr/<case>.{cdr,json}` (encoded messages and
    /// their field values). Without the variable it only builds them.
    #[test]
    fn dump_msgdefs_for_python_check() -> Result<(), Box<dyn Error>> {
        let cases = cdr_cases()?;
        let fixtures: Vec<(&str, &str, String)> = schema::FIXTURES
            .iter()
            .map(|(name, src)| {
                schema::schema_text(name, schema::fixture_definition).map(|t| (*name, *src, t))
            })
            .collect::<Result<_, _>>()?;
        let Some(dir) = std::env::var_os("PUMALAB_DUMP_MSGDEFS") else {
            return Ok(());
        };
        let dir = Path::new(&dir);
        for sub in ["fixtures", "cdr"] {
            std::fs::create_dir_all(dir.join(sub))?;
        }
        for s in message_schemas() {
            std::fs::write(dir.join(dump_name(s.name)), s.data)?;
        }
        for (name, src, text) in &fixtures {
            let file = dump_name(name);
            std::fs::write(dir.join("fixtures").join(file.replace(".msg", ".src")), src)?;
            std::fs::write(dir.join("fixtures").join(file), text)?;
        }
        for c in &cases {
            let json = serde_json::json!({ "type": c.type_name, "value": c.value });
            std::fs::write(dir.join("cdr").join(format!("{}.cdr", c.name)), &c.bytes)?;
            std::fs::write(
                dir.join("cdr").join(format!("{}.json", c.name)),
                serde_json::to_string_pretty(&json)?,
            )?;
        }
        Ok(())
    }
}
