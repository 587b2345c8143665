//! Scenario files (`data/scenarios/*.toml`): which model, initial state,
//! controller and gains, trajectory, duration and servo rate make a run.
//! Loads a built-in by name or a file by path, applies `--set KEY=VALUE`
//! overrides (dotted keys, TOML values) to the TOML before it is typed, and
//! validates everything up front, so that a bad value is refused with the
//! file and key before any simulation starts.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::control::{ControllerKind, Gains};
use crate::error::{Error, Result};
use crate::kinematics::{self, base_from_display, Elbow};
use crate::model::{JointVector, Model, BUILTIN_MODELS};
use crate::sim::{SimOptions, Simulator, Trajectory};
use crate::trajectory::{
    blend_min_time, blend_time, cubic_min_time, CirclePath, Direction, MinTime, TimingLaw,
    ViaSpline,
};

/// The built-in scenarios, by name, with their TOML text (from `data/scenarios/`).
pub const BUILTIN_SCENARIOS: &[(&str, &str)] = &[
    (
        "b1_via_spline",
        include_str!("../data/scenarios/b1_via_spline.toml"),
    ),
    (
        "cubic_test",
        include_str!("../data/scenarios/cubic_test.toml"),
    ),
    ("proj1", include_str!("../data/scenarios/proj1.toml")),
    (
        "proj2_tuned",
        include_str!("../data/scenarios/proj2_tuned.toml"),
    ),
    (
        "proj2_low",
        include_str!("../data/scenarios/proj2_low.toml"),
    ),
    (
        "proj2_high",
        include_str!("../data/scenarios/proj2_high.toml"),
    ),
    ("proj3", include_str!("../data/scenarios/proj3.toml")),
];

/// Longest run a scenario may ask for, s (24 h).
pub const MAX_DURATION_S: f64 = 86_400.0;

/// A scenario file as written (after overrides), before validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Run name.
    pub name: String,
    /// One line on what it shows.
    #[serde(default)]
    pub description: String,
    /// Built-in model name, or a model file path relative to the scenario file.
    pub model: String,
    /// Controller name (see [`ControllerKind`]).
    pub controller: ControllerKind,
    /// Simulated time, s.
    pub duration: f64,
    /// Servo rate, Hz.
    #[serde(default = "default_rate")]
    pub servo_rate: f64,
    /// RK4 steps per servo period.
    #[serde(default = "default_substeps")]
    pub substeps: i64,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialFile,
    /// Gains.
    #[serde(default)]
    pub gains: GainsFile,
    /// Limit overrides.
    #[serde(default)]
    pub limits: LimitsFile,
    /// The reference trajectory.
    pub trajectory: TrajectoryFile,
}

fn default_rate() -> f64 {
    1000.0
}
fn default_substeps() -> i64 {
    1
}

/// `[initial]`: q (rad; absent: the trajectory's start), qd (rad/s), elbow.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialFile {
    /// Initial joint angles, rad.
    pub q: Option<Vec<f64>>,
    /// Initial joint rates, rad/s.
    #[serde(default)]
    pub qd: Option<Vec<f64>>,
    /// Elbow branch for inverse kinematics (operational trajectories).
    #[serde(default)]
    pub elbow: Option<Elbow>,
}

/// `[gains]`: kp and kv, one value for all (`kp = 800` or `kp = [800]`)
/// or one per joint/axis.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainsFile {
    /// Proportional gains.
    #[serde(default, deserialize_with = "one_or_many")]
    pub kp: Vec<f64>,
    /// Derivative gains.
    #[serde(default, deserialize_with = "one_or_many")]
    pub kv: Vec<f64>,
}

fn some_one_or_many<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<Vec<f64>>, D::Error> {
    one_or_many(d).map(Some)
}

/// A number or a list of numbers, as a list.
fn one_or_many<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Vec<f64>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(f64),
        Many(Vec<f64>),
    }
    Ok(
        match OneOrMany::deserialize(d)
            .map_err(|_| serde::de::Error::custom("expected a number or a list of numbers"))?
        {
            OneOrMany::One(v) => vec![v],
            OneOrMany::Many(v) => v,
        },
    )
}

/// `[limits]`: overrides of the model's velocity and acceleration limits.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsFile {
    /// deg/s, one or per joint.
    #[serde(default, deserialize_with = "some_one_or_many")]
    pub qd_max_deg: Option<Vec<f64>>,
    /// deg/s^2, one or per joint.
    #[serde(default, deserialize_with = "some_one_or_many")]
    pub qdd_max_deg: Option<Vec<f64>>,
}

/// `[trajectory]`, tagged by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrajectoryFile {
    /// Hold a set point q (rad).
    Hold {
        /// rad.
        q: Vec<f64>,
    },
    /// Rest-to-rest cubic from the initial q to `goal` (rad); t_f given, or
    /// the minimum from the limits times (1 + margin).
    Cubic {
        /// rad.
        goal: Vec<f64>,
        /// s.
        tf: Option<f64>,
        /// Relative margin on the minimum t_f.
        #[serde(default)]
        margin: f64,
    },
    /// Via points at given times (s), rad.
    ViaSpline {
        /// s.
        times: Vec<f64>,
        /// rad.
        points: Vec<Vec<f64>>,
    },
    /// A circle in the display frame.
    Circle {
        /// m.
        centre: Vec<f64>,
        /// m.
        radius: f64,
        /// rad.
        #[serde(default)]
        start_angle: f64,
        /// Sense of travel.
        direction: Direction,
        /// Number of revolutions.
        revolutions: f64,
        /// Tool angle held, display frame, rad.
        #[serde(default)]
        alpha: f64,
        /// beta(t).
        timing: TimingFile,
    },
}

/// The circle's timing law, tagged by `law`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "snake_case", deny_unknown_fields)]
pub enum TimingFile {
    /// Constant rate: `period` s per revolution.
    Constant {
        /// s.
        period: f64,
    },
    /// Parabolic blends at `beta_dd_max` (rad/s^2) ending at `tf` (s).
    Blend {
        /// rad/s^2.
        beta_dd_max: f64,
        /// s.
        tf: f64,
    },
}

/// The minimum-time analysis of a scenario's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum TimingInfo {
    /// A rest-to-rest cubic.
    Cubic(MinTime),
    /// A parabolic-blend circle.
    Blend {
        /// Total angle, rad.
        beta_total: f64,
        /// rad/s^2.
        beta_dd_max: f64,
        /// s.
        tf_min: f64,
        /// s.
        tf: f64,
        /// s.
        tb: f64,
        /// rad/s.
        cruise_rate: f64,
    },
}

/// A validated scenario, ready to simulate.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Run name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Where it came from (path or `built-in NAME`), for messages.
    pub source: String,
    /// The scenario as used (after overrides), TOML.
    pub scenario_toml: String,
    /// The model file as read, TOML.
    pub model_toml: String,
    /// The model, with the scenario's limit overrides applied.
    pub model: Model,
    /// Controller.
    pub controller: ControllerKind,
    /// Gains.
    pub gains: Gains,
    /// Integration settings.
    pub options: SimOptions,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Initial q, rad.
    pub q0: JointVector,
    /// Initial qdot, rad/s.
    pub qd0: JointVector,
    /// The reference.
    pub trajectory: Trajectory,
    /// Minimum-time analysis where the trajectory has one.
    pub timing: Option<TimingInfo>,
    /// Overrides applied, as given.
    pub overrides: Vec<String>,
}

impl Scenario {
    /// Loads `spec` (a built-in name or a path) with `--set` overrides
    /// (`KEY=VALUE`, KEY dotted, VALUE TOML or a bare string).
    pub fn load(spec: &str, overrides: &[String]) -> Result<Self> {
        let (text, source, dir) = match BUILTIN_SCENARIOS.iter().find(|(n, _)| *n == spec) {
            Some((name, text)) if !Path::new(spec).exists() => {
                (text.to_string(), format!("built-in scenario {name}"), None)
            }
            _ => {
                let path = PathBuf::from(spec);
                if !path.exists() && !spec.contains('/') && !spec.ends_with(".toml") {
                    let names: Vec<_> = BUILTIN_SCENARIOS.iter().map(|(n, _)| *n).collect();
                    return Err(Error::invalid(
                        spec,
                        "scenario",
                        format!(
                            "no such file and no built-in scenario `{spec}` (built-in: {})",
                            names.join(", ")
                        ),
                    ));
                }
                let text = std::fs::read_to_string(&path).map_err(|source| Error::Io {
                    path: path.clone(),
                    error: source,
                })?;
                (
                    text,
                    path.display().to_string(),
                    path.parent().map(Path::to_path_buf),
                )
            }
        };
        Self::from_toml_str(&text, &source, dir.as_deref(), overrides)
    }

    /// Parses scenario text; `source` names it in errors, `dir` resolves a
    /// relative model path.
    pub fn from_toml_str(
        text: &str,
        source: &str,
        dir: Option<&Path>,
        overrides: &[String],
    ) -> Result<Self> {
        let mut table: toml::Table = toml::from_str(text).map_err(|e| Error::Parse {
            file: source.into(),
            message: e.to_string(),
        })?;
        for o in overrides {
            apply_override(&mut table, o)
                .map_err(|m| Error::invalid(source, format!("--set {o}"), m))?;
        }
        let scenario_toml = if overrides.is_empty() {
            text.to_string()
        } else {
            toml::to_string(&table).unwrap_or_default()
        };
        let file: ScenarioFile = table
            .try_into()
            .map_err(|e: toml::de::Error| Error::Parse {
                file: if overrides.is_empty() {
                    source.into()
                } else {
                    format!("{source} (with --set {})", overrides.join(", --set "))
                },
                message: e.to_string(),
            })?;
        build(file, source, dir, scenario_toml, overrides.to_vec())
    }

    /// Number of servo ticks: duration x rate, plus the sample at t = duration.
    pub fn ticks(&self) -> u64 {
        (self.duration_s * self.options.servo_rate_hz).round() as u64 + 1
    }

    /// A simulator at the scenario's initial state.
    pub fn simulator(&self) -> Simulator {
        Simulator::new(
            self.model.clone(),
            self.controller,
            self.gains,
            self.trajectory.clone(),
            self.options,
            self.q0,
            self.qd0,
        )
    }

    /// Runs the whole scenario in memory.
    pub fn run(&self) -> Vec<crate::sim::Sample> {
        let mut sim = self.simulator();
        (0..self.ticks()).map(|_| sim.step()).collect()
    }
}

/// Sets dotted `KEY=VALUE` in a TOML table. VALUE is parsed as TOML
/// (`[1, 2]`, `0.6`, `"x"`), and taken as a bare string when it is not TOML.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<(), String> {
    let (key, value) = assignment.split_once('=').ok_or("expected KEY=VALUE")?;
    let (key, value) = (key.trim(), value.trim());
    let parsed: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(value.into())),
        Err(_) => toml::Value::String(value.into()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("bad key `{key}`"));
    }
    let mut t = table;
    for (i, p) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is not a table", parts[..=i].join(".")))?;
    }
    t.insert(parts[parts.len() - 1].to_string(), parsed);
    Ok(())
}

fn vec3(source: &str, key: &str, v: &[f64], allow_scalar: bool) -> Result<JointVector> {
    let out = match v.len() {
        3 => JointVector::new(v[0], v[1], v[2]),
        1 if allow_scalar => JointVector::repeat(v[0]),
        n => {
            return Err(Error::invalid(
                source,
                key,
                format!(
                    "expected {} 3 values, got {n}",
                    if allow_scalar { "1 or" } else { "" }
                ),
            ))
        }
    };
    if let Some(i) = (0..3).find(|&i| !out[i].is_finite()) {
        return Err(Error::invalid(
            source,
            format!("{key}[{i}]"),
            format!("must be finite, got {}", out[i]),
        ));
    }
    Ok(out)
}

fn positive(source: &str, key: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(
            source,
            key,
            format!("must be a positive number, got {v}"),
        ))
    }
}

fn load_model(name: &str, source: &str, dir: Option<&Path>) -> Result<(Model, String)> {
    if let Some((n, text)) = BUILTIN_MODELS.iter().find(|(n, _)| *n == name) {
        return Ok((
            Model::from_toml_str(text, &format!("built-in model {n}"))?,
            text.to_string(),
        ));
    }
    let path = match dir {
        Some(d) if Path::new(name).is_relative() => d.join(name),
        _ => PathBuf::from(name),
    };
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::invalid(
            source,
            "model",
            format!(
                "cannot read model `{}`: {e} (built-in models: {})",
                path.display(),
                BUILTIN_MODELS
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
    })?;
    Ok((
        Model::from_toml_str(&text, &path.display().to_string())?,
        text,
    ))
}

fn build(
    f: ScenarioFile,
    source: &str,
    dir: Option<&Path>,
    scenario_toml: String,
    overrides: Vec<String>,
) -> Result<Scenario> {
    let (mut model, model_toml) = load_model(&f.model, source, dir)?;
    let duration_s = positive(source, "duration", f.duration)?;
    if duration_s > MAX_DURATION_S {
        return Err(Error::invalid(
            source,
            "duration",
            format!("{duration_s} s is longer than the maximum {MAX_DURATION_S} s"),
        ));
    }
    let servo_rate_hz = positive(source, "servo_rate", f.servo_rate)?;
    if !(1..=1000).contains(&f.substeps) {
        return Err(Error::invalid(
            source,
            "substeps",
            format!("must be 1..=1000, got {}", f.substeps),
        ));
    }
    override_limits(&mut model, &f.limits, source)?;
    let gains = parse_gains(&f.gains, &f.controller, source)?;
    let elbow = f.initial.elbow.unwrap_or(Elbow::Up);
    let q_init = f
        .initial
        .q
        .as_deref()
        .map(|q| vec3(source, "initial.q", q, false))
        .transpose()?;
    let (trajectory, timing) = build_trajectory(&f.trajectory, &model, source, q_init, elbow)?;
    let q0 = match q_init {
        Some(q) => q,
        None => trajectory.reference(&model, 0.0).q,
    };
    if let Some((i, v)) = kinematics::within_range(&model, &q0) {
        let r = model.links[i].range;
        return Err(Error::invalid(
            source,
            format!("initial.q[{i}]"),
            format!(
                "{v} rad is outside joint {}'s range [{}, {}] rad",
                model.links[i].name, r[0], r[1]
            ),
        ));
    }
    let qd0 = match f.initial.qd.as_deref() {
        Some(v) => vec3(source, "initial.qd", v, false)?,
        None => JointVector::zeros(),
    };
    Ok(Scenario {
        name: f.name,
        description: f.description,
        source: source.into(),
        scenario_toml,
        model_toml,
        model,
        controller: f.controller,
        gains,
        options: SimOptions {
            servo_rate_hz,
            substeps: f.substeps as usize,
        },
        duration_s,
        q0,
        qd0,
        trajectory,
        timing,
        overrides,
    })
}

/// Sets the model's velocity and acceleration limits (deg/s, deg/s²) that
/// the scenario overrides.
fn override_limits(model: &mut Model, limits: &LimitsFile, source: &str) -> Result<()> {
    if let Some(v) = &limits.qd_max_deg {
        let v = vec3(source, "limits.qd_max_deg", v, true)?;
        for i in 0..3 {
            model.links[i].qd_max_deg = positive(source, &format!("limits.qd_max_deg[{i}]"), v[i])?;
        }
    }
    if let Some(v) = &limits.qdd_max_deg {
        let v = vec3(source, "limits.qdd_max_deg", v, true)?;
        for i in 0..3 {
            model.links[i].qdd_max_deg =
                positive(source, &format!("limits.qdd_max_deg[{i}]"), v[i])?;
        }
    }
    Ok(())
}

/// The controller's gains, each one or per joint and >= 0; zero when
/// left out for a controller that has none.
fn parse_gains(g: &GainsFile, controller: &ControllerKind, source: &str) -> Result<Gains> {
    let needs_gains = !matches!(controller, ControllerKind::None | ControllerKind::Float);
    let gain = |key: &str, v: &[f64]| -> Result<JointVector> {
        if v.is_empty() && !needs_gains {
            return Ok(JointVector::zeros());
        }
        let g = vec3(source, key, v, true)?;
        if let Some(i) = (0..3).find(|&i| g[i] < 0.0) {
            return Err(Error::invalid(
                source,
                format!("{key}[{i}]"),
                format!("gains must be >= 0, got {}", g[i]),
            ));
        }
        Ok(g)
    };
    Ok(Gains {
        kp: gain("gains.kp", &g.kp)?,
        kv: gain("gains.kv", &g.kv)?,
    })
}

fn build_trajectory(
    t: &TrajectoryFile,
    model: &Model,
    src: &str,
    q_init: Option<JointVector>,
    elbow: Elbow,
) -> Result<(Trajectory, Option<TimingInfo>)> {
    match t {
        TrajectoryFile::Hold { q } => {
            let q = vec3(src, "trajectory.q", q, false)?;
            check_in_range(model, src, "trajectory.q", &q)?;
            Ok((Trajectory::Hold(q), None))
        }
        TrajectoryFile::Cubic { goal, tf, margin } => {
            cubic_trajectory(model, src, q_init, goal, *tf, *margin)
        }
        TrajectoryFile::ViaSpline { times, points } => {
            via_spline_trajectory(model, src, times, points).map(|t| (t, None))
        }
        TrajectoryFile::Circle {
            centre,
            radius,
            start_angle,
            direction,
            revolutions,
            alpha,
            timing,
        } => {
            if centre.len() != 2 || !centre.iter().all(|c| c.is_finite()) {
                return Err(Error::invalid(
                    src,
                    "trajectory.centre",
                    format!("expected [x, y] in m, got {centre:?}"),
                ));
            }
            let radius = positive(src, "trajectory.radius", *radius)?;
            let revolutions = positive(src, "trajectory.revolutions", *revolutions)?;
            if !start_angle.is_finite() || !alpha.is_finite() {
                return Err(Error::invalid(
                    src,
                    "trajectory.start_angle",
                    "start_angle and alpha must be finite",
                ));
            }
            let total = std::f64::consts::TAU * revolutions;
            let (law, info) = circle_timing(src, timing, total)?;
            let path = CirclePath {
                centre: nalgebra::Vector2::new(centre[0], centre[1]),
                radius,
                start_angle: *start_angle,
                direction: *direction,
                alpha: *alpha,
                timing: law,
            };
            check_reachable(model, &path, elbow, src)?;
            Ok((Trajectory::Circle { path, elbow }, info))
        }
    }
}

/// Refuses joint angles `q` (rad) outside the model's ranges, naming the
/// element of `key` that is.
fn check_in_range(model: &Model, src: &str, key: &str, q: &JointVector) -> Result<()> {
    match kinematics::within_range(model, q) {
        Some((i, v)) => Err(Error::invalid(
            src,
            format!("{key}[{i}]"),
            format!(
                "{v} rad is outside joint {}'s range {:?} rad",
                model.links[i].name, model.links[i].range
            ),
        )),
        None => Ok(()),
    }
}

/// A cubic rest-to-rest move from `initial.q` to `goal` (rad): in the
/// given `tf` (s) if the limits allow it, else in the minimum time they
/// allow, stretched by `margin`.
fn cubic_trajectory(
    model: &Model,
    src: &str,
    q_init: Option<JointVector>,
    goal: &[f64],
    tf: Option<f64>,
    margin: f64,
) -> Result<(Trajectory, Option<TimingInfo>)> {
    let goal = vec3(src, "trajectory.goal", goal, false)?;
    check_in_range(model, src, "trajectory.goal", &goal)?;
    let start = q_init.ok_or_else(|| {
        Error::invalid(
            src,
            "initial.q",
            "a cubic trajectory starts at initial.q, which is missing",
        )
    })?;
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(Error::invalid(
            src,
            "trajectory.margin",
            format!("must be >= 0, got {margin}"),
        ));
    }
    let mt = cubic_min_time(&(goal - start), &model.qd_max(), &model.qdd_max(), margin);
    let tf = match tf {
        Some(tf) => {
            let tf = positive(src, "trajectory.tf", tf)?;
            if tf < mt.tf_min {
                return Err(Error::invalid(
                    src,
                    "trajectory.tf",
                    format!(
                        "t_f = {tf} s is below the minimum {:.4} s that joint {}'s {} limit allows",
                        mt.tf_min, model.links[mt.binding_joint].name, mt.binding
                    ),
                ));
            }
            tf
        }
        None => mt.tf,
    };
    let tf = if tf > 0.0 { tf } else { f64::MIN_POSITIVE };
    Ok((
        Trajectory::Spline(ViaSpline::rest_to_rest(&start, &goal, tf)),
        Some(TimingInfo::Cubic(MinTime { tf, ..mt })),
    ))
}

/// A spline through `points` (rad) at `times` (s, strictly increasing).
fn via_spline_trajectory(
    model: &Model,
    src: &str,
    times: &[f64],
    points: &[Vec<f64>],
) -> Result<Trajectory> {
    if times.len() < 2 || times.len() != points.len() {
        return Err(Error::invalid(
            src,
            "trajectory.times",
            format!(
                "need at least 2 times and as many points: got {} times, {} points",
                times.len(),
                points.len()
            ),
        ));
    }
    if let Some(k) = (1..times.len()).find(|&k| !(times[k] > times[k - 1])) {
        return Err(Error::invalid(
            src,
            format!("trajectory.times[{k}]"),
            "times must be strictly increasing",
        ));
    }
    let pts = points.iter().enumerate().map(|(k, p)| {
        let key = format!("trajectory.points[{k}]");
        let q = vec3(src, &key, p, false)?;
        check_in_range(model, src, &key, &q).map(|_| q)
    });
    let pts: Vec<JointVector> = pts.collect::<Result<_>>()?;
    Ok(Trajectory::Spline(ViaSpline::new(times, &pts)))
}

/// The circle's timing law over `total` rad of path angle, and for the
/// blend law what the run's parameters record of it.
fn circle_timing(
    src: &str,
    timing: &TimingFile,
    total: f64,
) -> Result<(TimingLaw, Option<TimingInfo>)> {
    match timing {
        TimingFile::Constant { period } => {
            let period = positive(src, "trajectory.timing.period", *period)?;
            Ok((
                TimingLaw::Constant {
                    rate: std::f64::consts::TAU / period,
                    total,
                },
                None,
            ))
        }
        TimingFile::Blend { beta_dd_max, tf } => {
            let a = positive(src, "trajectory.timing.beta_dd_max", *beta_dd_max)?;
            let tf = positive(src, "trajectory.timing.tf", *tf)?;
            let tb = blend_time(total, a, tf).map_err(|_| {
                Error::invalid(src, "trajectory.timing.tf", format!("t_f = {tf} s is below the blend law's minimum t_f,min = sqrt(4 beta_total/beta_dd_max) = {:.4} s", blend_min_time(total, a)))
            })?;
            Ok((
                TimingLaw::ParabolicBlend {
                    total,
                    beta_dd_max: a,
                    tf,
                    tb,
                },
                Some(TimingInfo::Blend {
                    beta_total: total,
                    beta_dd_max: a,
                    tf_min: blend_min_time(total, a),
                    tf,
                    tb,
                    cruise_rate: a * tb,
                }),
            ))
        }
    }
}

/// Refuses a circle that leaves the workspace or the joint ranges, naming
/// the first point (display frame) that does.
fn check_reachable(model: &Model, path: &CirclePath, elbow: Elbow, src: &str) -> Result<()> {
    for p in path.sample_points(720) {
        let q = kinematics::inverse(model, &base_from_display(&p), elbow).map_err(|e| {
            Error::invalid(
                src,
                "trajectory",
                format!("the circle leaves the workspace: {e}"),
            )
        })?;
        if let Some((i, v)) = kinematics::within_range(model, &q) {
            return Err(Error::invalid(src, "trajectory", format!(
                "the circle leaves joint {}'s range {:?} rad at (x, y) = ({:.4}, {:.4}) m (display frame), where q{} = {v:.4} rad on the {elbow:?} elbow branch",
                model.links[i].name, model.links[i].range, p.x, p.y, i + 1
            )));
        }
    }
    Ok(())
}
