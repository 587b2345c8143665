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
    /// (positive: the actual lags; see [`PairSeries::lag`]); null when it is
    /// not defined, and then `lag_reason` says why.
    pub lag_s: Option<f64>,
    /// The bound of the lag search, s: |lag_s| <= this (null when no search
    /// ran: too few samples, or a signal that does not move).
    pub lag_bound_s: Option<f64>,
    /// Why `lag_s` is null (null when it is not).
    pub lag_reason: Option<String>,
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

    /// Samples used so far.
    pub fn samples(&self) -> u64 {
        self.n
    }

    /// The statistics so far (NaN fields when there were no samples), with
    /// the lag estimate of the same signal.
    pub fn stats(&self, name: &str, lag: Lag) -> ErrorStats {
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
            lag_s: lag.lag_s,
            lag_bound_s: lag.bound_s,
            lag_reason: lag.reason,
            samples: self.n,
            nonfinite_samples: self.nonfinite,
        }
    }
}

/// At most this many points are kept per decimated series.
pub const MAX_POINTS: usize = 1 << 16;

/// Default bound of the lag search, s, before the signal's own bound (a
/// quarter of the reference's dominant period) and the run's (a quarter of
/// its length) apply.
pub const DEFAULT_MAX_LAG_S: f64 = 1.0;

/// A lag is reported only where the Pearson correlation of the actual and
/// the shifted reference reaches this at the chosen peak.
pub const MIN_LAG_CORRELATION: f64 = 0.5;

/// Correlation peaks within this of the highest count as repeats of it (a
/// periodic signal's peaks one period apart), of which the one nearest zero
/// lag is the estimate.
pub const PEAK_TOLERANCE: f64 = 0.05;

/// The lag search over all shifts costs at most about this many
/// multiply-adds (the series is averaged down until it does); the
/// autocorrelation for the default bound costs at most half as much, and
/// following the peak back to full resolution a few dozen passes over the
/// kept series ([`MAX_POINTS`]), so the whole estimate stays under ~2e7.
pub const LAG_WORK: f64 = 1e7;

/// The lag estimate of one (actual, reference) pair of signals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Lag {
    /// Lag of the actual behind the reference, s (positive: the actual
    /// lags); None when it is not defined, and then `reason` says why.
    pub lag_s: Option<f64>,
    /// The search bound used, s: |lag| <= this (None when no search ran).
    pub bound_s: Option<f64>,
    /// Why `lag_s` is None.
    pub reason: Option<String>,
}

impl Lag {
    fn none(bound_s: Option<f64>, reason: String) -> Self {
        Lag {
            lag_s: None,
            bound_s,
            reason: Some(reason),
        }
    }
}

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

    /// Lag of the actual behind the reference, s (positive: the actual
    /// lags), from the Pearson correlation c(k) of the mean-removed actual
    /// a(t) with the reference shifted by k samples, r(t - k dt), over
    /// their overlap:
    ///
    /// - the search runs over |lag| <= a bound: `max_lag_s` if given, else
    ///   the smallest of [`DEFAULT_MAX_LAG_S`] and a quarter of the
    ///   reference's dominant period (the first zero of its
    ///   autocorrelation: for a sinusoid a quarter period, to a few per
    ///   cent over a run of a few periods), and
    ///   never more than a quarter of the run;
    /// - of the local maxima of c within [`PEAK_TOLERANCE`] of the highest
    ///   (a periodic signal's peaks repeat every period), the one nearest
    ///   zero lag is taken, so a periodic signal is never a period off;
    /// - it is found on the series averaged down until the search costs at
    ///   most about [`LAG_WORK`] multiply-adds, followed back to the kept
    ///   series' full resolution, and refined to a fraction of a sample by
    ///   a parabola through the peak and its neighbours.
    ///
    /// No lag (with the reason) when there are fewer than 8 samples, when
    /// either signal does not move (standard deviation <= 1e-9 x
    /// max(1, |mean|)), when the correlation at the peak is below
    /// [`MIN_LAG_CORRELATION`], or when the best correlation lies at the
    /// search bound (the lag may exceed it).
    pub fn lag(&self, max_lag_s: Option<f64>) -> Lag {
        let n0 = self.a.len();
        let dt0 = self.dt().filter(|d| *d > 0.0 && d.is_finite());
        let Some(dt0) = dt0.filter(|_| n0 >= 8) else {
            return Lag::none(None, format!("too few paired samples ({})", self.n));
        };
        let (mut a, mut r) = (self.a.clone(), self.r.clone());
        for (v, what) in [(&mut r, "reference"), (&mut a, "actual")] {
            let (std, mean) = centre(v);
            if std.is_nan() || std <= 1e-9 * mean.abs().max(1.0) {
                let how = if std == 0.0 {
                    "constant".to_string()
                } else {
                    format!("standard deviation {std:.1e}")
                };
                return Lag::none(None, format!("the {what} does not move ({how})"));
            }
        }
        let run_cap = dt0 * n0 as f64 / 4.0;
        let cap = max_lag_s.unwrap_or(DEFAULT_MAX_LAG_S).min(run_cap);
        // The pyramid of averaged series, down to the level whose search
        // over +-cap fits the budget.
        let fits = |n: usize, dt: f64, bound: f64| {
            n <= 16 || n as f64 * (2.0 * (bound / dt).floor() + 1.0) <= LAG_WORK
        };
        let mut levels = vec![(a, r)];
        let mut dt_of = vec![dt0];
        while !fits(levels.last().unwrap().0.len(), *dt_of.last().unwrap(), cap) {
            let (mut a, mut r) = levels.last().unwrap().clone();
            halve(&mut a);
            halve(&mut r);
            levels.push((a, r));
            dt_of.push(dt_of.last().unwrap() * 2.0);
        }
        let bound = match max_lag_s {
            Some(_) => cap,
            None => {
                let (r, dt) = (&levels.last().unwrap().1, *dt_of.last().unwrap());
                quarter_period(r, (cap / dt).floor() as i64).map_or(cap, |k| cap.min(k * dt))
            }
        };
        // The finest level whose search fits.
        let s = (0..levels.len())
            .find(|&l| fits(levels[l].0.len(), dt_of[l], bound))
            .unwrap_or(levels.len() - 1);
        let (a, r) = (&levels[s].0, &levels[s].1);
        let k_max = ((bound / dt_of[s]).floor() as i64)
            .min(a.len() as i64 / 4)
            .max(1);
        let bound_s = k_max as f64 * dt_of[s];
        let cs: Vec<f64> = (-k_max..=k_max).map(|k| corr(a, r, k)).collect();
        let best = cs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let peak = (1..cs.len() - 1)
            .filter(|&i| cs[i] >= cs[i - 1] && cs[i] > cs[i + 1])
            .filter(|&i| cs[i] >= best - PEAK_TOLERANCE)
            .min_by_key(|&i| (i as i64 - k_max).abs());
        let Some(i) = peak else {
            return at_bound(bound_s);
        };
        if cs[i] < MIN_LAG_CORRELATION {
            return Lag::none(
                Some(bound_s),
                format!(
                    "the correlation of actual and reference peaks at {:.2}, below {}: too \
                     weak to define a lag",
                    cs[i], MIN_LAG_CORRELATION
                ),
            );
        }
        // Follow the peak down to the full resolution.
        let mut k = i as i64 - k_max;
        let mut k_lim = k_max;
        for l in (0..s).rev() {
            let (a, r) = (&levels[l].0, &levels[l].1);
            k_lim = (2 * k_lim).min(a.len() as i64 / 4);
            k = climb(a, r, (2 * k).clamp(-k_lim, k_lim), k_lim);
        }
        if k.abs() >= k_lim {
            return at_bound(bound_s);
        }
        let (a, r) = (&levels[0].0, &levels[0].1);
        let (y0, y1, y2) = (corr(a, r, k - 1), corr(a, r, k), corr(a, r, k + 1));
        let den = y0 - 2.0 * y1 + y2;
        let mut kf = k as f64;
        if den < 0.0 && y1 >= y0 && y1 >= y2 {
            kf += 0.5 * (y0 - y2) / den;
        }
        Lag {
            lag_s: Some(kf * dt0),
            bound_s: Some(bound_s),
            reason: None,
        }
    }
}

fn at_bound(bound_s: f64) -> Lag {
    Lag::none(
        Some(bound_s),
        format!(
            "the correlation is highest at the search bound (+-{} s): the lag may exceed it \
             (--max-lag sets the bound)",
            secs(bound_s)
        ),
    )
}

/// Removes the mean of `v`; returns (standard deviation, mean).
fn centre(v: &mut [f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    v.iter_mut().for_each(|x| *x -= m);
    ((v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(), m)
}

/// Pearson correlation of a[i] and r[i - k] over their overlap (both
/// mean-removed); -inf where either is zero there.
fn corr(a: &[f64], r: &[f64], k: i64) -> f64 {
    let n = a.len().min(r.len());
    let (lo, hi) = if k >= 0 {
        ((k as usize).min(n), n)
    } else {
        (0, n.saturating_sub(k.unsigned_abs() as usize))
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
}

/// The first zero of the autocorrelation of `r` (samples, linearly
/// interpolated) within `k_max` samples: a quarter of the dominant period.
fn quarter_period(r: &[f64], k_max: i64) -> Option<f64> {
    let mut prev = 1.0;
    for k in 1..=k_max {
        let c = corr(r, r, k);
        if !c.is_finite() {
            return None;
        }
        if c <= 0.0 {
            return Some((k - 1) as f64 + prev / (prev - c));
        }
        prev = c;
    }
    None
}

/// From lag `k`, steps towards higher correlation until a local maximum
/// (at most 16 steps), within |k| <= k_lim.
fn climb(a: &[f64], r: &[f64], mut k: i64, k_lim: i64) -> i64 {
    let mut c = corr(a, r, k);
    for _ in 0..16 {
        let (lo, hi) = (
            (k > -k_lim).then(|| corr(a, r, k - 1)),
            (k < k_lim).then(|| corr(a, r, k + 1)),
        );
        let (lo, hi) = (
            lo.unwrap_or(f64::NEG_INFINITY),
            hi.unwrap_or(f64::NEG_INFINITY),
        );
        if hi > c && hi >= lo {
            k += 1;
            c = hi;
        } else if lo > c {
            k -= 1;
            c = lo;
        } else {
            break;
        }
    }
    k
}

/// A time in s for the reasons: 3 decimals, or 3 significant digits below 10 ms.
fn secs(v: f64) -> String {
    if v >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.2e}")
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
        let s = acc.stats("e", Lag::default());
        assert!((s.mean - 0.5).abs() < 1e-9);
        assert!((s.std - 2f64.sqrt()).abs() < 1e-6);
        assert!((s.rms - (2.0f64 + 0.25).sqrt()).abs() < 1e-6);
        assert!((s.max_abs - 2.5).abs() < 1e-6 && (s.t_max_abs.fract() - 0.25).abs() < 1e-9);
    }

    /// A seeded normal deviate source (splitmix64, Box-Muller).
    struct Noise(u64);

    impl Noise {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }

        fn normal(&mut self) -> f64 {
            let (u, v) = (1.0 - self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    /// r = off + amp sin(w t), a = r(t - lag) + noise, at `rate` Hz for
    /// `seconds`; the noise's standard deviation is `noise` x amp.
    fn sinusoid(
        period: f64,
        amp: f64,
        lag: f64,
        noise: f64,
        seconds: f64,
        rate: f64,
        seed: u64,
    ) -> PairSeries {
        let mut rng = Noise(seed);
        let w = std::f64::consts::TAU / period;
        let off = 0.3;
        let mut p = PairSeries::default();
        for i in 0..=(seconds * rate).round() as usize {
            let t = i as f64 / rate;
            let r = off + amp * (w * t).sin();
            let a = off + amp * (w * (t - lag)).sin() + noise * amp * rng.normal();
            p.push(t, a, r);
        }
        p
    }

    #[test]
    fn lag_of_sinusoids_is_the_peak_nearest_zero_to_a_fraction_of_a_sample() {
        let mut seed = 1;
        for period in [0.5f64, 2.0, 7.0] {
            let seconds = 4.0 * period.max(2.5);
            let (rate, w) = (1000.0, std::f64::consts::TAU / period);
            // The default bound: a quarter period, at most 1 s (the run is
            // longer than 4 s); the autocorrelation's zero over a finite run
            // is a quarter period to a few per cent.
            let bound = (period / 4.0).min(DEFAULT_MAX_LAG_S);
            for amp in [1e-3, 0.05, 2.0] {
                for lag in [0.002, 0.003, 0.0125, 0.04, -0.003, -0.03] {
                    for noise in [0.0, 0.02] {
                        seed += 1;
                        let p = sinusoid(period, amp, lag, noise, seconds, rate, seed);
                        let l = p.lag(None);
                        let what = format!("P {period} s, A {amp}, lag {lag} s, noise {noise}");
                        let got = l.lag_s.unwrap_or_else(|| panic!("{what}: {l:?}"));
                        assert_eq!(l.reason, None);
                        let b = l.bound_s.unwrap();
                        assert!((b - bound).abs() < 0.05 * bound, "{what}: bound {b}");
                        // Noiseless: 1e-3 of a sample; with noise five times
                        // the estimate's standard deviation, noise / (w
                        // sqrt(N / 2)).
                        let n = seconds * rate;
                        let tol = 1e-6 + 5.0 * noise / (w * (n / 2.0).sqrt());
                        assert!((got - lag).abs() < tol, "{what}: {got} (tolerance {tol:e})");
                    }
                }
            }
        }
    }

    #[test]
    fn a_bound_wider_than_the_period_still_gives_the_peak_nearest_zero() {
        // Peaks of a 0.5 s sinusoid repeat every 0.5 s within +-1.2 s.
        for lag in [0.02, -0.02, 0.003] {
            let p = sinusoid(0.5, 0.4, lag, 0.01, 10.0, 1000.0, 7);
            let l = p.lag(Some(1.2));
            assert!((l.lag_s.unwrap() - lag).abs() < 2e-4, "{lag}: {l:?}");
            assert!((l.bound_s.unwrap() - 1.2).abs() < 1e-9);
        }
        // A bound is at most a quarter of the run.
        let p = sinusoid(2.0, 0.4, 0.01, 0.0, 4.0, 1000.0, 7);
        let l = p.lag(Some(5.0));
        assert!((l.bound_s.unwrap() - 1.0).abs() < 1e-3, "{l:?}");
        assert!((l.lag_s.unwrap() - 0.01).abs() < 1e-6, "{l:?}");
    }

    #[test]
    fn a_lag_at_or_beyond_the_bound_is_null_with_the_reason() {
        // Default bound 0.5 s for a 2 s period; the lag is 0.6 s.
        let l = sinusoid(2.0, 1.0, 0.6, 0.0, 10.0, 1000.0, 3).lag(None);
        assert_eq!(l.lag_s, None, "{l:?}");
        assert!(l.reason.as_ref().unwrap().contains("search bound"), "{l:?}");
        assert!(l.bound_s.unwrap() < 0.6);
        // A bound below the lag.
        let l = sinusoid(7.0, 1.0, -0.3, 0.0, 20.0, 1000.0, 3).lag(Some(0.2));
        assert_eq!(l.lag_s, None, "{l:?}");
        assert!(l.reason.as_ref().unwrap().contains("+-0.200 s"), "{l:?}");
    }

    #[test]
    fn signals_that_do_not_move_or_do_not_match_have_no_lag() {
        let mut p = PairSeries::default();
        for i in 0..5000 {
            let t = i as f64 * 1e-3;
            p.push(t, 0.7 + 0.1 * (6.0 * t).sin(), 0.7);
        }
        let l = p.lag(None);
        assert_eq!((l.lag_s, l.bound_s), (None, None));
        assert!(l.reason.unwrap().contains("the reference does not move"));
        let mut p = PairSeries::default();
        for i in 0..5000 {
            let t = i as f64 * 1e-3;
            p.push(t, 1e6, 1e6 + (6.0 * t).sin());
        }
        let l = p.lag(None);
        assert!(l.reason.unwrap().contains("the actual does not move"));
        let mut p = PairSeries::default();
        for i in 0..5 {
            p.push(i as f64, i as f64, i as f64);
        }
        let l = p.lag(None);
        assert!(l.reason.unwrap().contains("too few"));
        // An actual that is noise unrelated to the reference.
        let mut rng = Noise(11);
        let mut p = PairSeries::default();
        for i in 0..10_000 {
            let t = i as f64 * 1e-3;
            p.push(t, rng.normal(), (std::f64::consts::PI * t).sin());
        }
        let l = p.lag(None);
        assert_eq!(l.lag_s, None, "{l:?}");
        assert!(l.reason.as_ref().unwrap().contains("too weak"), "{l:?}");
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
            let lag = p.lag(None).lag_s.unwrap();
            assert!((lag - delay).abs() < 1e-5, "n {n}: {lag} vs {delay}");
        }
        let mut flat = PairSeries::default();
        for i in 0..1000 {
            flat.push(i as f64, i as f64 * 0.1, 1.0);
        }
        assert_eq!(flat.lag(None).lag_s, None);
    }
}
