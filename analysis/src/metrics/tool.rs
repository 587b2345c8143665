//! Tool-space tracking error from joint states, for logs without tool-pose
//! topics: each actual q is paired with the reference q_d (interpolated at
//! its time, [`Pairer`]), both go through the chain's forward kinematics,
//! and the error e = FK(q_d) - FK(q) is accumulated per axis x, y, z (m,
//! the chain's root frame), its norm `position` (m) and the angle of the
//! rotation between the two tool frames, `orientation` (rad, in [0, pi]),
//! with the same statistics as the joint errors.

use crate::chain::Chain;

use super::pairing::Pairer;
use super::stats::{ErrorAccumulator, Lag, PairSeries};
use super::AxisStats;

/// The axes reported, in order.
pub const AXES: [&str; 5] = ["x", "y", "z", "position", "orientation"];

/// The streaming accumulator.
#[derive(Debug, Clone)]
pub struct ToolTracker {
    chain: Chain,
    pairer: Pairer,
    err: [ErrorAccumulator; 5],
    /// Actual and desired x, y, z for the lag estimate.
    series: [PairSeries; 3],
}

/// One pair's tool-space error: (x, y, z, position, orientation).
pub fn tool_error(chain: &Chain, q: &[f64], q_d: &[f64]) -> ([f64; 5], [f64; 3], [f64; 3]) {
    let a = chain.fk(q);
    let d = chain.fk(q_d);
    let e = d.translation.vector - a.translation.vector;
    let angle = super::super::chain::fk::rotation_angle(&a.rotation, &d.rotation);
    let pa = a.translation.vector;
    let pd = d.translation.vector;
    (
        [e.x, e.y, e.z, e.norm(), angle],
        [pa.x, pa.y, pa.z],
        [pd.x, pd.y, pd.z],
    )
}

impl ToolTracker {
    /// A tracker over `chain` (q vectors of `chain.n_q` values).
    pub fn new(chain: Chain) -> Self {
        let n = chain.n_q;
        ToolTracker {
            chain,
            pairer: Pairer::new(n),
            err: Default::default(),
            series: Default::default(),
        }
    }

    fn record(
        chain: &Chain,
        err: &mut [ErrorAccumulator; 5],
        series: &mut [PairSeries; 3],
        (t, a, r): super::pairing::Pair,
    ) {
        if !a.iter().chain(r).all(|v| v.is_finite()) {
            err.iter_mut().for_each(|e| e.push(t, f64::NAN));
            return;
        }
        let (e, pa, pd) = tool_error(chain, a, r);
        for (acc, v) in err.iter_mut().zip(e) {
            acc.push(t, v);
        }
        for (k, s) in series.iter_mut().enumerate() {
            s.push(t, pa[k], pd[k]);
        }
    }

    /// An actual joint sample.
    pub fn actual(&mut self, t: f64, q: &[f64]) {
        let (c, e, s) = (&self.chain, &mut self.err, &mut self.series);
        self.pairer.actual(t, q, &mut |p| Self::record(c, e, s, p));
    }

    /// A reference joint sample.
    pub fn reference(&mut self, t: f64, q: &[f64]) {
        let (c, e, s) = (&self.chain, &mut self.err, &mut self.series);
        self.pairer
            .reference(t, q, &mut |p| Self::record(c, e, s, p));
    }

    /// The statistics per axis (empty when nothing paired).
    pub fn finish(mut self, max_lag_s: Option<f64>) -> Vec<AxisStats> {
        let (c, e, s) = (&self.chain, &mut self.err, &mut self.series);
        self.pairer.finish(&mut |p| Self::record(c, e, s, p));
        AXES.iter()
            .enumerate()
            .filter(|(i, _)| self.err[*i].samples() > 0)
            .map(|(i, axis)| {
                let lag = match self.series.get(i) {
                    Some(s) => s.lag(max_lag_s),
                    None => Lag {
                        lag_s: None,
                        bound_s: None,
                        reason: Some(format!(
                            "{axis} is a magnitude, not a signal the actual follows"
                        )),
                    },
                };
                AxisStats {
                    axis: axis.to_string(),
                    stats: self.err[i].stats(axis, lag),
                }
            })
            .collect()
    }
}
