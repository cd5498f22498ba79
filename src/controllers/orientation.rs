//! The orientation arithmetic of robosuite's operational space controller
//! (`docs/behaviour.md`, section "Operational space controller"): the
//! pieces of robosuite's `transform_utils` and `control_utils` it uses, and
//! scipy's `Rotation.from_rotvec(..).as_matrix()`, each computed the way
//! robosuite computes it, so that the numbers match.
//!
//! Several of robosuite's conversions work in single precision (they cast
//! their input to `float32`, and with numba, robosuite's default, the JIT
//! keeps numba's promotion rules). [`quat_to_matrix`] reproduces
//! robosuite's `quat2mat` bit for bit (its `float32` dot product sums the
//! single-precision squares in double precision, as OpenBLAS's `sdot`
//! does); [`matrix_to_quat`] solves the same 4x4 eigenproblem as
//! robosuite's `mat2quat` but in double precision before rounding, so it
//! agrees with LAPACK's single-precision `ssyevd` to a few `float32` units
//! in the last place, not bit for bit.
//!
//! Quaternions are `[x, y, z, w]`, robosuite's order. Matrices are
//! nalgebra's [`Matrix3`] (indexing `(row, column)` as numpy's `[row,
//! column]`).

use nalgebra::{Matrix3, Matrix4, Rotation3, SymmetricEigen, Vector3};

/// robosuite's `transform_utils.EPS`: four times the `float64` epsilon.
pub(crate) const EPS: f64 = f64::EPSILON * 4.0;

/// robosuite's `axisangle2quat`: the quaternion `[x, y, z, w]` of the
/// rotation by `|v|` about `v / |v|`; exactly `[0, 0, 0, 1]` for a zero
/// vector.
pub(crate) fn axis_angle_to_quat(v: &Vector3<f64>) -> [f64; 4] {
    let angle = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    // Python's math.isclose(angle, 0.0) with its defaults is angle == 0.
    if angle == 0.0 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let axis = v / angle;
    let s = (angle / 2.0).sin();
    [axis[0] * s, axis[1] * s, axis[2] * s, (angle / 2.0).cos()]
}

/// A `float32` dot product as numpy (OpenBLAS `sdot`) computes it: each
/// product in single precision, summed in order in double precision, the
/// sum rounded to single.
fn sdot(a: &[f32], b: &[f32]) -> f32 {
    let mut sum = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        sum += f64::from(y * x);
    }
    sum as f32
}

/// robosuite's `quat2mat` (numba-compiled), bit for bit: the quaternion is
/// cast to `float32`, normalised by `sqrt(2 / |q|^2)` in double precision,
/// its outer product taken in single precision; the diagonal entries are
/// `1 - a - b` in double precision, the others single-precision sums.
/// A quaternion of squared norm below [`EPS`] gives the identity.
pub(crate) fn quat_to_matrix(quat: &[f64; 4]) -> Matrix3<f64> {
    // robosuite reorders to [w, x, y, z].
    let mut q = [
        quat[3] as f32,
        quat[0] as f32,
        quat[1] as f32,
        quat[2] as f32,
    ];
    let n = sdot(&q, &q);
    if f64::from(n) < EPS {
        return Matrix3::identity();
    }
    let scale = (2.0 / f64::from(n)).sqrt();
    for x in &mut q {
        *x = (f64::from(*x) * scale) as f32;
    }
    let p = |a: usize, b: usize| q[a] * q[b];
    let diag = |a: usize, b: usize| 1.0 - f64::from(p(a, a)) - f64::from(p(b, b));
    let sum = |a: usize, b: usize, c: usize, d: usize| f64::from(p(a, b) + p(c, d));
    let diff = |a: usize, b: usize, c: usize, d: usize| f64::from(p(a, b) - p(c, d));
    Matrix3::new(
        diag(2, 3),
        diff(1, 2, 3, 0),
        sum(1, 3, 2, 0),
        sum(1, 2, 3, 0),
        diag(1, 3),
        diff(2, 3, 1, 0),
        diff(1, 3, 2, 0),
        sum(2, 3, 1, 0),
        diag(1, 2),
    )
}

/// robosuite's `mat2quat`: the unit quaternion `[x, y, z, w]` (with `w >=
/// 0`) of a rotation matrix, as the eigenvector of the largest eigenvalue
/// of robosuite's symmetric 4x4 matrix `K`, built in `float32` as robosuite
/// builds it. The eigenproblem is solved in double precision and the
/// result rounded to `float32` (robosuite: LAPACK in single precision), so
/// the two agree to a few `float32` units in the last place.
pub(crate) fn matrix_to_quat(m: &Matrix3<f64>) -> [f32; 4] {
    let f = |r: usize, c: usize| m[(r, c)] as f32;
    let (m00, m01, m02) = (f(0, 0), f(0, 1), f(0, 2));
    let (m10, m11, m12) = (f(1, 0), f(1, 1), f(1, 2));
    let (m20, m21, m22) = (f(2, 0), f(2, 1), f(2, 2));
    // The lower triangle, which is what numpy's eigh reads.
    let lower = [
        [m00 - m11 - m22, 0.0, 0.0, 0.0],
        [m01 + m10, m11 - m00 - m22, 0.0, 0.0],
        [m02 + m20, m12 + m21, m22 - m00 - m11, 0.0],
        [m21 - m12, m02 - m20, m10 - m01, m00 + m11 + m22],
    ];
    let k = Matrix4::from_fn(|r, c| {
        let (r, c) = if r >= c { (r, c) } else { (c, r) };
        // `K /= 3.0` on a float32 array under numba: in double, rounded.
        f64::from((f64::from(lower[r][c]) / 3.0) as f32)
    });
    let eigen = SymmetricEigen::new(k);
    let mut best = 0;
    for i in 1..4 {
        if eigen.eigenvalues[i] > eigen.eigenvalues[best] {
            best = i;
        }
    }
    let v = eigen.eigenvectors.column(best);
    let sign = if v[3] < 0.0 { -1.0 } else { 1.0 };
    [
        (sign * v[0]) as f32,
        (sign * v[1]) as f32,
        (sign * v[2]) as f32,
        (sign * v[3]) as f32,
    ]
}

/// robosuite's `euler2mat`: the rotation matrix of extrinsic x-y-z Euler
/// angles `[ax, ay, az]` (`R = Rz(az) Ry(ay) Rx(ax)`), in robosuite's order
/// of operations.
pub(crate) fn euler_to_matrix(euler: &[f64; 3]) -> Matrix3<f64> {
    let (ai, aj, ak) = (-euler[2], -euler[1], -euler[0]);
    let (si, sj, sk) = (ai.sin(), aj.sin(), ak.sin());
    let (ci, cj, ck) = (ai.cos(), aj.cos(), ak.cos());
    let (cc, cs) = (ci * ck, ci * sk);
    let (sc, ss) = (si * ck, si * sk);
    Matrix3::new(
        cj * ci,
        cj * si,
        -sj,
        sj * cs - sc,
        sj * ss + cc,
        cj * sk,
        sj * cc + ss,
        sj * sc - cs,
        cj * ck,
    )
}

/// robosuite's `mat2euler` (axes `"sxyz"`): the Euler angles of a rotation
/// matrix, which robosuite reads in `float32` and returns in `float32`.
pub(crate) fn matrix_to_euler(m: &Matrix3<f64>) -> [f32; 3] {
    let f = |r: usize, c: usize| m[(r, c)] as f32;
    let cy = f64::from(f(0, 0) * f(0, 0) + f(1, 0) * f(1, 0)).sqrt();
    let d = |r: usize, c: usize| f64::from(f(r, c));
    let (ax, ay, az) = if cy > EPS {
        (
            d(2, 1).atan2(d(2, 2)),
            (-d(2, 0)).atan2(cy),
            d(1, 0).atan2(d(0, 0)),
        )
    } else {
        ((-d(1, 2)).atan2(d(1, 1)), (-d(2, 0)).atan2(cy), 0.0)
    };
    [ax as f32, ay as f32, az as f32]
}

/// robosuite's `unit_vector` of a quaternion, in `float32`.
fn unit_quat(q: &[f32; 4]) -> [f32; 4] {
    let s = f64::from(sdot(q, q)).sqrt() as f32;
    q.map(|x| x / s)
}

/// robosuite's `quat_slerp` (shortest path), in `float32` as robosuite
/// computes it.
pub(crate) fn quat_slerp(q0: &[f32; 4], q1: &[f32; 4], fraction: f64) -> [f32; 4] {
    let mut q0 = unit_quat(q0);
    let mut q1 = unit_quat(q1);
    if fraction == 0.0 {
        return q0;
    } else if fraction == 1.0 {
        return q1;
    }
    let mut d = sdot(&q0, &q1);
    if (f64::from(d.abs()) - 1.0).abs() < EPS {
        return q0;
    }
    if d < 0.0 {
        d = -d;
        q1 = q1.map(|x| -x);
    }
    let angle = f64::from(d.clamp(-1.0, 1.0)).acos();
    if angle.abs() < EPS {
        return q0;
    }
    let isin = 1.0 / angle.sin();
    let s0 = (((1.0 - fraction) * angle).sin() * isin) as f32;
    let s1 = ((fraction * angle).sin() * isin) as f32;
    for i in 0..4 {
        q0[i] = q0[i] * s0 + q1[i] * s1;
    }
    q0
}

/// robosuite's `control_utils.orientation_error(desired, current)`: the
/// small-angle rotation error `0.5 Σ_i current_i × desired_i` over the
/// matrices' columns.
pub(crate) fn orientation_error(desired: &Matrix3<f64>, current: &Matrix3<f64>) -> Vector3<f64> {
    let cross = |a: usize| {
        let (c, d) = (current.column(a), desired.column(a));
        Vector3::new(
            c[1] * d[2] - c[2] * d[1],
            c[2] * d[0] - c[0] * d[2],
            c[0] * d[1] - c[1] * d[0],
        )
    };
    (cross(0) + cross(1) + cross(2)) * 0.5
}

/// scipy's `Rotation.from_rotvec(v).as_matrix()` (scipy 1.17), which
/// robosuite's OSC uses for absolute orientation goals: the rotation by
/// `|v|` radians about `v`, through scipy's quaternion (with its Taylor
/// series below 1e-3 rad).
pub(crate) fn rotvec_to_matrix(v: &Vector3<f64>) -> Matrix3<f64> {
    let angle = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let scale = if angle <= 1e-3 {
        let angle2 = angle * angle;
        0.5 - angle2 / 48.0 + angle2 * angle2 / 3840.0
    } else {
        (angle / 2.0).sin() / angle
    };
    let (x, y, z, w) = (
        v[0] * scale,
        v[1] * scale,
        v[2] * scale,
        (angle / 2.0).cos(),
    );
    let (x2, y2, z2, w2) = (x * x, y * y, z * z, w * w);
    let (xy, zw, xz, yw, yz, xw) = (x * y, z * w, x * z, y * w, y * z, x * w);
    Matrix3::new(
        x2 - y2 - z2 + w2,
        2.0 * (xy - zw),
        2.0 * (xz + yw),
        2.0 * (xy + zw),
        -x2 + y2 - z2 + w2,
        2.0 * (yz - xw),
        2.0 * (xz - yw),
        2.0 * (yz + xw),
        -x2 - y2 + z2 + w2,
    )
}

/// robosuite's `LinearInterpolator` with `ori_interpolate="euler"`, as its
/// controller factory builds it for `OSC_POSE`: it ramps a 3-vector
/// (for the OSC, an orientation *error*) read as `sxyz` Euler angles, by
/// slerping from the previous goal's quaternion to the new goal's over
/// `total_steps` substeps (fraction `(step + 1) / total_steps`), and
/// returns the result as `float32` Euler angles.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct EulerSlerpInterpolator {
    total_steps: f64,
    step: f64,
    start: [f64; 3],
    goal: [f64; 3],
}

impl EulerSlerpInterpolator {
    /// An interpolator of `total_steps` substeps (already validated, as
    /// [`LinearInterpolator::total_steps`](super::LinearInterpolator::total_steps)
    /// gives it), at rest at zero.
    pub(crate) fn new(total_steps: usize) -> Self {
        EulerSlerpInterpolator {
            total_steps: total_steps as f64,
            step: 0.0,
            start: [0.0; 3],
            goal: [0.0; 3],
        }
    }

    /// Starts a new ramp from the previous goal to `goal`.
    pub(crate) fn set_goal(&mut self, goal: &[f64; 3]) {
        self.start = self.goal;
        self.goal = *goal;
        self.step = 0.0;
    }

    /// The next interpolated value (robosuite's `get_interpolated_goal`).
    pub(crate) fn next_value(&mut self) -> [f64; 3] {
        let x = matrix_to_quat(&euler_to_matrix(&self.start));
        let goal = matrix_to_quat(&euler_to_matrix(&self.goal));
        let q = quat_slerp(&x, &goal, (self.step + 1.0) / self.total_steps);
        let q = [q[0], q[1], q[2], q[3]].map(f64::from);
        let out = matrix_to_euler(&quat_to_matrix(&q)).map(f64::from);
        if self.step < self.total_steps - 1.0 {
            self.step += 1.0;
        }
        out
    }

    /// Back to rest at zero.
    pub(crate) fn reset(&mut self) {
        *self = Self::new(self.total_steps as usize);
    }

    /// The names of the arrays [`save`](Self::save) writes under `prefix`.
    pub(crate) fn fields(prefix: &str) -> [String; 3] {
        ["step", "start", "goal"].map(|f| format!("{prefix}.{f}"))
    }

    /// Saves the ramp (step, start, goal) into `into` under `prefix`.
    pub(crate) fn save(&self, into: &mut super::ControllerState, prefix: &str) {
        let [step, start, goal] = Self::fields(prefix);
        into.insert(&step, &[self.step]);
        into.insert(&start, &self.start);
        into.insert(&goal, &self.goal);
    }

    /// This interpolator with the ramp [`save`](Self::save) saved under
    /// `prefix`, checked.
    pub(crate) fn restored(
        &self,
        from: &super::ControllerState,
        prefix: &str,
    ) -> crate::Result<Self> {
        let [step, start, goal] = Self::fields(prefix);
        let three = |name: &str| -> crate::Result<[f64; 3]> {
            let v = from.get(name, 3)?;
            Ok([v[0], v[1], v[2]])
        };
        Ok(EulerSlerpInterpolator {
            total_steps: self.total_steps,
            step: from.get_index(&step, self.total_steps.max(1.0) as usize)? as f64,
            start: three(&start)?,
            goal: three(&goal)?,
        })
    }
}

/// `yaw(R)` of a rotation (`docs/behaviour.md` section 4): robosuite's
/// `mat2euler(R)[2]`, in f64 (robosuite computes it in f32).
pub fn yaw_of(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    let cy = (m[(0, 0)] * m[(0, 0)] + m[(1, 0)] * m[(1, 0)]).sqrt();
    if cy > 4.0 * f64::EPSILON {
        m[(1, 0)].atan2(m[(0, 0)])
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Numbers printed (repr) by robosuite 1.5.2 with numba, numpy 1.26.4
    // and scipy 1.17.1 in the recorder's environment.

    fn rows(m: &Matrix3<f64>) -> [f64; 9] {
        let mut out = [0.0; 9];
        for r in 0..3 {
            for c in 0..3 {
                out[3 * r + c] = m[(r, c)];
            }
        }
        out
    }

    #[test]
    fn quat_to_matrix_is_robosuites_bit_for_bit() {
        // T.quat2mat(T.axisangle2quat([0.1, -0.2, 0.3]))
        let m = quat_to_matrix(&axis_angle_to_quat(&Vector3::new(0.1, -0.2, 0.3)));
        let robosuite = [
            0.9357548039406538,
            -0.3029327392578125,
            -0.180540069937706,
            0.28316497802734375,
            0.950580617878586,
            -0.1273345798254013,
            0.21019171178340912,
            0.06803131848573685,
            0.9752903101034462,
        ];
        assert_eq!(rows(&m), robosuite);
    }

    #[test]
    fn rotvec_to_matrix_is_scipys() {
        let cases = [
            (
                Vector3::new(0.1, -0.2, 0.3),
                [
                    0.9357548032779188,
                    -0.30293271340263705,
                    -0.1805400766943977,
                    0.2831649605650737,
                    0.9505806179060914,
                    -0.12733457491763026,
                    0.21019170595074282,
                    0.06803131640494,
                    0.9752903089530457,
                ],
            ),
            // Below 1e-3 rad: scipy's Taylor series.
            (
                Vector3::new(1e-4, 2e-4, -3e-4),
                [
                    0.999999935000001,
                    0.0003000099929998834,
                    0.00019998499533350838,
                    -0.0002999899930001167,
                    0.9999999500000007,
                    -0.0001000299976663167,
                    -0.00020001499533315838,
                    9.996999766701669e-05,
                    0.9999999750000004,
                ],
            ),
        ];
        for (v, scipy) in cases {
            let m = rows(&rotvec_to_matrix(&v));
            for (a, b) in m.iter().zip(scipy) {
                assert!((a - b).abs() <= 2.0 * f64::EPSILON, "{m:?} vs {scipy:?}");
            }
        }
    }

    #[test]
    fn euler_conversions_are_robosuites() {
        let m = euler_to_matrix(&[0.3, -0.5, 1.1]);
        let robosuite = [
            0.39806804630419473,
            -0.7821080382182704,
            -0.479425538604203,
            0.7871374417857042,
            0.5596031262976837,
            -0.2593433800522308,
            0.4711225724274083,
            -0.274137479364328,
            0.8383866435942036,
        ];
        for (a, b) in rows(&m).iter().zip(robosuite) {
            assert!((a - b).abs() <= 2.0 * f64::EPSILON);
        }
        // T.mat2euler(Rotation.from_rotvec([0.3, -0.5, 1.1]).as_matrix()), float32.
        let e = matrix_to_euler(&rotvec_to_matrix(&Vector3::new(0.3, -0.5, 1.1)));
        assert_eq!(
            e,
            [
                -0.015248403884470463f64 as f32,
                -0.5529981255531311f64 as f32,
                1.134562611579895f64 as f32
            ]
        );
    }

    #[test]
    fn orientation_error_is_robosuites() {
        let e = orientation_error(
            &rotvec_to_matrix(&Vector3::new(0.3, -0.5, 1.1)),
            &Matrix3::identity(),
        );
        let robosuite = [0.22828929602812362, -0.3804821600468727, 0.83706075210312];
        for (a, b) in e.iter().zip(robosuite) {
            assert!((a - b).abs() <= 2.0 * f64::EPSILON);
        }
    }

    #[test]
    fn zero_rotation_is_exactly_identity() {
        let q = axis_angle_to_quat(&Vector3::zeros());
        assert_eq!(q, [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(quat_to_matrix(&q), Matrix3::identity());
        assert_eq!(matrix_to_quat(&Matrix3::identity()), [0.0, 0.0, 0.0, 1.0]);
    }
}
