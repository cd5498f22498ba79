//! Per-joint vectors stored in fixed-size lanes, for the per-substep
//! arithmetic.
//!
//! A controller's joint count is only known at run time, so loops over
//! `&[f64]` compile to scalar code with a bounds check per element. Stored as
//! `[f64; 4]` lanes, zero-padded past the last joint, every loop body works
//! on whole lanes of known size, which the compiler turns into SIMD with no
//! remainder loop. The padding entries stay zero through every computation
//! (gains and limits are zero there too), so they never show.

/// Entries per lane.
pub(crate) const LANES: usize = 4;

/// One lane of per-joint values.
pub(crate) type Lane = [f64; LANES];

/// `n` values in `ceil(n / 4)` lanes, zero-padded.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Lanes {
    n: usize,
    lanes: Vec<Lane>,
}

impl Lanes {
    /// `n` zeros.
    pub(crate) fn zeros(n: usize) -> Self {
        Lanes {
            n,
            lanes: vec![[0.0; LANES]; n.div_ceil(LANES)],
        }
    }

    /// A copy of `values`.
    pub(crate) fn from_slice(values: &[f64]) -> Self {
        let mut out = Lanes::zeros(values.len());
        out.as_mut_slice().copy_from_slice(values);
        out
    }

    /// The `n` values (without the padding).
    pub(crate) fn as_slice(&self) -> &[f64] {
        &self.lanes.as_flattened()[..self.n]
    }

    /// The `n` values, mutable (the padding stays out of reach).
    pub(crate) fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.lanes.as_flattened_mut()[..self.n]
    }

    /// The lanes, padding included.
    pub(crate) fn lanes(&self) -> &[Lane] {
        &self.lanes
    }

    /// The lanes, mutable. Callers keep the padding at zero.
    pub(crate) fn lanes_mut(&mut self) -> &mut [Lane] {
        &mut self.lanes
    }

    /// Copies `other`'s values (of the same length, as built).
    pub(crate) fn copy_from(&mut self, other: &Lanes) {
        for (a, b) in self.lanes.iter_mut().zip(&other.lanes) {
            *a = *b;
        }
    }

    /// Sets every value to `v` (the padding stays zero).
    pub(crate) fn fill(&mut self, v: f64) {
        self.as_mut_slice().fill(v);
    }
}

/// `f` applied lane by lane: `[f(a[0], b[0]), ..]`, written out so that it
/// compiles to vector instructions.
#[inline(always)]
pub(crate) fn zip_with(a: &Lane, b: &Lane, f: impl Fn(f64, f64) -> f64) -> Lane {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2]), f(a[3], b[3])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_stays_zero_and_out_of_view() {
        let mut l = Lanes::from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(l.lanes().len(), 2);
        assert_eq!(l.as_slice(), &[1.0, 2.0, 3.0, 4.0, 5.0]);
        l.fill(7.0);
        assert_eq!(l.lanes()[1], [7.0, 0.0, 0.0, 0.0]);
        assert_eq!(Lanes::zeros(0).lanes().len(), 0);
    }
}
