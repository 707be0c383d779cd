//! An experiment's `[[plot]]`s: what each draws from the rows, and the check of its kind.

use serde::Deserialize;

use super::refusal::bad;
use crate::error::HarnessError;

/// A plot of the rows.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// File stem under the output directory (`.svg` and `.png` are written).
    pub file: String,
    /// Title.
    pub title: String,
    /// The rows: `runs` (one per run), or a detail table the experiment writes.
    #[serde(default = "runs")]
    pub table: String,
    /// `line` (the mean of each x's rows, with a 95% interval), `bars` (the mean), `curve`
    /// (every row a point, joined in x order: one run per series) or `points` (every row a
    /// point, not joined).
    #[serde(default = "line")]
    pub kind: String,
    /// With `points`: each series' least-squares line, its intercept, slope and R^2 in the
    /// legend.
    #[serde(default)]
    pub fit: bool,
    /// The column on the x axis.
    pub x: String,
    /// The column on the y axis (its mean over seeds, with a 95% interval).
    pub y: String,
    /// A factor the y values are multiplied by (e.g. 1e-6 for millions).
    #[serde(default = "one")]
    pub scale: f64,
    /// The x axis label, with units.
    pub x_label: String,
    /// The y axis label, with units.
    pub y_label: String,
    /// A logarithmic x axis (numeric columns only).
    #[serde(default)]
    pub log_x: bool,
    /// The column whose values make the series.
    #[serde(default = "scheduler")]
    pub series: String,
    /// Only rows whose columns have these values.
    #[serde(default, rename = "where")]
    pub filter: std::collections::BTreeMap<String, String>,
}

fn line() -> String {
    "line".into()
}

fn runs() -> String {
    "runs".into()
}

/// The kinds of plot.
const PLOT_KINDS: [&str; 4] = ["line", "bars", "curve", "points"];

fn one() -> f64 {
    1.0
}

fn scheduler() -> String {
    "scheduler".into()
}

/// Checks a plot's kind and its fit.
pub(super) fn check_plot(source: &str, i: usize, plot: &PlotSpec) -> Result<(), HarnessError> {
    let field = |f: &str, message: String| bad(source, format!("field `plot[{i}].{f}`: {message}"));
    if !PLOT_KINDS.contains(&plot.kind.as_str()) {
        return Err(field(
            "kind",
            format!("`{}` is not one of {}", plot.kind, PLOT_KINDS.join(", ")),
        ));
    }
    if plot.fit && plot.kind != "points" {
        return Err(field("fit", "a fit needs kind = \"points\"".into()));
    }
    Ok(())
}
