//! `tf2_msgs` messages: [`TFMessage`], the batch of transforms on `/tf`
//! and `/tf_static`.

use std::sync::OnceLock;

use super::cdr::CdrWriter;
use super::geometry_msgs::TransformStamped;
use super::schema::bundled_schema_text;
use super::RosMessage;

/// `tf2_msgs/msg/TFMessage`: transforms published together.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct TFMessage {
    /// The transforms, each `header.frame_id` from `child_frame_id`.
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TFMessage {
    const TYPE_NAME: &'static str = "tf2_msgs/msg/TFMessage";

    fn schema_text() -> &'static str {
        static TEXT: OnceLock<String> = OnceLock::new();
        bundled_schema_text(&TEXT, Self::TYPE_NAME)
    }

    fn encode(&self, w: &mut CdrWriter) {
        w.write_sequence_len(self.transforms.len());
        for t in &self.transforms {
            t.encode(w);
        }
    }
}
