//! The limits of a run and where each came from: per kind, a flag first,
//! then the `pumalab` metadata record, then the URDF's `<limit>` (position
//! lower/upper for revolute and prismatic joints, not continuous ones;
//! velocity; effort as the torque limit). A URDF limit of zero (or below),
//! or lower > upper, is a warning naming the joint, and that limit is not
//! used; a joint without one (or not in the URDF) has none (±inf).

use std::collections::BTreeMap;

use anyhow::{bail, Result};
use serde::Serialize;

use crate::chain::urdf::{JointKind, Urdf};
use crate::metrics::Limits;

/// Where one kind of limit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LimitSource {
    /// A command-line flag.
    Flag,
    /// The `pumalab` metadata record.
    Metadata,
    /// The URDF (`/robot_description` or `--urdf`).
    Urdf,
}

impl LimitSource {
    /// The name `analyze --json` gives it: "flag", "metadata" or "urdf".
    pub fn as_str(self) -> &'static str {
        match self {
            LimitSource::Flag => "flag",
            LimitSource::Metadata => "metadata",
            LimitSource::Urdf => "urdf",
        }
    }
}

/// Where each kind of limit came from (null: none used).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct LimitsSource {
    /// Lower joint limits.
    pub q_min: Option<LimitSource>,
    /// Upper joint limits.
    pub q_max: Option<LimitSource>,
    /// Velocity limits.
    pub qd_max: Option<LimitSource>,
    /// Acceleration limits.
    pub qdd_max: Option<LimitSource>,
    /// Jerk limits.
    pub qddd_max: Option<LimitSource>,
    /// Torque limits.
    pub tau_max: Option<LimitSource>,
}

/// One kind: flag (one value or n), else metadata (n values), else URDF.
fn merge(
    flag: &Option<Vec<f64>>,
    file: Option<Vec<f64>>,
    urdf: Option<Vec<f64>>,
    n: usize,
    name: &str,
) -> Result<(Option<Vec<f64>>, Option<LimitSource>)> {
    Ok(match flag {
        Some(v) if v.len() == 1 => (Some(vec![v[0]; n]), Some(LimitSource::Flag)),
        Some(v) if v.len() == n => (Some(v.clone()), Some(LimitSource::Flag)),
        Some(v) => bail!(
            "--{name}: give one value or {n} (one per joint), got {}",
            v.len()
        ),
        None => match file.filter(|v| v.len() == n) {
            Some(v) => (Some(v), Some(LimitSource::Metadata)),
            None => match urdf {
                Some(v) => (Some(v), Some(LimitSource::Urdf)),
                None => (None, None),
            },
        },
    })
}

/// The URDF's limits of `joints`: (q_min, q_max, qd_max, tau_max), each
/// None when no joint has one, with the warnings of each kind.
fn from_urdf(urdf: &Urdf, joints: &[String]) -> [(Option<Vec<f64>>, Vec<String>); 4] {
    let n = joints.len();
    let mut v = [
        vec![f64::NEG_INFINITY; n],
        vec![f64::INFINITY; n],
        vec![f64::INFINITY; n],
        vec![f64::INFINITY; n],
    ];
    let mut any = [false; 4];
    let mut warn: [Vec<String>; 4] = Default::default();
    for (k, name) in joints.iter().enumerate() {
        let Some(j) = urdf.joint(name) else { continue };
        let Some(l) = j.limit else { continue };
        if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
            if let (Some(lo), Some(hi)) = (l.lower, l.upper) {
                if lo < hi {
                    v[0][k] = lo;
                    v[1][k] = hi;
                    any[0] = true;
                    any[1] = true;
                } else {
                    let w = format!(
                        "joint {name}: URDF position limits lower {lo} >= upper {hi}; not used"
                    );
                    warn[0].push(w.clone());
                    warn[1].push(w);
                }
            }
        }
        for (i, what, val) in [(2, "velocity", l.velocity), (3, "effort", l.effort)] {
            match val {
                Some(x) if x > 0.0 => {
                    v[i][k] = x;
                    any[i] = true;
                }
                Some(x) => warn[i].push(format!(
                    "joint {name}: URDF {what} limit {x} is not positive; not used"
                )),
                None => {}
            }
        }
    }
    let [a, b, c, d] = v;
    let [wa, wb, wc, wd] = warn;
    [
        (any[0].then_some(a), wa),
        (any[1].then_some(b), wb),
        (any[2].then_some(c), wc),
        (any[3].then_some(d), wd),
    ]
}

/// The limits of `joints` and their sources; warnings about URDF limits
/// that would have been used go to `warnings` (once each).
pub(super) fn gather(
    params: &BTreeMap<String, String>,
    flags: &Limits,
    urdf: Option<&Urdf>,
    joints: &[String],
    warnings: &mut Vec<String>,
) -> Result<(Limits, LimitsSource)> {
    let n = joints.len();
    let [u_qmin, u_qmax, u_qd, u_tau] = match urdf {
        Some(u) => from_urdf(u, joints),
        None => Default::default(),
    };
    let mut used = |(v, w): (Option<Vec<f64>>, Vec<String>),
                    flag: &Option<Vec<f64>>,
                    meta: &Option<Vec<f64>>| {
        if flag.is_none() && meta.as_ref().is_none_or(|m| m.len() != n) {
            for x in w {
                if !warnings.contains(&x) {
                    warnings.push(x);
                }
            }
        }
        v
    };
    let m_qmin = json_vec(params, "limits.q_min_rad");
    let m_qmax = json_vec(params, "limits.q_max_rad");
    let m_qd = json_vec(params, "limits.qd_max_radps");
    let m_tau = json_vec(params, "limits.tau_max_nm");
    let u_qmin = used(u_qmin, &flags.q_min, &m_qmin);
    let u_qmax = used(u_qmax, &flags.q_max, &m_qmax);
    let u_qd = used(u_qd, &flags.qd_max, &m_qd);
    let u_tau = used(u_tau, &flags.tau_max, &m_tau);
    let (q_min, s_qmin) = merge(&flags.q_min, m_qmin, u_qmin, n, "q-min")?;
    let (q_max, s_qmax) = merge(&flags.q_max, m_qmax, u_qmax, n, "q-max")?;
    let (qd_max, s_qd) = merge(&flags.qd_max, m_qd, u_qd, n, "qd-max")?;
    let (qdd_max, s_qdd) = merge(
        &flags.qdd_max,
        json_vec(params, "limits.qdd_max_radps2"),
        None,
        n,
        "qdd-max",
    )?;
    let (qddd_max, s_qddd) = merge(&flags.qddd_max, None, None, n, "qddd-max")?;
    let (tau_max, s_tau) = merge(&flags.tau_max, m_tau, u_tau, n, "tau-max")?;
    Ok((
        Limits {
            q_min,
            q_max,
            qd_max,
            qdd_max,
            qddd_max,
            tau_max,
        },
        LimitsSource {
            q_min: s_qmin,
            q_max: s_qmax,
            qd_max: s_qd,
            qdd_max: s_qdd,
            qddd_max: s_qddd,
            tau_max: s_tau,
        },
    ))
}

/// The metadata value `key` read as a JSON array of numbers (`None` when
/// absent or not one).
pub(super) fn json_vec(p: &BTreeMap<String, String>, key: &str) -> Option<Vec<f64>> {
    p.get(key).and_then(|v| serde_json::from_str(v).ok())
}

#[cfg(test)]
mod tests {
    use super::LimitSource;

    #[test]
    fn a_sources_name_is_the_one_in_the_json() {
        for s in [LimitSource::Flag, LimitSource::Metadata, LimitSource::Urdf] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.as_str());
        }
    }
}
