//! `builtin_interfaces` messages: [`Time`] and [`Duration`], the ROS 2
//! stamps every other message carries.
//!
//! Owns the structs, their CDR encoding and the conversions from
//! nanoseconds. It does not know where time comes from (the simulator's
//! clock does).

/// Nanoseconds in one second.
const NANOS_PER_SEC: u64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`: a point in ROS time, `sec + nanosec`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds past `sec`, in `[0, 1e9)`.
    pub nanosec: u32,
}

impl Time {
    /// The time `stamp_ns` nanoseconds after zero.
    ///
    /// Past `i32::MAX` seconds (about 68 years, year 2038 for Unix time)
    /// it saturates at `i32::MAX` s + 999 999 999 ns rather than wrap.
    pub fn from_nanos(stamp_ns: u64) -> Self {
        match i32::try_from(stamp_ns / NANOS_PER_SEC) {
            Ok(sec) => Self {
                sec,
                // < 1e9, so it fits.
                nanosec: (stamp_ns % NANOS_PER_SEC) as u32,
            },
            Err(_) => Self {
                sec: i32::MAX,
                nanosec: (NANOS_PER_SEC - 1) as u32,
            },
        }
    }

    /// This time in nanoseconds after zero (negative before it).
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC as i64 + i64::from(self.nanosec)
    }
}

ros_message!(Time = "builtin_interfaces/msg/Time" { sec, nanosec });

/// `builtin_interfaces/msg/Duration`: a span of ROS time, `sec + nanosec`
/// (a negative span has negative `sec` and `nanosec` in `[0, 1e9)`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[cfg_attr(test, derive(serde::Serialize))]
pub struct Duration {
    /// Whole seconds, rounded towards minus infinity.
    pub sec: i32,
    /// Nanoseconds added to `sec`, in `[0, 1e9)`.
    pub nanosec: u32,
}

impl Duration {
    /// The span of `span_ns` nanoseconds; saturates at the `i32` range of
    /// seconds (about ±68 years).
    pub fn from_nanos(span_ns: i64) -> Self {
        let per_sec = NANOS_PER_SEC as i64;
        match i32::try_from(span_ns.div_euclid(per_sec)) {
            Ok(sec) => Self {
                sec,
                // rem_euclid is in [0, 1e9), so it fits.
                nanosec: span_ns.rem_euclid(per_sec) as u32,
            },
            Err(_) if span_ns < 0 => Self {
                sec: i32::MIN,
                nanosec: 0,
            },
            Err(_) => Self {
                sec: i32::MAX,
                nanosec: (NANOS_PER_SEC - 1) as u32,
            },
        }
    }

    /// The span of `span_s` seconds, rounded to the nearest nanosecond
    /// (NaN is zero; out-of-range values saturate).
    pub fn from_secs_f64(span_s: f64) -> Self {
        // `as` saturates and maps NaN to 0.
        Self::from_nanos((span_s * NANOS_PER_SEC as f64).round() as i64)
    }

    /// This span in nanoseconds.
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC as i64 + i64::from(self.nanosec)
    }
}

ros_message!(Duration = "builtin_interfaces/msg/Duration" { sec, nanosec });

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_from_nanos_splits_seconds_and_nanoseconds() {
        let t = Time::from_nanos(12_345_678_901);
        assert_eq!(
            t,
            Time {
                sec: 12,
                nanosec: 345_678_901
            }
        );
        assert_eq!(t.to_nanos(), 12_345_678_901);
        assert_eq!(Time::from_nanos(0), Time::default());
    }

    #[test]
    fn time_from_nanos_saturates_past_i32_seconds() {
        let t = Time::from_nanos(u64::MAX);
        assert_eq!(
            t,
            Time {
                sec: i32::MAX,
                nanosec: 999_999_999
            }
        );
        let last = Time::from_nanos(i32::MAX as u64 * NANOS_PER_SEC + 5);
        assert_eq!(
            last,
            Time {
                sec: i32::MAX,
                nanosec: 5
            }
        );
    }

    #[test]
    fn negative_duration_keeps_nanosec_positive() {
        // -1.7 s is {sec: -2, nanosec: 3e8}, as builtin_interfaces documents.
        let d = Duration::from_nanos(-1_700_000_000);
        assert_eq!(
            d,
            Duration {
                sec: -2,
                nanosec: 300_000_000
            }
        );
        assert_eq!(d.to_nanos(), -1_700_000_000);
        assert_eq!(Duration::from_secs_f64(-1.7), d);
        assert_eq!(Duration::from_secs_f64(f64::NAN), Duration::default());
        assert_eq!(
            Duration::from_nanos(i64::MIN),
            Duration {
                sec: i32::MIN,
                nanosec: 0
            }
        );
    }
}
