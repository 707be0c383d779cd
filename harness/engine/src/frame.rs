//! The frame being made: the client's image and every device's partial framebuffer, the
//! jobs' counters summed, the sample passes (every sample's camera rays at time zero, or
//! progressive passes of one sample each, the next created when the last ray of the one
//! before finished), and AdditiveCompose (when no ray is left, every device's framebuffer
//! travels to the client and is summed into the image; its transfers count in the frame's
//! time).

use schedulers::dcg::{ChannelId, Dcg};
use schedulers::{DeviceId, SimTime};

use crate::workload::{Counters, Film, Workload};

/// The images, counters and passes of a frame, and its framebuffers on their way.
pub(crate) struct Frame<W: Workload> {
    /// The client's framebuffer: the camera passes' deposits, then every device's summed in.
    image: W::Film,
    /// Each device's partial framebuffer, by device id.
    films: Vec<W::Film>,
    /// The jobs' counters, summed.
    stats: W::Stats,
    /// Each device's framebuffer on its way to the client.
    on_way: Vec<(DeviceId, FilmTransfer)>,
    /// When the framebuffers set off.
    compose_started: Option<SimTime>,
    /// Times the framebuffers have set off (more than once when a fault during the compose
    /// sent paths to be traced again).
    rounds: u32,
    /// Whether passes are progressive.
    progressive: bool,
    /// Samples whose camera rays have been created.
    created: u32,
    /// With progressive passes, each pass as it ended.
    passes: Vec<PassSample<W::Film>>,
    /// How many times its bytes a framebuffer weighs on the wire ([`crate::Wire`]).
    wire: u64,
}

/// A framebuffer on its way to the client.
#[derive(Debug)]
struct FilmTransfer {
    /// The path.
    path: Vec<ChannelId>,
    /// Index of the next hop.
    hop: usize,
    /// True while a hop is on its channel.
    in_flight: bool,
}

impl FilmTransfer {
    /// Returns true once it has reached the client.
    fn arrived(&self) -> bool {
        self.hop == self.path.len()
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

/// What a frame made: the image, the counters, the passes, and the seconds of its compose.
pub(crate) struct Made<W: Workload> {
    /// The composed image.
    pub(crate) film: W::Film,
    /// The jobs' counters, summed.
    pub(crate) stats: W::Stats,
    /// With progressive passes, each pass as it ended.
    pub(crate) passes: Vec<PassSample<W::Film>>,
    /// Seconds from the compose's start to the frame's end (0 without one).
    pub(crate) compose_s: f64,
}

impl<W: Workload> Frame<W> {
    /// Returns the black images of a frame on `devices` devices, no pass created.
    /// A framebuffer weighs `wire` times its bytes on the wire ([`crate::Wire`]).
    pub(crate) fn new(workload: &W, devices: usize, progressive: bool, wire: u64) -> Self {
        Self {
            wire,
            films: (0..devices).map(|_| workload.film()).collect(),
            image: workload.film(),
            stats: W::Stats::default(),
            on_way: Vec::new(),
            compose_started: None,
            rounds: 0,
            progressive,
            created: 0,
            passes: Vec::new(),
        }
    }

    /// Adds a job's deposits to the framebuffer of `device` (the client's when `None`), and
    /// its counters.
    pub(crate) fn add(
        &mut self,
        deposits: &[<W::Film as Film>::Deposit],
        stats: &W::Stats,
        device: Option<usize>,
    ) {
        let film = match device {
            Some(d) => &mut self.films[d],
            None => &mut self.image,
        };
        deposits.iter().for_each(|d| film.add(d));
        self.stats.add(stats);
    }

    /// Device `d`'s framebuffer starts black again (lost, or summed into the image).
    pub(crate) fn clear_film(&mut self, d: usize, workload: &W) {
        self.films[d] = workload.film();
    }

    /// Returns how many of a frame's `samples` passes are created at its start: the first
    /// with progressive passes, otherwise all.
    pub(crate) fn first_passes(&self, samples: u32) -> u32 {
        if self.progressive {
            1.min(samples)
        } else {
            samples
        }
    }

    /// Returns the sample whose camera rays are created next, and counts it created.
    pub(crate) fn next_sample(&mut self) -> u32 {
        self.created += 1;
        self.created - 1
    }

    /// Called at `now` when no job waits, is planned or runs. With progressive passes,
    /// records the pass that ended and, if not every one of the frame's `samples` has been,
    /// returns true: the next pass is to be created.
    pub(crate) fn pass_ended(&mut self, now: SimTime, samples: u32) -> bool {
        if !self.progressive {
            return false;
        }
        let mut film = self.image.clone();
        for device in &self.films {
            film.add_film(device);
        }
        self.passes.push(PassSample {
            samples: self.created,
            time_s: now.secs(),
            rays: self.stats.rays(),
            film,
        });
        self.created != samples
    }

    /// Returns the rays finished so far.
    pub(crate) fn rays_finished(&self) -> u64 {
        self.stats.finished()
    }

    /// Returns true once the framebuffers have set off.
    pub(crate) fn compose_started(&self) -> bool {
        self.compose_started.is_some()
    }

    /// Returns true before the frame's first compose.
    pub(crate) fn never_composed(&self) -> bool {
        self.rounds == 0
    }

    /// Returns true while a framebuffer has not reached the client.
    pub(crate) fn compose_unfinished(&self) -> bool {
        self.on_way.iter().any(|(_, f)| !f.arrived())
    }

    /// AdditiveCompose at `now`: every device's framebuffer sets off for the client. Composing
    /// again after a fault, only those with contributions since (`holds_any`) and not on their
    /// way already do. Returns the devices whose framebuffer was summed into the image at once
    /// (those on the client's memory).
    pub(crate) fn start_compose(
        &mut self,
        now: SimTime,
        dcg: &Dcg,
        holds_any: impl Fn(usize) -> bool,
    ) -> Vec<usize> {
        self.compose_started = Some(now);
        self.rounds += 1;
        self.on_way.retain(|(_, f)| !f.arrived());
        let bytes = self.film_bytes();
        let mut composed = Vec::new();
        for device in dcg.live_devices() {
            let d = device.id.0 as usize;
            if self.rounds > 1
                && (self.on_way.iter().any(|(f, _)| *f == device.id) || !holds_any(d))
            {
                continue;
            }
            if device.memory == dcg.client {
                self.image.add_film(&self.films[d]);
                composed.push(d);
            } else {
                let (path, _) = dcg
                    .fastest_path(&[device.memory], dcg.client, bytes)
                    .expect("memories are connected");
                self.on_way.push((
                    device.id,
                    FilmTransfer {
                        path,
                        hop: 0,
                        in_flight: false,
                    },
                ));
            }
        }
        composed
    }

    /// Returns the number of framebuffer transfers (on their way or arrived).
    pub(crate) fn film_transfers(&self) -> usize {
        self.on_way.len()
    }

    /// Returns the device and the channel of framebuffer transfer `f`'s next hop, unless one is
    /// on its channel or it has arrived.
    pub(crate) fn film_hop(&self, f: usize) -> Option<(DeviceId, ChannelId)> {
        let (device, film) = &self.on_way[f];
        (!film.in_flight && !film.arrived()).then(|| (*device, film.path[film.hop]))
    }

    /// Returns the bytes a framebuffer moves, as it weighs on the wire.
    pub(crate) fn film_bytes(&self) -> u64 {
        self.image.wire_bytes() * self.wire
    }

    /// The next hop of framebuffer transfer `f` left.
    pub(crate) fn film_left(&mut self, f: usize) {
        self.on_way[f].1.in_flight = true;
    }

    /// Lands a hop of `device`'s framebuffer; at the client it is summed into the image.
    /// Returns whether it was, or `None` for a framebuffer lost with its device on the way.
    pub(crate) fn land_film_hop(&mut self, device: DeviceId) -> Option<bool> {
        let f = self.on_way.iter().position(|(d, _)| *d == device)?;
        let film = &mut self.on_way[f].1;
        film.in_flight = false;
        film.hop += 1;
        if !film.arrived() {
            return Some(false);
        }
        self.image.add_film(&self.films[device.0 as usize]);
        Some(true)
    }

    /// After a loss during the compose: the lost devices' framebuffers not yet at the client
    /// are lost with them. Returns how many of their hops were in flight (they land for
    /// nothing).
    pub(crate) fn lose_films(&mut self, lost: &[DeviceId]) -> usize {
        let in_flight = self
            .on_way
            .iter()
            .filter(|(d, f)| lost.contains(d) && f.in_flight)
            .count();
        self.on_way
            .retain(|(d, f)| !lost.contains(d) || f.arrived());
        in_flight
    }

    /// The frame goes on after a fault: it is composed again once the paths traced again are
    /// done.
    pub(crate) fn compose_again(&mut self) {
        self.compose_started = None;
    }

    /// Returns what the frame made, ended at `now`.
    pub(crate) fn finish(self, now: SimTime) -> Made<W> {
        Made {
            compose_s: self.compose_started.map_or(0.0, |t| (now - t).secs()),
            film: self.image,
            stats: self.stats,
            passes: self.passes,
        }
    }
}
