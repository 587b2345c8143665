//! Turns decoded messages of the types `analyze` understands into analyzer
//! samples, by their schemas: sensor_msgs/msg/JointState,
//! trajectory_msgs/msg/JointTrajectory, control_msgs/msg/
//! JointTrajectoryControllerState (Jazzy's reference/feedback/output and
//! Humble's desired/actual), and geometry_msgs/msg/PoseStamped. Fields are
//! read with the CDR [`Extractor`] (no per-message allocation); joints are
//! matched by name. Times: the header stamp when it is set, else the log
//! time, in s from `t0_ns`.

use crate::cdr::{Extracted, Extractor};
use crate::metrics::Analyzer;
use crate::ros2msg::Schema;

/// Where decoded samples go (the [`Analyzer`], the figure series, or both).
/// Times s; joint vectors in the analyzed joints' order, NaN where a
/// message lacks a joint; empty slices where a field is absent.
pub trait Sink {
    /// A measured joint state.
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]);
    /// A joint reference.
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]);
    /// A commanded torque, N m.
    fn commanded_torque(&mut self, t: f64, tau: &[f64]);
    /// An actual tool pose (x, y, alpha).
    fn pose(&mut self, t: f64, x: &[f64; 3]);
    /// A desired tool pose.
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]);
    /// A desired tool twist (xdot, ydot, alphadot).
    fn twist_reference(&mut self, _t: f64, _v: &[f64; 3]) {}
}

impl Sink for Analyzer {
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        Analyzer::actual(self, t, q, qd, qdd, tau)
    }
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        Analyzer::reference(self, t, q, qd, qdd)
    }
    fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        Analyzer::commanded_torque(self, t, tau)
    }
    fn pose(&mut self, t: f64, x: &[f64; 3]) {
        Analyzer::pose(self, t, x)
    }
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        Analyzer::pose_reference(self, t, x)
    }
}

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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    JointState,
    JointTrajectory,
    ControllerState,
    Pose,
    Twist,
}

/// Reads one topic's messages into an [`Analyzer`].
pub struct TopicFeed {
    /// The topic.
    pub topic: String,
    role: Role,
    kind: Kind,
    ex: Extractor,
    out: Extracted,
    joints: Vec<String>,
    names_cache: Vec<String>,
    /// The same names as bytes, as in the message.
    names_raw: Vec<Vec<u8>>,
    /// Where the names were in the last message, and its bytes from the
    /// first name's start to the last one's end: a message with the same
    /// spans and the same bytes there has the same names.
    names_spans: Vec<(usize, usize)>,
    names_block: Vec<u8>,
    map: Vec<Option<usize>>,
    last_alpha: Option<f64>,
    /// Messages fed.
    pub messages: u64,
    /// Messages whose joint names matched none of the analyzed joints.
    pub unmatched: u64,
    /// Whether commanded torques come from this topic (a reference's or a
    /// controller state's effort).
    pub gives_torque: bool,
    buf: [Vec<f64>; 4],
}

/// Types `analyze` understands, for messages.
pub const SUPPORTED: &[&str] = &[
    "sensor_msgs/msg/JointState",
    "trajectory_msgs/msg/JointTrajectory",
    "control_msgs/msg/JointTrajectoryControllerState",
    "geometry_msgs/msg/PoseStamped",
];

/// The kind of `type_name`, either spelling (`pkg/msg/Type`, `pkg/Type`).
fn kind_of(type_name: &str) -> Option<Kind> {
    match crate::msgdefs::full_name(type_name).as_ref() {
        "sensor_msgs/msg/JointState" => Some(Kind::JointState),
        "trajectory_msgs/msg/JointTrajectory" => Some(Kind::JointTrajectory),
        "control_msgs/msg/JointTrajectoryControllerState" => Some(Kind::ControllerState),
        "geometry_msgs/msg/PoseStamped" => Some(Kind::Pose),
        "geometry_msgs/msg/TwistStamped" => Some(Kind::Twist),
        _ => None,
    }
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
        let kind = kind_of(schema.name()).ok_or_else(|| {
            format!(
                "topic {topic} has type {}, which analyze does not understand (it reads {})",
                schema.name(),
                SUPPORTED.join(", ")
            )
        })?;
        let ok = match role {
            Role::Pose | Role::PoseReference => kind == Kind::Pose,
            Role::TwistReference => kind == Kind::Twist,
            Role::Actual | Role::Reference => matches!(
                kind,
                Kind::JointState | Kind::JointTrajectory | Kind::ControllerState
            ),
            Role::Both => kind == Kind::ControllerState,
        };
        if !ok {
            return Err(format!(
                "topic {topic} has type {}, which can't serve as the {role:?} topic",
                schema.name()
            ));
        }
        let has = |f: &str| schema.top().field(f).is_some();
        let paths: Vec<String> = match kind {
            Kind::JointState => ["name", "position", "velocity", "effort"]
                .map(String::from)
                .to_vec(),
            Kind::JointTrajectory => [
                "joint_names",
                "points[*].positions",
                "points[*].velocities",
                "points[*].accelerations",
                "points[*].effort",
            ]
            .map(String::from)
            .to_vec(),
            Kind::ControllerState => {
                let (r, a) = if has("reference") {
                    ("reference", "feedback")
                } else {
                    ("desired", "actual")
                };
                let out = if has("output") { "output" } else { r };
                let p = if role == Role::Reference { r } else { a };
                let mut v = vec![
                    "joint_names".to_string(),
                    format!("{p}.positions"),
                    format!("{p}.velocities"),
                    format!("{p}.accelerations"),
                    format!("{out}.effort"),
                ];
                if role == Role::Both {
                    v.extend([
                        format!("{r}.positions"),
                        format!("{r}.velocities"),
                        format!("{r}.accelerations"),
                    ]);
                }
                v
            }
            Kind::Pose => [
                "pose.position.x",
                "pose.position.y",
                "pose.orientation.x",
                "pose.orientation.y",
                "pose.orientation.z",
                "pose.orientation.w",
            ]
            .map(String::from)
            .to_vec(),
            Kind::Twist => ["twist.linear.x", "twist.linear.y", "twist.angular.z"]
                .map(String::from)
                .to_vec(),
        };
        let mut all = vec![
            "header.stamp.sec".to_string(),
            "header.stamp.nanosec".to_string(),
        ];
        all.extend(paths);
        let ex = Extractor::new(schema, &all).map_err(|e| format!("topic {topic}: {e}"))?;
        let gives_torque = match (kind, role) {
            (Kind::JointTrajectory, Role::Reference)
            | (Kind::ControllerState, Role::Reference | Role::Both) => true,
            _ => false,
        };
        Ok(TopicFeed {
            topic: topic.to_string(),
            role,
            kind,
            ex,
            out: Extracted::new(),
            joints: joints.to_vec(),
            names_cache: Vec::new(),
            names_raw: Vec::new(),
            names_spans: Vec::new(),
            names_block: Vec::new(),
            map: Vec::new(),
            last_alpha: None,
            messages: 0,
            unmatched: 0,
            gives_torque,
            buf: Default::default(),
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

    /// The joint map for this message's names: recomputed only when the
    /// names differ from the last message's (compared as raw bytes, no
    /// allocation per message).
    fn update_map(&mut self, data: &[u8]) {
        let spans = self.out.spans(2);
        let block = match (spans.first(), spans.last()) {
            (Some(&(start, _)), Some(&(last, len))) => data.get(start..last + len),
            _ => Some(&[][..]),
        };
        if !self.map.is_empty()
            && spans == self.names_spans.as_slice()
            && block == Some(self.names_block.as_slice())
        {
            return;
        }
        self.names_spans.clear();
        self.names_spans.extend_from_slice(spans);
        self.names_block.clear();
        self.names_block
            .extend_from_slice(block.unwrap_or_default());
        let names = self.out.string_bytes(2, data);
        if names.len() == self.names_raw.len()
            && !self.map.is_empty()
            && names.zip(&self.names_raw).all(|(a, b)| a == b.as_slice())
        {
            return;
        }
        self.names_raw = self.out.string_bytes(2, data).map(<[u8]>::to_vec).collect();
        self.names_cache = self.out.strings(2, data).map(|s| s.into_owned()).collect();
        self.map = if self.names_cache.is_empty() {
            (0..self.joints.len()).map(Some).collect()
        } else {
            self.joints
                .iter()
                .map(|j| self.names_cache.iter().position(|n| n == j))
                .collect()
        };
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
        let t = seconds_since(sec, nsec, log_time_ns, t0_ns);
        if self.kind == Kind::Twist {
            a.twist_reference(
                t,
                &[self.out.scalar(2), self.out.scalar(3), self.out.scalar(4)],
            );
            return Ok(());
        }
        if self.kind == Kind::Pose {
            let (qx, qy, qz, qw) = (
                self.out.scalar(4),
                self.out.scalar(5),
                self.out.scalar(6),
                self.out.scalar(7),
            );
            let mut alpha = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
            if let Some(prev) = self.last_alpha {
                alpha = prev
                    + (alpha - prev + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            if alpha.is_finite() {
                self.last_alpha = Some(alpha);
            }
            let x = [self.out.scalar(2), self.out.scalar(3), alpha];
            match self.role {
                Role::PoseReference => a.pose_reference(t, &x),
                _ => a.pose(t, &x),
            }
            return Ok(());
        }
        self.update_map(data);
        if self.map.iter().all(Option::is_none) {
            self.unmatched += 1;
            return Ok(());
        }
        let n = self.joints.len();
        let width = self.names_cache.len().max(n);
        // Multi-point trajectories: each point holds `width` values per field.
        let points = if self.kind == Kind::JointTrajectory {
            (self.out.numbers(3).len() / width.max(1)).max(1)
        } else {
            1
        };
        for p in 0..points {
            let pick = |buf: &mut Vec<f64>, src: &[f64], map: &[Option<usize>]| {
                buf.clear();
                if src.len() >= width * (p + 1) {
                    buf.extend(
                        map.iter()
                            .map(|m| m.map_or(f64::NAN, |i| src[p * width + i])),
                    );
                }
            };
            let [q, qd, qdd, tau] = &mut self.buf;
            pick(q, self.out.numbers(3), &self.map);
            pick(qd, self.out.numbers(4), &self.map);
            let (qdd_slot, tau_slot) = if self.kind == Kind::JointState {
                (usize::MAX, 5)
            } else {
                (5, 6)
            };
            pick(
                qdd,
                if qdd_slot == usize::MAX {
                    &[]
                } else {
                    self.out.numbers(qdd_slot)
                },
                &self.map,
            );
            pick(tau, self.out.numbers(tau_slot), &self.map);
            if q.len() < n {
                continue;
            }
            match self.role {
                Role::Actual => a.actual(t, q, qd, qdd, tau),
                Role::Reference => a.reference(t, q, qd, qdd),
                Role::Both => {
                    a.actual(t, q, qd, qdd, &[]);
                    let [rq, rqd, rqdd, _] = &mut self.buf;
                    pick(rq, self.out.numbers(7), &self.map);
                    pick(rqd, self.out.numbers(8), &self.map);
                    pick(rqdd, self.out.numbers(9), &self.map);
                    if rq.len() >= n {
                        a.reference(t, rq, rqd, rqdd);
                    }
                }
                _ => {}
            }
            if self.gives_torque && self.buf[3].len() >= n {
                a.commanded_torque(t, &self.buf[3]);
            }
        }
        Ok(())
    }
}

/// The time of a message in s since `t0_ns`: its header stamp (`sec`,
/// `nsec`, as the extractor read them) when set and finite, else its log
/// time. Computed in i64 where every step fits, which gives the same
/// integer, so the same f64, as the i128 computation; i128 only otherwise.
#[inline]
fn seconds_since(sec: f64, nsec: f64, log_time_ns: u64, t0_ns: u64) -> f64 {
    let stamped = sec.is_finite() && nsec.is_finite() && (sec != 0.0 || nsec != 0.0);
    // Below 2^62 in magnitude, `as i64` truncates as `as i128` does.
    const FITS: f64 = 4.6e18;
    let fast = if stamped {
        if nsec.abs() < FITS && sec.abs() < FITS {
            (sec as i64)
                .checked_mul(1_000_000_000)
                .and_then(|s| s.checked_add(nsec as i64))
        } else {
            None
        }
    } else {
        i64::try_from(log_time_ns).ok()
    };
    match (fast, i64::try_from(t0_ns)) {
        (Some(ns), Ok(t0)) => match ns.checked_sub(t0) {
            Some(d) => d as f64 * 1e-9,
            None => seconds_since_wide(stamped, sec, nsec, log_time_ns, t0_ns),
        },
        _ => seconds_since_wide(stamped, sec, nsec, log_time_ns, t0_ns),
    }
}

/// [`seconds_since`] in i128, for times i64 cannot hold.
#[inline(never)]
fn seconds_since_wide(stamped: bool, sec: f64, nsec: f64, log_time_ns: u64, t0_ns: u64) -> f64 {
    let stamp_ns = if stamped {
        sec as i64 as i128 * 1_000_000_000 + nsec as i128
    } else {
        log_time_ns as i128
    };
    (stamp_ns - t0_ns as i128) as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::{seconds_since, seconds_since_wide};

    #[test]
    fn message_times_in_i64_are_those_in_i128() {
        let secs = [
            0.0,
            1.0,
            -1.0,
            1.7e9,
            9.2e9,
            9.3e9,
            -9.3e9,
            4.6e18,
            1e19,
            f64::NAN,
            f64::INFINITY,
        ];
        let nsecs = [
            0.0,
            5.0,
            999_999_999.0,
            1.5,
            -3.0,
            4.6e18,
            9.3e18,
            1e30,
            f64::NAN,
        ];
        let times = [
            0,
            1,
            1_700_000_000_000_000_000,
            i64::MAX as u64,
            i64::MAX as u64 + 1,
            u64::MAX,
        ];
        for &sec in &secs {
            for &nsec in &nsecs {
                for &log in &times {
                    for &t0 in &times {
                        let stamped =
                            sec.is_finite() && nsec.is_finite() && (sec != 0.0 || nsec != 0.0);
                        let fast = seconds_since(sec, nsec, log, t0);
                        let wide = seconds_since_wide(stamped, sec, nsec, log, t0);
                        assert_eq!(fast.to_bits(), wide.to_bits(), "{sec} {nsec} {log} {t0}");
                    }
                }
            }
        }
    }
}
