//! Bounded live-data history: a fixed-capacity ring of samples per PID, so an hour (or a day)
//! of live data uses the same memory as the first minute.

use std::collections::VecDeque;

/// One sample: seconds since live data started, and the value in SI units.
pub type Sample = (f64, f64);

/// The last `capacity` samples of one series. Memory: `capacity * size_of::<Sample>()` bytes
/// of samples (16 bytes each) plus the `VecDeque` header, never more.
#[derive(Clone, Debug)]
pub struct History {
    samples: VecDeque<Sample>,
    capacity: usize,
}

/// Samples kept per PID: 10 minutes at 1 Hz, 1 minute at 10 Hz.
pub const DEFAULT_CAPACITY: usize = 600;

impl History {
    /// An empty history holding at most `capacity` samples (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        History {
            samples: VecDeque::with_capacity(capacity),
            capacity,
        }
    }

    /// Add a sample, dropping the oldest when full.
    pub fn push(&mut self, sample: Sample) {
        if self.samples.len() == self.capacity {
            self.samples.pop_front();
        }
        self.samples.push_back(sample);
    }

    /// The samples, oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &Sample> + ExactSizeIterator {
        self.samples.iter()
    }

    /// The samples as one contiguous slice (for the chart widget).
    pub fn to_vec(&self) -> Vec<Sample> {
        self.samples.iter().copied().collect()
    }

    /// The newest sample.
    pub fn last(&self) -> Option<Sample> {
        self.samples.back().copied()
    }

    /// Number of samples held.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Maximum number of samples.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Bytes of heap this history holds now (the `VecDeque` buffer).
    pub fn heap_bytes(&self) -> usize {
        self.samples.capacity() * core::mem::size_of::<Sample>()
    }

    /// (min, max) of the values held, or `None` when empty.
    pub fn range(&self) -> Option<(f64, f64)> {
        let mut it = self.samples.iter().map(|s| s.1);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_only_the_newest() {
        let mut h = History::new(3);
        for i in 0..5 {
            h.push((i as f64, i as f64 * 10.0));
        }
        assert_eq!(h.to_vec(), vec![(2.0, 20.0), (3.0, 30.0), (4.0, 40.0)]);
        assert_eq!(h.range(), Some((20.0, 40.0)));
        assert_eq!(h.last(), Some((4.0, 40.0)));
    }

    #[test]
    fn an_hour_at_10_hz_stays_bounded() {
        let mut h = History::new(DEFAULT_CAPACITY);
        let bytes_after_first_fill = {
            for i in 0..DEFAULT_CAPACITY {
                h.push((i as f64 * 0.1, 1.0));
            }
            h.heap_bytes()
        };
        for i in DEFAULT_CAPACITY..36_000 {
            h.push((i as f64 * 0.1, 1.0));
        }
        assert_eq!(h.len(), DEFAULT_CAPACITY);
        assert_eq!(h.heap_bytes(), bytes_after_first_fill);
        // 600 samples * 16 bytes, plus at most the allocator's rounding of VecDeque.
        assert!(
            h.heap_bytes() <= 2 * DEFAULT_CAPACITY * 16,
            "{}",
            h.heap_bytes()
        );
    }

    #[test]
    fn zero_capacity_is_one() {
        let mut h = History::new(0);
        h.push((0.0, 1.0));
        h.push((1.0, 2.0));
        assert_eq!(h.len(), 1);
        assert!(History::new(5).range().is_none());
    }
}
