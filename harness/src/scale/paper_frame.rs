//! The paper's frame and scene as assumed, and the ratios they imply.
//!
//! The excerpt gives its hardware (Table 1, the workstation's four GPUs with 2 GB of buffer
//! each, 8 GB of RAM), its scenes by name and its queues in words ("many thousands of rays";
//! Fig. 2's linear fit of job time against queue size), but no image size, samples, path
//! length, scene bytes or block count. Each of those is an [`Assumption`] here: a nominal
//! value, a range, and the reason for both. The ratios that decide a scheduler's fate
//! ([`implied_ratios`]) follow from them and from the catalog's devices and disks, as ranges
//! over the ends of the assumptions' ranges.
//!
//! A run reaches the paper's frame by a preset's exact knobs (its bytes, memories and disk)
//! and the frame itself: `paper_frames = ["low", "nominal", "high"]` in an experiment grid
//! sets each run's pixels and samples to the ends and middle of the assumed paths
//! ([`frame`]). A similar frame (`similar`) would stand for it with fewer paths traced, but
//! only within [`super::similar::SIMILAR_BOUND`], which the `similarity` experiment sets.

use schedulers::platform::catalog::{Catalog, NODE_FLOP, RAY_FLOP, TRIANGLE_FLOP};
use schedulers::platform::disks;

/// An assumption about the paper's setup that the excerpt does not state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Assumption {
    /// What is assumed, with its unit.
    pub what: &'static str,
    /// The value taken.
    pub nominal: f64,
    /// The least value it may have.
    pub low: f64,
    /// The largest.
    pub high: f64,
    /// Why.
    pub why: &'static str,
}

/// The assumptions, in the order [`implied_ratios`] reads them.
pub const ASSUMPTIONS: [Assumption; 8] = [
    Assumption {
        what: "image, Mpixels",
        nominal: 1.048576,
        low: 0.262144,
        high: 1.048576,
        why: "1024x1024 (512x512 at the least): the excerpt names no size; a megapixel is the common \
              size of throughput measurements of its time, a quarter of it the least that keeps \
              queues of thousands",
    },
    Assumption {
        what: "samples per pixel in a frame",
        nominal: 1.0,
        low: 1.0,
        high: 4.0,
        why: "the paper reports peak throughput of progressive rendering, a sample a pass; up to \
              four a frame",
    },
    Assumption {
        what: "radiance rays per path (depth)",
        nominal: 5.0,
        low: 3.0,
        high: 8.0,
        why: "Fig. 4 shows throughput against the number of bounces; five is our experiments' \
              depth, three and eight the ends of our bounce sweep",
    },
    Assumption {
        what: "scene, GB",
        nominal: 30.0,
        low: 20.0,
        high: 40.0,
        why: "the Boeing 777's ~350 M triangles at ~90 bytes each with their BVH (the \
              `paper-boeing777` preset); the paper calls its scenes tens of GB",
    },
    Assumption {
        what: "SceneData blocks",
        nominal: 64.0,
        low: 32.0,
        high: 128.0,
        why: "blocks of hundreds of MB: 30 GB in 64 blocks is 470 MB each",
    },
    Assumption {
        what: "rays per job",
        nominal: 5000.0,
        low: 2000.0,
        high: 20000.0,
        why: "\"many thousands of rays\" per queue, and Fig. 2's queues",
    },
    Assumption {
        what: "BVH nodes visited per ray in a block",
        nominal: 40.0,
        low: 30.0,
        high: 120.0,
        why: "our timing model's prior for a kitchen ray (40); a block of millions of triangles \
              is up to seven BVH levels deeper, wider rays visit up to three times as many",
    },
    Assumption {
        what: "triangles tested per ray in a block",
        nominal: 12.0,
        low: 8.0,
        high: 36.0,
        why: "our prior (12), scaled as the nodes are",
    },
];

/// Index of each assumption in [`ASSUMPTIONS`].
const PIXELS: usize = 0;
const SPP: usize = 1;
const SCENE_GB: usize = 3;
const BLOCKS: usize = 4;
const RAYS_PER_JOB: usize = 5;
const NODES: usize = 6;
const TRIANGLES: usize = 7;

/// The frames of `paper_frames` in an experiment grid: each end and the middle of the
/// assumed paths per frame (pixels times samples).
pub const FRAMES: [(&str, u32, u32, u32); 3] = [
    ("low", 512, 512, 1),
    ("nominal", 1024, 1024, 1),
    ("high", 1024, 1024, 4),
];

/// Returns the width, height and samples of a paper frame by name (`low`, `nominal`,
/// `high`).
pub fn frame(name: &str) -> Option<(u32, u32, u32)> {
    FRAMES
        .iter()
        .find(|(n, ..)| *n == name)
        .map(|&(_, w, h, s)| (w, h, s))
}

/// Returns the names of the paper frames.
pub fn frame_names() -> Vec<&'static str> {
    FRAMES.iter().map(|(n, ..)| *n).collect()
}

/// A ratio the assumptions imply, as a nominal value and the least and largest over the
/// ends of the assumptions' ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct Implied {
    /// The ratio, with the devices it is of.
    pub ratio: &'static str,
    /// At the nominal assumptions.
    pub nominal: f64,
    /// The least over every end of the ranges.
    pub low: f64,
    /// The largest.
    pub high: f64,
}

/// The hardware the ratios are of: the workstation's fastest GPU (the paper's GTX 580, which
/// takes most jobs), its PCIe 2.0 link, 8 GB of RAM, 2 GB of GPU buffer and the preset's
/// hard disk.
struct Hardware {
    setup_s: f64,
    rate_flop_s: f64,
    link_bytes_s: f64,
    disk_bytes_s: f64,
    disk_latency_s: f64,
    main_bytes: f64,
    gpu_bytes: f64,
}

impl Hardware {
    fn paper_workstation() -> Self {
        let catalog = Catalog::shipped();
        let gpu = catalog
            .get("gtx-580")
            .expect("the paper's GTX 580 is in the catalog");
        let disk = disks::figures("hdd-2013").expect("the preset's disk is shipped");
        Self {
            setup_s: gpu.setup_us * 1e-6,
            rate_flop_s: gpu.gflops * 1e9 * gpu.efficiency,
            link_bytes_s: gpu.pcie_gb_s.expect("a GPU has a link") * 1e9,
            disk_bytes_s: disk.bandwidth_mb_s * 1e6,
            disk_latency_s: disk.latency_s,
            main_bytes: 8e9,
            gpu_bytes: 2e9,
        }
    }

    /// Returns one job's seconds under assumptions `a`.
    fn job_s(&self, a: &[f64]) -> f64 {
        let per_ray = RAY_FLOP + a[NODES] * NODE_FLOP + a[TRIANGLES] * TRIANGLE_FLOP;
        self.setup_s + a[RAYS_PER_JOB] * per_ray / self.rate_flop_s
    }

    /// Returns one block's bytes under assumptions `a`.
    fn block_bytes(a: &[f64]) -> f64 {
        a[SCENE_GB] * 1e9 / a[BLOCKS]
    }
}

/// A ratio of the assumptions: its name and how it is computed.
type Ratio = (&'static str, fn(&Hardware, &[f64]) -> f64);

/// The ratios, each of the assumptions and the hardware.
const RATIOS: [Ratio; 8] = [
    (
        "a block's disk read over a job (hdd-2013, GTX 580)",
        |h, a| (h.disk_latency_s + Hardware::block_bytes(a) / h.disk_bytes_s) / h.job_s(a),
    ),
    ("a block's upload over a job (PCIe 2.0 x16)", |h, a| {
        Hardware::block_bytes(a) / h.link_bytes_s / h.job_s(a)
    }),
    ("setup over job", |h, a| h.setup_s / h.job_s(a)),
    ("rays per job", |_, a| a[RAYS_PER_JOB]),
    ("main memory over scene (8 GB)", |h, a| {
        h.main_bytes / (a[SCENE_GB] * 1e9)
    }),
    ("GPU buffer over scene (2 GB)", |h, a| {
        h.gpu_bytes / (a[SCENE_GB] * 1e9)
    }),
    (
        "blocks a pass touches over those main memory holds, if it touches all",
        |h, a| a[BLOCKS] / (h.main_bytes / Hardware::block_bytes(a)).floor().max(1.0),
    ),
    ("paths per frame per block", |_, a| {
        a[PIXELS] * 1e6 * a[SPP] / a[BLOCKS]
    }),
];

/// Returns the nominal value the assumptions imply for a run's measured ratio column (a
/// `regime_*` column of the CSV), where they imply one.
pub fn implied_for(column: &str) -> Option<f64> {
    let index = [
        "regime_disk_fetch_over_job",
        "regime_upload_fetch_over_job",
        "regime_setup_over_job",
        "regime_rays_per_job",
        "regime_main_over_scene",
        "regime_gpu_over_scene",
    ]
    .iter()
    .position(|c| *c == column)?;
    Some(implied_ratios()[index].nominal)
}

/// Returns every ratio the assumptions imply on the paper's workstation: nominal, and the
/// least and largest over every combination of the assumptions' ends.
pub fn implied_ratios() -> Vec<Implied> {
    let hardware = Hardware::paper_workstation();
    let nominal: Vec<f64> = ASSUMPTIONS.iter().map(|a| a.nominal).collect();
    let corners: Vec<Vec<f64>> = (0..1u32 << ASSUMPTIONS.len())
        .map(|bits| {
            ASSUMPTIONS
                .iter()
                .enumerate()
                .map(|(i, a)| if bits >> i & 1 == 1 { a.high } else { a.low })
                .collect()
        })
        .collect();
    RATIOS
        .iter()
        .map(|&(ratio, of)| {
            let values: Vec<f64> = corners.iter().map(|c| of(&hardware, c)).collect();
            Implied {
                ratio,
                nominal: of(&hardware, &nominal),
                low: values.iter().copied().fold(f64::INFINITY, f64::min),
                high: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            }
        })
        .collect()
}

/// Returns the assumptions and the ratios they imply as markdown tables.
pub fn markdown() -> String {
    let mut md = String::from("| assumed | nominal | range | why |\n|---|---|---|---|\n");
    for a in ASSUMPTIONS {
        md += &format!(
            "| {} | {} | {} to {} | {} |\n",
            a.what,
            number(a.nominal),
            number(a.low),
            number(a.high),
            a.why
        );
    }
    md += "\n| implied ratio | nominal | range |\n|---|---|---|\n";
    for r in implied_ratios() {
        md += &format!(
            "| {} | {} | {} to {} |\n",
            r.ratio,
            number(r.nominal),
            number(r.low),
            number(r.high)
        );
    }
    md
}

/// Returns a figure with three significant digits.
fn number(x: f64) -> String {
    if x == 0.0 || (0.01..1e6).contains(&x.abs()) {
        let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.2e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_assumption_has_its_nominal_value_in_its_range() {
        for a in ASSUMPTIONS {
            assert!(a.low <= a.nominal && a.nominal <= a.high, "{}", a.what);
        }
        let (w, h, s) = frame("nominal").unwrap();
        let pixels = f64::from(w * h) / 1e6;
        assert_eq!(pixels * f64::from(s), ASSUMPTIONS[PIXELS].nominal);
        assert!(frame("huge").is_none());
    }

    #[test]
    fn the_implied_ratios_bracket_their_nominal_values() {
        let ratios = implied_ratios();
        assert_eq!(ratios.len(), RATIOS.len());
        for r in &ratios {
            assert!(r.low <= r.nominal && r.nominal <= r.high, "{r:?}");
        }
        // A 470 MB block off a 2013 hard disk is about 3 s; a job of 5,000 rays on a GTX
        // 580 about a tenth of a millisecond.
        let disk = &ratios[0];
        assert!((1e4..1e5).contains(&disk.nominal), "{disk:?}");
    }
}
