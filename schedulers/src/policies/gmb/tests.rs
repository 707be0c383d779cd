//! gmb's own tests: the pruned search against the plain one, and NextJob and FindPath on a
//! small graph worked out by hand.

use super::order::{Front, better};
use super::*;
use crate::dcg::ChannelId;
use crate::synthetic::{Fixture, mix};
use crate::{DeviceState, TimingModel};

/// When the block is on the memory by the residency and the loads planned so far,
/// worked out afresh (the arrival table must agree).
fn plain_block_there(planner: &Planner, memory: MemoryId, block: BlockId) -> Option<SimTime> {
    let (residency, now) = (planner.view.residency, planner.view.now);
    if residency.holds(memory, block) {
        return Some(now);
    }
    let planned = planner.loads.get(&(memory, block)).map(|&(t, _)| t);
    match (residency.arriving(memory, block), planned) {
        (Some(a), Some(p)) => Some(a.max(now).min(p)),
        (Some(a), None) => Some(a.max(now)),
        (None, p) => p,
    }
}

/// A datum's way and arrival by the plain search: Dijkstra from every memory the datum is
/// on (or will be) over the timelines, with no shortcut, bound or limit.
fn plain_path(
    planner: &Planner,
    sources: &[(MemoryId, SimTime)],
    target: MemoryId,
    bytes: u64,
    block: Option<BlockId>,
) -> (Vec<ChannelId>, SimTime) {
    let dcg = planner.view.dcg;
    dcg.earliest_path(sources, target, |c, t| {
        let landed = planner.hop(c, t, bytes);
        block
            .and_then(|b| plain_block_there(planner, dcg.channel(c).to, b))
            .map_or(landed, |there| landed.max(there))
    })
    .expect("memories are connected")
}

/// NextJob by the plain search: every candidate's data arrival, the best by [`better`];
/// returns its index, arrival and block path, the candidates tied with it, and every
/// candidate's arrival.
fn plain_next_job(
    planner: &Planner,
    device: DeviceId,
    candidates: &[Candidate],
) -> (usize, SimTime, Vec<ChannelId>, Vec<usize>, Vec<SimTime>) {
    let target = planner.view.dcg.device(device).memory;
    let evaluated: Vec<(usize, SimTime, f64, Vec<ChannelId>)> = candidates
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let sources: Vec<(MemoryId, SimTime)> = planner
                .view
                .dcg
                .memories
                .iter()
                .filter_map(|m| plain_block_there(planner, m.id, c.block).map(|t| (m.id, t)))
                .collect();
            let bytes = planner.view.residency.block_bytes(c.block);
            let (path, block_at) = plain_path(planner, &sources, target, bytes, Some(c.block));
            let mut ready = c.ready.max(block_at);
            for (memory, bytes) in c.rays_from.largest() {
                ready = ready.max(plain_path(planner, &[(memory, c.ready)], target, bytes, None).1);
            }
            (i, ready, planner.exec(device, c), path)
        })
        .collect();
    let (index, ready, _, path) = evaluated
        .iter()
        .cloned()
        .reduce(|a, b| {
            let key = |ready| planner.key(device, ready);
            if better((key(b.1), b.2, b.0), (key(a.1), a.2, a.0)) {
                b
            } else {
                a
            }
        })
        .expect("candidates");
    let key = planner.key(device, ready);
    let tied = evaluated
        .iter()
        .filter(|e| e.0 != index && planner.key(device, e.1) == key)
        .map(|e| e.0)
        .collect();
    let readies = evaluated.iter().map(|e| e.1).collect();
    (index, ready, path, tied, readies)
}

#[test]
fn the_pruned_search_decides_as_the_plain_one() {
    // One node, and several on a LAN (ways that cross a NIC's queue).
    let cluster = crate::platform::Platform::load("cluster8h").expect("a shipped platform");
    let fixtures = [(2, 40), (6, 100), (16, 300)]
        .map(|(devices, jobs)| Fixture::new(devices, jobs))
        .into_iter()
        .chain([Fixture::on(&cluster, 200)]);
    for mut fixture in fixtures {
        let devices = fixture.dcg.devices.len();
        // Media busy for different times, so that the timelines differ.
        fixture.busy_media();
        let now = fixture.now;
        // Loads in flight, so that some memories await blocks.
        let memories: Vec<MemoryId> = fixture
            .dcg
            .memories
            .iter()
            .filter(|m| m.kind != crate::dcg::MemoryKind::Disk)
            .map(|m| m.id)
            .collect();
        for k in 0..24u64 {
            let memory = memories[(mix(k) % memories.len() as u64) as usize];
            let block = BlockId((mix(k + 100) % u64::from(crate::synthetic::BLOCKS)) as u32);
            if !fixture.residency.holds(memory, block)
                && fixture.residency.arriving(memory, block).is_none()
                && fixture.residency.free(memory) >= fixture.residency.block_bytes(block)
            {
                let arrival = now.after(1e-4 * (1 + mix(k + 200) % 50) as f64);
                fixture.residency.reserve(memory, block, arrival).unwrap();
            }
        }
        let view = fixture.view();
        // Two calls on one view, the second with the first's tables: what the first
        // planned must not leak into the second; each way of tying.
        let mut tables = Tables::default();
        for (call, ties) in [(0, Ties::Start), (1, Ties::Start), (2, Ties::Literal)] {
            let settings = Settings {
                ties,
                ..Settings::default()
            };
            let mut candidates = waiting(&view);
            let mut planner =
                Planner::new(&view, &candidates, std::mem::take(&mut tables), &settings);
            let mut decisions = 0;
            let mut multi = 0;
            while let Some(device) = planner.next_device() {
                if candidates.is_empty() {
                    break;
                }
                let choice = planner.next_job(device, &candidates).expect("candidates");
                let (index, ready, path, tied, readies) =
                    plain_next_job(&planner, device, &candidates);
                // The bounds that order and prune the search are true ones.
                let target = view.dcg.device(device).memory;
                let mut queues = planner.queues(target);
                // Every source's terms, for the plain least; and what a NextJob finds as it
                // goes, kept over the candidates (the sources of earlier ones' blocks found).
                let (mut plain, mut warm) = (planner.queues(target), planner.queues(target));
                for c in &candidates {
                    // A block's bound is the least of its sources' (those left out could
                    // not lower it).
                    let bytes = view.residency.block_bytes(c.block);
                    let sources: Vec<_> = planner.arrivals.sources(c.block).collect();
                    let least = (sources.iter())
                        .map(|&(m, t)| {
                            let queued = planner.queued_bound(m, t, bytes, &mut plain);
                            let floor = planner.floor_bound(m, t, bytes, &plain);
                            assert!(floor <= queued, "a source's floor past its bound");
                            queued
                        })
                        .min()
                        .unwrap_or(SimTime::NEVER);
                    if planner.block_there(target, c.block).is_none() {
                        let mut fresh = planner.queues(target);
                        let found = planner.block_bound(c.block, &mut fresh);
                        assert_eq!(found, least, "no terms found before");
                        let found = planner.block_bound(c.block, &mut warm);
                        assert_eq!(found, least, "earlier candidates' terms found");
                        planner.keep_queues(fresh);
                        multi += usize::from(sources.len() > 1);
                    }
                }
                for (c, &ready) in candidates.iter().zip(&readies) {
                    let block = planner.block_lower_bound(c, &mut queues);
                    // The first bound of a block not there: no later than the block's.
                    if planner.block_there(target, c.block).is_none() {
                        assert!(
                            planner.entry_bound(c, &queues) <= block,
                            "call {call}, decision {decisions}: the hop in past the block's bound"
                        );
                    }
                    assert!(
                        planner.rays_bound(c, block, &mut queues) <= ready,
                        "call {call}, decision {decisions}: a bound past the arrival"
                    );
                }
                assert_eq!(
                    (choice.index, choice.fetch.ready, choice.fetch.block.clone()),
                    (index, ready, path),
                    "call {call}, decision {decisions}"
                );
                assert_eq!(planner.tied(device, &candidates, &choice), tied);
                let chosen = candidates.remove(choice.index);
                planner.place(device, &chosen, choice.fetch);
                decisions += 1;
            }
            assert!(
                decisions >= devices,
                "{decisions} decisions on {devices} devices"
            );
            assert!(multi > 0, "no block on several memories");
            tables = planner.into_plans().1;
        }
    }
}

/// A node of a CPU and a GPU whose copies overlap its kernels, with one job per block:
/// job 0 on block 0 (on main memory) with few rays, job 1 on block 1 (on disk only) with
/// many, both with their rays already on the GPU's memory.
fn two_jobs() -> (
    crate::dcg::Dcg,
    crate::Residency,
    Vec<PendingJob>,
    TimingModel,
) {
    use crate::platform::{Overrides, Platform, SceneSize};
    let platform = Platform::parse(
        "two-jobs.toml",
        "description = \"hand-worked\"\n[[node]]\nname = \"n\"\n\
         main_memory = { blocks = 4.0 }\ndisk = { bandwidth_mb_s = 100.0, latency_ms = 1.0 }\n\
         [[node.cpu]]\nname = \"cpu\"\nmodel = \"i7-4770k\"\n\
         [[node.gpu]]\nname = \"gpu\"\nmodel = \"gtx-titan\"\n\
         memory = { blocks = 2.0 }\noverlap_copies = true\n",
    )
    .unwrap();
    let bytes = 1_000_000;
    let size = SceneSize {
        total_bytes: 2 * bytes,
        largest_block: bytes,
    };
    let instance = platform
        .instantiate(None, size, &Overrides::default())
        .unwrap();
    let dcg = instance.dcg;
    let main = dcg
        .memories
        .iter()
        .find(|m| m.kind == crate::dcg::MemoryKind::Main)
        .unwrap()
        .id;
    let gpu_memory = dcg.devices[1].memory;
    let mut residency = crate::Residency::new(&dcg, vec![bytes; 2]);
    residency.reserve(main, BlockId(0), SimTime::ZERO).unwrap();
    residency.land(main, BlockId(0));
    let job = |id: u64, block: u32, rays: u64| PendingJob {
        id: JobId(id),
        kind: JobKind::RayIntersect,
        block: BlockId(block),
        rays,
        chunks: vec![RayChunk {
            id: crate::ChunkId(id),
            memory: gpu_memory,
            rays,
            bytes: rays * 64,
        }],
        created: SimTime(id),
    };
    let timing = TimingModel::new(&instance.costs, 2);
    (
        dcg,
        residency,
        vec![job(0, 0, 10), job(1, 1, 100_000)],
        timing,
    )
}

/// Returns the view of a small case: nothing planned, every medium's timeline as `media`.
fn view_of<'a>(
    now: SimTime,
    dcg: &'a crate::Dcg,
    timing: &'a TimingModel,
    residency: &'a crate::Residency,
    devices: &'a [DeviceState],
    media: &'a [SimTime],
    pending: &'a [PendingJob],
) -> SchedulerView<'a> {
    SchedulerView {
        now,
        dcg,
        timing,
        residency,
        devices,
        media_busy_until: media,
        media_planned_until: media,
        planned_loads: &[],
        pending,
        planned_jobs: &[],
    }
}

#[test]
fn next_job_takes_the_job_whose_data_arrive_first_and_find_path_its_way() {
    let (dcg, residency, pending, timing) = two_jobs();
    let now = SimTime::from_secs(1.0);
    let devices = vec![
        DeviceState {
            busy_until: now,
            planned_until: now,
            planned: vec![JobId(99)],
            ..DeviceState::default()
        },
        DeviceState {
            busy_until: now,
            planned_until: now,
            ..DeviceState::default()
        },
    ];
    let channel = |from: crate::dcg::MemoryKind| {
        dcg.channels
            .iter()
            .find(|c| dcg.memory(c.from).kind == from && c.to == dcg.devices[1].memory)
            .map(|c| c.id)
    };
    let disk_to_main = dcg
        .channels
        .iter()
        .find(|c| dcg.memory(c.from).kind == crate::dcg::MemoryKind::Disk)
        .unwrap();
    let main_to_gpu = dcg.channel(channel(crate::dcg::MemoryKind::Main).unwrap());
    let bytes = residency.block_bytes(BlockId(0));
    // Worked out by hand: block 0 crosses main -> GPU from now; block 1 crosses disk ->
    // main, then main -> GPU. Each hop takes latency + bytes / bandwidth.
    let b0 = now.after(main_to_gpu.transfer_time(bytes));
    let b1 = now
        .after(disk_to_main.transfer_time(bytes))
        .after(main_to_gpu.transfer_time(bytes));
    assert!(b0 < b1);
    for (busy, expected, path) in [
        // Free media: the few rays on a resident block win on arrival alone.
        (now, (0, b0), vec![main_to_gpu.id]),
        // The link to the GPU busy past block 1's read: both arrive together, and the
        // tie goes to the larger TExec / TSetup, the job of many rays.
        (
            now.after(1.0),
            (1, now.after(1.0).after(main_to_gpu.transfer_time(bytes))),
            vec![disk_to_main.id, main_to_gpu.id],
        ),
    ] {
        let mut media = vec![now; dcg.media as usize];
        media[main_to_gpu.medium.0 as usize] = busy;
        let view = view_of(now, &dcg, &timing, &residency, &devices, &media, &pending);
        let candidates = waiting(&view);
        let planner = Planner::new(&view, &candidates, Tables::default(), &Settings::default());
        let choice = planner.next_job(DeviceId(1), &candidates).unwrap();
        assert_eq!((choice.index, choice.fetch.ready), expected);
        assert_eq!(choice.fetch.block, path);
    }
}

#[test]
fn ties_by_start_let_the_larger_job_win_when_both_arrive_before_the_device_is_free() {
    let (dcg, residency, pending, timing) = two_jobs();
    let now = SimTime::from_secs(1.0);
    // Device 1 is planned busy for a second: both blocks can be there before it is free.
    let later = now.after(1.0);
    let devices = vec![
        DeviceState {
            busy_until: now,
            planned_until: now,
            ..DeviceState::default()
        },
        DeviceState {
            busy_until: later,
            planned_until: later,
            ..DeviceState::default()
        },
    ];
    let media = vec![now; dcg.media as usize];
    let view = view_of(now, &dcg, &timing, &residency, &devices, &media, &pending);
    let candidates = waiting(&view);
    for (ties, expected) in [(Ties::Literal, 0), (Ties::Start, 1)] {
        let settings = Settings {
            ties,
            ..Settings::default()
        };
        let planner = Planner::new(&view, &candidates, Tables::default(), &settings);
        let choice = planner.next_job(DeviceId(1), &candidates).unwrap();
        // Literal: the few rays on the block already in main memory arrive first. Start:
        // both are there before the device is free, and the larger TExec wins the tie.
        assert_eq!(choice.index, expected, "{ties:?}");
    }
}

#[test]
fn static_paths_take_the_fastest_link_however_busy_and_find_path_goes_around() {
    let (dcg, _, _, timing) = two_jobs();
    let now = SimTime::from_secs(1.0);
    let main = dcg.devices[0].memory;
    let gpu_memory = dcg.devices[1].memory;
    // Block 0 is on the disk and on the GPU's memory; the CPU (on main memory) needs it.
    let bytes = 1_000_000;
    let mut residency = crate::Residency::new(&dcg, vec![bytes; 2]);
    residency
        .reserve(gpu_memory, BlockId(0), SimTime::ZERO)
        .unwrap();
    residency.land(gpu_memory, BlockId(0));
    let pending = vec![PendingJob {
        id: JobId(0),
        kind: JobKind::RayIntersect,
        block: BlockId(0),
        rays: 100,
        chunks: vec![RayChunk {
            id: crate::ChunkId(0),
            memory: main,
            rays: 100,
            bytes: 6_400,
        }],
        created: SimTime::ZERO,
    }];
    let link = |from: MemoryId| {
        dcg.channels
            .iter()
            .find(|c| c.from == from && c.to == main)
            .unwrap()
    };
    let disk = dcg
        .memories
        .iter()
        .find(|m| m.kind == crate::dcg::MemoryKind::Disk)
        .unwrap()
        .id;
    let (pcie, disk_link) = (link(gpu_memory), link(disk));
    // Worked out by hand: the GPU's link is the statically fastest (PCIe against a 1 ms,
    // 100 MB/s disk), but its timeline is busy for a second; the disk's is free.
    assert!(pcie.transfer_time(bytes) < disk_link.transfer_time(bytes));
    let mut media = vec![now; dcg.media as usize];
    media[pcie.medium.0 as usize] = now.after(1.0);
    let devices = vec![
        DeviceState {
            busy_until: now,
            planned_until: now,
            ..DeviceState::default()
        };
        2
    ];
    let view = view_of(now, &dcg, &timing, &residency, &devices, &media, &pending);
    let candidates = waiting(&view);
    for (paths, expected) in [
        (
            Paths::Static,
            (
                vec![pcie.id],
                now.after(1.0).after(pcie.transfer_time(bytes)),
            ),
        ),
        (
            Paths::Timeline,
            (
                vec![disk_link.id],
                now.after(disk_link.transfer_time(bytes)),
            ),
        ),
    ] {
        let settings = Settings {
            paths,
            ..Settings::default()
        };
        let planner = Planner::new(&view, &candidates, Tables::default(), &settings);
        let choice = planner.next_job(DeviceId(0), &candidates).unwrap();
        assert_eq!(
            (choice.fetch.block, choice.fetch.ready),
            expected,
            "{paths:?}"
        );
    }
}

/// TExecs over every part of `f64::total_cmp`'s order: infinities, signed zeros, subnormals,
/// NaNs of both signs, and the one whose rank, with an arrival that never comes, is the mark
/// NextJob's front leaves for a candidate gone.
const EXECS: [f64; 16] = [
    f64::NEG_INFINITY,
    -2.5,
    -f64::MIN_POSITIVE / 2.0,
    -0.0,
    0.0,
    f64::MIN_POSITIVE / 2.0,
    1e-9,
    1.0,
    1.0 + f64::EPSILON,
    f64::MAX,
    f64::INFINITY,
    f64::NAN,
    -f64::NAN,
    f64::from_bits(0x7ff0_0000_0000_0001),
    f64::from_bits(0xfff8_dead_beef_0001),
    f64::from_bits(u64::MAX),
];

/// Arrivals of the order tests: the first, the next and one that never comes.
const ARRIVALS: [SimTime; 3] = [SimTime::ZERO, SimTime(1), SimTime::NEVER];

#[test]
fn ranks_order_by_arrival_then_the_larger_texec_in_total_order_then_the_index() {
    let triples: Vec<(SimTime, f64, usize)> = ARRIVALS
        .iter()
        .flat_map(|&a| {
            EXECS
                .iter()
                .flat_map(move |&e| [0, 1, 7].map(|i| (a, e, i)))
        })
        .collect();
    for &a in &triples {
        for &b in &triples {
            // Written out: earlier data, then the larger TExec (f64::total_cmp), then the index.
            let written = a.0.cmp(&b.0).then(b.1.total_cmp(&a.1)).then(a.2.cmp(&b.2));
            assert_eq!(better(a, b), written.is_lt(), "{a:?} against {b:?}");
        }
    }
}

#[test]
fn the_front_gives_its_candidates_best_first_with_their_texec_bit_for_bit() {
    // Every (arrival, TExec) pair twice (equal ranks, told apart by the index), then every
    // third candidate's arrival set again, as a raised bound is.
    let mut pairs: Vec<(SimTime, f64)> = (0..2)
        .flat_map(|_| ARRIVALS.iter().flat_map(|&a| EXECS.map(|e| (a, e))))
        .collect();
    let mut front = Front::with_capacity(pairs.len());
    for &(arrival, exec) in &pairs {
        front.push(arrival, exec);
    }
    for (i, pair) in pairs.iter_mut().enumerate().step_by(3) {
        pair.0 = ARRIVALS[i % ARRIVALS.len()];
        front.set(i, pair.0);
    }
    let mut gone = vec![false; pairs.len()];
    let mut taken = Vec::new();
    while let Some((i, arrival, exec)) = front.best(|i| !gone[i]) {
        taken.push((i, arrival, exec.to_bits()));
        gone[i] = true;
        front.leave(i);
    }
    let mut order: Vec<usize> = (0..pairs.len()).collect();
    let triple = |i: usize| (pairs[i].0, pairs[i].1, i);
    order.sort_by(|&a, &b| match better(triple(a), triple(b)) {
        true => std::cmp::Ordering::Less,
        false => std::cmp::Ordering::Greater,
    });
    let expected: Vec<_> = (order.iter())
        .map(|&i| (i, pairs[i].0, pairs[i].1.to_bits()))
        .collect();
    assert_eq!(taken, expected);
}

#[test]
fn the_front_keeps_its_best_through_raises_and_leaves_as_a_scan_of_every_candidate_would() {
    use rand_xoshiro::SplitMix64;
    use rand_xoshiro::rand_core::{Rng as _, SeedableRng as _};
    // Fronts of 1 to 40 candidates, each taken best first and raised, set anew (earlier or
    // later) or taken off, in a random mix: every best must be the one `better` picks among
    // the candidates still on, with its arrival and TExec bit for bit.
    let mut rng = SplitMix64::seed_from_u64(7);
    let mut pick = |n: usize| (rng.next_u64() % n as u64) as usize;
    for round in 0..400 {
        let n = 1 + round % 40;
        let arrival = |k: usize| match k % 5 {
            3 => SimTime(10 + k as u64),
            4 => SimTime(100 + k as u64),
            _ => ARRIVALS[k % 5],
        };
        let mut pairs: Vec<(SimTime, f64)> = (0..n)
            .map(|_| (arrival(pick(9)), EXECS[pick(EXECS.len())]))
            .collect();
        let mut front = Front::with_capacity(n);
        for &(a, e) in &pairs {
            front.push(a, e);
        }
        let mut gone = vec![false; n];
        loop {
            let expected = (0..n).filter(|&i| !gone[i]).reduce(|a, b| {
                match better((pairs[b].0, pairs[b].1, b), (pairs[a].0, pairs[a].1, a)) {
                    true => b,
                    false => a,
                }
            });
            let got = front.best(|i| !gone[i]);
            let Some(i) = expected else {
                assert_eq!(got, None, "round {round}: nothing is left");
                break;
            };
            let (j, a, e) = got.expect("a candidate is left");
            assert_eq!(
                (j, a, e.to_bits()),
                (i, pairs[i].0, pairs[i].1.to_bits()),
                "round {round}"
            );
            match pick(4) {
                0 | 1 => {
                    gone[i] = true;
                    front.leave(i);
                }
                2 => {
                    pairs[i].0 = SimTime(pairs[i].0.0.saturating_add(1 + pick(20) as u64));
                    front.set(i, pairs[i].0);
                }
                _ => {
                    let on: Vec<usize> = (0..n).filter(|&k| !gone[k]).collect();
                    let k = on[pick(on.len())];
                    pairs[k].0 = arrival(pick(9));
                    front.set(k, pairs[k].0);
                }
            }
        }
    }
}

#[test]
fn a_candidates_transfers_are_its_chunks_and_each_memorys_largest_in_the_order_memories_come() {
    let chunk = |id: u64, memory: u32, bytes: u64| RayChunk {
        id: crate::job::ChunkId(id),
        memory: MemoryId(memory),
        rays: bytes / 8,
        bytes,
    };
    let chunks = [
        chunk(0, 1, 10),
        chunk(1, 2, 5),
        chunk(2, 1, 30),
        chunk(3, 3, 7),
        chunk(4, 2, 5),
        chunk(5, 3, 6),
    ];
    let largest = |rays: RaysFrom| rays.largest().collect::<Vec<_>>();
    let every = |rays: RaysFrom| rays.iter().collect::<Vec<_>>();
    assert_eq!(
        largest(RaysFrom::Chunks(&chunks)),
        [(MemoryId(1), 30), (MemoryId(2), 5), (MemoryId(3), 7)]
    );
    assert_eq!(
        every(RaysFrom::Chunks(&chunks[..3])),
        [(MemoryId(1), 10), (MemoryId(2), 5), (MemoryId(1), 30)]
    );
    for rays in [RaysFrom::On(MemoryId(4), 9), RaysFrom::Chunks(&[])] {
        assert_eq!(largest(rays), every(rays));
    }
    assert_eq!(every(RaysFrom::On(MemoryId(4), 9)), [(MemoryId(4), 9)]);
    assert!(every(RaysFrom::Chunks(&[])).is_empty());
}
