//! `geometry_msgs` messages: points, vectors, rotations, poses, twists and
//! transforms, stamped and not.
//!
//! Owns the structs and their CDR encoding. Conversions from nalgebra types
//! do not live here.

use super::std_msgs::Header;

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

ros_message!(Point = "geometry_msgs/msg/Point" { x, y, z });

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

ros_message!(Vector3 = "geometry_msgs/msg/Vector3" { x, y, z });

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

ros_message!(Quaternion = "geometry_msgs/msg/Quaternion" { x, y, z, w });

/// `geometry_msgs/msg/Pose`: a position and an orientation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Pose {
    /// Position (m).
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

ros_message!(Pose = "geometry_msgs/msg/Pose" { position, orientation });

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

ros_message!(PoseStamped = "geometry_msgs/msg/PoseStamped" { header, pose });

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear: Vector3,
    /// Angular velocity (rad/s).
    pub angular: Vector3,
}

ros_message!(Twist = "geometry_msgs/msg/Twist" { linear, angular });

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

ros_message!(TwistStamped = "geometry_msgs/msg/TwistStamped" { header, twist });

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

ros_message!(Transform = "geometry_msgs/msg/Transform" { translation, rotation });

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

ros_message!(TransformStamped = "geometry_msgs/msg/TransformStamped" {
    header, child_frame_id, transform
});
