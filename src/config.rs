//! robosuite-format controller configs (JSON) -> validated typed configs,
//! and the factory that builds the controllers for a model.
//!
//! Two file shapes are read:
//! - a **part** config, robosuite's `controllers/config/default/parts/*.json`:
//!   `{"type": "JOINT_VELOCITY", "kp": 3.0, ...}` (taken as part `right`, or
//!   `base` for `JOINT_VELOCITY_LEGACY`);
//! - a **composite** config: `{"type": "BASIC", "body_parts": {"right":
//!   {...}, "base": {...}}}`, with robosuite's `"arms": {"right": ..,
//!   "left": ..}` grouping accepted too.
//!
//! Additions robosuite takes from its robot models instead: each part names
//! what it drives, `"joints": [..]` or `"actuators": [..]`; a base may name
//! its `"center_site"` (default `naming_prefix + "center"`); a top-level
//! `"body_part_ordering": [..]` sets the action layout (default: file order).
//!
//! Keys robosuite itself ignores for a part (gains of other controller types,
//! IK settings, ...) are accepted; any other key is an error that names it,
//! the file and the valid keys, with a suggestion for a likely misspelling.

use std::path::Path;

use serde_json::{Map, Value};

use crate::control_loop::ControlLoop;
use crate::controllers::{
    BaseFrame, Controller, ImpedanceMode, Interpolation, JointSet, JointVelocityConfig,
    JointVelocityController, MobileBaseConfig, MobileBaseJointVelocityController, ScalarOrList,
    VelocityLimits,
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
/// Keys every part reads.
const COMMON_KEYS: &[&str] = &[
    "type",
    "input_max",
    "input_min",
    "output_max",
    "output_min",
    "kp",
    "policy_freq",
    "interpolation",
    "ramp_ratio",
    "joints",
    "actuators",
];
/// Keys of the arm-style joint velocity controller (robosuite's base
/// controllers ignore them).
const JOINT_KEYS: &[&str] = &["velocity_limits", "use_torque_compensation"];
/// Keys of the base controllers (robosuite's JointVelocityController ignores
/// all but the two of this crate's own).
const BASE_KEYS: &[&str] = &[
    "damping_ratio",
    "impedance_mode",
    "kp_limits",
    "damping_ratio_limits",
    "qpos_limits",
];
/// This crate's own base-only keys: an error on other parts.
const BASE_ONLY_KEYS: &[&str] = &["naming_prefix", "center_site"];
/// Top-level composite keys; robosuite's others are ignored.
const COMPOSITE_KEYS: &[&str] = &["type", "body_parts", "body_part_ordering"];
const COMPOSITE_IGNORED: &[&str] = &["composite_controller_specific_configs"];
/// Composite types whose body parts this crate can run.
const COMPOSITE_TYPES: &[&str] = &["BASIC", "HYBRID_MOBILE_BASE"];

/// What a part drives: joints or actuators (the other is derived through the
/// actuators' joint transmissions).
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
    /// `JOINT_VELOCITY` or `JOINT_VELOCITY_LEGACY` on the base:
    /// `MobileBaseJointVelocityController` (the config's `frame`).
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

/// One body part: robosuite's part name, what it drives, its controller.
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

    fn number(&self, v: &Value) -> Result<f64> {
        match v.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(self.error(format!("expected a number, got {}", describe(v)))),
        }
    }

    fn scalar_or_list(&self, v: &Value) -> Result<ScalarOrList> {
        match v {
            Value::Array(items) => Ok(ScalarOrList::List(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, x)| self.child(&format!("[{i}]")).number(x))
                    .collect::<Result<_>>()?,
            )),
            Value::Number(_) => Ok(ScalarOrList::Scalar(self.number(v)?)),
            other => Err(self.error(format!(
                "expected a number or a list of numbers, got {}",
                describe(other)
            ))),
        }
    }

    /// `[min, max]`, each a number or a list.
    fn pair(&self, v: &Value) -> Result<(ScalarOrList, ScalarOrList)> {
        match v.as_array().map(Vec::as_slice) {
            Some([lo, hi]) => Ok((
                self.child("[0]").scalar_or_list(lo)?,
                self.child("[1]").scalar_or_list(hi)?,
            )),
            _ => Err(self.error(format!("expected [min, max], got {}", describe(v)))),
        }
    }

    fn names(&self, v: &Value) -> Result<Vec<String>> {
        let items = v
            .as_array()
            .ok_or_else(|| self.error(format!("expected a list of names, got {}", describe(v))))?;
        let names: Vec<String> = items
            .iter()
            .map(|x| {
                x.as_str()
                    .map(str::to_owned)
                    .ok_or_else(|| self.error(format!("expected a name, got {}", describe(x))))
            })
            .collect::<Result<_>>()?;
        if names.is_empty() {
            return Err(self.error("the list is empty"));
        }
        Ok(names)
    }

    fn string<'v>(&self, v: &'v Value) -> Result<&'v str> {
        v.as_str()
            .ok_or_else(|| self.error(format!("expected a string, got {}", describe(v))))
    }

    fn object<'v>(&self, v: &'v Value) -> Result<&'v Map<String, Value>> {
        v.as_object()
            .ok_or_else(|| self.error(format!("expected an object, got {}", describe(v))))
    }
}

fn describe(v: &Value) -> String {
    match v {
        Value::Null => "null".to_owned(),
        Value::Bool(b) => format!("the boolean {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string {s:?}"),
        Value::Array(_) => "a list".to_owned(),
        Value::Object(_) => "an object".to_owned(),
    }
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
    ignored: &[&str],
    what: &str,
) -> Result<()> {
    for key in object.keys() {
        if ours.contains(&key.as_str()) || ignored.contains(&key.as_str()) {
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

fn parse_interpolation(at: &At, v: &Value) -> Result<Option<Interpolation>> {
    match v {
        Value::Null => Ok(None),
        Value::String(s) if s == "null" => Ok(None),
        Value::String(s) if s == "linear" => Ok(Some(Interpolation::Linear)),
        other => Err(at.error(format!(
            "{} is not an interpolation; use \"linear\", null or \"null\"",
            describe(other)
        ))),
    }
}

fn parse_part(at: &At, name: &str, value: &Value) -> Result<PartConfig> {
    let object = at.object(value)?;
    let ty = match object.get("type") {
        Some(t) => at.child("type").string(t)?,
        None => return Err(at.error(format!("the part has no \"type\"; supported: {SUPPORTED}"))),
    };
    let is_base = name == "base";
    let kind = match (name, ty) {
        ("base", "JOINT_VELOCITY") => "base",
        ("base", "JOINT_VELOCITY_LEGACY") => "legacy",
        (part, "JOINT_VELOCITY") if JOINT_PARTS.contains(&part) => "joint",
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
    let ours: Vec<&str> = if is_base {
        [COMMON_KEYS, BASE_KEYS, BASE_ONLY_KEYS].concat()
    } else {
        [COMMON_KEYS, JOINT_KEYS].concat()
    };
    for key in BASE_ONLY_KEYS {
        if !is_base && object.contains_key(*key) {
            return Err(at.child(key).error("applies to the base only"));
        }
    }
    // robosuite's vocabulary, including the other controller's keys.
    let ignored: Vec<&str> = [ROBOSUITE_IGNORED, JOINT_KEYS, BASE_KEYS].concat();
    check_keys(at, object, &ours, &ignored, &format!("a {ty} part"))?;

    let drives = match (object.get("joints"), object.get("actuators")) {
        (Some(_), Some(_)) => return Err(at.error("give \"joints\" or \"actuators\", not both")),
        (Some(j), None) => Some(Drives::Joints(at.child("joints").names(j)?)),
        (None, Some(a)) => Some(Drives::Actuators(at.child("actuators").names(a)?)),
        (None, None) => None,
    };
    let get = |key: &str| object.get(key).filter(|v| !v.is_null());
    let sol = |key: &str, default: ScalarOrList| -> Result<ScalarOrList> {
        get(key).map_or(Ok(default), |v| at.child(key).scalar_or_list(v))
    };
    let num = |key: &str, default: f64| -> Result<f64> {
        get(key).map_or(Ok(default), |v| at.child(key).number(v))
    };
    let interpolation = match object.get("interpolation") {
        Some(v) => parse_interpolation(&at.child("interpolation"), v)?,
        None => None,
    };

    let controller = if kind == "joint" {
        let d = JointVelocityConfig::default();
        let velocity_limits = match get("velocity_limits") {
            None => None,
            Some(v) => {
                let (min, max) = at.child("velocity_limits").pair(v)?;
                Some(VelocityLimits { min, max })
            }
        };
        let use_torque_compensation = match get("use_torque_compensation") {
            None => d.use_torque_compensation,
            Some(v) => v.as_bool().ok_or_else(|| {
                at.child("use_torque_compensation")
                    .error(format!("expected true or false, got {}", describe(v)))
            })?,
        };
        ControllerKind::JointVelocity(JointVelocityConfig {
            input_max: sol("input_max", d.input_max)?,
            input_min: sol("input_min", d.input_min)?,
            output_max: sol("output_max", d.output_max)?,
            output_min: sol("output_min", d.output_min)?,
            kp: sol("kp", d.kp)?,
            policy_freq: num("policy_freq", d.policy_freq)?,
            velocity_limits,
            interpolation,
            ramp_ratio: num("ramp_ratio", d.ramp_ratio)?,
            use_torque_compensation,
        })
    } else {
        // The base never gets an interpolator (robosuite's factory); the
        // setting is validated above and otherwise ignored.
        let d = MobileBaseConfig::default();
        let impedance_mode = match get("impedance_mode") {
            None => d.impedance_mode,
            Some(v) => at
                .child("impedance_mode")
                .string(v)?
                .parse::<ImpedanceMode>()
                .map_err(|e| match e {
                    Error::Config { reason, .. } => at.child("impedance_mode").error(reason),
                    other => other,
                })?,
        };
        let pair_or = |key: &str,
                       default: (ScalarOrList, ScalarOrList)|
         -> Result<(ScalarOrList, ScalarOrList)> {
            get(key).map_or(Ok(default), |v| at.child(key).pair(v))
        };
        let string_or = |key: &str| -> Result<Option<String>> {
            get(key)
                .map(|v| at.child(key).string(v).map(str::to_owned))
                .transpose()
        };
        let config = MobileBaseConfig {
            input_max: sol("input_max", d.input_max)?,
            input_min: sol("input_min", d.input_min)?,
            output_max: sol("output_max", d.output_max)?,
            output_min: sol("output_min", d.output_min)?,
            kp: sol("kp", d.kp)?,
            damping_ratio: sol("damping_ratio", d.damping_ratio)?,
            impedance_mode,
            kp_limits: pair_or("kp_limits", d.kp_limits)?,
            damping_ratio_limits: pair_or("damping_ratio_limits", d.damping_ratio_limits)?,
            policy_freq: num("policy_freq", d.policy_freq)?,
            qpos_limits: get("qpos_limits")
                .map(|v| at.child("qpos_limits").pair(v))
                .transpose()?,
            naming_prefix: string_or("naming_prefix")?.unwrap_or_default(),
            center_site: string_or("center_site")?,
            frame: if kind == "legacy" {
                BaseFrame::Legacy
            } else {
                BaseFrame::Standard
            },
        };
        ControllerKind::MobileBase(config)
    };
    Ok(PartConfig {
        name: name.to_owned(),
        drives,
        controller,
    })
}

impl ControllerConfig {
    /// Reads a part or composite config file.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::Config {
            field: origin.clone(),
            reason: format!("cannot read the file: {e}"),
        })?;
        Self::from_json_str(&text, &origin)
    }

    /// Parses a part or composite config; `origin` names it in errors.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Self> {
        let root: Value = serde_json::from_str(text).map_err(|e| Error::Config {
            field: origin.to_owned(),
            reason: format!("not valid JSON: {e}"),
        })?;
        let at = At {
            origin,
            path: String::new(),
        };
        let object = at.object(&root)?;
        if !object.contains_key("body_parts") {
            // A lone part config, as robosuite's parts/*.json.
            let name = match object.get("type").and_then(Value::as_str) {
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
            COMPOSITE_KEYS,
            COMPOSITE_IGNORED,
            "a composite config",
        )?;
        if let Some(t) = object.get("type") {
            let t = at.child("type").string(t)?;
            if !COMPOSITE_TYPES.contains(&t) {
                return Err(at.child("type").error(format!(
                    "composite type {t:?} is not supported; use one of: {}",
                    COMPOSITE_TYPES.join(", ")
                )));
            }
        }
        let body = at.child("body_parts");
        let mut parts = Vec::new();
        for (name, value) in body.object(&object["body_parts"])? {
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
        if let Some(order) = object.get("body_part_ordering") {
            let at = at.child("body_part_ordering");
            let order = at.names(order)?;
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
        let mut body = Map::new();
        for part in &self.parts {
            body.insert(part.name.clone(), part_json(part));
        }
        let order: Vec<Value> = self
            .parts
            .iter()
            .map(|p| Value::from(p.name.clone()))
            .collect();
        let mut root = Map::new();
        root.insert("type".into(), "BASIC".into());
        root.insert("body_parts".into(), Value::Object(body));
        root.insert("body_part_ordering".into(), Value::Array(order));
        Value::Object(root)
    }

    /// The part called `name`.
    pub fn part(&self, name: &str) -> Option<&PartConfig> {
        self.parts.iter().find(|p| p.name == name)
    }

    /// The factory: builds each part's controller for `sim`'s model, in
    /// action order.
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
            None => {
                return Err(Error::Config {
                    field: "joints".to_owned(),
                    reason: "name the MJCF elements it drives with \"joints\": [..] or \"actuators\": [..]"
                        .to_owned(),
                })
            }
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

fn sol_json(v: &ScalarOrList) -> Value {
    match v {
        ScalarOrList::Scalar(x) => Value::from(*x),
        ScalarOrList::List(xs) => Value::from(xs.clone()),
    }
}

fn pair_json((lo, hi): &(ScalarOrList, ScalarOrList)) -> Value {
    Value::Array(vec![sol_json(lo), sol_json(hi)])
}

fn part_json(part: &PartConfig) -> Value {
    let mut m = Map::new();
    m.insert("type".into(), part.controller.type_name().into());
    match &part.drives {
        Some(Drives::Joints(j)) => {
            m.insert("joints".into(), Value::from(j.clone()));
        }
        Some(Drives::Actuators(a)) => {
            m.insert("actuators".into(), Value::from(a.clone()));
        }
        None => {}
    }
    let mut put = |k: &str, v: Value| {
        m.insert(k.to_owned(), v);
    };
    match &part.controller {
        ControllerKind::JointVelocity(c) => {
            put("input_max", sol_json(&c.input_max));
            put("input_min", sol_json(&c.input_min));
            put("output_max", sol_json(&c.output_max));
            put("output_min", sol_json(&c.output_min));
            put("kp", sol_json(&c.kp));
            put("policy_freq", c.policy_freq.into());
            put(
                "velocity_limits",
                c.velocity_limits
                    .as_ref()
                    .map_or(Value::Null, |l| pair_json(&(l.min.clone(), l.max.clone()))),
            );
            put(
                "interpolation",
                match c.interpolation {
                    Some(Interpolation::Linear) => "linear".into(),
                    None => Value::Null,
                },
            );
            put("ramp_ratio", c.ramp_ratio.into());
            put("use_torque_compensation", c.use_torque_compensation.into());
        }
        ControllerKind::MobileBase(c) => {
            put("input_max", sol_json(&c.input_max));
            put("input_min", sol_json(&c.input_min));
            put("output_max", sol_json(&c.output_max));
            put("output_min", sol_json(&c.output_min));
            put("kp", sol_json(&c.kp));
            put("damping_ratio", sol_json(&c.damping_ratio));
            put("impedance_mode", c.impedance_mode.as_str().into());
            put("kp_limits", pair_json(&c.kp_limits));
            put("damping_ratio_limits", pair_json(&c.damping_ratio_limits));
            put("policy_freq", c.policy_freq.into());
            put(
                "qpos_limits",
                c.qpos_limits.as_ref().map_or(Value::Null, pair_json),
            );
            put("naming_prefix", c.naming_prefix.clone().into());
            if let Some(site) = &c.center_site {
                put("center_site", site.clone().into());
            }
        }
    }
    Value::Object(m)
}
