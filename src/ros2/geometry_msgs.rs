//! `geometry_msgs` messages: points, vectors, rotations, poses, twists and
//! transforms, stamped and not.
//!
//! Owns the structs and their CDR encoding. Conversions from nalgebra types
//! do not live here.

use std::sync::OnceLock;

use super::cdr::CdrWriter;
use super::schema::bundled_schema_text;
use super::std_msgs::Header;
use super::RosMessage;

/// Implements [`RosMessage`] for a struct whose fields are all `float64`.
macro_rules! float64_message {
    ($ty:ty, $name:literal, $($field:ident),+) => {
        impl RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;

            fn schema_text() -> &'static str {
                static TEXT: OnceLock<String> = OnceLock::new();
                bundled_schema_text(&TEXT, Self::TYPE_NAME)
            }

            #[inline]
            fn encode(&self, w: &mut CdrWriter) {
                $(w.write_f64(self.$field);)+
            }
        }
    };
}

/// `geometry_msgs/msg/Point`: a position (m).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Point {
    /// x coordinate (m).
    pub x: f64,
    /// y coordinate (m).
    pub y: f64,
    /// z coordinate (m).
    pub z: f64,
}

float64_message!(Point, "geometry_msgs/msg/Point", x, y, z);

/// `geometry_msgs/msg/Vector3`: a free vector (units per use: m, m/s,
/// rad/s, ...).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

float64_message!(Vector3, "geometry_msgs/msg/Vector3", x, y, z);

/// `geometry_msgs/msg/Quaternion`: a rotation as a unit quaternion
/// `w + xi + yj + zk`. The default is the identity (`w = 1`), as in the
/// ROS 2 definition.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Quaternion {
    /// i component.
    pub x: f64,
    /// j component.
    pub y: f64,
    /// k component.
    pub z: f64,
    /// Real part.
    pub w: f64,
}

impl Quaternion {
    /// The identity rotation.
    pub const IDENTITY: Self = Self {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// The rotation by `angle_rad` about +z (the planar arm's joint axis).
    pub fn from_yaw(angle_rad: f64) -> Self {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        Self {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }
}

impl Default for Quaternion {
    fn default() -> Self {
        Self::IDENTITY
    }
}

float64_message!(Quaternion, "geometry_msgs/msg/Quaternion", x, y, z, w);

/// `geometry_msgs/msg/Pose`: a position and an orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Pose {
    /// Position (m).
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

impl RosMessage for Pose {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Pose";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.position.encode(w);
        self.orientation.encode(w);
    }
}

/// `geometry_msgs/msg/PoseStamped`: a pose in `header.frame_id` at
/// `header.stamp`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct PoseStamped {
    /// Time and frame of the pose.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

impl RosMessage for PoseStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/PoseStamped";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.header.encode(w);
        self.pose.encode(w);
    }
}

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear: Vector3,
    /// Angular velocity (rad/s).
    pub angular: Vector3,
}

impl RosMessage for Twist {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Twist";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.linear.encode(w);
        self.angular.encode(w);
    }
}

/// `geometry_msgs/msg/TwistStamped`: a twist in `header.frame_id` at
/// `header.stamp`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct TwistStamped {
    /// Time and frame of the twist.
    pub header: Header,
    /// The twist.
    pub twist: Twist,
}

impl RosMessage for TwistStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/TwistStamped";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.header.encode(w);
        self.twist.encode(w);
    }
}

/// `geometry_msgs/msg/Transform`: a rigid transform, rotation then
/// translation (`parent_from_child`: maps child coordinates to parent).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Transform {
    /// Origin of the child frame in the parent frame (m).
    pub translation: Vector3,
    /// Orientation of the child frame in the parent frame.
    pub rotation: Quaternion,
}

impl RosMessage for Transform {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/Transform";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.translation.encode(w);
        self.rotation.encode(w);
    }
}

/// `geometry_msgs/msg/TransformStamped`: the transform
/// `header.frame_id` from `child_frame_id` at `header.stamp`.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct TransformStamped {
    /// Time of the transform and the parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Parent from child.
    pub transform: Transform,
}

impl RosMessage for TransformStamped {
    const TYPE_NAME: &'static str = "geometry_msgs/msg/TransformStamped";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    #[inline]
    fn encode(&self, w: &mut CdrWriter) {
        self.header.encode(w);
        w.write_string(&self.child_frame_id);
        self.transform.encode(w);
    }
}
