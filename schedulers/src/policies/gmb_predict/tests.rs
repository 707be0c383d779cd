//! gmb-predict's own tests: predicted queues, and the paper's miss rates on hand-fed views.

use super::*;
use crate::MemoryId;
use crate::job::Datum;
use crate::scheduler::DeviceState;
use crate::synthetic::{Fixture, mix};

#[test]
fn an_outflows_ranking_kept_in_place_is_every_queue_sorted_afresh() {
    // Jobs that raise a few queues each (some twice in one job, some by no ray), and new
    // queues all along.
    let mut outflow = Outflow::default();
    let mut sums: BTreeMap<(JobKind, BlockId), u64> = BTreeMap::new();
    for k in 0..300 {
        let outputs: Vec<(JobKind, BlockId, u64)> = (0..mix(k) % 12)
            .map(|j| {
                let h = mix(1000 * k + j);
                let kind = match h % 3 {
                    0 => JobKind::ShadowRayIntersect,
                    _ => JobKind::RayIntersect,
                };
                (kind, BlockId((h >> 8) as u32 % 40), (h >> 20) % 50)
            })
            .collect();
        outflow.add(7, &outputs);
        for &(kind, block, rays) in &outputs {
            *sums.entry((kind, block)).or_default() += rays;
        }
        let mut fresh: Vec<_> = sums.iter().map(|(&queue, &rays)| (queue, rays)).collect();
        fresh.sort_by_key(|&(queue, rays)| (Reverse(rays), queue));
        assert_eq!(outflow.ranked, fresh, "after job {k}");
    }
    assert_eq!(outflow.rays_in, 7 * 300);
}

fn job(id: u64, kind: JobKind, block: u32, rays: u64) -> PendingJob {
    PendingJob {
        id: JobId(id),
        kind,
        block: BlockId(block),
        rays,
        chunks: Vec::new(),
        created: SimTime::ZERO,
    }
}

#[test]
fn predicted_queues_are_the_blocks_outflow_per_ray_times_the_jobs_rays() {
    use JobKind::{RayIntersect as Ray, ShadowRayIntersect as Shadow};
    let mut policy = GmbPredict::default();
    let out = |kind, block, rays| (kind, BlockId(block), rays);
    // Block 3's RayIntersect jobs: 400 rays in, 300 out to block 5, 80 shadow rays to
    // block 7, one ray to block 9.
    policy.job_finished(
        &job(0, Ray, 3, 100),
        DeviceId(0),
        &[out(Ray, 5, 50), out(Shadow, 7, 20)],
    );
    policy.job_finished(
        &job(1, Ray, 3, 300),
        DeviceId(0),
        &[out(Ray, 5, 250), out(Shadow, 7, 60), out(Ray, 9, 1)],
    );
    // A shadow job's outflow is not a RayIntersect's: it is not learned.
    policy.job_finished(&job(2, Shadow, 4, 100), DeviceId(0), &[out(Ray, 5, 99)]);
    let queue = |kind, block| (kind, BlockId(block));
    assert_eq!(
        policy.predict(BlockId(3), 200),
        vec![
            (queue(Ray, 5), 150),
            (queue(Shadow, 7), 40),
            (queue(Ray, 9), 1)
        ],
        "200 rays times each queue's share, largest first, half a ray rounded up"
    );
    assert_eq!(
        policy.predict(BlockId(3), 100),
        vec![(queue(Ray, 5), 75), (queue(Shadow, 7), 20)],
        "a quarter of a ray rounds to none and is no queue"
    );
    assert!(policy.predict(BlockId(4), 100).is_empty());
    // The largest PREDICTED_PER_JOB queues only.
    let many: Vec<_> = (10..30).map(|b| out(Ray, b, u64::from(b))).collect();
    policy.job_finished(&job(3, Ray, 8, 100), DeviceId(0), &many);
    let predicted = policy.predict(BlockId(8), 100);
    assert_eq!(predicted.len(), PREDICTED_PER_JOB);
    assert_eq!(predicted[0], (queue(Ray, 29), 29));
    assert_eq!(predicted[PREDICTED_PER_JOB - 1], (queue(Ray, 22), 22));
    // Queues whose outflows differ but round to as many rays tie, and go by queue: block
    // 12's 1,000 rays went 100 to block 40 and 60 to 69 to blocks 41 to 50 (the most to 50);
    // ten of its rays are expected to send one to each.
    let close: Vec<_> = (41..=50).map(|b| out(Ray, b, u64::from(19 + b))).collect();
    let close = [vec![out(Ray, 40, 100)], close].concat();
    policy.job_finished(&job(4, Ray, 12, 1000), DeviceId(0), &close);
    let ones: Vec<_> = (40..48).map(|b| (queue(Ray, b), 1)).collect();
    assert_eq!(policy.predict(BlockId(12), 10), ones);
    let actual = policy.misses.actual();
    assert_eq!(actual.of((JobId(1), Ray, BlockId(9))), Some(1));
    assert_eq!(actual.of((JobId(1), Ray, BlockId(11))), Some(0));
    assert_eq!(actual.of((JobId(7), Ray, BlockId(5))), None, "not finished");
}
/// Block 3's RayIntersect jobs send their rays to this block, on disk alone.
const TARGET: u32 = 200;

/// Moves the fixture 10 ms on, every device idle.
fn later(fixture: &mut Fixture) {
    fixture.now = fixture.now.after(1e-2);
    let state = DeviceState {
        busy_until: fixture.now,
        ..DeviceState::default()
    };
    fixture.devices = vec![state; fixture.devices.len()];
}

/// Issues one T-job: block 3's RayIntersect jobs are known to send every ray to block
/// [`TARGET`], and job 1 of that kind on block 3 runs on the last device, so Schedule
/// places its predicted job (RayIntersect, TARGET) and prefetches the block. Returns the
/// policy, the fixture and the memory the T-job goes to.
fn one_tjob() -> (GmbPredict, Fixture, MemoryId) {
    let mut policy = GmbPredict::default();
    let learned = [(JobKind::RayIntersect, BlockId(TARGET), 100)];
    policy.job_finished(
        &job(0, JobKind::RayIntersect, 3, 100),
        DeviceId(0),
        &learned,
    );
    let mut fixture = Fixture::new(3, 0);
    let now = fixture.now;
    let source = fixture.devices.len() - 1;
    fixture.devices[source] = DeviceState {
        running: Some(job(1, JobKind::RayIntersect, 3, 1000)),
        running_until: now.after(1e-3),
        busy_until: now.after(1e-3),
        planned_until: now.after(1e-3),
        planned: Vec::new(),
    };
    let plans = policy.schedule(&fixture.view());
    let fetched: Vec<MemoryId> = plans
        .iter()
        .filter(|p| {
            p.prefetch
                .iter()
                .any(|t| t.datum == Datum::Block(BlockId(TARGET)))
        })
        .map(|p| fixture.dcg.device(p.device).memory)
        .collect();
    assert_eq!(
        fetched.len(),
        1,
        "one prefetch of the predicted job's block"
    );
    assert_eq!(
        policy.misses.fetching_misses(),
        (0, 0),
        "issued, not landed"
    );
    (policy, fixture, fetched[0])
}

/// The source job 1 ends having sent its rays elsewhere than [`TARGET`].
fn source_ends_elsewhere(policy: &mut GmbPredict) {
    policy.job_finished(
        &job(1, JobKind::RayIntersect, 3, 1000),
        DeviceId(2),
        &[(JobKind::RayIntersect, BlockId(9), 700)],
    );
}

/// Puts the block on the memory, landed.
fn land(fixture: &mut Fixture, memory: MemoryId, block: u32) {
    let now = fixture.now;
    fixture
        .residency
        .reserve(memory, BlockId(block), now)
        .unwrap();
    fixture.residency.land(memory, BlockId(block));
}

#[test]
fn a_tjob_is_a_hit_when_a_job_of_its_queue_appears_from_any_source_before_it_lands() {
    let (mut policy, mut fixture, memory) = one_tjob();
    // Another job's rays make the queue, while the predicted source sends none there
    // (so by the source's own rays the T-job would be a miss).
    policy.job_finished(
        &job(5, JobKind::RayIntersect, 7, 50),
        DeviceId(0),
        &[(JobKind::RayIntersect, BlockId(TARGET), 20)],
    );
    source_ends_elsewhere(&mut policy);
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(
        policy.misses.fetching_misses(),
        (0, 0),
        "not landed: not settled"
    );
    land(&mut fixture, memory, TARGET);
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (0, 1));
    assert_eq!(figure(&policy, "mis_fetching_rate"), 0.0);
}

#[test]
fn a_tjob_is_a_miss_when_its_block_lands_and_no_job_of_its_queue_was_seen() {
    let (mut policy, mut fixture, memory) = one_tjob();
    // Rays for the block, but of the other kind: not the T-job's queue.
    policy.job_finished(
        &job(5, JobKind::RayIntersect, 7, 50),
        DeviceId(0),
        &[(JobKind::ShadowRayIntersect, BlockId(TARGET), 20)],
    );
    source_ends_elsewhere(&mut policy);
    land(&mut fixture, memory, TARGET);
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (1, 1));
    assert_eq!(figure(&policy, "mis_fetching_rate"), 1.0);
    // Settled once: later calls do not count it again.
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (1, 1));
}

#[test]
fn a_job_of_the_queue_in_the_view_that_first_shows_the_landing_counts_as_before_it() {
    let (mut policy, mut fixture, memory) = one_tjob();
    source_ends_elsewhere(&mut policy);
    land(&mut fixture, memory, TARGET);
    later(&mut fixture);
    fixture.pending = vec![job(6, JobKind::RayIntersect, TARGET, 30)];
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (0, 1));
}

#[test]
fn a_job_of_the_queue_in_the_view_that_issues_the_tjob_counts() {
    let mut fixture = Fixture::new(3, 0);
    let memory = fixture.dcg.devices[0].memory;
    let mut policy = GmbPredict::default();
    let queues: Queues = [(BlockId(TARGET), JobKind::RayIntersect)]
        .into_iter()
        .collect();
    (policy.misses).issued(memory, JobKind::RayIntersect, BlockId(TARGET), &queues);
    // The job runs and ends before the next call: no later view shows it.
    land(&mut fixture, memory, TARGET);
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (0, 1));
}

#[test]
fn a_tjob_seen_on_its_way_then_gone_landed_and_one_never_seen_there_is_not_counted() {
    let (mut policy, mut fixture, memory) = one_tjob();
    source_ends_elsewhere(&mut policy);
    let unloaded = fixture.residency.clone();
    // On its way at the next call; gone at the one after: it landed and was evicted.
    let now = fixture.now;
    fixture
        .residency
        .reserve(memory, BlockId(TARGET), now.after(1.0))
        .unwrap();
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(
        policy.misses.fetching_misses(),
        (0, 0),
        "on its way: not settled"
    );
    fixture.residency = unloaded.clone();
    later(&mut fixture);
    policy.schedule(&fixture.view());
    assert_eq!(policy.misses.fetching_misses(), (1, 1));
    // A T-job never seen on the memory stays unsettled, however many calls pass.
    let (mut policy, mut fixture, _) = one_tjob();
    source_ends_elsewhere(&mut policy);
    for _ in 0..3 {
        later(&mut fixture);
        policy.schedule(&fixture.view());
    }
    assert_eq!(policy.misses.fetching_misses(), (0, 0));
    assert_eq!(figure(&policy, "mis_fetching_rate"), 0.0);
}

/// Returns the policy's figure of that name.
fn figure(policy: &GmbPredict, name: &str) -> f64 {
    let figures = policy.figures();
    figures
        .iter()
        .find(|(n, _)| *n == name)
        .expect("reported")
        .1
}

#[test]
fn a_selection_is_wrong_when_the_actual_rays_give_a_tied_job_the_larger_texec() {
    use JobKind::RayIntersect as Ray;
    let fixture = Fixture::new(3, 0);
    let view = fixture.view();
    let mut policy = GmbPredict::default();
    let waiting: Vec<PendingJob> = [(20, 8, 40), (21, 9, 50), (22, 10, 10), (23, 11, 20)]
        .into_iter()
        .map(|(id, block, rays)| job(id, Ray, block, rays))
        .collect();
    let wait = |i: usize| Candidate::waiting(&waiting[i], view.now);
    let predicted = |source: u64, block: u32, rays: u64| Candidate {
        kind: Ray,
        block: BlockId(block),
        rays,
        ready: view.now,
        origin: Origin::Predicted {
            source: JobId(source),
        },
        rays_from: RaysFrom::Chunks(&[]),
    };
    let device = DeviceId(0);
    let mut chose = |chosen: &Candidate, tied: &[&Candidate]| {
        policy.misses.chose(view.timing, device, chosen, tied);
    };
    // Every job is of one kind on one device: seconds per ray are the same, and the
    // actual rays decide.
    // Wrong: 30 actual rays chosen over a job that brings 80.
    chose(&predicted(10, 5, 100), &[&predicted(11, 6, 50)]);
    // Chosen again in a later call, on another tie: its first selection stands.
    chose(&predicted(10, 5, 100), &[&wait(2)]);
    // Right: 60 over a waiting job of 40.
    chose(&predicted(10, 7, 90), &[&wait(0)]);
    // Wrong: a waiting job of 50 chosen over a predicted one that brings 70.
    chose(&wait(1), &[&predicted(12, 4, 20)]);
    // Wrong: a predicted job whose source sends it nothing, over one of 5.
    chose(&predicted(11, 12, 40), &[&predicted(12, 13, 30)]);
    // No tie: no selection.
    chose(&predicted(10, 3, 500), &[]);
    // Waiting jobs alone: no selection (fed in the wrong order, it would be a miss).
    chose(&wait(2), &[&wait(3)]);
    // Source 13 never ends: never decided.
    chose(&predicted(13, 2, 10), &[&predicted(10, 14, 10)]);
    assert_eq!(
        policy.misses.ordering_misses(),
        (0, 0),
        "no source has ended"
    );
    let finish = |policy: &mut GmbPredict, id, outputs: &[(u32, u64)]| {
        let outputs: Vec<_> = outputs.iter().map(|&(b, n)| (Ray, BlockId(b), n)).collect();
        policy.job_finished(&job(id, Ray, 1, 1000), device, &outputs);
    };
    finish(&mut policy, 10, &[(5, 30), (7, 60), (3, 1), (14, 900)]);
    finish(&mut policy, 11, &[(6, 80)]);
    finish(&mut policy, 12, &[(4, 70), (13, 5)]);
    assert_eq!(policy.misses.ordering_misses(), (3, 4));
    assert_eq!(figure(&policy, "mis_ordering_rate"), 0.75);
    assert_eq!(figure(&policy, "predicted_jobs"), 5.0);
}
