//! Simulated time: a type, not a bare float.

use std::fmt;
use std::ops::{Add, Sub};

/// A point in simulated time, in whole nanoseconds since the frame began. Integer time makes
/// event order exact and the same on every machine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SimTime(pub u64);

impl SimTime {
    /// The start of the frame.
    pub const ZERO: SimTime = SimTime(0);
    /// A time after every reachable time (an unknown or infinite end).
    pub const NEVER: SimTime = SimTime(u64::MAX);

    /// Returns the time `seconds` after the start, rounded to the nanosecond.
    pub fn from_secs(seconds: f64) -> Self {
        Self(round_half_up(seconds.max(0.0) * 1e9))
    }

    /// Returns the time in seconds.
    pub fn secs(self) -> f64 {
        self.0 as f64 * 1e-9
    }

    /// Returns `self + seconds`, saturating at [`SimTime::NEVER`].
    pub fn after(self, seconds: f64) -> Self {
        self + SimTime::from_secs(seconds)
    }
}

/// Rounds a non-negative float to the nearest integer, halves away from zero, saturating: the
/// value of `f64::round` then `as u64`, without the library call that `round` is on targets
/// without SSE4.1 (it runs for every planned hop and job: 6% of a gmb run's samples). The
/// fraction `v - trunc(v)` is exact for every float below 2^53, so its comparison with one
/// half is too; from 2^53 on, floats are whole.
fn round_half_up(v: f64) -> u64 {
    let whole = v as u64;
    if whole < (1 << 53) && v - whole as f64 >= 0.5 {
        whole + 1
    } else {
        whole
    }
}

impl Add for SimTime {
    type Output = SimTime;
    fn add(self, other: SimTime) -> SimTime {
        SimTime(self.0.saturating_add(other.0))
    }
}

impl Sub for SimTime {
    type Output = SimTime;
    fn sub(self, other: SimTime) -> SimTime {
        SimTime(self.0.saturating_sub(other.0))
    }
}

impl fmt::Display for SimTime {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.6} s", self.secs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounding_is_the_library_rounding() {
        let mut values = vec![
            0.0,
            0.5,
            1.5,
            2.5,
            0.49999999999999994,
            4503599627370495.5,
            9007199254740993.0,
            1e19,
            1e30,
            f64::INFINITY,
        ];
        let mut x = 0.123_456_789_f64;
        for _ in 0..100_000 {
            x = (x * 9.869_604_401 + 0.337_1).fract();
            values.push(x * 1e6);
            values.push((x * 1e6).floor() + 0.5);
        }
        for v in values {
            assert_eq!(round_half_up(v), v.round() as u64, "{v}");
        }
        assert_eq!(SimTime::from_secs(f64::NAN), SimTime::ZERO);
    }
}
