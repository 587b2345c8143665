//! The figure series of one run ([`SeriesSink`]), filled from the same
//! samples as the analysis through [`Tee`]: joint signals and errors, the
//! tool pose and path from pose topics, and from a URDF chain the tool path
//! FK(q), FK(q_d) and the singularity measures over time.

use crate::chain::Chain;
use crate::feed::{Sample, Sink};
use crate::metrics::pairing::{Pair, Pairer};
use crate::metrics::Analyzer;
use crate::series::{PathBuilder, SignalBuilder};

/// The figure series of one run, filled from the same samples as the analysis.
pub(super) struct SeriesSink {
    /// Circle centre (m) and radius (m) of a circle run, for beta(t).
    pub(super) circle: Option<([f64; 2], f64)>,
    pub(super) last_beta: Option<f64>,
    pub(super) cols: usize,
    pub(super) dur: f64,
    pub(super) sig: Vec<(&'static str, SignalBuilder)>,
    pub(super) jsig: Vec<(&'static str, Vec<SignalBuilder>)>,
    pub(super) pose_pairs: Pairer,
    /// Pairs q with q_d for the joint errors `e_q{j}`.
    pub(super) joint_pairs: Pairer,
    /// The number of joints paired.
    pub(super) joint_pairs_width: usize,
    /// (t, e_1 .. e_n) of the pairs completed by a sample, reused.
    pub(super) joint_errs: Vec<f64>,
    pub(super) path: PathBuilder,
    pub(super) path_d: PathBuilder,
    /// The URDF chain whose FK gives the tool path (logs without pose topics).
    pub(super) chain: Option<Chain>,
    /// FK(q) thinned, as (x, y) and (x, z) of the chain's root frame, m.
    pub(super) tool_xy: PathBuilder,
    pub(super) tool_xz: PathBuilder,
    /// FK(q_d), likewise.
    pub(super) tool_xy_d: PathBuilder,
    pub(super) tool_xz_d: PathBuilder,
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
        self.tool_and_errors(t, q, false);
    }
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.joints("q_d", t, q);
        self.joints("qd_d", t, qd);
        self.joints("qdd_d", t, qdd);
        self.tool_and_errors(t, q, true);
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
fn push_errors(out: &mut Vec<f64>, (t, a, r): Pair) {
    out.push(t);
    out.extend(r.iter().zip(a).map(|(r, a)| r - a));
}

impl SeriesSink {
    /// The singularity measures of an actual sample: `manipulability`, and
    /// `sigma_min` where the analyzer computed it.
    pub(super) fn singularity(&mut self, t: f64, manipulability: f64, sigma_min: Option<f64>) {
        self.push("manipulability", t, manipulability);
        if let Some(s) = sigma_min {
            self.push("sigma_min", t, s);
        }
    }

    /// What a joint sample gives besides its signals: FK(q) of the URDF
    /// chain into the tool paths (the desired ones when `desired`), where
    /// finite, and the joint errors of the pairs it completes.
    fn tool_and_errors(&mut self, t: f64, q: &[f64], desired: bool) {
        if let Some(c) = &self.chain {
            let p = c.fk(q).translation.vector;
            if p.iter().all(|v| v.is_finite()) {
                let (xy, xz) = if desired {
                    (&mut self.tool_xy_d, &mut self.tool_xz_d)
                } else {
                    (&mut self.tool_xy, &mut self.tool_xz)
                };
                xy.push(p.x, p.y);
                xz.push(p.x, p.z);
            }
        }
        let mut errs = std::mem::take(&mut self.joint_errs);
        let mut add = |p: Pair<'_>| push_errors(&mut errs, p);
        if desired {
            self.joint_pairs.reference(t, q, &mut add);
        } else {
            self.joint_pairs.actual(t, q, &mut add);
        }
        self.joint_errors(errs);
    }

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

/// The analyzer and, when figures are drawn, the series: every sample to
/// both, the series also given the analyzer's singularity measures of an
/// actual sample (the desired twist goes to the series alone, the analyzer
/// dropping it).
pub(super) struct Tee<'a>(
    pub(super) &'a mut Analyzer,
    pub(super) Option<&'a mut SeriesSink>,
);

impl Sink for Tee<'_> {
    fn sample(&mut self, s: Sample<'_>) {
        s.send(&mut *self.0);
        if let Some(series) = &mut self.1 {
            s.send(&mut **series);
            if let Sample::Actual(t, _) = s {
                if let Some((ts, m, sig)) = self.0.last_singularity().filter(|l| l.0 == t) {
                    series.singularity(ts, m, sig);
                }
            }
        }
    }
}
