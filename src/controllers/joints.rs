//! Which joints a controller drives, resolved against a model: robosuite's
//! `joint_indexes` plus the actuators' `actuator_range`.

use crate::error::{ElementKind, Error, Result, Unusable};
use crate::sim::{JointType, MjSim};

/// One controlled joint and the actuator that drives it.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlledJoint {
    /// The joint's name.
    pub name: String,
    /// The joint's id.
    pub id: usize,
    /// Its dof (`qvel`, `qfrc_bias`) address.
    pub dof: usize,
    /// Its `qpos` address.
    pub qpos: usize,
    /// The id of the actuator driving it.
    pub actuator: usize,
    /// That actuator's `ctrlrange` (robosuite's `actuator_range`).
    pub ctrl_range: (f64, f64),
}

/// The 1-DoF joints a controller drives, each with the one ctrl-limited
/// actuator that drives it, resolved against one model.
///
/// A helper for controllers, the built-in ones and yours: resolve once
/// when the controller is built, then read the joints' entries of
/// `qvel`/`qfrc_bias` each substep with [`read_dofs`](Self::read_dofs) and
/// give the loop [`actuators`](Self::actuators).
///
/// ```
/// # use mjcontrol::{MjSim, controllers::JointSet};
/// let sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// let joints = JointSet::from_joint_names(&sim, &["joint1", "joint2"])?;
/// assert_eq!(joints.actuators(), &[0, 1]);
/// assert_eq!(joints.get(1).map(|j| j.name.as_str()), Some("joint2"));
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JointSet {
    model_id: u64,
    joints: Vec<ControlledJoint>,
    /// `joints[i].actuator`, as the slice [`Controller::actuators`](super::Controller::actuators) returns.
    actuators: Vec<usize>,
    /// `joints[i].dof`.
    dofs: Vec<usize>,
}

impl JointSet {
    /// Resolves joints by name; each must be a hinge or slide joint driven
    /// by exactly one actuator, which must have a control range.
    pub fn from_joint_names<S: AsRef<str>>(sim: &MjSim, joints: &[S]) -> Result<Self> {
        let mut pairs = Vec::with_capacity(joints.len());
        for name in joints {
            let name = name.as_ref();
            let joint = sim.model().joint_id(name)?;
            let actuator = match sim.model().actuators_of_joint(joint)?.as_slice() {
                [one] => *one,
                [] => {
                    return Err(Error::UnusableElement {
                        kind: ElementKind::Joint,
                        id: joint,
                        name: name.to_owned(),
                        why: Unusable::NoActuator {
                            actuators: sim.model().names(ElementKind::Actuator),
                        },
                    })
                }
                several => {
                    let names: Vec<String> = several
                        .iter()
                        .map(|&a| sim.model().actuator_name(a).unwrap_or_default())
                        .collect();
                    return Err(Error::UnusableElement {
                        kind: ElementKind::Joint,
                        id: joint,
                        name: name.to_owned(),
                        why: Unusable::SeveralActuators { actuators: names },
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
            let actuator = sim.model().actuator_id(name.as_ref())?;
            let joint =
                sim.model()
                    .actuator_joint(actuator)?
                    .ok_or_else(|| Error::UnusableElement {
                        kind: ElementKind::Actuator,
                        id: actuator,
                        name: name.as_ref().to_owned(),
                        why: Unusable::NotAJointTransmission,
                    })?;
            pairs.push((joint, actuator));
        }
        Self::resolve(sim, &pairs)
    }

    fn resolve(sim: &MjSim, pairs: &[(usize, usize)]) -> Result<Self> {
        let mut joints: Vec<ControlledJoint> = Vec::with_capacity(pairs.len());
        for &(id, actuator) in pairs {
            let name = sim.model().joint_name(id)?;
            if joints.iter().any(|j| j.id == id) {
                return Err(Error::UnusableElement {
                    kind: ElementKind::Joint,
                    id,
                    name,
                    why: Unusable::ListedTwice,
                });
            }
            let ty = sim.model().joint_type(id)?;
            if !matches!(ty, JointType::Hinge | JointType::Slide) {
                return Err(Error::UnusableElement {
                    kind: ElementKind::Joint,
                    id,
                    name,
                    why: Unusable::NotOneDof { found: ty },
                });
            }
            // FIX (actuator without ctrlrange): robosuite reads ctrlrange
            // regardless and gets (0, 0), hence kp = 0.
            let ctrl_range = sim.model().actuator_ctrlrange(actuator)?.ok_or_else(|| {
                Error::UnusableElement {
                    kind: ElementKind::Actuator,
                    id: actuator,
                    name: sim.model().actuator_name(actuator).unwrap_or_default(),
                    why: Unusable::NoControlRange,
                }
            })?;
            joints.push(ControlledJoint {
                name,
                id,
                dof: sim.model().joint_dof_addr(id)?,
                qpos: sim.model().joint_qpos_addr(id)?,
                actuator,
                ctrl_range,
            });
        }
        let actuators = joints.iter().map(|j| j.actuator).collect();
        let dofs = joints.iter().map(|j| j.dof).collect();
        Ok(JointSet {
            model_id: sim.model().id(),
            joints,
            actuators,
            dofs,
        })
    }

    /// Their dofs (`jnt_dofadr`), in order.
    pub fn dofs(&self) -> &[usize] {
        &self.dofs
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joints, in control order.
    pub fn iter(&self) -> std::slice::Iter<'_, ControlledJoint> {
        self.joints.iter()
    }

    /// Joint `i` in control order.
    pub fn get(&self, i: usize) -> Option<&ControlledJoint> {
        self.joints.get(i)
    }

    /// The actuators driving the joints, in control order.
    pub fn actuators(&self) -> &[usize] {
        &self.actuators
    }

    /// The id of the model the joints were resolved against.
    pub fn model_id(&self) -> u64 {
        self.model_id
    }

    /// Fails unless `sim` runs the model these joints were resolved against.
    pub(crate) fn check_model(&self, sim: &MjSim) -> Result<()> {
        sim.model().check_id(self.model_id)
    }

    /// Copies each joint's entry of a per-dof array (for example
    /// `sim.qvel()` or `sim.qfrc_bias()`, called `what` in errors) into
    /// `out`, one per joint. A NaN or infinite value is an error naming the
    /// joint (`out` may then be partly written), and so is an array too
    /// short for these joints.
    pub fn read_dofs(&self, values: &[f64], what: &str, out: &mut [f64]) -> Result<()> {
        for (o, joint) in out.iter_mut().zip(&self.joints) {
            *o = values.get(joint.dof).copied().unwrap_or(f64::NAN);
            if !o.is_finite() {
                return Err(Error::NonFinite {
                    what: format!("{what} of joint {:?}", joint.name),
                    index: joint.dof,
                    value: *o,
                });
            }
        }
        Ok(())
    }
}

impl<'a> IntoIterator for &'a JointSet {
    type Item = &'a ControlledJoint;
    type IntoIter = std::slice::Iter<'a, ControlledJoint>;
    fn into_iter(self) -> Self::IntoIter {
        self.joints.iter()
    }
}
