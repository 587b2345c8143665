//! `ros_message!`, the one place that ties a message struct to the
//! [`RosMessage`](super::RosMessage) trait: its type name, its schema text
//! (built once from `data/msgs/` by [`schema`](super::schema)) and its CDR
//! encoding (its fields in `.msg` order, each through
//! [`CdrField`](super::cdr::CdrField)).
//!
//! The per-package modules state only what differs: the struct, its ROS 2
//! type name and its fields in order.

/// Implements [`RosMessage`](super::RosMessage) for the struct `$ty` named
/// `$name` (`pkg/msg/Type`), encoding the fields listed, in that order, and
/// [`CdrField`](super::cdr::CdrField) so that other messages can hold it.
///
/// ```ignore
/// ros_message!(Point = "geometry_msgs/msg/Point" { x, y, z });
/// ```
macro_rules! ros_message {
    ($ty:ty = $name:literal { $($field:ident),+ $(,)? }) => {
        impl $crate::ros2::RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;

            fn schema_text() -> &'static str {
                static TEXT: ::std::sync::OnceLock<::std::string::String> =
                    ::std::sync::OnceLock::new();
                $crate::ros2::schema::bundled_schema_text(&TEXT, Self::TYPE_NAME)
            }

            #[inline]
            fn encode(&self, w: &mut $crate::ros2::CdrWriter) {
                $($crate::ros2::cdr::CdrField::write_field(&self.$field, w);)+
            }
        }

        impl $crate::ros2::cdr::CdrField for $ty {
            #[inline]
            fn write_field(&self, w: &mut $crate::ros2::CdrWriter) {
                $crate::ros2::RosMessage::encode(self, w);
            }
        }
    };
}
