//! One pass over a log for `analyze`, `figures` and `report`: decides which
//! topics hold the actual state, the reference and the tool pose (the
//! `pumalab` metadata record, flags, or the message types), reads the run's
//! parameters, model and scenario from the file, streams the messages once
//! into the [`Analyzer`] (and, when asked, the bounded plot series of a
//! [`RunData`]), and returns a [`RunReport`], whose JSON is `analyze --json`.
//!
//! [`analyze_log`] runs named stages, each in one place: choose the topics
//! and joints ([`topics`]), read the robot description ([`description`]),
//! gather the limits ([`limits`]), read the run's files (model, scenario),
//! build the chain, stream ([`stream`], into the analyzer and the
//! [`sink`]), and summarize into the report and the plot series.

mod description;
mod limits;
mod pipeline;
mod sink;
mod stream;
mod topics;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Result};
use serde::Serialize;

use crate::chain::Chain;
use crate::ingest::Log;
use crate::metrics::pairing::Pairer;
use crate::metrics::{Analysis, Analyzer, Config, Limits};
use crate::series::{PathBuilder, RunData, Signal};
pub use description::{ChainInfo, ROBOT_DESCRIPTION};
use limits::json_vec;
pub use limits::{LimitSource, LimitsSource};
use sink::SeriesSink;
pub use topics::choose_topics;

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
    /// A URDF file for the chain and limits, instead of the log's
    /// `/robot_description`.
    pub urdf: Option<PathBuf>,
    /// The chain's tip link (default: the end of the chain through the
    /// analyzed joints).
    pub tip: Option<String>,
    /// sigma_min threshold for the time near a singularity (None: 0.01).
    pub sigma_threshold: Option<f64>,
    /// Decode on a thread of its own, the statistics on the calling one
    /// (None: when the machine has more than one core). The results are
    /// the same either way.
    pub decode_thread: Option<bool>,
    /// Called now and then while the messages are read (a progress bar).
    pub progress: Option<Progress>,
}

/// A progress callback: (messages read, messages of the topics read, from
/// the log's summary). Called from the decoding thread.
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(u64, u64) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress")
    }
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
    /// Limits used (rad, rad/s, rad/s^2, rad/s^3, N m; null entries: none
    /// for that joint).
    pub limits: Limits,
    /// Where each kind of limit came from: "flag", "metadata", "urdf" or null.
    pub limits_source: LimitsSource,
    /// The URDF chain used (null without one).
    pub kinematics: Option<ChainInfo>,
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
        let a = f
            .read_attachment(idx, log.options().max_record_bytes)
            .map_err(|why| {
                anyhow!(
                    "{}: attachment {name} at offset {}: {why}",
                    f.path.display(),
                    idx.offset
                )
            })?;
        return Ok(Some(a.data.into_owned()));
    }
    Ok(None)
}

/// What the stages before the stream found wrong: warnings for the report,
/// and whether part of the input could not be read.
struct Early {
    warnings: Vec<String>,
    partial: bool,
}

/// Stage: the topics (flags checked against the log) and the actual topic.
fn topics_stage(
    log: &Log,
    opts: &AnalyzeOptions,
    params: &BTreeMap<String, String>,
) -> Result<(TopicChoice, String)> {
    let path = log.path.display();
    let topics = choose_topics(log, opts, params);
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
    Ok((topics, actual_topic))
}

/// Stage: joint names: flag, metadata, or the first actual message.
fn joints_stage(
    log: &Log,
    opts: &AnalyzeOptions,
    params: &BTreeMap<String, String>,
    actual_topic: &str,
) -> Result<Vec<String>> {
    let joints: Vec<String> = match (&opts.joints, topics::json_names(params)) {
        (Some(j), _) => j.clone(),
        (None, Some(j)) => j,
        (None, None) => topics::first_names(log, actual_topic)?,
    };
    if joints.is_empty() {
        bail!(
            "{}: topic {actual_topic} names no joints; pass --joints",
            log.path.display()
        );
    }
    Ok(joints)
}

/// Stage: the run's files (model and scenario attachments). A damaged
/// attachment costs the model (singularity measures) or the scenario (via
/// points in figures), not the analysis.
fn files_stage(
    log: &Log,
    opts: &AnalyzeOptions,
    early: &mut Early,
) -> Result<(
    Option<pumalab::model::Model>,
    Option<pumalab::scenario::Scenario>,
)> {
    let mut read_attachment = |name: &str| match attachment(log, name) {
        Ok(a) => a,
        Err(e) => {
            early.warnings.push(format!("{e:#}; analyzing without it"));
            early.partial = true;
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
                early
                    .warnings
                    .push(format!("{e}; analyzing without the model"));
                early.partial = true;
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
    Ok((model, scenario))
}

/// Stage: the robot description (`--urdf`, else `/robot_description`).
fn description_stage(
    log: &Log,
    opts: &AnalyzeOptions,
    early: &mut Early,
) -> Result<Option<description::Description>> {
    Ok(match &opts.urdf {
        Some(p) => Some(description::from_file(p)?),
        None => description::from_log(log, &mut early.warnings, &mut early.partial),
    })
}

/// The desired twist topic of a pumalab run (for the figures' timing law).
fn twist_desired(params: &BTreeMap<String, String>) -> Option<String> {
    params
        .get("topics")
        .and_then(|t| serde_json::from_str::<BTreeMap<String, String>>(t).ok())
        .and_then(|m| {
            m.get("twist_desired")
                .and_then(|v| v.split('|').next().map(str::to_string))
        })
}

/// Stage: the empty plot series of the run.
fn series_stage(
    log: &Log,
    cols: usize,
    params: &BTreeMap<String, String>,
    topics: &TopicChoice,
    n: usize,
    duration_s: f64,
    tool_chain: Option<Chain>,
) -> SeriesSink {
    let expect = |t: Option<&String>| {
        t.and_then(|t| log.channels.iter().find(|c| &c.topic == t))
            .map_or(0, |c| c.message_count)
    };
    let circle = json_vec(params, "circle.centre_m")
        .filter(|c| c.len() == 2)
        .zip(
            params
                .get("circle.radius_m")
                .and_then(|r| r.parse::<f64>().ok()),
        )
        .map(|(c, r)| ([c[0], c[1]], r));
    let (n_act, n_ref) = (
        expect(topics.actual.as_ref()),
        expect(topics.reference.as_ref()),
    );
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
        path: PathBuilder::new(expect(topics.pose.as_ref())),
        path_d: PathBuilder::new(expect(topics.pose_reference.as_ref())),
        chain: tool_chain,
        tool_xy: PathBuilder::new(n_act),
        tool_xz: PathBuilder::new(n_act),
        tool_xy_d: PathBuilder::new(n_ref),
        tool_xz_d: PathBuilder::new(n_ref),
    }
}

/// Stage: the plot series as [`RunData`].
fn run_data(
    s: SeriesSink,
    name: &str,
    params: &BTreeMap<String, String>,
    model: Option<pumalab::model::Model>,
    scenario: Option<pumalab::scenario::Scenario>,
    joints: &[String],
    duration_s: f64,
) -> RunData {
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
    let xyz = |xy: PathBuilder, xz: PathBuilder| {
        (!xy.x.is_empty() && xy.x.len() == xz.y.len()).then_some([xy.x, xy.y, xz.y])
    };
    RunData {
        name: name.to_string(),
        parameters: params.clone(),
        model,
        scenario,
        joints: joints.to_vec(),
        limits: Limits::default(),
        signals,
        path: (!s.path.x.is_empty()).then_some((s.path.x, s.path.y)),
        path_desired: (!s.path_d.x.is_empty()).then_some((s.path_d.x, s.path_d.y)),
        tool_path: xyz(s.tool_xy, s.tool_xz),
        tool_path_desired: xyz(s.tool_xy_d, s.tool_xz_d),
        duration_s,
    }
}

/// The joints `analyze_log` would analyze (from the options, the file's
/// parameters or the actual topic's first message), without reading on.
pub fn joints(log: &Log, opts: &AnalyzeOptions) -> Result<Vec<String>> {
    let params = parameters(log);
    let (_, actual_topic) = topics_stage(log, opts, &params)?;
    joints_stage(log, opts, &params, &actual_topic)
}

/// Analyzes `log` in one pass; with `opts.series_columns`, also returns the
/// plot series of the run.
pub fn analyze_log(log: &Log, opts: &AnalyzeOptions) -> Result<(RunReport, Option<RunData>)> {
    let path = log.path.display().to_string();
    let params = parameters(log);
    let (topics, actual_topic) = topics_stage(log, opts, &params)?;
    let (start_ns, end_ns) = log.time_range_ns().unwrap_or((0, 0));
    let joints = joints_stage(log, opts, &params, &actual_topic)?;
    let n = joints.len();
    let mut early = Early {
        warnings: Vec::new(),
        partial: log.is_partial(),
    };
    let desc = description_stage(log, opts, &mut early)?;
    let (limits, limits_source) = limits::gather(
        &params,
        &opts.limits,
        desc.as_ref().map(|d| &d.urdf),
        &joints,
        &mut early.warnings,
    )?;
    let (model, scenario) = files_stage(log, opts, &mut early)?;
    let chain = desc
        .as_ref()
        .and_then(|d| description::chain_of(d, &joints, opts.tip.as_deref(), &mut early.warnings));
    // The tool-space error and path from FK where the log has no tool poses.
    let no_poses = topics.pose.is_none() && topics.pose_reference.is_none();
    let tool_chain = chain.as_ref().filter(|_| no_poses).map(|(c, _)| c.clone());
    // Singularity measures: --model, else --urdf, else the model
    // attachment, else /robot_description.
    let model_first = opts.model.is_some() || opts.urdf.is_none();
    let mut analyzer = Analyzer::new(Config {
        joints: joints.clone(),
        limits: limits.clone(),
        model: model.clone().filter(|_| model_first),
        chain: chain.as_ref().map(|(c, _)| c.clone()),
        tool_error: no_poses,
        sigma_threshold: opts.sigma_threshold.unwrap_or(0.0),
        max_lag_s: opts.max_lag_s,
    });
    for w in early.warnings {
        analyzer.warn(w);
    }
    let twist = opts.series_columns.and_then(|_| twist_desired(&params));
    let mut feeds = stream::feeds(log, &topics, &actual_topic, twist.as_deref(), &joints)?;
    let duration_s = end_ns.saturating_sub(start_ns) as f64 * 1e-9;
    let mut series = opts
        .series_columns
        .map(|cols| series_stage(log, cols, &params, &topics, n, duration_s, tool_chain));
    let (messages, stream_partial) = stream::stream(
        log,
        &mut feeds,
        &mut analyzer,
        series.as_mut(),
        start_ns,
        &joints,
        opts.decode_thread
            .unwrap_or_else(pipeline::default_decode_thread),
        opts.progress.as_ref(),
    )?;
    let name = params.get("scenario").cloned().unwrap_or_else(|| {
        Path::new(&path)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let analysis = analyzer.finish();
    // The figures draw the limits the analysis resolved, not a copy of it.
    let run = series.map(|s| RunData {
        limits: limits.clone(),
        ..run_data(s, &name, &params, model, scenario, &joints, duration_s)
    });
    Ok((
        RunReport {
            source: path,
            name,
            duration_s,
            start_ns,
            end_ns,
            messages,
            partial: early.partial | stream_partial,
            topics,
            joints,
            limits,
            limits_source,
            kinematics: chain.map(|(_, info)| info),
            parameters: params,
            analysis,
        },
        run,
    ))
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
