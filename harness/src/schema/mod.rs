//! The experiment file's schema: what a file says, parsed and checked as it stands (its keys,
//! the names of scenes, platforms, compositions, schedulers, plot and claim kinds, the values
//! of its knobs, its claims' templates). It imports neither the sweep that runs an experiment
//! nor the report that reads its results: `sweep` runs it (and checks it against the runs'
//! columns, `sweep::check`), `reproduce` reports it, the plots draw it.
//!
//! - `experiment`: the file (`[render]`, `[full]`, `tables`, `calibrated`), the shipped ones;
//! - `grid`: its `[[grid]]`s; `plot`: its `[[plot]]`s; `claims`: its `[[report.claim]]`s and
//!   `prose`, the template language of their text; `map`: its `[map]`; `tables`: the detail
//!   tables it may ask for.

pub mod claims;
pub mod experiment;
pub mod grid;
pub mod map;
pub mod plot;
pub mod prose;
mod refusal;
pub mod tables;

pub use claims::{Claim, Comparison, ReportSpec};
pub use experiment::{Experiment, Frame, FullSize, SHIPPED};
pub use grid::Grid;
pub use map::MapSpec;
pub use plot::PlotSpec;
pub use tables::TableKind;
