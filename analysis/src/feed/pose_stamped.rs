//! geometry_msgs/msg/PoseStamped: the actual or desired tool pose as
//! (x, y, alpha): alpha the rotation about z from the quaternion, rad,
//! unwrapped from message to message.

use std::f64::consts::{PI, TAU};

use super::{MessageReader, MessageType, Role, Sink};
use crate::cdr::Extracted;
use crate::ros2msg::Schema;

/// The type, for [`super::TYPES`].
pub(super) const TYPE: MessageType = MessageType::new(
    "geometry_msgs/msg/PoseStamped",
    &[Role::Pose, Role::PoseReference],
    reader,
);

fn reader(_: &Schema, role: Role, _: &[String]) -> Box<dyn MessageReader> {
    Box::new(PoseReader {
        desired: role == Role::PoseReference,
        last_alpha: None,
    })
}

struct PoseReader {
    /// The desired pose, not the actual one.
    desired: bool,
    /// The last finite alpha, rad, to unwrap the next from.
    last_alpha: Option<f64>,
}

impl MessageReader for PoseReader {
    fn paths(&self) -> Vec<String> {
        [
            "pose.position.x",
            "pose.position.y",
            "pose.orientation.x",
            "pose.orientation.y",
            "pose.orientation.z",
            "pose.orientation.w",
        ]
        .map(String::from)
        .to_vec()
    }

    fn read(&mut self, t: f64, out: &Extracted, _: &[u8], to: &mut dyn Sink) -> bool {
        let (qx, qy, qz, qw) = (out.scalar(4), out.scalar(5), out.scalar(6), out.scalar(7));
        let mut alpha = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
        if let Some(prev) = self.last_alpha {
            alpha = prev + (alpha - prev + PI).rem_euclid(TAU) - PI;
        }
        if alpha.is_finite() {
            self.last_alpha = Some(alpha);
        }
        let x = [out.scalar(2), out.scalar(3), alpha];
        if self.desired {
            to.pose_reference(t, &x)
        } else {
            to.pose(t, &x)
        }
        true
    }
}
