//! A whole run drawn at random: a generated platform, a small scene and frame, a policy with
//! accepted parameter values, and the run's options, scale knobs and fault schedule; and the
//! `harness run` command that repeats it.

use std::fmt::Write;

use harness::faults::FaultSchedule;
use harness::run::RunRequest;
use harness::scale::Knobs;
use harness::tracer::shading::RenderSettings;

/// A CPU or GPU of a node, by catalog model.
#[derive(Clone, Debug)]
pub struct Gpu {
    pub model: &'static str,
    pub overlap: bool,
    /// Its memory in (largest) blocks.
    pub memory_blocks: f64,
}

/// A node of a generated platform.
#[derive(Clone, Debug)]
pub struct Node {
    pub cpus: Vec<&'static str>,
    pub gpus: Vec<Gpu>,
    /// Its main memory in blocks, or a share of the scene with a floor of one block.
    pub main: Memory,
    /// Its disk's MB/s and latency in ms, if it has one.
    pub disk: Option<(f64, f64)>,
}

/// A memory's capacity as a platform file gives it.
#[derive(Clone, Copy, Debug)]
pub enum Memory {
    Blocks(f64),
    Share(f64),
}

/// One whole run.
#[derive(Clone, Debug)]
pub struct Case {
    pub nodes: Vec<Node>,
    /// The LAN's MB/s and latency in µs.
    pub lan: (f64, f64),
    pub scene: &'static str,
    pub blocks: usize,
    pub settings: RenderSettings,
    pub scheduler: String,
    pub noise: f64,
    pub pages: bool,
    pub progressive: bool,
    pub block_scale: f64,
    pub setup_scale: f64,
    pub placement: Option<&'static str>,
    pub faults: Option<String>,
}

impl Node {
    /// Returns the node's device names, as `NODE/DEVICE`.
    pub fn devices(&self, name: &str) -> Vec<String> {
        let cpus = (0..self.cpus.len()).map(|j| format!("{name}/c{j}"));
        let gpus = (0..self.gpus.len()).map(|j| format!("{name}/g{j}"));
        cpus.chain(gpus).collect()
    }
}

impl Case {
    /// Returns the platform file.
    pub fn platform(&self) -> String {
        let mut t = String::from("description = \"a generated platform\"\n");
        let (bandwidth, latency) = self.lan;
        writeln!(
            t,
            "[lan]\nbandwidth_mb_s = {bandwidth:?}\nlatency_us = {latency:?}"
        )
        .unwrap();
        for (i, node) in self.nodes.iter().enumerate() {
            let main = match node.main {
                Memory::Blocks(b) => format!("{{ blocks = {b:?} }}"),
                Memory::Share(f) => format!("{{ scene_fraction = {f:?}, at_least_blocks = 1.0 }}"),
            };
            writeln!(t, "[[node]]\nname = \"n{i}\"\nmain_memory = {main}").unwrap();
            if let Some((mb_s, ms)) = node.disk {
                writeln!(
                    t,
                    "disk = {{ bandwidth_mb_s = {mb_s:?}, latency_ms = {ms:?} }}"
                )
                .unwrap();
            }
            for (j, model) in node.cpus.iter().enumerate() {
                writeln!(t, "[[node.cpu]]\nname = \"c{j}\"\nmodel = \"{model}\"").unwrap();
            }
            for (j, gpu) in node.gpus.iter().enumerate() {
                writeln!(
                    t,
                    "[[node.gpu]]\nname = \"g{j}\"\nmodel = \"{}\"\noverlap_copies = {}\n\
                     memory = {{ blocks = {:?} }}",
                    gpu.model, gpu.overlap, gpu.memory_blocks
                )
                .unwrap();
            }
        }
        t
    }

    /// Returns the run's request on the platform file at `path`.
    pub fn request(&self, path: &str) -> Result<RunRequest, harness::error::HarnessError> {
        let faults = self
            .faults
            .as_deref()
            .map(FaultSchedule::parse)
            .transpose()?;
        Ok(RunRequest {
            noise: self.noise,
            threads: Some(1),
            pages: self.pages,
            progressive: self.progressive,
            knobs: Knobs {
                block_scale: self.block_scale,
                setup_scale: self.setup_scale,
                placement: self.placement.map(str::to_owned),
                ..Knobs::default()
            },
            faults,
            ..RunRequest::new(self.settings, self.blocks, path, &self.scheduler)
        })
    }

    /// Returns the `harness run` command that repeats the run, its platform at `path`.
    pub fn command(&self, path: &str) -> String {
        let s = &self.settings;
        let mut c = format!(
            "harness run --scene {} --blocks {} --platform {path} --scheduler '{}' --width {} \
             --height {} --spp {} --depth {} --seed {}",
            self.scene, self.blocks, self.scheduler, s.width, s.height, s.spp, s.max_depth, s.seed
        );
        if self.scene == "atrium" {
            c += &format!(" --triangles {}", super::ATRIUM_TRIANGLES);
        }
        for (on, flag) in [
            (self.pages, " --pages"),
            (self.progressive, " --progressive"),
        ] {
            if on {
                c += flag;
            }
        }
        // Each with its neutral value, left out.
        for (value, neutral, flag) in [
            (self.noise, 0.0, "noise"),
            (self.block_scale, 1.0, "block-scale"),
            (self.setup_scale, 1.0, "setup-scale"),
        ] {
            if value != neutral {
                c += &format!(" --{flag} {value:?}");
            }
        }
        if let Some(p) = self.placement {
            c += &format!(" --placement {p}");
        }
        if let Some(f) = &self.faults {
            c += &format!(" --faults '{f}'");
        }
        c
    }
}
