//! robosuite's `RingBuffer` (`robosuite.utils.buffers`).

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
    buf: Vec<f64>,
    ptr: usize,
    size: usize,
}

impl RingBuffer {
    /// An empty buffer of `length` slots of `dim` values each.
    pub fn new(dim: usize, length: usize) -> Self {
        RingBuffer {
            dim,
            length,
            buf: vec![0.0; dim * length],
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
        let slot = &mut self.buf[self.ptr * self.dim..(self.ptr + 1) * self.dim];
        for (s, v) in slot.iter_mut().zip(value) {
            *s = *v;
        }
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
        out.copy_from_slice(&self.buf[..dim]);
        for slot in self.buf[self.dim..self.size * self.dim].chunks_exact(self.dim) {
            for (o, v) in out.iter_mut().zip(slot) {
                *o += v;
            }
        }
        let count = self.size as f64;
        for o in out.iter_mut() {
            *o /= count;
        }
    }

    /// Empties the buffer.
    pub fn clear(&mut self) {
        self.buf.fill(0.0);
        self.ptr = 0;
        self.size = 0;
    }
}
