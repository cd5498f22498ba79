//! robosuite's `MobileBaseJointVelocityController` and its Legacy variant
//! (SPEC sections 4 and 5).

use std::fmt;
use std::str::FromStr;

use super::{ActionScaler, ControlledJoints, Controller, ScalarOrList};
use crate::error::{check_values, Error, Result};
use crate::sim::MjSim;

/// robosuite's `impedance_mode` of the mobile base controller: which gains
/// are part of the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImpedanceMode {
    /// `"fixed"`: the action is `[vel(n)]`.
    Fixed,
    /// `"variable"`: the action is `[damping_ratio(n), kp(n), vel(n)]`.
    Variable,
    /// `"variable_kp"`: the action is `[kp(n), vel(n)]`.
    VariableKp,
}

impl ImpedanceMode {
    /// All modes, in robosuite's spelling.
    pub const NAMES: [&'static str; 3] = ["fixed", "variable", "variable_kp"];

    /// robosuite's spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            ImpedanceMode::Fixed => "fixed",
            ImpedanceMode::Variable => "variable",
            ImpedanceMode::VariableKp => "variable_kp",
        }
    }

    /// How many action entries per joint: 1, 3 or 2.
    pub fn blocks(self) -> usize {
        match self {
            ImpedanceMode::Fixed => 1,
            ImpedanceMode::Variable => 3,
            ImpedanceMode::VariableKp => 2,
        }
    }
}

impl fmt::Display for ImpedanceMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ImpedanceMode {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "fixed" => Ok(ImpedanceMode::Fixed),
            "variable" => Ok(ImpedanceMode::Variable),
            "variable_kp" => Ok(ImpedanceMode::VariableKp),
            other => Err(Error::Config {
                field: "impedance_mode".to_owned(),
                reason: format!(
                    "unknown mode {other:?}; the valid modes are: {}",
                    ImpedanceMode::NAMES.join(", ")
                ),
            }),
        }
    }
}

/// Configuration of the mobile base controllers: the keyword arguments of
/// robosuite's `MobileBaseJointVelocityController`, with its defaults, plus
/// the frame site.
#[derive(Debug, Clone, PartialEq)]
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
    pub kp_limits: (ScalarOrList, ScalarOrList),
    /// `damping_ratio_limits` (default `[0, 100]`).
    pub damping_ratio_limits: (ScalarOrList, ScalarOrList),
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `qpos_limits` (default none): validated and kept; robosuite stores
    /// them and never applies them.
    pub qpos_limits: Option<(ScalarOrList, ScalarOrList)>,
    /// robosuite's `naming_prefix` (default empty): the frame site is
    /// `"{naming_prefix}center"` unless [`center_site`](Self::center_site)
    /// names one.
    pub naming_prefix: String,
    /// An explicit frame site name, overriding the prefix convention.
    pub center_site: Option<String>,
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
            kp_limits: (0.0.into(), 300.0.into()),
            damping_ratio_limits: (0.0.into(), 100.0.into()),
            policy_freq: 20.0,
            qpos_limits: None,
            naming_prefix: String::new(),
            center_site: None,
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

/// `yaw(R)` of a row-major rotation matrix (SPEC 4): robosuite's
/// `mat2euler(R)[2]`, in f64 (robosuite computes it in f32).
pub fn yaw_of(r: &[f64; 9]) -> f64 {
    let cy = (r[0] * r[0] + r[3] * r[3]).sqrt();
    if cy > 4.0 * f64::EPSILON {
        r[3].atan2(r[0])
    } else {
        0.0
    }
}

/// How the velocity block is taken from the current base frame into the
/// frame the base joints move in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Frame {
    /// SPEC 4: rotate `(v0, v1)` by `+theta`.
    Standard,
    /// SPEC 5, reversed forward joint: reorder to `(v1, v0)`, rotate by `-theta`.
    LegacyReversed,
}

/// robosuite's `MobileBaseJointVelocityController` for a holonomic base
/// whose joints are, in order, forward slide, side slide and yaw hinge,
/// driven by velocity actuators.
///
/// Actions are base velocities in the *current* base frame; the joints move
/// in the *initial* base frame, so [`set_goal`](Self::set_goal) rotates the
/// first two velocity entries by `theta = yaw(now) - yaw(initial)` (once per
/// policy step). [`run_controller`](Self::run_controller) maps the goal to
/// `ctrl = (hi + lo)/2 + (hi - lo)/2 * goal` per actuator, unclipped (the
/// control loop clips to ctrlrange).
///
/// Faithful quirks: kp and kd are kept and exposed but do not enter the
/// output (the velocity actuators' own gain tracks); the input/output
/// scaling parameters are validated but not applied (robosuite computes the
/// scaled action and discards it); [`reset_goal`](Self::reset_goal) sets the
/// goal to the current joint velocities.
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
    joints: ControlledJoints,
    site: usize,
    site_name: String,
    frame: Frame,
    mode: ImpedanceMode,
    policy_freq: f64,
    scaler: ActionScaler,
    qpos_limits: Option<(Vec<f64>, Vec<f64>)>,
    kp_config: Vec<f64>,
    kd_config: Vec<f64>,
    kp_min: Vec<f64>,
    kp_max: Vec<f64>,
    damping_min: Vec<f64>,
    damping_max: Vec<f64>,
    limits_low: Vec<f64>,
    limits_high: Vec<f64>,
    // state
    kp: Vec<f64>,
    kd: Vec<f64>,
    goal: Vec<f64>,
    has_goal: bool,
    initial_yaw: f64,
    current_yaw: f64,
    zero_action: Vec<f64>,
    /// The controls for the current goal, computed when it is set (they
    /// depend on nothing else), so that a substep only copies them, and
    /// only on the first substep of a goal.
    goal_ctrl: Vec<f64>,
    ctrl: Vec<f64>,
    /// Whether `ctrl` holds `goal_ctrl` already.
    ctrl_is_goal_ctrl: bool,
}

impl MobileBaseJointVelocityController {
    /// Builds the controller for the named base joints (forward, side, yaw).
    pub fn new<S: AsRef<str>>(sim: &MjSim, joints: &[S], config: MobileBaseConfig) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_joint_names(sim, joints)?,
            config,
        )
    }

    /// Builds the controller for the named base actuators; the joints are
    /// those their transmissions drive.
    pub fn from_actuators<S: AsRef<str>>(
        sim: &MjSim,
        actuators: &[S],
        config: MobileBaseConfig,
    ) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_actuator_names(sim, actuators)?,
            config,
        )
    }

    /// Builds the controller for joints already resolved against `sim`.
    pub fn with_joints(
        sim: &MjSim,
        joints: ControlledJoints,
        config: MobileBaseConfig,
    ) -> Result<Self> {
        Self::build(sim, joints, config, Frame::Standard)
    }

    fn build(
        sim: &MjSim,
        joints: ControlledJoints,
        config: MobileBaseConfig,
        frame: Frame,
    ) -> Result<Self> {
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
        let site_name = config.center_site_name();
        let site = sim.site_id(&site_name)?;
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
        let kp_min = config.kp_limits.0.to_vec(n, "kp_limits[0]")?;
        let kp_max = config.kp_limits.1.to_vec(n, "kp_limits[1]")?;
        let damping_min = config
            .damping_ratio_limits
            .0
            .to_vec(n, "damping_ratio_limits[0]")?;
        let damping_max = config
            .damping_ratio_limits
            .1
            .to_vec(n, "damping_ratio_limits[1]")?;
        check_ordered("kp_limits", &kp_min, &kp_max)?;
        check_ordered("damping_ratio_limits", &damping_min, &damping_max)?;
        let qpos_limits = match &config.qpos_limits {
            None => None,
            Some((lo, hi)) => {
                let lo = lo.to_vec(n, "qpos_limits[0]")?;
                let hi = hi.to_vec(n, "qpos_limits[1]")?;
                check_ordered("qpos_limits", &lo, &hi)?;
                Some((lo, hi))
            }
        };
        if !(config.policy_freq.is_finite() && config.policy_freq > 0.0) {
            return Err(Error::Config {
                field: "policy_freq".to_owned(),
                reason: format!("{} is not a positive number", config.policy_freq),
            });
        }
        let (input_min, input_max) = scaler.input_limits();
        let (limits_low, limits_high) = match config.impedance_mode {
            ImpedanceMode::Fixed => (input_min.to_vec(), input_max.to_vec()),
            ImpedanceMode::VariableKp => (
                [&kp_min[..], input_min].concat(),
                [&kp_max[..], input_max].concat(),
            ),
            ImpedanceMode::Variable => (
                [&damping_min[..], &kp_min[..], input_min].concat(),
                [&damping_max[..], &kp_max[..], input_max].concat(),
            ),
        };
        let initial_yaw = yaw_of(&sim.site_xmat(site)?);
        let control_dim = n * config.impedance_mode.blocks();
        Ok(MobileBaseJointVelocityController {
            joints,
            site,
            site_name,
            frame,
            mode: config.impedance_mode,
            policy_freq: config.policy_freq,
            scaler,
            qpos_limits,
            kp: kp.clone(),
            kd: kd.clone(),
            kp_config: kp,
            kd_config: kd,
            kp_min,
            kp_max,
            damping_min,
            damping_max,
            limits_low,
            limits_high,
            goal: vec![0.0; n],
            has_goal: false,
            initial_yaw,
            current_yaw: initial_yaw,
            zero_action: vec![0.0; control_dim],
            goal_ctrl: vec![0.0; n],
            ctrl: vec![0.0; n],
            ctrl_is_goal_ctrl: false,
        })
    }

    /// Takes a new action (robosuite's `set_goal`): updates kp/kd in the
    /// variable modes, and sets the goal to the velocity block rotated from
    /// the current into the initial base frame.
    ///
    /// A wrong length, NaN or infinite entry is an error and changes nothing.
    pub fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        self.joints.check_model(sim)?;
        check_values("mobile base action", action, self.control_dim())?;
        let xmat = sim.site_xmat(self.site)?;
        self.apply_goal(action, yaw_of(&xmat));
        Ok(())
    }

    fn apply_goal(&mut self, action: &[f64], yaw_now: f64) {
        let n = self.joints.len();
        let velocity = match self.mode {
            ImpedanceMode::Fixed => action,
            ImpedanceMode::VariableKp => {
                let (kp, vel) = action.split_at(n);
                self.update_gains(kp, None);
                vel
            }
            ImpedanceMode::Variable => {
                let (damping, rest) = action.split_at(n);
                let (kp, vel) = rest.split_at(n);
                self.update_gains(kp, Some(damping));
                vel
            }
        };
        self.current_yaw = yaw_now;
        let theta = yaw_now - self.initial_yaw;
        let (sin, cos) = theta.sin_cos();
        self.goal.copy_from_slice(velocity);
        match self.frame {
            Frame::Standard => {
                let (v0, v1) = (velocity[0], velocity[1]);
                self.goal[0] = v0 * cos - v1 * sin;
                self.goal[1] = v0 * sin + v1 * cos;
            }
            Frame::LegacyReversed => {
                let (v0, v1) = (velocity[1], velocity[0]);
                self.goal[0] = v0 * cos + v1 * sin;
                self.goal[1] = -v0 * sin + v1 * cos;
            }
        }
        self.has_goal = true;
        self.update_goal_ctrl();
    }

    /// robosuite's `run_controller` formula for the current goal:
    /// `(hi + lo)/2 + (hi - lo)/2 * goal`, unclipped.
    fn update_goal_ctrl(&mut self) {
        let limits = self.joints.ctrl_min.iter().zip(&self.joints.ctrl_max);
        for ((c, &g), (&lo, &hi)) in self.goal_ctrl.iter_mut().zip(&self.goal).zip(limits) {
            *c = 0.5 * (hi + lo) + 0.5 * (hi - lo) * g;
        }
        self.ctrl_is_goal_ctrl = false;
    }

    /// `kp = clip(kp, kp_limits)`, `kd = 2 sqrt(kp) clip(damping,
    /// damping_ratio_limits)` (`variable_kp`: `kd = 2 sqrt(kp)`).
    fn update_gains(&mut self, kp: &[f64], damping: Option<&[f64]>) {
        for (i, &k) in kp.iter().enumerate() {
            self.kp[i] = super::clip(k, self.kp_min[i], self.kp_max[i]);
            let root = 2.0 * self.kp[i].sqrt();
            self.kd[i] = match damping {
                Some(d) => root * super::clip(d[i], self.damping_min[i], self.damping_max[i]),
                None => root,
            };
        }
    }

    /// The actuator controls for one substep (robosuite's `run_controller`):
    /// `(hi + lo)/2 + (hi - lo)/2 * goal`, unclipped. Without a goal yet, the
    /// goal of a zero action is set first. The formula depends on the goal
    /// alone, so it is evaluated when the goal is set and copied here.
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        self.joints.check_model(sim)?;
        if !self.has_goal {
            let yaw_now = yaw_of(&sim.site_xmat(self.site)?);
            let zeros = std::mem::take(&mut self.zero_action);
            self.apply_goal(&zeros, yaw_now);
            self.zero_action = zeros;
        }
        if !self.ctrl_is_goal_ctrl {
            self.ctrl.copy_from_slice(&self.goal_ctrl);
            self.ctrl_is_goal_ctrl = true;
        }
        Ok(&self.ctrl)
    }

    /// robosuite's `reset_goal`: the goal becomes the current joint
    /// velocities (faithful, whatever their units), and the current centre
    /// site pose becomes the initial frame.
    pub fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.joints.check_model(sim)?;
        let yaw_now = yaw_of(&sim.site_xmat(self.site)?);
        let qvel = sim.qvel();
        for (g, &d) in self.goal.iter_mut().zip(&self.joints.dofs) {
            *g = qvel[d];
        }
        self.has_goal = true;
        self.update_goal_ctrl();
        self.initial_yaw = yaw_now;
        self.current_yaw = yaw_now;
        Ok(())
    }

    /// Clears the goal and the action-given gains and takes the current
    /// centre site pose as the initial frame, as if just built.
    pub fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.joints.check_model(sim)?;
        let yaw_now = yaw_of(&sim.site_xmat(self.site)?);
        self.goal.fill(0.0);
        self.has_goal = false;
        self.kp.copy_from_slice(&self.kp_config);
        self.kd.copy_from_slice(&self.kd_config);
        self.initial_yaw = yaw_now;
        self.current_yaw = yaw_now;
        self.ctrl.fill(0.0);
        self.ctrl_is_goal_ctrl = false;
        Ok(())
    }

    /// The controlled joints and their actuators.
    pub fn joints(&self) -> &ControlledJoints {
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
    /// The impedance mode.
    pub fn impedance_mode(&self) -> ImpedanceMode {
        self.mode
    }
    /// Yaw of the initial base frame (rad).
    pub fn initial_yaw(&self) -> f64 {
        self.initial_yaw
    }
    /// Yaw of the base at the last `set_goal` (rad).
    pub fn current_yaw(&self) -> f64 {
        self.current_yaw
    }
    /// The rotation applied at the last `set_goal`: current minus initial yaw.
    pub fn theta(&self) -> f64 {
        self.current_yaw - self.initial_yaw
    }
    /// The frame site's id and name.
    pub fn center_site(&self) -> (usize, &str) {
        (self.site, &self.site_name)
    }
    /// The (unused, faithfully) action scaling.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// The (unused, faithfully) position limits.
    pub fn qpos_limits(&self) -> Option<(&[f64], &[f64])> {
        self.qpos_limits.as_ref().map(|(lo, hi)| (&lo[..], &hi[..]))
    }
    /// `"JOINT_VELOCITY"` (robosuite's `name`).
    pub fn name(&self) -> &'static str {
        "JOINT_VELOCITY"
    }
    /// `n`, `2n` or `3n` by impedance mode (`control_dim`).
    pub fn control_dim(&self) -> usize {
        self.zero_action.len()
    }
    /// The action bounds by impedance mode (robosuite's `control_limits`):
    /// `[damping limits, kp limits, input]`, `[kp limits, input]` or `input`.
    pub fn control_limits(&self) -> (&[f64], &[f64]) {
        (&self.limits_low, &self.limits_high)
    }
    /// The actuators driven, in joint order.
    pub fn actuator_ids(&self) -> &[usize] {
        &self.joints.actuators
    }
    /// The policy frequency in Hz.
    pub fn policy_freq(&self) -> f64 {
        self.policy_freq
    }
}

fn check_ordered(field: &str, lo: &[f64], hi: &[f64]) -> Result<()> {
    match (0..lo.len()).find(|&i| lo[i] > hi[i]) {
        None => Ok(()),
        Some(i) => Err(Error::Config {
            field: field.to_owned(),
            reason: format!("minimum {} exceeds maximum {} for joint {i}", lo[i], hi[i]),
        }),
    }
}

/// robosuite's `LegacyMobileBaseJointVelocityController` (SPEC 5), for older
/// base models whose `joint_mobile_forward` slides along +y.
///
/// At construction the first controlled joint whose name contains
/// `joint_mobile_forward` is found; the base counts as *reversed* when its
/// model axis is exactly `(0, 1, 0)`. Reversed (which needs exactly 3
/// joints), the velocity block is reordered `[v1, v0, v2]` and rotated by
/// `-theta`; otherwise this is exactly the standard controller. Everything
/// else, FIXes included, is as [`MobileBaseJointVelocityController`], which
/// this dereferences to for read access.
#[derive(Debug, Clone)]
pub struct LegacyMobileBaseJointVelocityController {
    inner: MobileBaseJointVelocityController,
    reversed: bool,
}

impl LegacyMobileBaseJointVelocityController {
    /// Builds the controller for the named base joints.
    pub fn new<S: AsRef<str>>(sim: &MjSim, joints: &[S], config: MobileBaseConfig) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_joint_names(sim, joints)?,
            config,
        )
    }

    /// Builds the controller for the named base actuators.
    pub fn from_actuators<S: AsRef<str>>(
        sim: &MjSim,
        actuators: &[S],
        config: MobileBaseConfig,
    ) -> Result<Self> {
        Self::with_joints(
            sim,
            ControlledJoints::from_actuator_names(sim, actuators)?,
            config,
        )
    }

    /// Builds the controller for joints already resolved against `sim`.
    pub fn with_joints(
        sim: &MjSim,
        joints: ControlledJoints,
        config: MobileBaseConfig,
    ) -> Result<Self> {
        let forward = joints
            .names
            .iter()
            .position(|n| n.contains("joint_mobile_forward"));
        let reversed = match forward {
            Some(i) => sim.joint_axis(joints.joints[i])? == [0.0, 1.0, 0.0],
            None => false,
        };
        if reversed && joints.len() != 3 {
            return Err(Error::Config {
                field: "joints".to_owned(),
                reason: format!(
                    "a legacy base whose forward joint slides along +y needs exactly 3 joints (forward, side, yaw), got {}",
                    joints.len()
                ),
            });
        }
        let frame = if reversed {
            Frame::LegacyReversed
        } else {
            Frame::Standard
        };
        Ok(LegacyMobileBaseJointVelocityController {
            inner: MobileBaseJointVelocityController::build(sim, joints, config, frame)?,
            reversed,
        })
    }

    /// Whether the forward joint was detected as sliding along +y.
    pub fn reversed(&self) -> bool {
        self.reversed
    }

    /// See [`MobileBaseJointVelocityController::set_goal`].
    pub fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        self.inner.set_goal(sim, action)
    }

    /// See [`MobileBaseJointVelocityController::run_controller`].
    pub fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        self.inner.run_controller(sim)
    }

    /// See [`MobileBaseJointVelocityController::reset_goal`].
    pub fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.inner.reset_goal(sim)
    }

    /// See [`MobileBaseJointVelocityController::reset`].
    pub fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.inner.reset(sim)
    }
}

impl std::ops::Deref for LegacyMobileBaseJointVelocityController {
    type Target = MobileBaseJointVelocityController;
    fn deref(&self) -> &MobileBaseJointVelocityController {
        &self.inner
    }
}

impl Controller for MobileBaseJointVelocityController {
    fn name(&self) -> &'static str {
        MobileBaseJointVelocityController::name(self)
    }
    fn control_dim(&self) -> usize {
        MobileBaseJointVelocityController::control_dim(self)
    }
    fn control_limits(&self) -> (&[f64], &[f64]) {
        MobileBaseJointVelocityController::control_limits(self)
    }
    fn policy_freq(&self) -> f64 {
        self.policy_freq
    }
    fn joints(&self) -> &ControlledJoints {
        &self.joints
    }
    fn commanded_velocity(&self) -> &[f64] {
        &self.ctrl
    }
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        MobileBaseJointVelocityController::set_goal(self, sim, action)
    }
    fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        MobileBaseJointVelocityController::run_controller(self, sim)
    }
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        MobileBaseJointVelocityController::reset_goal(self, sim)
    }
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        MobileBaseJointVelocityController::reset(self, sim)
    }
}

impl Controller for LegacyMobileBaseJointVelocityController {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn control_dim(&self) -> usize {
        self.inner.control_dim()
    }
    fn control_limits(&self) -> (&[f64], &[f64]) {
        self.inner.control_limits()
    }
    fn policy_freq(&self) -> f64 {
        self.inner.policy_freq()
    }
    fn joints(&self) -> &ControlledJoints {
        &self.inner.joints
    }
    fn commanded_velocity(&self) -> &[f64] {
        &self.inner.ctrl
    }
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        self.inner.set_goal(sim, action)
    }
    fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]> {
        self.inner.run_controller(sim)
    }
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.inner.reset_goal(sim)
    }
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.inner.reset(sim)
    }
}
