//! robosuite-format controller configs (JSON) -> validated typed configs,
//! and the factory that builds the controllers for a model.
//!
//! Two file shapes are read:
//! - a **part** config, robosuite's `controllers/config/default/parts/*.json`:
//!   `{"type": "JOINT_VELOCITY", "kp": 3.0, ...}` (taken as part `right`, or
//!   `base` for `JOINT_VELOCITY_LEGACY`);
//! - a **composite** config, robosuite's composite controller config:
//!   `{"type": "BASIC", "body_parts": {"right": {...}, "base": {...}}}`, with
//!   robosuite's `"arms": {"right": .., "left": ..}` grouping accepted too.
//!
//! A part's `"type"` selects a controller type of the [`Registry`]
//! (robosuite's `controller_factory`; [`Registry::robosuite`] lists the
//! built-in ones, and your own can be [registered](Registry::register)),
//! and its settings are the fields of that type's settings struct, read by
//! serde ([`ControllerSettings`]): e.g.
//! [`JointVelocityConfig`](crate::controllers::JointVelocityConfig) for
//! `JOINT_VELOCITY` on right/left/torso/head,
//! [`MobileBaseConfig`](crate::controllers::MobileBaseConfig) for
//! `JOINT_VELOCITY` (standard frame) or `JOINT_VELOCITY_LEGACY` (Legacy
//! frame) on the base. A missing key, or `null`, takes the default.
//!
//! Additions robosuite takes from its robot models instead: each part names
//! what it drives, `"joints": [..]` or `"actuators": [..]`; a base may name
//! its `"center_site"` (default `naming_prefix + "center"`); a top-level
//! `"body_part_ordering": [..]` sets the action layout (default: file order).
//!
//! Keys robosuite itself ignores for a part (gains of other controller types,
//! IK settings, the other types' settings, ...) are accepted; the built-in
//! types' settings among them must still be well-formed. Any other key is an error that
//! names it, the file and the valid keys, with a suggestion for a likely
//! misspelling; so is a key given twice in one object.
//!
//! Reading checks the document's shape and types; the values (a negative
//! `kp`, `input_min > input_max`, list lengths against the joints) are
//! checked by the controllers' constructors, which
//! [`ControllerConfig::build`] runs, and which check configs built in code
//! alike.
#![forbid(unsafe_code)]

mod composite;
mod json;
mod naming;
mod registry;

pub use composite::{
    BasicComposite, BasicSettings, BuiltPart, Composite, CompositeSettings,
    HybridMobileBaseComposite, HybridMobileBaseSettings, WholeBodyIkComposite, WholeBodyIkConfig,
};
pub use naming::ROBOSUITE_BASE_PREFIX;
pub use registry::{
    ControllerSettings, Registry, RobotClass, ARM_PARTS, GRIPPER_PARTS, JOINT_PARTS,
};

use std::path::Path;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use json::{check_keys, fields_of, json_object, read_document, At};
use registry::AnySettings;

use crate::control_loop::ControlLoop;
use crate::controllers::{Controller, JointSet};
use crate::error::{Error, Result};
use crate::sim::MjSim;

/// Keys of robosuite's controller vocabulary that this crate's controllers
/// do not use; robosuite's controllers ignore them too (`**kwargs`).
const ROBOSUITE_IGNORED: &[&str] = &[
    "kv",
    "max_dq",
    "verbose",
    "part_name",
    "actuation_part_names",
    "nullspace_joint_weights",
    "use_joint_angle_action_input",
    "ik_pseudo_inverse_damping",
    "ik_integration_dt",
    "ik_input_rotation_repr",
    "ik_input_type",
    "ik_max_dq",
    "ik_max_dq_torso",
    "ik_input_ref_frame",
    "ik_posture_weights",
    "ik_hand_pos_cost",
    "ik_hand_ori_cost",
    "ik_verbose",
    "ik_pos_limit",
    "ik_ori_limit",
    "control_delta",
    "damping",
];
/// The settings of [`MobileBaseConfig`] that robosuite's files do not have
/// (its robot models give them): an error on a part other than the base,
/// where the rest of the base's settings are ignored.
const BASE_ONLY_KEYS: &[&str] = &["naming_prefix", "center_site"];
/// What a part drives: joints or actuators (the other is derived through the
/// actuators' joint transmissions). robosuite takes these from the robot
/// model.
#[derive(Debug, Clone, PartialEq)]
pub enum Drives {
    /// `"joints": [..]`
    Joints(Vec<String>),
    /// `"actuators": [..]`
    Actuators(Vec<String>),
}

/// One body part: robosuite's part name, what it drives, its controller
/// type and settings (an entry of robosuite's `body_parts`).
#[derive(Debug, Clone)]
pub struct PartConfig {
    /// `right`, `left`, `torso`, `head`, `base`, or a gripper
    /// (`right_gripper`, `left_gripper`).
    pub name: String,
    /// robosuite's controller type, e.g. `JOINT_VELOCITY`.
    pub type_name: String,
    /// The joints or actuators; required to build, optional to parse
    /// (robosuite's own files do not have them).
    pub drives: Option<Drives>,
    settings: Box<dyn AnySettings>,
}

impl PartialEq for PartConfig {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
            && self.type_name == other.type_name
            && self.drives == other.drives
            && self.settings.eq_dyn(other.settings.as_ref())
    }
}

impl PartConfig {
    /// A part of controller type `type_name` with `settings`; the type must
    /// be one of the settings' [`TYPES`](ControllerSettings::TYPES).
    pub fn new<S: ControllerSettings>(
        name: impl Into<String>,
        type_name: &str,
        drives: Option<Drives>,
        settings: S,
    ) -> Result<PartConfig> {
        if !S::TYPES.contains(&type_name) {
            return Err(Error::Config {
                field: "type".to_owned(),
                reason: format!(
                    "{type_name:?} is not a type of these settings; they are: {}",
                    S::TYPES.join(", ")
                ),
            });
        }
        Ok(PartConfig {
            name: name.into(),
            type_name: type_name.to_owned(),
            drives,
            settings: Box::new(settings.for_type(type_name)),
        })
    }

    /// The settings, if they are an `S`, e.g.
    /// `part.settings::<JointVelocityConfig>()`.
    pub fn settings<S: ControllerSettings>(&self) -> Option<&S> {
        self.settings.as_any().downcast_ref()
    }

    /// The settings to change, if they are an `S`.
    pub fn settings_mut<S: ControllerSettings>(&mut self) -> Option<&mut S> {
        self.settings.as_any_mut().downcast_mut()
    }

    /// The joints (and their actuators) the part drives, resolved in
    /// `sim`'s model: from [`drives`](Self::drives), or when the config
    /// names none, the actuators robosuite's naming gives the part
    /// ([`found_by_naming`](Self::found_by_naming)).
    pub fn joint_set(&self, sim: &MjSim) -> Result<JointSet> {
        match &self.drives {
            Some(Drives::Joints(names)) => JointSet::from_joint_names(sim, names),
            _ => JointSet::from_actuator_names(sim, &self.actuator_names(sim)?),
        }
    }

    /// The names of the actuators this part drives in `sim`'s model: those
    /// it names, those of the joints it names, or those robosuite's naming
    /// gives it (an error when that finds none). For parts whose
    /// actuators need not drive joints (a gripper's may pull a tendon).
    pub fn actuator_names(&self, sim: &MjSim) -> Result<Vec<String>> {
        match &self.drives {
            None => {
                let actuators = self.found_by_naming(sim);
                if actuators.is_empty() {
                    return Err(Error::Config {
                        field: "joints".to_owned(),
                        reason: format!(
                            "name the MJCF elements it drives with \"joints\": [..] or \
                             \"actuators\": [..]; robosuite's naming finds no actuator of part \
                             {:?} in this model (it looks for robot0_*, mobilebase0_*, leg0_* \
                             and gripper0_<arm>_* names)",
                            self.name
                        ),
                    });
                }
                Ok(actuators)
            }
            Some(Drives::Joints(names)) => {
                let joints = JointSet::from_joint_names(sim, names)?;
                joints
                    .actuators()
                    .iter()
                    .map(|&a| sim.model().actuator_name(a))
                    .collect()
            }
            Some(Drives::Actuators(names)) => Ok(names.clone()),
        }
    }

    /// The actuators robosuite's naming gives this part in `sim`'s model
    /// (`robot0_` arms split in halves, `torso`, `mobile`, `head` names,
    /// the gripper's `gripper0_<arm>_` prefix; see `docs/behaviour.md`),
    /// in the model's order; empty when the model has no such part.
    pub fn found_by_naming(&self, sim: &MjSim) -> Vec<String> {
        naming::part_actuators(sim, &self.name)
    }

    /// The site robosuite's arm controllers steer for this arm (its
    /// gripper's `grip_site`, robosuite's `ref_name`): `gripper0_<arm>_grip_site`.
    pub fn robosuite_grip_site(&self) -> String {
        naming::grip_site(&self.name)
    }

    /// The site whose frame is this arm's base frame in robosuite
    /// (`input_ref_frame = "base"`): `robot0_<arm>_center`.
    pub fn robosuite_center_site(&self) -> String {
        naming::arm_center_site(&self.name)
    }

    /// Whether `sim`'s model has this part: the config names what it
    /// drives, or robosuite's naming finds it.
    pub fn is_in(&self, sim: &MjSim) -> bool {
        self.drives.is_some() || !self.found_by_naming(sim).is_empty()
    }

    /// Builds the part's controller for `sim`'s model (robosuite's
    /// `controller_factory`); an error names the part.
    pub fn build(&self, sim: &MjSim) -> Result<Box<dyn Controller>> {
        self.settings
            .build(sim, self)
            .map_err(|e| e.in_part(&self.name))
    }
}

/// A whole controller configuration: the parts, in action order (robosuite's
/// composite controller config).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The parts in the order their actions are concatenated.
    pub parts: Vec<PartConfig>,
    /// How the parts' actions make the whole action.
    pub composite: Composite,
}

/// The keys of a part that are not controller settings.
#[derive(Serialize, Deserialize)]
struct PartHead {
    /// robosuite's controller type.
    #[serde(rename = "type")]
    ty: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    joints: Option<Vec<String>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    actuators: Option<Vec<String>>,
}

/// The top level of a composite config.
#[derive(Serialize, Deserialize)]
struct CompositeFile {
    /// robosuite's composite controller type.
    #[serde(rename = "type")]
    ty: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    composite_controller_specific_configs: Option<Map<String, Value>>,
    body_parts: Map<String, Value>,
    body_part_ordering: Option<Vec<String>>,
}

/// The part called `name` in `value`, and the gripper nested in it
/// (robosuite's `"gripper"` entry of an arm: part `<name>_gripper`).
fn parse_part(
    registry: &Registry,
    at: &At,
    name: &str,
    value: &Value,
) -> Result<(PartConfig, Option<PartConfig>)> {
    let supported = || registry.supported();
    let object = at.object(value)?;
    let head: PartHead = at.read(value)?;
    let Some(ty) = head.ty.as_deref() else {
        return Err(at.error(format!(
            "the part has no \"type\"; supported: {}",
            supported()
        )));
    };
    let fields = registry.fields(name, ty);
    let Some(settings) = registry.read(at, name, ty, object) else {
        let reason = if ty == "IK_POSE" {
            format!(
                "type \"IK_POSE\" (robosuite's inverse kinematics) is not implemented here; \
                 supported: {}",
                supported()
            )
        } else if registry.knows_part(name) {
            format!(
                "type {ty:?} is not supported for part {name:?}; supported: {}",
                supported()
            )
        } else {
            format!(
                "unknown part {name:?}; the parts are {}; supported: {}",
                registry.parts().join(", "),
                supported()
            )
        };
        return Err(at.child("type").error(reason));
    };
    let gripper_part = format!("{name}_gripper");
    let gripper = match object.get("gripper") {
        None | Some(Value::Null) => None,
        Some(_) if !registry.knows_part(&gripper_part) => {
            return Err(at.child("gripper").error(format!(
                "no controller type (robosuite's GRIP) drives part {gripper_part:?} here; \
                 remove the \"gripper\" entry; supported: {}",
                supported()
            )))
        }
        Some(value) => {
            let (gripper, _) = parse_part(registry, &at.child("gripper"), &gripper_part, value)?;
            Some(gripper)
        }
    };
    if let Some(key) = BASE_ONLY_KEYS
        .iter()
        .find(|k| object.contains_key(**k) && !fields.contains(*k))
    {
        return Err(at.child(key).error("applies to the base only"));
    }
    let mut ours = [fields_of::<PartHead>(), fields].concat();
    if gripper.is_some() {
        ours.push("gripper");
    }
    // robosuite's vocabulary, including the other types' keys.
    let others = registry.other_fields(name, ty);
    let ignored = |key: &str| ROBOSUITE_IGNORED.contains(&key) || others.contains(&key);
    check_keys(at, object, &ours, ignored, &format!("a {ty} part"))?;
    let settings = settings?;
    registry.check_others(at, name, ty, object)?;

    let drives = match (head.joints, head.actuators) {
        (Some(_), Some(_)) => return Err(at.error("give \"joints\" or \"actuators\", not both")),
        (joints, None) => at.child("joints").names(joints)?.map(Drives::Joints),
        (None, actuators) => at
            .child("actuators")
            .names(actuators)?
            .map(Drives::Actuators),
    };
    let part = PartConfig {
        name: name.to_owned(),
        type_name: ty.to_owned(),
        drives,
        settings,
    };
    Ok((part, gripper))
}

/// The largest config file read (robosuite's are a few kilobytes).
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// The text of a config file of at most [`MAX_CONFIG_BYTES`], a regular
/// file (a FIFO is refused, not waited on).
fn read_config_file(path: &Path) -> Result<String> {
    use std::io::Read;
    let io = |source| Error::Io {
        action: "read the config",
        path: path.to_owned(),
        source,
    };
    let file = crate::files::open_regular(path).map_err(io)?;
    let mut text = String::new();
    file.take(MAX_CONFIG_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(io(std::io::Error::other(format!(
            "it is larger than a config may be ({MAX_CONFIG_BYTES} bytes)"
        ))));
    }
    Ok(text)
}

impl ControllerConfig {
    /// Reads a part or composite config file (robosuite's
    /// `load_composite_controller_config` / `load_part_controller_config`).
    ///
    /// A file over [`MAX_CONFIG_BYTES`] is refused before it is read (a
    /// config is a few kilobytes; a 100 MB array would take gigabytes to
    /// parse).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_path_with(path, &Registry::robosuite())
    }

    /// [`from_path`](Self::from_path), with the controller types of
    /// `registry` (e.g. with your own registered).
    pub fn from_path_with(path: impl AsRef<Path>, registry: &Registry) -> Result<Self> {
        let path = path.as_ref();
        let text = read_config_file(path)?;
        Self::from_json_str_with(&text, &path.display().to_string(), registry)
    }

    /// Parses a part or composite config; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        Self::from_json_str_with(text, origin, &Registry::robosuite())
    }

    /// [`from_json_str`](Self::from_json_str), with the controller types of
    /// `registry`.
    pub fn from_json_str_with(text: &str, origin: &str, registry: &Registry) -> Result<Self> {
        let root = read_document(text, origin)?;
        let at = At {
            origin,
            path: String::new(),
        };
        let object = at.object(&root)?;
        if !object.contains_key("body_parts") {
            // A lone part config, as robosuite's parts/*.json.
            // It is the right arm's, or the first part that takes its type
            // (the base's for JOINT_VELOCITY_LEGACY).
            let head: PartHead = at.read(&root)?;
            let name = head
                .ty
                .as_deref()
                .and_then(|ty| registry.part_for(ty))
                .unwrap_or("right");
            let (part, gripper) = parse_part(registry, &at, name, &root)?;
            return Ok(ControllerConfig {
                parts: std::iter::once(part).chain(gripper).collect(),
                composite: Composite::Basic,
            });
        }
        check_keys(
            &at,
            object,
            fields_of::<CompositeFile>(),
            |_| false,
            "a composite config",
        )?;
        let body = at.child("body_parts");
        body.object(&object["body_parts"])?;
        let specific = at.child("composite_controller_specific_configs");
        if let Some(value) = object.get("composite_controller_specific_configs") {
            if !value.is_null() {
                specific.object(value)?;
            }
        }
        let composite: CompositeFile = at.read(&root)?;
        let kind = registry.read_composite(
            &at.child("type"),
            &specific,
            composite.ty.as_deref().unwrap_or("BASIC"),
            composite.composite_controller_specific_configs.as_ref(),
        )?;
        // robosuite's order: the body parts in file order, then their
        // grippers.
        let (mut parts, mut grippers) = (Vec::new(), Vec::new());
        let mut add = |at: &At, name: &str, value: &Value| -> Result<()> {
            let (part, gripper) = parse_part(registry, at, name, value)?;
            parts.push(part);
            grippers.extend(gripper);
            Ok(())
        };
        for (name, value) in &composite.body_parts {
            if name == "arms" {
                let arms = body.child("arms");
                for (arm, value) in arms.object(value)? {
                    add(&arms.child(arm), arm, value)?;
                }
            } else {
                add(&body.child(name), name, value)?;
            }
        }
        parts.append(&mut grippers);
        if parts.is_empty() {
            return Err(body.error("no body parts"));
        }
        let at = at.child("body_part_ordering");
        if let Some(order) = at.names(composite.body_part_ordering)? {
            let listed: Vec<String> = parts.iter().map(|p| p.name.clone()).collect();
            let mut ordered = Vec::with_capacity(parts.len());
            for name in &order {
                let i = parts.iter().position(|p| &p.name == name).ok_or_else(|| {
                    at.error(format!(
                        "{name:?} is not a body part (or is listed twice); the parts are: {}",
                        listed.join(", ")
                    ))
                })?;
                ordered.push(parts.remove(i));
            }
            // Grippers it does not list keep their place after the parts.
            let (grippers, missing): (Vec<_>, Vec<_>) = parts
                .into_iter()
                .partition(|p| GRIPPER_PARTS.contains(&p.name.as_str()));
            if !missing.is_empty() {
                let missing: Vec<&str> = missing.iter().map(|p| p.name.as_str()).collect();
                return Err(at.error(format!("does not list {}", missing.join(", "))));
            }
            ordered.extend(grippers);
            parts = ordered;
        }
        Ok(ControllerConfig {
            parts,
            composite: kind,
        })
    }

    /// The config as a composite JSON document that reads back identically.
    pub fn to_json(&self) -> Value {
        let specific = self.composite.to_json();
        let composite = CompositeFile {
            ty: Some(self.composite.type_name().to_owned()),
            composite_controller_specific_configs: (!specific.is_empty()).then_some(specific),
            body_parts: self
                .parts
                .iter()
                .map(|part| (part.name.clone(), Value::Object(part_json(part))))
                .collect(),
            body_part_ordering: Some(self.parts.iter().map(|p| p.name.clone()).collect()),
        };
        Value::Object(json_object(&composite))
    }

    /// The part called `name`.
    pub fn part(&self, name: &str) -> Option<&PartConfig> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The factory (robosuite's `controller_factory`): builds each part's
    /// controller for `sim`'s model, in action order.
    ///
    /// A part the model does not have ([`absent_parts`](Self::absent_parts))
    /// is skipped, as robosuite skips it, unless no part is there at all
    /// (then the first part's error says what it looked for).
    ///
    /// On a model with robosuite's mobile base (`mobilebase<N>_`
    /// actuators), which robosuite runs as a `WheeledRobot`, an operational
    /// space controller keeps the base frame of the last substep at
    /// `set_goal` (`OscConfig::refresh_origin_at_goal` `false`, set by its
    /// [`ControllerSettings::for_robot`]), as robosuite's
    /// `WheeledRobot.control` does; elsewhere it takes the current one, as
    /// `FixedBaseRobot` and `LeggedRobot` do (unless the settings say
    /// otherwise).
    pub fn build(&self, sim: &MjSim) -> Result<Vec<(String, Box<dyn Controller>)>> {
        Ok((self.build_parts(sim)?.into_iter())
            .map(|p| (p.config.name, p.controller))
            .collect())
    }

    /// [`build`](Self::build), each controller with its part's config.
    fn build_parts(&self, sim: &MjSim) -> Result<Vec<BuiltPart>> {
        let present: Vec<&PartConfig> = self.parts.iter().filter(|p| p.is_in(sim)).collect();
        let parts = if present.is_empty() {
            self.parts.iter().collect()
        } else {
            present
        };
        let robot = RobotClass::of(sim);
        parts
            .into_iter()
            .map(|part| {
                let mut part = part.clone();
                part.settings.for_robot(&robot);
                let controller = part.build(sim)?;
                Ok(BuiltPart {
                    config: part,
                    controller,
                })
            })
            .collect()
    }

    /// The parts the config names that `sim`'s model does not have: no
    /// `joints` or `actuators` given, and robosuite's naming finds none
    /// (robosuite drops them with a warning; so does [`build`](Self::build)).
    pub fn absent_parts(&self, sim: &MjSim) -> Vec<&str> {
        self.parts
            .iter()
            .filter(|p| !p.is_in(sim))
            .map(|p| p.name.as_str())
            .collect()
    }

    /// The factory and the control loop, at `control_freq` Hz or, when
    /// `None`, at the parts' common `policy_freq`.
    ///
    /// The composite ([`Composite::build`]) runs the parts in its order
    /// (WHOLE_BODY_IK: the actuation parts first) and computes what it
    /// computes each policy step.
    pub fn build_loop(&self, sim: &MjSim, control_freq: Option<f64>) -> Result<ControlLoop> {
        let mut parts = self.build_parts(sim)?;
        let composite = self.composite.build(sim, &mut parts)?;
        let mut builder = ControlLoop::builder().composite(composite);
        for part in parts {
            builder = builder.boxed_part(part.config.name, part.controller);
        }
        if let Some(hz) = control_freq {
            builder = builder.control_freq(hz);
        }
        builder.build(sim)
    }
}

/// One part as a config file gives it: `type`, what it drives, the
/// settings.
fn part_json(part: &PartConfig) -> Map<String, Value> {
    let (joints, actuators) = match &part.drives {
        Some(Drives::Joints(j)) => (Some(j.clone()), None),
        Some(Drives::Actuators(a)) => (None, Some(a.clone())),
        None => (None, None),
    };
    let mut object = json_object(&PartHead {
        ty: Some(part.type_name.clone()),
        joints,
        actuators,
    });
    object.extend(part.settings.to_json());
    object
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::controllers::{JointVelocityConfig, MobileBaseConfig};
    use json::suggestion;

    #[test]
    fn the_built_in_types_declare_each_part_and_type_once() {
        let pairs = Registry::robosuite().pairs();
        for (i, pair) in pairs.iter().enumerate() {
            assert!(!pairs[..i].contains(pair), "{pair:?} twice");
        }
    }

    #[test]
    fn field_lists_come_from_the_structs() {
        let arm = fields_of::<JointVelocityConfig>();
        let base = fields_of::<MobileBaseConfig>();
        assert!(
            arm.contains(&"kp") && arm.contains(&"velocity_limits"),
            "{arm:?}"
        );
        assert!(
            base.contains(&"impedance_mode") && !base.contains(&"frame"),
            "{base:?}"
        );
        assert_eq!(fields_of::<PartHead>(), ["type", "joints", "actuators"]);
        // The base-only keys are base settings the arm does not have.
        for key in BASE_ONLY_KEYS {
            assert!(base.contains(key) && !arm.contains(key), "{key}");
        }
        // A setting is never silently ignored as robosuite's vocabulary.
        let shadowed: Vec<&str> = Registry::robosuite()
            .all_fields()
            .filter(|key| ROBOSUITE_IGNORED.contains(key))
            .collect();
        assert!(shadowed.is_empty(), "{shadowed:?}");
    }

    #[test]
    fn suggestions_are_close_misspellings_only() {
        let keys = ["kp", "policy_freq", "velocity_limits"];
        assert_eq!(suggestion("kpp", keys.into_iter()), Some("kp"));
        assert_eq!(
            suggestion("polcy_freq", keys.into_iter()),
            Some("policy_freq")
        );
        assert_eq!(suggestion("gains", keys.into_iter()), None);
    }
}
