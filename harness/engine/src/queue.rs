//! [`RayQueue`]: rays of one kind waiting for one block, as segments in order.

/// Items in the first segment a queue opens, and the most in any.
const SEGMENT_ITEMS: (usize, usize) = (32, 1024);

/// Rays (work items of one kind) waiting for one block, in order. They are kept as segments
/// that are filled and never grown: a full one is set aside and a larger one opened, and
/// queues are joined by handing their segments on, so no ray is copied on its way from the
/// job that made it to the job that takes it.
#[derive(Debug)]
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

    /// Moves `other`'s rays to the end of these, segment by segment.
    pub fn append(&mut self, other: RayQueue<T>) {
        self.len += other.len;
        self.segments.extend(other.segments);
    }

    /// Returns the segments, in order.
    pub fn segments(&self) -> &[Vec<T>] {
        &self.segments
    }

    /// Returns the rays in order.
    pub fn iter(&self) -> impl Iterator<Item = &T> + '_ {
        self.segments.iter().flatten()
    }

    /// Returns the rays from index `start` on, in order.
    pub fn iter_from(&self, start: usize) -> impl Iterator<Item = &T> + '_ {
        let mut skip = start;
        let first = self
            .segments
            .iter()
            .position(|s| {
                if skip < s.len() {
                    true
                } else {
                    skip -= s.len();
                    false
                }
            })
            .unwrap_or(self.segments.len());
        let head = self.segments.get(first).map_or(&[][..], |s| &s[skip..]);
        let rest = self.segments.get(first + 1..).unwrap_or(&[]);
        head.iter().chain(rest.iter().flatten())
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
        for start in [0, 1, 31, 32, 95, 96, 100, 150, 151] {
            assert!(a.iter_from(start).copied().eq(start..151), "from {start}");
        }
        assert!(RayQueue::<u32>::new().iter_from(0).next().is_none());
    }
}
