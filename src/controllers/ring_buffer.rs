//! robosuite's `RingBuffer` (`robosuite.utils.buffers`).

use super::lanes::{zip_with, Lane, LANES};

/// A ring buffer of `LENGTH` slots of `dim`-vectors whose average is taken
/// over the entries pushed so far (all `LENGTH` once full): robosuite's
/// `RingBuffer(dim, length)`, used with length 5 for the derivative term of
/// the velocity PID.
///
/// The average sums the slots in storage order and then divides, as numpy's
/// `mean(axis=0)` does, so the numbers agree to the last bit. The length is
/// a constant so that the controller's per-substep sum over the slots is
/// straight-line code (see the `lanes` module).
#[derive(Debug, Clone, PartialEq)]
pub struct RingBuffer<const LENGTH: usize = 5> {
    dim: usize,
    /// Per lane of elements (see `lanes`), its `LENGTH` slots side by side,
    /// so that the controller reads a lane's history with no index
    /// computation.
    buf: Vec<[Lane; LENGTH]>,
    ptr: usize,
    size: usize,
}

impl<const LENGTH: usize> RingBuffer<LENGTH> {
    /// An empty buffer of `LENGTH` slots of `dim` values each.
    pub fn new(dim: usize) -> Self {
        RingBuffer {
            dim,
            buf: vec![[[0.0; LANES]; LENGTH]; dim.div_ceil(LANES)],
            ptr: 0,
            size: 0,
        }
    }

    /// Stores `value` (of `dim` entries) in the next slot, overwriting the
    /// oldest once full. Extra entries are ignored, missing ones not written.
    pub fn push(&mut self, value: &[f64]) {
        if LENGTH == 0 {
            return;
        }
        for (i, &v) in value.iter().enumerate().take(self.dim) {
            if let Some(slot) = self.buf[i / LANES].get_mut(self.ptr) {
                slot[i % LANES] = v;
            }
        }
        self.commit_next();
    }

    /// Number of entries held (at most `LENGTH`).
    pub fn len(&self) -> usize {
        self.size
    }

    /// Whether nothing has been pushed since construction or [`clear`](Self::clear).
    pub fn is_empty(&self) -> bool {
        self.size == 0
    }

    /// The average of the held entries, per element, into `out` (`dim`
    /// entries; NaN when empty): robosuite's `average`. The slots are summed
    /// in storage order and then divided, as numpy's `mean(axis=0)` does, so
    /// the numbers agree to the last bit.
    pub fn average_into(&self, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(self.dim) {
            let slots = &self.buf[i / LANES][..self.size];
            let sum = slots
                .iter()
                .map(|slot| slot[i % LANES])
                .reduce(|s, v| s + v);
            *o = sum.map_or(f64::NAN, |sum| sum / self.size as f64);
        }
    }

    /// Every lane's slots, and the index among them of the next slot (that
    /// of [`push`](Self::push), always `< LENGTH`), for writing a lane at a
    /// time; [`commit_next`](Self::commit_next) then makes it the newest
    /// entry.
    #[inline(always)]
    pub(crate) fn lanes_and_next_slot(&mut self) -> (&mut [[Lane; LENGTH]], usize) {
        // The `min` (ptr is below LENGTH anyway) lets the compiler drop the
        // bounds checks of indexing a lane's slots with it.
        let next = self.ptr.min(LENGTH.saturating_sub(1));
        (&mut self.buf, next)
    }

    /// How many entries there are once the next slot is committed.
    #[inline(always)]
    pub(crate) fn len_after_commit(&self) -> usize {
        (self.size + 1).min(LENGTH)
    }

    /// Makes the slot of [`lanes_and_next_slot`](Self::lanes_and_next_slot)
    /// the newest entry.
    #[inline(always)]
    pub(crate) fn commit_next(&mut self) {
        if LENGTH > 0 {
            // (ptr + 1) % LENGTH, without a division.
            self.ptr = if self.ptr + 1 >= LENGTH {
                0
            } else {
                self.ptr + 1
            };
            self.size = (self.size + 1).min(LENGTH);
        }
    }

    /// Empties the buffer.
    pub fn clear(&mut self) {
        self.buf.fill([[0.0; LANES]; LENGTH]);
        self.ptr = 0;
        self.size = 0;
    }
}

/// The average over `held` entries of one lane's slots (NaN when 0).
///
/// All `LENGTH` slots are summed, in storage order: the slots not yet
/// pushed are still zero and `x + 0.0 == x`, so this is the sum of the held
/// ones (but for the sign of a zero sum), in code without a branch.
#[inline(always)]
pub(crate) fn average_lane<const LENGTH: usize>(slots: &[Lane; LENGTH], held: usize) -> Lane {
    let mut sum = [0.0; LANES];
    for (k, slot) in slots.iter().enumerate() {
        sum = if k == 0 {
            *slot
        } else {
            zip_with(&sum, slot, |s, v| s + v)
        };
    }
    let count = [held as f64; LANES];
    zip_with(&sum, &count, |s, c| s / c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_is_the_mean_of_the_held_slots_whole_or_by_lane() {
        // Two lanes: entries 0 and LANES are the first of each.
        let dim = LANES + 1;
        let entry = |first: f64, last: f64| {
            let mut v = vec![0.0; dim];
            (v[0], v[LANES]) = (first, last);
            v
        };
        let lane = |x: f64| {
            let mut l = [0.0; LANES];
            l[0] = x;
            l
        };
        let mut rb = RingBuffer::<3>::new(dim);
        let mut out = vec![0.0; dim];
        rb.average_into(&mut out);
        assert!(out.iter().all(|x| x.is_nan()));
        rb.push(&entry(1.0, -1.0));
        rb.push(&entry(2.0, -2.0));
        // Two held of three: the mean of those two, by both paths.
        rb.average_into(&mut out);
        assert_eq!(out, entry(1.5, -1.5));
        let held = rb.len();
        let (slots, _) = rb.lanes_and_next_slot();
        assert_eq!(average_lane(&slots[0], held), lane(1.5));
        assert_eq!(average_lane(&slots[1], held), lane(-1.5));
        rb.push(&entry(3.0, -3.0));
        rb.push(&entry(4.0, -4.0));
        // Slots hold 4, 2, 3 (the 1 was overwritten): mean 3.
        rb.average_into(&mut out);
        assert_eq!(out, entry(3.0, -3.0));
        // A lane at a time, as the controller does.
        let (slots, next) = rb.lanes_and_next_slot();
        assert_eq!(next, 1);
        (slots[0][next], slots[1][next]) = (lane(6.0), lane(0.0));
        assert_eq!(rb.len_after_commit(), 3);
        rb.commit_next();
        // Slots hold 4, 6, 3.
        rb.average_into(&mut out);
        assert_eq!((out[0], out[LANES]), (13.0 / 3.0, -7.0 / 3.0));
        let (slots, _) = rb.lanes_and_next_slot();
        assert_eq!(average_lane(&slots[0], 3), lane(13.0 / 3.0));
        assert_eq!(average_lane(&slots[1], 3), lane(-7.0 / 3.0));
    }
}
