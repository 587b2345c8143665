//! Pairs an actual signal with a reference recorded on another topic: each
//! actual sample is matched with the reference linearly interpolated at its
//! time (exact when both share stamps, as pumalab's do), whatever order the
//! two topics arrive in. Memory is bounded: actual samples wait only until a
//! reference at or after their time arrives.

use std::collections::VecDeque;

/// Most actual samples kept waiting for a later reference.
pub const MAX_PENDING: usize = 100_000;

/// A matched sample: time, actual values, reference values.
pub type Pair<'a> = (f64, &'a [f64], &'a [f64]);

/// The pairing state for vectors of `n` values.
#[derive(Debug, Clone)]
pub struct Pairer {
    n: usize,
    pending: VecDeque<(f64, Vec<f64>)>,
    prev_ref: Option<(f64, Vec<f64>)>,
    last_ref: Option<(f64, Vec<f64>)>,
    scratch: Vec<f64>,
    unpaired: u64,
}

impl Pairer {
    /// Pairs vectors of `n` values.
    pub fn new(n: usize) -> Self {
        Pairer { n, pending: VecDeque::new(), prev_ref: None, last_ref: None, scratch: vec![0.0; n], unpaired: 0 }
    }

    /// Actual samples that had no reference before them (dropped).
    pub fn unpaired(&self) -> u64 {
        self.unpaired
    }

    /// Adds an actual sample; `emit` gets any pairs that became complete.
    pub fn actual(&mut self, t: f64, v: &[f64], emit: &mut impl FnMut(Pair)) {
        if let Some((tr, r)) = &self.last_ref {
            if t <= *tr && self.pending.is_empty() {
                // The reference is already past: interpolate now.
                interpolate(self.prev_ref.as_ref(), (*tr, r), t, &mut self.scratch);
                emit((t, v, &self.scratch));
                return;
            }
        }
        if self.pending.len() >= MAX_PENDING {
            self.flush_one(emit);
        }
        self.pending.push_back((t, v[..self.n.min(v.len())].to_vec()));
    }

    /// Adds a reference sample.
    pub fn reference(&mut self, t: f64, r: &[f64], emit: &mut impl FnMut(Pair)) {
        let r = r[..self.n.min(r.len())].to_vec();
        self.prev_ref = self.last_ref.take();
        self.last_ref = Some((t, r));
        while let Some((ta, _)) = self.pending.front() {
            if *ta > t {
                break;
            }
            let Some((ta, a)) = self.pending.pop_front() else { break };
            match (&self.prev_ref, &self.last_ref) {
                (None, Some((tr, _))) if ta < *tr => self.unpaired += 1,
                (prev, Some((tr, rv))) => {
                    interpolate(prev.as_ref(), (*tr, rv), ta, &mut self.scratch);
                    emit((ta, &a, &self.scratch));
                }
                _ => self.unpaired += 1,
            }
        }
    }

    fn flush_one(&mut self, emit: &mut impl FnMut(Pair)) {
        if let Some((ta, a)) = self.pending.pop_front() {
            match &self.last_ref {
                Some((_, r)) => emit((ta, &a, r)),
                None => self.unpaired += 1,
            }
        }
    }

    /// Pairs what is left with the last reference (held).
    pub fn finish(&mut self, emit: &mut impl FnMut(Pair)) {
        while !self.pending.is_empty() {
            self.flush_one(emit);
        }
    }
}

fn interpolate(prev: Option<&(f64, Vec<f64>)>, (t1, r1): (f64, &Vec<f64>), t: f64, out: &mut [f64]) {
    match prev {
        Some((t0, r0)) if t1 > *t0 && t < t1 && t >= *t0 => {
            let w = (t - t0) / (t1 - t0);
            for i in 0..out.len().min(r0.len()).min(r1.len()) {
                out[i] = r0[i] + w * (r1[i] - r0[i]);
            }
        }
        _ => {
            for i in 0..out.len().min(r1.len()) {
                out[i] = r1[i];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_stamps_pair_exactly_in_either_order() {
        for actual_first in [true, false] {
            let mut p = Pairer::new(1);
            let mut got = Vec::new();
            let mut emit = |(t, a, r): Pair| got.push((t, a[0], r[0]));
            for k in 0..5 {
                let t = k as f64;
                if actual_first {
                    p.actual(t, &[10.0 * t], &mut emit);
                    p.reference(t, &[t], &mut emit);
                } else {
                    p.reference(t, &[t], &mut emit);
                    p.actual(t, &[10.0 * t], &mut emit);
                }
            }
            p.finish(&mut emit);
            assert_eq!(got, (0..5).map(|k| (k as f64, 10.0 * k as f64, k as f64)).collect::<Vec<_>>(), "{actual_first}");
        }
    }

    #[test]
    fn references_are_interpolated_at_actual_times() {
        let mut p = Pairer::new(1);
        let mut got = Vec::new();
        let mut emit = |(t, _a, r): Pair| got.push((t, r[0]));
        p.reference(0.0, &[0.0], &mut emit);
        p.actual(0.25, &[0.0], &mut emit);
        p.actual(0.5, &[0.0], &mut emit);
        p.reference(1.0, &[2.0], &mut emit);
        assert_eq!(got, vec![(0.25, 0.5), (0.5, 1.0)]);
    }
}
