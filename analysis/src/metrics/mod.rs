//! What `analyze` computes from a run, as streaming accumulators fed one
//! sample at a time (no I/O here: `commands::analyze` decodes the log and
//! feeds them): tracking error per joint and operational axis, limit
//! violations, rest-to-rest moves with their minimum times, and how close
//! the arm came to a singularity. Memory is bounded whatever the log's
//! length.
//!
//! Units: times s from the log's start, angles rad, rates rad/s, rad/s^2,
//! torques N m, positions m. Operational values are whatever frame the log
//! uses (pumalab: the display frame, y up).

pub mod limits;
pub mod moves;
pub mod pairing;
pub mod singularity;
pub mod stats;
pub mod tool;

use pumalab::model::Model;
use serde::Serialize;

use crate::chain::Chain;
pub use singularity::{Kinematics, SingularityReport, SingularityTracker, SVD_EVERY};
use tool::ToolTracker;

use limits::{LimitKind, LimitMonitor, Violation};
use moves::{MoveDetector, TfRow};
use pairing::Pairer;
use stats::{ErrorAccumulator, ErrorStats, PairSeries};

/// Per-joint limits; any may be absent (then that check is skipped).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Limits {
    /// Lower joint limits, rad.
    pub q_min: Option<Vec<f64>>,
    /// Upper joint limits, rad.
    pub q_max: Option<Vec<f64>>,
    /// Velocity limits, rad/s.
    pub qd_max: Option<Vec<f64>>,
    /// Acceleration limits, rad/s^2.
    pub qdd_max: Option<Vec<f64>>,
    /// Jerk limits for the jerk-limited minimum time, rad/s^3.
    pub qddd_max: Option<Vec<f64>>,
    /// Torque limits, N m.
    pub tau_max: Option<Vec<f64>>,
}

/// How to analyze.
#[derive(Debug, Clone, Default)]
pub struct Config {
    /// Joint names, in the order of the vectors fed in.
    pub joints: Vec<String>,
    /// Limits.
    pub limits: Limits,
    /// The planar model, for singularity measures (3 joints); takes
    /// precedence over `chain` for them.
    pub model: Option<Model>,
    /// A chain from a URDF through the analyzed joints: singularity
    /// measures (without a model) and, with `tool_error`, the tool-space error.
    pub chain: Option<Chain>,
    /// Compute the tool-space error from the chain's FK (logs without pose topics).
    pub tool_error: bool,
    /// sigma_min threshold for the time near a singularity
    /// ([`singularity::DEFAULT_SIGMA_MIN`] when zero or negative).
    pub sigma_threshold: f64,
    /// Bound of the lag search, s (None: the default of
    /// [`stats::PairSeries::lag`], tied to the reference's period).
    pub max_lag_s: Option<f64>,
}

/// Half-width (samples) of the least-squares window that differentiates
/// velocity into acceleration when the log has no accelerations: the slope
/// of a line fitted to 2 * 5 + 1 samples (a first-order Savitzky-Golay
/// derivative), assigned to the window's centre.
pub const DERIVATIVE_HALF_WIDTH: usize = 5;

/// Everything `analyze` reports about one run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Analysis {
    /// Tracking error per joint and per operational axis.
    pub tracking: Tracking,
    /// Limit violations (only those that happened).
    pub violations: Vec<Violation>,
    /// Peak |value| / limit per joint and kind, violated or not.
    pub peaks: Vec<Peak>,
    /// t_f table: one row per move and joint.
    pub tf: Vec<TfRow>,
    /// Singularity proximity (null without a model or a URDF chain).
    pub singularity: Option<SingularityReport>,
    /// Things worth knowing about the data.
    pub warnings: Vec<String>,
}

/// Peak use of one limit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Peak {
    /// Joint name.
    pub joint: String,
    /// Which limit.
    pub kind: LimitKind,
    /// Largest |value|.
    pub peak: f64,
    /// The limit (for position: max(|min|, |max|) is not meaningful, so the
    /// position entry reports the range's nearer end at the peak).
    pub limit: f64,
    /// peak / limit.
    pub share: f64,
}

/// Tracking-error tables.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tracking {
    /// e = q_d - q per joint, rad.
    pub joint: Vec<ErrorStats>,
    /// e = x_d - x per axis (x, y m; alpha rad).
    pub operational: Vec<AxisStats>,
    /// Tool-space error from the URDF chain's FK, e = FK(q_d) - FK(q), for
    /// logs without pose topics: x, y, z and their norm `position` (m, the
    /// chain's root frame), `orientation` (rad, the angle between the tool
    /// frames). Absent when not computed.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub tool: Vec<AxisStats>,
}

/// Operational-axis statistics: [`ErrorStats`] named by `axis`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisStats {
    /// x, y or alpha.
    pub axis: String,
    /// The statistics.
    #[serde(flatten)]
    pub stats: ErrorStats,
}

struct Channel {
    pairer: Pairer,
    err: Vec<ErrorAccumulator>,
    series: Vec<PairSeries>,
    wrap: Vec<bool>,
}

impl Channel {
    fn new(n: usize, wrap: Vec<bool>) -> Self {
        Channel {
            pairer: Pairer::new(n),
            err: vec![ErrorAccumulator::default(); n],
            series: vec![PairSeries::default(); n],
            wrap,
        }
    }

    /// An actual sample: pairs it and records what pairs.
    fn actual(&mut self, t: f64, v: &[f64]) {
        self.pairer.actual(t, v, &mut |(t, a, r)| {
            record_pair(&mut self.err, &mut self.series, &self.wrap, t, a, r)
        });
    }

    /// A reference sample: pairs it and records what pairs.
    fn reference(&mut self, t: f64, v: &[f64]) {
        self.pairer.reference(t, v, &mut |(t, a, r)| {
            record_pair(&mut self.err, &mut self.series, &self.wrap, t, a, r)
        });
    }

    /// Records the pairs still held at the end of the log.
    fn finish(&mut self) {
        self.pairer.finish(&mut |(t, a, r)| {
            record_pair(&mut self.err, &mut self.series, &self.wrap, t, a, r)
        });
    }
}

fn record_pair(
    err: &mut [ErrorAccumulator],
    series: &mut [PairSeries],
    wrap: &[bool],
    t: f64,
    a: &[f64],
    r: &[f64],
) {
    for i in 0..err.len().min(a.len()).min(r.len()) {
        let mut e = r[i] - a[i];
        if wrap[i] {
            e = (e + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        }
        err[i].push(t, e);
        series[i].push(t, a[i], r[i]);
    }
}

/// The streaming analyzer.
pub struct Analyzer {
    cfg: Config,
    joints: Channel,
    ops: Channel,
    monitors: Vec<LimitMonitor>,
    /// Torque monitors fed with the measured effort of the actual topic,
    /// used when the log has no commanded torque.
    effort_monitors: Vec<LimitMonitor>,
    saw_commanded: bool,
    moves: Option<MoveDetector>,
    deriv: Vec<std::collections::VecDeque<(f64, f64)>>,
    sing: Option<SingularityTracker>,
    /// The last actual sample's (t, manipulability, sigma_min).
    last_sing: Option<(f64, f64, Option<f64>)>,
    tool: Option<ToolTracker>,
    warnings: Vec<String>,
    last_t_actual: f64,
    backwards: u64,
    nonfinite: u64,
    scratch_qdd: Vec<f64>,
}

impl Analyzer {
    /// An analyzer for `cfg.joints`.
    pub fn new(cfg: Config) -> Self {
        let n = cfg.joints.len();
        let mut monitors = Vec::new();
        let l = &cfg.limits;
        for (j, name) in cfg.joints.iter().enumerate() {
            if let (Some(lo), Some(hi)) = (
                l.q_min.as_ref().and_then(|v| v.get(j)),
                l.q_max.as_ref().and_then(|v| v.get(j)),
            ) {
                monitors.push(LimitMonitor::range(name, LimitKind::Position, *lo, *hi));
            } else {
                monitors.push(LimitMonitor::range(
                    name,
                    LimitKind::Position,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                ));
            }
            for (kind, lim) in [
                (LimitKind::Velocity, &l.qd_max),
                (LimitKind::Acceleration, &l.qdd_max),
                (LimitKind::Torque, &l.tau_max),
            ] {
                let v = lim
                    .as_ref()
                    .and_then(|v| v.get(j))
                    .copied()
                    .unwrap_or(f64::INFINITY);
                monitors.push(LimitMonitor::symmetric(name, kind, v));
            }
        }
        let effort_monitors = cfg
            .joints
            .iter()
            .enumerate()
            .map(|(j, name)| {
                LimitMonitor::symmetric(
                    name,
                    LimitKind::Torque,
                    l.tau_max
                        .as_ref()
                        .and_then(|v| v.get(j))
                        .copied()
                        .unwrap_or(f64::INFINITY),
                )
            })
            .collect();
        let moves = l
            .qd_max
            .as_ref()
            .map(|v| MoveDetector::new(v.iter().map(|m| 1e-6 * m).collect()));
        let threshold = if cfg.sigma_threshold > 0.0 {
            cfg.sigma_threshold
        } else {
            singularity::DEFAULT_SIGMA_MIN
        };
        let kin = match (&cfg.model, &cfg.chain) {
            (Some(m), _) if n == 3 => Some(Kinematics::Model(Box::new(m.clone()))),
            (_, Some(c)) if c.n_q == n => Some(Kinematics::Chain(Box::new(c.clone()))),
            _ => None,
        };
        let sing = kin.map(|k| SingularityTracker::new(k, threshold));
        let tool = cfg
            .chain
            .as_ref()
            .filter(|c| cfg.tool_error && c.n_q == n)
            .map(|c| ToolTracker::new(c.clone()));
        Analyzer {
            joints: Channel::new(n, vec![false; n]),
            ops: Channel::new(3, vec![false, false, true]),
            monitors,
            effort_monitors,
            saw_commanded: false,
            moves,
            deriv: vec![Default::default(); n],
            sing,
            last_sing: None,
            tool,
            warnings: Vec::new(),
            last_t_actual: f64::NEG_INFINITY,
            backwards: 0,
            nonfinite: 0,
            scratch_qdd: vec![f64::NAN; n],
            cfg,
        }
    }

    fn monitor(&mut self, j: usize, kind: LimitKind) -> &mut LimitMonitor {
        let k = match kind {
            LimitKind::Position => 0,
            LimitKind::Velocity => 1,
            LimitKind::Acceleration => 2,
            LimitKind::Torque => 3,
        };
        &mut self.monitors[4 * j + k]
    }

    /// An actual joint sample: q (rad), qdot (rad/s; empty if absent),
    /// qddot (rad/s^2; empty if absent: then derived from qdot), measured or
    /// applied torque (N m; empty if absent), which the torque check uses
    /// only when the log carries no commanded torque.
    pub fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        for (m, v) in self.effort_monitors.iter_mut().zip(tau) {
            m.push(t, *v);
        }
        let n = self.cfg.joints.len();
        if t < self.last_t_actual {
            self.backwards += 1;
        }
        self.last_t_actual = t;
        if q.iter().chain(qd).chain(qdd).any(|v| !v.is_finite()) {
            self.nonfinite += 1;
        }
        self.joints.actual(t, q);
        for j in 0..n.min(q.len()) {
            self.monitor(j, LimitKind::Position).push(t, q[j]);
        }
        for j in 0..n.min(qd.len()) {
            self.monitor(j, LimitKind::Velocity).push(t, qd[j]);
        }
        let mut derived = std::mem::take(&mut self.scratch_qdd);
        if qdd.len() >= n {
            for j in 0..n {
                self.monitor(j, LimitKind::Acceleration).push(t, qdd[j]);
            }
        } else if qd.len() >= n {
            for j in 0..n {
                derived[j] = f64::NAN;
                if let Some((tc, a)) = self.derivative(j, t, qd[j]) {
                    self.monitor(j, LimitKind::Acceleration).push(tc, a);
                    derived[j] = a;
                }
            }
        }
        if let Some(m) = &mut self.moves {
            m.actual(qd, if qdd.len() >= n { qdd } else { &derived });
        }
        self.scratch_qdd = derived;
        self.last_sing = self
            .sing
            .as_mut()
            .and_then(|s| s.push(t, q))
            .map(|(m, sig)| (t, m, sig));
        if let Some(tool) = &mut self.tool {
            tool.actual(t, q);
        }
    }

    /// The last actual sample's (t s, manipulability, sigma_min), for the
    /// figures' series; None without singularity measures.
    pub fn last_singularity(&self) -> Option<(f64, f64, Option<f64>)> {
        self.last_sing
    }

    fn derivative(&mut self, j: usize, t: f64, v: f64) -> Option<(f64, f64)> {
        let w = &mut self.deriv[j];
        w.push_back((t, v));
        let size = 2 * DERIVATIVE_HALF_WIDTH + 1;
        if w.len() > size {
            w.pop_front();
        }
        if w.len() < size {
            return None;
        }
        let n = w.len() as f64;
        let tm = w.iter().map(|p| p.0).sum::<f64>() / n;
        let vm = w.iter().map(|p| p.1).sum::<f64>() / n;
        let (mut sxy, mut sxx) = (0.0, 0.0);
        for &(ti, vi) in w.iter() {
            sxy += (ti - tm) * (vi - vm);
            sxx += (ti - tm) * (ti - tm);
        }
        (sxx > 0.0).then(|| (w[DERIVATIVE_HALF_WIDTH].0, sxy / sxx))
    }

    /// A commanded torque sample (N m), checked against the torque limits.
    pub fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        self.saw_commanded |= !tau.is_empty();
        for j in 0..self.cfg.joints.len().min(tau.len()) {
            self.monitor(j, LimitKind::Torque).push(t, tau[j]);
        }
    }

    /// A reference sample: q_d (rad), qdot_d (rad/s; empty if absent),
    /// qddot_d (rad/s^2; empty if absent).
    pub fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.joints.reference(t, q);
        if let Some(tool) = &mut self.tool {
            tool.reference(t, q);
        }
        if let Some(m) = &mut self.moves {
            if qd.len() >= q.len() {
                m.reference(t, q, qd, qdd);
            }
        }
    }

    /// An actual operational sample (x, y, alpha).
    pub fn pose(&mut self, t: f64, x: &[f64; 3]) {
        self.ops.actual(t, x);
    }

    /// A desired operational sample (x, y, alpha).
    pub fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        self.ops.reference(t, x);
    }

    /// Adds a warning to the report.
    pub fn warn(&mut self, w: String) {
        self.warnings.push(w);
    }

    /// The report.
    pub fn finish(mut self) -> Analysis {
        self.joints.finish();
        self.ops.finish();
        let names = &self.cfg.joints;
        let max_lag = self.cfg.max_lag_s;
        let joint = (0..names.len())
            .filter(|&j| self.joints.err[j].samples() > 0)
            .map(|j| self.joints.err[j].stats(&names[j], self.joints.series[j].lag(max_lag)))
            .collect();
        let operational = ["x", "y", "alpha"]
            .iter()
            .enumerate()
            .filter(|(i, _)| self.ops.err[*i].samples() > 0)
            .map(|(i, a)| AxisStats {
                axis: a.to_string(),
                stats: self.ops.err[i].stats(a, self.ops.series[i].lag(max_lag)),
            })
            .collect();
        let mut peaks = Vec::new();
        let mut violations = Vec::new();
        let mut monitors = self.monitors;
        if !self.saw_commanded && self.effort_monitors.iter().any(|m| m.max_abs() > 0.0) {
            self.warnings.push("the log has no commanded torque: the torque check uses the effort of the actual topic".into());
            for (j, m) in self.effort_monitors.into_iter().enumerate() {
                if let Some(slot) = monitors.get_mut(4 * j + 3) {
                    *slot = m;
                }
            }
        }
        for m in monitors {
            let (joint, kind, max_abs, lim) = m.describe();
            if lim.is_finite() && max_abs > 0.0 {
                peaks.push(Peak {
                    joint,
                    kind,
                    peak: max_abs,
                    limit: lim,
                    share: max_abs / lim,
                });
            }
            if let Some(v) = m.finish() {
                violations.push(v);
            }
        }
        let l = &self.cfg.limits;
        let tf = match (self.moves, &l.qd_max, &l.qdd_max) {
            (Some(d), Some(v), Some(a)) => {
                let jerk = l
                    .qddd_max
                    .clone()
                    .unwrap_or_else(|| a.iter().map(|x| 10.0 * x).collect());
                moves::tf_table(&d.finish(), names, v, a, &jerk)
            }
            _ => Vec::new(),
        };
        let singularity = self.sing.and_then(SingularityTracker::finish);
        let tool = self.tool.map(|t| t.finish(max_lag)).unwrap_or_default();
        let mut warnings = self.warnings;
        if self.backwards > 0 {
            warnings.push(format!(
                "time went backwards {} times on the actual topic",
                self.backwards
            ));
        }
        if self.nonfinite > 0 {
            warnings.push(format!(
                "{} actual samples had NaN or infinite values (skipped in the statistics)",
                self.nonfinite
            ));
        }
        if self.joints.pairer.unpaired() > 0 {
            warnings.push(format!(
                "{} actual samples came before the first reference and were not paired",
                self.joints.pairer.unpaired()
            ));
        }
        Analysis {
            tracking: Tracking {
                joint,
                operational,
                tool,
            },
            violations,
            peaks,
            tf,
            singularity,
            warnings,
        }
    }
}

impl LimitMonitor {
    /// (joint, kind, max |v|, limit for the peak table).
    fn describe(&self) -> (String, LimitKind, f64, f64) {
        self.summary()
    }
}
