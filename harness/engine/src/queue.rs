//! [`RayQueue`]: rays of one kind waiting for one block, as segments in order.

/// Items in the first segment a queue opens, and the most in any.
const SEGMENT_ITEMS: (usize, usize) = (32, 1024);

/// Rays (work items of one kind) waiting for one block, in order. They are kept as segments
/// that are filled and never grown: pushed to, a full one is set aside and a larger one
/// opened; a job's output is parted into segments of exactly their rays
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
        match self.segments.last_mut() {
            Some(open) if open.len() < open.capacity() => open.push(item),
            last => {
                let items =
                    (last.map_or(0, |s| s.capacity()) * 2).clamp(SEGMENT_ITEMS.0, SEGMENT_ITEMS.1);
                let mut open = Vec::with_capacity(items);
                open.push(item);
                self.segments.push(open);
            }
        }
        self.len += 1;
    }

    /// Moves `items` (emptied, its room kept) to the ends of `queues`, each to the queue
    /// `queue_of` names, in order. Each queue that gets any gets one new segment of exactly
    /// its items, counted first: nothing is grown, copied again or left with room, where
    /// pushing a job's output ray by ray would open segments that double until the last
    /// holds up to twice its rays (and copying that one to its size would allocate again).
    pub fn part_into(
        items: &mut Vec<T>,
        queues: &mut [RayQueue<T>],
        queue_of: impl Fn(&T) -> usize,
    ) {
        let mut counts = vec![0usize; queues.len()];
        for item in items.iter() {
            counts[queue_of(item)] += 1;
        }
        // Filled here, side by side (one look-up an item), then handed to their queues.
        let mut parts: Vec<Vec<T>> = counts.iter().map(|&n| Vec::with_capacity(n)).collect();
        for item in items.drain(..) {
            parts[queue_of(&item)].push(item);
        }
        for (queue, part) in queues.iter_mut().zip(parts) {
            if !part.is_empty() {
                queue.len += part.len();
                queue.segments.push(part);
            }
        }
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
    fn parted_items_keep_their_order_in_exact_segments() {
        let mut queues: Vec<RayQueue<u32>> = (0..3).map(|_| RayQueue::new()).collect();
        queues[1].push(100);
        let mut items: Vec<u32> = (0..40).collect();
        RayQueue::part_into(&mut items, &mut queues, |&i| if i % 5 == 0 { 0 } else { 1 });
        assert!(
            items.is_empty() && items.capacity() >= 40,
            "emptied, its room kept"
        );
        assert!(queues[0].iter().copied().eq((0..40).step_by(5)));
        assert!(
            queues[1]
                .iter()
                .copied()
                .eq([100].into_iter().chain((0..40).filter(|i| i % 5 != 0)))
        );
        assert_eq!((queues[0].len(), queues[1].len()), (8, 33));
        assert!(
            queues[2].is_empty() && queues[2].segments().is_empty(),
            "no segment for none"
        );
        let last = queues[1].segments().last().unwrap();
        assert_eq!(
            (last.len(), last.capacity()),
            (32, 32),
            "one segment of exactly its items"
        );
    }
}
