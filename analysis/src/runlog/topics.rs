//! Which topics hold the run: the actual state, the reference and the tool
//! pose, chosen from flags, then the `pumalab` metadata record, then the
//! message types and names; the feed of a topic in a role; the joint names
//! of the first actual message.

use std::collections::BTreeMap;

use anyhow::{anyhow, bail, Result};

use super::{AnalyzeOptions, TopicChoice};
use crate::feed::{Role, TopicFeed};
use crate::ingest::{Channel, Log, MessageFilter};
use crate::msgdefs::full_name;
use crate::ros2msg::Schema;

pub(super) fn schema_of(log: &Log, ch: &Channel) -> Result<Schema> {
    let topic = &ch.topic;
    let s = match &ch.schema {
        Some(s) => s,
        None if ch.schema_id != 0 => bail!(
            "{}: topic {topic} names schema {}, which the file does not define",
            log.path.display(),
            ch.schema_id
        ),
        None => bail!("{}: topic {topic} has no schema", log.path.display()),
    };
    if s.encoding != "ros2msg" && s.encoding != "ros1msg" {
        bail!(
            "{}: topic {topic} has schema encoding {:?}; analyze reads ros2msg (CDR) and ros1msg (ROS 1) topics",
            log.path.display(),
            s.encoding
        );
    }
    crate::ingest::channel_schema(ch)
        .map_err(|e| anyhow!("{}: topic {topic}: {e}", log.path.display()))
}

/// The feed of `topic` in `role` from the first of its channels whose type
/// can serve it, and that channel (a topic name can be published with
/// several types; messages of the others are not fed to it).
pub(super) fn feed_of<'a>(
    log: &'a Log,
    topic: &str,
    role: Role,
    joints: &[String],
) -> Result<(TopicFeed, &'a Channel)> {
    let mut first_err = None;
    for ch in log.channels.iter().filter(|c| c.topic == topic) {
        let feed = schema_of(log, ch).and_then(|schema| {
            TopicFeed::new(topic, &schema, role, joints)
                .map_err(|e| anyhow!("{}: {e}", log.path.display()))
        });
        match feed {
            Ok(f) => return Ok((f, ch)),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    Err(first_err.unwrap_or_else(|| {
        anyhow!(
            "{}: no topic {topic}; the log has: {}",
            log.path.display(),
            log.topics().join(", ")
        )
    }))
}

/// The topics of type `full` (`pkg/msg/Type`), however the log spells it
/// (`pkg/Type` in Dashing to Foxy bags and ROS 1).
fn topics_of_type<'a>(log: &'a Log, full: &str) -> Vec<&'a str> {
    log.channels
        .iter()
        .filter(|c| c.type_name().is_some_and(|t| full_name(t) == full))
        .map(|c| c.topic.as_str())
        .collect()
}

fn pick<'a>(cands: &[&'a str], prefer: &[&str], avoid: &[&str]) -> Option<&'a str> {
    cands
        .iter()
        .find(|t| prefer.iter().any(|p| t.contains(p)))
        .or_else(|| cands.iter().find(|t| !avoid.iter().any(|p| t.contains(p))))
        .copied()
}

/// Chooses the topics: flags, then pumalab's metadata, then message types.
pub fn choose_topics(
    log: &Log,
    opts: &AnalyzeOptions,
    params: &BTreeMap<String, String>,
) -> TopicChoice {
    let meta: BTreeMap<String, String> = params
        .get("topics")
        .and_then(|t| serde_json::from_str(t).ok())
        .unwrap_or_default();
    let meta_topic = |k: &str| {
        meta.get(k)
            .and_then(|v| v.split('|').next())
            .map(str::to_string)
            .filter(|t| log.channels.iter().any(|c| &c.topic == t))
    };
    let desired = [
        "desired",
        "reference",
        "target",
        "goal",
        "command",
        "setpoint",
    ];
    let states = topics_of_type(log, "sensor_msgs/msg/JointState");
    let trajs = topics_of_type(log, "trajectory_msgs/msg/JointTrajectory");
    let ctrl = topics_of_type(log, "control_msgs/msg/JointTrajectoryControllerState");
    let poses = topics_of_type(log, "geometry_msgs/msg/PoseStamped");
    let actual = opts
        .actual
        .clone()
        .or_else(|| meta_topic("actual_full"))
        .or_else(|| meta_topic("actual"))
        .or_else(|| ctrl.first().map(|s| s.to_string()))
        .or_else(|| pick(&states, &["joint_states"], &desired).map(str::to_string));
    let reference = opts
        .reference
        .clone()
        .or_else(|| meta_topic("reference"))
        .or_else(|| ctrl.first().map(|s| s.to_string()))
        .or_else(|| pick(&trajs, &desired, &[]).map(str::to_string))
        .or_else(|| {
            states
                .iter()
                .find(|t| desired.iter().any(|d| t.contains(d)))
                .map(|s| s.to_string())
        });
    let pose = opts
        .pose
        .clone()
        .or_else(|| meta_topic("pose"))
        .or_else(|| {
            pick(&poses, &["ee_pose", "tool", "tcp"], &desired)
                .filter(|t| !desired.iter().any(|d| t.contains(d)))
                .map(str::to_string)
        });
    let pose_reference = opts
        .pose_reference
        .clone()
        .or_else(|| meta_topic("pose_desired"))
        .or_else(|| {
            poses
                .iter()
                .find(|t| desired.iter().any(|d| t.contains(d)))
                .map(|s| s.to_string())
        });
    TopicChoice {
        actual,
        reference,
        pose,
        pose_reference,
    }
}

pub(super) fn json_names(p: &BTreeMap<String, String>) -> Option<Vec<String>> {
    p.get("joint_names")
        .and_then(|v| serde_json::from_str(v).ok())
}

pub(super) fn first_names(log: &Log, topic: &str) -> Result<Vec<String>> {
    let (_, ch) = feed_of(log, topic, Role::Actual, &[])?;
    let schema = schema_of(log, ch)?;
    let mut stream = log
        .messages(&MessageFilter::new().topic(topic))
        .map_err(|e| anyhow!("{e}"))?;
    while let Some(m) = stream.next() {
        let m = match m {
            Ok(m) => m,
            Err(e) if e.is_cancelled() => return Err(e.into()),
            Err(_) => continue,
        };
        if m.channel.id == ch.id {
            if let Some(names) = TopicFeed::names_in(&schema, m.data) {
                return Ok(names);
            }
        }
    }
    bail!(
        "{}: topic {topic} has no readable message to take joint names from; pass --joints",
        log.path.display()
    )
}
