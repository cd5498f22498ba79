//! robosuite's `MobileBaseJointVelocityController`, in its standard and
//! Legacy frame conventions (`docs/behaviour.md` sections 4 and 5).

use nalgebra::{Rotation2, Vector2, Vector3};

use super::orientation::yaw_of;
use super::{
    clip, ActionScaler, Bounds, Controller, ControllerState, ImpedanceMode, JointSet, ScalarOrList,
    Targets,
};
use crate::config::{ControllerSettings, PartConfig, ROBOSUITE_BASE_PREFIX};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// Configuration of the mobile base controller: the keyword arguments of
/// robosuite's `MobileBaseJointVelocityController`, with its defaults, plus
/// the frame site and the frame convention.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MobileBaseConfig {
    /// `input_max` (default 1); validated, not applied (faithful).
    pub input_max: ScalarOrList,
    /// `input_min` (default -1); validated, not applied (faithful).
    pub input_min: ScalarOrList,
    /// `output_max` (default 1); validated, not applied (faithful).
    pub output_max: ScalarOrList,
    /// `output_min` (default -1); validated, not applied (faithful).
    pub output_min: ScalarOrList,
    /// `kp` (default 50); kept and exposed, not used for the output.
    pub kp: ScalarOrList,
    /// `damping_ratio` (default 1): `kd = 2 sqrt(kp) damping_ratio`.
    pub damping_ratio: ScalarOrList,
    /// `impedance_mode` (default fixed).
    pub impedance_mode: ImpedanceMode,
    /// `kp_limits` (default `[0, 300]`): the clip of action-given kp.
    pub kp_limits: Bounds,
    /// `damping_ratio_limits` (default `[0, 100]`).
    pub damping_ratio_limits: Bounds,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `qpos_limits` (default none): validated and kept; robosuite stores
    /// them and never applies them.
    pub qpos_limits: Option<Bounds>,
    /// robosuite's `naming_prefix` (default empty): the frame site is
    /// `"{naming_prefix}center"` unless [`center_site`](Self::center_site)
    /// names one.
    pub naming_prefix: String,
    /// An explicit frame site name, overriding the prefix convention.
    pub center_site: Option<String>,
    /// The frame convention: robosuite's `JOINT_VELOCITY` (standard,
    /// the default) or `JOINT_VELOCITY_LEGACY`. Not a key of the part: the
    /// part's `"type"` decides it.
    #[serde(skip)]
    pub frame: BaseFrame,
}

impl Default for MobileBaseConfig {
    fn default() -> Self {
        MobileBaseConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 1.0.into(),
            output_min: (-1.0).into(),
            kp: 50.0.into(),
            damping_ratio: 1.0.into(),
            impedance_mode: ImpedanceMode::Fixed,
            kp_limits: Bounds::new(0.0, 300.0),
            damping_ratio_limits: Bounds::new(0.0, 100.0),
            policy_freq: 20.0,
            qpos_limits: None,
            naming_prefix: String::new(),
            center_site: None,
            frame: BaseFrame::Standard,
        }
    }
}

impl MobileBaseConfig {
    /// The frame site's name: the explicit one, else `naming_prefix + "center"`.
    pub fn center_site_name(&self) -> String {
        self.center_site
            .clone()
            .unwrap_or_else(|| format!("{}center", self.naming_prefix))
    }
}

/// How the base's joints are laid out, which decides how an action in the
/// base frame becomes joint velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BaseFrame {
    /// robosuite's `JOINT_VELOCITY`: the forward joint slides along the
    /// base's x axis; `(v0, v1)` is rotated by `theta`.
    /// FIX: robosuite 1.5.2 as released rotates by `-theta` here (the
    /// Legacy rotation), which on a turned base drives it `2 theta` off
    /// the commanded direction (`docs/behaviour.md` section 4, "base
    /// rotation sign").
    #[default]
    Standard,
    /// robosuite's `JOINT_VELOCITY_LEGACY`, for older bases whose
    /// `joint_mobile_forward` slides along +y. Detected when the controller
    /// is built: the first joint whose name contains `joint_mobile_forward`
    /// is *reversed* when its model axis is exactly `(0, 1, 0)`, and then
    /// `(v1, v0)` is rotated by `-theta`. A base that is not reversed moves
    /// as [`Standard`](Self::Standard).
    Legacy,
}

impl BaseFrame {
    /// robosuite's controller type name for the convention.
    pub fn type_name(self) -> &'static str {
        match self {
            BaseFrame::Standard => "JOINT_VELOCITY",
            BaseFrame::Legacy => "JOINT_VELOCITY_LEGACY",
        }
    }
}

/// robosuite's `MobileBaseJointVelocityController` (and, with
/// [`BaseFrame::Legacy`], its `LegacyMobileBaseJointVelocityController`)
/// for a holonomic base whose joints are, in order, forward slide, side
/// slide and yaw hinge, driven by velocity actuators.
///
/// Actions are base velocities in the *current* base frame; the joints move
/// in the *initial* base frame, so [`set_goal`](Controller::set_goal)
/// rotates the first two velocity entries by `theta = yaw(now) -
/// yaw(initial)` (once per policy step). [`run_controller`](Self::run_controller)
/// maps the goal to `ctrl = (hi + lo)/2 + (hi - lo)/2 * goal` per actuator,
/// unclipped (the control loop clips to ctrlrange).
///
/// Faithful quirks: kp and kd are kept and exposed but do not enter the
/// output (the velocity actuators' own gain tracks); the input/output
/// scaling parameters are validated but not applied (robosuite computes the
/// scaled action and discards it); [`reset_goal`](Controller::reset_goal)
/// sets the goal to the current joint velocities.
///
/// FIXes over robosuite:
/// - the rotation acts on the velocity block in every impedance mode
///   (robosuite rotates the first two entries of the whole action, i.e. the
///   damping or kp values in the variable modes, and then crashes on the
///   goal's length);
/// - the caller's action is never modified (robosuite rotates it in place);
/// - the initial base pose is captured at construction, so `set_goal`
///   before `reset_goal` works (robosuite crashes on `None`);
/// - a wrong-length, NaN or infinite action is an error that changes no
///   state; fewer than 2 joints, an unknown impedance mode, a missing centre
///   site or an actuator without ctrlrange are construction errors.
///
/// Build it after `forward()` (or a step) so that the centre site's pose,
/// captured as the initial frame, is current.
#[derive(Debug, Clone)]
pub struct MobileBaseJointVelocityController {
    joints: JointSet,
    site: usize,
    site_name: String,
    frame: BaseFrame,
    /// Legacy only: the forward joint slides along +y.
    reversed: bool,
    mode: ImpedanceMode,
    policy_freq: f64,
    scaler: ActionScaler,
    qpos_limits: Option<(Vec<f64>, Vec<f64>)>,
    /// kp and kd as configured, restored by `reset`.
    configured_gains: (Vec<f64>, Vec<f64>),
    kp_limits: (Vec<f64>, Vec<f64>),
    damping_limits: (Vec<f64>, Vec<f64>),
    control_limits: (Vec<f64>, Vec<f64>),
    zero_action: Vec<f64>,
    // state
    kp: Vec<f64>,
    kd: Vec<f64>,
    goal: Vec<f64>,
    has_goal: bool,
    initial_yaw: f64,
    current_yaw: f64,
    /// The controls of the last substep (robosuite's `vels`).
    ctrl: Vec<f64>,
}

impl MobileBaseJointVelocityController {
    /// Builds the controller for the named base joints (forward, side, yaw).
    pub fn new<S: AsRef<str>>(sim: &MjSim, joints: &[S], config: MobileBaseConfig) -> Result<Self> {
        Self::with_joints(sim, JointSet::from_joint_names(sim, joints)?, config)
    }

    /// Builds the controller for joints already resolved against `sim`
    /// (for example [`JointSet::from_actuator_names`]).
    pub fn with_joints(sim: &MjSim, joints: JointSet, config: MobileBaseConfig) -> Result<Self> {
        joints.check_model(sim)?;
        let n = joints.len();
        if n < 2 {
            return Err(Error::Config {
                field: "joints".to_owned(),
                reason: format!(
                    "a mobile base needs at least 2 joints (forward and side slides), got {n}"
                ),
            });
        }
        super::check_policy_freq(config.policy_freq)?;
        let reversed = match config.frame {
            BaseFrame::Standard => false,
            BaseFrame::Legacy => {
                let forward = joints
                    .iter()
                    .find(|j| j.name.contains("joint_mobile_forward"));
                match forward {
                    Some(j) => sim.model().joint_axis(j.id)? == Vector3::y(),
                    None => false,
                }
            }
        };
        if reversed && n != 3 {
            return Err(Error::Config {
                field: "joints".to_owned(),
                reason: format!(
                    "a legacy base whose forward joint slides along +y needs exactly 3 joints (forward, side, yaw), got {n}"
                ),
            });
        }
        let site_name = config.center_site_name();
        let site = sim.model().site_id(&site_name)?;
        let scaler = ActionScaler::new(
            n,
            &config.input_min,
            &config.input_max,
            &config.output_min,
            &config.output_max,
        )?;
        let kp = config.kp.to_vec(n, "kp")?;
        let damping = config.damping_ratio.to_vec(n, "damping_ratio")?;
        let kd: Vec<f64> = kp
            .iter()
            .zip(&damping)
            .map(|(k, d)| 2.0 * k.sqrt() * d)
            .collect();
        let pair = |limits: &Bounds, field: &str| limits.resolve(n, field, "joint");
        let kp_limits = pair(&config.kp_limits, "kp_limits")?;
        let damping_limits = pair(&config.damping_ratio_limits, "damping_ratio_limits")?;
        let qpos_limits = match &config.qpos_limits {
            None => None,
            Some(limits) => Some(pair(limits, "qpos_limits")?),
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
        let initial_yaw = yaw_of(&sim.site_xmat(site)?);
        Ok(MobileBaseJointVelocityController {
            joints,
            site,
            site_name,
            frame: config.frame,
            reversed,
            mode: config.impedance_mode,
            policy_freq: config.policy_freq,
            scaler,
            qpos_limits,
            kp: kp.clone(),
            kd: kd.clone(),
            configured_gains: (kp, kd),
            kp_limits,
            damping_limits,
            control_limits,
            zero_action: vec![0.0; n * config.impedance_mode.blocks()],
            goal: vec![0.0; n],
            has_goal: false,
            initial_yaw,
            current_yaw: initial_yaw,
            ctrl: vec![0.0; n],
        })
    }

    /// robosuite's `set_goal` on an action already checked: the gains of
    /// the variable modes, then the velocity block rotated from the current
    /// into the initial base frame.
    fn apply_goal(&mut self, action: &[f64], yaw_now: f64) {
        let n = self.joints.len();
        let velocity = match self.mode {
            ImpedanceMode::Fixed => action,
            ImpedanceMode::VariableKp => {
                let (kp, velocity) = action.split_at(n);
                self.update_gains(kp, None);
                velocity
            }
            ImpedanceMode::Variable => {
                let (damping, rest) = action.split_at(n);
                let (kp, velocity) = rest.split_at(n);
                self.update_gains(kp, Some(damping));
                velocity
            }
        };
        self.current_yaw = yaw_now;
        // FIX (rotate the velocity block): robosuite rotates the first two
        // entries of the whole action, in place.
        let rotation = Rotation2::new(yaw_now - self.initial_yaw);
        let planar = if self.reversed {
            rotation.inverse() * Vector2::new(velocity[1], velocity[0])
        } else {
            rotation * Vector2::new(velocity[0], velocity[1])
        };
        self.goal.copy_from_slice(velocity);
        self.goal[..2].copy_from_slice(planar.as_slice());
        self.has_goal = true;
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

    fn yaw(&self, sim: &MjSim) -> Result<f64> {
        Ok(yaw_of(&sim.site_xmat(self.site)?))
    }

    /// The actuator controls for one substep (robosuite's `run_controller`):
    /// `(hi + lo)/2 + (hi - lo)/2 * goal`, unclipped. Without a goal yet,
    /// the goal of a zero action is set first.
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        if !self.has_goal {
            let yaw_now = self.yaw(sim)?;
            let zeros = std::mem::take(&mut self.zero_action);
            self.apply_goal(&zeros, yaw_now);
            self.zero_action = zeros;
        }
        for ((ctrl, &goal), joint) in self.ctrl.iter_mut().zip(&self.goal).zip(&self.joints) {
            let (lo, hi) = joint.ctrl_range;
            *ctrl = 0.5 * (hi + lo) + 0.5 * (hi - lo) * goal;
        }
        Ok(&self.ctrl)
    }

    /// The controlled joints and their actuators (robosuite's
    /// `joint_index`, `qpos_index`, `qvel_index` and `actuator_index`).
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }
    /// The goal joint velocities (robosuite's `goal_qvel`), `None` before the
    /// first goal.
    pub fn goal(&self) -> Option<&[f64]> {
        self.has_goal.then_some(&self.goal[..])
    }
    /// The controls of the last substep (robosuite's `vels`).
    pub fn ctrl(&self) -> &[f64] {
        &self.ctrl
    }
    /// Current kp (robosuite's `kp`).
    pub fn kp(&self) -> &[f64] {
        &self.kp
    }
    /// Current kd (robosuite's `kd`).
    pub fn kd(&self) -> &[f64] {
        &self.kd
    }
    /// The impedance mode (robosuite's `impedance_mode`).
    pub fn impedance_mode(&self) -> ImpedanceMode {
        self.mode
    }
    /// The frame convention it was built with: robosuite's class,
    /// `MobileBaseJointVelocityController` or its Legacy one.
    pub fn frame(&self) -> BaseFrame {
        self.frame
    }
    /// The frame site's id and name (robosuite's `{naming_prefix}center`,
    /// whose pose `get_base_pose` reads).
    pub fn center_site(&self) -> (usize, &str) {
        (self.site, &self.site_name)
    }
    /// The (unused, faithfully) action scaling: robosuite's `input_min`,
    /// `input_max`, `output_min` and `output_max`.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// The (unused, faithfully) position limits (robosuite's
    /// `position_limits`).
    pub fn qpos_limits(&self) -> Option<(&[f64], &[f64])> {
        self.qpos_limits.as_ref().map(|(lo, hi)| (&lo[..], &hi[..]))
    }
}

/// `JOINT_VELOCITY` (standard frame) or `JOINT_VELOCITY_LEGACY` (Legacy
/// frame) on the base.
impl ControllerSettings for MobileBaseConfig {
    const TYPES: &'static [&'static str] = &["JOINT_VELOCITY", "JOINT_VELOCITY_LEGACY"];
    const PARTS: &'static [&'static str] = &["base"];

    fn for_type(self, type_name: &str) -> Self {
        let frame = if type_name == BaseFrame::Legacy.type_name() {
            BaseFrame::Legacy
        } else {
            BaseFrame::Standard
        };
        MobileBaseConfig { frame, ..self }
    }

    /// A base found by robosuite's naming (no `joints` or `actuators`
    /// given) has robosuite's base prefix, `mobilebase0_`, unless the
    /// config names a prefix or a center site.
    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let joints = part.joint_set(sim)?;
        let mut config = self.clone();
        if part.drives.is_none() && config.naming_prefix.is_empty() && config.center_site.is_none()
        {
            config.naming_prefix = ROBOSUITE_BASE_PREFIX.to_owned();
        }
        Ok(Box::new(MobileBaseJointVelocityController::with_joints(
            sim, joints, config,
        )?))
    }
}

impl Controller for MobileBaseJointVelocityController {
    /// The gains, the goal, the start and current yaw, the controls.
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("kp", &self.kp);
        state.insert("kd", &self.kd);
        state.insert("goal", &self.goal);
        state.insert_flag("has_goal", self.has_goal);
        state.insert("initial_yaw", &[self.initial_yaw]);
        state.insert("current_yaw", &[self.current_yaw]);
        state.insert("ctrl", &self.ctrl);
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        // The arrays this controller saves, as it is built now.
        state.expect_like(&self.save_state())?;
        let mut next = self.clone();
        state.read_into("kp", &mut next.kp)?;
        state.read_into("kd", &mut next.kd)?;
        state.read_into("goal", &mut next.goal)?;
        next.has_goal = state.get_flag("has_goal")?;
        next.initial_yaw = state.get_scalar("initial_yaw")?;
        next.current_yaw = state.get_scalar("current_yaw")?;
        state.read_into("ctrl", &mut next.ctrl)?;
        *self = next;
        Ok(())
    }
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    /// `n`, `2n` or `3n` by impedance mode.
    fn control_dim(&self) -> usize {
        self.zero_action.len()
    }
    /// `forward`, `side` and `yaw` velocities (after the gains in the
    /// variable modes).
    fn action_label(&self, entry: usize) -> String {
        const GOAL: [&str; 3] = ["forward velocity", "side velocity", "yaw velocity"];
        self.mode.action_label(3, entry, |i| GOAL[i].to_owned())
    }
    /// robosuite's `set_goal`: updates kp/kd in the variable modes, and sets
    /// the goal to the velocity block rotated from the current into the
    /// initial base frame. A wrong length, NaN or infinite entry is an
    /// error and changes nothing (FIX).
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        check_values("mobile base action", action, self.control_dim())?;
        let yaw_now = self.yaw(sim)?;
        self.apply_goal(action, yaw_now);
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let out = self.run_controller(sim)?;
        ctrl.copy_from_slice(out);
        Ok(())
    }
    /// Clears the goal and the action-given gains and takes the current
    /// centre site pose as the initial frame, as if just built.
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        let yaw_now = self.yaw(sim)?;
        self.goal.fill(0.0);
        self.has_goal = false;
        self.kp.clone_from(&self.configured_gains.0);
        self.kd.clone_from(&self.configured_gains.1);
        self.initial_yaw = yaw_now;
        self.current_yaw = yaw_now;
        self.ctrl.fill(0.0);
        Ok(())
    }
    /// `"JOINT_VELOCITY"`, in both frame conventions (as robosuite).
    fn name(&self) -> &str {
        "JOINT_VELOCITY"
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(self.policy_freq)
    }
    fn model_id(&self) -> Option<u64> {
        Some(self.joints.model_id())
    }
    /// By impedance mode: `[damping limits, kp limits, input]`, `[kp
    /// limits, input]` or `input`.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.control_limits.0, &self.control_limits.1))
    }
    /// The controls of the last substep: the velocity actuators' targets.
    fn targets(&self) -> Option<Targets<'_>> {
        Some(Targets::JointVelocity(&self.ctrl))
    }
    /// robosuite's `reset_goal`: the goal becomes the current joint
    /// velocities (faithful, whatever their units), and the current centre
    /// site pose becomes the initial frame.
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        let yaw_now = self.yaw(sim)?;
        self.joints.read_dofs(sim.qvel(), "qvel", &mut self.goal)?;
        self.has_goal = true;
        self.initial_yaw = yaw_now;
        self.current_yaw = yaw_now;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::ASSETS;

    const BASE_JOINTS: [&str; 3] = [
        "joint_mobile_forward",
        "joint_mobile_side",
        "joint_mobile_yaw",
    ];

    fn legacy(model: &str) -> MobileBaseJointVelocityController {
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
        sim.forward().unwrap();
        let config = MobileBaseConfig {
            frame: BaseFrame::Legacy,
            ..MobileBaseConfig::default()
        };
        MobileBaseJointVelocityController::new(&sim, &BASE_JOINTS, config).unwrap()
    }

    /// The Legacy convention finds the forward joint sliding along +y on
    /// robosuite's legacy base, and not on the standard one (the goals
    /// this changes: tests/it/mobile_base.rs).
    #[test]
    fn legacy_finds_a_reversed_base_by_its_forward_axis() {
        assert!(legacy("mobile_base_legacy.xml").reversed);
        assert!(!legacy("mobile_base.xml").reversed);
    }
}
