//! Blocks in transit across nodes: a head's block that crosses another node's main memory
//! on its way is pinned there until its next hop leaves, and that hop needs room in the next
//! memory. When every such memory is full of copies pinned the same way, each bound for the
//! other, none can leave: the rule by which pins wait on each other. Memories of one block
//! make it happen at once; the frame must still finish.

mod support;

use engine::{EngineSetup, Wire};
use schedulers::dcg::MemoryKind;
use schedulers::platform::{Overrides, Platform, PlatformInstance, SceneSize};
use schedulers::{
    Assignment, Datum, DevicePlan, MemoryId, Scheduler, SchedulerView, TransferPlan,
    scheduler::fetch_on_demand,
};
use support::{BLOCK_BYTES, BLOCKS, Walk, kept_plans};

/// Two nodes of one CPU each, every memory one block, each node with its own disk.
const TWO_NODES: &str = r#"
description = "two nodes, memories of one block"
[lan]
bandwidth_mb_s = 100.0
latency_us = 10.0
[[node]]
name = "p"
main_memory = { blocks = 1 }
disk = { bandwidth_mb_s = 500.0 }
[[node.cpu]]
name = "cpu"
model = "i7-4770k"
[[node]]
name = "q"
main_memory = { blocks = 1 }
disk = { bandwidth_mb_s = 500.0 }
[[node.cpu]]
name = "cpu"
model = "i7-4770k"
"#;

fn two_nodes() -> PlatformInstance {
    let size = SceneSize {
        total_bytes: BLOCK_BYTES * BLOCKS as u64,
        largest_block: BLOCK_BYTES,
    };
    Platform::parse("two-nodes.toml", TWO_NODES)
        .unwrap()
        .instantiate(None, size, &Overrides::default())
        .unwrap()
}

/// Sends each job to the CPU of node `job id % 2`, its block read off the other node's disk
/// (through the other node's main memory and over the LAN); its rays come the fastest way.
struct FarDisk;

impl FarDisk {
    /// Returns the disk of the node that is not `node`.
    fn other_disk(view: &SchedulerView, node: u32) -> MemoryId {
        view.dcg
            .memories
            .iter()
            .find(|m| m.kind == MemoryKind::Disk && m.node != node)
            .expect("two nodes, two disks")
            .id
    }
}

impl Scheduler for FarDisk {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut plans = kept_plans(view);
        for job in view.pending {
            let plan = &mut plans[job.id.0 as usize % 2];
            let device = view.dcg.device(plan.device);
            let mut transfers = fetch_on_demand(view, device.id, job);
            for transfer in &mut transfers {
                if transfer.datum == Datum::Block(job.block) {
                    let from = Self::other_disk(view, device.node);
                    let bytes = BLOCK_BYTES;
                    let (path, _) = view
                        .dcg
                        .fastest_path(&[from], device.memory, bytes)
                        .expect("the LAN joins the nodes");
                    *transfer = TransferPlan {
                        datum: transfer.datum,
                        path,
                    };
                }
            }
            plan.jobs.push(Assignment {
                job: job.id,
                transfers,
            });
        }
        plans
    }
}

#[test]
fn blocks_in_transit_through_each_others_memories_do_not_deadlock() {
    let walk = Walk {
        paths: 400,
        hops: 3,
        routes: 400,
    };
    let platform = two_nodes();
    let setup = EngineSetup {
        workload: &walk,
        platform: &platform,
        scheduler: Box::new(FarDisk),
        record_spans: false,
        block_bytes: vec![BLOCK_BYTES; BLOCKS],
        progressive: false,
        ray_weight: 1,
        faults: None,
        wire: Wire::default(),
        progress: None,
    };
    let run = engine::simulate(setup, &|_| 1.0).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run.film, walk.expected());
    assert!(run.metrics.evictions > 0, "memories of one block evict");
}
