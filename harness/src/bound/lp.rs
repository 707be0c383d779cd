//! The data bound: a linear program whose optimum no schedule of the frame's work beats.
//!
//! # Why any schedule is a solution
//!
//! Take any schedule of the frame, ending at `F`. Let `f[d][b]` be the share of block `b`'s
//! work device `d` did, and `x[G][b]` the number of times `b` crossed a channel of group `G`
//! (the channels into one memory of one kind: a node's disk read, a GPU's host-to-device
//! link, the LAN links into one main memory). These values, with `T = F`, satisfy every
//! constraint below, so the program's least `T` is at most `F`. Each constraint holds because:
//!
//! - **Shares**: `sum_d f[d][b] = 1` for every used block (one with a job): its work was done.
//! - **Devices**: `sum_b f[d][b] * W[d][b] <= T`, `W[d][b]` the seconds `d` alone takes for
//!   `b`'s work at its kernel cost (setup left out): a device runs one job at a time within the
//!   frame. On a GPU that cannot overlap copies with kernels, its copies also take its time
//!   (the engine's dummy job): the left side adds `sum_b x[G][b] * t[G][b]` over each group `G`
//!   whose every channel blocks it, `t[G][b]` the least seconds a transfer of `b` over one of
//!   `G`'s channels holds its medium (latency plus bytes over bandwidth, as the engine charges).
//! - **Cuts**: for a set `S` of memories none of which holds `b` when the frame starts, and the
//!   devices computing on a memory of `S`: `sum_{G into S} x[G][b] >= sum_{d on S} f[d][b]`,
//!   over the groups that end in `S` and have a channel from outside it. If such a device did
//!   any of `b`'s work, `b` was on its memory, so it entered `S` at least once over one of
//!   those channels: the left side is at least 1, and the right at most 1. The sets: each
//!   memory a device computes on (a GPU must receive `b` over its host-to-device link), each
//!   node's memories (a node computing on `b` reads it off its disk or receives it over the
//!   LAN), and every memory (`b` is read off some disk at least once). A cut another implies
//!   (no fewer devices over no more groups) is left out.
//! - **Media**: channels on one medium move one thing at a time, each transfer holding it for
//!   its latency plus bytes over bandwidth. For a class of groups that share media (each
//!   group's media, joined while they overlap): `sum_{G in class} sum_b x[G][b] * t[G][b]
//!   <= m * T`, `m` the class's media; and for one group of a class of several, the same sum
//!   over the group alone against its own media. A disk, a GPU's link: one group on one
//!   medium, exactly the medium's time. The LAN (each sending node's NIC one medium, shared
//!   by its links to every other node): the links into one node, against the media of the
//!   senders; every link, against every NIC. With equal links these two are all a split of
//!   each receiver's transfers over the senders needs (Hall's condition on the receivers and
//!   NICs: one receiver can use the other nodes' NICs, two or more every NIC), so counting
//!   per receiver rather than per link loses nothing.
//!
//! It is a relaxation: a device doing a sliver of `b`'s work pays only that sliver of `b`'s
//! bytes, where a schedule moves the whole block. Minimising `T` gives the bound.

use std::collections::{BTreeMap, BTreeSet};

use good_lp::variable::UnsolvedProblem;
use good_lp::{
    Constraint, Expression, ProblemVariables, Solution, SolverModel, Variable, clarabel, microlp,
    variable,
};
use schedulers::dcg::{Channel, ChannelKind, Dcg, MediumId, MemoryId};

use super::BoundInput;

/// The channels into one memory of one kind: the program counts a block's transfers per group.
struct Group<'a> {
    /// The memory they end in.
    to: MemoryId,
    /// The channels.
    channels: Vec<&'a Channel>,
}

impl<'a> Group<'a> {
    /// Returns the channels grouped by the memory they end in and their kind.
    fn all(dcg: &'a Dcg) -> Vec<Self> {
        let mut groups = BTreeMap::<(MemoryId, ChannelKind), Vec<&Channel>>::new();
        for c in &dcg.channels {
            groups.entry((c.to, c.kind)).or_default().push(c);
        }
        groups
            .into_iter()
            .map(|((to, _), channels)| Self { to, channels })
            .collect()
    }

    /// Returns the least seconds a transfer of `bytes` over one of the channels holds its
    /// medium.
    fn seconds(&self, bytes: u64) -> f64 {
        self.channels
            .iter()
            .map(|c| c.transfer_time(bytes))
            .fold(f64::INFINITY, f64::min)
    }

    /// Returns the media the channels are on.
    fn media(&self) -> BTreeSet<MediumId> {
        self.channels.iter().map(|c| c.medium).collect()
    }
}

/// A set of memories none of which holds a block at the start: the devices computing on one
/// of them, and the groups by which the block can enter it.
struct Cut {
    /// Device indices, ascending.
    devices: Vec<usize>,
    /// Group indices, ascending.
    groups: Vec<usize>,
}

impl Cut {
    /// Returns the cut of the memories `inside` says are in it, or `None` if no device
    /// computes on them (it asks for nothing).
    fn of(dcg: &Dcg, groups: &[Group], inside: impl Fn(MemoryId) -> bool) -> Option<Self> {
        let devices: Vec<usize> = (0..dcg.devices.len())
            .filter(|&d| inside(dcg.devices[d].memory))
            .collect();
        let groups = (0..groups.len())
            .filter(|&g| inside(groups[g].to) && groups[g].channels.iter().any(|c| !inside(c.from)))
            .collect();
        (!devices.is_empty()).then_some(Self { devices, groups })
    }

    /// Returns true when `other` asks for at least as much over no more groups.
    fn implied_by(&self, other: &Self) -> bool {
        let within = |a: &[usize], b: &[usize]| a.iter().all(|i| b.binary_search(i).is_ok());
        within(&self.devices, &other.devices) && within(&other.groups, &self.groups)
    }

    /// Returns the cuts of a block held at the start by `homes`, none implied by another.
    fn of_block(dcg: &Dcg, groups: &[Group], homes: &[MemoryId]) -> Vec<Self> {
        let away = |m: MemoryId| !homes.contains(&m);
        let computed_on: BTreeSet<MemoryId> = dcg.devices.iter().map(|d| d.memory).collect();
        let nodes: BTreeSet<u32> = dcg.memories.iter().map(|m| m.node).collect();
        let cuts: Vec<Self> = computed_on
            .into_iter()
            .filter_map(|m| Self::of(dcg, groups, |x| x == m && away(x)))
            .chain(
                nodes
                    .into_iter()
                    .filter_map(|n| Self::of(dcg, groups, |x| dcg.memory(x).node == n && away(x))),
            )
            .chain(Self::of(dcg, groups, away))
            .collect();
        // Of cuts that imply each other (the same cut twice), the first stays.
        let kept: Vec<bool> = (0..cuts.len())
            .map(|i| {
                !(0..cuts.len()).any(|j| {
                    j != i
                        && cuts[i].implied_by(&cuts[j])
                        && (j < i || !cuts[j].implied_by(&cuts[i]))
                })
            })
            .collect();
        cuts.into_iter()
            .zip(kept)
            .filter_map(|(cut, kept)| kept.then_some(cut))
            .collect()
    }
}

/// Returns the classes of groups (by index) that share media, joined while they overlap,
/// each with its media.
fn media_classes(
    groups: &[Group],
    used: &BTreeSet<usize>,
) -> Vec<(Vec<usize>, BTreeSet<MediumId>)> {
    let mut classes: Vec<(Vec<usize>, BTreeSet<MediumId>)> = Vec::new();
    for &g in used {
        let mut class = (vec![g], groups[g].media());
        let (joined, apart): (Vec<_>, Vec<_>) = classes
            .into_iter()
            .partition(|(_, media)| !media.is_disjoint(&class.1));
        for (members, media) in joined {
            class.0.extend(members);
            class.1.extend(media);
        }
        class.0.sort_unstable();
        classes = apart;
        classes.push(class);
    }
    classes
}

/// A linear program of the data bound, as built for a solver.
struct Program {
    vars: ProblemVariables,
    t: Variable,
    constraints: Vec<Constraint>,
}

impl Program {
    /// Returns the least `T` `solver` finds, or its error.
    fn solve<S: SolverModel>(self, solver: impl FnMut(UnsolvedProblem) -> S) -> Result<f64, String>
    where
        S::Error: std::fmt::Display,
    {
        let t = self.t;
        self.vars
            .minimise(t)
            .using(solver)
            .with_all(self.constraints)
            .solve()
            .map(|solution| solution.value(t))
            .map_err(|e| e.to_string())
    }
}

impl BoundInput<'_> {
    /// Returns the data bound: the least frame time of the program the module describes
    /// (0 without work), or why it could not be computed. The program goes to microlp's
    /// simplex first; a program it cannot solve (a singular basis on a degenerate program)
    /// goes to clarabel's interior point, whose optimum is within its tolerance (1e-8) of the
    /// exact one. Fails, saying why, only when both do.
    pub fn data_bound(&self) -> Result<f64, String> {
        let used = self.used();
        if used.is_empty() {
            return Ok(0.0);
        }
        if let Some(b) = used.iter().find(|&&b| self.homes[b].is_empty()) {
            return Err(format!("block {b} has work but no disk holds it"));
        }
        // The interior point stops within an absolute gap: seconds in units of the compute
        // and I/O bound make that gap relative.
        let unit = self.compute_bound().max(self.io_bound());
        let unit = if unit > 0.0 { unit } else { 1.0 };
        self.solve_with(microlp, 1.0).or_else(|simplex| {
            self.solve_with(clarabel, unit)
                .map_err(|interior| format!("microlp: {simplex}; clarabel: {interior}"))
        })
    }

    /// Returns the ids of the blocks a job ran on.
    fn used(&self) -> Vec<usize> {
        (0..self.work.len())
            .filter(|&b| self.work[b].used())
            .collect()
    }

    /// Returns the least `T` of the program that `solver` finds, its times in units of
    /// `unit` seconds (exactly the seconds with a unit of 1).
    pub(super) fn solve_with<S: SolverModel>(
        &self,
        solver: impl FnMut(UnsolvedProblem) -> S,
        unit: f64,
    ) -> Result<f64, String>
    where
        S::Error: std::fmt::Display,
    {
        self.program(unit).solve(solver).map(|t| t * unit)
    }

    /// Returns the program of the used blocks, its times in units of `unit` seconds.
    fn program(&self, unit: f64) -> Program {
        let used = self.used();
        let dcg = &self.instance.dcg;
        let groups = Group::all(dcg);
        let cuts: Vec<Vec<Cut>> = used
            .iter()
            .map(|&b| Cut::of_block(dcg, &groups, &self.homes[b]))
            .collect();
        let mut vars = ProblemVariables::new();
        let t = vars.add(variable().min(0.0));
        // f[d][k]: the share of used block k's work device d does.
        let f: Vec<Vec<Variable>> = dcg
            .devices
            .iter()
            .map(|_| {
                used.iter()
                    .map(|_| vars.add(variable().bounds(0.0..=1.0)))
                    .collect()
            })
            .collect();
        let mut constraints = Vec::new();
        // x[k][g]: the transfers of used block k over group g, for the groups its cuts name: a
        // variable, or, for a group that is a cut's only way in and in no other of the block's
        // cuts, that cut's demand (the least it may be: its time only adds to left sides
        // against T, so the optimum is the same with one variable and one constraint fewer).
        let mut x: Vec<BTreeMap<usize, Expression>> = Vec::new();
        for (k, cuts) in cuts.iter().enumerate() {
            constraints.push(f.iter().map(|fd| fd[k]).sum::<Expression>().eq(1.0));
            let mut xs = BTreeMap::new();
            let mut kept = Vec::new();
            for cut in cuts {
                let demand: Expression = cut.devices.iter().map(|&d| f[d][k]).sum();
                match cut.groups[..] {
                    [g] if cuts.iter().filter(|c| c.groups.contains(&g)).count() == 1 => {
                        xs.insert(g, demand);
                    }
                    _ => kept.push((cut, demand)),
                }
            }
            for (cut, demand) in kept {
                let entries: Expression = cut
                    .groups
                    .iter()
                    .map(|&g| {
                        xs.entry(g)
                            .or_insert_with(|| vars.add(variable().min(0.0)).into())
                            .clone()
                    })
                    .sum();
                constraints.push(entries.geq(demand));
            }
            x.push(xs);
        }
        // Seconds of block k over group g, times its transfers: one term per (k, g) in `x`.
        let seconds = |k: usize, g: usize| groups[g].seconds(self.block_bytes[used[k]]) / unit;
        let transfer_time = |members: &[usize]| -> Expression {
            x.iter()
                .enumerate()
                .flat_map(|(k, xs)| {
                    members
                        .iter()
                        .filter_map(move |g| xs.get(g).map(|e| e.clone() * seconds(k, *g)))
                })
                .sum()
        };
        for (d, device) in dcg.devices.iter().enumerate() {
            let cost = &self.instance.costs[d];
            let mut busy: Expression = used
                .iter()
                .zip(&f[d])
                .map(|(&b, &share)| self.work[b].seconds(cost) / unit * share)
                .sum();
            if !device.overlaps_copies {
                let blocking: Vec<usize> = (0..groups.len())
                    .filter(|&g| {
                        groups[g]
                            .channels
                            .iter()
                            .all(|c| dcg.blocking_device(c.id) == Some(device.id))
                    })
                    .collect();
                busy += transfer_time(&blocking);
            }
            constraints.push(busy.leq(t));
        }
        let in_use: BTreeSet<usize> = x.iter().flat_map(|xs| xs.keys().copied()).collect();
        for (members, media) in media_classes(&groups, &in_use) {
            constraints.push(transfer_time(&members).leq(media.len() as f64 * t));
            if members.len() > 1 {
                for &g in &members {
                    let own = groups[g].media().len() as f64;
                    constraints.push(transfer_time(&[g]).leq(own * t));
                }
            }
        }
        Program {
            vars,
            t,
            constraints,
        }
    }
}

#[cfg(test)]
mod tests {
    use schedulers::platform::{Overrides, Platform, PlatformInstance, SceneSize};

    use super::super::{BlockWork, BoundInput, Bounds};

    /// Two blocks of 10 and 20 MB, each 1e6 rays: 1 s on the CPUs below, 0.25 s on the GPU.
    const BYTES: [u64; 2] = [10_000_000, 20_000_000];
    const WORK: BlockWork = BlockWork {
        jobs: 1,
        rays: 1_000_000,
        nodes: 0,
        triangles: 0,
    };

    /// A CPU of 1 µs a ray (400 FLOP at 0.4 GFLOPS) and a GPU four times as fast on a 1 GB/s
    /// link, with 1 GB of memory.
    const MODELS: &str = "description = \"hand-worked\"\n\
        [models.hand-cpu]\nkind = \"cpu\"\nspec = \"s\"\ngflops = 0.4\nefficiency = 1.0\nsetup_us = 0.0\n\
        [models.hand-gpu]\nkind = \"gpu\"\nspec = \"s\"\ngflops = 1.6\nefficiency = 1.0\nsetup_us = 0.0\n\
        memory_gb = 1.0\npcie_gb_s = 1.0\n";

    fn instance(text: &str) -> PlatformInstance {
        let size = SceneSize {
            total_bytes: BYTES.iter().sum(),
            largest_block: BYTES[1],
        };
        Platform::parse("hand.toml", &format!("{MODELS}{text}"))
            .unwrap()
            .instantiate(None, size, &Overrides::default())
            .unwrap()
    }

    /// Returns the bounds of the two blocks, each on every disk.
    fn bounds(instance: &PlatformInstance) -> Bounds {
        let disks: Vec<_> = instance.dcg.disks().collect();
        BoundInput {
            instance,
            work: &[WORK; 2],
            block_bytes: &BYTES,
            homes: &[disks.clone(), disks],
        }
        .bounds()
    }

    fn assert_close(value: f64, expected: f64) {
        assert!(
            (value - expected).abs() <= 1e-9 * expected,
            "{value} is not {expected}"
        );
    }

    /// One node: a CPU, and a GPU that cannot overlap copies with kernels; the disk at
    /// `disk_mb_s` with 1 ms of latency.
    fn workstation(disk_mb_s: f64) -> PlatformInstance {
        instance(&format!(
            "[[node]]\nname = \"n\"\nmain_memory = {{ gb = 1.0 }}\n\
             disk = {{ bandwidth_mb_s = {disk_mb_s}, latency_ms = 1.0 }}\n\
             [[node.cpu]]\nname = \"c\"\nmodel = \"hand-cpu\"\n\
             [[node.gpu]]\nname = \"g\"\nmodel = \"hand-gpu\"\noverlap_copies = false\n"
        ))
    }

    #[test]
    fn a_gpu_that_cannot_overlap_copies_pays_for_its_share_of_the_bytes() {
        // The GPU's copies (10 µs + bytes at 1 GB/s) take its time: 0.26001 s for all of
        // block 0's work, 0.27001 s for block 1's, against 1 s each on the CPU. The GPU does
        // the block it is relatively best at (0) and a share g of the other, both ending at
        // T: 0.26001 + 0.27001 g = 1 - g, so g = 0.73999 / 1.27001 and T = 1 - g. The disk
        // (1 ms + 100 MB/s a read, both blocks once: 0.302 s) does not bind; the old bound
        // is the compute bound, 2 s of CPU work beside 0.5 s of GPU work: 0.4 s.
        let b = bounds(&workstation(100.0));
        assert_close(b.lower_bound_s, 0.4);
        assert_close(b.data_bound_s.unwrap(), 0.53002 / 1.27001);
    }

    #[test]
    fn every_used_block_is_read_off_a_disk_paying_its_latency() {
        // At 20 MB/s the reads take 0.501 s and 1.001 s: the disk binds at 1.502 s, where
        // the old I/O bound pays one latency (1.501 s).
        let b = bounds(&workstation(20.0));
        assert_close(b.lower_bound_s, 1.501);
        assert_close(b.data_bound_s.unwrap(), 1.502);
    }

    #[test]
    fn a_node_without_a_disk_receives_its_blocks_over_the_lan() {
        // Node a reads off its disk (1000 MB/s: 0.03 s for both blocks); node b has no disk
        // and gets each block over a's NIC (1 ms + 5 MB/s: 2.001 s and 4.001 s). Both CPUs
        // take 1 s a block. b does a share f of block 0 (its cheaper one to receive) while a
        // does the rest: 2 - f = 2.001 f, so T = 2 - 2 / 3.001. The old bound: 2 s of work
        // over two CPUs.
        let b = bounds(&instance(
            "[lan]\nbandwidth_mb_s = 5.0\nlatency_ms = 1.0\n\
             [[node]]\nname = \"a\"\nmain_memory = { gb = 1.0 }\ndisk = { bandwidth_mb_s = 1000.0 }\n\
             [[node.cpu]]\nname = \"c\"\nmodel = \"hand-cpu\"\n\
             [[node]]\nname = \"b\"\nmain_memory = { gb = 1.0 }\n\
             [[node.cpu]]\nname = \"c\"\nmodel = \"hand-cpu\"\n",
        ));
        assert_close(b.lower_bound_s, 1.0);
        assert_close(b.data_bound_s.unwrap(), 2.0 - 2.0 / 3.001);
    }

    #[test]
    fn a_block_no_disk_holds_leaves_the_data_bound_absent_with_its_reason() {
        let instance = workstation(100.0);
        let result = BoundInput {
            instance: &instance,
            work: &[WORK],
            block_bytes: &BYTES[..1],
            homes: &[Vec::new()],
        }
        .bounds();
        assert!(result.data_bound_s.is_err(), "{result:?}");
    }
}
