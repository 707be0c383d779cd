//! Exact recovery after a fault. Every path's rays and contributions are a function of the
//! path alone (counter-based random numbers, a fixed-point framebuffer), so what a fault loses
//! can be made again and added once: the engine keeps, per device, which contributions its
//! framebuffer holds; a fault turns what the lost memories held (framebuffers, rays, a running
//! job's output) into needs of their paths; those paths are traced again from their camera
//! rays, and of what they make only what is needed is kept. A traced-again ray that is the one
//! a fault lost becomes an ordinary ray; one that leads to nothing needed is dropped.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::jobs::Rays;
use crate::queue::RayQueue;
use crate::workload::{GivenUp, JobOutput, PathPlace, Workload};

/// What recovery did in a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecoveryCounts {
    /// Fault steps applied (a slowdown counts twice: its start and its end).
    pub faults: u64,
    /// Devices lost.
    pub devices_lost: u64,
    /// Radiance rays lost (in lost memories, or taken by a job a lost device ran).
    pub radiance_lost: u64,
    /// Shadow rays lost, likewise.
    pub shadow_lost: u64,
    /// Contributions lost: in lost framebuffers, or made by a job a lost device ran.
    pub deposits_lost: u64,
    /// Paths traced again from their camera rays (a path traced again after two faults counts
    /// twice).
    pub paths_retraced: u64,
    /// Traced-again rays that were the ones a fault lost, and went on as ordinary rays.
    pub rays_recovered: u64,
    /// Contributions made again and added.
    pub deposits_recovered: u64,
    /// Traced-again radiance rays dropped: nothing lost lay on their way.
    pub radiance_dropped: u64,
    /// Traced-again shadow rays dropped, likewise.
    pub shadow_dropped: u64,
    /// Jobs the engine gave to another device in place of the policy: the device that was to
    /// run each had no room for its block that kept last copies would ever leave.
    pub jobs_reassigned: u64,
}

impl RecoveryCounts {
    /// Returns the rays created that will never finish: lost, or dropped.
    pub fn given_up(&self) -> GivenUp {
        GivenUp {
            radiance: self.radiance_lost + self.radiance_dropped,
            shadow: self.shadow_lost + self.shadow_dropped,
        }
    }
}

/// What a path still needs made again: contributions by slot (`2 * depth`, plus one for a
/// shadow ray's), and the rays by depth that a fault lost.
#[derive(Clone, Copy, Debug, Default)]
struct Need {
    deposits: u128,
    rays: u64,
    shadows: u64,
}

impl Need {
    fn is_empty(&self) -> bool {
        self.deposits == 0 && self.rays == 0 && self.shadows == 0
    }

    /// Returns true when something needed lies at or past a radiance ray at `depth`: its own
    /// contributions and its shadow ray's, and every later ray.
    fn beyond(&self, depth: u32) -> bool {
        self.deposits >> (2 * depth) != 0
            || self.shadows >> depth != 0
            || self.rays >> depth >> 1 != 0
    }
}

/// Returns the bit of a deposit's slot.
fn slot(place: PathPlace, shadow: bool) -> u128 {
    1u128 << (2 * place.depth + u32::from(shadow))
}

/// The recovery state of a run that has a fault schedule.
#[derive(Debug)]
pub(crate) struct Recovery {
    /// Paths of the workload.
    paths: usize,
    /// Whether the devices' ledgers are kept.
    keep_ledgers: bool,
    /// Per device: per path, the slots of the contributions its framebuffer holds (empty until
    /// its first).
    ledgers: Vec<Vec<u128>>,
    /// What paths still need made again.
    needs: BTreeMap<u64, Need>,
    /// Paths a fault touched since the last replay.
    touched: BTreeSet<u64>,
    /// True once a fault has lost something: traced-again rays may be about.
    active: bool,
    /// What it did.
    counts: RecoveryCounts,
}

impl Recovery {
    /// Returns the state of a run of `paths` paths on `devices` devices, nothing lost; with
    /// `ledgers`, the devices' framebuffers are accounted for (a schedule that loses nothing
    /// needs no ledger).
    pub(crate) fn new(paths: u64, devices: usize, ledgers: bool) -> Self {
        Self {
            paths: paths as usize,
            keep_ledgers: ledgers,
            ledgers: vec![Vec::new(); devices],
            needs: BTreeMap::new(),
            touched: BTreeSet::new(),
            active: false,
            counts: RecoveryCounts::default(),
        }
    }

    /// Filters a job's output before it is delivered to `device` (the client: `None`): a
    /// traced-again contribution is kept only where it is needed, and every one kept on a
    /// device is entered in its ledger; a traced-again ray is kept (an ordinary ray again if a
    /// fault lost it) only when something needed lies on its way.
    pub(crate) fn filter<W: Workload>(
        &mut self,
        workload: &W,
        output: &mut JobOutput<W>,
        device: Option<usize>,
    ) {
        let paths = self.paths;
        output.deposits.retain(|deposit| {
            let (place, shadow) = workload.deposit_place(deposit);
            let bit = slot(place, shadow);
            if place.replay && !self.take(place.path, |n| take_bits(&mut n.deposits, bit)) {
                return false;
            }
            self.counts.deposits_recovered += u64::from(place.replay);
            if let Some(d) = device.filter(|_| self.keep_ledgers) {
                let ledger = &mut self.ledgers[d];
                if ledger.is_empty() {
                    ledger.resize(paths, 0);
                }
                ledger[place.path as usize] |= bit;
            }
            true
        });
        if !self.active {
            return;
        }
        for queue in &mut output.rays {
            queue.retain_mut(|ray| {
                let place = workload.ray_place(ray);
                if !place.replay {
                    return true;
                }
                if self.take(place.path, |n| take_bits(&mut n.rays, 1 << place.depth)) {
                    W::keep_ray(ray);
                    self.counts.rays_recovered += 1;
                    return true;
                }
                let kept = self
                    .needs
                    .get(&place.path)
                    .is_some_and(|n| n.beyond(place.depth));
                self.counts.radiance_dropped += u64::from(!kept);
                kept
            });
        }
        for queue in &mut output.shadows {
            queue.retain_mut(|ray| {
                let place = workload.shadow_place(ray);
                if !place.replay {
                    return true;
                }
                if self.take(place.path, |n| take_bits(&mut n.shadows, 1 << place.depth)) {
                    W::keep_shadow(ray);
                    self.counts.rays_recovered += 1;
                    return true;
                }
                // Kept while the contribution it may make is needed.
                let bit = slot(place, true);
                let kept = self
                    .needs
                    .get(&place.path)
                    .is_some_and(|n| n.deposits & bit != 0);
                self.counts.shadow_dropped += u64::from(!kept);
                kept
            });
        }
    }

    /// Counts a fault step applied, and the devices it lost.
    pub(crate) fn count_step(&mut self, devices_lost: usize) {
        self.counts.faults += 1;
        self.counts.devices_lost += devices_lost as u64;
    }

    /// The engine gave a job to another device in place of the policy.
    pub(crate) fn count_reassigned(&mut self) {
        self.counts.jobs_reassigned += 1;
    }

    /// Returns what recovery did so far.
    pub(crate) fn counts(&self) -> RecoveryCounts {
        self.counts
    }

    /// Applies `take` to a path's need, if it has one; forgets the need once it is met.
    /// Returns what `take` did.
    fn take(&mut self, path: u64, take: impl FnOnce(&mut Need) -> bool) -> bool {
        let Some(need) = self.needs.get_mut(&path) else {
            return false;
        };
        let took = take(need);
        if need.is_empty() {
            self.needs.remove(&path);
        }
        took
    }

    /// A device's framebuffer is lost: every contribution its ledger names is needed again.
    pub(crate) fn lose_film(&mut self, device: usize) {
        let ledger = std::mem::take(&mut self.ledgers[device]);
        for (path, &bits) in ledger.iter().enumerate().filter(|(_, b)| **b != 0) {
            self.counts.deposits_lost += u64::from(bits.count_ones());
            self.need(path as u64).deposits |= bits;
        }
    }

    /// A device's framebuffer reached the client: its contributions are safe there.
    pub(crate) fn film_composed(&mut self, device: usize) {
        self.ledgers[device].clear();
    }

    /// Returns true when a device's framebuffer holds a contribution its ledger names.
    pub(crate) fn film_holds_any(&self, device: usize) -> bool {
        self.ledgers[device].iter().any(|&b| b != 0)
    }

    /// The output of a job a lost device ran is lost: its contributions and rays are needed.
    /// The job's rays (`rays` of them, of the job's kind) count as lost.
    pub(crate) fn lose_output<W: Workload>(
        &mut self,
        workload: &W,
        output: &JobOutput<W>,
        radiance: bool,
        rays: u64,
    ) {
        if radiance {
            self.counts.radiance_lost += rays;
        } else {
            self.counts.shadow_lost += rays;
        }
        for deposit in &output.deposits {
            let (place, shadow) = workload.deposit_place(deposit);
            self.lose(place, |n| n.deposits |= slot(place, shadow));
            self.counts.deposits_lost += u64::from(!place.replay);
        }
        for queue in &output.rays {
            self.lose_queue(queue, |r| workload.ray_place(r), |n, d| n.rays |= 1 << d);
        }
        for queue in &output.shadows {
            self.lose_queue(
                queue,
                |r| workload.shadow_place(r),
                |n, d| n.shadows |= 1 << d,
            );
        }
    }

    /// Rays waiting on a lost memory are lost: each is needed again.
    pub(crate) fn lose_rays<W: Workload>(&mut self, workload: &W, rays: &Rays<W>) {
        match rays {
            Rays::Radiance(q) => {
                self.counts.radiance_lost += q.len() as u64;
                self.lose_queue(q, |r| workload.ray_place(r), |n, d| n.rays |= 1 << d);
            }
            Rays::Shadow(q) => {
                self.counts.shadow_lost += q.len() as u64;
                self.lose_queue(q, |r| workload.shadow_place(r), |n, d| n.shadows |= 1 << d);
            }
        }
    }

    fn lose_queue<T>(
        &mut self,
        queue: &RayQueue<T>,
        place: impl Fn(&T) -> PathPlace,
        mark: impl Fn(&mut Need, u32),
    ) {
        for ray in queue.iter() {
            let place = place(ray);
            self.lose(place, |n| mark(n, place.depth));
        }
    }

    /// Something of a path at `place` is lost. An ordinary ray or contribution becomes a need
    /// (`mark`); a traced-again one leaves the path's needs as they are (they were not met).
    /// Either way the path is traced again if it needs anything.
    fn lose(&mut self, place: PathPlace, mark: impl FnOnce(&mut Need)) {
        if !place.replay {
            mark(self.need(place.path));
        }
        if self.needs.contains_key(&place.path) {
            self.touched.insert(place.path);
        }
    }

    fn need(&mut self, path: u64) -> &mut Need {
        self.touched.insert(path);
        self.needs.entry(path).or_default()
    }

    /// Returns the paths to trace again for what the faults so far lost, ascending, and
    /// counts them; traced-again rays are about from now on.
    pub(crate) fn take_replays(&mut self) -> Vec<u64> {
        self.active = true;
        let paths: Vec<u64> = std::mem::take(&mut self.touched)
            .into_iter()
            .filter(|p| self.needs.contains_key(p))
            .collect();
        self.counts.paths_retraced += paths.len() as u64;
        paths
    }
}

/// Clears `bit` in `bits` if it is set; returns whether it was.
fn take_bits<B>(bits: &mut B, bit: B) -> bool
where
    B: Copy + PartialEq + Default + std::ops::BitAnd<Output = B> + std::ops::BitAndAssign,
    B: std::ops::Not<Output = B>,
{
    let set = *bits & bit != B::default();
    *bits &= !bit;
    set
}
