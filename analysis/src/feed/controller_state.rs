//! control_msgs/msg/JointTrajectoryControllerState: a controller's
//! reference and feedback (Jazzy's `reference`/`feedback`/`output`,
//! Humble's `desired`/`actual`, the effort then from the desired), as the
//! actual state, the reference, or both from one topic; the efforts are the
//! commanded torques but as the actual state alone.

use super::joints::{JointReader, Layout};
use super::{MessageReader, MessageType, Role};
use crate::ros2msg::Schema;

/// The type, for [`super::TYPES`].
pub(super) const TYPE: MessageType = MessageType::new(
    "control_msgs/msg/JointTrajectoryControllerState",
    &[Role::Actual, Role::Reference, Role::Both],
    reader,
);

fn reader(schema: &Schema, role: Role, joints: &[String]) -> Box<dyn MessageReader> {
    let has = |f: &str| schema.top().field(f).is_some();
    let (r, a) = if has("reference") {
        ("reference", "feedback")
    } else {
        ("desired", "actual")
    };
    let out = if has("output") { "output" } else { r };
    let p = if role == Role::Reference { r } else { a };
    let mut paths = vec![
        "joint_names".to_string(),
        format!("{p}.positions"),
        format!("{p}.velocities"),
        format!("{p}.accelerations"),
        format!("{out}.effort"),
    ];
    if role == Role::Both {
        paths.extend([
            format!("{r}.positions"),
            format!("{r}.velocities"),
            format!("{r}.accelerations"),
        ]);
    }
    let layout = Layout {
        accelerations: Some(5),
        effort: 6,
        reference: (role == Role::Both).then_some([7, 8, 9]),
        points: false,
        gives_torque: role != Role::Actual,
    };
    JointReader::boxed(role, joints, paths, layout)
}
