//! `tf2_msgs` messages: [`TFMessage`], the batch of transforms on `/tf`
//! and `/tf_static`.

use super::geometry_msgs::TransformStamped;

/// `tf2_msgs/msg/TFMessage`: transforms published together.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct TFMessage {
    /// The transforms, each `header.frame_id` from `child_frame_id`.
    pub transforms: Vec<TransformStamped>,
}

ros_message!(TFMessage = "tf2_msgs/msg/TFMessage" { transforms });
