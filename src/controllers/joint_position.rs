//! robosuite's `JointPositionController` (`docs/behaviour.md`, "Joint
//! position controller").

use super::ControllerState;
use super::{
    clip, ActionScaler, Bounds, Controller, ImpedanceMode, InputType, Interpolation, JointSet,
    LinearInterpolator, ScalarOrList, Targets,
};
use crate::config::{ControllerSettings, PartConfig};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// Configuration of a [`JointPositionController`]: the keyword arguments of
/// robosuite's `JointPositionController`, with its defaults.
///
/// robosuite's shipped `joint_position.json` differs from these defaults
/// only in `damping_ratio_limits` (`[0, 10]`):
/// [`robosuite_default_json`](Self::robosuite_default_json).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointPositionConfig {
    /// `input_max` (default 1).
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default 0.05): the largest position offset of one
    /// policy step, in joint units.
    pub output_max: ScalarOrList,
    /// `output_min` (default -0.05).
    pub output_min: ScalarOrList,
    /// `kp` (default 50), one number or one per joint, used as given (unlike
    /// the joint velocity controller's, never scaled by the control range).
    pub kp: ScalarOrList,
    /// `damping_ratio` (default 1): `kd = 2 sqrt(kp) damping_ratio`.
    pub damping_ratio: ScalarOrList,
    /// `kd` (default none): robosuite's hidden keyword; when given it
    /// replaces `2 sqrt(kp) damping_ratio` (until a variable impedance mode
    /// sets the gains from the action).
    pub kd: Option<ScalarOrList>,
    /// `impedance_mode` (default fixed): whether kp (and the damping ratio)
    /// come from the action.
    pub impedance_mode: ImpedanceMode,
    /// `kp_limits` (default `[0, 300]`): the clip of action-given kp.
    pub kp_limits: Bounds,
    /// `damping_ratio_limits` (default `[0, 100]`; the shipped json has
    /// `[0, 10]`): the clip of action-given damping ratios.
    pub damping_ratio_limits: Bounds,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `qpos_limits` (default none): `[min, max]` the goal positions are
    /// clipped to (delta input only), each bound a number or one per joint.
    pub qpos_limits: Option<Bounds>,
    /// `interpolation` (default none).
    #[serde(deserialize_with = "super::vocabulary::deserialize_interpolation")]
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` of the interpolator (default 0.2).
    pub ramp_ratio: f64,
    /// `input_type` (default delta).
    pub input_type: InputType,
    /// `use_torque_compensation` (default true): the PD torque is multiplied
    /// by the mass matrix and `qfrc_bias` is added; without it the PD torque
    /// is sent as it is (no mass matrix either, faithfully).
    pub use_torque_compensation: bool,
}

impl Default for JointPositionConfig {
    fn default() -> Self {
        JointPositionConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 0.05.into(),
            output_min: (-0.05).into(),
            kp: 50.0.into(),
            damping_ratio: 1.0.into(),
            kd: None,
            impedance_mode: ImpedanceMode::Fixed,
            kp_limits: Bounds::new(0.0, 300.0),
            damping_ratio_limits: Bounds::new(0.0, 100.0),
            policy_freq: 20.0,
            qpos_limits: None,
            interpolation: None,
            ramp_ratio: 0.2,
            input_type: InputType::Delta,
            use_torque_compensation: true,
        }
    }
}

impl JointPositionConfig {
    /// The values of robosuite's shipped `joint_position.json`: the
    /// defaults, but `damping_ratio_limits = [0, 10]`.
    pub fn robosuite_default_json() -> Self {
        JointPositionConfig {
            damping_ratio_limits: Bounds::new(0.0, 10.0),
            ..Self::default()
        }
    }
}

/// robosuite's `JointPositionController`: a joint-space PD on the position
/// error, through the mass matrix, plus gravity/Coriolis compensation.
///
/// Per policy step ([`set_goal`](Controller::set_goal)), with delta input:
/// `goal = clip(qpos + scale(delta), qpos_limits)`; with absolute input the
/// action is the goal. In the variable impedance modes the action also
/// carries the gains, laid out `[damping_ratio(n), kp(n), delta(n)]`
/// (`variable`) or `[kp(n), delta(n)]` (`variable_kp`).
///
/// Per substep ([`run_controller`](Self::run_controller)), as robosuite's:
/// `desired = (target - qpos) kp + (-qvel) kd`, `tau = M desired +
/// qfrc_bias` with `M` the mass matrix of the controlled dofs, `target`
/// the goal or the interpolator's output. The torques are not clipped here;
/// the control loop clips them to the actuators' ranges.
///
/// Differences from robosuite (the FIXes of `docs/behaviour.md`):
/// - the controller starts with the goal at the current joint positions
///   and its interpolator at rest there, as robosuite's environments leave
///   it (their reset calls `reset_goal`); robosuite's bare controller
///   starts without a goal and ramps its first goal from 0 rad;
/// - a wrong-length, NaN or infinite action is an error that changes no
///   state; so are NaN or infinite positions, velocities or bias forces;
/// - `qpos_limits = [min, max]` with scalar bounds works, as robosuite
///   documents (robosuite 1.5.2 raises at the first goal unless each bound
///   is a list of one per joint);
/// - negative gains (`kp`, `damping_ratio`, `kd`, the lower bounds of
///   `kp_limits` and `damping_ratio_limits`), list settings of the wrong
///   length, inverted ranges and absolute input with a variable impedance
///   mode are configuration errors;
/// - [`reset`](Controller::reset) restores the configured gains.
///
/// ```
/// use mjcontrol::controllers::{Controller, JointPositionConfig, JointPositionController, JointSet};
/// use mjcontrol::MjSim;
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// sim.forward()?;
/// let joints = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"];
/// let joints = JointSet::from_joint_names(&sim, &joints)?;
/// let mut arm = JointPositionController::new(&sim, joints, JointPositionConfig::robosuite_default_json())?;
/// arm.set_goal(&sim, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])?;
/// assert_eq!(arm.goal()[0], 0.05); // joint1 at 0 rad + the largest step
/// let torques = arm.run_controller(&sim)?;
/// assert_eq!(torques.len(), 7);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct JointPositionController {
    joints: JointSet,
    scaler: ActionScaler,
    mode: ImpedanceMode,
    input_type: InputType,
    qpos_limits: Option<(Vec<f64>, Vec<f64>)>,
    kp_limits: (Vec<f64>, Vec<f64>),
    damping_limits: (Vec<f64>, Vec<f64>),
    control_limits: (Vec<f64>, Vec<f64>),
    /// kp and kd as configured, restored by `reset`.
    configured_gains: (Vec<f64>, Vec<f64>),
    interpolator: Option<LinearInterpolator>,
    use_torque_compensation: bool,
    policy_freq: f64,
    control_dim: usize,
    // state
    kp: Vec<f64>,
    kd: Vec<f64>,
    /// `goal_qpos`.
    goal: Vec<f64>,
    /// `desired_qpos` of the last substep.
    target: Vec<f64>,
    /// The PD torque of the last substep, before the mass matrix.
    desired_torque: Vec<f64>,
    /// The output of the last substep (`torques`).
    torques: Vec<f64>,
    // buffers, read or computed afresh on each call
    positions: Vec<f64>,
    velocities: Vec<f64>,
    bias: Vec<f64>,
    scaled: Vec<f64>,
    /// `mj_fullM` restricted to the joints' dofs, n * n row-major.
    mass_matrix: Vec<f64>,
}

impl JointPositionController {
    /// Builds the controller for joints resolved against `sim` (for example
    /// [`JointSet::from_joint_names`]); the goal starts at their current
    /// positions.
    pub fn new(sim: &MjSim, joints: JointSet, config: JointPositionConfig) -> Result<Self> {
        let n = super::check_joints(sim, &joints)?;
        super::check_policy_freq(config.policy_freq)?;
        if config.input_type == InputType::Absolute && config.impedance_mode != ImpedanceMode::Fixed
        {
            return Err(Error::Config {
                field: "input_type".to_owned(),
                reason: format!(
                    "\"absolute\" needs impedance_mode \"fixed\", not {:?}; use \"delta\" input for variable impedance",
                    mode_name(config.impedance_mode)
                ),
            });
        }
        let scaler = ActionScaler::new(
            n,
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        let kp = non_negative(config.kp.to_vec(n, "kp")?, "kp")?;
        let damping = non_negative(
            config.damping_ratio.to_vec(n, "damping_ratio")?,
            "damping_ratio",
        )?;
        let kd: Vec<f64> = match &config.kd {
            Some(kd) => non_negative(kd.to_vec(n, "kd")?, "kd")?,
            // robosuite's order: (2 sqrt(kp)) damping_ratio.
            None => kp
                .iter()
                .zip(&damping)
                .map(|(k, d)| 2.0 * k.sqrt() * d)
                .collect(),
        };
        if let Some(bad) = kd.iter().find(|k| !k.is_finite()) {
            return Err(Error::Config {
                field: "damping_ratio".to_owned(),
                reason: format!("kd = 2 sqrt(kp) damping_ratio is {bad}, beyond the range of f64"),
            });
        }
        let kp_limits = config.kp_limits.resolve(n, "kp_limits", "joint")?;
        non_negative(kp_limits.0.clone(), "kp_limits[0]")?;
        let damping_limits =
            (config.damping_ratio_limits).resolve(n, "damping_ratio_limits", "joint")?;
        non_negative(damping_limits.0.clone(), "damping_ratio_limits[0]")?;
        let qpos_limits = match &config.qpos_limits {
            None => None,
            Some(limits) => Some(limits.resolve(n, "qpos_limits", "joint")?),
        };
        // robosuite's control_limits: the gain blocks' limits, then the input's.
        let (input_min, input_max) = scaler.input_limits();
        let control_limits = match config.impedance_mode {
            ImpedanceMode::Fixed => (input_min.to_vec(), input_max.to_vec()),
            ImpedanceMode::VariableKp => (
                [&kp_limits.0[..], input_min].concat(),
                [&kp_limits.1[..], input_max].concat(),
            ),
            ImpedanceMode::Variable => (
                [&damping_limits.0[..], &kp_limits.0[..], input_min].concat(),
                [&damping_limits.1[..], &kp_limits.1[..], input_max].concat(),
            ),
        };
        let interpolator = match config.interpolation {
            None => None,
            Some(Interpolation::Linear) => Some(LinearInterpolator::new(
                n,
                1.0 / sim.model().timestep(),
                config.policy_freq,
                config.ramp_ratio,
            )?),
        };
        let mut controller = JointPositionController {
            joints,
            scaler,
            mode: config.impedance_mode,
            input_type: config.input_type,
            qpos_limits,
            kp_limits,
            damping_limits,
            control_limits,
            configured_gains: (kp.clone(), kd.clone()),
            interpolator,
            use_torque_compensation: config.use_torque_compensation,
            policy_freq: config.policy_freq,
            control_dim: n * config.impedance_mode.blocks(),
            kp,
            kd,
            goal: vec![0.0; n],
            target: vec![0.0; n],
            desired_torque: vec![0.0; n],
            torques: vec![0.0; n],
            positions: vec![0.0; n],
            velocities: vec![0.0; n],
            bias: vec![0.0; n],
            scaled: vec![0.0; n],
            mass_matrix: vec![0.0; n * n],
        };
        controller.reset(sim)?;
        Ok(controller)
    }

    /// Reads the joints' `qpos` entries into `positions` (robosuite's
    /// `joint_pos`); NaN or infinite is an error naming the joint.
    fn read_positions(&mut self, sim: &MjSim) -> Result<()> {
        let qpos = sim.qpos();
        for (p, joint) in self.positions.iter_mut().zip(&self.joints) {
            *p = qpos.get(joint.qpos).copied().unwrap_or(f64::NAN);
            if !p.is_finite() {
                return Err(Error::NonFinite {
                    what: format!("qpos of joint {:?}", joint.name),
                    index: joint.qpos,
                    value: *p,
                });
            }
        }
        Ok(())
    }

    /// `kp = clip(kp, kp_limits)`, `kd = 2 sqrt(kp) clip(damping,
    /// damping_ratio_limits)` (`variable_kp`: `kd = 2 sqrt(kp)`).
    fn update_gains(&mut self, kp: &[f64], damping: Option<&[f64]>) {
        let (kp_min, kp_max) = &self.kp_limits;
        let (damping_min, damping_max) = &self.damping_limits;
        for i in 0..self.kp.len() {
            self.kp[i] = clip(kp[i], kp_min[i], kp_max[i]);
            let root = 2.0 * self.kp[i].sqrt();
            self.kd[i] = match damping {
                Some(d) => root * clip(d[i], damping_min[i], damping_max[i]),
                None => root,
            };
        }
    }

    /// The goal of an action already checked, from `positions` (read at
    /// this call): robosuite's `set_goal`.
    fn apply_goal(&mut self, action: &[f64], set_qpos: Option<&[f64]>) -> Result<()> {
        let n = self.joints.len();
        match self.input_type {
            InputType::Delta => {
                let delta = match self.mode {
                    ImpedanceMode::Fixed => action,
                    ImpedanceMode::VariableKp => {
                        let (kp, delta) = action.split_at(n);
                        self.update_gains(kp, None);
                        delta
                    }
                    ImpedanceMode::Variable => {
                        let (damping, rest) = action.split_at(n);
                        let (kp, delta) = rest.split_at(n);
                        self.update_gains(kp, Some(damping));
                        delta
                    }
                };
                // robosuite's set_goal_position: current + delta, or the
                // given position; then the clip.
                self.scaler
                    .scale_into(delta.iter().copied(), &mut self.scaled);
                match set_qpos {
                    Some(qpos) => self.goal.copy_from_slice(qpos),
                    None => {
                        for ((g, &p), &d) in
                            self.goal.iter_mut().zip(&self.positions).zip(&self.scaled)
                        {
                            *g = p + d;
                        }
                    }
                }
                if let Some((lo, hi)) = &self.qpos_limits {
                    for ((g, &lo), &hi) in self.goal.iter_mut().zip(lo).zip(hi) {
                        *g = clip(*g, lo, hi);
                    }
                }
            }
            // Faithful: the action is the goal, unscaled and unclipped.
            InputType::Absolute => self.goal.copy_from_slice(action),
        }
        if let Some(interp) = &mut self.interpolator {
            interp.set_goal(&self.goal)?;
        }
        Ok(())
    }

    /// robosuite's `set_goal(action, set_qpos)`: as
    /// [`set_goal`](Controller::set_goal), but with delta input the goal is
    /// `set_qpos` (then clipped to `qpos_limits`) instead of the positions
    /// plus the scaled delta; the action's gain blocks still apply. With
    /// absolute input `set_qpos` is ignored, as in robosuite. Wrong lengths
    /// and non-finite values are errors that change nothing.
    pub fn set_goal_with_qpos(
        &mut self,
        sim: &MjSim,
        action: &[f64],
        set_qpos: &[f64],
    ) -> Result<()> {
        check_values("JOINT_POSITION action", action, self.control_dim)?;
        check_values("JOINT_POSITION set_qpos", set_qpos, self.joints.len())?;
        self.read_positions(sim)?;
        self.apply_goal(action, Some(set_qpos))
    }

    /// Computes the joint torques for one substep (robosuite's
    /// `run_controller`) from the state of `sim` (positions, velocities,
    /// mass matrix and bias forces as left by `mj_step1` or `mj_forward`).
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        // FIX (non-finite state): read and check the state before any of
        // ours changes.
        self.read_positions(sim)?;
        (self.joints).read_dofs(sim.qvel(), "qvel", &mut self.velocities)?;
        if self.use_torque_compensation {
            (self.joints).read_dofs(sim.qfrc_bias(), "qfrc_bias", &mut self.bias)?;
            sim.mass_matrix_block(self.joints.dofs(), &mut self.mass_matrix)?;
        }
        match &mut self.interpolator {
            Some(interp) => interp.next_into(&mut self.target),
            None => self.target.copy_from_slice(&self.goal),
        }
        // All of length n: the indexing below needs no bounds checks.
        let n = self.joints.len();
        let (target, positions, velocities) = (
            &self.target[..n],
            &self.positions[..n],
            &self.velocities[..n],
        );
        let (kp, kd, desired) = (&self.kp[..n], &self.kd[..n], &mut self.desired_torque[..n]);
        for i in 0..n {
            let position_error = target[i] - positions[i];
            let vel_pos_error = -velocities[i];
            desired[i] = position_error * kp[i] + vel_pos_error * kd[i];
        }
        let (torques, bias) = (&mut self.torques[..n], &self.bias[..n]);
        if self.use_torque_compensation {
            // M[dofs][:, dofs] · desired + qfrc_bias[dofs]
            for (i, row) in self.mass_matrix.chunks_exact(n).enumerate() {
                let mut tau = 0.0;
                for (m, d) in row.iter().zip(desired.iter()) {
                    tau += m * d;
                }
                torques[i] = tau + bias[i];
            }
        } else {
            // Faithful: without compensation, no mass matrix either.
            torques.copy_from_slice(desired);
        }
        if let Some((i, &tau)) = torques.iter().enumerate().find(|(_, t)| t.is_nan()) {
            return Err(Error::NonFinite {
                what: format!(
                    "torque of joint {:?} (gains or errors beyond f64)",
                    self.joints
                        .get(i)
                        .map(|j| j.name.as_str())
                        .unwrap_or_default()
                ),
                index: i,
                value: tau,
            });
        }
        Ok(&self.torques)
    }

    /// The controlled joints and their actuators (robosuite's
    /// `joint_index`, `qpos_index`, `qvel_index` and `actuator_index`).
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }
    /// The goal joint positions (robosuite's `goal_qpos`).
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
    /// The position target of the last substep (robosuite's `desired_qpos`):
    /// the interpolator's output, or without one the goal.
    pub fn target(&self) -> &[f64] {
        &self.target
    }
    /// Current kp (robosuite's `kp`).
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }
    /// Current kd (robosuite's `kd`).
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }
    /// The torques of the last substep (robosuite's `torques`), unclipped.
    pub fn torques(&self) -> &[f64] {
        &self.torques
    }
    /// The impedance mode (robosuite's `impedance_mode`).
    pub fn impedance_mode(&self) -> ImpedanceMode {
        self.mode
    }
    /// The input type (robosuite's `input_type`).
    pub fn input_type(&self) -> InputType {
        self.input_type
    }
    /// The goal position limits, per joint, if configured (robosuite's
    /// `position_limits`, from `qpos_limits`).
    pub fn qpos_limits(&self) -> Option<(&[f64], &[f64])> {
        self.qpos_limits.as_ref().map(|(lo, hi)| (&lo[..], &hi[..]))
    }
    /// The limits of action-given kp, per joint (robosuite's `kp_min`,
    /// `kp_max`).
    pub fn kp_limits(&self) -> (&[f64], &[f64]) {
        (&self.kp_limits.0, &self.kp_limits.1)
    }
    /// The limits of action-given damping ratios, per joint (robosuite's
    /// `damping_ratio_min`, `damping_ratio_max`).
    pub fn damping_ratio_limits(&self) -> (&[f64], &[f64]) {
        (&self.damping_limits.0, &self.damping_limits.1)
    }
    /// The goal interpolator, if configured (robosuite's `interpolator`).
    pub fn interpolator(&self) -> Option<&LinearInterpolator> {
        self.interpolator.as_ref()
    }
    /// The action scaling of the position block, delta input: robosuite's
    /// `input_min`, `input_max`, `output_min` and `output_max`.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// Whether the mass matrix and `qfrc_bias` are applied (robosuite's
    /// `use_torque_compensation`).
    pub fn uses_torque_compensation(&self) -> bool {
        self.use_torque_compensation
    }
}

/// `JOINT_POSITION` on an arm, the torso or the head (robosuite's
/// arm, torso and head factories).
impl ControllerSettings for JointPositionConfig {
    const TYPES: &'static [&'static str] = &["JOINT_POSITION"];
    /// robosuite's arm, torso, head and legs factories take it.
    const PARTS: &'static [&'static str] = &["right", "left", "torso", "head", "legs"];

    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let joints = part.joint_set(sim)?;
        Ok(Box::new(JointPositionController::new(
            sim,
            joints,
            self.clone(),
        )?))
    }
}

impl Controller for JointPositionController {
    /// The gains, the goal, the target, the PD torques, the torques and
    /// the interpolator's ramp.
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("kp", &self.kp);
        state.insert("kd", &self.kd);
        state.insert("goal", &self.goal);
        state.insert("target", &self.target);
        state.insert("desired_torque", &self.desired_torque);
        state.insert("torques", &self.torques);
        if let Some(interp) = &self.interpolator {
            interp.save(&mut state, "interpolator");
        }
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        // The arrays this controller saves, as it is built now.
        state.expect_like(&self.save_state())?;
        let mut next = self.clone();
        state.read_into("kp", &mut next.kp)?;
        state.read_into("kd", &mut next.kd)?;
        state.read_into("goal", &mut next.goal)?;
        state.read_into("target", &mut next.target)?;
        state.read_into("desired_torque", &mut next.desired_torque)?;
        state.read_into("torques", &mut next.torques)?;
        if let Some(interp) = &mut next.interpolator {
            *interp = interp.restored(state, "interpolator")?;
        }
        *self = next;
        Ok(())
    }
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    /// `n`, `2n` or `3n` by impedance mode.
    fn control_dim(&self) -> usize {
        self.control_dim
    }
    /// The position target of the last substep (robosuite's
    /// `desired_qpos`).
    fn targets(&self) -> Option<Targets<'_>> {
        Some(Targets::JointPosition(&self.target))
    }
    fn action_label(&self, entry: usize) -> String {
        let what = match self.input_type {
            InputType::Delta => "position change",
            InputType::Absolute => "position",
        };
        self.mode.action_label(self.joints.len(), entry, |i| {
            super::joint_label(&self.joints, i, what)
        })
    }
    /// robosuite's `set_goal`: in the variable modes the gains are set from
    /// the action; the goal is the current positions plus the scaled delta,
    /// clipped to `qpos_limits` (or, with absolute input, the action); the
    /// interpolator, if any, starts a new ramp towards it. A wrong length,
    /// NaN or infinite entry is an error and changes nothing (FIX).
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        check_values("JOINT_POSITION action", action, self.control_dim)?;
        self.read_positions(sim)?;
        self.apply_goal(action, None)
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let torques = self.run_controller(sim)?;
        ctrl.copy_from_slice(torques);
        Ok(())
    }
    /// As just built: the configured gains (FIX: robosuite keeps the last
    /// action-given ones), the goal at the current positions and the
    /// interpolator at rest there.
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.read_positions(sim)?;
        self.kp.clone_from(&self.configured_gains.0);
        self.kd.clone_from(&self.configured_gains.1);
        self.goal.copy_from_slice(&self.positions);
        self.target.copy_from_slice(&self.positions);
        self.desired_torque.fill(0.0);
        self.torques.fill(0.0);
        if let Some(interp) = &mut self.interpolator {
            interp.reset();
            // Twice: the ramp's start and end both at the positions.
            interp.set_goal(&self.goal)?;
            interp.set_goal(&self.goal)?;
        }
        Ok(())
    }
    /// `"JOINT_POSITION"`.
    fn name(&self) -> &str {
        "JOINT_POSITION"
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(self.policy_freq)
    }
    fn model_id(&self) -> Option<u64> {
        Some(self.joints.model_id())
    }
    /// By impedance mode: `[damping limits, kp limits, input]`, `[kp
    /// limits, input]` or `input` (also with absolute input, faithfully).
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.control_limits.0, &self.control_limits.1))
    }
    /// robosuite's `reset_goal`: the goal becomes the current joint
    /// positions and the interpolator ramps towards them (from its previous
    /// goal); the gains are kept.
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.read_positions(sim)?;
        self.goal.copy_from_slice(&self.positions);
        match &mut self.interpolator {
            Some(interp) => interp.set_goal(&self.goal),
            None => Ok(()),
        }
    }
}

fn mode_name(mode: ImpedanceMode) -> &'static str {
    match mode {
        ImpedanceMode::Fixed => "fixed",
        ImpedanceMode::Variable => "variable",
        ImpedanceMode::VariableKp => "variable_kp",
    }
}

/// `values`, unless one is negative (an error naming `field`).
fn non_negative(values: Vec<f64>, field: &str) -> Result<Vec<f64>> {
    match values.iter().find(|v| **v < 0.0) {
        Some(v) => Err(Error::Config {
            field: field.to_owned(),
            reason: format!(
                "{v} is negative; it must be >= 0 (a negative gain drives the joints away from their goal, and sqrt(kp) would be NaN)"
            ),
        }),
        None => Ok(values),
    }
}
