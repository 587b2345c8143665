//! geometry_msgs/msg/TwistStamped: the desired tool twist (xdot, ydot,
//! alphadot), for the figures of the timing law only (not listed among
//! what analyze reads).

use super::{MessageReader, MessageType, Role, Sink};
use crate::cdr::Extracted;
use crate::ros2msg::Schema;

/// The type, for [`super::TYPES`].
pub(super) const TYPE: MessageType = MessageType::new(
    "geometry_msgs/msg/TwistStamped",
    &[Role::TwistReference],
    reader,
)
.unlisted();

fn reader(_: &Schema, _: Role, _: &[String]) -> Box<dyn MessageReader> {
    Box::new(TwistReader)
}

struct TwistReader;

impl MessageReader for TwistReader {
    fn paths(&self) -> Vec<String> {
        ["twist.linear.x", "twist.linear.y", "twist.angular.z"]
            .map(String::from)
            .to_vec()
    }

    fn read(&mut self, t: f64, out: &Extracted, _: &[u8], to: &mut dyn Sink) -> bool {
        to.twist_reference(t, &[out.scalar(2), out.scalar(3), out.scalar(4)]);
        true
    }
}
