//! Platforms: TOML files of nodes, their CPUs and GPUs by device model, memory capacities and
//! channels; compositions name subsets of the devices. A platform and a composition, sized
//! for a scene's blocks, become a [`Dcg`] and the true kernel cost of every device.

pub mod catalog;
pub mod disks;

use serde::Deserialize;

use crate::dcg::{
    Channel, ChannelId, ChannelKind, ComputeDevice, Dcg, DeviceId, DeviceKind, MediumId, Memory,
    MemoryId, MemoryKind, Placement,
};
use crate::limits;
use catalog::{Catalog, KernelCost};

/// The platforms shipped with the harness, with their files.
pub const SHIPPED: [(&str, &str); 5] = [
    (
        "workstation",
        include_str!("../../platforms/workstation.toml"),
    ),
    ("cluster4a", include_str!("../../platforms/cluster4a.toml")),
    ("cluster8h", include_str!("../../platforms/cluster8h.toml")),
    ("local", include_str!("../../platforms/local.toml")),
    ("serial", include_str!("../../platforms/serial.toml")),
];

/// The most nodes a platform may have, counts expanded. A LAN joins every pair of nodes, so
/// a platform's channels grow as the square of its nodes; a `count` of billions would ask
/// for more memory than any machine has before a single field were checked.
pub const MAX_NODES: u64 = 256;

/// A platform that cannot work, or a file that cannot be read; names the file and field or line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{platform}{}: {message}", location(.field, .line))]
pub struct PlatformError {
    /// The platform's name or file.
    pub platform: String,
    /// The field at fault, dotted (`node[0].gpu[1].memory`).
    pub field: Option<String>,
    /// The line at fault, for syntax errors.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

fn location(field: &Option<String>, line: &Option<usize>) -> String {
    match (field, line) {
        (Some(f), _) => format!(": field `{f}`"),
        (None, Some(l)) => format!(":{l}"),
        (None, None) => String::new(),
    }
}

impl PlatformError {
    /// An error in a field.
    pub fn field(source: &str, field: &str, message: &str) -> Self {
        Self {
            platform: source.into(),
            field: Some(field.into()),
            line: None,
            message: message.into(),
        }
    }

    /// An error of the whole platform.
    pub fn whole(source: &str, message: &str) -> Self {
        Self {
            platform: source.into(),
            field: None,
            line: None,
            message: message.into(),
        }
    }

    /// A TOML syntax or schema error, with its line.
    pub fn toml(source: &str, text: &str, error: &toml::de::Error) -> Self {
        let line = error
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        Self {
            platform: source.into(),
            field: None,
            line,
            message: error.message().to_owned(),
        }
    }
}

/// A memory's capacity: exactly one of an absolute size, a share of the scene's bytes, or a
/// number of (largest) blocks; optionally never below a number of blocks.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Capacity {
    /// Gigabytes (1e9 bytes).
    pub gb: Option<f64>,
    /// Share of the scene's total block bytes.
    pub scene_fraction: Option<f64>,
    /// A number of the largest block.
    pub blocks: Option<f64>,
    /// A floor, in largest blocks.
    pub at_least_blocks: Option<f64>,
}

impl Capacity {
    /// Returns a capacity of `blocks` largest blocks.
    pub fn blocks(blocks: f64) -> Self {
        Self {
            blocks: Some(blocks),
            ..Self::default()
        }
    }

    /// Checks each field on its own: one of `gb`, `scene_fraction` and `blocks`, each a
    /// positive number (`gb` at most what a memory counts), and a floor of no fewer than 0
    /// blocks.
    pub fn check(&self, source: &str, field: &str) -> Result<(), PlatformError> {
        let bad = |key: &str, message: String| {
            PlatformError::field(source, &format!("{field}.{key}"), &message)
        };
        for (key, value, limit, what) in [
            (
                "gb",
                self.gb,
                limits::MAX_GB,
                "the most gigabytes a memory counts (2^64 bytes)",
            ),
            ("scene_fraction", self.scene_fraction, f64::MAX, ""),
            ("blocks", self.blocks, f64::MAX, ""),
        ] {
            if let Some(why) = value.and_then(|v| limits::positive_within(v, limit, what)) {
                return Err(bad(key, why));
            }
        }
        if let Some(floor) = self.at_least_blocks
            && !(floor.is_finite() && floor >= 0.0)
        {
            return Err(bad(
                "at_least_blocks",
                format!("{floor} must be a number of blocks, 0 or more"),
            ));
        }
        Ok(())
    }

    fn resolve(&self, size: &SceneSize, source: &str, field: &str) -> Result<u64, PlatformError> {
        self.check(source, field)?;
        let given = [
            self.gb.is_some(),
            self.scene_fraction.is_some(),
            self.blocks.is_some(),
        ]
        .iter()
        .filter(|g| **g)
        .count();
        if given != 1 {
            return Err(PlatformError::field(
                source,
                field,
                "give exactly one of gb, scene_fraction, blocks",
            ));
        }
        let value = self
            .gb
            .map(|g| g * 1e9)
            .or(self.scene_fraction.map(|f| f * size.total_bytes as f64))
            .or(self.blocks.map(|b| b * size.largest_block as f64))
            .unwrap_or_default();
        let floor = self.at_least_blocks.unwrap_or(0.0) * size.largest_block as f64;
        let bytes = value.max(floor);
        if !(bytes.is_finite() && bytes <= limits::MAX_BYTES) {
            return Err(PlatformError::field(
                source,
                field,
                &format!(
                    "{bytes:e} bytes are more than a memory counts ({:e}, 2^64)",
                    limits::MAX_BYTES
                ),
            ));
        }
        if (bytes as u64) < size.largest_block {
            return Err(PlatformError::field(
                source,
                field,
                &format!(
                    "{} bytes cannot hold the largest block ({} bytes)",
                    bytes as u64, size.largest_block
                ),
            ));
        }
        Ok(bytes as u64)
    }
}

/// What sizes a platform's memories: the scene's bytes and its largest block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SceneSize {
    /// Sum of every block's bytes.
    pub total_bytes: u64,
    /// Bytes of the largest block.
    pub largest_block: u64,
}

/// Changes to a platform's figures, for experiments that sweep them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Every GPU memory's capacity.
    pub gpu_memory: Option<Capacity>,
    /// Every main memory's capacity.
    pub main_memory: Option<Capacity>,
    /// The LAN's bandwidth in MB/s.
    pub lan_bandwidth_mb_s: Option<f64>,
    /// Every node's disk (nodes without one stay without).
    pub disk: Option<disks::DiskFigures>,
    /// Where the blocks live at the start of a frame (every disk when `None`).
    pub placement: Option<Placement>,
    /// The scene bytes memories given as a share of the scene (`scene_fraction`) are sized
    /// for, in place of the run's scene: memories in the absolute bytes the platform file
    /// was written for.
    pub memory_scene_bytes: Option<u64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlatformFile {
    description: String,
    /// Device models of this platform's own (a calibrated machine's), beside the catalog's.
    #[serde(default)]
    models: std::collections::BTreeMap<String, catalog::DeviceModel>,
    lan: Option<LinkSpec>,
    #[serde(rename = "node")]
    nodes: Vec<NodeSpec>,
    #[serde(default, rename = "composition")]
    compositions: Vec<CompositionSpec>,
}

#[derive(Clone, Copy, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LinkSpec {
    bandwidth_mb_s: f64,
    latency_us: Option<f64>,
    latency_ms: Option<f64>,
}

impl LinkSpec {
    /// Checks that at most one latency is given, finite and non-negative.
    fn check_latency(&self, source: &str, field: &str) -> Result<(), PlatformError> {
        match (self.latency_us, self.latency_ms) {
            (Some(_), Some(_)) => Err(PlatformError::field(
                source,
                field,
                "give latency_us or latency_ms, not both",
            )),
            (Some(v), None) | (None, Some(v)) if !(v.is_finite() && v >= 0.0) => Err(
                PlatformError::field(source, field, "latency must be a non-negative number"),
            ),
            _ if self.latency_s() > limits::MAX_STEP_S => Err(PlatformError::field(
                source,
                field,
                &format!(
                    "a latency of {:e} s is past {:e} s, the longest step a run models",
                    self.latency_s(),
                    limits::MAX_STEP_S
                ),
            )),
            _ => Ok(()),
        }
    }

    fn latency_s(&self) -> f64 {
        self.latency_us
            .map(|u| u * 1e-6)
            .or(self.latency_ms.map(|m| m * 1e-3))
            .unwrap_or(0.0)
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeSpec {
    name: String,
    count: Option<u32>,
    main_memory: Capacity,
    disk: Option<LinkSpec>,
    #[serde(default, rename = "cpu")]
    cpus: Vec<DeviceSpec>,
    #[serde(default, rename = "gpu")]
    gpus: Vec<DeviceSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DeviceSpec {
    name: String,
    model: String,
    memory: Option<Capacity>,
    overlap_copies: Option<bool>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CompositionSpec {
    name: String,
    #[serde(default)]
    devices: Vec<String>,
    #[serde(default)]
    nodes: Vec<String>,
}

/// A platform file, checked against the catalog.
#[derive(Clone, Debug)]
pub struct Platform {
    /// Its name (the shipped name, or the file's path).
    pub name: String,
    /// One line saying what it is.
    pub description: String,
    file: PlatformFile,
    catalog: Catalog,
}

/// A platform composition sized for a scene: the graph and each device's true kernel cost.
#[derive(Clone, Debug)]
pub struct PlatformInstance {
    /// The platform's name.
    pub platform: String,
    /// The composition's name.
    pub composition: String,
    /// The device connectivity graph.
    pub dcg: Dcg,
    /// True kernel cost of each device, by device index.
    pub costs: Vec<KernelCost>,
}

impl PlatformInstance {
    /// Divides every fixed cost by `l`: each device's per-job setup and each channel's
    /// latency; multiplies each channel's bandwidth by `l`, so that data whose bytes stay (a
    /// block) move in 1/l of their time. Per-ray, per-node and per-triangle costs and every
    /// capacity stay. The platform of a frame with 1/l of the paths that stands for the
    /// whole one (a similar frame).
    pub fn divide_fixed_costs(&mut self, l: f64) {
        for cost in &mut self.costs {
            cost.setup_s /= l;
        }
        for channel in &mut self.dcg.channels {
            channel.latency /= l;
            channel.bandwidth *= l;
        }
        self.dcg.forget_paths();
    }
}

impl Platform {
    /// Loads a shipped platform by name, or a platform file by path (ending in `.toml`).
    pub fn load(name: &str) -> Result<Self, PlatformError> {
        if let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == name) {
            return Self::parse(name, text);
        }
        if name.ends_with(".toml") {
            let text = std::fs::read_to_string(name)
                .map_err(|e| PlatformError::whole(name, &e.to_string()))?;
            return Self::parse(name, &text);
        }
        let known: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
        Err(PlatformError::whole(
            name,
            &format!(
                "unknown platform; known platforms: {}, or a path to a .toml file",
                known.join(", ")
            ),
        ))
    }

    /// Parses and checks a platform file.
    pub fn parse(source: &str, text: &str) -> Result<Self, PlatformError> {
        let file: PlatformFile =
            toml::from_str(text).map_err(|e| PlatformError::toml(source, text, &e))?;
        let catalog = Catalog::shipped().with(source, "models", &file.models)?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if file.nodes.is_empty() {
            return Err(PlatformError::field(
                source,
                "node",
                "a platform needs at least one node",
            ));
        }
        if let Some(lan) = &file.lan {
            lan.check_latency(source, "lan")?;
            if !positive(lan.bandwidth_mb_s) {
                return Err(PlatformError::field(
                    source,
                    "lan.bandwidth_mb_s",
                    "must be positive",
                ));
            }
        }
        let mut expanded: u64 = 0;
        for (i, node) in file.nodes.iter().enumerate() {
            if node.count == Some(0) {
                return Err(PlatformError::field(
                    source,
                    &format!("node[{i}].count"),
                    "must be at least 1",
                ));
            }
            expanded += u64::from(node.count.unwrap_or(1));
            if expanded > MAX_NODES {
                return Err(PlatformError::field(
                    source,
                    &format!("node[{i}].count"),
                    &format!(
                        "a platform has at most {MAX_NODES} nodes, counts included; \
                         the nodes up to this one make {expanded}"
                    ),
                ));
            }
            node.main_memory
                .check(source, &format!("node[{i}].main_memory"))?;
            for (j, gpu) in node.gpus.iter().enumerate() {
                if let Some(memory) = &gpu.memory {
                    memory.check(source, &format!("node[{i}].gpu[{j}].memory"))?;
                }
            }
            if let Some(disk) = &node.disk {
                disk.check_latency(source, &format!("node[{i}].disk"))?;
                if !positive(disk.bandwidth_mb_s) {
                    return Err(PlatformError::field(
                        source,
                        &format!("node[{i}].disk.bandwidth_mb_s"),
                        "must be positive",
                    ));
                }
            }
            for (list, kind, devices) in [
                ("cpu", DeviceKind::Cpu, &node.cpus),
                ("gpu", DeviceKind::Gpu, &node.gpus),
            ] {
                for (j, d) in devices.iter().enumerate() {
                    let field = format!("node[{i}].{list}[{j}].model");
                    let model = catalog.get(&d.model).ok_or_else(|| {
                        PlatformError::field(
                            source,
                            &field,
                            &format!(
                                "unknown device model `{}`; known models: {}",
                                d.model,
                                catalog.names().join(", ")
                            ),
                        )
                    })?;
                    if model.device_kind() != kind {
                        return Err(PlatformError::field(
                            source,
                            &field,
                            &format!("`{}` is a {} model", d.model, model.kind),
                        ));
                    }
                }
            }
        }
        let platform = Self {
            name: source.to_owned(),
            description: file.description.clone(),
            file,
            catalog,
        };
        let mut names: Vec<String> = platform.nodes().into_iter().map(|(n, _)| n).collect();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(PlatformError::field(
                source,
                "node",
                &format!(
                    "two nodes are named `{}` (a node with count gets an index)",
                    w[0]
                ),
            ));
        }
        for (i, node) in platform.file.nodes.iter().enumerate() {
            let mut devices: Vec<&str> = node
                .cpus
                .iter()
                .chain(&node.gpus)
                .map(|d| d.name.as_str())
                .collect();
            devices.sort_unstable();
            if let Some(w) = devices.windows(2).find(|w| w[0] == w[1]) {
                return Err(PlatformError::field(
                    source,
                    &format!("node[{i}]"),
                    &format!("two devices are named `{}`", w[0]),
                ));
            }
        }
        if platform
            .file
            .nodes
            .iter()
            .all(|n| n.cpus.is_empty() && n.gpus.is_empty())
        {
            return Err(PlatformError::field(
                source,
                "node",
                "a platform needs at least one device: a [[node.cpu]] or a [[node.gpu]]",
            ));
        }
        for c in &platform.file.compositions {
            platform.select(&c.name)?;
        }
        Ok(platform)
    }

    /// Returns the composition that runs when none is named: the largest (the most devices;
    /// of several, the last), `all` for a platform without compositions.
    pub fn largest_composition(&self) -> String {
        let names = self.compositions();
        let devices = |name: &String| self.select(name).map_or(0, |d| d.len());
        let most = names.iter().map(devices).max().unwrap_or(0);
        names
            .iter()
            .rev()
            .find(|n| devices(n) == most)
            .cloned()
            .unwrap_or_else(|| "all".into())
    }

    /// Returns the composition names, in the file's order (`all` without compositions).
    pub fn compositions(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .file
            .compositions
            .iter()
            .map(|c| c.name.clone())
            .collect();
        if names.is_empty() {
            names.push("all".into());
        }
        names
    }

    /// Returns the nodes, expanded by count, as (name, spec index).
    fn nodes(&self) -> Vec<(String, usize)> {
        let mut nodes = Vec::new();
        for (i, spec) in self.file.nodes.iter().enumerate() {
            match spec.count {
                None | Some(1) => nodes.push((spec.name.clone(), i)),
                Some(n) => nodes.extend((0..n).map(|k| (format!("{}{k}", spec.name), i))),
            }
        }
        nodes
    }

    /// Returns the selected devices of a composition as (node index, is GPU, device index in its list).
    fn select(&self, composition: &str) -> Result<Vec<(usize, bool, usize)>, PlatformError> {
        let nodes = self.nodes();
        let all: Vec<(usize, bool, usize, String, String)> =
            nodes
                .iter()
                .enumerate()
                .flat_map(|(n, (node, spec))| {
                    let spec = &self.file.nodes[*spec];
                    let cpus = spec.cpus.iter().enumerate().map(move |(j, d)| {
                        (n, false, j, format!("{node}/{}", d.name), d.name.clone())
                    });
                    let gpus = spec.gpus.iter().enumerate().map(move |(j, d)| {
                        (n, true, j, format!("{node}/{}", d.name), d.name.clone())
                    });
                    cpus.chain(gpus)
                })
                .collect();
        let pick = |v: &(usize, bool, usize, String, String)| (v.0, v.1, v.2);
        if self.file.compositions.is_empty() && composition == "all" {
            return Ok(all.iter().map(pick).collect());
        }
        let spec = self
            .file
            .compositions
            .iter()
            .find(|c| c.name == composition)
            .ok_or_else(|| {
                PlatformError::whole(
                    &self.name,
                    &format!(
                        "unknown composition `{composition}`; known compositions: {}",
                        self.compositions().join(", ")
                    ),
                )
            })?;
        let field = format!("composition `{}`", spec.name);
        let mut selected = Vec::new();
        for node in &spec.nodes {
            let n = nodes
                .iter()
                .position(|(name, _)| name == node)
                .ok_or_else(|| {
                    PlatformError::field(
                        &self.name,
                        &field,
                        &format!(
                            "unknown node `{node}`; known nodes: {}",
                            nodes
                                .iter()
                                .map(|(n, _)| n.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?;
            selected.extend(all.iter().filter(|d| d.0 == n).map(pick));
        }
        for device in &spec.devices {
            let matches: Vec<_> = all
                .iter()
                .filter(|d| &d.3 == device || &d.4 == device)
                .collect();
            match matches.as_slice() {
                [one] => selected.push(pick(one)),
                [] => {
                    return Err(PlatformError::field(
                        &self.name,
                        &field,
                        &format!("unknown device `{device}`"),
                    ));
                }
                _ => {
                    return Err(PlatformError::field(
                        &self.name,
                        &field,
                        &format!("device `{device}` is ambiguous: name it node/device"),
                    ));
                }
            }
        }
        if selected.is_empty() {
            return Err(PlatformError::field(
                &self.name,
                &field,
                "selects no device",
            ));
        }
        selected.sort_unstable();
        selected.dedup();
        Ok(selected)
    }

    /// Builds the graph of a composition (the largest when `None`) sized for a scene.
    pub fn instantiate(
        &self,
        composition: Option<&str>,
        size: SceneSize,
        overrides: &Overrides,
    ) -> Result<PlatformInstance, PlatformError> {
        let largest = self.largest_composition();
        let composition = composition.unwrap_or(&largest);
        let selected = self.select(composition)?;
        let nodes = self.nodes();
        // Shares of the scene are shares of the scene the memories are sized for.
        let size = SceneSize {
            total_bytes: overrides.memory_scene_bytes.unwrap_or(size.total_bytes),
            ..size
        };
        let source = self.name.as_str();
        // Node 0 is the client; nodes without a selected device take no part.
        let used: Vec<usize> = (0..nodes.len())
            .filter(|&n| n == 0 || selected.iter().any(|d| d.0 == n))
            .collect();
        let mut builder = Builder::default();
        let mut mains = Vec::new();
        let mut disks = Vec::new();
        for &n in &used {
            let (node_name, spec_index) = &nodes[n];
            let spec = &self.file.nodes[*spec_index];
            let field = if overrides.main_memory.is_some() {
                "the main memory override".to_owned()
            } else {
                format!("node[{spec_index}].main_memory")
            };
            let main_capacity = overrides
                .main_memory
                .unwrap_or(spec.main_memory)
                .resolve(&size, source, &field)?;
            let main = builder.memory(
                format!("{node_name}/main"),
                MemoryKind::Main,
                main_capacity,
                n as u32,
            );
            mains.push(main);
            if let Some(disk) = &spec.disk {
                let (bandwidth_mb_s, latency_s) = overrides
                    .disk
                    .map_or((disk.bandwidth_mb_s, disk.latency_s()), |o| {
                        (o.bandwidth_mb_s, o.latency_s)
                    });
                let d = builder.memory(
                    format!("{node_name}/disk"),
                    MemoryKind::Disk,
                    u64::MAX,
                    n as u32,
                );
                builder.channel(
                    d,
                    main,
                    bandwidth_mb_s * 1e6,
                    latency_s,
                    ChannelKind::Disk,
                    None,
                );
                disks.push(d);
            }
            for &(_, is_gpu, j) in selected.iter().filter(|d| d.0 == n) {
                let list = if is_gpu { &spec.gpus } else { &spec.cpus };
                let d = &list[j];
                let model = self.catalog.get(&d.model).expect("checked at parse");
                let memory = if is_gpu {
                    let field = if overrides.gpu_memory.is_some() {
                        "the GPU memory override".to_owned()
                    } else {
                        format!("node[{spec_index}].gpu[{j}].memory")
                    };
                    let capacity = overrides.gpu_memory.or(d.memory).unwrap_or(Capacity {
                        gb: model.memory_gb,
                        ..Capacity::default()
                    });
                    let bytes = capacity.resolve(&size, source, &field)?;
                    let gpu = builder.memory(
                        format!("{node_name}/{}", d.name),
                        MemoryKind::Gpu,
                        bytes,
                        n as u32,
                    );
                    let rate = model.pcie_gb_s.expect("checked at parse") * 1e9;
                    builder.channel(main, gpu, rate, 10e-6, ChannelKind::HostToDevice, None);
                    builder.channel(gpu, main, rate, 10e-6, ChannelKind::DeviceToHost, None);
                    gpu
                } else {
                    main
                };
                builder.device(
                    ComputeDevice {
                        id: DeviceId(0),
                        name: format!("{node_name}/{}", d.name),
                        kind: model.device_kind(),
                        model: d.model.clone(),
                        memory,
                        node: n as u32,
                        overlaps_copies: d.overlap_copies.unwrap_or(true),
                    },
                    model.cost(),
                );
            }
        }
        if used.len() > 1 {
            let lan = self.file.lan.ok_or_else(|| {
                PlatformError::field(source, "lan", "a platform of several nodes needs a LAN")
            })?;
            let bandwidth = overrides.lan_bandwidth_mb_s.unwrap_or(lan.bandwidth_mb_s);
            if !(bandwidth.is_finite() && bandwidth > 0.0) {
                return Err(PlatformError::field(
                    source,
                    "lan.bandwidth_mb_s",
                    "must be positive",
                ));
            }
            for (i, &from) in mains.iter().enumerate() {
                let nic = builder.medium();
                for (j, &to) in mains.iter().enumerate() {
                    if i != j {
                        builder.channel(
                            from,
                            to,
                            bandwidth * 1e6,
                            lan.latency_s(),
                            ChannelKind::Lan,
                            Some(nic),
                        );
                    }
                }
            }
        }
        let mut dcg = Dcg::new(
            builder.devices,
            builder.memories,
            builder.channels,
            mains[0],
        );
        dcg.placement = overrides.placement.unwrap_or_default();
        // Every device must reach the blocks: some disk, or with spread blocks every disk.
        // Without a disk the blocks have no home, spread or not.
        let disks: Vec<MemoryId> = dcg.disks().collect();
        let homes: Vec<Vec<MemoryId>> = match dcg.placement {
            Placement::Spread if !disks.is_empty() => disks.iter().map(|&d| vec![d]).collect(),
            _ => vec![disks.clone()],
        };
        for device in &dcg.devices {
            let unreached = homes
                .iter()
                .find(|h| h.is_empty() || dcg.shortest_path(h, device.memory, |_| 1.0).is_none());
            if let Some(home) = unreached {
                let spec = nodes[device.node as usize].1;
                let what = home
                    .first()
                    .filter(|_| dcg.placement == Placement::Spread)
                    .map_or("any disk".to_owned(), |&d| {
                        format!("disk `{}` (the blocks are spread)", dcg.memory(d).name)
                    });
                return Err(PlatformError::field(
                    source,
                    &format!("node[{spec}].disk"),
                    &format!("device `{}` has no path to {what}", device.name),
                ));
            }
        }
        Ok(PlatformInstance {
            platform: self.name.clone(),
            composition: composition.to_owned(),
            dcg,
            costs: builder.costs,
        })
    }
}

/// Accumulates the parts of a graph with consecutive ids.
#[derive(Default)]
struct Builder {
    devices: Vec<ComputeDevice>,
    costs: Vec<KernelCost>,
    memories: Vec<Memory>,
    channels: Vec<Channel>,
    media: u32,
}

impl Builder {
    fn memory(&mut self, name: String, kind: MemoryKind, capacity: u64, node: u32) -> MemoryId {
        let id = MemoryId(self.memories.len() as u32);
        self.memories.push(Memory {
            id,
            name,
            kind,
            capacity,
            node,
        });
        id
    }

    fn medium(&mut self) -> MediumId {
        self.media += 1;
        MediumId(self.media - 1)
    }

    fn channel(
        &mut self,
        from: MemoryId,
        to: MemoryId,
        bandwidth: f64,
        latency: f64,
        kind: ChannelKind,
        medium: Option<MediumId>,
    ) {
        let medium = medium.unwrap_or_else(|| self.medium());
        let id = ChannelId(self.channels.len() as u32);
        self.channels.push(Channel {
            id,
            from,
            to,
            bandwidth,
            latency,
            medium,
            kind,
        });
    }

    fn device(&mut self, mut device: ComputeDevice, cost: KernelCost) {
        device.id = DeviceId(self.devices.len() as u32);
        self.devices.push(device);
        self.costs.push(cost);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: SceneSize = SceneSize {
        total_bytes: 64_000_000,
        largest_block: 1_000_000,
    };

    #[test]
    fn every_shipped_platform_and_composition_instantiates() {
        for (name, _) in SHIPPED {
            let platform = Platform::load(name).unwrap();
            for composition in platform.compositions() {
                let instance = platform
                    .instantiate(Some(&composition), SIZE, &Overrides::default())
                    .unwrap();
                assert!(!instance.dcg.devices.is_empty(), "{name}/{composition}");
                assert_eq!(instance.costs.len(), instance.dcg.devices.len());
            }
        }
    }

    #[test]
    fn impossible_values_are_refused_at_parse_naming_the_field() {
        let node = |main: &str, disk: &str| {
            format!(
                "description = \"d\"\n[[node]]\nname = \"n\"\nmain_memory = {main}\n\
                 disk = {disk}\n[[node.cpu]]\nname = \"c\"\nmodel = \"i7-4770k\"\n"
            )
        };
        let ssd = "{ bandwidth_mb_s = 500.0 }";
        for (main, disk, field) in [
            (
                "{ scene_fraction = -0.5, at_least_blocks = 2 }",
                ssd,
                "scene_fraction",
            ),
            (
                "{ scene_fraction = 0.25, at_least_blocks = -2 }",
                ssd,
                "at_least_blocks",
            ),
            ("{ gb = 1e300 }", ssd, "main_memory.gb"),
            ("{ blocks = 0 }", ssd, "blocks"),
            (
                "{ gb = 1 }",
                "{ bandwidth_mb_s = 500.0, latency_ms = 1e12 }",
                "disk",
            ),
        ] {
            let error = Platform::parse("p.toml", &node(main, disk)).unwrap_err();
            let named = error.field.as_deref().unwrap_or_default();
            assert!(named.contains(field), "{main} {disk}: {error}");
        }
    }

    #[test]
    fn the_default_composition_is_the_largest_wherever_it_stands() {
        for (name, largest) in [("workstation", "2cpu+4gpu"), ("cluster8h", "8node")] {
            assert_eq!(Platform::load(name).unwrap().largest_composition(), largest);
        }
        let text = "description = \"d\"\n[[node]]\nname = \"n\"\nmain_memory = { gb = 1.0 }\n\
            disk = { bandwidth_mb_s = 100.0 }\n\
            [[node.cpu]]\nname = \"c0\"\nmodel = \"i7-4770k\"\n\
            [[node.cpu]]\nname = \"c1\"\nmodel = \"i7-4770k\"\n\
            [[composition]]\nname = \"both\"\ndevices = [\"c0\", \"c1\"]\n\
            [[composition]]\nname = \"one\"\ndevices = [\"c0\"]\n";
        let platform = Platform::parse("first-largest.toml", text).unwrap();
        let instance = platform
            .instantiate(None, SIZE, &Overrides::default())
            .unwrap();
        assert_eq!(instance.composition, "both");
    }

    #[test]
    fn workstation_adds_gpus_in_the_papers_order() {
        let platform = Platform::load("workstation").unwrap();
        let names: Vec<String> = platform
            .instantiate(Some("2cpu+4gpu"), SIZE, &Overrides::default())
            .unwrap()
            .dcg
            .devices
            .iter()
            .map(|d| d.name.clone())
            .collect();
        assert_eq!(
            names,
            [
                "ws/cpu0",
                "ws/cpu1",
                "ws/gtx285",
                "ws/c2075",
                "ws/gtx480",
                "ws/gtx580"
            ]
        );
    }

    fn refused(text: &str, needle: &str) {
        let error = Platform::parse("p.toml", text)
            .and_then(|p| p.instantiate(None, SIZE, &Overrides::default()))
            .unwrap_err();
        assert!(
            error.to_string().contains(needle),
            "`{needle}` not in `{error}`"
        );
    }

    const NODE: &str = "description = \"t\"\n[[node]]\nname = \"n\"\nmain_memory = { gb = 1.0 }\n";

    #[test]
    fn bad_platforms_are_refused_naming_the_field() {
        refused(
            &format!("{NODE}disk = {{ bandwidth_mb_s = 0.0 }}\n"),
            "node[0].disk.bandwidth_mb_s",
        );
        refused(
            &format!(
                "{NODE}disk = {{ bandwidth_mb_s = 1.0 }}\n[[node.cpu]]\nname = \"c\"\nmodel = \"z80\"\n"
            ),
            "unknown device model `z80`",
        );
        refused(
            &format!(
                "{NODE}disk = {{ bandwidth_mb_s = 1.0 }}\n[[node.gpu]]\nname = \"g\"\nmodel = \"gtx-580\"\nmemory = {{ gb = 0.0001 }}\n"
            ),
            "node[0].gpu[0].memory",
        );
        refused(
            &format!("{NODE}[[node.cpu]]\nname = \"c\"\nmodel = \"i7-4770k\"\n"),
            "no path to any disk",
        );
        refused(
            &format!("{NODE}disk = {{ bandwidth_mb_s = 1.0, latency_ms = -1.0 }}\n"),
            "node[0].disk",
        );
        refused(
            &format!(
                "{NODE}disk = {{ bandwidth_mb_s = 1.0 }}\n[[node]]\nname = \"n\"\nmain_memory = {{ gb = 1.0 }}\n"
            ),
            "two nodes are named `n`",
        );
        refused("description = \"t\"\n[[node]\n", "p.toml:2");
        let own = |name: &str, efficiency: f64| {
            format!(
                "{NODE}disk = {{ bandwidth_mb_s = 1.0 }}\n[[node.cpu]]\nname = \"c\"\nmodel = \"{name}\"\n\
                 [models.{name}]\nkind = \"cpu\"\nspec = \"s\"\ngflops = 2.0\nefficiency = {efficiency}\nsetup_us = 1.0\n"
            )
        };
        refused(&own("xeon-x5670", 1.0), "models.xeon-x5670");
        refused(&own("measured", 1.5), "models.measured.efficiency");
    }

    /// Inputs the parsers' property tests found, each once refused by a panic, an abort or
    /// an instance that could not run.
    #[test]
    fn platforms_the_property_tests_found_are_refused_naming_the_field() {
        // A count of billions asked for 137 GB of node names and aborted.
        refused(
            &format!("{NODE}count = 4294967295\n"),
            "node[0].count`: a platform has at most 256 nodes",
        );
        refused(
            &format!(
                "{NODE}count = 200\n[[node]]\nname = \"m\"\nmain_memory = {{ gb = 1.0 }}\ncount = 57\n"
            ),
            "node[1].count`: a platform has at most 256 nodes",
        );
        // A platform without a device instantiated to a graph of none.
        refused(NODE, "a platform needs at least one device");
        // Blocks spread over no disk: `Dcg::homes` divided by zero.
        let text = format!("{NODE}[[node.cpu]]\nname = \"c\"\nmodel = \"i7-4770k\"\n");
        let spread = Overrides {
            placement: Some(Placement::Spread),
            ..Overrides::default()
        };
        let error = Platform::parse("p.toml", &text)
            .unwrap()
            .instantiate(None, SIZE, &spread)
            .unwrap_err();
        assert!(
            error
                .to_string()
                .contains("`node[0].disk`: device `n/c` has no path to any disk"),
            "{error}"
        );
    }

    #[test]
    fn a_platform_may_bring_its_own_device_models() {
        let text = format!(
            "{NODE}disk = {{ bandwidth_mb_s = 1.0 }}\n[[node.cpu]]\nname = \"c\"\nmodel = \"measured\"\n\
             [models.measured]\nkind = \"cpu\"\nspec = \"s\"\ngflops = 2.0\nefficiency = 1.0\nsetup_us = 3.0\n"
        );
        let instance = Platform::parse("p.toml", &text)
            .unwrap()
            .instantiate(None, SIZE, &Overrides::default())
            .unwrap();
        assert_eq!(instance.dcg.devices[0].model, "measured");
        assert!((instance.costs[0].setup_s - 3e-6).abs() < 1e-15);
        assert!((instance.costs[0].per_node_s - catalog::NODE_FLOP / 2e9).abs() < 1e-18);
    }

    #[test]
    fn spread_blocks_live_on_one_disk_each_in_turn_and_a_disk_override_replaces_every_disk() {
        let platform = Platform::load("cluster4a").unwrap();
        let overrides = Overrides {
            placement: Some(Placement::Spread),
            disk: disks::figures("hdd-2013").ok(),
            ..Overrides::default()
        };
        let dcg = platform.instantiate(None, SIZE, &overrides).unwrap().dcg;
        let disks: Vec<MemoryId> = dcg.disks().collect();
        assert_eq!(disks.len(), 4);
        let residency = crate::Residency::new(&dcg, vec![1000; 8]);
        for b in 0..8u32 {
            assert_eq!(dcg.homes(b), vec![disks[b as usize % 4]]);
            let holders = residency.holders(crate::BlockId(b));
            assert_eq!(holders, vec![disks[b as usize % 4]], "block {b}");
        }
        for c in dcg.channels.iter().filter(|c| c.kind == ChannelKind::Disk) {
            assert!((c.bandwidth - 156e6).abs() < 1.0 && (c.latency - 12.7e-3).abs() < 1e-12);
        }
    }
}
