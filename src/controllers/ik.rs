//! robosuite's `IKSolver` (`robosuite/utils/ik_utils.py`): damped least
//! squares over the reference sites' Jacobians, a nullspace pull towards
//! the zero posture, `max_dq` scaling and one Euler step into joint
//! position goals; what the WHOLE_BODY_IK composite runs once per policy
//! step (`docs/behaviour.md`, "Whole-body IK").
//!
//! [`IkSolver::solve`] reads the sim as left by `mj_step1` (robosuite's
//! solver reads the live `MjData` of its `MjSim`), and computes, for the
//! targets `(p_i, q_i)` of the sites `i` (world frame, after the input
//! frame's transform):
//!
//! ```text
//! twist_i = [0.95 (p_i - x_i) / dt ; quat2vel(q_i * conj(quat(R_i))) * (0.95 / dt)]
//! dq      = Jᵀ (J Jᵀ + damping² I)⁻¹ twist  +  (I - J⁺ J) (Kn ∘ (0 - q))
//! dq     *= max_dq / max|dq|                 (when above max_dq)
//! dq[t]  *= max_dq_torso / max|dq[t]|        (t: robosuite's torso indexes)
//! q_des   = clip(q + dq dt, jnt_range)
//! ```
//!
//! with `J` the sites' `[jacp; jacr]` stacked, restricted to the joints'
//! dofs. No allocation per solve (unless `J` is rank deficient, when
//! numpy's `pinv` is followed through an SVD).

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

use super::linalg::{cholesky_solve, pseudo_inverse, well_conditioned};

use super::end_effector::SiteState;
use super::orientation::{axis_angle_to_quat, matrix_to_quat, quat_to_matrix};
use crate::error::{ElementKind, Error, Result, Unusable};
use crate::sim::{JointType, MjSim};

/// robosuite's `solve(.., Kpos=0.95, Kori=0.95)` defaults, which
/// `WholeBody.set_goal` uses.
const K_POS: f64 = 0.95;
const K_ORI: f64 = 0.95;

/// How a site's target orientation is given (robosuite's
/// `ik_input_rotation_repr`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum IkRotation {
    /// `"axis_angle"`: a rotation vector (3 entries).
    #[default]
    #[serde(rename = "axis_angle")]
    AxisAngle,
    /// `"quat_wxyz"`: a quaternion `w, x, y, z` (4 entries), used as given.
    #[serde(rename = "quat_wxyz")]
    QuatWxyz,
}

impl IkRotation {
    /// The entries one orientation takes.
    pub fn dim(self) -> usize {
        match self {
            IkRotation::AxisAngle => 3,
            IkRotation::QuatWxyz => 4,
        }
    }
}

/// What [`IkSolver::new`] needs besides the model (robosuite's `IKSolver`
/// arguments as `WholeBodyIK` fills them).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct IkSettings {
    /// The reference sites (robosuite's `end_effector_sites`).
    pub sites: Vec<String>,
    /// The joints, in goal order (the actuation parts' joints).
    pub joints: Vec<String>,
    /// The nullspace gain of each joint (robosuite's `Kn`).
    pub nullspace_gains: Vec<f64>,
    /// `ik_pseudo_inverse_damping`.
    pub damping: f64,
    /// `ik_integration_dt`.
    pub integration_dt: f64,
    /// `ik_max_dq` (no scaling when not positive).
    pub max_dq: f64,
    /// `ik_max_dq_torso` (no scaling when not positive).
    pub max_dq_torso: f64,
    /// `ik_input_rotation_repr`.
    pub rotation: IkRotation,
    /// The body whose frame the targets are given in (robosuite's
    /// `ik_input_ref_frame`, `"base"` meaning `robot0_base`); `None`: the
    /// world.
    pub frame_body: Option<String>,
}

/// One joint the solver moves.
#[derive(Debug, Clone, PartialEq)]
struct IkJoint {
    qpos: usize,
    dof: usize,
    range: (f64, f64),
}

/// robosuite's `IKSolver`, with its buffers. See the module docs.
#[derive(Debug, Clone)]
pub struct IkSolver {
    sites: Vec<SiteState>,
    joints: Vec<IkJoint>,
    dofs: Vec<usize>,
    kn: Vec<f64>,
    /// robosuite's `torso_joint_ids`: the model ids of the joints named
    /// `*torso*`, used (faithfully) as indexes into `dq`.
    torso: Vec<usize>,
    damping: f64,
    dt: f64,
    max_dq: f64,
    max_dq_torso: f64,
    rotation: IkRotation,
    /// The input frame's pose in the world, as robosuite makes it from the
    /// body's model `pos` and `quat` (its rotation through `quat2mat`).
    frame: Option<(Vector3<f64>, Matrix3<f64>)>,
    // Buffers: J (m x n), J Jᵀ (+ damping² I), the twist, solves, dq, q_des.
    jac: DMatrix<f64>,
    jjt: DMatrix<f64>,
    gram: DMatrix<f64>,
    twist: DVector<f64>,
    y: DVector<f64>,
    w: DVector<f64>,
    pull: DVector<f64>,
    back: DVector<f64>,
    dq: DVector<f64>,
    q_des: Vec<f64>,
}

impl IkSolver {
    /// The solver for `settings` on `sim`'s model. Errors: an unknown site,
    /// joint or frame body, a joint that is not a hinge or slide, gains of
    /// another length than the joints, a non-finite or negative setting, a
    /// torso joint whose model id is beyond the goal vector (robosuite's
    /// `dq[torso_joint_ids]` would raise `IndexError`).
    pub(crate) fn new(sim: &MjSim, settings: &IkSettings) -> Result<IkSolver> {
        let model = sim.model();
        let invalid = |field: &str, reason: String| Error::Config {
            field: field.to_owned(),
            reason,
        };
        if settings.sites.is_empty() {
            return Err(invalid("ref_name", "no reference site".to_owned()));
        }
        if settings.joints.is_empty() {
            return Err(invalid(
                "actuation_part_names",
                "the actuation parts drive no joints".to_owned(),
            ));
        }
        let sites = (settings.sites.iter())
            .map(|name| SiteState::new(sim, model.site_id(name)?))
            .collect::<Result<Vec<_>>>()?;
        let mut joints = Vec::with_capacity(settings.joints.len());
        let mut torso = Vec::new();
        for name in &settings.joints {
            let id = model.joint_id(name)?;
            let found = model.joint_type(id)?;
            if !matches!(found, JointType::Hinge | JointType::Slide) {
                return Err(Error::UnusableElement {
                    kind: ElementKind::Joint,
                    id,
                    name: name.to_string(),
                    why: Unusable::IkJoint { found },
                });
            }
            joints.push(IkJoint {
                qpos: model.joint_qpos_addr(id)?,
                dof: model.joint_dof_addr(id)?,
                range: model.joint_range_stored(id)?,
            });
            if name.contains("torso") {
                torso.push(id);
            }
        }
        let n = joints.len();
        if settings.max_dq_torso > 0.0 {
            if let Some(&id) = torso.iter().find(|&&id| id >= n) {
                return Err(invalid(
                    "ik_max_dq_torso",
                    format!(
                        "robosuite's IKSolver scales dq[{id}] for torso joint {:?} (it indexes \
                         dq by model joint id), beyond the {n} joints it solves for; \
                         set ik_max_dq_torso to 0",
                        model.joint_name(id)?
                    ),
                ));
            }
        }
        if settings.nullspace_gains.len() != n {
            return Err(invalid(
                "nullspace_joint_weights",
                format!("{} gains for {n} joints", settings.nullspace_gains.len()),
            ));
        }
        for (field, v) in [
            ("ik_pseudo_inverse_damping", settings.damping),
            ("ik_integration_dt", settings.integration_dt),
            ("ik_max_dq", settings.max_dq),
            ("ik_max_dq_torso", settings.max_dq_torso),
        ] {
            if !v.is_finite() {
                return Err(invalid(field, format!("{v} is not a finite number")));
            }
        }
        if settings.integration_dt <= 0.0 {
            return Err(invalid(
                "ik_integration_dt",
                format!("{} is not positive", settings.integration_dt),
            ));
        }
        if let Some(w) = settings.nullspace_gains.iter().find(|w| !w.is_finite()) {
            return Err(invalid(
                "nullspace_joint_weights",
                format!("{w} is not a finite number"),
            ));
        }
        let frame = match &settings.frame_body {
            None => None,
            Some(body) => {
                let (pos, quat) = model.body_local_frame(model.body_id(body)?)?;
                // robosuite: quat2mat(np.roll(quat, -1)), x y z w.
                let rot = quat_to_matrix(&[quat[1], quat[2], quat[3], quat[0]]);
                Some((pos, rot))
            }
        };
        let m = 6 * sites.len();
        Ok(IkSolver {
            dofs: joints.iter().map(|j| j.dof).collect(),
            sites,
            joints,
            kn: settings.nullspace_gains.clone(),
            torso,
            damping: settings.damping,
            dt: settings.integration_dt,
            max_dq: settings.max_dq,
            max_dq_torso: settings.max_dq_torso,
            rotation: settings.rotation,
            frame,
            jac: DMatrix::zeros(m, n),
            jjt: DMatrix::zeros(m, m),
            gram: DMatrix::zeros(m, m),
            twist: DVector::zeros(m),
            y: DVector::zeros(m),
            w: DVector::zeros(m),
            pull: DVector::zeros(n),
            back: DVector::zeros(n),
            dq: DVector::zeros(n),
            q_des: vec![0.0; n],
        })
    }

    /// The length of the target vector (robosuite's `control_dim`): per
    /// site a position and an orientation.
    pub fn control_dim(&self) -> usize {
        self.sites.len() * (3 + self.rotation.dim())
    }

    /// How many joints the goals are for (the length of robosuite's
    /// `joint_names`, and of [`q_des`](Self::q_des)).
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// How orientations are given (robosuite's `input_rotation_repr`).
    pub fn rotation(&self) -> IkRotation {
        self.rotation
    }

    /// The joint velocities of the last solve, after the `max_dq` scalings
    /// (robosuite's `dq`).
    pub fn dq(&self) -> &[f64] {
        self.dq.as_slice()
    }

    /// The joint position goals of the last solve (robosuite's `q_des`).
    pub fn q_des(&self) -> &[f64] {
        &self.q_des
    }

    /// robosuite's `IKSolver.solve(target_action)`: the joint position
    /// goals for the targets `target` ([`control_dim`](Self::control_dim)
    /// entries: per site `x y z` then the orientation), written into
    /// `q_des` (one per joint). Reads the sim's current state.
    pub fn solve(&mut self, sim: &MjSim, target: &[f64], q_des: &mut [f64]) -> Result<()> {
        let per_site = 3 + self.rotation.dim();
        if target.len() != self.control_dim() || q_des.len() != self.joints.len() {
            return Err(Error::WrongLength {
                what: "IK targets or goals".to_owned(),
                expected: self.control_dim(),
                got: target.len(),
            });
        }
        let n = self.joints.len();
        for (i, site) in self.sites.iter_mut().enumerate() {
            site.update(sim)?;
            site.jacobian_into(&self.dofs, &mut self.jac, 6 * i);
            let t = &target[i * per_site..(i + 1) * per_site];
            let mut pos = Vector3::new(t[0], t[1], t[2]);
            let mut quat = match self.rotation {
                IkRotation::AxisAngle => {
                    let q = axis_angle_to_quat(&Vector3::new(t[3], t[4], t[5]));
                    [q[3], q[0], q[1], q[2]]
                }
                IkRotation::QuatWxyz => [t[3], t[4], t[5], t[6]],
            };
            if let Some((frame_pos, frame_rot)) = &self.frame {
                // X_W_goal = X_W_src @ make_pose(pos, quat2mat(quat)), then
                // mat2quat back (both robosuite's single-precision ones).
                let goal_rot = quat_to_matrix(&[quat[1], quat[2], quat[3], quat[0]]);
                pos = frame_rot * pos + frame_pos;
                let q = matrix_to_quat(&(frame_rot * goal_rot));
                quat = [q[3], q[0], q[1], q[2]].map(f64::from);
            }
            for r in 0..3 {
                self.twist[6 * i + r] = K_POS * (pos[r] - site.pos[r]) / self.dt;
            }
            let current = mat_to_quat(&site.ori);
            let error = mul_quat(&quat, &neg_quat(&current));
            let w = quat_to_vel(&error, 1.0);
            let gain = K_ORI / self.dt;
            for (r, w) in w.iter().enumerate() {
                self.twist[6 * i + 3 + r] = w * gain;
            }
        }
        let qpos = sim.qpos();
        for (c, joint) in self.joints.iter().enumerate() {
            let q = qpos.get(joint.qpos).copied().unwrap_or(f64::NAN);
            self.q_des[c] = q;
            // Kn * (q0 - q) with q0 = 0.
            self.pull[c] = self.kn[c] * (0.0 - q);
        }
        // dq = Jᵀ solve(J Jᵀ + damping² I, twist)
        let (m, jac) = (self.jac.nrows(), &self.jac);
        for r in 0..m {
            for k in 0..m {
                let mut s = 0.0;
                for c in 0..n {
                    s += jac[(r, c)] * jac[(k, c)];
                }
                self.jjt[(r, k)] = s;
            }
        }
        self.gram.copy_from(&self.jjt);
        let d2 = self.damping * self.damping;
        for k in 0..m {
            self.gram[(k, k)] += d2;
        }
        self.y.copy_from(&self.twist);
        if !cholesky_solve(&mut self.gram, &mut self.y) {
            // Only without damping, at a singular J: numpy's solve would
            // raise; the pseudo-inverse gives the least-squares answer.
            self.y = pseudo_inverse(&self.gram_damped())
                .map_or_else(|| DVector::from_element(m, f64::NAN), |p| &p * &self.twist);
        }
        transpose_times(&self.jac, &self.y, &mut self.dq);
        // dq_null = (I - pinv(J) J) pull = pull - pinv(J) (J pull), with
        // pinv(J) = Jᵀ (J Jᵀ)⁻¹ where numpy's pinv drops no singular value.
        for r in 0..m {
            let mut s = 0.0;
            for c in 0..n {
                s += self.jac[(r, c)] * self.pull[c];
            }
            self.w[r] = s;
        }
        self.gram.copy_from(&self.jjt);
        self.y.copy_from(&self.w);
        if well_conditioned(&self.jjt) && cholesky_solve(&mut self.gram, &mut self.y) {
            transpose_times(&self.jac, &self.y, &mut self.back);
        } else {
            // Rank deficient: numpy's pinv(J) through an SVD (allocates).
            self.back = pseudo_inverse(&self.jac)
                .map_or_else(|| DVector::from_element(n, f64::NAN), |p| &p * &self.w);
        }
        for c in 0..n {
            self.dq[c] += self.pull[c] - self.back[c];
        }
        if self.max_dq > 0.0 {
            let max = self.dq.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if max > self.max_dq {
                let scale = self.max_dq / max;
                self.dq.iter_mut().for_each(|v| *v *= scale);
            }
        }
        if !self.torso.is_empty() && self.max_dq_torso > 0.0 {
            let max = (self.torso.iter()).fold(0.0f64, |m, &t| m.max(self.dq[t].abs()));
            if max > self.max_dq_torso {
                let scale = self.max_dq_torso / max;
                for &t in &self.torso {
                    self.dq[t] *= scale;
                }
            }
        }
        for (c, joint) in self.joints.iter().enumerate() {
            let q = self.q_des[c] + self.dq[c] * self.dt;
            // np.clip(q_des, *jnt_range.T)
            self.q_des[c] = super::clip(q, joint.range.0, joint.range.1);
        }
        q_des.copy_from_slice(&self.q_des);
        Ok(())
    }

    /// `J Jᵀ + damping² I`, rebuilt (only on the rare fallback path).
    fn gram_damped(&self) -> DMatrix<f64> {
        let mut g = self.jjt.clone();
        for k in 0..g.nrows() {
            g[(k, k)] += self.damping * self.damping;
        }
        g
    }
}

/// `out = aᵀ v`.
fn transpose_times(a: &DMatrix<f64>, v: &DVector<f64>, out: &mut DVector<f64>) {
    for c in 0..a.ncols() {
        let mut s = 0.0;
        for r in 0..a.nrows() {
            s += a[(r, c)] * v[r];
        }
        out[c] = s;
    }
}

/// MuJoCo's `mju_mat2Quat` (`w, x, y, z`), normalised as `mju_normalize4`.
fn mat_to_quat(r: &Matrix3<f64>) -> [f64; 4] {
    let m = |i: usize, j: usize| r[(i, j)];
    let mut q = [0.0; 4];
    if m(0, 0) + m(1, 1) + m(2, 2) > 0.0 {
        q[0] = 0.5 * (1.0 + m(0, 0) + m(1, 1) + m(2, 2)).sqrt();
        q[1] = 0.25 * (m(2, 1) - m(1, 2)) / q[0];
        q[2] = 0.25 * (m(0, 2) - m(2, 0)) / q[0];
        q[3] = 0.25 * (m(1, 0) - m(0, 1)) / q[0];
    } else if m(0, 0) > m(1, 1) && m(0, 0) > m(2, 2) {
        q[1] = 0.5 * (1.0 + m(0, 0) - m(1, 1) - m(2, 2)).sqrt();
        q[0] = 0.25 * (m(2, 1) - m(1, 2)) / q[1];
        q[2] = 0.25 * (m(0, 1) + m(1, 0)) / q[1];
        q[3] = 0.25 * (m(0, 2) + m(2, 0)) / q[1];
    } else if m(1, 1) > m(2, 2) {
        q[2] = 0.5 * (1.0 - m(0, 0) + m(1, 1) - m(2, 2)).sqrt();
        q[0] = 0.25 * (m(0, 2) - m(2, 0)) / q[2];
        q[1] = 0.25 * (m(0, 1) + m(1, 0)) / q[2];
        q[3] = 0.25 * (m(1, 2) + m(2, 1)) / q[2];
    } else {
        q[3] = 0.5 * (1.0 - m(0, 0) - m(1, 1) + m(2, 2)).sqrt();
        q[0] = 0.25 * (m(1, 0) - m(0, 1)) / q[3];
        q[1] = 0.25 * (m(0, 2) + m(2, 0)) / q[3];
        q[2] = 0.25 * (m(1, 2) + m(2, 1)) / q[3];
    }
    let norm = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if norm < MJ_MINVAL {
        return [1.0, 0.0, 0.0, 0.0];
    }
    if (norm - 1.0).abs() > MJ_MINVAL {
        q.iter_mut().for_each(|v| *v /= norm);
    }
    q
}

/// MuJoCo's `mjMINVAL`.
const MJ_MINVAL: f64 = 1e-15;

/// MuJoCo's `mju_negQuat`: the conjugate.
fn neg_quat(q: &[f64; 4]) -> [f64; 4] {
    [q[0], -q[1], -q[2], -q[3]]
}

/// MuJoCo's `mju_mulQuat`.
fn mul_quat(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// MuJoCo's `mju_quat2Vel`: the angular velocity that turns by `q` in
/// `dt`.
fn quat_to_vel(q: &[f64; 4], dt: f64) -> [f64; 3] {
    let mut axis = [q[1], q[2], q[3]];
    let sin_half = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if sin_half < MJ_MINVAL {
        axis = [1.0, 0.0, 0.0];
    } else {
        axis.iter_mut().for_each(|v| *v /= sin_half);
    }
    let mut speed = 2.0 * sin_half.atan2(q[0]);
    if speed > std::f64::consts::PI {
        speed -= 2.0 * std::f64::consts::PI;
    }
    speed /= dt;
    axis.map(|v| v * speed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mujocos_quaternion_helpers() {
        // A quarter turn about z.
        let r = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let q = mat_to_quat(&r);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (q[0] - h).abs() < 1e-15 && (q[3] - h).abs() < 1e-15,
            "{q:?}"
        );
        let w = quat_to_vel(&q, 0.5);
        assert!((w[2] - std::f64::consts::PI).abs() < 1e-14, "{w:?}");
        let one = mul_quat(&q, &neg_quat(&q));
        assert!((one[0] - 1.0).abs() < 1e-15 && one[1..].iter().all(|v| v.abs() < 1e-15));
        // Each branch of mat2Quat: half turns about x, y, z.
        for (r, k) in [
            (
                Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0),
                1,
            ),
            (
                Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
                2,
            ),
            (
                Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0),
                3,
            ),
        ] {
            let q = mat_to_quat(&r);
            assert_eq!(q[k], 1.0, "{q:?}");
        }
    }
}
