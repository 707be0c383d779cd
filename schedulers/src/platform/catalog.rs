//! The device-model catalog (`platforms/catalog.toml`): each model's kernel cost parameters,
//! memory size and link, derived from published specifications.

use std::collections::BTreeMap;

use serde::Deserialize;

use super::PlatformError;
use crate::dcg::DeviceKind;
use crate::limits;

/// FP32 operations of one compressed 8-wide node test (8 slab tests of 12 FLOP).
pub const NODE_FLOP: f64 = 96.0;
/// FP32 operations of one ray-triangle test (Moller-Trumbore).
pub const TRIANGLE_FLOP: f64 = 30.0;
/// FP32-equivalent operations of shading, sampling and routing one ray.
pub const RAY_FLOP: f64 = 400.0;

/// The catalog shipped with the harness.
const CATALOG: &str = include_str!("../../platforms/catalog.toml");

/// A device model as the catalog (or a platform file's `[models]`) gives it.
#[derive(Clone, Debug, Deserialize, serde::Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeviceModel {
    /// `cpu` or `gpu`.
    pub kind: String,
    /// The specification the numbers come from, and their derivation.
    pub spec: String,
    /// Peak FP32 GFLOPS.
    pub gflops: f64,
    /// Share of the peak that incoherent BVH traversal reaches.
    pub efficiency: f64,
    /// Fixed cost of one job, in microseconds.
    pub setup_us: f64,
    /// A GPU's own memory, in GB.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub memory_gb: Option<f64>,
    /// A GPU's link payload rate per direction, in GB/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pcie_gb_s: Option<f64>,
}

/// What a job costs on a device: the ground truth the simulator applies to counted work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelCost {
    /// Seconds per job.
    pub setup_s: f64,
    /// Seconds per ray (shading, sampling, routing).
    pub per_ray_s: f64,
    /// Seconds per BVH node visited.
    pub per_node_s: f64,
    /// Seconds per triangle tested.
    pub per_triangle_s: f64,
}

impl KernelCost {
    /// Returns the seconds a job of this much work takes.
    pub fn duration(&self, rays: u64, nodes: u64, triangles: u64) -> f64 {
        self.setup_s
            + rays as f64 * self.per_ray_s
            + nodes as f64 * self.per_node_s
            + triangles as f64 * self.per_triangle_s
    }
}

impl DeviceModel {
    /// Returns the model's device kind.
    pub fn device_kind(&self) -> DeviceKind {
        if self.kind == "gpu" {
            DeviceKind::Gpu
        } else {
            DeviceKind::Cpu
        }
    }

    /// Checks the figures; `name` is the model's field in errors.
    fn check(&self, source: &str, name: &str) -> Result<(), PlatformError> {
        let field =
            |f: &str, message: &str| PlatformError::field(source, &format!("{name}.{f}"), message);
        if self.kind != "cpu" && self.kind != "gpu" {
            return Err(field("kind", "must be \"cpu\" or \"gpu\""));
        }
        if !(self.gflops > 0.0 && self.gflops.is_finite()) {
            return Err(field("gflops", "must be positive"));
        }
        if !(self.efficiency > 0.0 && self.efficiency <= 1.0) {
            return Err(field("efficiency", "must be in (0, 1]"));
        }
        if !(self.setup_us >= 0.0 && self.setup_us.is_finite()) {
            return Err(field("setup_us", "must be non-negative"));
        }
        if self.setup_us * 1e-6 > limits::MAX_STEP_S {
            return Err(field(
                "setup_us",
                &format!(
                    "{:e} us is past {:e} s, the longest step a run models",
                    self.setup_us,
                    limits::MAX_STEP_S
                ),
            ));
        }
        if self.kind == "gpu" && !self.memory_gb.is_some_and(|g| g > 0.0) {
            return Err(field(
                "memory_gb",
                "a GPU model needs a positive memory size",
            ));
        }
        let memory = self.memory_gb.and_then(|g| {
            limits::positive_within(g, limits::MAX_GB, "the most gigabytes a memory counts")
        });
        if let Some(why) = memory {
            return Err(field("memory_gb", &why));
        }
        if self.kind == "gpu" && !self.pcie_gb_s.is_some_and(|g| g > 0.0 && g.is_finite()) {
            return Err(field("pcie_gb_s", "a GPU model needs a positive link rate"));
        }
        Ok(())
    }

    /// Returns the model's kernel costs: each unit of work's FLOP at the sustained rate.
    pub fn cost(&self) -> KernelCost {
        let rate = self.gflops * 1e9 * self.efficiency;
        KernelCost {
            setup_s: self.setup_us * 1e-6,
            per_ray_s: RAY_FLOP / rate,
            per_node_s: NODE_FLOP / rate,
            per_triangle_s: TRIANGLE_FLOP / rate,
        }
    }
}

/// The device-model catalog.
#[derive(Clone, Debug)]
pub struct Catalog {
    models: BTreeMap<String, DeviceModel>,
}

impl Catalog {
    /// Returns the shipped catalog.
    pub fn shipped() -> Self {
        Self::parse(CATALOG).expect("the shipped catalog is valid")
    }

    /// Parses and checks a catalog.
    pub fn parse(text: &str) -> Result<Self, PlatformError> {
        let models: BTreeMap<String, DeviceModel> =
            toml::from_str(text).map_err(|e| PlatformError::toml("catalog.toml", text, &e))?;
        for (name, m) in &models {
            m.check("catalog.toml", name)?;
        }
        Ok(Self { models })
    }

    /// Returns this catalog with a platform file's own models added; `source` names the file
    /// and `field` its table of models in errors. A name the catalog has already is refused.
    pub fn with(
        mut self,
        source: &str,
        field: &str,
        models: &BTreeMap<String, DeviceModel>,
    ) -> Result<Self, PlatformError> {
        for (name, m) in models {
            m.check(source, &format!("{field}.{name}"))?;
            if self.models.contains_key(name) {
                return Err(PlatformError::field(
                    source,
                    &format!("{field}.{name}"),
                    "the catalog has a model of that name already; give this one another",
                ));
            }
            self.models.insert(name.clone(), m.clone());
        }
        Ok(self)
    }

    /// Returns a model by name.
    pub fn get(&self, name: &str) -> Option<&DeviceModel> {
        self.models.get(name)
    }

    /// Returns every model's name, sorted.
    pub fn names(&self) -> Vec<&str> {
        self.models.keys().map(String::as_str).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_catalog_parses_and_gpus_outrun_their_cpus() {
        let catalog = Catalog::shipped();
        let cpu = catalog.get("xeon-x5670").unwrap().cost();
        let gpu = catalog.get("gtx-580").unwrap().cost();
        assert!(gpu.per_node_s < cpu.per_node_s);
        assert!(gpu.setup_s > cpu.setup_s);
    }
}
