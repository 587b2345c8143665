//! Where the feeds' samples go: the [`Sink`] trait, one method per kind of
//! sample, and [`Sample`], one call as a value, for the sinks that only
//! pass samples on (the analyzer-and-series tee, the decoding thread's
//! recorder): they implement [`Sink::sample`] once instead of six methods.
//! Also the [`Analyzer`] as a sink.

use crate::metrics::Analyzer;

/// Where decoded samples go (the [`Analyzer`], the figure series, or both).
/// Times s; joint vectors in the analyzed joints' order, NaN where a
/// message lacks a joint; empty slices where a field is absent.
///
/// Each method hands its sample to [`Sink::sample`] unless overridden, and
/// `sample` drops it unless overridden: a sink that treats each kind its own
/// way overrides the methods it uses, one that passes samples on overrides
/// `sample` alone.
pub trait Sink {
    /// Any sample, as one value (dropped unless overridden).
    fn sample(&mut self, _s: Sample<'_>) {}
    /// A measured joint state.
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64], tau: &[f64]) {
        self.sample(Sample::Actual(t, [q, qd, qdd, tau]))
    }
    /// A joint reference.
    fn reference(&mut self, t: f64, q: &[f64], qd: &[f64], qdd: &[f64]) {
        self.sample(Sample::Reference(t, [q, qd, qdd]))
    }
    /// A commanded torque, N m.
    fn commanded_torque(&mut self, t: f64, tau: &[f64]) {
        self.sample(Sample::CommandedTorque(t, tau))
    }
    /// An actual tool pose (x, y, alpha).
    fn pose(&mut self, t: f64, x: &[f64; 3]) {
        self.sample(Sample::Pose(t, *x))
    }
    /// A desired tool pose.
    fn pose_reference(&mut self, t: f64, x: &[f64; 3]) {
        self.sample(Sample::PoseReference(t, *x))
    }
    /// A desired tool twist (xdot, ydot, alphadot).
    fn twist_reference(&mut self, t: f64, v: &[f64; 3]) {
        self.sample(Sample::TwistReference(t, *v))
    }
}

/// One [`Sink`] call as a value: the method and its arguments, in order
/// (times s, units as there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample<'a> {
    /// [`Sink::actual`]: t, [q, qd, qdd, tau].
    Actual(f64, [&'a [f64]; 4]),
    /// [`Sink::reference`]: t, [q, qd, qdd].
    Reference(f64, [&'a [f64]; 3]),
    /// [`Sink::commanded_torque`]: t, tau.
    CommandedTorque(f64, &'a [f64]),
    /// [`Sink::pose`]: t, x.
    Pose(f64, [f64; 3]),
    /// [`Sink::pose_reference`]: t, x.
    PoseReference(f64, [f64; 3]),
    /// [`Sink::twist_reference`]: t, v.
    TwistReference(f64, [f64; 3]),
}

impl Sample<'_> {
    /// Makes this call on `to`.
    #[inline]
    pub fn send(self, to: &mut (impl Sink + ?Sized)) {
        match self {
            Sample::Actual(t, [q, qd, qdd, tau]) => to.actual(t, q, qd, qdd, tau),
            Sample::Reference(t, [q, qd, qdd]) => to.reference(t, q, qd, qdd),
            Sample::CommandedTorque(t, tau) => to.commanded_torque(t, tau),
            Sample::Pose(t, x) => to.pose(t, &x),
            Sample::PoseReference(t, x) => to.pose_reference(t, &x),
            Sample::TwistReference(t, v) => to.twist_reference(t, &v),
        }
    }
}

/// The analyzer takes every kind but the desired twist (figures only).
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
