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
//! A part's settings are the fields of its typed config, read by serde:
//! [`JointVelocityConfig`] for `JOINT_VELOCITY` on right/left/torso/head,
//! [`MobileBaseConfig`] for `JOINT_VELOCITY` (standard frame) or
//! `JOINT_VELOCITY_LEGACY` (Legacy frame) on the base. A missing key, or
//! `null`, takes the default.
//!
//! Additions robosuite takes from its robot models instead: each part names
//! what it drives, `"joints": [..]` or `"actuators": [..]`; a base may name
//! its `"center_site"` (default `naming_prefix + "center"`); a top-level
//! `"body_part_ordering": [..]` sets the action layout (default: file order).
//!
//! Keys robosuite itself ignores for a part (gains of other controller types,
//! IK settings, the other kind's settings, ...) are accepted; the other
//! kind's settings must still be well-formed. Any other key is an error that
//! names it, the file and the valid keys, with a suggestion for a likely
//! misspelling; so is a key given twice in one object.
//!
//! Reading checks the document's shape and types; the values (a negative
//! `kp`, `input_min > input_max`, list lengths against the joints) are
//! checked by the controllers' constructors, which
//! [`ControllerConfig::build`] runs, and which check configs built in code
//! alike.

use std::cell::Cell;
use std::path::Path;

use serde::de::{self, DeserializeOwned, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::control_loop::ControlLoop;
use crate::controllers::{
    BaseFrame, Controller, JointSet, JointVelocityConfig, JointVelocityController,
    MobileBaseConfig, MobileBaseJointVelocityController,
};
use crate::error::{Error, Result};
use crate::sim::MjSim;

/// The part names an arm-style `JOINT_VELOCITY` controller can take.
pub const JOINT_PARTS: [&str; 4] = ["right", "left", "torso", "head"];
/// The supported (part, type) pairs, as listed in errors.
pub const SUPPORTED: &str =
    "right/left/torso/head: JOINT_VELOCITY; base: JOINT_VELOCITY or JOINT_VELOCITY_LEGACY";

/// Keys of robosuite's controller vocabulary that this crate's controllers
/// do not use; robosuite's controllers ignore them too (`**kwargs`).
const ROBOSUITE_IGNORED: &[&str] = &[
    "kd",
    "kv",
    "input_type",
    "input_ref_frame",
    "position_limits",
    "orientation_limits",
    "uncouple_pos_ori",
    "use_action_scaling",
    "ref_name",
    "max_dq",
    "torque_limits",
    "verbose",
    "lite_physics",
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
/// robosuite's top-level composite keys that this crate ignores.
const COMPOSITE_IGNORED: &[&str] = &["composite_controller_specific_configs"];
/// Composite types whose body parts this crate can run.
const COMPOSITE_TYPES: &[&str] = &["BASIC", "HYBRID_MOBILE_BASE"];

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

/// The controller of one part, with its typed configuration.
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerKind {
    /// `JOINT_VELOCITY` on right/left/torso/head: robosuite's
    /// `JointVelocityController`.
    JointVelocity(JointVelocityConfig),
    /// `JOINT_VELOCITY` or `JOINT_VELOCITY_LEGACY` on the base: robosuite's
    /// `MobileBaseJointVelocityController` (the config's `frame` tells
    /// which).
    MobileBase(MobileBaseConfig),
}

impl ControllerKind {
    /// robosuite's type name.
    pub fn type_name(&self) -> &'static str {
        match self {
            ControllerKind::JointVelocity(_) => "JOINT_VELOCITY",
            ControllerKind::MobileBase(c) => c.frame.type_name(),
        }
    }
}

/// One body part: robosuite's part name, what it drives, its controller (an
/// entry of robosuite's `body_parts`).
#[derive(Debug, Clone, PartialEq)]
pub struct PartConfig {
    /// `right`, `left`, `torso`, `head` or `base`.
    pub name: String,
    /// The joints or actuators; required to build, optional to parse
    /// (robosuite's own files do not have them).
    pub drives: Option<Drives>,
    /// The controller and its settings.
    pub controller: ControllerKind,
}

/// A whole controller configuration: the parts, in action order (robosuite's
/// composite controller config).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    /// The parts in the order their actions are concatenated.
    pub parts: Vec<PartConfig>,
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
struct Composite {
    /// robosuite's composite controller type.
    #[serde(rename = "type")]
    ty: Option<String>,
    body_parts: Map<String, Value>,
    body_part_ordering: Option<Vec<String>>,
}

/// The keys a derived `Deserialize` struct reads (serde's `FIELDS`), asked
/// of the derive itself so that no hand-kept list repeats them.
fn fields_of<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> de::Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields taken"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
            bytes byte_buf option unit unit_struct newtype_struct seq tuple
            tuple_struct map enum identifier ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    // The probe always fails, once it has the fields.
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

/// Where in which file a value sits, for error messages.
struct At<'a> {
    origin: &'a str,
    path: String,
}

impl At<'_> {
    fn child(&self, key: &str) -> At<'_> {
        At {
            origin: self.origin,
            path: if self.path.is_empty() {
                key.to_owned()
            } else {
                format!("{}.{key}", self.path)
            },
        }
    }

    /// An [`Error::Config`] about the value here.
    fn error(&self, reason: impl Into<String>) -> Error {
        let field = if self.path.is_empty() {
            self.origin.to_owned()
        } else {
            format!("{}: {}", self.origin, self.path)
        };
        Error::Config {
            field,
            reason: reason.into(),
        }
    }

    /// The place `inner`, a path below this one (as serde_path_to_error
    /// tracks it).
    fn below(&self, inner: &serde_path_to_error::Path) -> At<'_> {
        use serde_path_to_error::Segment;
        let mut path = self.path.clone();
        for segment in inner {
            match segment {
                Segment::Seq { index } => path.push_str(&format!("[{index}]")),
                Segment::Map { key } | Segment::Enum { variant: key } => {
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(key);
                }
                // A key that could not be read: the path stays at its
                // object (serde_json's message has the line and column).
                Segment::Unknown => {}
            }
        }
        At {
            origin: self.origin,
            path,
        }
    }

    /// An [`Error::Json`] about the value here (`.`: the whole document).
    fn json(&self, source: serde_json::Error) -> Error {
        Error::Json {
            origin: self.origin.to_owned(),
            path: if self.path.is_empty() {
                ".".to_owned()
            } else {
                self.path.clone()
            },
            source,
        }
    }

    /// The value here as a `T`; a type error is an [`Error::Json`] with the
    /// path.
    fn read<'v, T: Deserialize<'v>>(&self, value: &'v Value) -> Result<T> {
        serde_path_to_error::deserialize(value).map_err(|e| {
            let at = self.below(e.path());
            at.json(e.into_inner())
        })
    }

    /// The value here as an object; anything else is an [`Error::Json`].
    fn object<'v>(&self, value: &'v Value) -> Result<&'v Map<String, Value>> {
        let unexpected = match value {
            Value::Object(object) => return Ok(object),
            Value::Null => de::Unexpected::Unit,
            Value::Bool(b) => de::Unexpected::Bool(*b),
            Value::Number(n) => match (n.as_u64(), n.as_i64()) {
                (Some(u), _) => de::Unexpected::Unsigned(u),
                (None, Some(i)) => de::Unexpected::Signed(i),
                (None, None) => de::Unexpected::Float(n.as_f64().unwrap_or(f64::NAN)),
            },
            Value::String(s) => de::Unexpected::Str(s),
            Value::Array(_) => de::Unexpected::Seq,
        };
        Err(self.json(de::Error::invalid_type(unexpected, &"an object")))
    }

    /// The settings of a `T` among `object`'s entries (`null` ones left out:
    /// they mean the default).
    fn read_settings<T: DeserializeOwned>(&self, object: &Map<String, Value>) -> Result<T> {
        let fields = fields_of::<T>();
        let settings: Map<String, Value> = object
            .iter()
            .filter(|(key, value)| fields.contains(&key.as_str()) && !value.is_null())
            .map(|(key, value)| (key.clone(), value.clone()))
            .collect();
        self.read(&Value::Object(settings))
    }

    /// A list of names that must not be empty.
    fn names(&self, names: Option<Vec<String>>) -> Result<Option<Vec<String>>> {
        match names {
            Some(names) if names.is_empty() => Err(self.error("the list is empty")),
            names => Ok(names),
        }
    }
}

/// Reads `text` as JSON, refusing a key given twice in one object (serde_json
/// would keep the last one silently).
fn read_document(text: &str, origin: &str) -> Result<Value> {
    /// Builds a [`Value`], noting the first repeated key in `.0`.
    #[derive(Clone, Copy)]
    struct Strict<'a>(&'a Cell<Option<String>>);

    impl<'de> DeserializeSeed<'de> for Strict<'_> {
        type Value = Value;
        fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
            d.deserialize_any(self)
        }
    }

    impl<'de> Visitor<'de> for Strict<'_> {
        type Value = Value;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a JSON value")
        }
        fn visit_unit<E>(self) -> Result<Value, E> {
            Ok(Value::Null)
        }
        fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
            Ok(Value::Bool(v))
        }
        fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
            // JSON numbers are finite, so this is never null.
            Ok(v.into())
        }
        fn visit_str<E>(self, v: &str) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_string<E>(self, v: String) -> Result<Value, E> {
            Ok(v.into())
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
            let mut items = Vec::new();
            while let Some(item) = seq.next_element_seed(self)? {
                items.push(item);
            }
            Ok(Value::Array(items))
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
            let mut object = Map::new();
            while let Some(key) = map.next_key::<String>()? {
                if object.contains_key(&key) {
                    let error = de::Error::custom(format!("duplicate key {key:?}"));
                    self.0.set(Some(key));
                    return Err(error);
                }
                let value = map.next_value_seed(self)?;
                object.insert(key, value);
            }
            Ok(Value::Object(object))
        }
    }

    let duplicate = Cell::new(None);
    let mut track = serde_path_to_error::Track::new();
    let mut json = serde_json::Deserializer::from_str(text);
    let value = Strict(&duplicate)
        .deserialize(serde_path_to_error::Deserializer::new(
            &mut json, &mut track,
        ))
        .and_then(|value| json.end().map(|()| value));
    let at = At {
        origin,
        path: String::new(),
    };
    value.map_err(|e| {
        let path = track.path();
        let at = at.below(&path);
        match duplicate.take() {
            // `path` is that of the object with the key twice.
            Some(key) => at
                .child(&key)
                .error("the key is given twice in this object; give it once"),
            None => at.json(e),
        }
    })
}

/// The closest of `candidates` to `key`, if it is a plausible misspelling.
fn suggestion<'a>(key: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .map(|c| (edit_distance(key, c), c))
        .filter(|&(d, c)| d <= 2.max(c.len() / 4))
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for j in 0..b.len() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != b[j]))
                .min(row[j] + 1)
                .min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// Fails on a key of `object` that is neither in `ours` nor in `ignored`.
fn check_keys(
    at: &At,
    object: &Map<String, Value>,
    ours: &[&str],
    ignored: impl Fn(&str) -> bool,
    what: &str,
) -> Result<()> {
    for key in object.keys() {
        if ours.contains(&key.as_str()) || ignored(key) {
            continue;
        }
        let hint = suggestion(key, ours.iter().copied())
            .map(|s| format!(" (did you mean {s:?}?)"))
            .unwrap_or_default();
        return Err(at.child(key).error(format!(
            "unknown key{hint}; the keys of {what} are: {}",
            ours.join(", ")
        )));
    }
    Ok(())
}

/// The part called `name` in `value`.
fn parse_part(at: &At, name: &str, value: &Value) -> Result<PartConfig> {
    let object = at.object(value)?;
    let head: PartHead = at.read(value)?;
    let Some(ty) = head.ty.as_deref() else {
        return Err(at.error(format!("the part has no \"type\"; supported: {SUPPORTED}")));
    };
    // `None`: the arm-style controller; `Some`: the base, in this frame.
    let base_frame = match (name, ty) {
        ("base", "JOINT_VELOCITY") => Some(BaseFrame::Standard),
        ("base", "JOINT_VELOCITY_LEGACY") => Some(BaseFrame::Legacy),
        (part, "JOINT_VELOCITY") if JOINT_PARTS.contains(&part) => None,
        _ => {
            let part_names = [&JOINT_PARTS[..], &["base"]].concat();
            let reason = if part_names.contains(&name) {
                format!("type {ty:?} is not supported for part {name:?}; supported: {SUPPORTED}")
            } else {
                format!(
                    "unknown part {name:?}; the parts are {}; supported: {SUPPORTED}",
                    part_names.join(", ")
                )
            };
            return Err(at.child("type").error(reason));
        }
    };
    if object.contains_key("gripper") {
        return Err(at.child("gripper").error(
            "grippers (robosuite's GRIP) are not supported; remove the \"gripper\" entry (the action would otherwise lack its dimension)",
        ));
    }
    let (settings, others) = match base_frame {
        None => (
            fields_of::<JointVelocityConfig>(),
            fields_of::<MobileBaseConfig>(),
        ),
        Some(_) => (
            fields_of::<MobileBaseConfig>(),
            fields_of::<JointVelocityConfig>(),
        ),
    };
    if base_frame.is_none() {
        if let Some(key) = BASE_ONLY_KEYS.iter().find(|k| object.contains_key(**k)) {
            return Err(at.child(key).error("applies to the base only"));
        }
    }
    let ours = [fields_of::<PartHead>(), settings].concat();
    // robosuite's vocabulary, including the other controller kind's keys.
    let ignored = |key: &str| ROBOSUITE_IGNORED.contains(&key) || others.contains(&key);
    check_keys(at, object, &ours, ignored, &format!("a {ty} part"))?;

    let drives = match (head.joints, head.actuators) {
        (Some(_), Some(_)) => return Err(at.error("give \"joints\" or \"actuators\", not both")),
        (joints, None) => at.child("joints").names(joints)?.map(Drives::Joints),
        (None, actuators) => at
            .child("actuators")
            .names(actuators)?
            .map(Drives::Actuators),
    };
    let controller = match base_frame {
        None => {
            let c: JointVelocityConfig = at.read_settings(object)?;
            // The base's settings are ignored, once well-formed.
            at.read_settings::<MobileBaseConfig>(object)?;
            ControllerKind::JointVelocity(c)
        }
        Some(frame) => {
            let c: MobileBaseConfig = at.read_settings(object)?;
            // The arm's settings (robosuite's factory gives the base no
            // interpolator) are ignored, once well-formed.
            at.read_settings::<JointVelocityConfig>(object)?;
            ControllerKind::MobileBase(MobileBaseConfig { frame, ..c })
        }
    };
    Ok(PartConfig {
        name: name.to_owned(),
        drives,
        controller,
    })
}

impl ControllerConfig {
    /// Reads a part or composite config file (robosuite's
    /// `load_composite_controller_config` / `load_part_controller_config`).
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            action: "read the config",
            path: path.to_owned(),
            source,
        })?;
        Self::from_json_str(&text, &path.display().to_string())
    }

    /// Parses a part or composite config; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        let root = read_document(text, origin)?;
        let at = At {
            origin,
            path: String::new(),
        };
        let object = at.object(&root)?;
        if !object.contains_key("body_parts") {
            // A lone part config, as robosuite's parts/*.json.
            let head: PartHead = at.read(&root)?;
            let name = match head.ty.as_deref() {
                Some("JOINT_VELOCITY_LEGACY") => "base",
                _ => "right",
            };
            return Ok(ControllerConfig {
                parts: vec![parse_part(&at, name, &root)?],
            });
        }
        check_keys(
            &at,
            object,
            fields_of::<Composite>(),
            |key| COMPOSITE_IGNORED.contains(&key),
            "a composite config",
        )?;
        let body = at.child("body_parts");
        body.object(&object["body_parts"])?;
        let composite: Composite = at.read(&root)?;
        if let Some(t) = &composite.ty {
            if !COMPOSITE_TYPES.contains(&t.as_str()) {
                return Err(at.child("type").error(format!(
                    "composite type {t:?} is not supported; use one of: {}",
                    COMPOSITE_TYPES.join(", ")
                )));
            }
        }
        let mut parts = Vec::new();
        for (name, value) in &composite.body_parts {
            if name == "arms" {
                let arms = body.child("arms");
                for (arm, value) in arms.object(value)? {
                    parts.push(parse_part(&arms.child(arm), arm, value)?);
                }
            } else {
                parts.push(parse_part(&body.child(name), name, value)?);
            }
        }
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
            if !parts.is_empty() {
                let missing: Vec<&str> = parts.iter().map(|p| p.name.as_str()).collect();
                return Err(at.error(format!("does not list {}", missing.join(", "))));
            }
            parts = ordered;
        }
        Ok(ControllerConfig { parts })
    }

    /// The config as a composite JSON document that reads back identically.
    pub fn to_json(&self) -> Value {
        let composite = Composite {
            ty: Some("BASIC".to_owned()),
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
    pub fn build(&self, sim: &MjSim) -> Result<Vec<(String, Box<dyn Controller>)>> {
        self.parts
            .iter()
            .map(|part| Ok((part.name.clone(), build_part(sim, part)?)))
            .collect()
    }

    /// The factory and the control loop, at `control_freq` Hz or, when
    /// `None`, at the parts' common `policy_freq`.
    pub fn build_loop(&self, sim: &MjSim, control_freq: Option<f64>) -> Result<ControlLoop> {
        let mut builder = ControlLoop::builder();
        for (name, controller) in self.build(sim)? {
            builder = builder.boxed_part(name, controller);
        }
        if let Some(hz) = control_freq {
            builder = builder.control_freq(hz);
        }
        builder.build(sim)
    }
}

fn build_part(sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
    let built = || -> Result<Box<dyn Controller>> {
        let joints = match &part.drives {
            None => return Err(Error::Config {
                field: "joints".to_owned(),
                reason:
                    "name the MJCF elements it drives with \"joints\": [..] or \"actuators\": [..]"
                        .to_owned(),
            }),
            Some(Drives::Joints(names)) => JointSet::from_joint_names(sim, names)?,
            Some(Drives::Actuators(names)) => JointSet::from_actuator_names(sim, names)?,
        };
        Ok(match &part.controller {
            ControllerKind::JointVelocity(c) => Box::new(JointVelocityController::with_joints(
                sim,
                joints,
                c.clone(),
            )?),
            ControllerKind::MobileBase(c) => Box::new(
                MobileBaseJointVelocityController::with_joints(sim, joints, c.clone())?,
            ),
        })
    };
    built().map_err(|e| e.in_part(&part.name))
}

/// `value` as a JSON object.
fn json_object<T: Serialize>(value: &T) -> Map<String, Value> {
    // Plain structs of numbers, strings and lists always serialise to an
    // object (a NaN becomes null).
    match serde_json::to_value(value) {
        Ok(Value::Object(object)) => object,
        _ => Map::new(),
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
        ty: Some(part.controller.type_name().to_owned()),
        joints,
        actuators,
    });
    object.extend(match &part.controller {
        ControllerKind::JointVelocity(c) => json_object(c),
        ControllerKind::MobileBase(c) => json_object(c),
    });
    object
}

#[cfg(test)]
mod tests {
    use super::*;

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
        for key in arm.iter().chain(base) {
            assert!(!ROBOSUITE_IGNORED.contains(key), "{key}");
        }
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
