//! [`RayQueue`]: rays of one kind waiting for one block, as segments in order.

use std::cell::Cell;

/// Items in the first segment a queue opens, and the most in any.
const SEGMENT_ITEMS: (usize, usize) = (32, 1024);

/// Most rays of a queue's share of a job's output put in one segment of their exact number
/// ([`RayQueue::part_into`]); a larger share is opened as pushes open it, its last segment
/// exact. The allocator holds more memory for large segments of arbitrary sizes than for the
/// sizes pushes open: peak resident of the kitchen's 1024x1024 x 8 frame with budge2009 at
/// 64: 1.11 GB (as with pushes alone); 256: 1.05 GB; 512: 1.02-1.03 GB; every share in one
/// segment, however large: 1.14-1.21 GB.
const PART_EXACT: usize = 512;

thread_local! {
    /// [`RayQueue::part_into`]'s count of the rays each queue has still to get, kept from call
    /// to call on this thread instead of allocated for each (taken out: a call nested on this
    /// thread finds it empty).
    static SHARES: Cell<Vec<usize>> = const { Cell::new(Vec::new()) };
}

/// Rays (work items of one kind) waiting for one block, in order. They are kept as segments
/// that are filled and never grown: pushed to, a full one is set aside and a larger one
/// opened; a job's output is parted into segments that hold just its rays
/// ([`RayQueue::part_into`]); and queues are joined by handing their segments on, so a ray is
/// not copied on its way from the job that parted it to the job that takes it.
#[derive(Clone, Debug)]
pub struct RayQueue<T> {
    segments: Vec<Vec<T>>,
    len: usize,
}

impl<T> Default for RayQueue<T> {
    fn default() -> Self {
        Self {
            segments: Vec::new(),
            len: 0,
        }
    }
}

impl<T> RayQueue<T> {
    /// Returns an empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    /// Returns a queue of one segment.
    pub fn from_vec(items: Vec<T>) -> Self {
        let len = items.len();
        let segments = if items.is_empty() {
            Vec::new()
        } else {
            vec![items]
        };
        Self { segments, len }
    }

    /// Returns the number of rays.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Returns true when it holds no ray.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Adds a ray at the end.
    #[inline]
    pub fn push(&mut self, item: T) {
        self.push_of(item, usize::MAX);
    }

    /// Adds a ray at the end, `left` rays (this one included) still to come. A segment it
    /// opens holds them all when they are at most [`PART_EXACT`], and otherwise twice the
    /// last one's rays (from [`SEGMENT_ITEMS`]'s least to its most) but no more than they are.
    #[inline]
    fn push_of(&mut self, item: T, left: usize) {
        match self.segments.last_mut() {
            Some(open) if open.len() < open.capacity() => open.push(item),
            last => {
                let items = if left <= PART_EXACT {
                    left
                } else {
                    (last.map_or(0, |s| s.capacity()) * 2)
                        .clamp(SEGMENT_ITEMS.0, SEGMENT_ITEMS.1)
                        .min(left)
                };
                let mut open = Vec::with_capacity(items);
                open.push(item);
                self.segments.push(open);
            }
        }
        self.len += 1;
    }

    /// Moves `items` (emptied, its room kept) to the ends of `queues`, each to the queue
    /// `queue_of` names, in order. The rays each queue gets are counted first, so that the
    /// segments opened for them hold no more: once any room left in the queue's last segment
    /// is filled, a share of at most `PART_EXACT` (512) rays in one segment of its size, a
    /// larger one in segments opened as [`RayQueue::push`] opens them, the last exact. Pushed
    /// without the count, a job's output would hold up to twice its rays, and giving the room
    /// back would copy each queue's last segment to one of its size.
    pub fn part_into(
        items: &mut Vec<T>,
        queues: &mut [RayQueue<T>],
        queue_of: impl Fn(&T) -> usize,
    ) {
        let mut left = SHARES.take();
        left.clear();
        left.resize(queues.len(), 0);
        for item in items.iter() {
            left[queue_of(item)] += 1;
        }
        for item in items.drain(..) {
            let q = queue_of(&item);
            queues[q].push_of(item, left[q]);
            left[q] -= 1;
        }
        SHARES.set(left);
    }

    /// Moves `other`'s rays to the end of these, segment by segment.
    pub fn append(&mut self, other: RayQueue<T>) {
        self.len += other.len;
        self.segments.extend(other.segments);
    }

    /// Keeps the rays `keep` returns true for (it may change them), in order.
    pub fn retain_mut(&mut self, mut keep: impl FnMut(&mut T) -> bool) {
        for segment in &mut self.segments {
            segment.retain_mut(&mut keep);
        }
        self.segments.retain(|s| !s.is_empty());
        self.len = self.segments.iter().map(Vec::len).sum();
    }

    /// Splits the queue into consecutive queues of whole segments, each of at least `items`
    /// rays but the last, in order: a job that takes them one after another can drop each
    /// when it is done, giving back its input's memory while its output grows.
    pub fn into_waves(self, items: usize) -> impl Iterator<Item = RayQueue<T>> {
        let mut segments = self.segments.into_iter();
        std::iter::from_fn(move || {
            let mut wave = RayQueue::new();
            while wave.len < items.max(1) {
                let Some(segment) = segments.next() else {
                    break;
                };
                wave.len += segment.len();
                wave.segments.push(segment);
            }
            (!wave.is_empty()).then_some(wave)
        })
    }

    /// Returns the segments, in order.
    pub fn segments(&self) -> &[Vec<T>] {
        &self.segments
    }

    /// Returns the rays in order.
    pub fn iter(&self) -> impl Iterator<Item = &T> + '_ {
        self.segments.iter().flatten()
    }

    /// Returns the rays in runs of `n` (the last may be shorter), each run as the slices of
    /// the segments it spans, in order: fixed-size tasks over the queue, cut in one pass.
    pub fn runs(&self, n: usize) -> Vec<Vec<&[T]>> {
        let mut runs: Vec<Vec<&[T]>> = Vec::with_capacity(self.len.div_ceil(n.max(1)));
        let mut room = 0;
        for segment in &self.segments {
            let mut rest = &segment[..];
            while !rest.is_empty() {
                if room == 0 {
                    runs.push(Vec::new());
                    room = n.max(1);
                }
                let (head, tail) = rest.split_at(room.min(rest.len()));
                runs.last_mut().expect("a run is open").push(head);
                room -= head.len();
                rest = tail;
            }
        }
        runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_keep_their_order_across_segments_and_joins() {
        let mut a = RayQueue::new();
        (0..100).for_each(|i| a.push(i));
        assert_eq!(
            a.segments().len(),
            3,
            "segments of 32 and 64, then one of 128"
        );
        let mut b = RayQueue::from_vec((100..150).collect());
        b.push(150);
        a.append(b);
        assert_eq!(a.len(), 151);
        assert!(a.iter().copied().eq(0..151));
        for n in [1, 7, 32, 50, 151, 1000] {
            let runs = a.runs(n);
            assert_eq!(runs.len(), 151usize.div_ceil(n), "runs of {n}");
            for (k, run) in runs.iter().enumerate() {
                let start = k * n;
                let end = (start + n).min(151);
                assert!(
                    run.iter().copied().flatten().copied().eq(start..end),
                    "run {k} of {n}"
                );
            }
        }
        assert!(RayQueue::<u32>::new().runs(8).is_empty());
        let waves: Vec<RayQueue<_>> = a.into_waves(60).collect();
        assert_eq!(
            waves.iter().map(RayQueue::len).collect::<Vec<_>>(),
            [96, 55],
            "segments of 32 and 64, then a's last 4, b's 50 and its push"
        );
        assert!(waves.iter().flat_map(RayQueue::iter).copied().eq(0..151));
    }

    #[test]
    fn parted_items_keep_their_order_and_no_more_room() {
        let mut queues: Vec<RayQueue<u32>> = (0..3).map(|_| RayQueue::new()).collect();
        queues[1].push(u32::MAX);
        let mut items: Vec<u32> = (0..1400).collect();
        let queue_of = |&i: &u32| match i {
            _ if i < 200 && i % 20 == 0 => 0,
            _ if i < 200 => 1,
            _ => 2,
        };
        RayQueue::part_into(&mut items, &mut queues, queue_of);
        assert!(
            items.is_empty() && items.capacity() >= 1400,
            "emptied, its room kept"
        );
        for (q, queue) in queues.iter().enumerate() {
            let mine = (0..1400).filter(|i| queue_of(i) == q);
            let pushed = (q == 1).then_some(u32::MAX);
            assert!(
                queue.iter().copied().eq(pushed.into_iter().chain(mine)),
                "queue {q}"
            );
            assert_eq!(queue.len(), queue.iter().count());
        }
        let room = |q: &RayQueue<u32>| {
            q.segments()
                .iter()
                .map(|s| (s.len(), s.capacity()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            room(&queues[0]),
            [(10, 10)],
            "a few rays in one segment of their size"
        );
        assert_eq!(
            room(&queues[1]),
            [(32, 32), (159, 159)],
            "the pushed ray's segment filled, the 159 rays left in one of their size"
        );
        assert_eq!(
            room(&queues[2]),
            [
                (32, 32),
                (64, 64),
                (128, 128),
                (256, 256),
                (512, 512),
                (208, 208)
            ],
            "1,200 rays opened as pushes open them until the 208 left fit one segment"
        );
    }

    #[test]
    fn shares_at_the_parting_limits_get_their_segments() {
        let segments = |share: usize| {
            let mut queues = [RayQueue::new()];
            RayQueue::part_into(&mut (0..share).collect(), &mut queues, |_| 0);
            assert!(queues[0].iter().copied().eq(0..share), "a share of {share}");
            queues[0]
                .segments()
                .iter()
                .map(|s| (s.len(), s.capacity()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            segments(PART_EXACT),
            [(512, 512)],
            "at the limit: one segment"
        );
        assert_eq!(segments(PART_EXACT + 1), [(32, 32), (481, 481)], "past it");
        assert_eq!(
            segments(3000),
            [
                (32, 32),
                (64, 64),
                (128, 128),
                (256, 256),
                (512, 512),
                (1024, 1024),
                (984, 984)
            ],
            "doubling up to the largest segment, then the 984 left in one"
        );
    }
}
