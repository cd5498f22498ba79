//! robosuite's `JointTorqueController` (`docs/behaviour.md`, "Joint torque
//! controller").

use super::ControllerState;
use super::{
    clip, ActionScaler, Bounds, Controller, Interpolation, JointSet, LinearInterpolator,
    ScalarOrList, Targets,
};
use crate::config::{ControllerSettings, PartConfig};
use crate::error::{check_values, Result};
use crate::sim::MjSim;

/// Configuration of a [`JointTorqueController`]: the keyword arguments of
/// robosuite's `JointTorqueController`, with its defaults.
///
/// robosuite's shipped `joint_torque.json` differs in `output_max`/`min`
/// (±0.1): [`robosuite_default_json`](Self::robosuite_default_json).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointTorqueConfig {
    /// `input_max` (default 1).
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default 0.05), in torque units (Nm or N).
    pub output_max: ScalarOrList,
    /// `output_min` (default -0.05).
    pub output_min: ScalarOrList,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `torque_limits` (default none: the actuators' control ranges):
    /// `[min, max]` the scaled goal torque is clipped to, each bound a
    /// number or one per joint.
    pub torque_limits: Option<Bounds>,
    /// `interpolation` (default none).
    #[serde(deserialize_with = "super::vocabulary::deserialize_interpolation")]
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` of the interpolator (default 0.2).
    pub ramp_ratio: f64,
    /// `use_torque_compensation` (default true): add `qfrc_bias`.
    pub use_torque_compensation: bool,
}

impl Default for JointTorqueConfig {
    fn default() -> Self {
        JointTorqueConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 0.05.into(),
            output_min: (-0.05).into(),
            policy_freq: 20.0,
            torque_limits: None,
            interpolation: None,
            ramp_ratio: 0.2,
            use_torque_compensation: true,
        }
    }
}

impl JointTorqueConfig {
    /// The values of robosuite's shipped `joint_torque.json`: outputs ±0.1,
    /// no torque limits (so the actuators' ranges), no interpolation.
    pub fn robosuite_default_json() -> Self {
        JointTorqueConfig {
            output_max: 0.1.into(),
            output_min: (-0.1).into(),
            ..Self::default()
        }
    }
}

/// robosuite's `JointTorqueController`: the scaled action is the joint
/// torque, plus gravity/Coriolis compensation.
///
/// Per policy step ([`set_goal`](Controller::set_goal)): `goal =
/// clip(scale(action), torque_limits)`. Per substep
/// ([`run_controller`](Self::run_controller)): `current = goal` (or the
/// interpolator's output), `tau = current + qfrc_bias`. The torques are not
/// clipped here; the control loop clips them to the actuators' ranges.
///
/// Differences from robosuite (the FIXes of `docs/behaviour.md`):
/// - a wrong-length, NaN or infinite action is an error that changes no
///   state; so are NaN or infinite bias forces;
/// - list settings of the wrong length and inverted ranges are
///   configuration errors;
/// - [`reset`](Controller::reset) clears goal and interpolator (robosuite
///   needs a new controller for that).
///
/// ```
/// use mjcontrol::controllers::{Controller, JointSet, JointTorqueConfig, JointTorqueController};
/// use mjcontrol::MjSim;
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// sim.forward()?;
/// let joints = JointSet::from_joint_names(&sim, &["joint1", "joint2"])?;
/// let mut arm = JointTorqueController::new(&sim, joints, JointTorqueConfig::robosuite_default_json())?;
/// arm.set_goal(&sim, &[1.0, -0.5])?;
/// assert_eq!(arm.goal(), Some(&[0.1, -0.05][..]));
/// let torques = arm.run_controller(&sim)?;
/// assert_eq!(torques[1], -0.05 + sim.qfrc_bias()[1]);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct JointTorqueController {
    joints: JointSet,
    scaler: ActionScaler,
    torque_limits: (Vec<f64>, Vec<f64>),
    interpolator: Option<LinearInterpolator>,
    use_torque_compensation: bool,
    policy_freq: f64,
    /// `goal_torque`, valid once `has_goal`.
    goal: Vec<f64>,
    has_goal: bool,
    /// `current_torque`: the torque before compensation of the last substep.
    current: Vec<f64>,
    /// The output of the last substep (`torques`).
    torques: Vec<f64>,
    /// The joints' `qfrc_bias` entries, read each substep.
    bias: Vec<f64>,
}

impl JointTorqueController {
    /// Builds the controller for joints resolved against `sim` (for example
    /// [`JointSet::from_joint_names`]).
    pub fn new(sim: &MjSim, joints: JointSet, config: JointTorqueConfig) -> Result<Self> {
        let n = super::check_joints(sim, &joints)?;
        super::check_policy_freq(config.policy_freq)?;
        let scaler = ActionScaler::new(
            n,
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        let torque_limits = match &config.torque_limits {
            Some(limits) => limits.resolve(n, "torque_limits", "joint")?,
            // robosuite's actuator_limits: the actuators' ctrlrange.
            None => joints.iter().map(|j| j.ctrl_range).unzip(),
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
        Ok(JointTorqueController {
            joints,
            scaler,
            torque_limits,
            interpolator,
            use_torque_compensation: config.use_torque_compensation,
            policy_freq: config.policy_freq,
            goal: vec![0.0; n],
            has_goal: false,
            current: vec![0.0; n],
            torques: vec![0.0; n],
            bias: vec![0.0; n],
        })
    }

    /// Sets the goal from an action already checked: `goal = clip(scaled
    /// action, torque_limits)`, and the interpolator ramps towards it.
    fn apply_goal(&mut self, action: impl Iterator<Item = f64>) -> Result<()> {
        self.scaler.scale_into(action, &mut self.goal);
        let (lo, hi) = &self.torque_limits;
        for ((goal, &lo), &hi) in self.goal.iter_mut().zip(lo).zip(hi) {
            *goal = clip(*goal, lo, hi);
        }
        self.has_goal = true;
        match &mut self.interpolator {
            Some(interp) => interp.set_goal(&self.goal),
            None => Ok(()),
        }
    }

    /// Computes the joint torques for one substep (robosuite's
    /// `run_controller`) from the bias forces of `sim` (as left by
    /// `mj_step1` or `mj_forward`).
    ///
    /// Without a goal yet, the goal of a zero action is set first (the
    /// centre of the output range, clipped, faithfully).
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        // FIX (non-finite state): read and check before any state changes.
        if self.use_torque_compensation {
            (self.joints).read_dofs(sim.qfrc_bias(), "qfrc_bias", &mut self.bias)?;
        }
        if !self.has_goal {
            self.apply_goal(std::iter::repeat(0.0))?;
        }
        match &mut self.interpolator {
            Some(interp) => interp.next_into(&mut self.current),
            None => self.current.copy_from_slice(&self.goal),
        }
        if self.use_torque_compensation {
            for ((t, &c), &b) in self.torques.iter_mut().zip(&self.current).zip(&self.bias) {
                *t = c + b;
            }
        } else {
            self.torques.copy_from_slice(&self.current);
        }
        Ok(&self.torques)
    }

    /// The controlled joints and their actuators (robosuite's
    /// `joint_index`, `qpos_index`, `qvel_index` and `actuator_index`).
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }
    /// The goal torque (robosuite's `goal_torque`), `None` before the
    /// first goal.
    pub fn goal(&self) -> Option<&[f64]> {
        self.has_goal.then_some(&self.goal[..])
    }
    /// The torque of the last substep before compensation (robosuite's
    /// `current_torque`): the interpolator's output, or the goal.
    pub fn current_torque(&self) -> &[f64] {
        &self.current
    }
    /// The torques of the last substep (robosuite's `torques`), unclipped.
    pub fn torques(&self) -> &[f64] {
        &self.torques
    }
    /// The bounds of the goal torque, per joint (robosuite's
    /// `torque_limits`).
    pub fn torque_limits(&self) -> (&[f64], &[f64]) {
        (&self.torque_limits.0, &self.torque_limits.1)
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

/// `JOINT_TORQUE` on an arm (robosuite's arm factory).
impl ControllerSettings for JointTorqueConfig {
    const TYPES: &'static [&'static str] = &["JOINT_TORQUE"];
    /// robosuite's arm and legs factories take it.
    const PARTS: &'static [&'static str] = &["right", "left", "legs"];

    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let joints = part.joint_set(sim)?;
        Ok(Box::new(JointTorqueController::new(
            sim,
            joints,
            self.clone(),
        )?))
    }
}

impl Controller for JointTorqueController {
    /// The goal, the torque before compensation, the torques and the
    /// interpolator's ramp.
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("goal", &self.goal);
        state.insert_flag("has_goal", self.has_goal);
        state.insert("current", &self.current);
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
        state.read_into("goal", &mut next.goal)?;
        next.has_goal = state.get_flag("has_goal")?;
        state.read_into("current", &mut next.current)?;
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
    /// One per joint.
    fn control_dim(&self) -> usize {
        self.joints.len()
    }
    /// The torque of the last substep before compensation (robosuite's
    /// `current_torque`).
    fn targets(&self) -> Option<Targets<'_>> {
        Some(Targets::JointTorque(&self.current))
    }
    fn action_label(&self, entry: usize) -> String {
        super::joint_label(&self.joints, entry, "torque")
    }
    /// robosuite's `set_goal`: the goal torque is the scaled action,
    /// clipped to `torque_limits`; the interpolator, if any, starts a new
    /// ramp towards it. A wrong length, NaN or infinite entry is an error
    /// and changes nothing (FIX).
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> Result<()> {
        check_values("JOINT_TORQUE action", action, self.joints.len())?;
        self.apply_goal(action.iter().copied())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let torques = self.run_controller(sim)?;
        ctrl.copy_from_slice(torques);
        Ok(())
    }
    /// Clears goal, torques and interpolator, as if just built (FIX:
    /// robosuite only gets this by building a new controller).
    fn reset(&mut self, _: &MjSim) -> Result<()> {
        self.goal.fill(0.0);
        self.has_goal = false;
        self.current.fill(0.0);
        self.torques.fill(0.0);
        if let Some(interp) = &mut self.interpolator {
            interp.reset();
        }
        Ok(())
    }
    /// `"JOINT_TORQUE"`.
    fn name(&self) -> &str {
        "JOINT_TORQUE"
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
    /// robosuite's `reset_goal`: the goal becomes exactly zero (not the
    /// output centre) and the interpolator ramps towards it.
    fn reset_goal(&mut self, _: &MjSim) -> Result<()> {
        self.goal.fill(0.0);
        self.has_goal = true;
        match &mut self.interpolator {
            Some(interp) => interp.set_goal(&self.goal),
            None => Ok(()),
        }
    }
}
