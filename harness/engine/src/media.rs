//! The media: what moves one hop at a time (a disk, a link, a NIC), shared by the channels
//! that cross it. Each medium knows when its last hop ends as modelled, and which hop it moves
//! for the backend now, if it was handed one.

use schedulers::dcg::{ChannelId, Dcg, MediumId};
use schedulers::{BlockId, Residency, SimTime};

use crate::events::Event;

/// When each medium's last hop ends as modelled, and the hops handed to the backend that have
/// not landed.
pub(crate) struct Media {
    /// When each medium's last hop ends as modelled. In virtual time it never moves earlier:
    /// a hop starts only on a medium that is free, and ends no earlier than it starts.
    busy_until: Vec<SimTime>,
    /// The hop each medium moves for the backend now, if any.
    moving: Vec<Option<Moving>>,
}

/// A block's hop handed to the backend: its end is not known until it lands.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Moving {
    /// The channel it crosses.
    pub(crate) channel: ChannelId,
    /// The block.
    pub(crate) block: BlockId,
    /// Whether its source copy is pinned until it lands.
    pub(crate) pinned: bool,
    /// The event its landing raises.
    pub(crate) event: Event,
    /// For a job's hop: the device, and the seconds it had spent running jobs when the hop
    /// left (what it computes meanwhile hides the hop).
    pub(crate) busy_before: Option<(usize, f64)>,
}

impl Media {
    /// Returns `media` free media.
    pub(crate) fn new(media: usize) -> Self {
        Self {
            busy_until: vec![SimTime::ZERO; media],
            moving: (0..media).map(|_| None).collect(),
        }
    }

    /// Returns true while a hop occupies the medium at `now`.
    pub(crate) fn busy(&self, medium: MediumId, now: SimTime) -> bool {
        let m = medium.0 as usize;
        // A medium whose move is handed over is busy whatever the model's end says.
        self.busy_until[m] > now || self.moving[m].is_some()
    }

    /// Returns when the medium's last hop ends as modelled.
    pub(crate) fn busy_until(&self, medium: MediumId) -> SimTime {
        self.busy_until[medium.0 as usize]
    }

    /// Returns when each medium is free, `now` at the earliest.
    pub(crate) fn free_from(&self, now: SimTime) -> impl Iterator<Item = SimTime> + '_ {
        self.busy_until.iter().map(move |&t| t.max(now))
    }

    /// Occupies the medium until `end` (its end as the policies see it).
    pub(crate) fn occupy(&mut self, medium: MediumId, end: SimTime) {
        self.busy_until[medium.0 as usize] = end;
    }

    /// The medium moves `moving` for the backend until it lands.
    pub(crate) fn hand(&mut self, medium: MediumId, moving: Moving) {
        self.moving[medium.0 as usize] = Some(moving);
    }

    /// The hop the medium moved for the backend landed at `now`: the medium is free.
    pub(crate) fn land(&mut self, medium: MediumId, now: SimTime) -> Moving {
        let m = medium.0 as usize;
        let moving = self.moving[m]
            .take()
            .expect("a handed move lands on its medium");
        self.busy_until[m] = now;
        moving
    }

    /// A hop in flight is void: the medium is free from `now`.
    pub(crate) fn free(&mut self, medium: MediumId, now: SimTime) {
        let m = medium.0 as usize;
        self.busy_until[m] = self.busy_until[m].min(now);
    }

    /// Moves still out past their modelled end are shown ending now, not in the past, as a
    /// simulated run would never show them: the medium busy, the block on its way.
    pub(crate) fn hold_overdue(&mut self, now: SimTime, dcg: &Dcg, residency: &mut Residency) {
        for (m, moving) in self.moving.iter().enumerate() {
            if let Some(moving) = moving {
                let to = dcg.channel(moving.channel).to;
                self.busy_until[m] = self.busy_until[m].max(now);
                residency.postpone(to, moving.block, now);
            }
        }
    }
}
