//! Synthetic platforms and scheduler views with no scene, for benches and tests of policies:
//! one generated node of CPUs and GPUs of mixed catalog models (a third CPUs), each GPU with
//! its own memory, and a disk, sized for [`BLOCKS`] equal blocks so that main memory holds a
//! quarter of them and each GPU a sixteenth. Main memory and every other GPU already hold
//! some blocks. Jobs of both kinds spread over the blocks, with ray counts from a fixed hash
//! and one ray chunk each on main memory or a GPU memory; every device is idle and every
//! medium free. [`Fixture::on`] puts the same scene and jobs on a shipped platform (several
//! nodes on a LAN), and [`Fixture::busy_media`] queues the media.

use std::fmt::Write as _;

use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng as _};

use crate::dcg::MemoryKind;
use crate::platform::{Overrides, Platform, SceneSize};
use crate::{
    BlockId, ChunkId, Dcg, DeviceState, JobId, JobKind, MemoryId, PendingJob, RayChunk, Residency,
    SchedulerView, SimTime, TimingModel,
};

/// Blocks of the synthetic scene.
pub const BLOCKS: u32 = 256;
/// Bytes of every block.
const BLOCK_BYTES: u64 = 4_000_000;
/// Main memory's capacity, in blocks.
const MAIN_BLOCKS: f64 = 64.0;
/// Each GPU memory's capacity, in blocks.
const GPU_BLOCKS: f64 = 16.0;
/// Bytes of one radiance ray in a chunk (as the engine counts them).
const RAY_BYTES: u64 = 64;
/// Bytes of one shadow ray in a chunk (as the engine counts them).
const SHADOW_RAY_BYTES: u64 = 48;
/// CPU models the generated node cycles through.
const CPU_MODELS: [&str; 3] = ["xeon-x5670", "i7-4770k", "xeon-e5-2690-v3"];
/// GPU models the generated node cycles through.
const GPU_MODELS: [&str; 6] = [
    "gtx-285",
    "tesla-c2075",
    "gtx-480",
    "gtx-580",
    "gtx-titan",
    "gtx-980",
];

/// Returns a well-mixed 64-bit hash of `x` (SplitMix64's first draw from state `x`): the
/// bench's only source of variety, the same on every run.
pub fn mix(x: u64) -> u64 {
    SplitMix64::seed_from_u64(x).next_u64()
}

/// Returns the TOML of one node with `devices` compute devices (a third CPUs, at least one),
/// each GPU with its own memory, and a disk.
pub fn platform_toml(devices: usize) -> String {
    let cpus = (devices / 3).max(1);
    let mut text = format!(
        "description = \"synthetic: one node of {devices} devices\"\n\n\
         [[node]]\nname = \"n\"\nmain_memory = {{ blocks = {MAIN_BLOCKS:?} }}\n\
         disk = {{ bandwidth_mb_s = 500.0, latency_ms = 0.1 }}\n"
    );
    for i in 0..cpus {
        let model = CPU_MODELS[i % CPU_MODELS.len()];
        write!(
            text,
            "\n[[node.cpu]]\nname = \"cpu{i}\"\nmodel = \"{model}\"\n"
        )
        .unwrap();
    }
    for i in 0..devices - cpus {
        let model = GPU_MODELS[i % GPU_MODELS.len()];
        write!(
            text,
            "\n[[node.gpu]]\nname = \"gpu{i}\"\nmodel = \"{model}\"\n\
             memory = {{ blocks = {GPU_BLOCKS:?} }}\noverlap_copies = {}\n",
            i.is_multiple_of(2)
        )
        .unwrap();
    }
    text
}

/// Everything a view borrows, built once per case outside the measurement.
pub struct Fixture {
    /// The generated platform's graph.
    pub dcg: Dcg,
    /// The prior timing model of its devices.
    pub timing: TimingModel,
    /// Blocks on every disk, some on main memory and on every other GPU.
    pub residency: Residency,
    /// Every device idle.
    pub devices: Vec<DeviceState>,
    /// Every medium free.
    pub media_busy_until: Vec<SimTime>,
    /// The pending jobs.
    pub pending: Vec<PendingJob>,
    /// The instant of the decision.
    pub now: SimTime,
}

impl Fixture {
    /// Builds the case of `devices` devices and `jobs` pending jobs.
    pub fn new(devices: usize, jobs: usize) -> Self {
        let platform = Platform::parse("synthetic.toml", &platform_toml(devices))
            .expect("the generated platform parses");
        let fixture = Self::on(&platform, jobs);
        assert_eq!(fixture.dcg.devices.len(), devices);
        fixture
    }

    /// Builds the case of `jobs` pending jobs on every device of `platform`'s largest
    /// composition, with the synthetic scene's blocks.
    pub fn on(platform: &Platform, jobs: usize) -> Self {
        let size = SceneSize {
            total_bytes: u64::from(BLOCKS) * BLOCK_BYTES,
            largest_block: BLOCK_BYTES,
        };
        let instance = platform
            .instantiate(None, size, &Overrides::default())
            .expect("the generated platform instantiates");
        let dcg = instance.dcg;
        let devices = dcg.devices.len();
        let timing = TimingModel::new(&instance.costs, BLOCKS as usize);
        let residency = preload(&dcg);
        let now = SimTime::from_secs(1.0);
        let idle = DeviceState {
            busy_until: now,
            planned_until: now,
            ..DeviceState::default()
        };
        // Ray chunks lie on main memory or a GPU memory, never on a disk.
        let chunk_homes: Vec<MemoryId> = dcg
            .memories
            .iter()
            .filter(|m| m.kind != MemoryKind::Disk)
            .map(|m| m.id)
            .collect();
        let pending = (0..jobs as u64)
            .map(|i| {
                let h = mix(i);
                let kind = JobKind::ALL[(h & 1) as usize];
                let rays = 256 + (h >> 8) % 65_536;
                let per_ray = match kind {
                    JobKind::RayIntersect => RAY_BYTES,
                    JobKind::ShadowRayIntersect => SHADOW_RAY_BYTES,
                };
                PendingJob {
                    id: JobId(i),
                    kind,
                    block: BlockId(((h >> 32) % u64::from(BLOCKS)) as u32),
                    rays,
                    chunks: vec![RayChunk {
                        id: ChunkId(i),
                        memory: chunk_homes[((h >> 48) % chunk_homes.len() as u64) as usize],
                        rays,
                        bytes: rays * per_ray,
                    }],
                    created: SimTime(i * 1_000),
                }
            })
            .collect();
        Self {
            media_busy_until: vec![SimTime::ZERO; dcg.media as usize],
            devices: vec![idle; devices],
            dcg,
            timing,
            residency,
            pending,
            now,
        }
    }

    /// Makes every medium busy for a different whole number of milliseconds from now, 0 to 6
    /// (from a fixed hash), so that transfers queue as they do in a run.
    pub fn busy_media(&mut self) {
        let now = self.now;
        for (i, t) in self.media_busy_until.iter_mut().enumerate() {
            *t = now.after(1e-3 * (mix(i as u64) % 7) as f64);
        }
    }

    /// Returns the view a policy decides on.
    pub fn view(&self) -> SchedulerView<'_> {
        SchedulerView {
            now: self.now,
            dcg: &self.dcg,
            timing: &self.timing,
            residency: &self.residency,
            devices: &self.devices,
            media_busy_until: &self.media_busy_until,
            media_planned_until: &self.media_busy_until,
            planned_loads: &[],
            pending: &self.pending,
            planned_jobs: &[],
        }
    }
}

/// Returns the residency with main memory three-quarters full and every other GPU memory
/// (the first, third, ...) three-quarters full of a stretch of blocks of its own, all landed.
pub fn preload(dcg: &Dcg) -> Residency {
    let mut residency = Residency::new(dcg, vec![BLOCK_BYTES; BLOCKS as usize]);
    let mut gpu = 0u32;
    for memory in &dcg.memories {
        let (first, count) = match memory.kind {
            MemoryKind::Disk => continue,
            MemoryKind::Main => (0, MAIN_BLOCKS as u32 * 3 / 4),
            MemoryKind::Gpu => {
                gpu += 1;
                if gpu.is_multiple_of(2) {
                    continue;
                }
                (gpu * 37, GPU_BLOCKS as u32 * 3 / 4)
            }
        };
        for k in 0..count {
            let block = BlockId((first + k) % BLOCKS);
            residency
                .reserve(memory.id, block, SimTime::ZERO)
                .expect("the preload fits");
            residency.land(memory.id, block);
        }
    }
    residency
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mix_keeps_its_values() {
        assert_eq!(mix(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(mix(1), 0x910a_2dec_8902_5cc1);
    }
}
