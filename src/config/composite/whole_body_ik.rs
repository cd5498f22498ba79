//! `WHOLE_BODY_IK`: robosuite's `WholeBodyIK` (and the `WholeBody` it
//! extends): the action's leading entries are end-effector targets, which
//! robosuite's `IKSolver` turns into joint position goals for the
//! actuation parts once per policy step (`docs/behaviour.md`, "Whole-body
//! IK").
//!
//! Layout (robosuite's `_whole_body_controller_action_split_indexes`): per
//! reference site its position and orientation (`x y z` and a rotation
//! vector, or `qw qx qy qz`), then the actions of the parts the IK does not
//! actuate, in the config's order (grippers after the body parts). The
//! parts themselves (robosuite's `_action_split_indexes`) run actuation
//! parts first, in `actuation_part_names` order, then the others.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{BuiltPart, CompositeSettings};
use crate::control_loop::CompositeController;
use crate::controllers::{IkRotation, IkSettings, IkSolver};
use crate::error::{Error, Result};
use crate::sim::MjSim;

/// robosuite's `WholeBodyIK` settings, its
/// `composite_controller_specific_configs` (defaults robosuite's `.get`
/// defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WholeBodyIkConfig {
    /// The sites the targets are for, one pose each (robosuite's
    /// `ref_name`); sites the model does not have are dropped, as
    /// robosuite drops them (with a warning), but one must remain.
    pub ref_name: Vec<String>,
    /// The parts whose joints the IK moves, in goal order (robosuite's
    /// `actuation_part_names`); parts the model does not have are dropped
    /// (robosuite: with a warning).
    pub actuation_part_names: Vec<String>,
    /// Nullspace gain per joint name; joints not named get 1 (robosuite's
    /// `get_nullspace_gains`), names of no actuated joint are ignored.
    pub nullspace_joint_weights: BTreeMap<String, f64>,
    /// The damped least squares' damping (`ik_pseudo_inverse_damping`).
    pub ik_pseudo_inverse_damping: f64,
    /// The step the joint velocities are integrated over, s
    /// (`ik_integration_dt`).
    pub ik_integration_dt: f64,
    /// Largest joint velocity: `dq` is scaled down to it (`ik_max_dq`; not
    /// when 0 or less).
    pub ik_max_dq: f64,
    /// The same for the torso joints (`ik_max_dq_torso`).
    pub ik_max_dq_torso: f64,
    /// `"axis_angle"` or `"quat_wxyz"` (`ik_input_rotation_repr`).
    pub ik_input_rotation_repr: IkRotation,
    /// The frame the targets are given in: `"world"`, `"base"` (body
    /// `robot0_base`) or a body's name (`ik_input_ref_frame`); robosuite
    /// takes the body's pose from the model's `body_pos`/`body_quat`, not
    /// from where it is now.
    pub ik_input_ref_frame: String,
    /// robosuite hands it to `IKSolver` as `input_type`, which `solve`
    /// never reads: targets are absolute whatever it says. Only
    /// `"absolute"` is accepted (FIX: not silently ignored).
    pub ik_input_type: Option<String>,
    /// robosuite's `skip_wbc_action`: no IK; the action is the parts'
    /// own, actuation parts first.
    pub skip_wbc_action: bool,
}

impl Default for WholeBodyIkConfig {
    fn default() -> Self {
        WholeBodyIkConfig {
            ref_name: Vec::new(),
            actuation_part_names: Vec::new(),
            nullspace_joint_weights: BTreeMap::new(),
            ik_pseudo_inverse_damping: 5e-2,
            ik_integration_dt: 0.1,
            ik_max_dq: 4.0,
            ik_max_dq_torso: 0.2,
            ik_input_rotation_repr: IkRotation::AxisAngle,
            ik_input_ref_frame: "world".to_owned(),
            ik_input_type: None,
            skip_wbc_action: false,
        }
    }
}

fn config_error(field: &str, reason: impl Into<String>) -> Error {
    Error::Config {
        field: field.to_owned(),
        reason: reason.into(),
    }
}

impl CompositeSettings for WholeBodyIkConfig {
    const TYPE: &'static str = "WHOLE_BODY_IK";
    /// Keys of robosuite's shipped configs that `WholeBodyIK` does not
    /// read (`max_dq` is `ik_max_dq`'s older name, unused; the verbose
    /// flags only log).
    const IGNORED: Option<&'static [&'static str]> =
        Some(&["interpolation", "max_dq", "verbose", "ik_verbose"]);

    fn check(&self) -> Result<()> {
        if let Some(t) = self.ik_input_type.as_deref().filter(|t| *t != "absolute") {
            return Err(config_error(
                "ik_input_type",
                format!(
                    "{t:?}: robosuite 1.5.2's IK takes absolute targets whatever ik_input_type \
                     says; use \"absolute\" (or leave it out)"
                ),
            ));
        }
        if self.ref_name.is_empty() {
            return Err(config_error(
                "ref_name",
                "WHOLE_BODY_IK needs the sites its targets are for, e.g. \
                 [\"gripper0_right_grip_site\", \"gripper0_left_grip_site\"] as robosuite's \
                 default_gr1.json names them (a config without an IK is type BASIC)",
            ));
        }
        if self.actuation_part_names.is_empty() {
            return Err(config_error(
                "actuation_part_names",
                "WHOLE_BODY_IK needs the parts whose joints it moves, e.g. \
                 [\"torso\", \"right\", \"left\"]",
            ));
        }
        Ok(())
    }

    fn build(
        &self,
        sim: &MjSim,
        parts: &mut Vec<BuiltPart>,
    ) -> Result<Box<dyn CompositeController>> {
        let present: Vec<&str> = parts.iter().map(|p| p.config.name.as_str()).collect();
        let actuated: Vec<String> = (self.actuation_part_names.iter())
            .filter(|name| present.contains(&name.as_str()))
            .cloned()
            .collect();
        if actuated.is_empty() {
            return Err(config_error(
                "actuation_part_names",
                format!(
                    "none of [{}] is a part of this model; its parts are: {}",
                    self.actuation_part_names.join(", "),
                    present.join(", ")
                ),
            ));
        }
        let sites: Vec<String> = (self.ref_name.iter())
            .filter(|site| sim.model().site_id(site).is_ok())
            .cloned()
            .collect();
        if sites.is_empty() {
            return Err(config_error(
                "ref_name",
                format!(
                    "the model has none of the sites [{}]",
                    self.ref_name.join(", ")
                ),
            ));
        }
        // robosuite's order: the actuation parts first, then the others.
        let mut ordered = Vec::with_capacity(parts.len());
        for name in &actuated {
            if let Some(i) = parts.iter().position(|p| &p.config.name == name) {
                ordered.push(parts.remove(i));
            }
        }
        let driven = ordered.len();
        ordered.append(parts);
        *parts = ordered;
        if self.skip_wbc_action {
            return Ok(Box::new(WholeBodyIkComposite {
                solver: None,
                driven: 0,
                labels: Vec::new(),
            }));
        }
        let mut joints = Vec::new();
        for part in &parts[..driven] {
            let set = part
                .config
                .joint_set(sim)
                .map_err(|e| e.in_part(&part.config.name))?;
            let dim = part.controller.control_dim();
            if dim != set.len() {
                return Err(config_error(
                    "actuation_part_names",
                    format!(
                        "part {:?} takes {dim} action entries for its {} joints; the IK gives \
                         an actuation part one goal per joint (a JOINT_POSITION with \
                         \"input_type\": \"absolute\" and fixed impedance)",
                        part.config.name,
                        set.len()
                    ),
                ));
            }
            joints.extend(set.iter().map(|j| j.name.clone()));
        }
        let nullspace_gains = (joints.iter())
            .map(|j| self.nullspace_joint_weights.get(j).copied().unwrap_or(1.0))
            .collect();
        let frame_body = match self.ik_input_ref_frame.as_str() {
            "world" => None,
            "base" => Some("robot0_base".to_owned()),
            body => Some(body.to_owned()),
        };
        let settings = IkSettings {
            sites: sites.clone(),
            joints,
            nullspace_gains,
            damping: self.ik_pseudo_inverse_damping,
            integration_dt: self.ik_integration_dt,
            max_dq: self.ik_max_dq,
            max_dq_torso: self.ik_max_dq_torso,
            rotation: self.ik_input_rotation_repr,
            frame_body,
        };
        let solver = IkSolver::new(sim, &settings)?;
        let fields: &[&str] = match self.ik_input_rotation_repr {
            IkRotation::AxisAngle => &["x", "y", "z", "ax", "ay", "az"],
            IkRotation::QuatWxyz => &["x", "y", "z", "qw", "qx", "qy", "qz"],
        };
        let frame = &self.ik_input_ref_frame;
        let labels = (sites.iter())
            .flat_map(|site| {
                // robosuite's action_split_indexes names a site "left" when
                // its name has "left" in it, else "right".
                let side = if site.contains("left") {
                    "left"
                } else {
                    "right"
                };
                fields
                    .iter()
                    .map(move |f| format!("{side}: {site} target {f} ({frame} frame)"))
            })
            .collect();
        Ok(Box::new(WholeBodyIkComposite {
            solver: Some(solver),
            driven,
            labels,
        }))
    }
}

/// robosuite's `WholeBodyIK` as the loop runs it: each policy step, the
/// IK solve on the sim's current state (robosuite's solver reads its
/// `MjSim`'s live data), its goals the actuation parts' actions.
#[derive(Debug, Clone)]
pub struct WholeBodyIkComposite {
    /// `None` with `skip_wbc_action`.
    solver: Option<IkSolver>,
    driven: usize,
    labels: Vec<String>,
}

impl WholeBodyIkComposite {
    /// The IK solver (robosuite's `joint_action_policy`); `None` with
    /// `skip_wbc_action`.
    pub fn solver(&self) -> Option<&IkSolver> {
        self.solver.as_ref()
    }
}

impl CompositeController for WholeBodyIkComposite {
    fn type_name(&self) -> &str {
        WholeBodyIkConfig::TYPE
    }
    fn driven_parts(&self) -> usize {
        if self.solver.is_some() {
            self.driven
        } else {
            0
        }
    }
    fn lead_dim(&self) -> usize {
        self.solver.as_ref().map_or(0, IkSolver::control_dim)
    }
    fn set_goals(&mut self, sim: &MjSim, lead: &[f64], driven: &mut [f64]) -> Result<()> {
        match &mut self.solver {
            Some(solver) => solver.solve(sim, lead, driven),
            None => Ok(()),
        }
    }
    fn lead_label(&self, entry: usize) -> String {
        (self.labels.get(entry).cloned()).unwrap_or_else(|| format!("ik: entry {entry}"))
    }
}
