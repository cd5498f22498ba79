//! robosuite's `RingBuffer` (`robosuite.utils.buffers`), one joint's column.

/// The last `LENGTH` values pushed, and their mean: one column of
/// robosuite's `RingBuffer(dim, length)`. robosuite keeps one buffer of
/// `dim` columns per controller; here each joint's [`Pid`](super::Pid)
/// keeps its own column, which gives the same numbers.
///
/// [`mean`](Self::mean) sums the held slots in storage order and then
/// divides, as numpy's `mean(axis=0)` over robosuite's buffer does, so the
/// numbers agree to the last bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingBuffer<const LENGTH: usize> {
    slots: [f64; LENGTH],
    /// The slot the next push writes (robosuite's `ptr`).
    next: usize,
    /// How many slots hold a value (robosuite's `_size`).
    len: usize,
}

impl<const LENGTH: usize> Default for RingBuffer<LENGTH> {
    fn default() -> Self {
        RingBuffer {
            slots: [0.0; LENGTH],
            next: 0,
            len: 0,
        }
    }
}

impl<const LENGTH: usize> RingBuffer<LENGTH> {
    /// An empty buffer.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stores `value` in the next slot, overwriting the oldest once full
    /// (robosuite's `push`).
    pub fn push(&mut self, value: f64) {
        if let Some(slot) = self.slots.get_mut(self.next) {
            *slot = value;
            self.next = if self.next + 1 == LENGTH {
                0
            } else {
                self.next + 1
            };
            self.len = (self.len + 1).min(LENGTH);
        }
    }

    /// The mean of the values held (robosuite's `average`); NaN when empty.
    pub fn mean(&self) -> f64 {
        let held = &self.slots[..self.len];
        held.iter().sum::<f64>() / held.len() as f64
    }

    /// The values held, in storage order (not the order they were pushed
    /// in, once the buffer has wrapped).
    pub fn values(&self) -> &[f64] {
        &self.slots[..self.len]
    }

    /// Number of values held (at most `LENGTH`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether nothing was pushed since construction or [`clear`](Self::clear).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Empties the buffer.
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Every slot (held or not), the next slot to write and how many are
    /// held: what a snapshot saves.
    pub(crate) fn raw(&self) -> (&[f64; LENGTH], usize, usize) {
        (&self.slots, self.next, self.len)
    }

    /// A buffer from [`raw`](Self::raw)'s parts, if they are of one that
    /// pushes can reach (`next < LENGTH`, `len <= LENGTH`, and until full
    /// `next == len`).
    pub(crate) fn from_raw(slots: [f64; LENGTH], next: usize, len: usize) -> Option<Self> {
        let reachable = next < LENGTH && len <= LENGTH && (len == LENGTH || next == len);
        reachable.then_some(RingBuffer { slots, next, len })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_the_held_values_then_of_the_last_length() {
        let mut rb = RingBuffer::<3>::new();
        assert!(rb.mean().is_nan());
        rb.push(1.0);
        rb.push(2.0);
        assert_eq!((rb.len(), rb.mean()), (2, 1.5));
        rb.push(3.0);
        rb.push(4.0);
        // The 1 was overwritten: slots hold 4, 2, 3.
        assert_eq!(rb.values(), &[4.0, 2.0, 3.0]);
        assert_eq!(rb.mean(), 3.0);
        rb.clear();
        assert!(rb.is_empty());
    }

    #[test]
    fn from_raw_takes_only_what_pushes_reach() {
        let mut rb = RingBuffer::<3>::new();
        rb.push(1.0);
        rb.push(2.0);
        let (slots, next, len) = rb.raw();
        assert_eq!(RingBuffer::from_raw(*slots, next, len), Some(rb));
        assert_eq!(RingBuffer::<3>::from_raw([0.0; 3], 1, 2), None);
        assert_eq!(RingBuffer::<3>::from_raw([0.0; 3], 3, 3), None);
        assert_eq!(RingBuffer::<3>::from_raw([0.0; 3], 0, 4), None);
        assert!(RingBuffer::<3>::from_raw([0.0; 3], 1, 3).is_some());
    }

    #[test]
    fn sums_in_storage_order_as_numpy_does() {
        // (a + b) + c differs from a + (b + c) here; numpy adds the rows of
        // robosuite's buffer first to last.
        let (a, b, c) = (1e16, -1e16, 1.0);
        let mut rb = RingBuffer::<3>::new();
        for v in [a, b, c] {
            rb.push(v);
        }
        assert_eq!(rb.mean(), ((a + b) + c) / 3.0);
        assert_ne!(rb.mean(), (a + (b + c)) / 3.0);
    }
}
