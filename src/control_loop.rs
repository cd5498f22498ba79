//! The policy-step loop (SPEC section 6): robosuite's `Robot.control` inside
//! `MujocoEnv.step`, with `lite_physics=True`.

use crate::controllers::{clip, first_of_run, Controller};
use crate::error::{check_values, ElementKind, Error, Result};
use crate::sim::{Integrator, MjSim};

/// One body part of the robot: a named controller and where its slice of the
/// action vector starts.
pub struct Part {
    name: String,
    controller: Box<dyn Controller>,
    offset: usize,
    outputs: Outputs,
}

/// Where a part's controller output goes, read once when the loop is built
/// (and checked against the model then).
struct Outputs {
    /// One per output entry, in order.
    to: Vec<Output>,
    /// The controller's [`output_within_limits`](Controller::output_within_limits).
    within_limits: bool,
    /// The first actuator when the actuators are consecutive (as in most
    /// robots): an output within limits is then copied as a block.
    first_actuator: Option<usize>,
}

/// Where one entry of a part's controller output goes: its actuator and
/// that actuator's ctrlrange, read once when the loop is built (and checked
/// against the model then).
struct Output {
    actuator: usize,
    lo: f64,
    hi: f64,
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
    /// Where the part's action starts in the full action vector.
    pub fn action_offset(&self) -> usize {
        self.offset
    }
}

/// `ctrl[actuator] = clip(value, ctrlrange)` for each of the part's
/// actuators; a wrong length or a non-finite value is an error and nothing
/// is written. For a controller whose output is finite and within the
/// ctrlranges already ([`Controller::output_within_limits`]) only the
/// length is checked and the values are written as they are.
#[inline(always)]
fn write_output(ctrl: &mut [f64], part: &str, outputs: &Outputs, values: &[f64]) -> Result<()> {
    let (to, within_limits) = (&outputs.to[..], outputs.within_limits);
    if within_limits && values.len() == to.len() {
        // Checked by the controller.
        let block = (outputs.first_actuator).and_then(|a| ctrl.get_mut(a..a + values.len()));
        if let Some(block) = block {
            block.copy_from_slice(values);
            return Ok(());
        }
    } else {
        check_values("controller output", values, to.len()).map_err(|e| output_error(part, e))?;
    }
    for (to, &v) in to.iter().zip(values) {
        // In range: checked against the model when the loop was built.
        if let Some(c) = ctrl.get_mut(to.actuator) {
            *c = if within_limits {
                v
            } else {
                clip(v, to.lo, to.hi)
            };
        }
    }
    Ok(())
}

/// `e` (of [`check_values`]) about the output of part `part`.
#[cold]
fn output_error(part: &str, e: Error) -> Error {
    let what = format!("output of part {part:?}'s controller");
    match e {
        Error::WrongLength { expected, got, .. } => Error::WrongLength {
            what,
            expected,
            got,
        },
        Error::NonFinite { index, value, .. } => Error::NonFinite { what, index, value },
        other => other,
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

/// Where the loop is when it calls an observer: after the controllers have
/// written `data.ctrl`, before `mj_step2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Substep {
    /// Index of the policy step since the loop was built or reset.
    pub policy_step: usize,
    /// Index of the physics substep within the policy step.
    pub substep: usize,
}

/// Runs the parts' controllers at the physics rate and their goals at the
/// policy rate, writing `data.ctrl` every substep.
///
/// Per policy step with action `A`, `substeps = floor((1/control_freq) /
/// timestep)` times: `mj_step1`; on the first substep each part's
/// `set_goal(its slice of A)`; each part's `run_controller`, clipped to the
/// actuators' ctrlrange, into `data.ctrl` (a controller whose output is
/// already clipped, see [`Controller::output_within_limits`], is written as
/// it is); `mj_step2`. Actuators of no part keep their ctrl.
pub struct ControlLoop {
    parts: Vec<Part>,
    model_id: u64,
    control_freq: f64,
    substeps: usize,
    action_dim: usize,
    policy_steps: usize,
}

impl std::fmt::Debug for ControlLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ControlLoop")
            .field("parts", &self.parts)
            .field("control_freq", &self.control_freq)
            .field("substeps", &self.substeps)
            .finish()
    }
}

impl ControlLoop {
    /// Builds the loop at the parts' common `policy_freq` (they must agree).
    pub fn new(sim: &MjSim, parts: Vec<(String, Box<dyn Controller>)>) -> Result<Self> {
        let Some(first) = parts.first() else {
            return Err(Error::Config {
                field: "parts".to_owned(),
                reason: "the control loop needs at least one part".to_owned(),
            });
        };
        let freq = first.1.policy_freq();
        if let Some((name, c)) = parts.iter().find(|(_, c)| c.policy_freq() != freq) {
            return Err(Error::Config {
                field: "policy_freq".to_owned(),
                reason: format!(
                    "part {name:?} has policy_freq {} but part {:?} has {freq}; give the loop a control frequency",
                    c.policy_freq(),
                    first.0
                ),
            });
        }
        Self::with_control_freq(sim, parts, freq)
    }

    /// Builds the loop at an explicit control (policy) frequency in Hz.
    ///
    /// Errors: a model using RK4 (`mj_step1`/`mj_step2` do not implement it),
    /// a frequency above the physics rate, two parts driving one actuator.
    pub fn with_control_freq(
        sim: &MjSim,
        parts: Vec<(String, Box<dyn Controller>)>,
        control_freq: f64,
    ) -> Result<Self> {
        if sim.integrator() == Integrator::Rk4 {
            return Err(Error::Incompatible {
                element: "the model's integrator (RK4)".to_owned(),
                reason:
                    "the control loop steps with mj_step1/mj_step2, which do not implement RK4; \
                         use integrator=\"Euler\" or \"implicit\""
                        .to_owned(),
            });
        }
        if !(control_freq.is_finite() && control_freq > 0.0) {
            return Err(Error::Config {
                field: "control_freq".to_owned(),
                reason: format!("{control_freq} is not a positive number"),
            });
        }
        // robosuite: int(control_timestep / model_timestep), in f64.
        let substeps = ((1.0 / control_freq) / sim.timestep()).floor();
        if substeps < 1.0 {
            return Err(Error::Config {
                field: "control_freq".to_owned(),
                reason: format!(
                    "{control_freq} Hz is faster than the physics ({} Hz); a policy step needs at least one physics step",
                    1.0 / sim.timestep()
                ),
            });
        }
        let mut built = Vec::with_capacity(parts.len());
        let mut offset = 0;
        let mut used: Vec<(usize, String)> = Vec::new();
        for (name, controller) in parts {
            if built.iter().any(|p: &Part| p.name == name) {
                return Err(Error::Config {
                    field: "parts".to_owned(),
                    reason: format!("part {name:?} is listed twice"),
                });
            }
            for &a in controller.actuator_ids() {
                if let Some((_, other)) = used.iter().find(|(u, _)| *u == a) {
                    return Err(Error::Config {
                        field: "parts".to_owned(),
                        reason: format!(
                            "parts {other:?} and {name:?} both drive actuator {:?}",
                            sim.actuator_name(a).unwrap_or_default()
                        ),
                    });
                }
                used.push((a, name.clone()));
            }
            let actuators = controller.actuator_ids().to_vec();
            let (lo, hi) = controller.actuator_limits();
            if let Some(&bad) = actuators.iter().find(|&&a| a >= sim.nu()) {
                return Err(Error::IndexOutOfRange {
                    kind: ElementKind::Actuator,
                    index: bad,
                    count: sim.nu(),
                });
            }
            if lo.len() != actuators.len() || hi.len() != actuators.len() {
                return Err(Error::WrongLength {
                    what: format!("actuator limits of part {name:?}"),
                    expected: actuators.len(),
                    got: lo.len().min(hi.len()),
                });
            }
            let to = (actuators.iter().zip(lo).zip(hi))
                .map(|((&actuator, &lo), &hi)| Output { actuator, lo, hi })
                .collect();
            let dim = controller.control_dim();
            let within_limits = controller.output_within_limits();
            let first_actuator = first_of_run(&actuators);
            built.push(Part {
                name,
                controller,
                offset,
                outputs: Outputs {
                    to,
                    within_limits,
                    first_actuator,
                },
            });
            offset += dim;
        }
        Ok(ControlLoop {
            parts: built,
            model_id: sim.id(),
            control_freq,
            substeps: substeps as usize,
            action_dim: offset,
            policy_steps: 0,
        })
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
            .ok_or_else(|| Error::Config {
                field: "part".to_owned(),
                reason: format!(
                    "no part named {name:?}; the parts are: {}",
                    self.parts
                        .iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
    }
    /// The length of a full action: the sum of the parts' control dims.
    pub fn action_dim(&self) -> usize {
        self.action_dim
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
        for part in &mut self.parts {
            part.controller.reset(sim)?;
        }
        self.policy_steps = 0;
        Ok(())
    }

    /// Runs one policy step: all substeps, see [`ControlLoop`].
    ///
    /// The action is checked (length, finite values) before anything runs;
    /// a bad action changes nothing.
    pub fn policy_step(&mut self, sim: &mut MjSim, action: &[f64]) -> Result<()> {
        self.policy_step_observed(sim, action, |_, _| {})
    }

    /// [`policy_step`](Self::policy_step), calling `observe` on every
    /// substep after `data.ctrl` is written and before `mj_step2`: the state
    /// the controllers read and the controls they sent.
    pub fn policy_step_observed(
        &mut self,
        sim: &mut MjSim,
        action: &[f64],
        mut observe: impl FnMut(Substep, &MjSim),
    ) -> Result<()> {
        if sim.id() != self.model_id {
            return Err(Error::ModelMismatch {
                built_for: self.model_id,
                got: sim.id(),
            });
        }
        check_values("action", action, self.action_dim)?;
        let (parts, policy_step) = (&mut self.parts, self.policy_steps);
        sim.run_substeps(self.substeps, |sim, substep| {
            if substep == 0 {
                for part in parts.iter_mut() {
                    let dim = part.controller.control_dim();
                    part.controller
                        .set_goal(sim, &action[part.offset..part.offset + dim])?;
                }
            }
            for part in parts.iter_mut() {
                let out = part.controller.run_controller(sim)?;
                write_output(sim.ctrl_mut(), &part.name, &part.outputs, out)?;
            }
            observe(
                Substep {
                    policy_step,
                    substep,
                },
                sim,
            );
            Ok(())
        })?;
        self.policy_steps += 1;
        Ok(())
    }
}
