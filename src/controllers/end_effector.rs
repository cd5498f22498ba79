//! The end-effector state: one site's pose, velocity and Jacobian, read
//! from the sim the way robosuite's controllers read them
//! (`Controller.update_reference_data`: `site_xpos`, `site_xmat`,
//! `mj_jacSite`, `J · qvel`), and the same in a base frame. The
//! operational space controller reads its end effector and its base frame
//! through it, and the whole-body IK (robosuite's `IKSolver`) its
//! reference sites.

use nalgebra::{Dim, Matrix, Matrix3, StorageMut, Vector3};

use crate::error::Result;
use crate::sim::MjSim;

/// A site's state as of the sim's last `mj_step1` / `mj_forward`, in world
/// coordinates: robosuite's `ref_pos`, `ref_ori_mat`, `J_pos`, `J_ori`,
/// `ref_pos_vel`, `ref_ori_vel` of one site. Buffers are allocated once,
/// in [`new`](Self::new); [`update`](Self::update) does not allocate.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SiteState {
    site: usize,
    nv: usize,
    /// Position in the world (`site_xpos`).
    pub pos: Vector3<f64>,
    /// Orientation in the world (`site_xmat`).
    pub ori: Matrix3<f64>,
    /// Linear velocity, `jacp · qvel` over all dofs (`ref_pos_vel`).
    pub lin_vel: Vector3<f64>,
    /// Angular velocity, `jacr · qvel` (`ref_ori_vel`).
    pub ang_vel: Vector3<f64>,
    /// Translational Jacobian, `3 x nv` row-major (`J_pos`).
    jacp: Vec<f64>,
    /// Rotational Jacobian, `3 x nv` row-major (`J_ori`).
    jacr: Vec<f64>,
}

impl SiteState {
    /// The state of site `site` of `sim`'s model (zero until the first
    /// [`update`](Self::update)).
    pub(crate) fn new(sim: &MjSim, site: usize) -> Result<SiteState> {
        sim.model().name(crate::ElementKind::Site, site)?;
        let nv = sim.model().nv();
        Ok(SiteState {
            site,
            nv,
            pos: Vector3::zeros(),
            ori: Matrix3::identity(),
            lin_vel: Vector3::zeros(),
            ang_vel: Vector3::zeros(),
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
        })
    }

    /// Reads pose, Jacobians and velocity from `sim` (as left by
    /// `mj_step1` or `mj_forward`).
    pub(crate) fn update(&mut self, sim: &MjSim) -> Result<()> {
        self.pos = sim.site_xpos(self.site)?.coords;
        self.ori = *sim.site_xmat(self.site)?.matrix();
        sim.site_jacobian(self.site, &mut self.jacp, &mut self.jacr)?;
        let qvel = sim.qvel();
        self.lin_vel = jac_times(&self.jacp, qvel, self.nv);
        self.ang_vel = jac_times(&self.jacr, qvel, self.nv);
        Ok(())
    }

    /// Writes `[jacp; jacr]` restricted to the columns `dofs` into rows
    /// `row .. row + 6` of `out` (one column of `out` per entry of `dofs`):
    /// robosuite's `J_full[:, qvel_index]`, or one site's block of the
    /// IK's stacked Jacobian. A dof beyond the model's is written as NaN.
    pub(crate) fn jacobian_into<R: Dim, C: Dim, S: StorageMut<f64, R, C>>(
        &self,
        dofs: &[usize],
        out: &mut Matrix<f64, R, C, S>,
        row: usize,
    ) {
        for (c, &dof) in dofs.iter().enumerate() {
            for r in 0..3 {
                let at = |jac: &[f64]| jac.get(r * self.nv + dof).copied().unwrap_or(f64::NAN);
                out[(row + r, c)] = at(&self.jacp);
                out[(row + r + 3, c)] = at(&self.jacr);
            }
        }
    }
}

/// A world point in the frame at `frame_pos` with orientation `frame_ori`
/// (robosuite's `world_to_origin_frame`: `Rᵀ p + (-(Rᵀ o))`, in that order
/// of operations).
pub(crate) fn point_in_frame(
    p: &Vector3<f64>,
    frame_pos: &Vector3<f64>,
    frame_ori: &Matrix3<f64>,
) -> Vector3<f64> {
    let rt = frame_ori.transpose();
    rt * p + (-(rt * frame_pos))
}

/// `jac (3 x nv, row-major) · qvel`.
fn jac_times(jac: &[f64], qvel: &[f64], nv: usize) -> Vector3<f64> {
    let mut out = Vector3::zeros();
    for r in 0..3 {
        let mut s = 0.0;
        for k in 0..nv.min(qvel.len()) {
            s += jac[r * nv + k] * qvel[k];
        }
        out[r] = s;
    }
    out
}
