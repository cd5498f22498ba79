//! The policy-step loop (`docs/behaviour.md` section 6): robosuite's
//! `Robot.control` inside `MujocoEnv.step`, with `lite_physics=True`.
#![forbid(unsafe_code)]

use std::any::Any;

use crate::config::BasicComposite;
use crate::controllers::{clip, Controller, ControllerState, GoalUpdateMode};
use crate::error::{check_values, short_number, Error, Result};
use crate::sim::{Integrator, MjSim, State};

/// One body part of the robot: a named controller, where its slice of the
/// action starts, and where its controls go.
pub struct Part {
    name: String,
    controller: Box<dyn Controller>,
    offset: usize,
    /// Where its action comes from: the composite's block of computed
    /// goals (`Some(offset)` in it), or the policy's action (`None`).
    driven: Option<usize>,
    /// The action its `set_goal` got at the last policy step.
    goal: Vec<f64>,
    /// One per controller output, in order.
    outputs: Vec<Output>,
    /// The controller's output of the current substep, clipped in place.
    ctrl: Vec<f64>,
}

/// Where one entry of a part's controller output goes: its actuator and
/// that actuator's ctrlrange, read once when the loop is built.
#[derive(Debug, Clone, Copy)]
struct Output {
    actuator: usize,
    /// `(-inf, inf)` for an actuator that is not ctrl-limited.
    ctrl_range: (f64, f64),
}

impl Part {
    /// The part's name, e.g. `"right"` or `"base"`.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The part's controller.
    pub fn controller(&self) -> &dyn Controller {
        self.controller.as_ref()
    }
    /// The part's controller, mutable (e.g. to call `reset_goal`).
    pub fn controller_mut(&mut self) -> &mut dyn Controller {
        self.controller.as_mut()
    }
    /// The part's controller as its concrete type, if it is a `T`.
    pub fn controller_as<T: Controller>(&self) -> Option<&T> {
        (self.controller.as_ref() as &dyn Any).downcast_ref()
    }
    /// The part's controller as its concrete type, mutable.
    pub fn controller_as_mut<T: Controller>(&mut self) -> Option<&mut T> {
        (self.controller.as_mut() as &mut dyn Any).downcast_mut()
    }
    /// Where the part's action starts in the parts' action: the
    /// concatenation of the parts' goals, robosuite's
    /// `_action_split_indexes`. For BASIC and HYBRID_MOBILE_BASE that is
    /// the full action vector; a composite that computes some parts' goals
    /// (WHOLE_BODY_IK) puts those parts first and its own entries in their
    /// place in the full action ([`ControlLoop::action_names`]).
    pub fn action_offset(&self) -> usize {
        self.offset
    }
    /// Whether the composite computes this part's action (the parts
    /// WHOLE_BODY_IK actuates) instead of taking it from the policy's.
    pub fn is_driven(&self) -> bool {
        self.driven.is_some()
    }
    /// The action the part's `set_goal` got at the last policy step (zeros
    /// before the first).
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }
    /// The controls of the last substep, as written into `data.ctrl` (one
    /// per actuator of the controller).
    pub fn ctrl(&self) -> &[f64] {
        &self.ctrl
    }
}

impl std::fmt::Debug for Part {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Part")
            .field("name", &self.name)
            .field("controller", &self.controller.name())
            .field("offset", &self.offset)
            .field("control_dim", &self.controller.control_dim())
            .finish()
    }
}

/// A snapshot of a sim and its [`ControlLoop`]
/// ([`ControlLoop::snapshot`], [`ControlLoop::restore`]): **the physics and
/// the controllers**. It holds
///
/// - the sim's [`State`] (time, `qpos`, `qvel`, `act`, `ctrl`, the warm
///   start, mocap, user data and applied forces), with its model's content
///   digest;
/// - for each part, by name and in order, its controller's
///   [`ControllerState`] (whatever its next `set_goal` and `compute` read:
///   goals, interpolators, PID histories and saturation flags, the gains
///   of the variable impedance modes, the OSC's posture and base pose, a
///   gripper's running value) and its last controls;
/// - the loop's policy step count.
///
/// Not in it: the loop's configuration (parts, gains as configured,
/// frequencies; restore into a loop built the same way), the sim's
/// derived quantities (recomputed by the next step), its warnings log.
///
/// It implements serde's `Serialize` and `Deserialize`, so it can be
/// written to disk and restored in another process onto the same model
/// file loaded again. Numbers round-trip exactly in binary formats and in
/// JSON with `serde_json`'s `float_roundtrip` feature (on in every build
/// with this crate: see [`State`]). The arrays each controller saves are
/// its own and may change with this crate's version: a snapshot of
/// another version that no longer fits is refused with an error naming
/// the array, never restored halfway.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoopSnapshot {
    state: State,
    policy_steps: usize,
    parts: Vec<PartSnapshot>,
}

/// One part of a [`LoopSnapshot`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct PartSnapshot {
    name: String,
    controller: ControllerState,
    ctrl: Vec<f64>,
}

impl LoopSnapshot {
    /// The sim's state.
    pub fn state(&self) -> &State {
        &self.state
    }
    /// The loop's policy step count.
    pub fn policy_steps(&self) -> usize {
        self.policy_steps
    }
    /// Each part's name and controller state, in action order.
    pub fn parts(&self) -> impl Iterator<Item = (&str, &ControllerState)> + '_ {
        self.parts.iter().map(|p| (p.name.as_str(), &p.controller))
    }
}

/// Where the loop is when it calls an observer: after the controllers have
/// written `data.ctrl`, before `mj_step2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Substep {
    /// Index of the policy step since the loop was built or reset.
    pub policy_step: usize,
    /// Index of the physics substep within the policy step.
    pub substep: usize,
}

/// Collects the parts of a [`ControlLoop`]; see [`ControlLoop::builder`].
#[derive(Default)]
pub struct ControlLoopBuilder {
    parts: Vec<(String, Box<dyn Controller>)>,
    control_freq: Option<f64>,
    composite: Option<Box<dyn CompositeController>>,
}

impl ControlLoopBuilder {
    /// Adds a part; parts take their slices of the action in the order
    /// they are added.
    pub fn part(self, name: impl Into<String>, controller: impl Controller) -> Self {
        self.boxed_part(name, Box::new(controller))
    }

    /// Adds a part whose controller is already boxed (as the config
    /// factory builds them).
    pub fn boxed_part(mut self, name: impl Into<String>, controller: Box<dyn Controller>) -> Self {
        self.parts.push((name.into(), controller));
        self
    }

    /// Ends the action with robosuite's `HYBRID_MOBILE_BASE` mode entry:
    /// each policy step, before the parts' goals are set, a last entry
    /// above 0 sets every part's goal update mode to
    /// [`Desired`](GoalUpdateMode::Desired), anything else to
    /// [`Achieved`](GoalUpdateMode::Achieved)
    /// ([`Controller::set_goal_update_mode`]).
    pub fn mode_entry(self) -> Self {
        self.composite(Box::new(crate::config::HybridMobileBaseComposite))
    }

    /// Runs the parts under `composite` (robosuite's composite controller:
    /// how the parts' actions make the whole action); default BASIC.
    pub fn composite(mut self, composite: Box<dyn CompositeController>) -> Self {
        self.composite = Some(composite);
        self
    }

    /// Runs the loop at `hz` policy steps per second instead of the parts'
    /// common `policy_freq`.
    pub fn control_freq(mut self, hz: f64) -> Self {
        self.control_freq = Some(hz);
        self
    }

    /// Builds the loop for `sim`'s model.
    ///
    /// Errors: no parts, a part name given twice, a part built for another
    /// model, two parts driving one actuator, an actuator the model does
    /// not have, parts whose
    /// `policy_freq` disagree (without [`control_freq`](Self::control_freq)),
    /// a rate that is not a whole number of physics steps (FIX: robosuite
    /// floors it; the message names the nearest valid rates) or is faster
    /// than the physics, a model whose timestep is not positive, a model
    /// using RK4 (`mj_step1` / `mj_step2` do not implement it).
    pub fn build(self, sim: &MjSim) -> Result<ControlLoop> {
        let invalid = |reason: String| Error::InvalidLoop { reason };
        if sim.model().integrator() == Integrator::Rk4 {
            return Err(Error::UnsupportedModel {
                what: "the model's integrator (RK4)".to_owned(),
                reason:
                    "the control loop steps with mj_step1/mj_step2, which do not implement RK4; \
                         use integrator=\"Euler\" or \"implicit\""
                        .to_owned(),
            });
        }
        if self.parts.is_empty() {
            return Err(invalid("it has no parts; add at least one".to_owned()));
        }
        let control_freq = match self.control_freq {
            Some(hz) => hz,
            None => common_policy_freq(&self.parts)?,
        };
        let substeps = substeps_per_policy_step(control_freq, sim.model().timestep())?;
        let composite = self.composite.unwrap_or_else(|| Box::new(BasicComposite));
        let driven_parts = composite.driven_parts();
        if driven_parts > self.parts.len() {
            return Err(invalid(format!(
                "composite {} drives {driven_parts} parts, the loop has {}",
                composite.type_name(),
                self.parts.len()
            )));
        }
        let mut parts: Vec<Part> = Vec::with_capacity(self.parts.len());
        let mut offset = 0;
        let (mut driven_dim, mut policy_dim) = (0, composite.lead_dim());
        for (name, controller) in self.parts {
            if parts.iter().any(|p| p.name == name) {
                return Err(invalid(format!("part {name:?} is listed twice")));
            }
            if let Some(id) = controller.model_id() {
                sim.model().check_id(id).map_err(|e| e.in_part(&name))?;
            }
            let mut outputs = Vec::with_capacity(controller.actuators().len());
            for &actuator in controller.actuators() {
                let actuator_name = sim
                    .model()
                    .actuator_name(actuator)
                    .map_err(|e| e.in_part(&name))?;
                let other = parts
                    .iter()
                    .find(|p| p.outputs.iter().any(|o| o.actuator == actuator));
                if let Some(other) = other {
                    return Err(invalid(format!(
                        "parts {:?} and {name:?} both drive actuator {actuator_name:?}",
                        other.name
                    )));
                }
                let ctrl_range = (sim.model().actuator_ctrlrange(actuator)?)
                    .unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
                outputs.push(Output {
                    actuator,
                    ctrl_range,
                });
            }
            let dim = controller.control_dim();
            let driven = (parts.len() < driven_parts).then_some(driven_dim);
            match driven {
                Some(_) => driven_dim += dim,
                None => policy_dim += dim,
            }
            parts.push(Part {
                ctrl: vec![0.0; outputs.len()],
                goal: vec![0.0; dim],
                name,
                controller,
                offset,
                driven,
                outputs,
            });
            offset += dim;
        }
        let mode_entry = composite.has_mode_entry();
        Ok(ControlLoop {
            parts,
            model_id: sim.model().id(),
            control_freq,
            substeps,
            action_dim: policy_dim + usize::from(mode_entry),
            lead_dim: composite.lead_dim(),
            driven: vec![0.0; driven_dim],
            composite,
            policy_steps: 0,
        })
    }
}

/// Most physics substeps a policy step may take (a policy step of 1000 s at
/// MuJoCo's default 2 ms timestep is 500,000).
pub(crate) const MAX_SUBSTEPS: usize = 1_000_000;

/// robosuite's `int(control_timestep / model_timestep)`, computed in f64 as
/// robosuite does; a rate that is not a whole number of substeps (robosuite
/// floors it silently), faster than the physics, or beyond
/// [`MAX_SUBSTEPS`] is an error naming the valid rates nearby.
fn substeps_per_policy_step(control_freq: f64, timestep: f64) -> Result<usize> {
    let invalid = |reason: String| Err(Error::InvalidLoop { reason });
    if !(timestep.is_finite() && timestep > 0.0) {
        return invalid(format!(
            "the model's timestep is {}; set <option timestep=\"...\"> to a positive number of seconds",
            short_number(timestep)
        ));
    }
    let hz = short_number(control_freq);
    if !(control_freq.is_finite() && control_freq > 0.0) {
        return invalid(format!(
            "control frequency {hz} Hz is not a positive number"
        ));
    }
    let physics = 1.0 / timestep;
    let exact = (1.0 / control_freq) / timestep;
    let substeps = exact.floor();
    let rate = |n: f64| short_number(physics / n);
    if substeps < 1.0 {
        return invalid(format!(
            "{hz} Hz is faster than the physics ({} Hz); a policy step needs at least one physics step",
            short_number(physics)
        ));
    }
    if substeps > MAX_SUBSTEPS as f64 {
        return invalid(format!(
            "{hz} Hz makes {substeps:e} physics steps per policy step, more than {MAX_SUBSTEPS}; the slowest rate is {} Hz",
            rate(MAX_SUBSTEPS as f64)
        ));
    }
    // Floored by robosuite; a whole number but for rounding is fine.
    if (exact - exact.round()).abs() > 1e-9 * exact {
        return invalid(format!(
            "{hz} Hz is not a whole number of physics steps ({exact:.4} steps of {} s); \
             the nearest rates that are: {} Hz ({substeps} steps) and {} Hz ({} steps)",
            short_number(timestep),
            rate(substeps),
            rate(substeps + 1.0),
            substeps + 1.0,
        ));
    }
    Ok(substeps as usize)
}

/// The `policy_freq` the parts agree on (parts without one do not count).
fn common_policy_freq(parts: &[(String, Box<dyn Controller>)]) -> Result<f64> {
    let mut with_freq = parts
        .iter()
        .filter_map(|(name, c)| c.policy_freq().map(|f| (name, f)));
    let Some((first, freq)) = with_freq.next() else {
        return Err(Error::InvalidLoop {
            reason: "no part has a policy_freq; give the loop a control frequency".to_owned(),
        });
    };
    match with_freq.find(|&(_, f)| f != freq) {
        None => Ok(freq),
        Some((name, f)) => Err(Error::InvalidLoop {
            reason: format!(
                "part {name:?} has policy_freq {f} but part {first:?} has {freq}; give the loop a control frequency"
            ),
        }),
    }
}

/// Runs the parts' controllers at the physics rate and their goals at the
/// policy rate, writing `data.ctrl` every substep.
///
/// Per policy step with action `A`, `substeps = floor((1/control_freq) /
/// timestep)` times: `mj_step1`; on the first substep each part's
/// `set_goal(its slice of A)`; each part's `compute`; then each output,
/// clipped to its actuator's ctrlrange, into `data.ctrl`; `mj_step2`.
/// Actuators of no part keep their ctrl.
///
/// ```
/// use mjcontrol::controllers::{JointVelocityConfig, JointVelocityController};
/// use mjcontrol::{ControlLoop, MjSim};
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// let joints = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"];
/// let arm = JointVelocityController::new(&sim, &joints, JointVelocityConfig::robosuite_default_json())?;
/// let mut control = ControlLoop::builder().part("right", arm).build(&sim)?;
/// assert_eq!((control.action_dim(), control.substeps()), (7, 25));
/// control.policy_step(&mut sim, &[0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])?;
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub struct ControlLoop {
    parts: Vec<Part>,
    model_id: u64,
    control_freq: f64,
    substeps: usize,
    action_dim: usize,
    /// How the parts' actions make the whole action.
    composite: Box<dyn CompositeController>,
    /// The composite's own entries at the start of the action.
    lead_dim: usize,
    /// The goals the composite computed for the parts it drives.
    driven: Vec<f64>,
    policy_steps: usize,
}

impl std::fmt::Debug for ControlLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("parts", &self.parts)
            .field("control_freq", &self.control_freq)
            .field("substeps", &self.substeps)
            .field("composite", &self.composite.type_name())
            .finish()
    }
}

/// robosuite's composite controller as the loop runs it: how the parts'
/// actions make the whole action, and anything computed once per policy
/// step before the parts' goals (robosuite's `CompositeController.set_goal`).
/// The config's composite types build one each
/// ([`CompositeSettings`](crate::config::CompositeSettings)); a composite of
/// your own implements it and is given to
/// [`ControlLoopBuilder::composite`].
///
/// The full action is: the composite's own [`lead_dim`](Self::lead_dim)
/// entries; the actions of the parts it does not drive, in part order; the
/// mode entry if [`has_mode_entry`](Self::has_mode_entry). The first
/// [`driven_parts`](Self::driven_parts) parts take their actions from
/// [`set_goals`](Self::set_goals) instead. BASIC is all defaults.
pub trait CompositeController: Send + Any {
    /// robosuite's composite type name, e.g. `"BASIC"`.
    fn type_name(&self) -> &str;

    /// How many of the loop's first parts take their actions from
    /// [`set_goals`](Self::set_goals) (default 0).
    fn driven_parts(&self) -> usize {
        0
    }

    /// How many entries of its own the action starts with (default 0).
    fn lead_dim(&self) -> usize {
        0
    }

    /// Whether the action ends with HYBRID_MOBILE_BASE's mode entry: above
    /// 0, every part's goal update mode is
    /// [`Desired`](GoalUpdateMode::Desired), else
    /// [`Achieved`](GoalUpdateMode::Achieved) (default: no such entry).
    fn has_mode_entry(&self) -> bool {
        false
    }

    /// Once per policy step, before the parts' goals: computes the driven
    /// parts' actions (their control dims, concatenated in part order)
    /// into `driven` from the composite's entries `lead`. Called only when
    /// there are some. Must not allocate.
    fn set_goals(&mut self, sim: &MjSim, lead: &[f64], driven: &mut [f64]) -> Result<()> {
        let _ = (sim, lead, driven);
        Ok(())
    }

    /// What lead entry `entry` means, `"<name>: <label>"`, for listings.
    fn lead_label(&self, entry: usize) -> String {
        format!("{}: entry {entry}", self.type_name())
    }

    /// The lead entries' bounds `(min, max)`, if any.
    fn lead_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }

    /// Clears anything the composite keeps (default: nothing).
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        let _ = sim;
        Ok(())
    }
}

/// A hook run before each substep's `mj_step1`
/// ([`ControlLoop::policy_step_with`]).
type BeforeSubstep<'a> = dyn FnMut(Substep, &mut MjSim) -> Result<()> + 'a;

/// What the mode entry of a HYBRID_MOBILE_BASE loop means.
pub const MODE_LABEL: &str = "> 0: arm goals follow the base (\"desired\"), else \"achieved\"";

impl ControlLoop {
    /// Starts building a loop: add parts, optionally a control frequency,
    /// then [`build`](ControlLoopBuilder::build).
    pub fn builder() -> ControlLoopBuilder {
        ControlLoopBuilder::default()
    }

    /// The parts, in action order.
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }
    /// The parts, mutable.
    pub fn parts_mut(&mut self) -> &mut [Part] {
        &mut self.parts
    }
    /// The part called `name`; the error lists the parts there are.
    pub fn part(&self, name: &str) -> Result<&Part> {
        self.parts
            .iter()
            .find(|p| p.name == name)
            .ok_or_else(|| Error::UnknownPart {
                name: name.to_owned(),
                available: self.parts.iter().map(|p| p.name.clone()).collect(),
            })
    }
    /// The length of a full action: the sum of the parts' control dims,
    /// and the mode entry if the loop has one
    /// ([`mode_entry`](ControlLoopBuilder::mode_entry)).
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// Each action entry's bounds `(min, max)`: the parts' own (robosuite's
    /// `CompositeController.action_limits`: a controller's
    /// `control_limits`, `[-1, 1]` for a gripper), unbounded for a part that
    /// states none, `[-1, 1]` for the mode entry.
    pub fn action_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut low, mut high) = (Vec::new(), Vec::new());
        if let Some((lo, hi)) = self.composite.lead_limits() {
            low.extend_from_slice(&lo[..self.lead_dim.min(lo.len())]);
            high.extend_from_slice(&hi[..self.lead_dim.min(hi.len())]);
        }
        low.resize(self.lead_dim, f64::NEG_INFINITY);
        high.resize(self.lead_dim, f64::INFINITY);
        for part in self.parts.iter().filter(|p| !p.is_driven()) {
            let dim = part.controller.control_dim();
            let end = low.len() + dim;
            if let Some((lo, hi)) = part.controller.control_limits() {
                low.extend_from_slice(&lo[..dim.min(lo.len())]);
                high.extend_from_slice(&hi[..dim.min(hi.len())]);
            }
            low.resize(end, f64::NEG_INFINITY);
            high.resize(end, f64::INFINITY);
        }
        if self.has_mode_entry() {
            low.push(-1.0);
            high.push(1.0);
        }
        (low, high)
    }

    /// What each action entry means, `"<part>: <label>"` (the controller's
    /// [`action_label`](crate::controllers::Controller::action_label)), and
    /// for the mode entry `"mode: ..."`.
    pub fn action_names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.action_dim);
        for entry in 0..self.lead_dim {
            names.push(self.composite.lead_label(entry));
        }
        for part in self.parts.iter().filter(|p| !p.is_driven()) {
            for entry in 0..part.controller.control_dim() {
                names.push(format!(
                    "{}: {}",
                    part.name,
                    part.controller.action_label(entry)
                ));
            }
        }
        if self.has_mode_entry() {
            names.push(format!("mode: {MODE_LABEL}"));
        }
        names
    }

    /// Whether the last action entry is the mode entry
    /// ([`mode_entry`](ControlLoopBuilder::mode_entry)).
    pub fn has_mode_entry(&self) -> bool {
        self.composite.has_mode_entry()
    }

    /// The composite the parts run under (robosuite's composite
    /// controller: BASIC, HYBRID_MOBILE_BASE, WHOLE_BODY_IK, yours).
    pub fn composite(&self) -> &dyn CompositeController {
        self.composite.as_ref()
    }

    /// The composite, as its concrete type, if it is a `T`.
    pub fn composite_as<T: CompositeController>(&self) -> Option<&T> {
        (self.composite.as_ref() as &dyn Any).downcast_ref()
    }

    /// The id of the model the loop was built for
    /// ([`MjModel::id`](crate::MjModel::id)); it steps only sims of it.
    pub fn model_id(&self) -> u64 {
        self.model_id
    }
    /// Physics substeps per policy step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// The control (policy) frequency in Hz.
    pub fn control_freq(&self) -> f64 {
        self.control_freq
    }
    /// Policy steps run since construction or [`reset`](Self::reset).
    pub fn policy_steps(&self) -> usize {
        self.policy_steps
    }

    /// Resets every controller (goal and internal state) and the step count.
    pub fn reset(&mut self, sim: &MjSim) -> Result<()> {
        self.check_model(sim)?;
        self.composite.reset(sim)?;
        for part in &mut self.parts {
            part.controller
                .reset(sim)
                .map_err(|e| e.in_part(&part.name))?;
        }
        self.policy_steps = 0;
        Ok(())
    }

    fn check_model(&self, sim: &MjSim) -> Result<()> {
        sim.model().check_id(self.model_id)
    }

    /// A snapshot of the sim and of the loop: the sim's [`State`] (the
    /// physics), every part's [`ControllerState`]
    /// ([`Controller::save_state`]: goals, interpolators, PID histories, a
    /// gripper's running value), each part's last controls and the policy
    /// step count. [`restore`](Self::restore) puts it all back, so the
    /// loop reruns from there bit for bit. It allocates; the per-step path
    /// does not.
    ///
    /// Take it between policy steps. Errors: a sim of another model than
    /// the loop's.
    ///
    /// ```
    /// use mjcontrol::config::ControllerConfig;
    /// use mjcontrol::MjSim;
    ///
    /// let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator_gripper.xml"))?;
    /// sim.reset_to_keyframe("home")?;
    /// let config = ControllerConfig::from_path(mjcontrol::asset("configs/mobile_manipulator_gripper.json"))?;
    /// let mut control = config.build_loop(&sim, None)?;
    /// let action = vec![0.1; control.action_dim()];
    /// control.policy_step(&mut sim, &action)?;
    /// let snapshot = control.snapshot(&sim)?;
    /// control.policy_step(&mut sim, &action)?;
    /// let after = sim.qpos().to_vec();
    /// control.restore(&mut sim, &snapshot)?;
    /// control.policy_step(&mut sim, &action)?;
    /// assert_eq!(sim.qpos(), &after[..]); // the same step again, bit for bit
    /// # Ok::<(), mjcontrol::Error>(())
    /// ```
    pub fn snapshot(&self, sim: &MjSim) -> Result<LoopSnapshot> {
        self.check_model(sim)?;
        Ok(LoopSnapshot {
            state: sim.state(),
            policy_steps: self.policy_steps,
            parts: (self.parts.iter())
                .map(|part| PartSnapshot {
                    name: part.name.clone(),
                    controller: part.controller.save_state(),
                    ctrl: part.ctrl.clone(),
                })
                .collect(),
        })
    }

    /// Puts a [`snapshot`](Self::snapshot) back: the sim's state, every
    /// part's controller state, the parts' last controls and the policy
    /// step count. The next policy step then runs exactly as the one after
    /// the snapshot did.
    ///
    /// The snapshot may come from another loop (built the same way) and
    /// another process, through serde, onto the same model loaded again:
    /// the model is checked by content ([`ModelDigest`](crate::sim::ModelDigest)).
    ///
    /// All or nothing: the model, the parts (names, order, controller
    /// types) and every array's length are checked before anything is
    /// written, and a controller that refuses its state has the parts
    /// restored before it put back as they were. Errors: a sim of another
    /// model than the loop's ([`Error::ModelMismatch`]), a snapshot of
    /// another model ([`Error::SnapshotModel`]), one of another loop or a
    /// damaged one ([`Error::Snapshot`], or a controller's own error, in
    /// [`Error::InPart`]).
    pub fn restore(&mut self, sim: &mut MjSim, snapshot: &LoopSnapshot) -> Result<()> {
        self.check_model(sim)?;
        sim.check_state(&snapshot.state)?;
        self.restore_then(snapshot, || sim.restore_state(&snapshot.state))
    }

    /// The loop's part of a [`restore`](Self::restore): every part's
    /// controller state, its last controls and the step count, not the
    /// sim's state (a start state puts that back itself).
    pub(crate) fn restore_controllers(&mut self, snapshot: &LoopSnapshot) -> Result<()> {
        self.restore_then(snapshot, || Ok(()))
    }

    /// The loop's part of a snapshot, then `then` (the sim's), all or
    /// nothing.
    fn restore_then(
        &mut self,
        snapshot: &LoopSnapshot,
        then: impl FnOnce() -> Result<()>,
    ) -> Result<()> {
        self.check_snapshot_parts(snapshot)?;
        let backup: Vec<ControllerState> = self
            .parts
            .iter()
            .map(|p| p.controller.save_state())
            .collect();
        let restored = self.restore_parts(&snapshot.parts);
        let restored = restored.and_then(|()| then());
        if let Err(error) = restored {
            // Put back what was restored before the failure (a state the
            // controllers saved themselves).
            for (part, saved) in self.parts.iter_mut().zip(&backup) {
                let _ = part.controller.restore_state(saved);
            }
            return Err(error);
        }
        for (part, saved) in self.parts.iter_mut().zip(&snapshot.parts) {
            part.ctrl.copy_from_slice(&saved.ctrl);
        }
        self.policy_steps = snapshot.policy_steps;
        Ok(())
    }

    /// The snapshot's parts are this loop's: the same names in the same
    /// order, the same controller types, controls of the same lengths.
    fn check_snapshot_parts(&self, snapshot: &LoopSnapshot) -> Result<()> {
        let names = |names: &mut dyn Iterator<Item = &str>| names.collect::<Vec<_>>().join(", ");
        let ours = || names(&mut self.parts.iter().map(|p| p.name.as_str()));
        let theirs = || names(&mut snapshot.parts.iter().map(|p| p.name.as_str()));
        if self.parts.len() != snapshot.parts.len()
            || self
                .parts
                .iter()
                .zip(&snapshot.parts)
                .any(|(p, s)| p.name != s.name)
        {
            return Err(Error::Snapshot {
                reason: format!(
                    "it is of a loop with parts [{}], this loop has [{}]",
                    theirs(),
                    ours()
                ),
            });
        }
        for (part, saved) in self.parts.iter().zip(&snapshot.parts) {
            let (ours, theirs) = (part.controller.name(), saved.controller.controller());
            if ours != theirs {
                return Err(Error::Snapshot {
                    reason: format!(
                        "part {:?} was a {theirs:?} controller, this loop's is a {ours:?} one",
                        part.name
                    ),
                });
            }
            if part.ctrl.len() != saved.ctrl.len() {
                return Err(Error::Snapshot {
                    reason: format!(
                        "part {:?} had {} controls, this loop's has {}",
                        part.name,
                        saved.ctrl.len(),
                        part.ctrl.len()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Each part's controller state, in order; stops at the first error.
    fn restore_parts(&mut self, saved: &[PartSnapshot]) -> Result<()> {
        for (part, saved) in self.parts.iter_mut().zip(saved) {
            part.controller
                .restore_state(&saved.controller)
                .map_err(|e| e.in_part(&part.name))?;
        }
        Ok(())
    }

    /// Runs one policy step: all substeps, see [`ControlLoop`].
    ///
    /// The action is checked (length, finite values) before anything runs;
    /// a bad action changes nothing.
    pub fn policy_step(&mut self, sim: &mut MjSim, action: &[f64]) -> Result<()> {
        self.policy_step_observed(sim, action, |_, _, _| {})
    }

    /// [`policy_step`](Self::policy_step), calling `observe` on every
    /// substep after `data.ctrl` is written and before `mj_step2`: the state
    /// the controllers read and the controls they sent, and the parts as
    /// they are after this substep's `compute` (their controllers' goals and
    /// commanded velocities, their [`ctrl`](Part::ctrl)).
    pub fn policy_step_observed(
        &mut self,
        sim: &mut MjSim,
        action: &[f64],
        mut observe: impl FnMut(Substep, &MjSim, &[Part]),
    ) -> Result<()> {
        self.policy_step_or_stop(sim, action, |at, sim, parts| {
            observe(at, sim, parts);
            Ok(())
        })
    }

    /// [`policy_step_observed`](Self::policy_step_observed) with an
    /// observer that can fail: its error stops the policy step at that
    /// substep (before its `mj_step2`) and is returned.
    pub(crate) fn policy_step_or_stop(
        &mut self,
        sim: &mut MjSim,
        action: &[f64],
        observe: impl FnMut(Substep, &MjSim, &[Part]) -> Result<()>,
    ) -> Result<()> {
        self.run_policy_step(sim, action, None, observe)
    }

    /// [`policy_step_observed`](Self::policy_step_observed), with `before`
    /// called at the start of every substep, before its `mj_step1`: the
    /// place to change what the controllers will read, e.g. to set a
    /// recorded state and check the controllers against a recording from
    /// the same states every substep. Its error stops the policy step
    /// there. The physics is the same as without it (`mj_step2` and
    /// `mj_step1` run as two calls instead of one).
    pub fn policy_step_with(
        &mut self,
        sim: &mut MjSim,
        action: &[f64],
        mut before: impl FnMut(Substep, &mut MjSim) -> Result<()>,
        mut observe: impl FnMut(Substep, &MjSim, &[Part]),
    ) -> Result<()> {
        self.run_policy_step(sim, action, Some(&mut before), |at, sim, parts| {
            observe(at, sim, parts);
            Ok(())
        })
    }

    /// One policy step, with an optional hook before each substep.
    fn run_policy_step(
        &mut self,
        sim: &mut MjSim,
        action: &[f64],
        mut before: Option<&mut BeforeSubstep<'_>>,
        mut observe: impl FnMut(Substep, &MjSim, &[Part]) -> Result<()>,
    ) -> Result<()> {
        self.check_model(sim)?;
        check_values("action", action, self.action_dim)?;
        if let Some(before) = before.as_mut() {
            let at = Substep {
                policy_step: self.policy_steps,
                substep: 0,
            };
            before(at, sim)?;
        }
        sim.step1()?;
        for substep in 0..self.substeps {
            if substep == 0 {
                self.set_goals(sim, action)?;
            }
            self.write_controls(sim)?;
            let at = Substep {
                policy_step: self.policy_steps,
                substep,
            };
            observe(at, sim, &self.parts)?;
            match before.as_mut() {
                Some(before) if substep + 1 < self.substeps => {
                    sim.step2()?;
                    before(
                        Substep {
                            substep: substep + 1,
                            ..at
                        },
                        sim,
                    )?;
                    sim.step1()?;
                }
                _ if substep + 1 < self.substeps => sim.step2_step1()?,
                _ => sim.step2()?,
            }
        }
        self.policy_steps += 1;
        Ok(())
    }

    /// Each part's `set_goal` with its slice of `action` (of `action_dim`
    /// finite values), or with the goals the composite computed from its
    /// own entries at the start of the action.
    fn set_goals(&mut self, sim: &MjSim, action: &[f64]) -> Result<()> {
        let mode = match (self.has_mode_entry(), action.last()) {
            (true, Some(&m)) if m > 0.0 => Some(GoalUpdateMode::Desired),
            (true, _) => Some(GoalUpdateMode::Achieved),
            (false, _) => None,
        };
        let (lead, mut rest) = action.split_at(self.lead_dim.min(action.len()));
        if !self.driven.is_empty() || self.lead_dim > 0 {
            self.composite.set_goals(sim, lead, &mut self.driven)?;
        }
        for part in &mut self.parts {
            if let Some(mode) = mode {
                part.controller.set_goal_update_mode(mode);
            }
            let dim = part.controller.control_dim();
            let changed = || Error::WrongLength {
                what: "action (the controller's control_dim changed)".to_owned(),
                expected: part.goal.len(),
                got: dim,
            };
            let source = match part.driven {
                Some(at) => self.driven.get(at..at + dim),
                None => {
                    let (slice, tail) = rest.split_at(dim.min(rest.len()));
                    rest = tail;
                    Some(slice)
                }
            };
            match source {
                Some(slice) if slice.len() == part.goal.len() => part.goal.copy_from_slice(slice),
                _ => return Err(changed().in_part(&part.name)),
            }
            (part.controller.set_goal(sim, &part.goal)).map_err(|e| e.in_part(&part.name))?;
        }
        Ok(())
    }

    /// Every part computes and clips its controls; only when all are good
    /// are they written into `data.ctrl`.
    fn write_controls(&mut self, sim: &mut MjSim) -> Result<()> {
        for part in &mut self.parts {
            let (name, ctrl) = (&part.name, &mut part.ctrl);
            part.controller
                .compute(sim, ctrl)
                .map_err(|e| e.in_part(name))?;
            for (i, (c, output)) in ctrl.iter_mut().zip(&part.outputs).enumerate() {
                // robosuite's np.clip: an infinite output goes to the bound
                // (but for an actuator without one), a NaN stays NaN.
                let (lo, hi) = output.ctrl_range;
                *c = clip(*c, lo, hi);
                if !c.is_finite() {
                    let error = Error::NonFinite {
                        what: format!("{} controller output", part.controller.name()),
                        index: i,
                        value: *c,
                    };
                    return Err(error.in_part(name));
                }
            }
        }
        let data_ctrl = sim.ctrl_mut();
        for part in &self.parts {
            for (output, &c) in part.outputs.iter().zip(&part.ctrl) {
                // In range: checked against this model when the loop was built.
                if let Some(slot) = data_ctrl.get_mut(output.actuator) {
                    *slot = c;
                }
            }
        }
        Ok(())
    }
}
