//! Hops of planned jobs' transfers: each started when its channel and its source allow, a
//! block's hop reserving room where it lands (evicting the least recently used unpinned
//! blocks), and each landing moving the datum one memory on.

use schedulers::dcg::MediumId;
use schedulers::scheduler::block_fetch_path;
use schedulers::{BlockId, Datum, DeviceId, Fetch, JobId, MemoryId, SimTime, TransferPlan};

use crate::EngineError;
use crate::backend::{Backend, Cargo, MoveStart};
use crate::engine::Engine;
use crate::events::Event;
use crate::plans::Transfer;
use crate::workload::Workload;

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Starts every transfer hop and job that can start now, until nothing more can. Each pass
    /// tries what could start in the order of a scan of every plan's every transfer, skipping
    /// only what that scan would find unable to start (see [`Self::try_waiting_hops`]).
    pub(crate) fn advance(&mut self) -> Result<(), EngineError<W::Error>> {
        loop {
            let mut progressed = false;
            // Device by device, a ready job starts before its next job's copies (which on a
            // GPU that cannot overlap copies would otherwise hold it back); then the later
            // plans' transfers by their place in their device's list, then by device: every
            // device's next job's data before any device's later ones'.
            for d in 0..self.devices.len() {
                progressed |= self.try_start_job(d)?;
                if !self.devices[d].plan.is_empty() && self.may_fetch(d, 0) {
                    progressed |= self.try_waiting_hops(d, 0)?;
                }
            }
            let deepest = self.devices.iter().map(|d| d.plan.len()).max().unwrap_or(0);
            for p in 1..deepest {
                for d in 0..self.devices.len() {
                    if p < self.devices[d].plan.len() && self.may_fetch(d, p) {
                        progressed |= self.try_waiting_hops(d, p)?;
                    }
                }
            }
            for d in 0..self.devices.len() {
                progressed |= self.try_prefetch_hops(d)?;
            }
            for f in 0..self.compose.films.len() {
                progressed |= self.try_film_hop(f)?;
            }
            if !progressed {
                break;
            }
        }
        for d in &mut self.devices {
            if d.running.is_none() && !d.plan.is_empty() && d.waiting_since.is_none() {
                d.waiting_since = Some(self.now);
            }
        }
        Ok(())
    }

    /// Returns true when plan `p` of device `d` may move its data now: always when the
    /// device fetches ahead; on demand, only its next job, once it runs nothing.
    fn may_fetch(&self, d: usize, p: usize) -> bool {
        let rt = &self.devices[d];
        match rt.fetch {
            Fetch::Ahead => true,
            Fetch::OnDemand => p == 0 && rt.running.is_none(),
        }
    }

    /// Returns true when a transfer of plan `p` on device `d` that leaves now leaves ahead of
    /// its job: the job is not the device's next, or the device runs another.
    fn leaves_ahead(&self, d: usize, p: usize) -> bool {
        p > 0 || self.devices[d].running.is_some()
    }

    /// Tries [`Self::try_hop`], in order, on each transfer of planned job `p` on device `d`
    /// that may have a hop to start, except where it would do nothing: transfers not in the
    /// plan's waiting list (on a channel or arrived), ray chunks whose hop's medium is busy
    /// (their channel is not ready), and every transfer while the plan is blocked (each is such
    /// a chunk). Drops from the list the transfers that now wait for no hop, and notes the
    /// medium of each chunk's hop that could not start and until when the plan is blocked.
    fn try_waiting_hops(&mut self, d: usize, p: usize) -> Result<bool, EngineError<W::Error>> {
        if self.devices[d].plan[p].blocked_until > self.now {
            return Ok(false);
        }
        let mut progressed = false;
        let mut i = 0;
        while let Some(next) = self.next_to_try(d, p, i) {
            i = next;
            let waiting = self.devices[d].plan[p].waiting[i];
            progressed |= self.try_hop(d, p, waiting.transfer)?;
            let transfer = &self.devices[d].plan[p].transfers[waiting.transfer];
            if transfer.waits() {
                let medium = self.chunk_hop_medium(transfer);
                self.devices[d].plan[p].waiting[i].medium = medium;
                i += 1;
            } else {
                self.devices[d].plan[p].waiting.remove(i);
            }
        }
        self.devices[d].plan[p].blocked_until = self.blocked_until(d, p);
        Ok(progressed)
    }

    /// Returns until when no waiting transfer of plan `p` on device `d` can start a hop as
    /// far as its noted media tell: the earliest end of theirs, `SimTime::ZERO` if a transfer
    /// has none noted, and `SimTime::NEVER` if none waits. Live, a medium's end can move
    /// earlier (a move lands before its modelled end): nothing is known (`SimTime::ZERO`).
    fn blocked_until(&self, d: usize, p: usize) -> SimTime {
        if self.backend.wall_clock() {
            return SimTime::ZERO;
        }
        self.devices[d].plan[p]
            .waiting
            .iter()
            .map(|w| {
                w.medium
                    .map_or(SimTime::ZERO, |m| self.media.busy_until[m.0 as usize])
            })
            .min()
            .unwrap_or(SimTime::NEVER)
    }

    /// Returns the medium of a ray chunk's next hop; `None` for a block, whose hop can
    /// complete without its medium (the block is found where the hop leads).
    fn chunk_hop_medium(&self, transfer: &Transfer) -> Option<MediumId> {
        match transfer.plan.datum {
            Datum::RayChunk(_) => Some(
                self.platform
                    .dcg
                    .channel(transfer.plan.path[transfer.hop])
                    .medium,
            ),
            Datum::Block(_) => None,
        }
    }

    /// Returns the position, from `from` on, of the next entry of the waiting list of plan `p`
    /// on device `d` that is not a ray chunk whose hop's medium is busy.
    fn next_to_try(&self, d: usize, p: usize, from: usize) -> Option<usize> {
        self.devices[d].plan[p].waiting[from..]
            .iter()
            .position(|w| !w.medium.is_some_and(|m| self.medium_busy(m)))
            .map(|i| from + i)
    }

    /// Starts the next hop of transfer `t` of planned job `p` on device `d` if it can.
    pub(crate) fn try_hop(
        &mut self,
        d: usize,
        p: usize,
        t: usize,
    ) -> Result<bool, EngineError<W::Error>> {
        let transfer = &self.devices[d].plan[p].transfers[t];
        if !transfer.waits() {
            return Ok(false);
        }
        let channel = transfer.plan.path[transfer.hop];
        // Nothing moved yet: a block transfer that leaves now may leave ahead of its job.
        let unmoved = transfer.moved == 0;
        let datum = transfer.plan.datum;
        let (from, to) = {
            let c = self.platform.dcg.channel(channel);
            (c.from, c.to)
        };
        let job_id = self.devices[d].plan[p].job.id;
        let bytes = match datum {
            Datum::Block(b) => {
                let end = self
                    .platform
                    .dcg
                    .channel(*transfer.plan.path.last().expect("a hop is left"))
                    .to;
                if end != to && self.residency.holds_or_awaits(end, b) {
                    // The block reached (or is on its way to) the device's memory by another
                    // transfer: the rest of this one is moot once it is there.
                    if self.residency.holds(end, b) {
                        self.skip_to_arrival(d, p, t, end, b);
                        self.settle_ahead(d, p, t, false);
                        return Ok(true);
                    }
                    return Ok(false);
                }
                if self.residency.holds(to, b) {
                    // Another transfer brought it meanwhile: this hop is done without moving.
                    self.finish_block_hop(d, p, t, from, to, b);
                    self.settle_ahead(d, p, t, false);
                    return Ok(true);
                }
                if !self.residency.holds(from, b) {
                    // The copy a head's transfer would start from is not there nor on its way
                    // (evicted, or the plan that was to bring it did not): fetch it from where
                    // the block is now.
                    if self.devices[d].plan[p].promoted
                        && self.residency.arriving(from, b).is_none()
                    {
                        self.reroute(d, p, t, b);
                        return Ok(true);
                    }
                    return Ok(false);
                }
                if self.residency.arriving(to, b).is_some() || !self.channel_ready(channel) {
                    return Ok(false);
                }
                let arrival = self.now.after(
                    self.platform
                        .dcg
                        .channel(channel)
                        .transfer_time(self.residency.block_bytes(b)),
                );
                // A device's next job may take the room later plans hold; a later plan
                // evicts only what no plan holds, and waits when there is no such room.
                let reserved = if self.devices[d].plan[p].promoted {
                    self.residency.reserve_yielding(to, b, arrival)
                } else {
                    self.residency.reserve(to, b, arrival)
                };
                match reserved {
                    Ok(evicted) => self.note_evicted(to, &evicted),
                    Err(_) => return Ok(false),
                }
                if unmoved && self.leaves_ahead(d, p) {
                    self.devices[d].plan[p].transfers[t].ahead = true;
                    self.prefetches.issue_ahead();
                }
                self.residency.block_bytes(b)
            }
            Datum::RayChunk(id) => {
                if !self.channel_ready(channel) {
                    return Ok(false);
                }
                let chunk = self.devices[d].plan[p]
                    .job
                    .chunks
                    .iter()
                    .find(|c| c.id == id)
                    .expect("validated");
                if chunk.memory != from {
                    return Ok(false);
                }
                chunk.bytes()
            }
        };
        let event = Event::TransferHop {
            device: DeviceId(d as u32),
            job: job_id,
            transfer: t,
            epoch: self.epoch,
        };
        let start = match datum {
            Datum::Block(b) => self.occupy(
                channel,
                bytes,
                Cargo::Block(b),
                event,
                || format!("block b{}", b.0),
                "block",
            ),
            Datum::RayChunk(_) => self.occupy(
                channel,
                bytes,
                Cargo::Rays,
                event,
                || format!("rays of job {}", job_id.0),
                "rays",
            ),
        }?;
        // A hop handed to the backend is measured when it lands.
        if start == MoveStart::Modelled {
            let seconds = self.platform.dcg.channel(channel).transfer_time(bytes);
            self.metrics.job_transfer_s += seconds;
            // The part of the hop during which the device that needs it computes.
            if let Some(running) = &self.devices[d].running {
                self.metrics.hidden_transfer_s += seconds.min((running.end - self.now).secs());
            }
        }
        let transfer = &mut self.devices[d].plan[p].transfers[t];
        transfer.in_flight = true;
        transfer.moved += bytes;
        Ok(true)
    }

    /// Settles a planned job's block transfer that left ahead of its job and is now done
    /// (`landed`: its own last hop brought the block; otherwise another transfer did).
    fn settle_ahead(&mut self, d: usize, p: usize, t: usize, landed: bool) {
        let transfer = &self.devices[d].plan[p].transfers[t];
        if !transfer.ahead || !transfer.arrived() {
            return;
        }
        let Datum::Block(block) = transfer.plan.datum else {
            return;
        };
        let moved = transfer.moved;
        if landed {
            let memory = self.platform.dcg.devices[d].memory;
            self.prefetches.arrived(memory, block, moved);
        } else {
            self.prefetches.dropped(moved);
        }
    }

    /// Completes block transfer `t` of plan `p` on device `d` without moving: the block is
    /// already on `end`, the device's memory. The pins it held on the way are released, and a
    /// head pins the block where it is.
    fn skip_to_arrival(&mut self, d: usize, p: usize, t: usize, end: MemoryId, block: BlockId) {
        let planned = &mut self.devices[d].plan[p];
        let mut kept = Vec::new();
        for pin in std::mem::take(&mut planned.pins) {
            if pin.1 == block && pin.0 != end {
                self.residency.unpin(pin.0, pin.1);
            } else {
                kept.push(pin);
            }
        }
        planned.pins = kept;
        if planned.promoted && !planned.pins.contains(&(end, block)) {
            self.residency.pin(end, block);
            planned.pins.push((end, block));
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop = transfer.plan.path.len();
        self.settle_hold(d, p);
    }

    /// Replaces transfer `t` of plan `p` on device `d` by the statically fastest path from the
    /// block's holders now.
    fn reroute(&mut self, d: usize, p: usize, t: usize, block: BlockId) {
        let target = self.platform.dcg.devices[d].memory;
        let path = block_fetch_path(&self.platform.dcg, &self.residency, block, target);
        let transfer = &mut self.devices[d].plan[p].transfers[t];
        self.prefetches.abandoned(transfer);
        *transfer = Transfer::new(TransferPlan {
            datum: transfer.plan.datum,
            path,
        });
    }

    /// Completes a block hop: the block is on `to`, pinned for the next hop or for the job if
    /// the plan is its device's head; the pin on `from` this plan held is released.
    fn finish_block_hop(
        &mut self,
        d: usize,
        p: usize,
        t: usize,
        from: MemoryId,
        to: MemoryId,
        block: BlockId,
    ) {
        let planned = &mut self.devices[d].plan[p];
        if planned.promoted {
            self.residency.pin(to, block);
            planned.pins.push((to, block));
        }
        if let Some(i) = planned.pins.iter().position(|&pin| pin == (from, block)) {
            planned.pins.remove(i);
            self.residency.unpin(from, block);
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop += 1;
        self.settle_hold(d, p);
    }

    /// Lands a hop of transfer `transfer` of planned job `job` on device `d`.
    pub(crate) fn land_transfer_hop(&mut self, d: usize, job: JobId, transfer: usize) {
        let p = self.devices[d]
            .plan
            .iter()
            .position(|pl| pl.job.id == job)
            .expect("started plans stay");
        let tr = &mut self.devices[d].plan[p].transfers[transfer];
        tr.in_flight = false;
        let channel = tr.plan.path[tr.hop];
        let (from, to) = {
            let c = self.platform.dcg.channel(channel);
            (c.from, c.to)
        };
        match tr.plan.datum {
            Datum::Block(b) => {
                self.residency.land(to, b);
                self.finish_block_hop(d, p, transfer, from, to, b);
                self.settle_ahead(d, p, transfer, true);
            }
            Datum::RayChunk(id) => {
                tr.hop += 1;
                let chunk = self.devices[d].plan[p]
                    .job
                    .chunks
                    .iter_mut()
                    .find(|c| c.id == id)
                    .expect("validated");
                chunk.memory = to;
            }
        }
        let planned = &mut self.devices[d].plan[p];
        if planned.transfers[transfer].waits() {
            planned.wait(transfer);
        }
    }
}
