//! Turns decoded messages of the types `analyze` understands into analyzer
//! samples, by their schemas: one file per type, each a `MessageType`
//! listed in `TYPES` (a new type is a new file and a line there), whose
//! `MessageReader` says which fields it reads and what each message's
//! values give: sensor_msgs/msg/JointState (`joint_state`),
//! trajectory_msgs/msg/JointTrajectory (`joint_trajectory`),
//! control_msgs/msg/JointTrajectoryControllerState (`controller_state`:
//! Jazzy's reference/feedback/output and Humble's desired/actual),
//! geometry_msgs/msg/PoseStamped (`pose_stamped`) and, for the figures,
//! geometry_msgs/msg/TwistStamped (`twist_stamped`). [`TopicFeed`] is one
//! topic's feed: fields read with the CDR [`Extractor`] (no per-message
//! allocation); joints matched by name (`joints`). Times: the header stamp
//! when it is set, else the log time, in s from `t0_ns` (`time`).

mod controller_state;
mod joint_state;
mod joint_trajectory;
mod joints;
mod pose_stamped;
mod sink;
mod time;
mod twist_stamped;

pub use sink::{Sample, Sink};

use crate::cdr::{Extracted, Extractor};
use crate::ros2msg::Schema;

/// What a topic is used for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The measured joint state.
    Actual,
    /// The joint reference (and commanded torque).
    Reference,
    /// Both (a controller-state topic carries reference and feedback).
    Both,
    /// Actual operational pose.
    Pose,
    /// Desired operational pose.
    PoseReference,
    /// Desired operational twist (for plots of the timing law).
    TwistReference,
}

/// One message type `analyze` reads: a file of its own, listed in [`TYPES`].
pub(crate) struct MessageType {
    /// Its name, `pkg/msg/Type`.
    name: &'static str,
    /// The roles its topics can serve.
    roles: &'static [Role],
    /// Named among the types analyze reads ([`supported`]).
    listed: bool,
    /// The reader of a topic of this type (its schema `schema`) in one of
    /// its roles, for `joints`.
    reader: NewReader,
}

/// How a type file builds its reader.
type NewReader = fn(&Schema, Role, &[String]) -> Box<dyn MessageReader>;

impl MessageType {
    /// `name` serving `roles`, read by `reader`, named among what analyze
    /// reads.
    const fn new(name: &'static str, roles: &'static [Role], reader: NewReader) -> Self {
        MessageType {
            name,
            roles,
            listed: true,
            reader,
        }
    }

    /// The same, not named among what analyze reads (it serves figures).
    const fn unlisted(self) -> Self {
        MessageType {
            listed: false,
            ..self
        }
    }
}

/// The supported types, in the order [`supported`] names them.
const TYPES: &[MessageType] = &[
    joint_state::TYPE,
    joint_trajectory::TYPE,
    controller_state::TYPE,
    pose_stamped::TYPE,
    twist_stamped::TYPE,
];

/// One topic's reading of its type: the fields, then each message's values
/// into samples.
pub(crate) trait MessageReader: Send {
    /// The extractor paths it reads, after the header stamp: its values are
    /// in slots 2 on.
    fn paths(&self) -> Vec<String>;
    /// Hands the values of one message (`out`, extracted from `data`),
    /// stamped `t` s, on to `to`; false when the message named none of the
    /// analyzed joints (nothing handed on).
    fn read(&mut self, t: f64, out: &Extracted, data: &[u8], to: &mut dyn Sink) -> bool;
}

/// The types `analyze` reads, for messages.
pub fn supported() -> Vec<&'static str> {
    TYPES.iter().filter(|t| t.listed).map(|t| t.name).collect()
}

/// The type `type_name` names, either spelling (`pkg/msg/Type`, `pkg/Type`).
fn type_of(type_name: &str) -> Option<&'static MessageType> {
    let full = crate::msgdefs::full_name(type_name);
    TYPES.iter().find(|t| t.name == full.as_ref())
}

/// Reads one topic's messages into a [`Sink`].
pub struct TopicFeed {
    /// The topic.
    pub topic: String,
    ex: Extractor,
    out: Extracted,
    reader: Box<dyn MessageReader>,
    /// Messages fed.
    pub messages: u64,
    /// Messages whose joint names matched none of the analyzed joints.
    pub unmatched: u64,
}

impl TopicFeed {
    /// A feed of `topic` (schema `schema`) in `role` for `joints`. Fails,
    /// naming the topic, when the type can't serve the role.
    pub fn new(
        topic: &str,
        schema: &Schema,
        role: Role,
        joints: &[String],
    ) -> Result<Self, String> {
        let ty = type_of(schema.name()).ok_or_else(|| {
            format!(
                "topic {topic} has type {}, which analyze does not understand (it reads {})",
                schema.name(),
                supported().join(", ")
            )
        })?;
        if !ty.roles.contains(&role) {
            return Err(format!(
                "topic {topic} has type {}, which can't serve as the {role:?} topic",
                schema.name()
            ));
        }
        let reader = (ty.reader)(schema, role, joints);
        let mut paths = vec![
            "header.stamp.sec".to_string(),
            "header.stamp.nanosec".to_string(),
        ];
        paths.extend(reader.paths());
        let ex = Extractor::new(schema, &paths).map_err(|e| format!("topic {topic}: {e}"))?;
        Ok(TopicFeed {
            topic: topic.to_string(),
            ex,
            out: Extracted::new(),
            reader,
            messages: 0,
            unmatched: 0,
        })
    }

    /// Joint names in the first message of an actual-state topic, to use
    /// when nothing else names the joints.
    pub fn names_in(schema: &Schema, data: &[u8]) -> Option<Vec<String>> {
        let field = if schema.top().field("name").is_some() {
            "name"
        } else {
            "joint_names"
        };
        let ex = Extractor::new(schema, &[field]).ok()?;
        let mut out = Extracted::new();
        ex.extract(data, &mut out).ok()?;
        Some(out.strings(0, data).map(|s| s.into_owned()).collect())
    }

    /// Feeds one message. Errors name the topic and what failed.
    pub fn feed(
        &mut self,
        a: &mut dyn Sink,
        data: &[u8],
        log_time_ns: u64,
        t0_ns: u64,
    ) -> Result<(), String> {
        self.ex
            .extract(data, &mut self.out)
            .map_err(|e| format!("topic {}: {e}", self.topic))?;
        self.messages += 1;
        let (sec, nsec) = (self.out.scalar(0), self.out.scalar(1));
        let t = time::seconds_since(sec, nsec, log_time_ns, t0_ns);
        if !self.reader.read(t, &self.out, data, a) {
            self.unmatched += 1;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{supported, Role, TopicFeed, TYPES};
    use crate::ros2msg::Schema;

    fn schema(name: &str) -> Schema {
        let text = crate::msgdefs::schema_for(name, &[]).unwrap_or_else(|e| panic!("{e}"));
        Schema::parse(name, &text).unwrap_or_else(|e| panic!("{name}: {e}"))
    }

    #[test]
    fn each_type_serves_its_roles_and_no_other() {
        use Role::*;
        let all = [Actual, Reference, Both, Pose, PoseReference, TwistReference];
        let serves: [(&str, &[Role]); 5] = [
            ("sensor_msgs/msg/JointState", &[Actual, Reference]),
            ("trajectory_msgs/msg/JointTrajectory", &[Actual, Reference]),
            (
                "control_msgs/msg/JointTrajectoryControllerState",
                &[Actual, Reference, Both],
            ),
            ("geometry_msgs/msg/PoseStamped", &[Pose, PoseReference]),
            ("geometry_msgs/msg/TwistStamped", &[TwistReference]),
        ];
        let names: Vec<&str> = TYPES.iter().map(|t| t.name).collect();
        assert_eq!(
            names,
            serves.map(|(n, _)| n),
            "one entry per type, in order"
        );
        let joints = ["j1".to_string()];
        for (name, roles) in serves {
            let s = schema(name);
            for role in all {
                let feed = TopicFeed::new("/t", &s, role, &joints);
                assert_eq!(feed.is_ok(), roles.contains(&role), "{name} as {role:?}");
                if let Err(e) = feed {
                    assert_eq!(
                        e,
                        format!(
                            "topic /t has type {name}, which can't serve as the {role:?} topic"
                        )
                    );
                }
            }
        }
    }

    #[test]
    fn an_unknown_type_names_the_listed_ones() {
        assert_eq!(
            supported(),
            [
                "sensor_msgs/msg/JointState",
                "trajectory_msgs/msg/JointTrajectory",
                "control_msgs/msg/JointTrajectoryControllerState",
                "geometry_msgs/msg/PoseStamped",
            ]
        );
        let s = schema("std_msgs/msg/String");
        let Err(e) = TopicFeed::new("/s", &s, Role::Actual, &[]) else {
            panic!("a String topic got a feed");
        };
        assert_eq!(
            e,
            format!(
                "topic /s has type std_msgs/msg/String, which analyze does not understand (it reads {})",
                supported().join(", ")
            )
        );
    }
}
