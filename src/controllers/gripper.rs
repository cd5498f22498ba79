//! robosuite's gripper control (`docs/behaviour.md`, section "Gripper"):
//! the `GRIP` part controller, robosuite's `SimpleGripController`, and the
//! actuators it drives; each gripper's action formatting is in
//! `gripper_format.rs`.

use super::gripper_format::check_action;
use super::{
    ActionScaler, Bounds, Controller, ControllerState, GripperFormat, GripperKind, Interpolation,
    ScalarOrList,
};
use crate::config::{ControllerSettings, PartConfig, GRIPPER_PARTS};
use crate::error::{ElementKind, Error, Result, Unusable};
use crate::sim::JointType;
use crate::sim::MjSim;

/// The actuators a gripper controller drives, in the order of its
/// formatted action (robosuite's `gripper.actuators`): each with a control
/// range, and a joint or a tendon as its transmission (robosuite's xArm7
/// gripper pulls one tendon that couples both fingers).
#[derive(Debug, Clone, PartialEq)]
pub struct GripperActuators {
    model_id: u64,
    ids: Vec<usize>,
    names: Vec<String>,
    ctrl_ranges: Vec<(f64, f64)>,
    moves: Vec<Moves>,
}

/// What a gripper actuator moves, whose velocity
/// [`reset_goal`](Controller::reset_goal) reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Moves {
    /// A hinge or slide joint's dof.
    Dof(usize),
    /// A tendon.
    Tendon(usize),
}

impl GripperActuators {
    /// Resolves actuators by name. Each must have a control range and
    /// drive a hinge or slide joint or a tendon; none may come twice.
    pub fn from_names<S: AsRef<str>>(sim: &MjSim, names: &[S]) -> Result<Self> {
        let mut found = GripperActuators {
            model_id: sim.model().id(),
            ids: Vec::with_capacity(names.len()),
            names: Vec::with_capacity(names.len()),
            ctrl_ranges: Vec::with_capacity(names.len()),
            moves: Vec::with_capacity(names.len()),
        };
        for name in names {
            let name = name.as_ref();
            let id = sim.model().actuator_id(name)?;
            if found.ids.contains(&id) {
                return Err(Error::UnusableElement {
                    kind: ElementKind::Actuator,
                    id,
                    name: name.to_owned(),
                    why: Unusable::ListedTwice,
                });
            }
            let moves = match (
                sim.model().actuator_joint(id)?,
                sim.model().actuator_tendon(id)?,
            ) {
                (Some(joint), _) => match sim.model().joint_type(joint)? {
                    JointType::Hinge | JointType::Slide => {
                        Moves::Dof(sim.model().joint_dof_addr(joint)?)
                    }
                    other => {
                        return Err(Error::UnusableElement {
                            kind: ElementKind::Actuator,
                            id,
                            name: name.to_owned(),
                            why: Unusable::GripperJoint { found: other },
                        })
                    }
                },
                (None, Some(tendon)) => Moves::Tendon(tendon),
                (None, None) => {
                    return Err(Error::UnusableElement {
                        kind: ElementKind::Actuator,
                        id,
                        name: name.to_owned(),
                        why: Unusable::NeitherJointNorTendon,
                    })
                }
            };
            // FIX (actuator without ctrlrange), as for joints.
            let ctrl_range =
                sim.model()
                    .actuator_ctrlrange(id)?
                    .ok_or_else(|| Error::UnusableElement {
                        kind: ElementKind::Actuator,
                        id,
                        name: name.to_owned(),
                        why: Unusable::NoControlRange,
                    })?;
            found.ids.push(id);
            found.names.push(name.to_owned());
            found.ctrl_ranges.push(ctrl_range);
            found.moves.push(moves);
        }
        Ok(found)
    }

    /// The actuator ids.
    pub fn ids(&self) -> &[usize] {
        &self.ids
    }
    /// Their names.
    pub fn names(&self) -> &[String] {
        &self.names
    }
    /// Their control ranges `(lo, hi)`.
    pub fn ctrl_ranges(&self) -> &[(f64, f64)] {
        &self.ctrl_ranges
    }
    /// Number of actuators.
    pub fn len(&self) -> usize {
        self.ids.len()
    }
    /// Whether there are none (robosuite's `NullGripper`).
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
    /// The id of the model they were resolved in.
    pub fn model_id(&self) -> u64 {
        self.model_id
    }

    /// The velocity of what each actuator moves (its joint's `qvel`, its
    /// tendon's `ten_velocity`) into `out`. A NaN or infinite one is an
    /// error, and `out` is then partly written.
    fn read_velocities(&self, sim: &MjSim, out: &mut [f64]) -> Result<()> {
        for (i, (moves, o)) in self.moves.iter().zip(out.iter_mut()).enumerate() {
            let (what, value) = match *moves {
                Moves::Dof(dof) => ("qvel", sim.qvel().get(dof)),
                Moves::Tendon(tendon) => ("ten_velocity", sim.ten_velocity().get(tendon)),
            };
            let value = value.copied().unwrap_or(f64::NAN);
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    what: format!("{what} of gripper actuator {:?}", self.names[i]),
                    index: i,
                    value,
                });
            }
            *o = value;
        }
        Ok(())
    }
}

/// Configuration of a [`SimpleGripController`]: the keyword arguments of
/// robosuite's `SimpleGripController`, with its defaults.
///
/// robosuite's shipped configs give a gripper only `{"type": "GRIP"}`
/// (some add `"use_action_scaling": false`), and robosuite's `Robot`
/// passes on only those two keys: the limits below take effect in
/// robosuite only when the class is built directly. See
/// [`as_robosuite_robot_passes`](Self::as_robosuite_robot_passes).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GripConfig {
    /// `input_max` (default 1), one number or one per actuator.
    pub input_max: ScalarOrList,
    /// `input_min` (default -1).
    pub input_min: ScalarOrList,
    /// `output_max` (default 1).
    pub output_max: ScalarOrList,
    /// `output_min` (default -1).
    pub output_min: ScalarOrList,
    /// `policy_freq` in Hz (default 20).
    pub policy_freq: f64,
    /// `qpos_limits` `[min, max]` (default none): stored and checked, and,
    /// as in robosuite, used for nothing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub qpos_limits: Option<Bounds>,
    /// `use_action_scaling` (default true): scale the formatted action
    /// from the input to the output range, then map `[-1, 1]` onto each
    /// actuator's ctrlrange. Without it the formatted action is the
    /// control itself (clipped to the ctrlrange on its way into
    /// `data.ctrl`).
    pub use_action_scaling: bool,
    /// `interpolation` (default none). robosuite's gripper factory never
    /// builds an interpolator for `GRIP`, whatever the config says: here
    /// `"linear"` is an error (FIX) rather than silently ignored.
    #[serde(deserialize_with = "super::vocabulary::deserialize_interpolation")]
    pub interpolation: Option<Interpolation>,
    /// `ramp_ratio` (default 0.2): accepted because robosuite's configs
    /// carry it; it has no effect (no interpolator).
    pub ramp_ratio: f64,
    /// The gripper model, by robosuite's class name (robosuite's robot
    /// argument `gripper_types`; its configs do not say). Default: told
    /// from the gripper's actuator names where they tell one gripper
    /// ([`GripperKind::recognise`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gripper_type: Option<GripperKind>,
}

impl Default for GripConfig {
    fn default() -> Self {
        GripConfig {
            input_max: 1.0.into(),
            input_min: (-1.0).into(),
            output_max: 1.0.into(),
            output_min: (-1.0).into(),
            policy_freq: 20.0,
            qpos_limits: None,
            use_action_scaling: true,
            interpolation: None,
            ramp_ratio: 0.2,
            gripper_type: None,
        }
    }
}

/// `GRIP` on a gripper part (`right_gripper`, `left_gripper`: an arm's
/// nested `"gripper"` entry in robosuite's configs).
impl ControllerSettings for GripConfig {
    const TYPES: &'static [&'static str] = &["GRIP"];
    const PARTS: &'static [&'static str] = GRIPPER_PARTS;

    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        let actuators = GripperActuators::from_names(sim, &part.actuator_names(sim)?)?;
        let kind = match (self.gripper_type, GripperKind::recognise(&actuators)) {
            (Some(given), Ok(told))
                if given != told && !(given.is_robotiq() && told.is_robotiq()) =>
            {
                return Err(Error::Config {
                    field: "gripper_type".to_owned(),
                    reason: format!(
                        "{} contradicts the gripper's actuators {:?}, which are robosuite's {}; \
                         give {} or leave gripper_type out",
                        given.robosuite_name(),
                        actuators.names(),
                        told.robosuite_name(),
                        told.robosuite_name()
                    ),
                });
            }
            // Robotiq's 85 and 140 share their actuator names: the range
            // that tells them apart may be a model's own, so the config's
            // word stands.
            (Some(given), _) => given,
            (None, told) => told?,
        };
        Ok(Box::new(SimpleGripController::with_actuators(
            sim,
            actuators,
            kind,
            self.clone(),
        )?))
    }
}

impl GripConfig {
    /// The config as robosuite's `Robot._load_arm_controllers` hands it to
    /// the controller: `use_action_scaling` kept, every other setting at
    /// its default (robosuite passes `policy_freq` from the robot's control
    /// frequency, given here as `policy_freq`).
    pub fn as_robosuite_robot_passes(&self, policy_freq: f64) -> GripConfig {
        GripConfig {
            use_action_scaling: self.use_action_scaling,
            policy_freq,
            ..GripConfig::default()
        }
    }
}

/// robosuite's `SimpleGripController` (part type `GRIP`), together with
/// its gripper's action formatting: the controller of a gripper's
/// position actuators.
///
/// Per policy step ([`set_goal`](Controller::set_goal)): the gripper's
/// action of [`dof`](GripperKind::dof) values is formatted by the gripper's
/// rule ([`GripperFormat`], robosuite's `format_action`, applied by
/// robosuite's `CompositeController`), then, with `use_action_scaling`,
/// scaled from `[input_min, input_max]` to `[output_min, output_max]`
/// (robosuite's `scale_action`): the goal. Per substep
/// ([`run_controller`](Self::run_controller)): with `use_action_scaling`,
/// `ctrl = (hi + lo) / 2 + (hi - lo) / 2 * goal` for each actuator's
/// ctrlrange `[lo, hi]`, without it `ctrl = goal`; the loop clips it to
/// the ctrlrange. robosuite calls the goal `goal_qvel`, but it is a
/// position set point of the actuators.
///
/// Differences from robosuite (the FIXes of `docs/behaviour.md`): a
/// wrong-length, NaN or infinite action is an error that changes nothing;
/// `interpolation: "linear"` is an error (robosuite ignores it); the list
/// settings of the wrong length and inverted or empty ranges are errors;
/// [`name`](Controller::name) is `"GRIP"` (robosuite's says
/// `"JOINT_VELOCITY"`); [`reset_goal`](Controller::reset_goal) reads the
/// actuated joints' velocities (robosuite: every joint of the gripper,
/// which breaks its next `run_controller` when the gripper has passive
/// joints).
///
/// ```
/// use mjcontrol::controllers::{Controller, GripConfig, GripperKind, SimpleGripController};
/// use mjcontrol::MjSim;
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator_gripper.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// let mut grip = SimpleGripController::for_gripper(
///     &sim, "gripper0_right_", GripperKind::PandaGripper, GripConfig::default())?;
/// grip.set_goal(&sim, &[1.0])?; // close, one step of 0.2
/// assert_eq!(grip.format().formatted(), &[-0.2, 0.2]);
/// // finger 1 in [0, 0.04], finger 2 in [-0.04, 0]: both 0.4 of the way closed
/// assert_eq!(grip.run_controller(&sim)?, &[0.016, -0.016]);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct SimpleGripController {
    actuators: GripperActuators,
    format: GripperFormat,
    scaler: ActionScaler,
    use_action_scaling: bool,
    policy_freq: f64,
    qpos_limits: Option<(Vec<f64>, Vec<f64>)>,
    /// `[-1; dof]` and `[1; dof]`: the composite controller's action
    /// limits of a gripper.
    limits: (Vec<f64>, Vec<f64>),
    /// Per actuator `0.5 * (hi + lo)` and `0.5 * (hi - lo)`.
    bias: Vec<f64>,
    weight: Vec<f64>,
    /// robosuite's `goal_qvel`, valid once `has_goal`.
    goal: Vec<f64>,
    has_goal: bool,
    /// The output of the last substep (robosuite's `vels`).
    output: Vec<f64>,
    /// The velocities of what the actuators move, read by `reset_goal`.
    velocities: Vec<f64>,
}

impl SimpleGripController {
    /// Builds the controller for the named actuators of `sim`'s model (in
    /// the order of the gripper's formatted action: robosuite's
    /// `gripper.actuators`); each must drive one hinge or slide joint or a
    /// tendon and have a control range. There must be one per control of
    /// `kind`'s formatted action ([`GripperKind::output_len`]).
    pub fn new<S: AsRef<str>>(
        sim: &MjSim,
        actuators: &[S],
        kind: GripperKind,
        config: GripConfig,
    ) -> Result<Self> {
        Self::with_actuators(
            sim,
            GripperActuators::from_names(sim, actuators)?,
            kind,
            config,
        )
    }

    /// Builds the controller for the actuators of the gripper whose names
    /// start with `prefix` (robosuite's naming: `gripper0_right_`), in the
    /// model's order, as robosuite takes a gripper model's `actuators`.
    pub fn for_gripper(
        sim: &MjSim,
        prefix: &str,
        kind: GripperKind,
        config: GripConfig,
    ) -> Result<Self> {
        let all = sim.model().names(ElementKind::Actuator);
        let mine: Vec<&String> = all.iter().filter(|n| n.starts_with(prefix)).collect();
        if mine.is_empty() && kind.output_len() > 0 {
            return Err(Error::Config {
                field: "naming_prefix".to_owned(),
                reason: format!(
                    "no actuator's name starts with {prefix:?}; the model's actuators are: {}",
                    all.join(", ")
                ),
            });
        }
        Self::new(sim, &mine, kind, config)
    }

    /// Builds the controller for actuators already resolved against `sim`.
    pub fn with_actuators(
        sim: &MjSim,
        actuators: GripperActuators,
        kind: GripperKind,
        config: GripConfig,
    ) -> Result<Self> {
        sim.model().check_id(actuators.model_id())?;
        let n = actuators.len();
        if n != kind.output_len() {
            return Err(Error::Config {
                field: "actuators".to_owned(),
                reason: format!(
                    "{kind} formats its action into {} control{}, one per actuator, but {n} \
                     actuator{} given",
                    kind.output_len(),
                    if kind.output_len() == 1 { "" } else { "s" },
                    if n == 1 { " was" } else { "s were" }
                ),
            });
        }
        super::check_policy_freq(config.policy_freq)?;
        if let Some(interpolation) = config.interpolation {
            return Err(Error::Config {
                field: "interpolation".to_owned(),
                reason: format!(
                    "{interpolation:?} is not available for GRIP: robosuite's gripper factory \
                     never interpolates (it ignores the setting); use null"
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
        let qpos_limits = match &config.qpos_limits {
            None => None,
            Some(limits) => Some(limits.resolve(n, "qpos_limits", "actuator")?),
        };
        let dof = kind.dof();
        let (bias, weight) = (actuators.ctrl_ranges().iter())
            .map(|&(lo, hi)| (0.5 * (hi + lo), 0.5 * (hi - lo)))
            .unzip();
        Ok(SimpleGripController {
            actuators,
            format: GripperFormat::new(kind),
            scaler,
            use_action_scaling: config.use_action_scaling,
            policy_freq: config.policy_freq,
            qpos_limits,
            limits: (vec![-1.0; dof], vec![1.0; dof]),
            bias,
            weight,
            goal: vec![0.0; n],
            has_goal: false,
            output: vec![0.0; n],
            velocities: vec![0.0; n],
        })
    }

    /// robosuite's `SimpleGripController.set_goal` of an already formatted
    /// action of one value per actuator: scaled, or taken as it is.
    fn apply_goal(
        scaler: &ActionScaler,
        use_action_scaling: bool,
        formatted: impl Iterator<Item = f64>,
        goal: &mut [f64],
    ) {
        if use_action_scaling {
            scaler.scale_into(formatted, goal);
        } else {
            for (g, f) in goal.iter_mut().zip(formatted) {
                *g = f;
            }
        }
    }

    /// Computes the actuators' controls for one substep (robosuite's
    /// `run_controller`), before the loop clips them to the ctrlrange.
    ///
    /// Without a goal yet, robosuite's `set_goal(zeros)` comes first: the
    /// goal of a formatted action of zeros, the gripper's formatting
    /// bypassed (faithfully: the centre of the output range).
    pub fn run_controller(&mut self, _sim: &MjSim) -> Result<&[f64]> {
        if !self.has_goal {
            let zeros = std::iter::repeat(0.0);
            Self::apply_goal(&self.scaler, self.use_action_scaling, zeros, &mut self.goal);
            self.has_goal = true;
        }
        if self.use_action_scaling {
            for ((o, g), (b, w)) in
                (self.output.iter_mut().zip(&self.goal)).zip(self.bias.iter().zip(&self.weight))
            {
                *o = b + w * g;
            }
        } else {
            self.output.copy_from_slice(&self.goal);
        }
        Ok(&self.output)
    }

    /// The gripper (robosuite's robot argument `gripper_types`, or the
    /// one its actuators' names tell).
    pub fn kind(&self) -> GripperKind {
        self.format.kind()
    }
    /// The gripper's formatting and its state (`current_action`).
    pub fn format(&self) -> &GripperFormat {
        &self.format
    }
    /// The actuators, their control ranges and what they move (robosuite's
    /// `actuator_index` and `actuator_min`/`actuator_max`).
    pub fn gripper_actuators(&self) -> &GripperActuators {
        &self.actuators
    }
    /// The goal (robosuite's `goal_qvel`), `None` before the first.
    pub fn goal(&self) -> Option<&[f64]> {
        self.has_goal.then_some(&self.goal[..])
    }
    /// The controls of the last substep, before the loop's clip
    /// (robosuite's `vels`).
    pub fn output(&self) -> &[f64] {
        &self.output
    }
    /// Whether the formatted action is scaled and mapped onto the
    /// ctrlrange (`use_action_scaling`).
    pub fn uses_action_scaling(&self) -> bool {
        self.use_action_scaling
    }
    /// The action scaling: robosuite's `input_min`, `input_max`,
    /// `output_min` and `output_max`.
    pub fn scaler(&self) -> &ActionScaler {
        &self.scaler
    }
    /// `qpos_limits`, per actuator, if configured (unused, as in robosuite).
    pub fn qpos_limits(&self) -> Option<(&[f64], &[f64])> {
        self.qpos_limits.as_ref().map(|(lo, hi)| (&lo[..], &hi[..]))
    }
}

impl Controller for SimpleGripController {
    /// The gripper's running value (robosuite's `current_action`) and
    /// formatted action, the goal and the output.
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("current_action", &self.format.current);
        state.insert("formatted", &self.format.out);
        state.insert("goal", &self.goal);
        state.insert_flag("has_goal", self.has_goal);
        state.insert("output", &self.output);
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        // The arrays this controller saves, as it is built now.
        state.expect_like(&self.save_state())?;
        let mut next = self.clone();
        state.read_into("current_action", &mut next.format.current)?;
        state.read_into("formatted", &mut next.format.out)?;
        state.read_into("goal", &mut next.goal)?;
        next.has_goal = state.get_flag("has_goal")?;
        state.read_into("output", &mut next.output)?;
        *self = next;
        Ok(())
    }
    fn actuators(&self) -> &[usize] {
        self.actuators.ids()
    }
    /// The gripper's [`dof`](GripperKind::dof): the policy's action for it.
    fn control_dim(&self) -> usize {
        self.kind().dof()
    }
    fn action_label(&self, entry: usize) -> String {
        match self.kind().dof() {
            1 => "grip (> 0 closes, < 0 opens)".to_owned(),
            _ => format!("grip {entry}"),
        }
    }
    /// The gripper's `format_action`, then robosuite's `set_goal`. A wrong
    /// length, NaN or infinite entry is an error and changes nothing (FIX).
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> Result<()> {
        check_action(self.kind(), action)?;
        self.format.format_checked(action);
        let formatted = self.format.out.iter().copied();
        Self::apply_goal(
            &self.scaler,
            self.use_action_scaling,
            formatted,
            &mut self.goal,
        );
        self.has_goal = true;
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let out = self.run_controller(sim)?;
        ctrl.copy_from_slice(out);
        Ok(())
    }
    /// Clears the goal and the gripper's `current_action`, as if just
    /// built (robosuite's `Robot.reset` zeroes `current_action` and builds
    /// a new controller).
    fn reset(&mut self, _: &MjSim) -> Result<()> {
        self.format.reset();
        self.goal.fill(0.0);
        self.has_goal = false;
        self.output.fill(0.0);
        Ok(())
    }
    /// `"GRIP"`.
    fn name(&self) -> &str {
        "GRIP"
    }
    fn policy_freq(&self) -> Option<f64> {
        Some(self.policy_freq)
    }
    fn model_id(&self) -> Option<u64> {
        Some(self.actuators.model_id())
    }
    /// `[-1, 1]` per action dimension: robosuite's `CompositeController`
    /// gives a gripper these whatever the controller's input limits.
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.limits.0, &self.limits.1))
    }
    /// robosuite's `reset_goal`: the goal becomes the velocities of the
    /// actuated joints (or tendons) as they are (unscaled: robosuite's
    /// quirk); the gripper's `current_action` is kept. NaN or infinite
    /// velocities are an error that changes nothing.
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.actuators.read_velocities(sim, &mut self.velocities)?;
        self.goal.copy_from_slice(&self.velocities);
        self.has_goal = true;
        Ok(())
    }
}
