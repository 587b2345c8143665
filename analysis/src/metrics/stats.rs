//! Streaming statistics of an error signal: RMS, mean, population standard
//! deviation (Welford), max |e| and when, final value; and a bounded,
//! adaptively decimated copy of the paired series for the lag estimate.

use serde::Serialize;

/// Streaming accumulator of one error signal e(t).
#[derive(Debug, Clone, Default)]
pub struct ErrorAccumulator {
    n: u64,
    mean: f64,
    m2: f64,
    sumsq: f64,
    max_abs: f64,
    t_max_abs: f64,
    last: f64,
    nonfinite: u64,
}

/// Statistics of one error signal (units of the signal; times s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Joint name or operational axis.
    pub name: String,
    /// sqrt(mean(e^2)).
    pub rms: f64,
    /// mean(e).
    pub mean: f64,
    /// Population standard deviation of e.
    pub std: f64,
    /// max |e|.
    pub max_abs: f64,
    /// Time of max |e|, s from the log's start.
    pub t_max_abs: f64,
    /// e at the last paired sample.
    pub r#final: f64,
    /// Lag of the actual behind the reference from the cross-correlation, s
    /// (positive: the actual lags); null when the reference does not move.
    pub lag_s: Option<f64>,
    /// Paired samples used.
    pub samples: u64,
    /// Samples skipped because a value was NaN or infinite.
    pub nonfinite_samples: u64,
}

impl ErrorAccumulator {
    /// Adds e at time t (s).
    pub fn push(&mut self, t: f64, e: f64) {
        if !e.is_finite() {
            self.nonfinite += 1;
            return;
        }
        self.n += 1;
        let d = e - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (e - self.mean);
        self.sumsq += e * e;
        if e.abs() > self.max_abs || self.n == 1 {
            self.max_abs = e.abs();
            self.t_max_abs = t;
        }
        self.last = e;
    }

    /// The statistics so far (NaN fields when there were no samples).
    pub fn stats(&self, name: &str, lag_s: Option<f64>) -> ErrorStats {
        let n = self.n as f64;
        let nan = f64::NAN;
        ErrorStats {
            name: name.to_string(),
            rms: if self.n > 0 {
                (self.sumsq / n).sqrt()
            } else {
                nan
            },
            mean: if self.n > 0 { self.mean } else { nan },
            std: if self.n > 0 {
                (self.m2 / n).max(0.0).sqrt()
            } else {
                nan
            },
            max_abs: if self.n > 0 { self.max_abs } else { nan },
            t_max_abs: if self.n > 0 { self.t_max_abs } else { nan },
            r#final: if self.n > 0 { self.last } else { nan },
            lag_s,
            samples: self.n,
            nonfinite_samples: self.nonfinite,
        }
    }
}

/// At most this many points are kept per decimated series.
pub const MAX_POINTS: usize = 1 << 16;

/// A series of (actual, reference) pairs kept at most [`MAX_POINTS`] long by
/// averaging neighbours in pairs whenever it fills up, so memory is bounded
/// and short runs keep full resolution.
#[derive(Debug, Clone, Default)]
pub struct PairSeries {
    a: Vec<f64>,
    r: Vec<f64>,
    factor: u64,
    acc: (f64, f64, u64),
    t_first: Option<f64>,
    t_last: f64,
    n: u64,
}

impl PairSeries {
    /// Adds a pair at time t.
    pub fn push(&mut self, t: f64, actual: f64, reference: f64) {
        if !(actual.is_finite() && reference.is_finite()) {
            return;
        }
        if self.factor == 0 {
            self.factor = 1;
        }
        self.t_first.get_or_insert(t);
        self.t_last = t;
        self.n += 1;
        self.acc.0 += actual;
        self.acc.1 += reference;
        self.acc.2 += 1;
        if self.acc.2 == self.factor {
            let k = self.acc.2 as f64;
            self.a.push(self.acc.0 / k);
            self.r.push(self.acc.1 / k);
            self.acc = (0.0, 0.0, 0);
            if self.a.len() >= MAX_POINTS {
                halve(&mut self.a);
                halve(&mut self.r);
                self.factor *= 2;
            }
        }
    }

    /// Sample spacing of the kept series, s (from the mean input spacing).
    fn dt(&self) -> Option<f64> {
        let t0 = self.t_first?;
        (self.n > 1).then(|| (self.t_last - t0) / (self.n - 1) as f64 * self.factor as f64)
    }

    /// Lag of the actual behind the reference: the shift that maximises the
    /// Pearson correlation of the two (mean-removed) series over
    /// lags up to min(2 s, a quarter of the run), refined by a parabola
    /// through the peak. None when either signal is (nearly) constant.
    pub fn lag_s(&self) -> Option<f64> {
        let dt = self.dt().filter(|d| *d > 0.0)?;
        let (mut a, mut r) = (self.a.clone(), self.r.clone());
        let mut dt = dt;
        let max_lag_s = 2.0f64.min(dt * a.len() as f64 / 4.0);
        // Bound the work to ~2e7 multiply-adds by further averaging.
        while a.len() > 16 && a.len() as f64 * (2.0 * max_lag_s / dt + 1.0) > 2e7 {
            halve(&mut a);
            halve(&mut r);
            dt *= 2.0;
        }
        let n = a.len();
        if n < 8 {
            return None;
        }
        let centre = |v: &mut Vec<f64>| {
            let m = v.iter().sum::<f64>() / v.len() as f64;
            v.iter_mut().for_each(|x| *x -= m);
            v.iter().map(|x| x * x).sum::<f64>()
        };
        let (va, vr) = (centre(&mut a), centre(&mut r));
        let scale = r.iter().chain(a.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
        if !(vr > 1e-18 * n as f64 && va > 1e-18 * n as f64) || scale == 0.0 {
            return None;
        }
        let k_max = ((max_lag_s / dt).floor() as i64).min(n as i64 / 4).max(1);
        let corr = |k: i64| -> f64 {
            // Pearson correlation of a[i] and r[i - k] over their overlap.
            let (lo, hi) = if k >= 0 {
                (k as usize, n)
            } else {
                (0, (n as i64 + k) as usize)
            };
            let (mut ar, mut aa, mut rr) = (0.0, 0.0, 0.0);
            for i in lo..hi {
                let (x, y) = (a[i], r[(i as i64 - k) as usize]);
                ar += x * y;
                aa += x * x;
                rr += y * y;
            }
            if aa > 0.0 && rr > 0.0 {
                ar / (aa * rr).sqrt()
            } else {
                f64::NEG_INFINITY
            }
        };
        let cs: Vec<f64> = (-k_max..=k_max).map(corr).collect();
        let (best, _) =
            cs.iter().enumerate().fold(
                (0, f64::NEG_INFINITY),
                |b, (i, &c)| if c > b.1 { (i, c) } else { b },
            );
        let mut k = best as f64 - k_max as f64;
        if best > 0 && best + 1 < cs.len() {
            let (y0, y1, y2) = (cs[best - 1], cs[best], cs[best + 1]);
            let den = y0 - 2.0 * y1 + y2;
            if den < 0.0 {
                k += 0.5 * (y0 - y2) / den;
            }
        }
        Some(k * dt)
    }
}

fn halve(v: &mut Vec<f64>) {
    let n = v.len() / 2;
    for i in 0..n {
        v[i] = 0.5 * (v[2 * i] + v[2 * i + 1]);
    }
    v.truncate(n);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_of_a_sinusoid() {
        let mut acc = ErrorAccumulator::default();
        let n = 100_000;
        for i in 0..n {
            let t = i as f64 * 1e-3;
            acc.push(t, 2.0 * (std::f64::consts::TAU * t).sin() + 0.5);
        }
        let s = acc.stats("e", None);
        assert!((s.mean - 0.5).abs() < 1e-9);
        assert!((s.std - 2f64.sqrt()).abs() < 1e-6);
        assert!((s.rms - (2.0f64 + 0.25).sqrt()).abs() < 1e-6);
        assert!((s.max_abs - 2.5).abs() < 1e-6 && (s.t_max_abs.fract() - 0.25).abs() < 1e-9);
    }

    #[test]
    fn lag_of_a_delayed_sinusoid_is_found_also_after_decimation() {
        for (n, delay) in [(10_000usize, 0.0375), (400_000, 0.12)] {
            let mut p = PairSeries::default();
            for i in 0..n {
                let t = i as f64 * 1e-3;
                let f = |t: f64| (std::f64::consts::TAU * 0.4 * t).sin();
                p.push(t, f(t - delay), f(t));
            }
            let lag = p.lag_s().unwrap();
            assert!(
                (lag - delay).abs() < 2e-3 + 1e-3 * (n as f64 / 10_000.0),
                "n {n}: {lag} vs {delay}"
            );
        }
        let mut flat = PairSeries::default();
        for i in 0..1000 {
            flat.push(i as f64, i as f64 * 0.1, 1.0);
        }
        assert_eq!(flat.lag_s(), None);
    }
}
