//! The fixed-capacity circular queues of the ray-queue design.

use std::collections::VecDeque;

/// A FIFO ring buffer that never grows past the capacity it was created with.
///
/// `VecDeque` is std's ring buffer; this wrapper refuses pushes beyond the capacity, so the
/// storage is allocated once and the renderer's memory stays bounded.
#[derive(Debug)]
pub struct RingQueue<T> {
    items: VecDeque<T>,
    capacity: usize,
}

impl<T> RingQueue<T> {
    /// An empty queue holding at most `capacity` items (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        RingQueue {
            items: VecDeque::with_capacity(capacity),
            capacity,
        }
    }

    /// Adds `item` at the back, or hands it back when the queue is full.
    #[inline]
    pub fn push(&mut self, item: T) -> Result<(), T> {
        if self.items.len() >= self.capacity {
            return Err(item);
        }
        self.items.push_back(item);
        Ok(())
    }

    /// Takes the item at the front.
    #[inline]
    pub fn pop(&mut self) -> Option<T> {
        self.items.pop_front()
    }

    /// Hands every waiting item to `each` in front-to-back runs of at most `n` (at least 1),
    /// and empties the queue.
    #[inline(always)]
    pub fn drain_runs(&mut self, n: usize, mut each: impl FnMut(&[T])) {
        let (front, back) = self.items.as_slices();
        // One call site, so that `each` is inlined once.
        for part in [front, back] {
            for run in part.chunks(n.max(1)) {
                each(run);
            }
        }
        self.items.clear();
    }

    /// Items waiting.
    #[inline]
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether no items wait.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Whether a push would fail.
    #[inline]
    pub fn is_full(&self) -> bool {
        self.items.len() >= self.capacity
    }

    /// The fixed capacity.
    pub fn capacity(&self) -> usize {
        self.capacity
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_around_without_growing() {
        let mut q = RingQueue::new(3);
        for round in 0..10 {
            for i in 0..3 {
                assert!(q.push(round * 10 + i).is_ok());
            }
            assert_eq!(q.push(99), Err(99));
            for i in 0..3 {
                assert_eq!(q.pop(), Some(round * 10 + i));
            }
            assert!(q.is_empty());
        }
        assert_eq!(q.capacity(), 3);
        // Draining sees the items in FIFO order across the wrap, in runs of at most the length
        // asked for, and empties the queue.
        q.push(1).unwrap();
        q.push(2).unwrap();
        assert_eq!(q.pop(), Some(1));
        q.push(3).unwrap();
        q.push(4).unwrap();
        let mut runs = Vec::new();
        q.drain_runs(2, |run| runs.push(run.to_vec()));
        assert_eq!(runs.concat(), [2, 3, 4]);
        assert!(runs.iter().all(|run| run.len() <= 2));
        assert!(q.is_empty());
    }
}
