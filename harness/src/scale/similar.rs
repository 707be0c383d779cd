//! Similar frames: a frame L times smaller in paths that stands for a large one, as a wind
//! tunnel's scale model stands for the aircraft once its dimensionless groups match.
//!
//! The argument. Cut the large frame's paths L-fold (in samples, then in pixels) and divide
//! every fixed cost by L: each job's setup, each channel's latency, and the transfer time of
//! everything whose bytes do not shrink with the frame (blocks; framebuffers, as far as the
//! frame was cut in samples rather than pixels). Keep what a memory holds in real bytes and
//! every per-ray cost as it is. Then every job holds L times fewer rays and lasts L times
//! less (setup and rays alike), every fetch lasts L times less, every ray chunk L times less
//! (L times fewer rays at the same bytes per ray), and every residency decision is the same
//! (the same blocks in the same bytes): the small frame is the large frame's schedule in time
//! units of 1/L. Every comparison a policy makes comes out the same, so throughput is the
//! large frame's, and the large frame's frame time is the small one's times L.
//!
//! How it is done: every channel's latency is divided by L and its bandwidth multiplied by
//! L, so a block moves in 1/L of its time; each ray weighs L times its bytes on the wire, so
//! a chunk of L times fewer rays moves the large chunk's bytes, in 1/L of its time; a
//! framebuffer weighs the large frame's pixels. The bytes a run moves are then the
//! large frame's. Every time parameter of the policy (`gmb`'s `horizon_ms`) and every fault
//! time given in seconds is divided by L too.
//!
//! Where it must fail:
//! - queues of a few rays: a job's ray count is a sample of L times fewer rays, so its
//!   relative spread grows as sqrt(L), and choices that compare ray counts (TExec ties, a
//!   GPU's batch threshold, the largest queue) go the other way more often;
//! - what does not scale: the simulated clock's nanosecond (jobs of a few nanoseconds
//!   round), the number of blocks and of devices, the timing model's prior (its first
//!   guesses are per ray, so they scale), progressive passes (one sample each: a frame cut
//!   in samples would have fewer; such runs are cut in pixels only), and anything a policy
//!   holds in absolute time that it does not declare as a time parameter.
//!
//! The `similarity` experiment measures the error against the truth, the large frame run
//! whole; [`SIMILAR_BOUND`] is the largest L it found within [`SIMILAR_TOLERANCE`].

use schedulers::platform::PlatformInstance;
use serde::{Deserialize, Serialize};

use crate::error::HarnessError;
use crate::tracer::shading::RenderSettings;

/// The largest L a shipped experiment may use (`similarity`, which measures it, aside): the
/// largest L up to which every throughput error of `similarity` stayed within
/// [`SIMILAR_TOLERANCE`] of its truth (L and every smaller one), for every policy, scene,
/// platform and regime.
///
/// Measured with `harness sweep similarity` (truths of 256x256 x 4 spp, 64 blocks, depth 5:
/// the quick size), the largest throughput error over the six policies and the kitchen and
/// the atrium:
///
/// | L   | workstation | workstation, paper-boeing777 | cluster8h | cluster8h, paper-boeing777 |
/// |-----|-------------|------------------------------|-----------|----------------------------|
/// | 4   | 50.1%       | 83.4%                        | 93.2%     | 72.8%                      |
/// | 16  | 98.6%       | 233.1%                       | 261.4%    | 80.9%                      |
/// | 64  | 273.0%      | 530.4%                       | 434.7%    | 124.3%                     |
/// | 256 | 525.6%      | 1750.2%                      | 746.3%    | 189.2%                     |
///
/// The median error at L = 4 is 20%, at 16 49%. With a truth eight times larger (1024x1024 x
/// 2 spp, the kitchen on the workstation, five policies), L = 4 is within 0.6% for budge2009
/// and 5.2% for work-queue but 10-12% for gmb, greedy-locality and dmda, and L = 16 within 3%
/// for budge2009 but 14-49% for the others. The similar frames are always faster than their
/// truths, with fewer jobs and fewer block reads: at 256x256 x 4 spp a third of gmb's and
/// dmda's jobs hold fewer than 4 rays (a quarter of their device time), and a frame 4 times
/// smaller cannot hold those queues. No L above 1 is within 5% (nor 10%) for every policy,
/// so the bound is 1: no shipped experiment uses a similar frame. The argument itself is
/// exact where queues scale exactly: a synthetic test with every queue cut exactly L-fold
/// finds the same jobs and bytes and frame times within 1e-6 of L times (the nanosecond's
/// rounding; the test holds them within 1e-4).
/// `harness reproduce` warns in `REPORT.md` when its run of `similarity` measures less.
pub const SIMILAR_BOUND: u64 = 1;

/// The throughput error against the truth that [`SIMILAR_BOUND`] keeps within.
pub const SIMILAR_TOLERANCE: f64 = 0.05;

/// The largest L accepted: beyond it a frame of any size is cut below one path.
pub const SIMILAR_MAX: u64 = 1 << 20;

/// How a frame is cut L-fold: its samples divided by `samples`, its width and height by
/// `side` (L = samples x side^2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Cut {
    /// The factor L: the large frame has L times the small one's paths.
    pub l: u64,
    /// The samples per pixel are divided by this.
    pub samples: u32,
    /// The width and the height are each divided by this.
    pub side: u32,
}

impl Cut {
    /// The cut of a run that stands for itself.
    pub const NONE: Cut = Cut {
        l: 1,
        samples: 1,
        side: 1,
    };

    /// Returns the cut of `frame` into a frame of 1/L its paths: in samples as far as L
    /// divides them, the rest in pixels as a square k^2 whose k divides the width and the
    /// height (so that the image keeps its aspect). With progressive passes (one sample
    /// each) only pixels are cut. An L that cannot cut the frame is refused, naming
    /// `similar`.
    pub fn of(frame: &RenderSettings, l: u64, progressive: bool) -> Result<Cut, HarnessError> {
        let bad = |message: String| HarnessError::Argument {
            name: "similar".into(),
            message,
        };
        if !(1..=SIMILAR_MAX).contains(&l) {
            return Err(bad(format!(
                "{l}: L must be a whole number from 1 to {SIMILAR_MAX}"
            )));
        }
        let spp = if progressive { 1 } else { u64::from(frame.spp) };
        (1..=spp.min(l))
            .rev()
            .filter(|s| spp.is_multiple_of(*s) && l.is_multiple_of(*s))
            .find_map(|s| {
                let k = integer_sqrt(l / s);
                (k * k == l / s
                    && u64::from(frame.width) % k == 0
                    && u64::from(frame.height) % k == 0)
                    .then_some(Cut {
                        l,
                        samples: s as u32,
                        side: k as u32,
                    })
            })
            .ok_or_else(|| {
                bad(format!(
                    "{l} cannot cut {}x{} x {} spp into 1/{l} of its paths: L must be a divisor \
                     of the samples{} times a square k^2 whose k divides the width and the height",
                    frame.width,
                    frame.height,
                    frame.spp,
                    if progressive {
                        " (none with progressive passes, which keep every sample)"
                    } else {
                        ""
                    }
                ))
            })
    }

    /// Returns the small frame: the large one's samples and sides divided.
    pub fn frame(&self, large: RenderSettings) -> RenderSettings {
        RenderSettings {
            width: large.width / self.side,
            height: large.height / self.side,
            spp: large.spp / self.samples,
            ..large
        }
    }

    /// Returns the factor the small frame's times are of the large one's: 1/L.
    pub fn time_scale(&self) -> f64 {
        1.0 / self.l as f64
    }

    /// Returns the bytes a traced ray and a framebuffer weigh on the wire, as multiples of
    /// their own: L for a ray (a chunk of L times fewer rays moves the large chunk's bytes),
    /// the pixels cut for a framebuffer (the large frame's).
    pub fn wire(&self) -> engine::Wire {
        engine::Wire {
            rays: self.l,
            framebuffers: u64::from(self.side) * u64::from(self.side),
        }
    }

    /// Divides every fixed cost of the platform by L: each device's per-job setup and each
    /// channel's latency; multiplies each channel's bandwidth by L, so that a block (whose
    /// bytes stay) moves in 1/L of its time. A cut of 1 changes nothing.
    pub fn scale(&self, instance: &mut PlatformInstance) {
        if self.l > 1 {
            instance.divide_fixed_costs(self.l as f64);
        }
    }
}

/// Returns the largest k with k^2 <= n.
fn integer_sqrt(n: u64) -> u64 {
    let mut k = (n as f64).sqrt() as u64;
    while k * k > n {
        k -= 1;
    }
    while (k + 1) * (k + 1) <= n {
        k += 1;
    }
    k
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(width: u32, height: u32, spp: u32) -> RenderSettings {
        RenderSettings {
            width,
            height,
            spp,
            max_depth: 5,
            seed: 1,
        }
    }

    #[test]
    fn a_frame_is_cut_in_samples_first_then_in_square_pixels() {
        let large = frame(256, 256, 4);
        let cut = |l| Cut::of(&large, l, false).unwrap();
        assert_eq!(cut(1), Cut::NONE);
        assert_eq!((cut(4).samples, cut(4).side), (4, 1));
        assert_eq!((cut(16).samples, cut(16).side), (4, 2));
        assert_eq!((cut(64).samples, cut(64).side), (4, 4));
        assert_eq!((cut(8).samples, cut(8).side), (2, 2));
        assert_eq!(cut(64).frame(large), frame(64, 64, 1));
        let progressive = Cut::of(&large, 16, true).unwrap();
        assert_eq!((progressive.samples, progressive.side), (1, 4));
        assert_eq!(progressive.wire().framebuffers, 16);
        assert_eq!(cut(16).wire().framebuffers, 4);
    }

    #[test]
    fn an_l_that_cannot_cut_the_frame_is_refused_by_name() {
        let large = frame(96, 64, 1);
        for l in [0, 3, 5, 128 * 128, SIMILAR_MAX + 1] {
            let error = Cut::of(&large, l, false).unwrap_err().to_string();
            assert!(error.starts_with("--similar: "), "{error}");
        }
        assert!(Cut::of(&frame(96, 64, 2), 8, true).is_err());
    }

    #[test]
    fn shipped_experiments_cut_frames_within_the_measured_bound() {
        use crate::schema::experiment::{Experiment, SHIPPED};
        for (name, text) in SHIPPED {
            let experiment = Experiment::parse(name, text).unwrap();
            let cuts: Vec<u64> = experiment
                .grids
                .iter()
                .flat_map(|g| g.similar.iter().copied())
                .collect();
            if name == "similarity" {
                assert!(cuts.iter().any(|&l| l > SIMILAR_BOUND), "{cuts:?}");
            } else {
                assert!(
                    cuts.iter().all(|&l| l <= SIMILAR_BOUND),
                    "{name} cuts frames by {cuts:?}, beyond SIMILAR_BOUND = {SIMILAR_BOUND}"
                );
            }
        }
    }

    #[test]
    fn the_platform_keeps_its_figures_at_l_1_and_divides_its_fixed_costs_otherwise() {
        let platform = schedulers::platform::Platform::load("workstation").unwrap();
        let size = schedulers::platform::SceneSize {
            total_bytes: 64_000_000,
            largest_block: 1_000_000,
        };
        let base = platform
            .instantiate(None, size, &Default::default())
            .unwrap();
        let mut same = base.clone();
        Cut::NONE.scale(&mut same);
        assert_eq!(format!("{same:?}"), format!("{base:?}"));
        let mut small = base.clone();
        Cut::of(&frame(64, 64, 4), 4, false)
            .unwrap()
            .scale(&mut small);
        for (a, b) in small.dcg.channels.iter().zip(&base.dcg.channels) {
            let block = 1_000_000;
            assert!((a.transfer_time(block) * 4.0 - b.transfer_time(block)).abs() < 1e-12);
            // A chunk of a quarter of the rays at four times their bytes: the large one's time.
            assert!((a.transfer_time(4 * 640) * 4.0 - b.transfer_time(4 * 640)).abs() < 1e-12);
        }
        assert!((small.costs[0].setup_s * 4.0 - base.costs[0].setup_s).abs() < 1e-18);
    }
}
