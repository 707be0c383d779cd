//! AdditiveCompose: when no ray is left, every device's partial framebuffer travels to the
//! client and is summed into the image; its transfers count in the frame's time.

use schedulers::{DeviceId, SimTime};

use crate::EngineError;
use crate::backend::{Backend, Cargo};
use crate::engine::Engine;
use crate::events::Event;
use crate::workload::{Film, Workload};

/// The client's image and the framebuffers on their way to it.
pub struct Compose<F> {
    /// The client's framebuffer: the camera passes' deposits, then every device's summed in.
    pub film: F,
    /// Each device's framebuffer on its way to the client.
    pub films: Vec<(DeviceId, FilmTransfer)>,
    /// When the framebuffers set off.
    pub started_at: Option<SimTime>,
    /// Times the framebuffers have set off (more than once when a fault during the compose
    /// sent paths to be traced again).
    pub rounds: u32,
    /// How many times its bytes a framebuffer weighs on the wire ([`crate::Wire`]).
    wire: u64,
}

/// A framebuffer on its way to the client.
#[derive(Debug)]
pub struct FilmTransfer {
    /// The path.
    pub path: Vec<schedulers::ChannelId>,
    /// Index of the next hop.
    pub hop: usize,
    /// True while a hop is on its channel.
    pub in_flight: bool,
}

impl<F> Compose<F> {
    /// Returns the client's black image, nothing on its way; a framebuffer weighs `wire`
    /// times its bytes on the wire.
    pub fn new(film: F, wire: u64) -> Self {
        Self {
            film,
            films: Vec::new(),
            started_at: None,
            rounds: 0,
            wire,
        }
    }

    /// Returns true once the framebuffers have set off.
    pub fn started(&self) -> bool {
        self.started_at.is_some()
    }

    /// Returns true while a framebuffer has not reached the client.
    pub fn unfinished(&self) -> bool {
        self.films.iter().any(|(_, f)| f.hop < f.path.len())
    }
}

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// AdditiveCompose: every device's framebuffer sets off for the client. Composing again
    /// after a fault, only those with contributions since and not on their way already do.
    pub(crate) fn start_compose(&mut self) {
        self.compose.started_at = Some(self.now);
        self.compose.rounds += 1;
        self.compose.films.retain(|(_, f)| f.hop < f.path.len());
        let dcg = &self.platform.dcg;
        let bytes = self.compose.film.wire_bytes() * self.compose.wire;
        for device in dcg.live_devices() {
            let d = device.id.0 as usize;
            if self.compose.rounds > 1
                && (self.compose.films.iter().any(|(f, _)| *f == device.id)
                    || !self.recovery.as_ref().is_some_and(|r| r.film_holds_any(d)))
            {
                continue;
            }
            if device.memory == dcg.client {
                self.compose.film.add_film(&self.devices[d].film);
                self.composed(d);
            } else {
                let (path, _) = dcg
                    .fastest_path(&[device.memory], dcg.client, bytes)
                    .expect("memories are connected");
                self.compose.films.push((
                    device.id,
                    FilmTransfer {
                        path,
                        hop: 0,
                        in_flight: false,
                    },
                ));
            }
        }
    }

    /// Starts the next hop of framebuffer transfer `f` if its channel is ready.
    pub(crate) fn try_film_hop(&mut self, f: usize) -> Result<bool, EngineError<W::Error>> {
        let (device, film) = &self.compose.films[f];
        if film.in_flight || film.hop == film.path.len() || !self.channel_ready(film.path[film.hop])
        {
            return Ok(false);
        }
        let (device, channel) = (*device, film.path[film.hop]);
        let bytes = self.compose.film.wire_bytes() * self.compose.wire;
        self.occupy(
            channel,
            bytes,
            Cargo::Rays,
            Event::FilmHop(device),
            || format!("framebuffer of {}", self.platform.dcg.device(device).name),
            "framebuffer",
        )?;
        self.compose.films[f].1.in_flight = true;
        Ok(true)
    }

    /// Lands a hop of `device`'s framebuffer; at the client it is summed into the image.
    /// Returns false for a framebuffer lost with its device on the way.
    pub(crate) fn land_film_hop(&mut self, device: DeviceId) -> bool {
        let Some(f) = self.compose.films.iter().position(|(d, _)| *d == device) else {
            return false;
        };
        let film = &mut self.compose.films[f].1;
        film.in_flight = false;
        film.hop += 1;
        if film.hop == film.path.len() {
            let d = device.0 as usize;
            self.compose.film.add_film(&self.devices[d].film);
            self.composed(d);
        }
        true
    }

    /// A device's framebuffer is summed into the image. With recovery, its contributions are
    /// safe there: the device's framebuffer starts black again, and its ledger empty.
    fn composed(&mut self, d: usize) {
        if let Some(recovery) = &mut self.recovery {
            recovery.film_composed(d);
            self.devices[d].film = self.workload.film();
        }
    }

    /// After a loss during the compose: the lost devices' framebuffers not yet at the client
    /// are lost with them (recovery counts them from their ledgers).
    pub(crate) fn compose_after_loss(&mut self, lost: &[DeviceId]) {
        let in_flight = self
            .compose
            .films
            .iter()
            .filter(|(d, f)| lost.contains(d) && f.in_flight)
            .count();
        self.compose
            .films
            .retain(|(d, f)| !lost.contains(d) || f.hop == f.path.len());
        // Their hops in flight land for nothing.
        self.stale += in_flight;
    }
}
