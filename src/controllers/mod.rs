//! robosuite's part controllers, the pieces they share, and the
//! [`Controller`] trait the control loop drives (yours too).
//!
//! - [`JointVelocityController`]: robosuite's `JointVelocityController`, for
//!   arm, torso and head parts (`docs/behaviour.md` sections 1-3).
//! - [`MobileBaseJointVelocityController`]: robosuite's holonomic base
//!   controller, in its standard and Legacy frame conventions
//!   (sections 4-5).
//! - [`SimpleGripController`]: robosuite's `GRIP` gripper controller, with
//!   each gripper's action formatting ([`GripperKind`], [`GripperFormat`]:
//!   robosuite's `format_action`), section "Gripper".
//! - [`JointPositionController`]: robosuite's `JointPositionController`
//!   (`JOINT_POSITION`), a joint-space PD through the mass matrix, with
//!   fixed or action-given gains ("Joint position controller").
//! - [`JointTorqueController`]: robosuite's `JointTorqueController`
//!   (`JOINT_TORQUE`), the scaled action as torque ("Joint torque
//!   controller").
//! - [`OperationalSpaceController`]: robosuite's `OperationalSpaceController`
//!   (`OSC_POSE`, `OSC_POSITION`) for arms, with the orientation arithmetic
//!   of robosuite's `transform_utils` it needs kept inside the crate
//!   (`docs/behaviour.md`, section "Operational space controller"); of it
//!   only [`yaw_of`] (robosuite's `mat2euler(R)[2]`) is public.
//! - [`Pid`], [`RingBuffer`], [`ActionScaler`], [`LinearInterpolator`]:
//!   the velocity PID of one joint, robosuite's `RingBuffer`,
//!   `scale_action` and `LinearInterpolator`.
//! - [`JointSet`]: joints and their actuators resolved by name, for your
//!   own controllers as for these.
//! - [`ControllerState`]: what a controller remembers between calls, saved
//!   and restored by [`Controller::save_state`] and
//!   [`Controller::restore_state`] (the parts of a
//!   [`LoopSnapshot`](crate::LoopSnapshot)).
//!
//! Controllers never own the simulator: each call takes the [`MjSim`].
//!
//! What is public is what a robosuite user reads or sets on a controller
//! (each getter names robosuite's attribute: `goal_qvel`, `torques`, `kp`,
//! `input_min`, ...), the settings its configs hold, and the pieces above
//! for your own controllers. The rest stays inside the crate: the
//! end-effector state the OSC and the IK read, the orientation arithmetic,
//! the IK's settings, intermediate values of a step (robosuite's local
//! variables, such as `desired_torque` or the base's `theta`: what a
//! controller remembers is in its [`ControllerState`]), and the OSC's run
//! on a given state, which the golden unit tests use.
#![forbid(unsafe_code)]

mod end_effector;
mod gripper;
mod gripper_format;
mod ik;
mod interpolator;
mod joint_position;
mod joint_torque;
mod joint_velocity;
mod joints;
mod linalg;
mod mobile_base;
mod orientation;
mod osc;
#[cfg(test)]
mod osc_golden;
mod pid;
mod ring_buffer;
mod saved;
mod scaling;
mod vocabulary;

pub use gripper::{GripConfig, GripperActuators, SimpleGripController};
pub use gripper_format::{GripperFormat, GripperKind};
pub(crate) use ik::IkSettings;
pub use ik::{IkRotation, IkSolver};
pub use interpolator::LinearInterpolator;
pub use joint_position::{JointPositionConfig, JointPositionController};
pub use joint_torque::{JointTorqueConfig, JointTorqueController};
pub use joint_velocity::{JointVelocityConfig, JointVelocityController};
pub use joints::{ControlledJoint, JointSet};
pub use mobile_base::{BaseFrame, MobileBaseConfig, MobileBaseJointVelocityController};
pub use orientation::yaw_of;
pub use osc::{
    GoalUpdateMode, InputRefFrame, OperationalSpaceController, OscConfig, OscState, OscType,
};
pub use pid::{Pid, PidGains, PidState, DERIVATIVE_WINDOW};
pub use ring_buffer::RingBuffer;
pub use saved::ControllerState;
pub use scaling::{ActionScaler, ScalarOrList};
pub use vocabulary::{Bounds, ImpedanceMode, InputType, Interpolation};

use crate::error::Result;
use crate::sim::MjSim;

/// A controller the [`ControlLoop`](crate::ControlLoop) can drive:
/// robosuite's `Controller` base class, cut to what the loop needs.
///
/// The loop calls [`set_goal`](Self::set_goal) once per policy step with
/// the part's slice of the action, then [`compute`](Self::compute) every
/// physics substep, and clips what `compute` wrote to each actuator's
/// `ctrlrange` on its way into `data.ctrl`. The loop checks that each part
/// was built for the loop's model ([`model_id`](Self::model_id)) when it
/// is built, and once per policy step that the sim is of that model and
/// that the action is finite and of [`control_dim`](Self::control_dim)
/// entries, so an implementation need not.
///
/// Five methods are required; the rest describe the controller for plots,
/// traces and the loop's checks, and have defaults. A controller that keeps
/// anything between calls (a goal, a filter, a counter) also implements
/// [`save_state`](Self::save_state) and
/// [`restore_state`](Self::restore_state), so that loop snapshots hold it. A joint-space PD that
/// holds a posture:
///
/// ```
/// use mjcontrol::controllers::{Controller, JointSet};
/// use mjcontrol::{ControlLoop, MjSim, Result};
///
/// struct HoldPosture { joints: JointSet, posture: Vec<f64>, kp: f64, kd: f64 }
///
/// impl Controller for HoldPosture {
///     fn actuators(&self) -> &[usize] { self.joints.actuators() }
///     fn control_dim(&self) -> usize { 0 } // no action: it holds
///     fn set_goal(&mut self, _: &MjSim, _: &[f64]) -> Result<()> { Ok(()) }
///     fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
///         for ((c, j), q0) in ctrl.iter_mut().zip(&self.joints).zip(&self.posture) {
///             *c = self.kp * (q0 - sim.qpos()[j.qpos]) - self.kd * sim.qvel()[j.dof];
///         }
///         Ok(())
///     }
///     fn reset(&mut self, _: &MjSim) -> Result<()> { Ok(()) }
/// }
///
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// sim.reset_to_keyframe("home")?;
/// let joints = JointSet::from_joint_names(&sim, &["joint2", "joint4"])?;
/// let posture = joints.iter().map(|j| sim.qpos()[j.qpos]).collect();
/// let hold = HoldPosture { joints, posture, kp: 200.0, kd: 20.0 };
/// let mut control = ControlLoop::builder().part("hold", hold).control_freq(20.0).build(&sim)?;
/// control.policy_step(&mut sim, &[])?;
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub trait Controller: Send + std::any::Any {
    /// The actuators whose controls [`compute`](Self::compute) writes, in
    /// order (robosuite's `actuator_index`s). Read once, when the loop is
    /// built.
    fn actuators(&self) -> &[usize];

    /// The length of the action [`set_goal`](Self::set_goal) takes
    /// (robosuite's `control_dim`).
    fn control_dim(&self) -> usize;

    /// Takes a new action, once per policy step (robosuite's `set_goal`).
    /// The loop passes exactly [`control_dim`](Self::control_dim) finite
    /// values.
    fn set_goal(&mut self, sim: &MjSim, action: &[f64]) -> Result<()>;

    /// Computes the controls of one physics substep into `ctrl`, one per
    /// entry of [`actuators`](Self::actuators) (robosuite's
    /// `run_controller`). The loop clips them to the actuators' ctrlrange
    /// and writes them into `data.ctrl` once every part has computed its
    /// own; a NaN is an error.
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()>;

    /// Clears the goal and all internal state, as if just built.
    fn reset(&mut self, sim: &MjSim) -> Result<()>;

    /// robosuite's `name` property (default `"CUSTOM"`).
    fn name(&self) -> &str {
        "CUSTOM"
    }

    /// The policy frequency in Hz the controller was configured for, if
    /// any; the loop runs at the parts' common one unless told otherwise.
    fn policy_freq(&self) -> Option<f64> {
        None
    }

    /// The id of the model the controller was built for
    /// ([`MjModel::id`](crate::MjModel::id)), if it knows: the loop refuses
    /// to run it on another model's sim. Called directly, a controller
    /// trusts that it is given a sim of its model.
    fn model_id(&self) -> Option<u64> {
        None
    }

    /// The per-dimension action bounds `(min, max)`, if the controller has
    /// any (robosuite's `control_limits`).
    fn control_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }

    /// What the controller aimed at in its last
    /// [`compute`](Self::compute), if it says: traces and plots show it
    /// beside what the robot did.
    fn targets(&self) -> Option<Targets<'_>> {
        None
    }

    /// What action entry `entry` (below [`control_dim`](Self::control_dim))
    /// means, for listings such as `mjcontrol inspect`: e.g.
    /// `robot0_joint1 velocity`, `kp of x`. Default: `entry <entry>`.
    fn action_label(&self, entry: usize) -> String {
        format!("entry {entry}")
    }

    /// robosuite's `set_goal_update_mode`, which its `HYBRID_MOBILE_BASE`
    /// composite calls before each policy step's [`set_goal`](Self::set_goal):
    /// whether a delta goal is added to the pose reached or to the last
    /// goal. Default: ignored (only the operational space controller has
    /// one).
    fn set_goal_update_mode(&mut self, mode: GoalUpdateMode) {
        let _ = mode;
    }

    /// robosuite's `reset_goal`: the goal becomes the controller's neutral
    /// one (default: [`reset`](Self::reset)).
    fn reset_goal(&mut self, sim: &MjSim) -> Result<()> {
        self.reset(sim)
    }

    /// Everything the next [`set_goal`](Self::set_goal) and
    /// [`compute`](Self::compute) read that the sim does not hold: goals,
    /// interpolators, filters, integrals, counters, the last output.
    /// [`ControlLoop::snapshot`](crate::ControlLoop::snapshot) saves it for
    /// each part; [`restore_state`](Self::restore_state) puts it back, so
    /// that a rerun from a restored sim gives the same controls bit for
    /// bit.
    ///
    /// Default: a stateless controller's, an empty
    /// [`ControllerState`] named after [`name`](Self::name). **A
    /// controller that keeps anything between calls must implement both
    /// methods**, or a restored loop reruns with whatever it holds now.
    fn save_state(&self) -> ControllerState {
        ControllerState::new(self.name())
    }

    /// Puts back what [`save_state`](Self::save_state) saved. A state that
    /// does not fit (another controller's, an array of the wrong length,
    /// a non-finite value) is an error that changes nothing: check it
    /// whole before writing anything (the [`ControllerState`] getters
    /// check names, lengths and values).
    ///
    /// Default: a stateless controller's, which accepts only an empty
    /// state of its own [`name`](Self::name).
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        state.expect::<&str>(self.name(), &[])
    }
}

/// What a controller aimed at on a substep ([`Controller::targets`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Targets<'a> {
    /// Joint velocities, one per actuator (the joint it drives): the
    /// target of the joint velocity PID, the ctrl of a base's velocity
    /// actuators. Trace columns `cmd_qvel_<dof>`.
    JointVelocity(&'a [f64]),
    /// Joint positions, one per actuator: the joint position controller's
    /// (interpolated) goal. Trace columns `cmd_qpos_<dof>`.
    JointPosition(&'a [f64]),
    /// Joint torques, one per actuator, before bias compensation: the
    /// joint torque controller's (interpolated) goal. Trace columns
    /// `cmd_qfrc_<dof>`.
    JointTorque(&'a [f64]),
    /// An end-effector pose in the world: position (m), then the
    /// orientation as a unit quaternion `w, x, y, z`: the operational space
    /// controller's goal. Trace columns `cmd_<part>_eef_x` .. `_eef_qz`.
    EndEffectorPose(&'a [f64; 7]),
}

impl Targets<'_> {
    /// The values, in trace column order.
    pub fn values(&self) -> &[f64] {
        match self {
            Targets::JointVelocity(v) | Targets::JointPosition(v) | Targets::JointTorque(v) => v,
            Targets::EndEffectorPose(pose) => &pose[..],
        }
    }
}

/// The first check of a joint controller's constructor: `joints` are of
/// `sim`'s model, and there is at least one. Returns how many.
pub(crate) fn check_joints(sim: &MjSim, joints: &JointSet) -> Result<usize> {
    joints.check_model(sim)?;
    match joints.len() {
        0 => Err(crate::Error::Config {
            field: "joints".to_owned(),
            reason: "no joints to control".to_owned(),
        }),
        n => Ok(n),
    }
}

/// `policy_freq` must be a positive number (robosuite divides by it).
pub(crate) fn check_policy_freq(hz: f64) -> Result<()> {
    if hz.is_finite() && hz > 0.0 {
        Ok(())
    } else {
        Err(crate::Error::Config {
            field: "policy_freq".to_owned(),
            reason: format!("{hz} is not a positive number"),
        })
    }
}

/// `<joint> <what>` for entry `entry` of `joints` (an action per joint).
pub(crate) fn joint_label(joints: &JointSet, entry: usize, what: &str) -> String {
    match joints.get(entry) {
        Some(joint) => format!("{} {what}", joint.name),
        None => format!("entry {entry}"),
    }
}

/// numpy's `clip(x, lo, hi)` = `minimum(maximum(x, lo), hi)`: `±inf` goes
/// to the bound, NaN stays NaN.
pub(crate) fn clip(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}
