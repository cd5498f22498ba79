//! robosuite's `RingBuffer` (`robosuite.utils.buffers`).

use super::lanes::{zip_with, Lane, LANES};

/// A fixed-length ring buffer of `dim`-vectors whose average is taken over
/// the entries pushed so far (all `length` once full): robosuite's
/// `RingBuffer`, used for the derivative term of the velocity PID.
///
/// The average sums the slots in storage order and then divides, as numpy's
/// `mean(axis=0)` does, so the numbers agree to the last bit.
#[derive(Debug, Clone, PartialEq)]
pub struct RingBuffer {
    dim: usize,
    length: usize,
    /// Lanes per slot: a slot is `dim` values zero-padded to whole lanes.
    lanes: usize,
    /// `length` slots, one after the other.
    buf: Vec<Lane>,
    ptr: usize,
    size: usize,
}

impl RingBuffer {
    /// An empty buffer of `length` slots of `dim` values each.
    pub fn new(dim: usize, length: usize) -> Self {
        let lanes = dim.div_ceil(LANES);
        RingBuffer {
            dim,
            length,
            lanes,
            buf: vec![[0.0; LANES]; lanes * length],
            ptr: 0,
            size: 0,
        }
    }

    /// Stores `value` (of `dim` entries) in the next slot, overwriting the
    /// oldest once full. Extra entries are ignored, missing ones not written.
    pub fn push(&mut self, value: &[f64]) {
        if self.length == 0 {
            return;
        }
        let start = self.ptr * self.lanes * LANES;
        let slot = &mut self.buf.as_flattened_mut()[start..start + self.dim];
        for (s, v) in slot.iter_mut().zip(value) {
            *s = *v;
        }
        self.advance();
    }

    /// [`push`](Self::push) of a whole slot of lanes (padding zero).
    pub(crate) fn push_lanes(&mut self, value: &[Lane]) {
        if self.length == 0 {
            return;
        }
        let start = self.ptr * self.lanes;
        let slot = &mut self.buf[start..start + self.lanes];
        for (s, v) in slot.iter_mut().zip(value) {
            *s = *v;
        }
        self.advance();
    }

    fn advance(&mut self) {
        self.ptr = (self.ptr + 1) % self.length;
        self.size = (self.size + 1).min(self.length);
    }

    /// Number of entries held (at most `length`).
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
        let dim = self.dim.min(out.len());
        let out = &mut out[..dim];
        if self.size == 0 {
            out.fill(f64::NAN);
            return;
        }
        let stride = self.lanes * LANES;
        let values = self.buf.as_flattened();
        for (i, o) in out.iter_mut().enumerate() {
            let mut sum = values[i];
            for slot in 1..self.size {
                sum += values[slot * stride + i];
            }
            *o = sum / self.size as f64;
        }
    }

    /// [`average_into`](Self::average_into) for whole lanes: `out` holds a
    /// slot's lanes; the padding comes out zero (NaN when empty).
    pub(crate) fn average_lanes_into(&self, out: &mut [Lane]) {
        let n = self.lanes.min(out.len());
        let out = &mut out[..n];
        if self.size == 0 {
            out.fill([f64::NAN; LANES]);
            return;
        }
        out.copy_from_slice(&self.buf[..n]);
        for slot in 1..self.size {
            let start = slot * self.lanes;
            for (o, v) in out.iter_mut().zip(&self.buf[start..start + n]) {
                *o = zip_with(o, v, |o, v| o + v);
            }
        }
        let count = [self.size as f64; LANES];
        for o in out.iter_mut() {
            *o = zip_with(o, &count, |o, c| o / c);
        }
    }

    /// Empties the buffer.
    pub fn clear(&mut self) {
        self.buf.fill([0.0; LANES]);
        self.ptr = 0;
        self.size = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn average_is_the_mean_of_the_held_slots_in_both_layouts() {
        let mut rb = RingBuffer::new(5, 3);
        let mut out = [0.0; 5];
        rb.average_into(&mut out);
        assert!(out.iter().all(|x| x.is_nan()));
        for k in 1..=4 {
            rb.push(&[k as f64, 0.0, 0.0, 0.0, -(k as f64)]);
        }
        // Slots hold 4, 2, 3 (the 1 was overwritten): mean 3.
        rb.average_into(&mut out);
        assert_eq!(out, [3.0, 0.0, 0.0, 0.0, -3.0]);
        let mut lanes = [[9.0; LANES]; 2];
        rb.average_lanes_into(&mut lanes);
        assert_eq!(lanes, [[3.0, 0.0, 0.0, 0.0], [-3.0, 0.0, 0.0, 0.0]]);
        rb.push_lanes(&[[6.0, 0.0, 0.0, 0.0], [0.0; LANES]]);
        // Slots hold 4, 6, 3.
        rb.average_into(&mut out);
        assert_eq!(out[0], 13.0 / 3.0);
        assert_eq!(out[4], -7.0 / 3.0);
    }
}
