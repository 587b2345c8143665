//! A message's time in s since the run's start: the header stamp when it
//! is set, else the log time; computed in i64 where every step fits, i128
//! otherwise, the same f64 either way.

/// The time of a message in s since `t0_ns`: its header stamp (`sec`,
/// `nsec`, as the extractor read them) when set and finite, else its log
/// time. Computed in i64 where every step fits, which gives the same
/// integer, so the same f64, as the i128 computation; i128 only otherwise.
#[inline]
pub(super) fn seconds_since(sec: f64, nsec: f64, log_time_ns: u64, t0_ns: u64) -> f64 {
    let stamped = sec.is_finite() && nsec.is_finite() && (sec != 0.0 || nsec != 0.0);
    // Below 2^62 in magnitude, `as i64` truncates as `as i128` does.
    const FITS: f64 = 4.6e18;
    let fast = if stamped {
        if nsec.abs() < FITS && sec.abs() < FITS {
            (sec as i64)
                .checked_mul(1_000_000_000)
                .and_then(|s| s.checked_add(nsec as i64))
        } else {
            None
        }
    } else {
        i64::try_from(log_time_ns).ok()
    };
    match (fast, i64::try_from(t0_ns)) {
        (Some(ns), Ok(t0)) => match ns.checked_sub(t0) {
            Some(d) => d as f64 * 1e-9,
            None => seconds_since_wide(stamped, sec, nsec, log_time_ns, t0_ns),
        },
        _ => seconds_since_wide(stamped, sec, nsec, log_time_ns, t0_ns),
    }
}

/// [`seconds_since`] in i128, for times i64 cannot hold.
#[inline(never)]
fn seconds_since_wide(stamped: bool, sec: f64, nsec: f64, log_time_ns: u64, t0_ns: u64) -> f64 {
    let stamp_ns = if stamped {
        sec as i64 as i128 * 1_000_000_000 + nsec as i128
    } else {
        log_time_ns as i128
    };
    (stamp_ns - t0_ns as i128) as f64 * 1e-9
}

#[cfg(test)]
mod tests {
    use super::{seconds_since, seconds_since_wide};

    #[test]
    fn message_times_in_i64_are_those_in_i128() {
        let secs = [
            0.0,
            1.0,
            -1.0,
            1.7e9,
            9.2e9,
            9.3e9,
            -9.3e9,
            4.6e18,
            1e19,
            f64::NAN,
            f64::INFINITY,
        ];
        let nsecs = [
            0.0,
            5.0,
            999_999_999.0,
            1.5,
            -3.0,
            4.6e18,
            9.3e18,
            1e30,
            f64::NAN,
        ];
        let times = [
            0,
            1,
            1_700_000_000_000_000_000,
            i64::MAX as u64,
            i64::MAX as u64 + 1,
            u64::MAX,
        ];
        for &sec in &secs {
            for &nsec in &nsecs {
                for &log in &times {
                    for &t0 in &times {
                        let stamped =
                            sec.is_finite() && nsec.is_finite() && (sec != 0.0 || nsec != 0.0);
                        let fast = seconds_since(sec, nsec, log, t0);
                        let wide = seconds_since_wide(stamped, sec, nsec, log, t0);
                        assert_eq!(fast.to_bits(), wide.to_bits(), "{sec} {nsec} {log} {t0}");
                    }
                }
            }
        }
    }
}
