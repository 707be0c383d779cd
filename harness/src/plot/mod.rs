//! Figures of the experiments: line charts (one series per scheduler, x a swept value or a
//! platform composition), grouped bar charts, heat maps, and Gantt charts of a run's timeline.
//!
//! Every writer draws the figure twice, as `STEM.svg` and `STEM.png`, and returns both paths.
//! Plotters lays out the axes, ticks and legends; ours are where a legend goes (where it hides
//! no data) and the Gantt chart's bars drawn at the image's resolution. Text is laid out with
//! a system TrueType font loaded at run time ([`DEFAULT_FONT`], or the file named by the
//! [`FONT_ENV`] environment variable); `bash .ci/setup` installs it. Any failure, a missing
//! font included, is a [`HarnessError::Output`](crate::HarnessError::Output) naming the file.

mod bars;
mod font;
mod frame;
mod gantt;
mod heatmap;
mod line;
mod render;
mod style;

pub use bars::{BarChart, write_bar_chart};
pub use font::{DEFAULT_FONT, FONT_ENV};
pub use gantt::{Gantt, GanttSpan, write_gantt};
pub use heatmap::{HeatCell, HeatMap, Marker, Panel, Shade, write_heat_map};
pub use line::{Axis, LineChart, Point, Series, write_line_chart};

#[cfg(test)]
mod test_support;
