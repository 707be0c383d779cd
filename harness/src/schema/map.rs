//! An experiment's `[map]`: where each policy wins, over two run parameters and a third that
//! makes the panels, each labelled by a measured column; computed and drawn by the sweep.

use serde::Deserialize;

/// The name claims read the points table by.
pub const TABLE: &str = "points";

/// An experiment's `[map]`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// The run parameter across the panels (e.g. `block_scale`).
    pub x: String,
    /// The measured column that labels each x value (e.g. `regime_disk_fetch_over_job`).
    pub x_reached: String,
    /// The x axis' description.
    pub x_label: String,
    /// The run parameter up the panels (e.g. `spp`).
    pub y: String,
    /// The measured column that labels each y value.
    pub y_reached: String,
    /// The y axis' description.
    pub y_label: String,
    /// The run parameter whose values make the panels (e.g. `main_memory_blocks`).
    pub panel: String,
    /// The measured column that labels each panel.
    pub panel_reached: String,
    /// What a panel's title says before its value.
    pub panel_label: String,
    /// Two policies: the second heat map is the first's frame time over the second's.
    pub pair: [String; 2],
}

impl MapSpec {
    /// Checks the policies it names; returns the field at fault and why. The columns it
    /// names are checked against the runs' columns with the experiment (`sweep::check`).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        for policy in &self.pair {
            schedulers::registry::PolicySpec::parse(policy).map_err(|e| ("pair", e))?;
        }
        Ok(())
    }
}
