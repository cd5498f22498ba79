//! robosuite's `OperationalSpaceController` (`OSC_POSE`, `OSC_POSITION`;
//! `docs/behaviour.md`, section "Operational space controller").

use nalgebra::{
    Cholesky, DMatrix, DVector, Dyn, Matrix3, Matrix6, OMatrix, Rotation3, UnitQuaternion, Vector3,
    Vector6, U6,
};

use super::end_effector::{point_in_frame, SiteState};
use super::linalg::{mul_to, pinv3, pinv6};
use super::orientation::{
    axis_angle_to_quat, orientation_error, quat_to_matrix, rotvec_to_matrix, EulerSlerpInterpolator,
};
use super::{clip, Bounds, ControllerState, ScalarOrList, Targets};
use super::{
    ActionScaler, Controller, ImpedanceMode, InputType, Interpolation, JointSet, LinearInterpolator,
};
use crate::config::{ControllerSettings, PartConfig, RobotClass, ARM_PARTS};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// Which of robosuite's two OSC types: robosuite's `type` key (its
/// factory turns it into the controller's `control_ori`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OscType {
    /// `"OSC_POSE"`: the action moves position and orientation (6 goal
    /// entries).
    #[default]
    Pose,
    /// `"OSC_POSITION"`: the action moves the position (3 goal entries);
    /// the orientation is held where it was at the last goal.
    Position,
}

impl OscType {
    /// robosuite's type name, `"OSC_POSE"` or `"OSC_POSITION"`.
    pub fn name(self) -> &'static str {
        match self {
            OscType::Pose => "OSC_POSE",
            OscType::Position => "OSC_POSITION",
        }
    }
    /// The type of robosuite's name, if it is one of the two.
    pub(crate) fn from_name(name: &str) -> Option<Self> {
        match name {
            "OSC_POSE" => Some(OscType::Pose),
            "OSC_POSITION" => Some(OscType::Position),
            _ => None,
        }
    }
    /// Goal entries of the action: 6 or 3.
    pub(crate) fn goal_dim(self) -> usize {
        match self {
            OscType::Pose => 6,
            OscType::Position => 3,
        }
    }
}

/// robosuite's `input_ref_frame`: the frame goals are expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputRefFrame {
    /// `"base"`: the robot base's frame (the controller's `origin_site`).
    #[default]
    Base,
    /// `"world"`: the world frame.
    World,
}

/// robosuite's goal update mode (`set_goal_update_mode`, which its
/// `HYBRID_MOBILE_BASE` composite controller switches each policy step): what
/// a delta action is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GoalUpdateMode {
    /// `"achieved"`: the end effector's current pose (robosuite's default).
    #[default]
    Achieved,
    /// `"desired"`: the previous goal.
    Desired,
}

/// Configuration of an [`OperationalSpaceController`]: the keyword
/// arguments of robosuite's `OperationalSpaceController`, with the defaults
/// of its constructor ([`robosuite_osc_pose_json`](Self::robosuite_osc_pose_json)
/// and [`robosuite_osc_position_json`](Self::robosuite_osc_position_json)
/// give the shipped json files).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OscConfig {
    /// Which OSC (robosuite's `type`, which config files give beside the
    /// settings; default `OSC_POSE`).
    #[serde(skip)]
    pub osc_type: OscType,
    /// `input_max` (default 1), one number or one per goal entry.
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default `[0.05, 0.05, 0.05, 0.5, 0.5, 0.5]`): metres
    /// and radians per policy step.
    pub output_max: ScalarOrList,
    /// `output_min` (default the negatives of `output_max`'s default).
    pub output_min: ScalarOrList,
    /// `kp` (default 150): stiffness, one number or six (x, y, z, ax, ay,
    /// az).
    pub kp: ScalarOrList,
    /// `damping_ratio` (default 1): `kd = 2 sqrt(kp) damping_ratio`.
    pub damping_ratio: ScalarOrList,
    /// `impedance_mode` (default fixed): which gains the action carries.
    pub impedance_mode: ImpedanceMode,
    /// `kp_limits` (default `[0, 300]`): the range action gains are
    /// clipped to.
    pub kp_limits: Bounds,
    /// `damping_ratio_limits` (default `[0, 100]`; the shipped json: `[0,
    /// 10]`).
    pub damping_ratio_limits: Bounds,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `position_limits` (default none). robosuite 1.5.2 does not implement
    /// it (see [`OperationalSpaceController`]): anything else is an error.
    pub position_limits: Option<Bounds>,
    /// `orientation_limits` (default none); as `position_limits`.
    pub orientation_limits: Option<Bounds>,
    /// `interpolation` (default none): `"linear"` ramps the position goal
    /// (and for `OSC_POSE` the orientation error) over `ramp_ratio` of the
    /// policy step.
    #[serde(deserialize_with = "super::vocabulary::deserialize_interpolation")]
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` of the interpolators (default 0.2).
    pub ramp_ratio: f64,
    /// `uncouple_pos_ori` (default true): position and orientation wrenches
    /// through their own task-space inertias instead of the full one.
    pub uncouple_pos_ori: bool,
    /// `input_type` (default delta): `"delta"` goals are scaled changes of
    /// position (m) and orientation (axis-angle, rad) from the
    /// [`GoalUpdateMode`]'s reference; `"absolute"` ones the goal position
    /// and axis-angle orientation themselves, unscaled and unclipped.
    pub input_type: InputType,
    /// `input_ref_frame` (default base).
    pub input_ref_frame: InputRefFrame,
    /// `use_torque_compensation` (default true): add `qfrc_bias`. robosuite
    /// 1.5.2's OSC ignores the key and always adds it; `false` here leaves
    /// it out.
    pub use_torque_compensation: bool,
    /// `lite_physics` (default true). No effect here: the controller reads
    /// the state the loop left after `mj_step1`, which is what robosuite's
    /// extra `mj_forward` for `false` would compute again.
    pub lite_physics: bool,
    /// Wiring for config files (not a key of robosuite's json files): the
    /// end-effector site, robosuite's `ref_name` (which its robot model
    /// supplies; default: robosuite's naming, `gripper0_<part>_grip_site`);
    /// [`OperationalSpaceController::new`] takes it as an argument instead.
    pub ref_name: Option<String>,
    /// Wiring for config files: the site whose frame is the base frame
    /// (robosuite's `{prefix}{part}_center`; default: robosuite's naming,
    /// `robot0_<part>_center`, else none: the world frame); `new` takes it
    /// as an argument.
    pub origin_site: Option<String>,
    /// Wiring (not a key of robosuite's json files): whether `set_goal`
    /// takes the base frame from the state it reads (`Some(true)`), as
    /// robosuite's `FixedBaseRobot.control` and `LeggedRobot.control` do
    /// (they call the composite's `update_state` first), or keeps the one
    /// of the last substep's `run_controller` (`Some(false)`), as
    /// robosuite's `WheeledRobot.control` does (it does not). Default
    /// `None`: robosuite's choice by robot class, which
    /// [`ControllerConfig::build`](crate::config::ControllerConfig::build)
    /// makes through [`ControllerSettings::for_robot`]: `false` on a model with robosuite's mobile base
    /// (`mobilebase<N>_` actuators: a `WheeledRobot`), else `true`.
    pub refresh_origin_at_goal: Option<bool>,
}

impl Default for OscConfig {
    fn default() -> Self {
        OscConfig {
            osc_type: OscType::Pose,
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: vec![0.05, 0.05, 0.05, 0.5, 0.5, 0.5].into(),
            output_min: vec![-0.05, -0.05, -0.05, -0.5, -0.5, -0.5].into(),
            kp: 150.0.into(),
            damping_ratio: 1.0.into(),
            impedance_mode: ImpedanceMode::Fixed,
            kp_limits: Bounds::new(0.0, 300.0),
            damping_ratio_limits: Bounds::new(0.0, 100.0),
            policy_freq: 20.0,
            position_limits: None,
            orientation_limits: None,
            interpolation: None,
            ramp_ratio: 0.2,
            uncouple_pos_ori: true,
            input_type: InputType::Delta,
            input_ref_frame: InputRefFrame::Base,
            use_torque_compensation: true,
            lite_physics: true,
            ref_name: None,
            origin_site: None,
            refresh_origin_at_goal: None,
        }
    }
}

impl OscConfig {
    /// robosuite's shipped `osc_pose.json`: the constructor's defaults
    /// with `damping_ratio_limits = [0, 10]`.
    pub fn robosuite_osc_pose_json() -> Self {
        OscConfig {
            damping_ratio_limits: Bounds::new(0.0, 10.0),
            ..Self::default()
        }
    }
    /// robosuite's shipped `osc_position.json`: as `osc_pose.json` with
    /// `type = OSC_POSITION` and three outputs of ±0.05 m.
    pub fn robosuite_osc_position_json() -> Self {
        OscConfig {
            osc_type: OscType::Position,
            output_max: vec![0.05; 3].into(),
            output_min: vec![-0.05; 3].into(),
            ..Self::robosuite_osc_pose_json()
        }
    }
}

/// What the controller reads from the simulator each time it updates
/// (robosuite's `Controller.update()` plus the base pose and velocity its
/// composite controller reads), all in world coordinates: robosuite's
/// `ref_pos`, `ref_ori_mat`, `J_full`, `mass_matrix`, `joint_pos`,
/// `joint_vel` and `torque_compensation` attributes, read through
/// [`OperationalSpaceController::state`].
#[derive(Debug, Clone, PartialEq)]
pub struct OscState {
    /// End-effector site position (`ref_pos`).
    pub ref_pos: Vector3<f64>,
    /// End-effector site orientation (`ref_ori_mat`).
    pub ref_ori: Matrix3<f64>,
    /// Its linear velocity, `jacp · qvel` over all dofs (`ref_pos_vel`).
    pub ref_pos_vel: Vector3<f64>,
    /// Its angular velocity, `jacr · qvel` (`ref_ori_vel`).
    pub ref_ori_vel: Vector3<f64>,
    /// The base frame's origin (robosuite's `{prefix}{part}_center` site).
    pub base_pos: Vector3<f64>,
    /// The base frame's orientation.
    pub base_ori: Matrix3<f64>,
    /// The base origin's linear velocity.
    pub base_pos_vel: Vector3<f64>,
    /// The base's angular velocity.
    pub base_ori_vel: Vector3<f64>,
    /// `[jacp; jacr]` of the site restricted to the controlled dofs
    /// (`J_full`, 6 x n).
    pub jacobian: OMatrix<f64, U6, Dyn>,
    /// The mass matrix restricted to the controlled dofs (n x n).
    pub mass_matrix: DMatrix<f64>,
    /// The controlled joints' positions.
    pub joint_pos: Vec<f64>,
    /// Their velocities.
    pub joint_vel: Vec<f64>,
    /// Their `qfrc_bias` entries (robosuite's `torque_compensation`).
    pub bias: Vec<f64>,
}

impl OscState {
    fn zeros(n: usize) -> Self {
        OscState {
            ref_pos: Vector3::zeros(),
            ref_ori: Matrix3::identity(),
            ref_pos_vel: Vector3::zeros(),
            ref_ori_vel: Vector3::zeros(),
            base_pos: Vector3::zeros(),
            base_ori: Matrix3::identity(),
            base_pos_vel: Vector3::zeros(),
            base_ori_vel: Vector3::zeros(),
            jacobian: OMatrix::<f64, U6, Dyn>::zeros(n),
            mass_matrix: DMatrix::zeros(n, n),
            joint_pos: vec![0.0; n],
            joint_vel: vec![0.0; n],
            bias: vec![0.0; n],
        }
    }
}

/// The nullspace posture gain of robosuite's `nullspace_torques`.
const NULLSPACE_KP: f64 = 10.0;

/// robosuite 1.5.2's `OperationalSpaceController` (`OSC_POSE`,
/// `OSC_POSITION`): end-effector impedance control in task space, plus
/// gravity/Coriolis compensation and a nullspace pull towards the posture
/// the controller started from.
///
/// [`set_goal`](Controller::set_goal) turns the action into a goal pose in
/// the input frame; every substep [`compute`](Controller::compute) computes,
/// as robosuite's `run_controller`:
/// `F = kp (x_goal - x) - kd (v - v_base)` (and the same for orientation
/// with robosuite's `orientation_error`), decoupled through the task-space
/// inertia `Λ = pinv(J M⁻¹ Jᵀ)` (position and orientation apart when
/// `uncouple_pos_ori`), `τ = Jᵀ F + qfrc_bias + Nᵀ M (10 (q₀ - q) - 2√10 q̇)`
/// with `N = I - M⁻¹ Jᵀ Λ J`. The torques are not clipped here; the loop
/// clips them to the actuators' ctrlrange, as robosuite's robot does.
///
/// Faithful quirks (see `docs/behaviour.md`): `reset_goal` stores the
/// world-frame pose as the goal even in the base frame; with interpolation
/// the interpolated position is used as a world position and the
/// orientation error is ramped open-loop from the error at `set_goal`; the
/// base pose `set_goal` uses is the one read at the previous `compute`;
/// `OSC_POSITION` holds the orientation of the last goal.
///
/// Differences from robosuite (the FIXes):
/// - `position_limits` and `orientation_limits` are configuration errors
///   (robosuite 1.5.2 raises `NotImplementedError` at the first delta
///   goal, and silently ignores them for absolute goals);
/// - a wrong-length or non-finite action, a non-finite state, or a mass
///   matrix that is not positive definite is an error that changes nothing;
/// - negative `kp`/`damping_ratio`, inverted limits, and `kp_limits` below
///   zero (robosuite: NaN gains) are configuration errors;
/// - `use_torque_compensation = false` is honoured (robosuite ignores it);
/// - [`reset`](Controller::reset) restores the configured gains and
///   interpolators as if just built.
///
/// ```
/// use mjcontrol::controllers::{Controller, JointSet, OperationalSpaceController, OscConfig};
/// use mjcontrol::MjSim;
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// sim.forward()?;
/// let joints = JointSet::from_joint_names(
///     &sim, &["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"])?;
/// let mut arm = OperationalSpaceController::new(
///     &sim, joints, "flange", Some("right_center"), OscConfig::robosuite_osc_pose_json())?;
/// arm.set_goal(&sim, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0])?; // 5 cm along the base's x
/// let mut torques = [0.0; 7];
/// arm.compute(&sim, &mut torques)?;
/// assert!((arm.goal_pos()[0] - sim.site_xpos(sim.model().site_id("flange")?)?.x - 0.05).abs() < 1e-12);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct OperationalSpaceController {
    joints: JointSet,
    config: OscConfig,
    /// The end effector (robosuite's `ref_name` site) and the base frame's
    /// site, read each update.
    eef: SiteState,
    origin: Option<SiteState>,
    scaler: ActionScaler,
    /// The configured gains (what `reset` restores) and the current ones.
    kp0: [f64; 6],
    kd0: [f64; 6],
    kp: [f64; 6],
    kd: [f64; 6],
    kp_min: [f64; 6],
    kp_max: [f64; 6],
    damping_min: [f64; 6],
    damping_max: [f64; 6],
    goal_pos: Vector3<f64>,
    goal_ori: Matrix3<f64>,
    goal_update_mode: GoalUpdateMode,
    interp_pos: Option<LinearInterpolator>,
    interp_ori: Option<EulerSlerpInterpolator>,
    /// The orientation at the last goal (`ori_ref`, with interpolation).
    ori_ref: Matrix3<f64>,
    /// The goal of the last substep in the world: the position steered to,
    /// the goal orientation as a quaternion (w, x, y, z).
    target_pose: [f64; 7],
    /// The base pose of the last update_origin (`origin_pos`, `origin_ori`).
    origin_pos: Vector3<f64>,
    origin_ori: Matrix3<f64>,
    initial_joint: Vec<f64>,
    state: OscState,
    // Buffers.
    mass_work: DMatrix<f64>,
    /// `Jᵀ`, `M⁻¹ Jᵀ` and `Jbar = M⁻¹ Jᵀ Λ`.
    jt: OMatrix<f64, Dyn, U6>,
    minv_jt: OMatrix<f64, Dyn, U6>,
    jbar: OMatrix<f64, Dyn, U6>,
    nullspace: DMatrix<f64>,
    /// The posture's joint accelerations, `M` times them, `Nᵀ` times that.
    posture: DVector<f64>,
    posture_torque: DVector<f64>,
    nullspace_torque: DVector<f64>,
    scaled: [f64; 6],
    torques: DVector<f64>,
    /// `control_limits`: (low, high).
    limits: (Vec<f64>, Vec<f64>),
}

impl OperationalSpaceController {
    /// Builds the controller for `joints` of `sim`'s model, steering site
    /// `ref_site` (robosuite's `ref_name`), with goals in the frame of site
    /// `origin_site` (robosuite's `{prefix}{part}_center` site, e.g.
    /// `robot0_right_center` on the arm's first link; `None`: the world
    /// frame, at rest). Reads the sim's current state: the joint
    /// positions become the nullspace posture (robosuite's
    /// `initial_joint`) and the current pose the goal (`reset_goal`).
    pub fn new(
        sim: &MjSim,
        joints: JointSet,
        ref_site: &str,
        origin_site: Option<&str>,
        config: OscConfig,
    ) -> Result<Self> {
        let n = super::check_joints(sim, &joints)?;
        let eef = SiteState::new(sim, sim.model().site_id(ref_site)?)?;
        let origin = origin_site
            .map(|o| SiteState::new(sim, sim.model().site_id(o)?))
            .transpose()?;
        let scaler = ActionScaler::new(
            config.osc_type.goal_dim(),
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        super::check_policy_freq(config.policy_freq)?;
        let kp = six(&config.kp, "kp")?;
        let damping = six(&config.damping_ratio, "damping_ratio")?;
        for (field, values) in [("kp", &kp), ("damping_ratio", &damping)] {
            if let Some(v) = values.iter().find(|v| **v < 0.0) {
                return Err(config_error(
                    field,
                    format!("{v} is negative; it must be >= 0"),
                ));
            }
        }
        let (kp_min, kp_max) = bounds(&config.kp_limits, "kp_limits")?;
        if let Some(v) = kp_min.iter().find(|v| **v < 0.0) {
            return Err(config_error(
                "kp_limits",
                format!("the minimum {v} is negative; gains must be >= 0"),
            ));
        }
        let (damping_min, damping_max) =
            bounds(&config.damping_ratio_limits, "damping_ratio_limits")?;
        for (field, given) in [
            ("position_limits", &config.position_limits),
            ("orientation_limits", &config.orientation_limits),
        ] {
            if given.is_some() {
                return Err(config_error(
                    field,
                    "robosuite 1.5.2's OSC does not implement it (NotImplementedError at the \
                     first delta goal; ignored for absolute goals); remove it or set it to null",
                ));
            }
        }
        let mut kd = [0.0; 6];
        for i in 0..6 {
            // robosuite's order: (2 * sqrt(kp)) * damping_ratio.
            kd[i] = 2.0 * kp[i].sqrt() * damping[i];
        }
        let (interp_pos, interp_ori) = match config.interpolation {
            None => (None, None),
            Some(Interpolation::Linear) => {
                let pos = LinearInterpolator::new(
                    3,
                    1.0 / sim.model().timestep(),
                    config.policy_freq,
                    config.ramp_ratio,
                )?;
                let ori = (config.osc_type == OscType::Pose)
                    .then(|| EulerSlerpInterpolator::new(pos.total_steps()));
                (Some(pos), ori)
            }
        };
        let (in_lo, in_hi) = scaler.input_limits();
        let limits = match config.impedance_mode {
            ImpedanceMode::Fixed => (in_lo.to_vec(), in_hi.to_vec()),
            ImpedanceMode::VariableKp => {
                ([&kp_min[..], in_lo].concat(), [&kp_max[..], in_hi].concat())
            }
            ImpedanceMode::Variable => (
                [&damping_min[..], &kp_min[..], in_lo].concat(),
                [&damping_max[..], &kp_max[..], in_hi].concat(),
            ),
        };
        let mut osc = OperationalSpaceController {
            joints,
            eef,
            origin,
            scaler,
            kp0: kp,
            kd0: kd,
            kp,
            kd,
            kp_min,
            kp_max,
            damping_min,
            damping_max,
            goal_pos: Vector3::zeros(),
            goal_ori: Matrix3::identity(),
            goal_update_mode: GoalUpdateMode::Achieved,
            interp_pos,
            interp_ori,
            ori_ref: Matrix3::identity(),
            target_pose: [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
            origin_pos: Vector3::zeros(),
            origin_ori: Matrix3::identity(),
            initial_joint: vec![0.0; n],
            state: OscState::zeros(n),
            mass_work: DMatrix::zeros(n, n),
            jt: OMatrix::<f64, Dyn, U6>::zeros(n),
            minv_jt: OMatrix::<f64, Dyn, U6>::zeros(n),
            jbar: OMatrix::<f64, Dyn, U6>::zeros(n),
            nullspace: DMatrix::zeros(n, n),
            posture: DVector::zeros(n),
            posture_torque: DVector::zeros(n),
            nullspace_torque: DVector::zeros(n),
            scaled: [0.0; 6],
            torques: DVector::zeros(n),
            limits,
            config,
        };
        osc.reset(sim)?;
        Ok(osc)
    }

    /// Reads the state the controller works on from `sim` (robosuite's
    /// `update()`, plus the base's pose and velocity): positions,
    /// velocities, Jacobians and mass matrix as left by `mj_step1` or
    /// `mj_forward`. A NaN or infinite value is an error, and then the
    /// previous state is partly overwritten but no goal or gain changes.
    pub fn update(&mut self, sim: &MjSim) -> Result<()> {
        let n = self.joints.len();
        let st = &mut self.state;
        // Reshaped through state_mut (the unit tests): back to the
        // controller's shape (this allocates, but only then).
        if st.jacobian.ncols() != n
            || st.mass_matrix.shape() != (n, n)
            || [st.joint_pos.len(), st.joint_vel.len(), st.bias.len()] != [n; 3]
        {
            *st = OscState::zeros(n);
        }
        self.eef.update(sim)?;
        st.ref_pos = self.eef.pos;
        st.ref_ori = self.eef.ori;
        st.ref_pos_vel = self.eef.lin_vel;
        st.ref_ori_vel = self.eef.ang_vel;
        match &mut self.origin {
            Some(origin) => {
                origin.update(sim)?;
                st.base_pos = origin.pos;
                st.base_ori = origin.ori;
                st.base_pos_vel = origin.lin_vel;
                st.base_ori_vel = origin.ang_vel;
            }
            None => {
                st.base_pos = Vector3::zeros();
                st.base_ori = Matrix3::identity();
                st.base_pos_vel = Vector3::zeros();
                st.base_ori_vel = Vector3::zeros();
            }
        }
        self.eef
            .jacobian_into(self.joints.dofs(), &mut st.jacobian, 0);
        let qvel = sim.qvel();
        for (c, joint) in self.joints.iter().enumerate() {
            st.joint_pos[c] = sim.qpos().get(joint.qpos).copied().unwrap_or(f64::NAN);
        }
        // Symmetric: row-major is column-major.
        sim.mass_matrix_block(self.joints.dofs(), st.mass_matrix.as_mut_slice())?;
        (self.joints).read_dofs(qvel, "qvel", &mut st.joint_vel)?;
        (self.joints).read_dofs(sim.qfrc_bias(), "qfrc_bias", &mut st.bias)?;
        self.check_state()
    }

    /// The state has the controller's shape and finite values (the unit
    /// tests write it through `state_mut`).
    fn check_state(&self) -> Result<()> {
        let st = &self.state;
        let n = self.joints.len();
        let shapes = [
            ("state.jacobian columns", n, st.jacobian.ncols()),
            ("state.mass_matrix rows", n, st.mass_matrix.nrows()),
            ("state.mass_matrix columns", n, st.mass_matrix.ncols()),
            ("state.joint_pos", n, st.joint_pos.len()),
            ("state.joint_vel", n, st.joint_vel.len()),
            ("state.bias", n, st.bias.len()),
        ];
        for (what, expected, got) in shapes {
            if expected != got {
                return Err(Error::WrongLength {
                    what: what.to_owned(),
                    expected,
                    got,
                });
            }
        }
        let groups: [(&str, &[f64]); 13] = [
            ("site position", st.ref_pos.as_slice()),
            ("site orientation", st.ref_ori.as_slice()),
            ("site velocity", st.ref_pos_vel.as_slice()),
            ("site angular velocity", st.ref_ori_vel.as_slice()),
            ("base position", st.base_pos.as_slice()),
            ("base orientation", st.base_ori.as_slice()),
            ("base velocity", st.base_pos_vel.as_slice()),
            ("base angular velocity", st.base_ori_vel.as_slice()),
            ("Jacobian", st.jacobian.as_slice()),
            ("mass matrix", st.mass_matrix.as_slice()),
            ("qpos", &st.joint_pos),
            ("qvel", &st.joint_vel),
            ("qfrc_bias", &st.bias),
        ];
        for (what, values) in groups {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(Error::NonFinite {
                    what: what.to_owned(),
                    index,
                    value,
                });
            }
        }
        Ok(())
    }

    /// The state of the last [`update`](Self::update): robosuite's
    /// `ref_pos`, `ref_ori_mat`, `J_full`, `mass_matrix`, `joint_pos`,
    /// `joint_vel` and `torque_compensation` ([`OscState`]).
    pub fn state(&self) -> &OscState {
        &self.state
    }

    /// The state, writable: to run the controller on a recorded state with
    /// [`set_goal_from_state`](Self::set_goal_from_state) and
    /// [`run_from_state`](Self::run_from_state) instead of reading a sim.
    /// Those check it: wrong shapes and non-finite values are errors. For
    /// the unit tests (the recorded robosuite states of `osc_golden`).
    #[cfg(test)]
    pub(crate) fn state_mut(&mut self) -> &mut OscState {
        &mut self.state
    }

    /// robosuite's `update_origin` from the current state's base pose.
    fn update_origin(&mut self) {
        self.origin_pos = self.state.base_pos;
        self.origin_ori = self.state.base_ori;
    }

    /// robosuite's `world_to_origin_frame`: a world point in the base frame.
    fn world_to_origin(&self, p: &Vector3<f64>) -> Vector3<f64> {
        point_in_frame(p, &self.origin_pos, &self.origin_ori)
    }

    /// robosuite's `goal_origin_to_eef_pose()[:3, :3]`: the end effector's
    /// orientation in the base frame.
    fn ori_in_origin(&self) -> Matrix3<f64> {
        self.origin_ori.transpose() * self.state.ref_ori
    }

    // Index loops over parallel arrays read as robosuite's vector formulas.
    #[allow(clippy::needless_range_loop)]
    /// robosuite's `set_goal` on the current [`state`](Self::state) (no
    /// sim read); `action` as for [`Controller::set_goal`]. A wrong length
    /// or non-finite entry is an error that changes nothing.
    pub(crate) fn set_goal_from_state(&mut self, action: &[f64]) -> Result<()> {
        let goal_dim = self.config.osc_type.goal_dim();
        check_values(self.config.osc_type.name(), action, self.control_dim())?;
        self.check_state()?;
        let goal_update = match self.config.impedance_mode {
            ImpedanceMode::Variable => {
                for i in 0..6 {
                    self.kp[i] = clip(action[6 + i], self.kp_min[i], self.kp_max[i]);
                    let damping = clip(action[i], self.damping_min[i], self.damping_max[i]);
                    self.kd[i] = 2.0 * self.kp[i].sqrt() * damping;
                }
                &action[12..]
            }
            ImpedanceMode::VariableKp => {
                for i in 0..6 {
                    self.kp[i] = clip(action[i], self.kp_min[i], self.kp_max[i]);
                    self.kd[i] = 2.0 * self.kp[i].sqrt();
                }
                &action[6..]
            }
            ImpedanceMode::Fixed => action,
        };
        match self.config.input_type {
            InputType::Delta => {
                let scaled = &mut self.scaled[..goal_dim];
                self.scaler.scale_into(goal_update.iter().copied(), scaled);
                let dpos = Vector3::new(scaled[0], scaled[1], scaled[2]);
                let dori = if goal_dim == 6 {
                    Vector3::new(scaled[3], scaled[4], scaled[5])
                } else {
                    Vector3::zeros()
                };
                self.goal_pos = self.compute_goal_pos(&dpos);
                self.goal_ori = self.compute_goal_ori(&dori);
            }
            InputType::Absolute => {
                self.goal_pos = Vector3::new(goal_update[0], goal_update[1], goal_update[2]);
                self.goal_ori = if goal_dim == 6 {
                    rotvec_to_matrix(&Vector3::new(
                        goal_update[3],
                        goal_update[4],
                        goal_update[5],
                    ))
                } else {
                    self.compute_goal_ori(&Vector3::zeros())
                };
            }
        }
        self.start_interpolators()
    }

    /// The interpolators ramp towards the new goal (end of robosuite's
    /// `set_goal` and `reset_goal`).
    fn start_interpolators(&mut self) -> Result<()> {
        if let Some(interp) = &mut self.interp_pos {
            interp.set_goal(self.goal_pos.as_slice())?;
        }
        if let Some(interp) = &mut self.interp_ori {
            self.ori_ref = self.state.ref_ori;
            let err = orientation_error(&self.goal_ori, &self.ori_ref);
            interp.set_goal(&[err[0], err[1], err[2]]);
        }
        Ok(())
    }

    /// robosuite's `compute_goal_pos` (without limits).
    fn compute_goal_pos(&self, delta: &Vector3<f64>) -> Vector3<f64> {
        match (self.goal_update_mode, self.config.input_ref_frame) {
            (GoalUpdateMode::Desired, _) => self.goal_pos + delta,
            (GoalUpdateMode::Achieved, InputRefFrame::Base) => {
                self.world_to_origin(&self.state.ref_pos) + delta
            }
            (GoalUpdateMode::Achieved, InputRefFrame::World) => self.state.ref_pos + delta,
        }
    }

    /// robosuite's `compute_goal_ori` (without limits): the axis-angle
    /// delta, through robosuite's single-precision `quat2mat`, rotates the
    /// reference orientation.
    fn compute_goal_ori(&self, delta: &Vector3<f64>) -> Matrix3<f64> {
        let rotation = quat_to_matrix(&axis_angle_to_quat(delta));
        let reference = match (self.goal_update_mode, self.config.input_ref_frame) {
            (GoalUpdateMode::Desired, _) => self.goal_ori,
            (GoalUpdateMode::Achieved, InputRefFrame::Base) => self.ori_in_origin(),
            (GoalUpdateMode::Achieved, InputRefFrame::World) => self.state.ref_ori,
        };
        rotation * reference
    }

    #[allow(clippy::needless_range_loop)]
    /// robosuite's `run_controller` on the current [`state`](Self::state)
    /// (no sim read; the base pose of the state becomes the origin first,
    /// as robosuite's composite controller's `update_state` does): the
    /// joint torques, unclipped. For the unit tests, as
    /// [`state_mut`](Self::state_mut).
    #[cfg(test)]
    pub(crate) fn run_from_state(&mut self) -> Result<&[f64]> {
        self.check_state()?;
        self.run_controller()
    }

    #[allow(clippy::needless_range_loop)]
    /// robosuite's `run_controller` on the current, checked
    /// [`state`](Self::state).
    fn run_controller(&mut self) -> Result<&[f64]> {
        self.update_origin();
        let frame = self.config.input_ref_frame;
        let desired_pos = match &mut self.interp_pos {
            Some(interp) => {
                let mut p = [0.0; 3];
                interp.next_into(&mut p);
                // Faithful: used as a world position whatever the frame.
                Vector3::from(p)
            }
            None => match frame {
                InputRefFrame::Base => self.origin_pos + self.origin_ori * self.goal_pos,
                InputRefFrame::World => self.goal_pos,
            },
        };
        let st = &self.state;
        let ori_err = match &mut self.interp_ori {
            // Faithful: the ramped error of set_goal, not the current one.
            Some(interp) => Vector3::from(interp.next_value()),
            None => {
                let desired_ori = match frame {
                    InputRefFrame::Base => self.origin_ori * self.goal_ori,
                    InputRefFrame::World => self.goal_ori,
                };
                orientation_error(&desired_ori, &st.ref_ori)
            }
        };
        let goal_ori = match frame {
            InputRefFrame::Base => self.origin_ori * self.goal_ori,
            InputRefFrame::World => self.goal_ori,
        };
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(goal_ori));
        self.target_pose = [
            desired_pos.x,
            desired_pos.y,
            desired_pos.z,
            q.w,
            q.i,
            q.j,
            q.k,
        ];
        let pos_err = desired_pos - st.ref_pos;
        let vel_pos_err = -(st.ref_pos_vel - st.base_pos_vel);
        let vel_ori_err = -(st.ref_ori_vel - st.base_ori_vel);
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for i in 0..3 {
            force[i] = pos_err[i] * self.kp[i] + vel_pos_err[i] * self.kd[i];
            torque[i] = ori_err[i] * self.kp[3 + i] + vel_ori_err[i] * self.kd[3 + i];
        }

        // opspace_matrices: M⁻¹ Jᵀ, Λ = pinv(J M⁻¹ Jᵀ) (full, position,
        // orientation), Jbar = M⁻¹ Jᵀ Λ, the nullspace N = I - Jbar J.
        self.state.jacobian.transpose_to(&mut self.jt);
        self.solve_mass_matrix()?;
        let n = self.joints.len();
        let j = &self.state.jacobian;
        let mut lambda_inv = Matrix6::zeros();
        mul_to(j, &self.minv_jt, &mut lambda_inv);
        let lambda_full = pinv6(&lambda_inv);
        let lambda_pos = pinv3(&lambda_inv.fixed_view::<3, 3>(0, 0).into_owned());
        let lambda_ori = pinv3(&lambda_inv.fixed_view::<3, 3>(3, 3).into_owned());
        mul_to(&self.minv_jt, &lambda_full, &mut self.jbar);
        mul_to(&self.jbar, j, &mut self.nullspace);
        self.nullspace.neg_mut();
        for i in 0..n {
            self.nullspace[(i, i)] += 1.0;
        }

        let wrench: Vector6<f64> = if self.config.uncouple_pos_ori {
            let f = lambda_pos * force;
            let t = lambda_ori * torque;
            Vector6::new(f[0], f[1], f[2], t[0], t[1], t[2])
        } else {
            lambda_full
                * Vector6::new(
                    force[0], force[1], force[2], torque[0], torque[1], torque[2],
                )
        };
        // τ = Jᵀ F (+ qfrc_bias), then nullspace_torques: Nᵀ M (kp (q₀ - q)
        // - kv q̇), kv = 2 √kp.
        self.jt.mul_to(&wrench, &mut self.torques);
        let st = &self.state;
        if self.config.use_torque_compensation {
            for (t, b) in self.torques.iter_mut().zip(&st.bias) {
                *t += b;
            }
        }
        let kv = NULLSPACE_KP.sqrt() * 2.0;
        for i in 0..n {
            self.posture[i] =
                NULLSPACE_KP * (self.initial_joint[i] - st.joint_pos[i]) - kv * st.joint_vel[i];
        }
        st.mass_matrix
            .mul_to(&self.posture, &mut self.posture_torque);
        self.nullspace
            .tr_mul_to(&self.posture_torque, &mut self.nullspace_torque);
        self.torques += &self.nullspace_torque;
        if let Some((i, &t)) = self
            .torques
            .iter()
            .enumerate()
            .find(|(_, t)| !t.is_finite())
        {
            return Err(Error::NonFinite {
                what: format!(
                    "OSC torque of joint {:?} (singular task-space inertia?)",
                    self.joints.get(i).map(|j| j.name.as_str()).unwrap_or("")
                ),
                index: i,
                value: t,
            });
        }
        Ok(self.torques.as_slice())
    }

    /// `minv_jt = M⁻¹ Jᵀ`, solved by Cholesky (robosuite inverts `M` by LU
    /// with `np.linalg.inv` and multiplies; the two agree to rounding).
    fn solve_mass_matrix(&mut self) -> Result<()> {
        self.mass_work.copy_from(&self.state.mass_matrix);
        let work = std::mem::replace(&mut self.mass_work, DMatrix::zeros(0, 0));
        let n = self.joints.len();
        match Cholesky::new(work) {
            Some(chol) => {
                self.minv_jt.copy_from(&self.jt);
                chol.solve_mut(&mut self.minv_jt);
                self.mass_work = chol.unpack_dirty();
                Ok(())
            }
            None => {
                self.mass_work = DMatrix::zeros(n, n);
                Err(Error::UnsupportedModel {
                    what: "mass matrix of the controlled joints".to_owned(),
                    reason: "it is not positive definite (massless or unconstrained links?)"
                        .to_owned(),
                })
            }
        }
    }

    /// The goal update mode (robosuite's `_goal_update_mode`, set by
    /// [`Controller::set_goal_update_mode`]).
    pub fn goal_update_mode(&self) -> GoalUpdateMode {
        self.goal_update_mode
    }

    /// robosuite's `reset_goal(goal_update_mode)`: reads the sim, and the
    /// goal becomes the end effector's current world pose (faithfully,
    /// also in the base frame), the interpolators ramp towards it, and the
    /// goal update mode becomes `mode`.
    pub fn reset_goal_with_mode(&mut self, sim: &MjSim, mode: GoalUpdateMode) -> Result<()> {
        self.update(sim)?;
        self.goal_ori = self.state.ref_ori;
        self.goal_pos = self.state.ref_pos;
        self.goal_update_mode = mode;
        self.start_interpolators()
    }

    /// The goal position, in the input frame (`goal_pos`).
    pub fn goal_pos(&self) -> &Vector3<f64> {
        &self.goal_pos
    }
    /// The goal orientation, in the input frame (`goal_ori`).
    pub fn goal_ori(&self) -> &Matrix3<f64> {
        &self.goal_ori
    }
    /// The current stiffness (`kp`: x, y, z, ax, ay, az).
    pub fn kp(&self) -> &[f64; 6] {
        &self.kp
    }
    /// The current damping gains (`kd`).
    pub fn kd(&self) -> &[f64; 6] {
        &self.kd
    }
    /// The nullspace posture (`initial_joint`).
    pub fn initial_joint(&self) -> &[f64] {
        &self.initial_joint
    }
    /// The torques of the last substep, unclipped (`torques`).
    pub fn torques(&self) -> &[f64] {
        self.torques.as_slice()
    }
    /// The configuration it was built with (robosuite's constructor
    /// arguments: `input_min` .. `output_max`, `kp`, `impedance_mode`,
    /// `input_type`, `input_ref_frame`, ...).
    pub fn config(&self) -> &OscConfig {
        &self.config
    }
    /// The controlled joints and their actuators (robosuite's
    /// `joint_index`, `qpos_index`, `qvel_index` and `actuator_index`).
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }
}

impl ControllerSettings for OscConfig {
    const TYPES: &'static [&'static str] = &["OSC_POSE", "OSC_POSITION"];
    const PARTS: &'static [&'static str] = ARM_PARTS;

    /// `OSC_POSITION` sets [`OscConfig::osc_type`].
    fn for_type(mut self, type_name: &str) -> Self {
        self.osc_type = OscType::from_name(type_name).unwrap_or_default();
        self
    }

    /// robosuite's `WheeledRobot` keeps the base frame of the last substep
    /// at `set_goal`, its other robots take the current one: the default
    /// of [`refresh_origin_at_goal`](OscConfig::refresh_origin_at_goal),
    /// unless the settings give it.
    fn for_robot(&mut self, robot: &RobotClass) {
        self.refresh_origin_at_goal.get_or_insert(!robot.wheeled);
    }

    /// The sites default to robosuite's: the gripper's grip site
    /// (`gripper0_<part>_grip_site`) and, for base-frame input, the arm's
    /// `robot0_<part>_center`.
    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let ref_site = self
            .ref_name
            .clone()
            .unwrap_or_else(|| part.robosuite_grip_site());
        let origin_site = match (&self.origin_site, self.input_ref_frame) {
            (Some(site), _) => Some(site.clone()),
            (None, InputRefFrame::World) => None,
            (None, InputRefFrame::Base) => {
                let site = part.robosuite_center_site();
                if sim.model().site_id(&site).is_err() {
                    return Err(config_error(
                        "origin_site",
                        format!(
                            "input_ref_frame \"base\" needs the site of the arm's base frame: \
                             name it, or give the model robosuite's {site:?}; or use \
                             input_ref_frame \"world\""
                        ),
                    ));
                }
                Some(site)
            }
        };
        let joints = part.joint_set(sim)?;
        Ok(Box::new(OperationalSpaceController::new(
            sim,
            joints,
            &ref_site,
            origin_site.as_deref(),
            self.clone(),
        )?))
    }
}

impl Controller for OperationalSpaceController {
    /// The gains, the goal (position, orientation, update mode), both
    /// interpolators' ramps and their reference orientation, the last
    /// target, the base pose of the last update, the nullspace posture and
    /// the torques. (Its [`state`](OperationalSpaceController::state) is
    /// read from the sim afresh by every `set_goal` and `compute`.)
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("kp", &self.kp);
        state.insert("kd", &self.kd);
        state.insert("goal_pos", self.goal_pos.as_slice());
        state.insert("goal_ori", self.goal_ori.as_slice());
        state.insert_flag(
            "goal_update_desired",
            self.goal_update_mode == GoalUpdateMode::Desired,
        );
        state.insert("ori_ref", self.ori_ref.as_slice());
        state.insert("target_pose", &self.target_pose);
        state.insert("origin_pos", self.origin_pos.as_slice());
        state.insert("origin_ori", self.origin_ori.as_slice());
        state.insert("initial_joint", &self.initial_joint);
        state.insert("torques", self.torques.as_slice());
        if let Some(interp) = &self.interp_pos {
            interp.save(&mut state, "interp_pos");
        }
        if let Some(interp) = &self.interp_ori {
            interp.save(&mut state, "interp_ori");
        }
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        // The arrays this controller saves, as it is built now.
        state.expect_like(&self.save_state())?;
        let mut next = self.clone();
        state.read_into("kp", &mut next.kp)?;
        state.read_into("kd", &mut next.kd)?;
        state.read_into("goal_pos", next.goal_pos.as_mut_slice())?;
        state.read_into("goal_ori", next.goal_ori.as_mut_slice())?;
        next.goal_update_mode = match state.get_flag("goal_update_desired")? {
            true => GoalUpdateMode::Desired,
            false => GoalUpdateMode::Achieved,
        };
        state.read_into("ori_ref", next.ori_ref.as_mut_slice())?;
        state.read_into("target_pose", &mut next.target_pose)?;
        state.read_into("origin_pos", next.origin_pos.as_mut_slice())?;
        state.read_into("origin_ori", next.origin_ori.as_mut_slice())?;
        state.read_into("initial_joint", &mut next.initial_joint)?;
        state.read_into("torques", next.torques.as_mut_slice())?;
        if let Some(interp) = &mut next.interp_pos {
            *interp = interp.restored(state, "interp_pos")?;
        }
        if let Some(interp) = &mut next.interp_ori {
            *interp = interp.restored(state, "interp_ori")?;
        }
        *self = next;
        Ok(())
    }
    /// robosuite's `set_goal_update_mode` (which its `HYBRID_MOBILE_BASE`
    /// composite sets before each goal: [`Desired`](GoalUpdateMode::Desired)
    /// while the base moves).
    fn set_goal_update_mode(&mut self, mode: GoalUpdateMode) {
        self.goal_update_mode = mode;
    }

    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    /// 6 (`OSC_POSE`) or 3 (`OSC_POSITION`), plus 6 gains with
    /// `variable_kp` or 12 with `variable`.
    fn control_dim(&self) -> usize {
        let gains = match self.config.impedance_mode {
            ImpedanceMode::Fixed => 0,
            ImpedanceMode::VariableKp => 6,
            ImpedanceMode::Variable => 12,
        };
        self.config.osc_type.goal_dim() + gains
    }
    /// The gains of the six axes first in the variable modes, then the
    /// goal: `x`, `y`, `z` (m), and for `OSC_POSE` the rotation `ax`,
    /// `ay`, `az` (axis-angle, rad).
    /// The world goal of the last substep: the position steered to and the
    /// goal orientation.
    fn targets(&self) -> Option<Targets<'_>> {
        Some(Targets::EndEffectorPose(&self.target_pose))
    }
    fn action_label(&self, entry: usize) -> String {
        const AXES: [&str; 6] = ["x", "y", "z", "ax", "ay", "az"];
        let gains = self.control_dim() - self.config.osc_type.goal_dim();
        let axis = |i: usize| AXES.get(i).copied().unwrap_or("?").to_owned();
        if entry < gains {
            self.config.impedance_mode.action_label(6, entry, axis)
        } else {
            axis(entry - gains)
        }
    }
    /// robosuite's `set_goal`: reads the sim, then `[damping_ratio(6)],
    /// [kp(6)], goal` per the impedance mode; gains are clipped to their
    /// limits, a delta goal is scaled and added to the goal update mode's
    /// reference, an absolute one taken as is.
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        check_values(self.config.osc_type.name(), action, self.control_dim())?;
        self.update(sim)?;
        if self.config.refresh_origin_at_goal != Some(false) {
            self.update_origin();
        }
        self.set_goal_from_state(action)
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        self.update(sim)?;
        let torques = self.run_controller()?;
        ctrl.copy_from_slice(torques);
        Ok(())
    }
    /// robosuite's `update_initial_joints(current qpos)`: the nullspace
    /// posture becomes the current joint positions and the goal the current
    /// pose (mode `achieved`); gains and interpolators are as just built.
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.update(sim)?;
        self.update_origin();
        self.initial_joint.copy_from_slice(&self.state.joint_pos);
        self.kp = self.kp0;
        self.kd = self.kd0;
        if let Some(interp) = &mut self.interp_pos {
            interp.reset();
        }
        if let Some(interp) = &mut self.interp_ori {
            interp.reset();
        }
        self.torques.fill(0.0);
        self.reset_goal_with_mode(sim, GoalUpdateMode::Achieved)
    }
    /// `"OSC_POSE"` or `"OSC_POSITION"`.
    fn name(&self) -> &str {
        self.config.osc_type.name()
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(self.config.policy_freq)
    }
    fn model_id(&self) -> Option<u64> {
        Some(self.joints.model_id())
    }
    /// robosuite's `control_limits`: `[damping_ratio limits], [kp limits],
    /// input limits`, per the impedance mode.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.limits.0, &self.limits.1))
    }
    /// robosuite's `reset_goal()`: mode `achieved`.
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.reset_goal_with_mode(sim, GoalUpdateMode::Achieved)
    }
}

fn config_error(field: &str, reason: impl Into<String>) -> Error {
    Error::Config {
        field: field.to_owned(),
        reason: reason.into(),
    }
}

/// robosuite's `nums2array(x, 6)`.
fn six(values: &ScalarOrList, field: &str) -> Result<[f64; 6]> {
    let v = values.to_vec(6, field)?;
    Ok([v[0], v[1], v[2], v[3], v[4], v[5]])
}

/// A `[min, max]` of six dimensions.
fn bounds(b: &Bounds, field: &str) -> Result<([f64; 6], [f64; 6])> {
    let (lo, hi) = b.resolve(6, field, "dimension")?;
    let six = |v: Vec<f64>| [v[0], v[1], v[2], v[3], v[4], v[5]];
    Ok((six(lo), six(hi)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::ASSETS;

    /// A state written by the caller is checked: wrong shapes and NaN are
    /// errors, not panics.
    #[test]
    fn a_bad_given_state_is_an_error() {
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let joints = [
            "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
        ];
        let joints = JointSet::from_joint_names(&sim, &joints).unwrap();
        let config = OscConfig::robosuite_osc_pose_json();
        let mut arm =
            OperationalSpaceController::new(&sim, joints, "flange", Some("right_center"), config)
                .unwrap();
        arm.state_mut().joint_vel.pop();
        assert!(matches!(
            arm.run_from_state(),
            Err(Error::WrongLength { .. })
        ));
        assert!(arm.set_goal_from_state(&[0.0; 6]).is_err());
        arm.update(&sim).unwrap();
        arm.state_mut().joint_vel = vec![0.0; 7];
        arm.state_mut().mass_matrix[(2, 3)] = f64::NAN;
        assert!(matches!(arm.run_from_state(), Err(Error::NonFinite { .. })));
    }
}
