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
        Self((seconds.max(0.0) * 1e9).round() as u64)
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
