//! The linear algebra the operational space controller and the IK solver
//! need, numpy's way where robosuite calls numpy (`pinv`'s cutoff), and
//! without allocating on the per-step path.

use nalgebra::constraint::{DimEq, ShapeConstraint};
use nalgebra::storage::{Storage, StorageMut};
use nalgebra::{DMatrix, DVector, Dim, Matrix, Matrix3, Matrix6, SMatrix, SVD};

/// `out = a b`, a column at a time: nalgebra's `mul_to` hands products
/// whose three sizes all pass 5 to matrixmultiply, which allocates its
/// packing buffers on every call; a matrix-vector product never does.
pub(crate) fn mul_to<R1: Dim, C1: Dim, R2: Dim, C2: Dim, SA, SB, SC>(
    a: &Matrix<f64, R1, C1, SA>,
    b: &Matrix<f64, R2, C2, SB>,
    out: &mut Matrix<f64, R1, C2, SC>,
) where
    SA: Storage<f64, R1, C1>,
    SB: Storage<f64, R2, C2>,
    SC: StorageMut<f64, R1, C2>,
    ShapeConstraint: DimEq<C1, R2>,
{
    for (column, mut out_column) in b.column_iter().zip(out.column_iter_mut()) {
        a.mul_to(&column, &mut out_column);
    }
}

/// numpy's `pinv` of the OSC's task-space inertia inverse `J M⁻¹ Jᵀ`
/// (6x6), which is symmetric positive semi-definite:
/// [`well_conditioned_inverse`] where numpy's cutoff drops no singular
/// value, else numpy's route (SVD, singular values at or below `1e-15`
/// times the largest dropped).
pub(crate) fn pinv6(m: &Matrix6<f64>) -> Matrix6<f64> {
    well_conditioned_inverse(m).unwrap_or_else(|| {
        let svd = SVD::new(*m, true, true);
        let cutoff = 1e-15 * svd.singular_values.max();
        svd.pseudo_inverse(cutoff)
            .unwrap_or_else(|_| Matrix6::zeros())
    })
}

/// [`pinv6`] for the position and orientation blocks (3x3).
pub(crate) fn pinv3(m: &Matrix3<f64>) -> Matrix3<f64> {
    well_conditioned_inverse(m).unwrap_or_else(|| {
        let svd = SVD::new(*m, true, true);
        let cutoff = 1e-15 * svd.singular_values.max();
        svd.pseudo_inverse(cutoff)
            .unwrap_or_else(|_| Matrix3::zeros())
    })
}

/// The inverse of a symmetric matrix by Cholesky, if it is positive
/// definite with a 1-norm condition number under `1e12`. Its 2-norm
/// condition number is then under `N · 1e12`, so numpy's `pinv` drops no
/// singular value and the pseudo-inverse is this inverse (the two agree
/// to rounding: `docs/behaviour.md`, "Operational space controller").
pub(crate) fn well_conditioned_inverse<const N: usize>(
    m: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>> {
    let norm1 = |a: &SMatrix<f64, N, N>| {
        (a.column_iter())
            .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let inverse = m.cholesky()?.inverse();
    (norm1(m) * norm1(&inverse) < 1e12).then_some(inverse)
}

/// Solves `a x = b` for symmetric positive definite `a` in place (`a`
/// becomes its Cholesky factor, `b` the solution); `false` when `a` is
/// not positive definite (then both are garbage).
pub(crate) fn cholesky_solve(a: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    let m = a.nrows();
    for j in 0..m {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..m {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    for i in 0..m {
        let mut s = b[i];
        for k in 0..i {
            s -= a[(i, k)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    for i in (0..m).rev() {
        let mut s = b[i];
        for k in i + 1..m {
            s -= a[(k, i)] * b[k];
        }
        b[i] = s / a[(i, i)];
    }
    true
}

/// Whether symmetric `a` is far enough from singular that numpy's
/// `pinv(J)` (cutoff `1e-15` of the largest singular value) drops nothing
/// and equals `Jᵀ (J Jᵀ)⁻¹`: the ratio of its smallest to largest diagonal
/// entry, a cheap bound away from the degenerate case, above `1e-12`.
pub(crate) fn well_conditioned(a: &DMatrix<f64>) -> bool {
    let (lo, hi) = (0..a.nrows().min(a.ncols()))
        .map(|k| a[(k, k)])
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    hi > 0.0 && lo > 1e-12 * hi
}

/// numpy's `pinv` (SVD, singular values at or below `1e-15 s_max`
/// dropped). Allocates: for the rank-deficient fallback only.
pub(crate) fn pseudo_inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let svd = a.clone().svd(true, true);
    let cutoff = 1e-15 * svd.singular_values.max();
    svd.pseudo_inverse(cutoff).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cholesky_solve_solves() {
        let mut a = DMatrix::from_row_slice(3, 3, &[4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0]);
        let a0 = a.clone();
        let x = DVector::from_row_slice(&[1.0, -2.0, 0.5]);
        let mut b = &a0 * &x;
        assert!(cholesky_solve(&mut a, &mut b));
        assert!((b - x).norm() < 1e-14);
        let mut singular = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(!cholesky_solve(&mut singular, &mut DVector::zeros(2)));
    }
}
