//! One pass over a log for `analyze`, `figures` and `report`: decides which
//! topics hold the actual state, the reference and the tool pose (the
//! `pumalab` metadata record, flags, or the message types), reads the run's
//! parameters, model and scenario from the file, streams the messages once
//! into the [`Analyzer`] (and, when asked, the bounded plot series of a
//! [`RunData`]), and returns a [`RunReport`], whose JSON is `analyze --json`.

use std::collections::BTreeMap;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use serde::Serialize;

use crate::feed::{Role, Sink, TopicFeed};
use crate::ingest::{Channel, Log, MessageFilter};
use crate::metrics::pairing::Pairer;
use crate::metrics::{Analysis, Analyzer, Config, Limits};
use crate::ros2msg::Schema;
use crate::series::{PathBuilder, RunData, Signal, SignalBuilder};

/// Which topics to read, and overrides of what the file says.
#[derive(Debug, Clone, Default)]
pub struct AnalyzeOptions {
    /// Actual joint-state topic.
    pub actual: Option<String>,
    /// Joint reference topic.
    pub reference: Option<String>,
    /// Actual tool pose topic (geometry_msgs/msg/PoseStamped).
    pub pose: Option<String>,
    /// Desired tool pose topic.
    pub pose_reference: Option<String>,
    /// Joints to analyze, by name.
    pub joints: Option<Vec<String>>,
    /// Limit overrides: one value for all joints or one per joint.
    pub limits: Limits,
    /// A model (built-in name or file) for singularity measures of logs
    /// that carry none.
    pub model: Option<String>,
    /// Collect plot series (figure width in columns); None: analysis only.
    pub series_columns: Option<usize>,
    /// Bound of the lag search, s (None: the default, tied to the
    /// reference's period; see [`crate::metrics::stats::PairSeries::lag`]).
    pub max_lag_s: Option<f64>,
}

/// The topics analyzed.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TopicChoice {
    /// Actual joint state.
    pub actual: Option<String>,
    /// Joint reference.
    pub reference: Option<String>,
    /// Actual pose.
    pub pose: Option<String>,
    /// Desired pose.
    pub pose_reference: Option<String>,
}

/// `analyze`'s result for one log (the JSON of `analyze --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// The path analyzed.
    pub source: String,
    /// Run name: the scenario, or the file stem.
    pub name: String,
    /// Log duration, s.
    pub duration_s: f64,
    /// First and last log time, ns.
    pub start_ns: u64,
    /// Last log time, ns.
    pub end_ns: u64,
    /// Messages decoded.
    pub messages: u64,
    /// Whether part of the input could not be read (truncated or damaged
    /// file, damaged attachment, messages that do not decode).
    pub partial: bool,
    /// The topics used.
    pub topics: TopicChoice,
    /// Joint names.
    pub joints: Vec<String>,
    /// Limits used (rad, rad/s, rad/s^2, rad/s^3, N m).
    pub limits: Limits,
    /// The run's parameters from the file (pumalab metadata).
    pub parameters: BTreeMap<String, String>,
    /// The results.
    #[serde(flatten)]
    pub analysis: Analysis,
}

/// The `pumalab` metadata record, if the log has one.
pub fn parameters(log: &Log) -> BTreeMap<String, String> {
    log.files
        .iter()
        .flat_map(|f| f.metadata.iter())
        .find(|m| m.name == pumalab::record::METADATA_NAME)
        .map(|m| m.metadata.clone())
        .unwrap_or_default()
}

/// The data of attachment `name` (the first file that has it).
pub fn attachment(log: &Log, name: &str) -> Result<Option<Vec<u8>>> {
    for f in &log.files {
        let Some(idx) = f.attachments.iter().find(|a| a.name == name) else {
            continue;
        };
        if idx
            .offset
            .checked_add(idx.length)
            .is_none_or(|end| end > f.size_bytes)
        {
            bail!(
                "{}: attachment {name} at offset {} runs past the end of the file",
                f.path.display(),
                idx.offset
            );
        }
        let mut file =
            std::fs::File::open(&f.path).with_context(|| f.path.display().to_string())?;
        file.seek(SeekFrom::Start(idx.offset))
            .with_context(|| f.path.display().to_string())?;
        let mut buf = vec![0u8; idx.length as usize];
        file.read_exact(&mut buf)
            .with_context(|| format!("{}: reading attachment {name}", f.path.display()))?;
        let local = mcap::records::AttachmentIndex {
            offset: 0,
            ..idx.clone()
        };
        let a = mcap::read::attachment(&buf, &local).map_err(|e| {
            anyhow!(
                "{}: attachment {name} at offset {}: {e}",
                f.path.display(),
                idx.offset
            )
        })?;
        return Ok(Some(a.data.into_owned()));
    }
    Ok(None)
}

fn json_vec(p: &BTreeMap<String, String>, key: &str) -> Option<Vec<f64>> {
    p.get(key).and_then(|v| serde_json::from_str(v).ok())
}

fn schema_of(log: &Log, ch: &Channel) -> Result<Schema> {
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
fn feed_of<'a>(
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

fn topics_of_type<'a>(log: &'a Log, suffix: &str) -> Vec<&'a str> {
    log.channels
        .iter()
        .filter(|c| {
            c.type_name()
                .is_some_and(|t| t.replace("/msg/", "/") == suffix)
        })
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
    let states = topics_of_type(log, "sensor_msgs/JointState");
    let trajs = topics_of_type(log, "trajectory_msgs/JointTrajectory");
    let ctrl = topics_of_type(log, "control_msgs/JointTrajectoryControllerState");
    let poses = topics_of_type(log, "geometry_msgs/PoseStamped");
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

fn merge(
    file: Option<Vec<f64>>,
    flag: &Option<Vec<f64>>,
    n: usize,
    name: &str,
) -> Result<Option<Vec<f64>>> {
    match flag {
        Some(v) if v.len() == 1 => Ok(Some(vec![v[0]; n])),
        Some(v) if v.len() == n => Ok(Some(v.clone())),
        Some(v) => bail!(
            "--{name}: give one value or {n} (one per joint), got {}",
            v.len()
        ),
        None => Ok(file.filter(|v| v.len() == n)),
    }
}

/// The figure series of one run, filled from the same samples as the analysis.
struct SeriesSink {
    /// Circle centre (m) and radius (m) of a circle run, for beta(t).
    circle: Option<([f64; 2], f64)>,
    last_beta: Option<f64>,
    cols: usize,
    dur: f64,
    sig: Vec<(&'static str, SignalBuilder)>,
    jsig: Vec<(&'static str, Vec<SignalBuilder>)>,
    pose_pairs: Pairer,
    /// Pairs q with q_d for the joint errors `e_q{j}`.
    joint_pairs: Pairer,
    /// The number of joints paired.
    joint_pairs_width: usize,
    /// (t, e_1 .. e_n) of the pairs completed by a sample, reused.
    joint_errs: Vec<f64>,
    path: PathBuilder,
    path_d: PathBuilder,
}

impl SeriesSink {
    /// A named signal (linear lookup: a handful of static names, no
    /// allocation per sample).
    fn push(&mut self, name: &'static str, t: f64, y: f64) {
        let (cols, dur) = (self.cols, self.dur);
        let i = match self.sig.iter().position(|(n, _)| *n == name) {
            Some(i) => i,
            None => {
                self.sig.push((name, SignalBuilder::new(0.0, dur, cols)));
                self.sig.len() - 1
            }
        };
        self.sig[i].1.push(t, y);
    }
    /// Per-joint signals `{prefix}{j + 1}`.
    fn joints(&mut self, prefix: &'static str, t: f64, v: &[f64]) {
        let (cols, dur) = (self.cols, self.dur);
        let i = match self.jsig.iter().position(|(n, _)| *n == prefix) {
            Some(i) => i,
            None => {
                self.jsig.push((prefix, Vec::new()));
                self.jsig.len() - 1
            }
        };
        let builders = &mut self.jsig[i].1;
        while builders.len() < v.len() {
            builders.push(SignalBuilder::new(0.0, dur, cols));
        }
        for (b, x) in builders.iter_mut().zip(v) {
            b.push(t, *x);
        }
    }
}

impl Sink for SeriesSink {
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        self.joints("q", t, q);
        self.joints("qd", t, qd);
        self.joints("qdd", t, qdd);
        self.joints("tau", t, tau);
        let mut errs = std::mem::take(&mut self.joint_errs);
        self.joint_pairs
            .actual(t, q, &mut |p| push_errors(&mut errs, p));
        self.joint_errors(errs);
    }
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.joints("q_d", t, q);
        self.joints("qd_d", t, qd);
        self.joints("qdd_d", t, qdd);
        let mut errs = std::mem::take(&mut self.joint_errs);
        self.joint_pairs
            .reference(t, q, &mut |p| push_errors(&mut errs, p));
        self.joint_errors(errs);
    }
    fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        self.joints("tau_cmd", t, tau);
    }
    fn pose(&mut self, t: f64, x: &[f64; 3]) {
        for (k, v) in ["x", "y", "alpha"].iter().zip(x) {
            self.push(k, t, *v);
        }
        self.path.push(x[0], x[1]);
        let mut errs = Vec::new();
        self.pose_pairs.actual(t, x, &mut |(t, a, r)| {
            errs.push((t, [r[0] - a[0], r[1] - a[1], r[2] - a[2]]))
        });
        self.errors(errs);
    }
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        for (k, v) in ["x_d", "y_d", "alpha_d"].iter().zip(x) {
            self.push(k, t, *v);
        }
        self.path_d.push(x[0], x[1]);
        if let Some((c, _)) = self.circle {
            let mut b = (x[1] - c[1]).atan2(x[0] - c[0]);
            if let Some(p) = self.last_beta {
                b = p + (b - p + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                    - std::f64::consts::PI;
            }
            self.last_beta = Some(b);
            self.push("beta_d", t, b);
        }
        let mut errs = Vec::new();
        self.pose_pairs.reference(t, x, &mut |(t, a, r)| {
            errs.push((t, [r[0] - a[0], r[1] - a[1], r[2] - a[2]]))
        });
        self.errors(errs);
    }
    fn twist_reference(&mut self, t: f64, v: &[f64; 3]) {
        self.push("xd_d", t, v[0]);
        self.push("yd_d", t, v[1]);
        if let Some((_, r)) = self.circle {
            self.push("betadot_d", t, (v[0] * v[0] + v[1] * v[1]).sqrt() / r);
        }
    }
}

/// Appends `t, r - a ...` of a pair to `out`.
fn push_errors(out: &mut Vec<f64>, (t, a, r): crate::metrics::pairing::Pair) {
    out.push(t);
    out.extend(r.iter().zip(a).map(|(r, a)| r - a));
}

impl SeriesSink {
    /// The joint errors `e_q{j} = q_d{j} - q{j}` of `errs` (as
    /// [`push_errors`] wrote them); keeps the buffer.
    fn joint_errors(&mut self, mut errs: Vec<f64>) {
        let width = self.joint_pairs_width + 1;
        for e in errs.chunks_exact(width) {
            self.joints("e_q", e[0], &e[1..]);
        }
        errs.clear();
        self.joint_errs = errs;
    }

    fn errors(&mut self, errs: Vec<(f64, [f64; 3])>) {
        for (t, e) in errs {
            let alpha = (e[2] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            self.push("e_x", t, e[0]);
            self.push("e_y", t, e[1]);
            self.push("e_alpha", t, alpha);
        }
    }
}

struct Tee<'a>(&'a mut Analyzer, Option<&'a mut SeriesSink>);

impl Sink for Tee<'_> {
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        Sink::actual(self.0, t, q, qd, qdd, tau);
        if let Some(s) = &mut self.1 {
            s.actual(t, q, qd, qdd, tau);
        }
    }
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        Sink::reference(self.0, t, q, qd, qdd);
        if let Some(s) = &mut self.1 {
            s.reference(t, q, qd, qdd);
        }
    }
    fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        Sink::commanded_torque(self.0, t, tau);
        if let Some(s) = &mut self.1 {
            s.commanded_torque(t, tau);
        }
    }
    fn pose(&mut self, t: f64, x: &[f64; 3]) {
        Sink::pose(self.0, t, x);
        if let Some(s) = &mut self.1 {
            s.pose(t, x);
        }
    }
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        Sink::pose_reference(self.0, t, x);
        if let Some(s) = &mut self.1 {
            s.pose_reference(t, x);
        }
    }
    fn twist_reference(&mut self, t: f64, v: &[f64; 3]) {
        if let Some(s) = &mut self.1 {
            s.twist_reference(t, v);
        }
    }
}

/// Analyzes `log` in one pass; with `opts.series_columns`, also returns the
/// plot series of the run.
pub fn analyze_log(log: &Log, opts: &AnalyzeOptions) -> Result<(RunReport, Option<RunData>)> {
    let path = log.path.display().to_string();
    let params = parameters(log);
    let topics = choose_topics(log, opts, &params);
    for (flag, t) in [
        ("actual", &opts.actual),
        ("reference", &opts.reference),
        ("pose", &opts.pose),
        ("pose-reference", &opts.pose_reference),
    ] {
        if let Some(t) = t {
            if !log.channels.iter().any(|c| &c.topic == t) {
                bail!(
                    "{path}: --{flag} {t}: no such topic; the log has: {}",
                    log.topics().join(", ")
                );
            }
        }
    }
    let Some(actual_topic) = topics.actual.clone() else {
        bail!("{path}: no joint-state topic found (sensor_msgs/msg/JointState, trajectory_msgs/msg/JointTrajectory or control_msgs/msg/JointTrajectoryControllerState); name one with --actual. The log has: {}", log.topics().join(", "));
    };
    let (start_ns, end_ns) = log.time_range_ns().unwrap_or((0, 0));
    // Joint names: flag, metadata, or the first actual message.
    let joints: Vec<String> = match (&opts.joints, json_names(&params)) {
        (Some(j), _) => j.clone(),
        (None, Some(j)) => j,
        (None, None) => first_names(log, &actual_topic)?,
    };
    if joints.is_empty() {
        bail!("{path}: topic {actual_topic} names no joints; pass --joints");
    }
    let n = joints.len();
    let l = &opts.limits;
    let limits = Limits {
        q_min: merge(json_vec(&params, "limits.q_min_rad"), &l.q_min, n, "q-min")?,
        q_max: merge(json_vec(&params, "limits.q_max_rad"), &l.q_max, n, "q-max")?,
        qd_max: merge(
            json_vec(&params, "limits.qd_max_radps"),
            &l.qd_max,
            n,
            "qd-max",
        )?,
        qdd_max: merge(
            json_vec(&params, "limits.qdd_max_radps2"),
            &l.qdd_max,
            n,
            "qdd-max",
        )?,
        qddd_max: merge(None, &l.qddd_max, n, "qddd-max")?,
        tau_max: merge(
            json_vec(&params, "limits.tau_max_nm"),
            &l.tau_max,
            n,
            "tau-max",
        )?,
    };
    // A damaged attachment costs the model (singularity measures) or the
    // scenario (via points in figures), not the analysis.
    let mut early_warnings = Vec::new();
    let mut partial = log.is_partial();
    let mut read_attachment = |name: &str| match attachment(log, name) {
        Ok(a) => a,
        Err(e) => {
            early_warnings.push(format!("{e:#}; analyzing without it"));
            None
        }
    };
    let model_bytes = read_attachment("model.toml");
    let scenario_bytes = read_attachment("scenario.toml");
    let model = match (&opts.model, model_bytes) {
        (Some(spec), _) => Some(load_model(spec)?),
        (None, Some(bytes)) => match pumalab::model::Model::from_toml_str(
            &String::from_utf8_lossy(&bytes),
            "attachment model.toml",
        ) {
            Ok(m) => Some(m),
            Err(e) => {
                early_warnings.push(format!("{e}; analyzing without the model"));
                None
            }
        },
        (None, None) => None,
    };
    let scenario = scenario_bytes.and_then(|bytes| {
        pumalab::scenario::Scenario::from_toml_str(
            &String::from_utf8_lossy(&bytes),
            "attachment scenario.toml",
            None,
            &[],
        )
        .ok()
    });
    let mut analyzer = Analyzer::new(Config {
        joints: joints.clone(),
        limits: limits.clone(),
        model: model.clone().filter(|_| n == 3),
        max_lag_s: opts.max_lag_s,
    });
    partial |= !early_warnings.is_empty();
    for w in early_warnings {
        analyzer.warn(w);
    }

    // Feeds, one per topic and role.
    let both = topics.reference.as_deref() == Some(actual_topic.as_str());
    // With the type each feed reads.
    let mut feeds: Vec<(TopicFeed, Option<String>)> = Vec::new();
    let add =
        |feeds: &mut Vec<(TopicFeed, Option<String>)>, topic: &str, role: Role| -> Result<()> {
            let (feed, ch) = feed_of(log, topic, role, &joints)?;
            feeds.push((feed, ch.type_name().map(str::to_string)));
            Ok(())
        };
    add(
        &mut feeds,
        &actual_topic,
        if both { Role::Both } else { Role::Actual },
    )?;
    if let Some(r) = topics.reference.as_deref().filter(|_| !both) {
        add(&mut feeds, r, Role::Reference)?;
    }
    if let Some(p) = &topics.pose {
        add(&mut feeds, p, Role::Pose)?;
    }
    if let Some(p) = &topics.pose_reference {
        add(&mut feeds, p, Role::PoseReference)?;
    }
    let twist_desired = if opts.series_columns.is_some() {
        params
            .get("topics")
            .and_then(|t| serde_json::from_str::<BTreeMap<String, String>>(t).ok())
            .and_then(|m| {
                m.get("twist_desired")
                    .and_then(|v| v.split('|').next().map(str::to_string))
            })
    } else {
        None
    };
    if let Some(t) = twist_desired
        .as_deref()
        .filter(|t| log.channels.iter().any(|c| c.topic == *t))
    {
        add(&mut feeds, t, Role::TwistReference)?;
    }

    let duration_s = end_ns.saturating_sub(start_ns) as f64 * 1e-9;
    let mut series = opts.series_columns.map(|cols| {
        let expect = |t: &Option<String>| {
            t.as_ref()
                .and_then(|t| log.channels.iter().find(|c| &c.topic == t))
                .map_or(0, |c| c.message_count)
        };
        let circle = json_vec(&params, "circle.centre_m")
            .filter(|c| c.len() == 2)
            .zip(
                params
                    .get("circle.radius_m")
                    .and_then(|r| r.parse::<f64>().ok()),
            )
            .map(|(c, r)| ([c[0], c[1]], r));
        SeriesSink {
            circle,
            last_beta: None,
            cols,
            dur: duration_s,
            sig: Vec::new(),
            jsig: Vec::new(),
            pose_pairs: Pairer::new(3),
            joint_pairs: Pairer::new(n),
            joint_pairs_width: n,
            joint_errs: Vec::new(),
            path: PathBuilder::new(expect(&topics.pose)),
            path_d: PathBuilder::new(expect(&topics.pose_reference)),
        }
    });
    let mut wanted: Vec<String> = feeds.iter().map(|(f, _)| f.topic.clone()).collect();
    wanted.dedup();
    let mut stream = log
        .messages(&MessageFilter::new().topics(wanted))
        .map_err(|e| anyhow!("{e}"))?;
    let mut messages = 0u64;
    let mut decode_errors: BTreeMap<String, (u64, String)> = BTreeMap::new();
    // Messages on an analyzed topic of another type than the one analyzed:
    // (topic, their type) -> (count, the type analyzed).
    let mut other_types: BTreeMap<(String, String), (u64, String)> = BTreeMap::new();
    while let Some(m) = stream.next() {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                partial = true;
                analyzer.warn(e.to_string());
                continue;
            }
        };
        let mut tee = Tee(&mut analyzer, series.as_mut());
        let (mut fed, mut not_fed) = (false, None);
        for (f, ty) in feeds.iter_mut().filter(|(f, _)| f.topic == m.channel.topic) {
            if m.channel.type_name() != ty.as_deref() {
                not_fed = ty.clone();
                continue;
            }
            fed = true;
            if let Err(e) = f.feed(&mut tee, m.data, m.log_time_ns, start_ns) {
                let entry = decode_errors
                    .entry(f.topic.clone())
                    .or_insert_with(|| (0, format!("(log time {} ns): {e}", m.log_time_ns)));
                entry.0 += 1;
            }
        }
        if fed {
            messages += 1;
        } else {
            let key = (
                m.channel.topic.clone(),
                m.channel.type_name().unwrap_or("(no schema)").to_string(),
            );
            other_types
                .entry(key)
                .or_insert((0, not_fed.unwrap_or_default()))
                .0 += 1;
        }
    }
    for e in stream.take_issues() {
        analyzer.warn(e.to_string());
    }
    // A corrupt chunk found while reading (the summary looked fine).
    partial |= !stream.stats().lost.is_empty();
    for ((topic, other), (count, ty)) in other_types {
        analyzer.warn(format!(
            "{count} messages on {topic} are {other}, not {ty}, and were skipped"
        ));
    }
    partial |= !decode_errors.is_empty();
    for (topic, (count, first)) in decode_errors {
        analyzer.warn(format!(
            "{count} messages on {topic} could not be decoded and were skipped; the first {first}"
        ));
    }
    for (f, _) in &feeds {
        if f.unmatched > 0 {
            analyzer.warn(format!(
                "{} messages on {} named none of the joints {}",
                f.unmatched,
                f.topic,
                joints.join(", ")
            ));
        }
    }
    // What opening the log found (where each file stops, what the summaries
    // found unreadable or damaged), as every command says it.
    for w in log.warnings() {
        analyzer.warn(w);
    }
    if log.is_partial() {
        analyzer.warn(
            "the log is incomplete (truncated or damaged): the results cover what could be read"
                .into(),
        );
    }
    let name = params.get("scenario").cloned().unwrap_or_else(|| {
        Path::new(&path)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let analysis = analyzer.finish();
    let run = series.map(|s| {
        let mut signals: BTreeMap<String, Signal> = s
            .sig
            .into_iter()
            .map(|(k, b)| (k.to_string(), b.finish()))
            .collect();
        for (prefix, builders) in s.jsig {
            for (j, b) in builders.into_iter().enumerate() {
                signals.insert(format!("{prefix}{}", j + 1), b.finish());
            }
        }
        RunData {
            name: name.clone(),
            parameters: params.clone(),
            model: model.clone(),
            scenario,
            joints: joints.clone(),
            signals,
            path: (!s.path.x.is_empty()).then_some((s.path.x, s.path.y)),
            path_desired: (!s.path_d.x.is_empty()).then_some((s.path_d.x, s.path_d.y)),
            duration_s,
        }
    });
    Ok((
        RunReport {
            source: path,
            name,
            duration_s,
            start_ns,
            end_ns,
            messages,
            partial,
            topics,
            joints,
            limits,
            parameters: params,
            analysis,
        },
        run,
    ))
}

fn json_names(p: &BTreeMap<String, String>) -> Option<Vec<String>> {
    p.get("joint_names")
        .and_then(|v| serde_json::from_str(v).ok())
}

fn first_names(log: &Log, topic: &str) -> Result<Vec<String>> {
    let (_, ch) = feed_of(log, topic, Role::Actual, &[])?;
    let schema = schema_of(log, ch)?;
    let mut stream = log
        .messages(&MessageFilter::new().topic(topic))
        .map_err(|e| anyhow!("{e}"))?;
    while let Some(m) = stream.next() {
        let Ok(m) = m else { continue };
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

/// A model by built-in name or path.
pub fn load_model(spec: &str) -> Result<pumalab::model::Model> {
    if pumalab::model::BUILTIN_MODELS
        .iter()
        .any(|(n, _)| *n == spec)
    {
        return Ok(pumalab::model::Model::builtin(spec)?);
    }
    Ok(pumalab::model::Model::from_file(Path::new(spec))?)
}
