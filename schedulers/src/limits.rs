//! What the clock and the memories can hold, and the limits every value a user gives is held
//! to before a run: a value past them is refused, naming it and the limit, rather than left
//! to saturate the clock or a byte count mid-run.
//!
//! - The clock ([`SimTime`]) counts whole nanoseconds in 64 bits: about 1.8e10 s (584
//!   years). No time a user writes may be past it.
//! - One modelled step, a hop of the largest block over a channel or a job's setup, may take
//!   at most [`MAX_STEP_S`]: the clock then holds 18,446 of the longest steps end to end, more
//!   than any frame of these scales lines up.
//! - A memory counts bytes in 64 bits: at most [`MAX_BYTES`], [`MAX_GB`] gigabytes.
//! - A scale or a slowdown multiplies a step that may be as short as a nanosecond (a byte
//!   at a gigabyte a second): [`MAX_SCALE`] is the most that keeps it within one step.

use crate::time::SimTime;

/// The longest modelled step, in seconds (11.6 days).
pub const MAX_STEP_S: f64 = 1e6;

/// The most seconds the clock holds.
pub const MAX_CLOCK_S: f64 = SimTime::NEVER.0 as f64 * 1e-9;

/// The most bytes a memory counts, as a real.
pub const MAX_BYTES: f64 = u64::MAX as f64;

/// The most gigabytes (1e9 bytes) a memory counts.
pub const MAX_GB: f64 = MAX_BYTES / 1e9;

/// The largest scale or slowdown factor: a step of one nanosecond times it is one step.
pub const MAX_SCALE: f64 = MAX_STEP_S / 1e-9;

/// Returns why a finite positive `value` is not one, or is past `limit` (`what` the limit
/// is); `None` when it is within.
pub fn positive_within(value: f64, limit: f64, what: &str) -> Option<String> {
    if !(value.is_finite() && value > 0.0) {
        return Some(format!("{value} must be a positive number"));
    }
    (value > limit).then(|| format!("{value:e} is past {limit:e}, {what}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limits_fit_what_holds_them() {
        const { assert!(MAX_CLOCK_S > 1.8e10 && MAX_CLOCK_S < 1.9e10) };
        const { assert!(MAX_CLOCK_S / MAX_STEP_S > 18_000.0) };
        assert_eq!(SimTime::from_secs(MAX_STEP_S).0, 1_000_000_000_000_000);
        assert!(positive_within(1e300, MAX_GB, "the most a memory counts").is_some());
        assert!(positive_within(-1.0, MAX_GB, "").is_some());
        assert!(positive_within(2.0, MAX_GB, "").is_none());
    }
}
