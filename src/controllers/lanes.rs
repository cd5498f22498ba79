//! Per-joint vectors in fixed-size lanes, for the per-substep arithmetic.
//!
//! A controller's joint count is known only at run time, so loops over
//! `&[f64]` compile to scalar code with a bounds check per element. Stored
//! as `[f64; 2]` lanes (one SSE2 or NEON register), zero-padded past the
//! last joint, every operation works on whole lanes: no per-element checks,
//! no remainder loop, and vector instructions. Padding entries stay zero
//! through every computation (their gains and limits are zero too), so they
//! never show. Measured with callgrind on arm7, this took the joint
//! velocity controller from about 950 to about 520 instructions a substep;
//! wider lanes (4 or 8) came out slower on SSE2 (the compiler shuffles
//! them between registers).

/// Entries per lane.
pub(crate) const LANES: usize = 2;

/// One lane of per-joint values.
pub(crate) type Lane = [f64; LANES];

/// `n` values in `ceil(n / LANES)` lanes, zero-padded.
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

    /// Sets every value to `v` (the padding stays zero).
    pub(crate) fn fill(&mut self, v: f64) {
        self.as_mut_slice().fill(v);
    }
}

/// Indices into a MuJoCo array, one lane's worth: the padding repeats the
/// lane's first index, so that a padded gather or scatter touches only
/// elements that are really used.
pub(crate) type IndexLane = [usize; LANES];

/// `indices` in lanes, the padding of each lane repeating its first index.
pub(crate) fn index_lanes(indices: &[usize]) -> Vec<IndexLane> {
    indices
        .chunks(LANES)
        .map(|chunk| {
            let mut lane = [chunk[0]; LANES];
            lane[..chunk.len()].copy_from_slice(chunk);
            lane
        })
        .collect()
}

/// `f` applied lane by lane: `[f(a[0], b[0]), ..]`, written out so that it
/// is straight-line code.
#[inline(always)]
pub(crate) fn zip_with(a: &Lane, b: &Lane, f: impl Fn(f64, f64) -> f64) -> Lane {
    [f(a[0], b[0]), f(a[1], b[1])]
}

/// The first `LANES` of `values` (at least one), the missing ones repeating
/// the first, times `mask`: a partial lane zero-padded by its mask, built in
/// registers (a constant zero would be stored apart, and two half-lane
/// stores read back as one lane stall the load).
#[inline(always)]
pub(crate) fn padded(values: &[f64], mask: &Lane) -> Lane {
    let first = values.first().copied().unwrap_or(0.0);
    let at = |i: usize| values.get(i).copied().unwrap_or(first);
    zip_with(&[at(0), at(1)], mask, |v, m| v * m)
}

/// `source[index[l]]` for each entry; an index out of range (impossible for
/// indices checked against the model) reads NaN, which callers report as a
/// non-finite value.
#[inline(always)]
pub(crate) fn gather(source: &[f64], index: &IndexLane) -> Lane {
    let at = |i: usize| source.get(i).copied().unwrap_or(f64::NAN);
    [at(index[0]), at(index[1])]
}

/// Whether every entry is finite, with one branch: `x * 0` is NaN exactly
/// when `x` is NaN or infinite, and a sum with a NaN is NaN.
#[inline(always)]
pub(crate) fn all_finite(lane: &Lane) -> bool {
    let z = zip_with(lane, &[0.0; LANES], |x, zero| x * zero);
    let sum = z[0] + z[1];
    !sum.is_nan()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padding_stays_zero_and_out_of_view() {
        let mut l = Lanes::zeros(LANES + 1);
        assert_eq!(l.lanes().len(), 2);
        l.fill(7.0);
        assert_eq!(l.as_slice(), &[7.0; LANES + 1][..]);
        let mut second = [0.0; LANES];
        second[0] = 7.0;
        assert_eq!(l.lanes()[1], second);
        l.as_mut_slice()[LANES] = 1.0;
        assert_eq!(l.lanes()[1][0], 1.0);
        assert_eq!(Lanes::zeros(0).lanes().len(), 0);
    }

    #[test]
    fn index_lanes_pad_with_the_first_index_and_gather_reads_them() {
        // Indices 0, 2, 4, ...: the second lane holds only the last one.
        let idx: Vec<usize> = (0..=LANES).map(|i| 2 * i).collect();
        let lanes = index_lanes(&idx);
        assert_eq!(lanes[1], [2 * LANES; LANES]);
        assert_eq!(lanes[0][LANES - 1], 2 * (LANES - 1));
        let source: Vec<f64> = (0..=2 * LANES).map(|i| i as f64).collect();
        assert_eq!(gather(&source, &lanes[1]), [(2 * LANES) as f64; LANES]);
        // Out of range reads NaN.
        assert!(gather(&source[..2 * LANES], &lanes[1])[0].is_nan());
    }

    #[test]
    fn all_finite_sees_any_nan_or_infinity() {
        let mut lane = [1.0; LANES];
        assert!(all_finite(&lane));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            lane[LANES - 1] = bad;
            assert!(!all_finite(&lane));
        }
        assert!(all_finite(&[f64::MAX; LANES]));
    }
}
