//! Sample passes: every sample's camera rays at time zero, or progressive passes of one
//! sample each, the next created on the client when the last ray of the one before finished.

use crate::backend::Backend;
use crate::engine::Engine;
use crate::workload::{Counters, Film, Workload};

/// The sample passes of a frame: all at once, or progressive.
pub(crate) struct Passes<F> {
    /// Whether passes are progressive.
    progressive: bool,
    /// Samples whose camera rays have been created.
    created: u32,
    /// With progressive passes, each pass as it ended.
    pub(crate) samples: Vec<PassSample<F>>,
}

impl<F> Passes<F> {
    /// Returns a frame's passes, none created.
    pub(crate) fn new(progressive: bool) -> Self {
        Self {
            progressive,
            created: 0,
            samples: Vec::new(),
        }
    }
}

/// A progressive pass as it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct PassSample<F> {
    /// Samples in the image so far (this pass's index plus one).
    pub samples: u32,
    /// Simulated seconds at which the pass's last ray finished (the AdditiveCompose that
    /// would show the image is not counted).
    pub time_s: f64,
    /// Rays created by then, this pass's and every earlier one's ([`Counters::rays`]).
    pub rays: u64,
    /// Every device's framebuffer summed: the image after this pass.
    pub film: F,
}

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Creates the camera rays of the first pass, or of every sample when passes are not
    /// progressive.
    pub(crate) fn create_first_passes(&mut self) {
        let spp = self.workload.samples();
        let first = if self.passes.progressive {
            1.min(spp)
        } else {
            spp
        };
        for _ in 0..first {
            self.create_pass();
        }
    }

    /// Called when no job waits, is planned or runs: records the pass that ended and creates
    /// the next. Returns false when every sample's rays are done.
    pub(crate) fn next_pass(&mut self) -> bool {
        if !self.passes.progressive {
            return false;
        }
        let mut film = self.compose.film.clone();
        for device in &self.devices {
            film.add_film(&device.film);
        }
        self.passes.samples.push(PassSample {
            samples: self.passes.created,
            time_s: self.now.secs(),
            rays: self.stats.rays(),
            film,
        });
        if self.passes.created == self.workload.samples() {
            return false;
        }
        self.create_pass();
        true
    }

    /// The client creates the camera rays of the next sample, now, on its memory.
    fn create_pass(&mut self) {
        let output = self.workload.camera_rays(self.passes.created);
        self.passes.created += 1;
        let client = self.platform.dcg.client;
        self.deliver(output, client, None);
    }
}
