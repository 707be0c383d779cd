//! Axis ranges, tick positions and tick labels.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// Returns `[lo, hi]` widened by `frac` of its width on each side; a single value (or an empty
/// range) gets a unit-sized range around it.
pub(super) fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) {
        let half = (lo.abs() * 0.1).max(0.5);
        return (lo - half, hi + half);
    }
    let pad = (hi - lo) * frac;
    (lo - pad, hi + pad)
}

/// Returns the smallest and largest of the values that are finite, if any.
pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The y range of values on a linear axis: from 0 when the values are not negative and 0 is
/// not far below them, with a little room above the highest.
pub(super) fn value_range(extent: Option<(f64, f64)>) -> (f64, f64) {
    let Some((lo, hi)) = extent else {
        return (0.0, 1.0);
    };
    if lo >= 0.0 && lo <= 0.5 * hi {
        let (_, top) = padded((0.0, hi), 0.05);
        (0.0, top)
    } else {
        padded((lo, hi), 0.05)
    }
}

/// Ticks of a linear axis: round values 1, 2 or 5 times a power of ten apart.
#[derive(Clone, Debug)]
pub(super) struct Linear {
    /// The tick values inside the range, ascending.
    pub values: Vec<f64>,
    /// The distance between two ticks.
    pub step: f64,
}

impl Linear {
    /// Returns about `target` ticks inside `[lo, hi]`.
    pub fn new((lo, hi): (f64, f64), target: usize) -> Self {
        let raw = (hi - lo) / target.max(1) as f64;
        if !(raw.is_finite() && raw > 0.0) {
            return Self {
                values: vec![lo],
                step: 1.0,
            };
        }
        let power = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * power)
            .find(|s| *s >= raw * 0.999)
            .unwrap_or(10.0 * power);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        let values = (first..=last)
            .map(|k| {
                let v = k as f64 * step;
                if v.abs() < step * 1e-9 { 0.0 } else { v }
            })
            .collect();
        Self { values, step }
    }

    /// Returns a tick's label with as many decimals as the step needs.
    pub fn label(&self, value: f64) -> String {
        let magnitude = self.step.abs().max(value.abs());
        if magnitude >= 1e6 || (self.step < 1e-4 && value != 0.0) {
            return format!("{value:.1e}");
        }
        let decimals = (-self.step.log10().floor()).max(0.0) as usize;
        let value = if value.abs() < self.step * 1e-9 {
            0.0
        } else {
            value
        };
        format!("{value:.decimals$}")
    }
}

/// Returns a number as short as it can be written: integers plainly, others with up to six
/// significant digits, very large and very small ones in scientific notation.
pub(super) fn general(value: f64) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value}");
    }
    if value.abs() >= 1e6 || value.abs() < 1e-3 {
        return format!("{value:e}");
    }
    let digits = 5 - value.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits);
    let rounded = (value * scale).round() / scale;
    let text = format!("{rounded:.*}", digits.max(0) as usize);
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Returns the ticks of a log axis, as base-10 logarithms, inside `[lo, hi]` (also
/// logarithms): the data's own x values when there are few of them, else powers of ten (with
/// 2 and 5 times them over a few decades).
pub(super) fn log(lo: f64, hi: f64, data: &[f64]) -> Vec<f64> {
    let mut distinct: Vec<f64> = data.iter().copied().filter(|v| *v > 0.0).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if (2..=10).contains(&distinct.len()) {
        return distinct.iter().map(|v| v.log10()).collect();
    }
    let (first, last) = (lo.floor() as i32, hi.ceil() as i32);
    let mantissas: &[f64] = if last - first <= 3 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let every = ((last - first) / 10).max(1);
    (first..=last)
        .filter(|e| (e - first) % every == 0)
        .flat_map(|e| mantissas.iter().map(move |m| (m * 10f64.powi(e)).log10()))
        .filter(|v| *v >= lo - 1e-9 && *v <= hi + 1e-9)
        .collect()
}

/// A linear `f64` axis with the ticks chosen here rather than by plotters.
#[derive(Clone, Debug)]
pub(super) struct Ticked {
    range: (f64, f64),
    ticks: Vec<f64>,
}

impl Ticked {
    /// Returns the axis over `range` with ticks (and grid lines) at `ticks`.
    pub fn new(range: (f64, f64), ticks: Vec<f64>) -> Self {
        Self { range, ticks }
    }
}

impl Ranged for Ticked {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let (lo, hi) = self.range;
        if hi == lo {
            return (limit.0 + limit.1) / 2;
        }
        let t = ((value - lo) / (hi - lo)).clamp(-10.0, 10.0);
        limit.0 + (f64::from(limit.1 - limit.0) * t + 1e-3).floor() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.0..self.range.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_round() {
        let t = Linear::new((0.0, 9.3), 8);
        assert_eq!(t.step, 2.0);
        assert_eq!(t.values, vec![0.0, 2.0, 4.0, 6.0, 8.0]);
        assert_eq!(t.label(4.0), "4");
        let t = Linear::new((0.0, 0.7), 8);
        assert_eq!(t.step, 0.1);
        assert_eq!(t.label(0.3), "0.3");
    }

    #[test]
    fn general_numbers_are_short() {
        assert_eq!(general(10f64.powf(8.0f64.log10())), "8");
        assert_eq!(general(0.25), "0.25");
        assert_eq!(general(1234.5), "1234.5");
        assert_eq!(general(2e7), "2e7");
    }

    #[test]
    fn log_ticks_use_few_data_values_or_decades() {
        let ticks = log(0.0, 2.0, &[1.0, 2.0, 4.0, 8.0]);
        assert_eq!(ticks.len(), 4);
        let ticks = log(0.0, 2.0, &(1..=50).map(f64::from).collect::<Vec<_>>());
        let labels: Vec<String> = ticks.iter().map(|t| general(10f64.powf(*t))).collect();
        assert_eq!(labels, ["1", "2", "5", "10", "20", "50", "100"]);
    }

    #[test]
    fn ranges_start_at_zero_for_positive_values() {
        assert_eq!(value_range(Some((1.0, 10.0))).0, 0.0);
        assert!(value_range(Some((9.0, 10.0))).0 > 8.0);
        assert_eq!(value_range(None), (0.0, 1.0));
        let (lo, hi) = padded((3.0, 3.0), 0.05);
        assert!(lo < 3.0 && hi > 3.0);
    }
}
