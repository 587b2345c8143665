//! sensor_msgs/msg/JointState: a measured (or desired) joint state; names,
//! positions, velocities, efforts, no accelerations.

use super::joints::{JointReader, Layout};
use super::{MessageReader, MessageType, Role};
use crate::ros2msg::Schema;

/// The type, for [`super::TYPES`].
pub(super) const TYPE: MessageType = MessageType::new(
    "sensor_msgs/msg/JointState",
    &[Role::Actual, Role::Reference],
    reader,
);

fn reader(_: &Schema, role: Role, joints: &[String]) -> Box<dyn MessageReader> {
    let paths = ["name", "position", "velocity", "effort"].map(String::from);
    let layout = Layout {
        accelerations: None,
        effort: 5,
        reference: None,
        points: false,
        gives_torque: false,
    };
    JointReader::boxed(role, joints, paths.to_vec(), layout)
}
