//! Sample passes: every sample's camera rays at time zero, or progressive passes of one
//! sample each, the next created on the client when the last ray of the one before finished.

use super::Engine;
use crate::tracer::film::Film;
use crate::tracer::jobs::camera_rays;

/// A progressive pass as it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct PassSample {
    /// Samples in the image so far (this pass's index plus one).
    pub samples: u32,
    /// Simulated seconds at which the pass's last ray finished (the AdditiveCompose that
    /// would show the image is not counted).
    pub time_s: f64,
    /// Every device's framebuffer summed: the image after this pass.
    pub film: Film,
}

impl Engine<'_> {
    /// Creates the camera rays of the first pass, or of every sample when passes are not
    /// progressive.
    pub(super) fn create_first_passes(&mut self) {
        let spp = self.ctx.shading.settings.spp;
        let first = if self.progressive { 1.min(spp) } else { spp };
        for _ in 0..first {
            self.create_pass();
        }
    }

    /// Called when no job waits, is planned or runs: records the pass that ended and creates
    /// the next. Returns false when every sample's rays are done.
    pub(super) fn next_pass(&mut self) -> bool {
        if !self.progressive {
            return false;
        }
        let mut film = self.client_film.clone();
        for device in &self.devices {
            film.add_film(&device.film);
        }
        self.passes.push(PassSample {
            samples: self.passes_created,
            time_s: self.now.secs(),
            film,
        });
        if self.passes_created == self.ctx.shading.settings.spp {
            return false;
        }
        self.create_pass();
        true
    }

    /// The client creates the camera rays of the next sample, now, on its memory.
    fn create_pass(&mut self) {
        let output = camera_rays(&self.ctx, self.passes_created);
        self.passes_created += 1;
        let client = self.platform.dcg.client;
        self.deliver(output, client, None);
    }
}
