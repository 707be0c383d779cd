//! The path tracer driven through its workload interface alone, with no engine: every block's
//! queues run in rounds until none is left. It loses no ray, and renders the image the engine
//! renders on any schedule, bit for bit.

use engine::{JobInput, RayQueue, Workload};
use harness::tracer::film::Film;
use harness::tracer::jobs::{JobContext, JobOutput};
use harness::tracer::shading::{RenderSettings, ShadingContext};
use harness::tracer::stats::RayStats;
use harness::tracer::work_items::{RayWorkItem, ShadowWorkItem};
use scenes::{BlockSet, LightSet, Subdivision};
use schedulers::{BlockId, JobId, JobKind};

use crate::common::{render, scene};

const SETTINGS: RenderSettings = RenderSettings {
    width: 16,
    height: 16,
    spp: 2,
    max_depth: 4,
    seed: 5,
};

#[test]
fn the_tracer_alone_conserves_rays_and_renders_the_engines_image() {
    let cornell = scene("cornell", 0);
    let blocks = BlockSet::build(&cornell, 6, Subdivision::KdTree).unwrap();
    let lights = LightSet::new(&cornell);
    let ctx = JobContext {
        blocks: &blocks,
        shading: ShadingContext::new(&cornell, &lights, SETTINGS),
        kernel: &kernels::CpuKernel,
    };
    let mut frame = Frame {
        film: ctx.film(),
        stats: RayStats::default(),
        rays: (0..ctx.blocks()).map(|_| RayQueue::new()).collect(),
        shadows: (0..ctx.blocks()).map(|_| RayQueue::new()).collect(),
    };
    for sample in 0..ctx.samples() {
        frame.absorb(ctx.camera_rays(sample));
    }
    // Rounds of every block's queues, radiance then shadow, until none is left.
    let mut jobs = 0u64;
    loop {
        let mut ran = false;
        for b in 0..ctx.blocks() {
            for kind in JobKind::ALL {
                let (rays, shadows) = match kind {
                    JobKind::RayIntersect => (std::mem::take(&mut frame.rays[b]), RayQueue::new()),
                    JobKind::ShadowRayIntersect => {
                        (RayQueue::new(), std::mem::take(&mut frame.shadows[b]))
                    }
                };
                if rays.is_empty() && shadows.is_empty() {
                    continue;
                }
                let job = JobInput {
                    id: JobId(jobs),
                    kind,
                    block: BlockId(b as u32),
                    rays,
                    shadows,
                };
                jobs += 1;
                ran = true;
                frame.absorb(ctx.run(job).unwrap());
            }
        }
        if !ran {
            break;
        }
    }
    let (film, stats) = (frame.film, frame.stats);
    ctx.check(&stats, engine::GivenUp::default())
        .expect("no ray lost");
    assert!(stats.rays() > 0 && jobs > 6);
    let engine = render(&cornell, SETTINGS, Some(6), 2);
    assert_eq!(film.hash(), engine.summary.image_hash);
}

/// The image, the counters and the queues of a frame driven by hand.
struct Frame {
    film: Film,
    stats: RayStats,
    rays: Vec<RayQueue<RayWorkItem>>,
    shadows: Vec<RayQueue<ShadowWorkItem>>,
}

impl Frame {
    /// Takes in a job's outputs.
    fn absorb(&mut self, output: JobOutput) {
        output.deposits.iter().for_each(|d| self.film.add(d));
        self.stats.add(&output.stats);
        for (queue, new) in self.rays.iter_mut().zip(output.rays) {
            queue.append(new);
        }
        for (queue, new) in self.shadows.iter_mut().zip(output.shadows) {
            queue.append(new);
        }
    }
}
