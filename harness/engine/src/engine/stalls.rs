//! The loop's ways out of a wait that no event ends, tried only when no event is pending and
//! work is left (so nothing a run that finishes without them computes changes): a head's block
//! waiting in transit (`devices/transit.rs` says why that is the only wait of pins on each
//! other), and a head waiting for room that last copies fill.
//!
//! A fault that loses every disk copy of a block keeps its last copy pinned where it is for
//! the rest of the frame (`faults.rs`). On a small memory (a GPU's of one block) that copy can
//! take the room a head planned on that memory's device needs for its own block, and nothing
//! will ever free it. The way out moves the last copy one hop on, to a memory next to it that
//! has room for it (a main memory first, then the largest): it is kept there once it lands,
//! and the copy it left gives way to the head's load as any unpinned block does.

use schedulers::dcg::MemoryKind;
use schedulers::{BlockId, MemoryId};

use super::Engine;
use crate::EngineError;
use crate::backend::{Backend, Cargo};
use crate::devices::Leaving;
use crate::events::Event;
use crate::workload::Workload;

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Called when no event is pending and work is left: starts the next hop of the first
    /// head whose block waits in transit, taking the room from the copies in transit where it
    /// leads; failing that, moves a last copy out of the room a head waits for. Returns true
    /// if something started (the run goes on), false if nothing could (the run has stalled).
    pub(super) fn break_wait(&mut self) -> Result<bool, EngineError<W::Error>> {
        let dcg = &self.platform.dcg;
        if let Some(waiting) = self.devices.first_in_transit(dcg) {
            self.devices
                .release_transit(&waiting, dcg, &mut self.residency);
            if self.try_hop(waiting.device, 0, waiting.transfer)? {
                return Ok(true);
            }
        }
        self.move_last_copy_out()
    }

    /// Starts the hop of the first last copy that fills the room a head waits for (in device
    /// order) to a memory next to it that can take it; returns false if there is none.
    fn move_last_copy_out(&mut self) -> Result<bool, EngineError<W::Error>> {
        let Some(faults) = &self.faults else {
            return Ok(false);
        };
        let dcg = &self.platform.dcg;
        let kept: Vec<(MemoryId, BlockId)> = self
            .devices
            .awaited_rooms(dcg)
            .into_iter()
            .flat_map(|(memory, needed)| {
                let others = faults.last_copies_on(memory).into_iter();
                others
                    .filter(move |&b| b != needed)
                    .map(move |b| (memory, b))
            })
            .collect();
        let Some((from, block, leaving)) = kept.into_iter().find_map(|(from, block)| {
            let leaving = self.leaving_for(from, block)?;
            Some((from, block, leaving))
        }) else {
            return Ok(false);
        };
        let to = leaving.evicted.as_ref().expect("a block's hop reserves").0;
        self.faults
            .as_mut()
            .expect("a run with last copies has faults")
            .move_last_copy(from, to, block);
        self.leave(leaving)?;
        Ok(true)
    }

    /// Reserves room for `block`, kept on `from`, on the memory next to it that takes it
    /// first (a main memory before others, then the largest; a disk or a lost memory never),
    /// and returns its hop there; `None` if no neighbour has room.
    fn leaving_for(&mut self, from: MemoryId, block: BlockId) -> Option<Leaving> {
        let dcg = &self.platform.dcg;
        let mut channels: Vec<_> = dcg
            .outgoing(from)
            .iter()
            .map(|&c| dcg.channel(c))
            .filter(|c| {
                let to = dcg.memory(c.to);
                to.kind != MemoryKind::Disk
                    && !dcg.channel_lost(c.id)
                    && !dcg.memory_lost(c.to)
                    && !self.residency.holds_or_awaits(c.to, block)
            })
            .collect();
        channels.sort_by_key(|c| {
            let to = dcg.memory(c.to);
            (to.kind != MemoryKind::Main, std::cmp::Reverse(to.capacity))
        });
        let bytes = self.residency.block_bytes(block);
        channels.into_iter().find_map(|c| {
            let arrival = self.now.after(c.transfer_time(bytes));
            let evicted = self.residency.reserve(c.to, block, arrival).ok()?;
            Some(Leaving {
                channel: c.id,
                bytes,
                cargo: Cargo::Block(block),
                event: Event::LastCopyHop(block),
                evicted: Some((c.to, evicted)),
            })
        })
    }
}
