//! robosuite's `JointVelocityController` (`docs/behaviour.md` section 2).

use super::pid::{load_pid_states, save_pid_states};
use super::vocabulary::deserialize_interpolation;
use super::ControllerState;
use super::{
    clip, joint_label, ActionScaler, Bounds, Controller, Interpolation, JointSet,
    LinearInterpolator, Pid, PidGains, ScalarOrList, Targets,
};
use crate::config::{ControllerSettings, PartConfig, JOINT_PARTS};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// Configuration of a [`JointVelocityController`]: the keyword arguments of
/// robosuite's `JointVelocityController`, with its defaults.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointVelocityConfig {
    /// `input_max` (default 1).
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default 1), in joint velocity units.
    pub output_max: ScalarOrList,
    /// `output_min` (default -1).
    pub output_min: ScalarOrList,
    /// `kp` (default 0.25). A scalar is multiplied by each actuator's
    /// control range width; a list is used as given (robosuite's quirk:
    /// `3` and `[3; n]` differ).
    pub kp: ScalarOrList,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `velocity_limits` (default none).
    pub velocity_limits: Option<Bounds>,
    /// `interpolation` (default none).
    #[serde(deserialize_with = "deserialize_interpolation")]
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` of the interpolator (default 0.2).
    pub ramp_ratio: f64,
    /// `use_torque_compensation` (default true): add `qfrc_bias`.
    pub use_torque_compensation: bool,
}

impl Default for JointVelocityConfig {
    fn default() -> Self {
        JointVelocityConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 1.0.into(),
            output_min: (-1.0).into(),
            kp: 0.25.into(),
            policy_freq: 20.0,
            velocity_limits: None,
            interpolation: None,
            ramp_ratio: 0.2,
            use_torque_compensation: true,
        }
    }
}

impl JointVelocityConfig {
    /// The values of robosuite's shipped `joint_velocity.json`: `kp = 3`,
    /// outputs ±0.5, `velocity_limits = [-1, 1]`, no interpolation.
    pub fn robosuite_default_json() -> Self {
        JointVelocityConfig {
            output_max: 0.5.into(),
            output_min: (-0.5).into(),
            kp: 3.0.into(),
            velocity_limits: Some(Bounds::new(-1.0, 1.0)),
            ..Self::default()
        }
    }
}

/// robosuite's `JointVelocityController`: a PID on each joint's velocity
/// error, plus gravity/Coriolis compensation, whose torques are clipped to
/// the actuators' control ranges.
///
/// Per substep ([`run_controller`](Self::run_controller)), as robosuite's:
/// `err = target - qvel`, `tau = kp err + ki Σerr + kd mean(Δerr over the
/// last 5 substeps) + qfrc_bias`, `out = clip(tau, ctrlrange)`; while the
/// previous output was clipped the integrals hold.
///
/// Differences from robosuite (the FIXes of `docs/behaviour.md`):
/// - an actuator without a control range is an error (robosuite reads
///   `0 0` and silently gets `kp = 0`);
/// - `use_torque_compensation` works (robosuite 1.5.2 crashes at
///   construction on the attribute's name; master's semantics are used);
/// - a wrong-length, NaN or infinite action is an error that changes no
///   state (robosuite asserts on the length and propagates NaN);
/// - list-valued settings of the wrong length, `input_max == input_min`,
///   an inverted input or output range, a negative `kp` and `ramp_ratio <=
///   0` are configuration errors;
/// - [`reset`](Controller::reset) clears the PID state (robosuite needs a
///   new controller for that);
/// - NaN or infinite velocities or bias forces are an error before any
///   state changes, and a NaN torque (gains or integrated error beyond the
///   range of f64) is an error (robosuite sends them on to MuJoCo).
///
/// ```
/// use mjcontrol::controllers::{Controller, JointVelocityConfig, JointVelocityController};
/// use mjcontrol::MjSim;
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// sim.forward()?;
/// let joints = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"];
/// let mut arm = JointVelocityController::new(&sim, &joints, JointVelocityConfig::robosuite_default_json())?;
/// arm.set_goal(&sim, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])?;
/// let torques = arm.run_controller(&sim)?;
/// assert_eq!(torques.len(), 7);
/// assert_eq!(arm.goal(), Some(&[0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][..]));
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct JointVelocityController {
    joints: JointSet,
    scaler: ActionScaler,
    velocity_limits: Option<(Vec<f64>, Vec<f64>)>,
    interpolator: Option<LinearInterpolator>,
    use_torque_compensation: bool,
    policy_freq: f64,
    /// One per joint: gains and PID state.
    pids: Vec<Pid>,
    /// The goal velocity (`goal_vel`), valid once `has_goal`.
    goal: Vec<f64>,
    has_goal: bool,
    /// The velocity target of the last substep (`current_vel`).
    target: Vec<f64>,
    /// Whether the last output was clipped (`saturated`).
    saturated: bool,
    /// The output of the last substep (`torques`).
    torques: Vec<f64>,
    /// The joints' `qvel` and `qfrc_bias` entries, read each substep.
    velocities: Vec<f64>,
    bias: Vec<f64>,
}

impl JointVelocityController {
    /// Builds the controller for the named joints of `sim`'s model; each must
    /// be a hinge or slide joint driven by exactly one ctrl-limited actuator.
    pub fn new<S: AsRef<str>>(
        sim: &MjSim,
        joints: &[S],
        config: JointVelocityConfig,
    ) -> Result<Self> {
        Self::with_joints(sim, JointSet::from_joint_names(sim, joints)?, config)
    }

    /// Builds the controller for joints already resolved against `sim`
    /// (for example [`JointSet::from_actuator_names`]).
    pub fn with_joints(sim: &MjSim, joints: JointSet, config: JointVelocityConfig) -> Result<Self> {
        let n = super::check_joints(sim, &joints)?;
        super::check_policy_freq(config.policy_freq)?;
        let scaler = ActionScaler::new(
            n,
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        // Faithful: a scalar kp is scaled by each actuator's range, a list
        // is used as given.
        let mut kp = config.kp.to_vec(n, "kp")?;
        if let ScalarOrList::Scalar(_) = config.kp {
            for (k, joint) in kp.iter_mut().zip(&joints) {
                let (lo, hi) = joint.ctrl_range;
                *k *= hi - lo;
            }
        }
        if let Some(k) = config.kp.to_vec(n, "kp")?.iter().find(|k| **k < 0.0) {
            return Err(Error::Config {
                field: "kp".to_owned(),
                reason: format!("{k} is negative; kp must be >= 0 (a negative gain drives the joints away from their goal)"),
            });
        }
        if let Some((_, joint)) = kp.iter().zip(&joints).find(|(k, _)| !k.is_finite()) {
            return Err(Error::Config {
                field: "kp".to_owned(),
                reason: format!(
                    "kp times the control range of joint {:?} is beyond the range of f64",
                    joint.name
                ),
            });
        }
        let velocity_limits = match &config.velocity_limits {
            None => None,
            Some(limits) => Some(limits.resolve(n, "velocity_limits", "joint")?),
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
        Ok(JointVelocityController {
            joints,
            scaler,
            velocity_limits,
            interpolator,
            use_torque_compensation: config.use_torque_compensation,
            policy_freq: config.policy_freq,
            pids: kp
                .iter()
                .map(|&k| Pid::new(PidGains::robosuite(k)))
                .collect(),
            goal: vec![0.0; n],
            has_goal: false,
            target: vec![0.0; n],
            saturated: false,
            torques: vec![0.0; n],
            velocities: vec![0.0; n],
            bias: vec![0.0; n],
        })
    }

    /// Sets the goal from an action already checked: `goal = clip(scaled
    /// action, velocity_limits)`, and the interpolator ramps towards it.
    fn apply_goal(&mut self, action: impl Iterator<Item = f64>) -> Result<()> {
        self.scaler.scale_into(action, &mut self.goal);
        if let Some((lo, hi)) = &self.velocity_limits {
            for ((goal, &lo), &hi) in self.goal.iter_mut().zip(lo).zip(hi) {
                *goal = clip(*goal, lo, hi);
            }
        }
        self.has_goal = true;
        if let Some(interp) = &mut self.interpolator {
            interp.set_goal(&self.goal)?;
        }
        Ok(())
    }

    /// Computes the joint torques for one substep (robosuite's
    /// `run_controller`) from the state of `sim` (velocities and bias
    /// forces as left by `mj_step1` or `mj_forward`).
    ///
    /// Without a goal yet, the goal of a zero action is set first (the
    /// centre of the output range, faithfully).
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        // FIX (non-finite state): read and check the state before any of
        // ours changes.
        (self.joints).read_dofs(sim.qvel(), "qvel", &mut self.velocities)?;
        if self.use_torque_compensation {
            (self.joints).read_dofs(sim.qfrc_bias(), "qfrc_bias", &mut self.bias)?;
        }
        if !self.has_goal {
            self.apply_goal(std::iter::repeat(0.0))?;
        }
        match &mut self.interpolator {
            Some(interp) => interp.next_into(&mut self.target),
            None => self.target.copy_from_slice(&self.goal),
        }
        let hold_integral = self.saturated;
        self.saturated = false;
        // All of length n: the indexing below needs no bounds checks.
        let n = self.joints.len();
        let (target, velocities, bias) =
            (&self.target[..n], &self.velocities[..n], &self.bias[..n]);
        let (pids, torques) = (&mut self.pids[..n], &mut self.torques[..n]);
        for (i, joint) in self.joints.iter().enumerate() {
            let err = target[i] - velocities[i];
            let mut tau = pids[i].compute(err, hold_integral);
            if self.use_torque_compensation {
                tau += bias[i];
            }
            if tau.is_nan() {
                return Err(Error::NonFinite {
                    what: format!(
                        "torque of joint {:?} (gains or integrated error beyond f64)",
                        joint.name
                    ),
                    index: i,
                    value: tau,
                });
            }
            let (lo, hi) = joint.ctrl_range;
            torques[i] = clip(tau, lo, hi);
            // Faithful: one clipped joint holds every joint's integral.
            self.saturated |= torques[i] != tau;
        }
        Ok(&self.torques)
    }

    /// The controlled joints and their actuators (robosuite's
    /// `joint_index`, `qpos_index`, `qvel_index` and `actuator_index`).
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }
    /// The goal velocity (robosuite's `goal_vel`), `None` before the first
    /// goal.
    pub fn goal(&self) -> Option<&[f64]> {
        self.has_goal.then_some(&self.goal[..])
    }
    /// The velocity target of the last substep (robosuite's `current_vel`):
    /// the interpolator's output, or without an interpolator the goal.
    pub fn target(&self) -> &[f64] {
        &self.target
    }
    /// Each joint's PID: its gains (`kp`, `ki`, `kd`) and state
    /// (`last_err`, `summed_err`, `derr_buf`).
    pub fn pids(&self) -> &[Pid] {
        &self.pids
    }
    /// Whether the last output was clipped (`saturated`); the integrals
    /// hold on the next substep when it was.
    pub fn saturated(&self) -> bool {
        self.saturated
    }
    /// The torques of the last substep (`torques`).
    pub fn torques(&self) -> &[f64] {
        &self.torques
    }
    /// The velocity limits, per joint, if configured (robosuite's
    /// `velocity_limits`).
    pub fn velocity_limits(&self) -> Option<(&[f64], &[f64])> {
        self.velocity_limits
            .as_ref()
            .map(|(lo, hi)| (&lo[..], &hi[..]))
    }
    /// The goal interpolator, if configured (robosuite's `interpolator`).
    pub fn interpolator(&self) -> Option<&LinearInterpolator> {
        self.interpolator.as_ref()
    }
    /// The action scaling: robosuite's `input_min`, `input_max`,
    /// `output_min` and `output_max`.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// Whether `qfrc_bias` is added to the torques (robosuite's
    /// `use_torque_compensation`).
    pub fn uses_torque_compensation(&self) -> bool {
        self.use_torque_compensation
    }
}

/// `JOINT_VELOCITY` on an arm, the torso or the head.
impl ControllerSettings for JointVelocityConfig {
    const TYPES: &'static [&'static str] = &["JOINT_VELOCITY"];
    const PARTS: &'static [&'static str] = JOINT_PARTS;

    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let joints = part.joint_set(sim)?;
        Ok(Box::new(JointVelocityController::with_joints(
            sim,
            joints,
            self.clone(),
        )?))
    }
}

impl Controller for JointVelocityController {
    /// The goal, the velocity target, the saturation flag, the torques,
    /// every joint's PID state and the interpolator's ramp.
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("goal", &self.goal);
        state.insert_flag("has_goal", self.has_goal);
        state.insert("target", &self.target);
        state.insert_flag("saturated", self.saturated);
        state.insert("torques", &self.torques);
        save_pid_states(&self.pids, &mut state);
        if let Some(interp) = &self.interpolator {
            interp.save(&mut state, "interpolator");
        }
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        // The arrays this controller saves, as it is built now.
        state.expect_like(&self.save_state())?;
        let mut next = self.clone();
        state.read_into("goal", &mut next.goal)?;
        next.has_goal = state.get_flag("has_goal")?;
        state.read_into("target", &mut next.target)?;
        next.saturated = state.get_flag("saturated")?;
        state.read_into("torques", &mut next.torques)?;
        let pids = load_pid_states(next.pids.len(), state)?;
        for (pid, saved) in next.pids.iter_mut().zip(pids) {
            pid.set_state(saved);
        }
        if let Some(interp) = &mut next.interpolator {
            *interp = interp.restored(state, "interpolator")?;
        }
        *self = next;
        Ok(())
    }
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    /// One per joint.
    fn control_dim(&self) -> usize {
        self.joints.len()
    }
    fn action_label(&self, entry: usize) -> String {
        joint_label(&self.joints, entry, "velocity")
    }
    /// robosuite's `set_goal`: the goal velocity is the scaled action,
    /// clipped to `velocity_limits`; the interpolator, if any, starts a new
    /// ramp towards it. A wrong length, NaN or infinite entry is an error
    /// and changes nothing (FIX).
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> Result<()> {
        check_values("JOINT_VELOCITY action", action, self.joints.len())?;
        self.apply_goal(action.iter().copied())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let torques = self.run_controller(sim)?;
        ctrl.copy_from_slice(torques);
        Ok(())
    }
    /// Clears goal, PID states and interpolator, as if just built (FIX:
    /// robosuite only gets this by building a new controller).
    fn reset(&mut self, _: &MjSim) -> Result<()> {
        self.goal.fill(0.0);
        self.has_goal = false;
        self.target.fill(0.0);
        self.pids.iter_mut().for_each(Pid::reset);
        self.saturated = false;
        self.torques.fill(0.0);
        if let Some(interp) = &mut self.interpolator {
            interp.reset();
        }
        Ok(())
    }
    /// `"JOINT_VELOCITY"`.
    fn name(&self) -> &str {
        "JOINT_VELOCITY"
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(self.policy_freq)
    }
    fn model_id(&self) -> Option<u64> {
        Some(self.joints.model_id())
    }
    /// `(input_min, input_max)`.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some(self.scaler.input_limits())
    }
    /// The velocity target of the last substep.
    fn targets(&self) -> Option<Targets<'_>> {
        Some(Targets::JointVelocity(&self.target))
    }
    /// robosuite's `reset_goal`: the goal becomes exactly zero (not the
    /// output centre) and the interpolator ramps towards it; the PID states
    /// are kept, faithfully.
    fn reset_goal(&mut self, _: &MjSim) -> Result<()> {
        self.goal.fill(0.0);
        self.has_goal = true;
        match &mut self.interpolator {
            Some(interp) => interp.set_goal(&self.goal),
            None => Ok(()),
        }
    }
}
