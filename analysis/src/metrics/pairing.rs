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

/// The pairing state for vectors of `n` values. Buffers are reused: no
/// allocation per sample once warmed up.
#[derive(Debug, Clone)]
pub struct Pairer {
    n: usize,
    /// Waiting actual samples: times, and their values flattened.
    pending_t: VecDeque<f64>,
    pending_v: VecDeque<f64>,
    prev_ref: Option<(f64, Vec<f64>)>,
    last_ref: Option<(f64, Vec<f64>)>,
    spare: Vec<f64>,
    scratch: Vec<f64>,
    actual_buf: Vec<f64>,
    unpaired: u64,
}

impl Pairer {
    /// Pairs vectors of `n` values.
    pub fn new(n: usize) -> Self {
        Pairer {
            n,
            pending_t: VecDeque::new(),
            pending_v: VecDeque::new(),
            prev_ref: None,
            last_ref: None,
            spare: Vec::with_capacity(n),
            scratch: vec![0.0; n],
            actual_buf: vec![0.0; n],
            unpaired: 0,
        }
    }

    /// Actual samples that had no reference before them (dropped).
    pub fn unpaired(&self) -> u64 {
        self.unpaired
    }

    fn copy_padded(dst: &mut Vec<f64>, src: &[f64], n: usize) {
        dst.clear();
        dst.extend(src.iter().take(n));
        dst.resize(n, f64::NAN);
    }

    /// Adds an actual sample; `emit` gets any pairs that became complete.
    pub fn actual(&mut self, t: f64, v: &[f64], emit: &mut impl FnMut(Pair)) {
        if let Some((tr, r)) = &self.last_ref {
            if t <= *tr && self.pending_t.is_empty() {
                // The reference is already past: interpolate now.
                interpolate(self.prev_ref.as_ref(), (*tr, r), t, &mut self.scratch);
                Self::copy_padded(&mut self.actual_buf, v, self.n);
                emit((t, &self.actual_buf, &self.scratch));
                return;
            }
        }
        if self.pending_t.len() >= MAX_PENDING {
            self.flush_one(emit);
        }
        self.pending_t.push_back(t);
        self.pending_v.extend(v.iter().take(self.n));
        for _ in v.len()..self.n {
            self.pending_v.push_back(f64::NAN);
        }
    }

    fn pop_pending(&mut self) -> Option<f64> {
        let t = self.pending_t.pop_front()?;
        self.actual_buf.clear();
        for _ in 0..self.n {
            self.actual_buf
                .push(self.pending_v.pop_front().unwrap_or(f64::NAN));
        }
        Some(t)
    }

    /// Adds a reference sample.
    pub fn reference(&mut self, t: f64, r: &[f64], emit: &mut impl FnMut(Pair)) {
        let mut buf = std::mem::take(&mut self.spare);
        Self::copy_padded(&mut buf, r, self.n);
        if let Some((_, old)) = self.prev_ref.take() {
            self.spare = old;
        }
        self.prev_ref = self.last_ref.take();
        self.last_ref = Some((t, buf));
        while let Some(&ta) = self.pending_t.front() {
            if ta > t {
                break;
            }
            let Some(ta) = self.pop_pending() else { break };
            match (&self.prev_ref, &self.last_ref) {
                (None, Some((tr, _))) if ta < *tr => self.unpaired += 1,
                (prev, Some((tr, rv))) => {
                    interpolate(prev.as_ref(), (*tr, rv), ta, &mut self.scratch);
                    emit((ta, &self.actual_buf, &self.scratch));
                }
                _ => self.unpaired += 1,
            }
        }
    }

    fn flush_one(&mut self, emit: &mut impl FnMut(Pair)) {
        if let Some(ta) = self.pop_pending() {
            match &self.last_ref {
                Some((_, r)) => emit((ta, &self.actual_buf, r)),
                None => self.unpaired += 1,
            }
        }
    }

    /// Pairs what is left with the last reference (held).
    pub fn finish(&mut self, emit: &mut impl FnMut(Pair)) {
        while !self.pending_t.is_empty() {
            self.flush_one(emit);
        }
    }
}

fn interpolate(
    prev: Option<&(f64, Vec<f64>)>,
    (t1, r1): (f64, &Vec<f64>),
    t: f64,
    out: &mut [f64],
) {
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
            assert_eq!(
                got,
                (0..5)
                    .map(|k| (k as f64, 10.0 * k as f64, k as f64))
                    .collect::<Vec<_>>(),
                "{actual_first}"
            );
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
