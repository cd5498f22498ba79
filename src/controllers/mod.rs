//! robosuite's joint velocity controllers and the pieces they share.
//!
//! - [`JointVelocityController`]: robosuite's `JointVelocityController`, for
//!   arm, torso and head parts (SPEC sections 1-3).
//! - [`MobileBaseJointVelocityController`] and
//!   [`LegacyMobileBaseJointVelocityController`]: robosuite's holonomic base
//!   controllers (SPEC sections 4-5).
//! - [`Controller`]: the interface the control loop drives.
//! - [`ActionScaler`], [`RingBuffer`], [`LinearInterpolator`]: robosuite's
//!   `scale_action`, `RingBuffer` and `LinearInterpolator`.
//!
//! Controllers never own the simulator: each call takes the [`MjSim`], and
//! a controller refuses a sim of another model than the one it was built
//! for.

mod interpolator;
mod joint_velocity;
mod lanes;
mod mobile_base;
mod ring_buffer;
mod scaling;

pub use interpolator::LinearInterpolator;
pub use joint_velocity::{
    Interpolation, JointVelocityConfig, JointVelocityController, VelocityLimits,
};
pub use mobile_base::{
    yaw_of, ImpedanceMode, LegacyMobileBaseJointVelocityController, MobileBaseConfig,
    MobileBaseJointVelocityController,
};
pub use ring_buffer::RingBuffer;
pub use scaling::{ActionScaler, ScalarOrList};

use crate::error::{Error, Result};
use crate::sim::{JointType, MjSim};

/// What the control loop needs of a controller: robosuite's `Controller`
/// base class (`set_goal`, `run_controller`, `reset_goal`, `control_dim`,
/// `control_limits`, `name`).
pub trait Controller: Send {
    /// robosuite's `name` property, e.g. `"JOINT_VELOCITY"`.
    fn name(&self) -> &'static str;

    /// The length of the action [`set_goal`](Self::set_goal) takes
    /// (robosuite's `control_dim`).
    fn control_dim(&self) -> usize;

    /// The per-dimension action bounds `(min, max)` (robosuite's
    /// `control_limits`).
    fn control_limits(&self) -> (&[f64], &[f64]);

    /// The policy frequency in Hz the controller was configured for.
    fn policy_freq(&self) -> f64;

    /// The joints the controller drives, with their actuators.
    fn joints(&self) -> &ControlledJoints;

    /// The actuators whose `data.ctrl` entries
    /// [`run_controller`](Self::run_controller)'s output is for, in order.
    /// The control loop reads them, and the limits, once when it is built.
    fn actuator_ids(&self) -> &[usize] {
        &self.joints().actuators
    }

    /// The actuators' control ranges `(low, high)`, in the order of
    /// [`actuator_ids`](Self::actuator_ids) (robosuite's `actuator_limits`).
    fn actuator_limits(&self) -> (&[f64], &[f64]) {
        let joints = self.joints();
        (&joints.ctrl_min, &joints.ctrl_max)
    }

    /// Whether [`run_controller`](Self::run_controller)'s output is always
    /// finite and within [`actuator_limits`](Self::actuator_limits), so
    /// that the control loop can write it as it is. robosuite clips it
    /// again on the way into `data.ctrl`; for such a controller that
    /// changes nothing. The loop asks once, when it is built. Default:
    /// false (the loop checks and clips).
    fn output_within_limits(&self) -> bool {
        false
    }

    /// The joint velocities the controller asked for in its last
    /// [`run_controller`](Self::run_controller), one per joint: the
    /// velocity target of the joint velocity PID, the ctrl of a base's
    /// velocity actuators.
    fn commanded_velocity(&self) -> &[f64];

    /// Takes a new action (once per policy step).
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()>;

    /// Computes the controls for one physics substep.
    fn run_controller(&mut self, sim: &MjSim) -> Result<&[f64]>;

    /// robosuite's `reset_goal`: the goal becomes the controller's neutral
    /// goal (see each controller).
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()>;

    /// Clears goal and all internal state, as if just built.
    fn reset(&mut self, sim: &MjSim) -> Result<()>;
}

/// The joints a controller drives, resolved against a model: robosuite's
/// `joint_indexes` plus the actuators' control ranges (`actuator_range`).
#[derive(Debug, Clone, PartialEq)]
pub struct ControlledJoints {
    /// The model these indexes belong to ([`MjModel::id`](crate::sim::MjModel::id)).
    pub model_id: u64,
    /// Joint names, in control order.
    pub names: Vec<String>,
    /// Joint ids.
    pub joints: Vec<usize>,
    /// Dof (`qvel`) address of each joint.
    pub dofs: Vec<usize>,
    /// `qpos` address of each joint.
    pub qpos: Vec<usize>,
    /// The actuator driving each joint.
    pub actuators: Vec<usize>,
    /// Lower control limit of each actuator.
    pub ctrl_min: Vec<f64>,
    /// Upper control limit of each actuator.
    pub ctrl_max: Vec<f64>,
}

impl ControlledJoints {
    /// Resolves joints by name; each must be a 1-DoF joint (hinge or slide)
    /// driven by exactly one actuator with a control range.
    pub fn from_joint_names<S: AsRef<str>>(sim: &MjSim, joints: &[S]) -> Result<Self> {
        let mut pairs = Vec::with_capacity(joints.len());
        for name in joints {
            let joint = sim.joint_id(name.as_ref())?;
            let drivers = sim.actuators_of_joint(joint)?;
            let actuator = match drivers.as_slice() {
                [one] => *one,
                [] => {
                    return Err(Error::Incompatible {
                        element: format!("joint {:?}", name.as_ref()),
                        reason: format!(
                            "no actuator drives it; the model's actuators are: {}",
                            sim.names(crate::ElementKind::Actuator).join(", ")
                        ),
                    })
                }
                several => {
                    let names: Vec<String> = several
                        .iter()
                        .map(|&a| sim.actuator_name(a).unwrap_or_default())
                        .collect();
                    return Err(Error::Incompatible {
                        element: format!("joint {:?}", name.as_ref()),
                        reason: format!(
                            "driven by several actuators ({}); name the actuators instead",
                            names.join(", ")
                        ),
                    });
                }
            };
            pairs.push((joint, actuator));
        }
        Self::resolve(sim, &pairs)
    }

    /// Resolves actuators by name; the joints are those of their joint
    /// transmissions.
    pub fn from_actuator_names<S: AsRef<str>>(sim: &MjSim, actuators: &[S]) -> Result<Self> {
        let mut pairs = Vec::with_capacity(actuators.len());
        for name in actuators {
            let actuator = sim.actuator_id(name.as_ref())?;
            let joint = sim
                .actuator_joint(actuator)?
                .ok_or_else(|| Error::Incompatible {
                    element: format!("actuator {:?}", name.as_ref()),
                    reason: "its transmission is not a joint".to_owned(),
                })?;
            pairs.push((joint, actuator));
        }
        Self::resolve(sim, &pairs)
    }

    fn resolve(sim: &MjSim, pairs: &[(usize, usize)]) -> Result<Self> {
        let n = pairs.len();
        let mut out = ControlledJoints {
            model_id: sim.id(),
            names: Vec::with_capacity(n),
            joints: Vec::with_capacity(n),
            dofs: Vec::with_capacity(n),
            qpos: Vec::with_capacity(n),
            actuators: Vec::with_capacity(n),
            ctrl_min: Vec::with_capacity(n),
            ctrl_max: Vec::with_capacity(n),
        };
        for &(joint, actuator) in pairs {
            let name = sim.joint_name(joint)?;
            if out.joints.contains(&joint) {
                return Err(Error::Incompatible {
                    element: format!("joint {name:?}"),
                    reason: "listed twice".to_owned(),
                });
            }
            let ty = sim.joint_type(joint)?;
            if !matches!(ty, JointType::Hinge | JointType::Slide) {
                return Err(Error::Incompatible {
                    element: format!("joint {name:?}"),
                    reason: format!(
                        "it is a {} joint; joint velocity control needs 1-DoF joints (hinge or slide)",
                        ty.as_str()
                    ),
                });
            }
            // FIX: robosuite reads ctrlrange regardless and gets (0, 0),
            // hence kp = 0, for an actuator that is not ctrl-limited.
            let (lo, hi) = sim.actuator_ctrlrange(actuator)?.ok_or_else(|| Error::Incompatible {
                element: format!("actuator {:?}", sim.actuator_name(actuator).unwrap_or_default()),
                reason: "it has no control range; set ctrlrange (and ctrllimited=\"true\") in the model"
                    .to_owned(),
            })?;
            out.names.push(name);
            out.joints.push(joint);
            out.dofs.push(sim.joint_dof_addr(joint)?);
            out.qpos.push(sim.joint_qpos_addr(joint)?);
            out.actuators.push(actuator);
            out.ctrl_min.push(lo);
            out.ctrl_max.push(hi);
        }
        Ok(out)
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Fails unless `sim` runs the model these indexes were resolved for.
    pub fn check_model(&self, sim: &MjSim) -> Result<()> {
        if sim.id() == self.model_id {
            Ok(())
        } else {
            Err(Error::ModelMismatch {
                built_for: self.model_id,
                got: sim.id(),
            })
        }
    }
}

/// numpy's `clip(x, lo, hi)` = `minimum(maximum(x, lo), hi)` for the finite
/// values it is used on here, in two comparisons (`f64::max`/`min` also
/// sort out NaNs, which the callers have already refused).
#[inline]
pub fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}

/// `indices[0]` when the indices run consecutively (`i, i + 1, ...`), as a
/// robot's dofs and actuators mostly do: they can then be read or written
/// as one block. `None` for an empty list.
pub(crate) fn first_of_run(indices: &[usize]) -> Option<usize> {
    let consecutive = indices.windows(2).all(|w| w[1] == w[0] + 1);
    indices.first().copied().filter(|_| consecutive)
}
