//! The controller types a config can name: robosuite's `controller_factory`
//! as a registry.
//!
//! Each controller type declares, next to its controller, what a config
//! needs of it ([`ControllerSettings`]): robosuite's type name(s), the body
//! parts it may drive, its settings (a serde struct) and how it builds.
//! [`Registry::robosuite`] lists the built-in types, one line each; a
//! user's own type is added with [`Registry::register`] and named in JSON
//! the same way.

use std::any::Any;
use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};

use super::composite::{
    BasicSettings, Composite, CompositeEntry, CompositeSettings, HybridMobileBaseSettings,
    WholeBodyIkConfig,
};
use super::json::{fields_of, json_object, At};
use super::PartConfig;
use crate::controllers::{
    Controller, GripConfig, JointPositionConfig, JointTorqueConfig, JointVelocityConfig,
    MobileBaseConfig, OscConfig,
};
use crate::error::{Error, Result};
use crate::sim::MjSim;

/// The body parts robosuite gives a joint-space controller: arms, torso,
/// head.
pub const JOINT_PARTS: &[&str] = &["right", "left", "torso", "head"];
/// The arms (robosuite's `arms`).
pub const ARM_PARTS: &[&str] = &["right", "left"];
/// The grippers, as robosuite names their parts: an arm's nested
/// `"gripper"` entry becomes part `<arm>_gripper`.
pub const GRIPPER_PARTS: &[&str] = &["right_gripper", "left_gripper"];

/// The settings of one controller type: what a config's part object holds
/// besides its wiring, read by serde (a missing key or `null` takes the
/// default), and how they build the controller. Implement it on your own
/// settings struct and [`register`](Registry::register) it to name your
/// controller in JSON.
///
/// ```
/// use mjcontrol::config::{ControllerConfig, ControllerSettings, PartConfig, Registry};
/// use mjcontrol::controllers::{Controller, JointSet};
/// use mjcontrol::{MjSim, Result};
///
/// /// `{"type": "HOLD", "kp": 200}`: a PD that holds the posture it starts in.
/// #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
/// #[serde(default)]
/// struct Hold { kp: f64 }
/// impl Default for Hold { fn default() -> Self { Hold { kp: 100.0 } } }
///
/// struct HoldController { joints: JointSet, posture: Vec<f64>, kp: f64 }
/// impl Controller for HoldController {
///     fn actuators(&self) -> &[usize] { self.joints.actuators() }
///     fn control_dim(&self) -> usize { 0 }
///     fn set_goal(&mut self, _: &MjSim, _: &[f64]) -> Result<()> { Ok(()) }
///     fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
///         for ((c, j), q0) in ctrl.iter_mut().zip(&self.joints).zip(&self.posture) {
///             *c = self.kp * (q0 - sim.qpos()[j.qpos]);
///         }
///         Ok(())
///     }
///     fn reset(&mut self, _: &MjSim) -> Result<()> { Ok(()) }
/// }
///
/// impl ControllerSettings for Hold {
///     const TYPES: &'static [&'static str] = &["HOLD"];
///     const PARTS: &'static [&'static str] = &["right"];
///     fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
///         let joints = part.joint_set(sim)?;
///         let posture = joints.iter().map(|j| sim.qpos()[j.qpos]).collect();
///         Ok(Box::new(HoldController { joints, posture, kp: self.kp }))
///     }
/// }
///
/// let mut registry = Registry::robosuite();
/// registry.register::<Hold>()?;
/// let text = r#"{"type": "HOLD", "kp": 150, "joints": ["joint1", "joint2"]}"#;
/// let config = ControllerConfig::from_json_str_with(text, "hold.json", &registry)?;
/// assert_eq!(config.parts[0].settings::<Hold>(), Some(&Hold { kp: 150.0 }));
/// let sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// let control = config.build_loop(&sim, Some(20.0))?;
/// assert_eq!(control.action_dim(), 0);
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub trait ControllerSettings:
    Serialize + DeserializeOwned + Clone + Debug + PartialEq + Send + Sync + 'static
{
    /// robosuite's type names that select these settings, e.g.
    /// `["OSC_POSE", "OSC_POSITION"]`.
    const TYPES: &'static [&'static str];
    /// The body parts these settings may drive, e.g. [`JOINT_PARTS`].
    const PARTS: &'static [&'static str];

    /// The settings as read for `type_name` (one of [`TYPES`](Self::TYPES)):
    /// where one settings struct serves several types, the type can set a
    /// field of it. Default: unchanged.
    fn for_type(self, type_name: &str) -> Self {
        let _ = type_name;
        self
    }

    /// What robosuite's robot class (`robot`, of the model the part is
    /// built for) decides about these settings, applied just before
    /// [`build`](Self::build): robosuite's `WheeledRobot`, say, runs its
    /// controllers differently from `FixedBaseRobot`. Default: nothing.
    fn for_robot(&mut self, robot: &RobotClass) {
        let _ = robot;
    }

    /// Builds the controller of `part` (its name, type and wiring: see
    /// [`PartConfig::joint_set`]) for `sim`'s model. The part's name is
    /// added to an error by the caller.
    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>>;
}

/// robosuite's robot class of a model, as far as it changes a part's
/// settings ([`ControllerSettings::for_robot`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct RobotClass {
    /// A `WheeledRobot`: the model has robosuite's mobile base
    /// (`mobilebase<N>_` actuators). Otherwise a `FixedBaseRobot` or a
    /// `LeggedRobot`.
    pub wheeled: bool,
}

impl RobotClass {
    /// The class of `sim`'s model, by robosuite's naming.
    pub fn of(sim: &MjSim) -> RobotClass {
        RobotClass {
            wheeled: !super::naming::part_actuators(sim, "base").is_empty(),
        }
    }
}

/// Settings of any registered type, as a [`PartConfig`] holds them.
pub(crate) trait AnySettings: Debug + Send + Sync {
    fn for_robot(&mut self, robot: &RobotClass);
    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>>;
    fn to_json(&self) -> Map<String, Value>;
    fn clone_box(&self) -> Box<dyn AnySettings>;
    fn eq_dyn(&self, other: &dyn AnySettings) -> bool;
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<S: ControllerSettings> AnySettings for S {
    fn for_robot(&mut self, robot: &RobotClass) {
        ControllerSettings::for_robot(self, robot)
    }
    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        ControllerSettings::build(self, sim, part)
    }
    fn to_json(&self) -> Map<String, Value> {
        json_object(self)
    }
    fn clone_box(&self) -> Box<dyn AnySettings> {
        Box::new(self.clone())
    }
    fn eq_dyn(&self, other: &dyn AnySettings) -> bool {
        other.as_any().downcast_ref::<S>() == Some(self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

impl Clone for Box<dyn AnySettings> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Reads one type's settings from a part's object, for a type name.
type ReadSettings = fn(&At, &Map<String, Value>, &str) -> Result<Box<dyn AnySettings>>;

/// One registered type.
struct Entry {
    types: &'static [&'static str],
    parts: &'static [&'static str],
    fields: &'static [&'static str],
    read: ReadSettings,
    /// A built-in type: its keys in other types' parts must be well-formed.
    built_in: bool,
}

fn read_entry<S: ControllerSettings>(
    at: &At,
    object: &Map<String, Value>,
    type_name: &str,
) -> Result<Box<dyn AnySettings>> {
    let settings: S = at.read_settings(object)?;
    Ok(Box::new(settings.for_type(type_name)))
}

/// The controller types configs can name, and the parts each may drive;
/// and the composite types.
pub struct Registry {
    entries: Vec<Entry>,
    composites: Vec<CompositeEntry>,
}

/// Why robosuite's mink-based composite is refused.
const MINK_REFUSED: &str = "robosuite's mink-based whole-body IK (a QP over mink's tasks) is \
     not supported; use \"WHOLE_BODY_IK\" (robosuite's damped least-squares IKSolver) with \
     composite_controller_specific_configs ref_name, actuation_part_names, \
     nullspace_joint_weights, as robosuite's default_gr1.json, or BASIC";

impl Registry {
    /// robosuite's part controllers, as this crate implements them.
    pub fn robosuite() -> Registry {
        let mut registry = Registry::empty();
        // One line per controller type (a unit test checks that no (part,
        // type) pair is declared twice).
        registry.add::<JointVelocityConfig>(true);
        registry.add::<MobileBaseConfig>(true);
        registry.add::<JointPositionConfig>(true);
        registry.add::<JointTorqueConfig>(true);
        registry.add::<OscConfig>(true);
        registry.add::<GripConfig>(true);
        // One line per composite type.
        registry.add_composite(CompositeEntry::of::<BasicSettings>());
        registry.add_composite(CompositeEntry::of::<HybridMobileBaseSettings>());
        registry.add_composite(CompositeEntry::of::<WholeBodyIkConfig>());
        registry.add_composite(CompositeEntry {
            name: "WHOLE_BODY_MINK_IK",
            read: None,
            refused: MINK_REFUSED,
        });
        registry
    }

    /// A registry of no types.
    pub fn empty() -> Registry {
        Registry {
            entries: Vec::new(),
            composites: Vec::new(),
        }
    }

    /// Adds a composite type (robosuite's `register_composite_controller`).
    /// Errors: [`Error::Config`] when its type name is registered already
    /// (the registry is unchanged).
    pub fn register_composite<S: CompositeSettings>(&mut self) -> Result<()> {
        if self.composites.iter().any(|c| c.name == S::TYPE) {
            return Err(Error::Config {
                field: "type".to_owned(),
                reason: format!("composite type {:?} is registered already", S::TYPE),
            });
        }
        self.add_composite(CompositeEntry::of::<S>());
        Ok(())
    }

    fn add_composite(&mut self, entry: CompositeEntry) {
        self.composites.push(entry);
    }

    /// The composite types configs can name.
    pub fn composite_types(&self) -> Vec<&'static str> {
        (self.composites.iter())
            .filter(|c| c.read.is_some())
            .map(|c| c.name)
            .collect()
    }

    /// Reads composite `ty`'s settings from its
    /// `composite_controller_specific_configs` (at `specific`); an unknown
    /// or refused type is an error at `at` that lists the types there are.
    pub(crate) fn read_composite(
        &self,
        at: &At,
        specific: &At,
        ty: &str,
        settings: Option<&Map<String, Value>>,
    ) -> Result<Composite> {
        let entry = self.composites.iter().find(|c| c.name == ty);
        match entry.and_then(|e| e.read.map(|read| (e, read))) {
            Some((_, read)) => read(specific, settings),
            None => {
                let types = self.composite_types().join(", ");
                let why = match entry {
                    Some(e) => e.refused.to_owned(),
                    None => "it is not a registered composite type".to_owned(),
                };
                Err(at.error(format!(
                    "composite type {ty:?} is not supported: {why}; the composite types are: {types}"
                )))
            }
        }
    }

    /// Adds a controller type. Errors: [`Error::Config`] when a (part, type)
    /// pair it declares is registered already (the registry is unchanged).
    pub fn register<S: ControllerSettings>(&mut self) -> Result<()> {
        for part in S::PARTS {
            for ty in S::TYPES {
                if self.find(part, ty).is_some() {
                    return Err(Error::Config {
                        field: "type".to_owned(),
                        reason: format!("{ty:?} on part {part:?} is registered already"),
                    });
                }
            }
        }
        self.add::<S>(false);
        Ok(())
    }

    fn add<S: ControllerSettings>(&mut self, built_in: bool) {
        self.entries.push(Entry {
            types: S::TYPES,
            parts: S::PARTS,
            fields: fields_of::<S>(),
            read: read_entry::<S>,
            built_in,
        });
    }

    fn find(&self, part: &str, ty: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.parts.contains(&part) && e.types.contains(&ty))
    }

    /// The part a lone part config of type `ty` is for: `right` if it
    /// takes the type, else the first part that does.
    pub(crate) fn part_for(&self, ty: &str) -> Option<&'static str> {
        let parts = self.parts();
        let takes = |part: &&'static str| self.find(part, ty).is_some();
        parts
            .iter()
            .find(|p| **p == "right" && takes(p))
            .or_else(|| parts.iter().find(|p| takes(p)))
            .copied()
    }

    /// Whether any type may drive `part`.
    pub(crate) fn knows_part(&self, part: &str) -> bool {
        self.entries.iter().any(|e| e.parts.contains(&part))
    }

    /// Every part some type may drive, in registration order.
    pub(crate) fn parts(&self) -> Vec<&'static str> {
        let mut parts = Vec::new();
        for part in self.entries.iter().flat_map(|e| e.parts) {
            if !parts.contains(part) {
                parts.push(*part);
            }
        }
        parts
    }

    /// The settings keys of types other than the one of (`part`, `ty`):
    /// robosuite's vocabulary, ignored in that part as robosuite ignores
    /// them.
    pub(crate) fn other_fields(&self, part: &str, ty: &str) -> Vec<&'static str> {
        let ours = self.find(part, ty).map_or(&[][..], |e| e.fields);
        self.entries
            .iter()
            .flat_map(|e| e.fields.iter().copied())
            .filter(|f| !ours.contains(f))
            .collect()
    }

    /// The settings keys of (`part`, `ty`).
    pub(crate) fn fields(&self, part: &str, ty: &str) -> &'static [&'static str] {
        self.find(part, ty).map_or(&[], |e| e.fields)
    }

    /// Reads, and drops, the settings of every other built-in type from
    /// `object`: robosuite's vocabulary is ignored in a part of another
    /// type, but a misspelt value in it is not hidden.
    pub(crate) fn check_others(
        &self,
        at: &At,
        part: &str,
        ty: &str,
        object: &Map<String, Value>,
    ) -> Result<()> {
        for e in &self.entries {
            let ours = e.parts.contains(&part) && e.types.contains(&ty);
            if e.built_in && !ours {
                (e.read)(at, object, e.types[0])?;
            }
        }
        Ok(())
    }

    /// Reads the settings of (`part`, `ty`) from `object`; `None` when no
    /// type is registered for the pair.
    pub(crate) fn read(
        &self,
        at: &At,
        part: &str,
        ty: &str,
        object: &Map<String, Value>,
    ) -> Option<Result<Box<dyn AnySettings>>> {
        self.find(part, ty).map(|e| (e.read)(at, object, ty))
    }

    /// What is supported, as errors list it: `right/left/torso/head:
    /// JOINT_VELOCITY, ...; base: ...`.
    pub fn supported(&self) -> String {
        // Parts that take the same types share one entry of the list.
        let mut groups: Vec<(Vec<&str>, Vec<&str>)> = Vec::new();
        for part in self.parts() {
            let types: Vec<&str> = self
                .entries
                .iter()
                .filter(|e| e.parts.contains(&part))
                .flat_map(|e| e.types.iter().copied())
                .collect();
            match groups.iter_mut().find(|(t, _)| *t == types) {
                Some((_, parts)) => parts.push(part),
                None => groups.push((types, vec![part])),
            }
        }
        groups
            .iter()
            .map(|(types, parts)| format!("{}: {}", parts.join("/"), types.join(" or ")))
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// Every settings key of every type, with duplicates.
    #[cfg(test)]
    pub(crate) fn all_fields(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.entries.iter().flat_map(|e| e.fields.iter().copied())
    }

    /// Every registered (part, type) pair.
    #[cfg(test)]
    pub(crate) fn pairs(&self) -> Vec<(&'static str, &'static str)> {
        self.entries
            .iter()
            .flat_map(|e| {
                e.parts
                    .iter()
                    .flat_map(|p| e.types.iter().map(|t| (*p, *t)))
            })
            .collect()
    }
}

impl Default for Registry {
    fn default() -> Self {
        Registry::robosuite()
    }
}
