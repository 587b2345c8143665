//! trajectory_msgs/msg/JointTrajectory: joint references, each message one
//! or more points (every point a sample at the message's time); as the
//! reference, its efforts are the commanded torques.

use super::joints::{JointReader, Layout};
use super::{MessageReader, MessageType, Role};
use crate::ros2msg::Schema;

/// The type, for [`super::TYPES`].
pub(super) const TYPE: MessageType = MessageType::new(
    "trajectory_msgs/msg/JointTrajectory",
    &[Role::Actual, Role::Reference],
    reader,
);

fn reader(_: &Schema, role: Role, joints: &[String]) -> Box<dyn MessageReader> {
    let paths = [
        "joint_names",
        "points[*].positions",
        "points[*].velocities",
        "points[*].accelerations",
        "points[*].effort",
    ]
    .map(String::from);
    let layout = Layout {
        accelerations: Some(5),
        effort: 6,
        reference: None,
        points: true,
        gives_torque: role == Role::Reference,
    };
    JointReader::boxed(role, joints, paths.to_vec(), layout)
}
