//! The composite types a config can name: robosuite's
//! `REGISTERED_COMPOSITE_CONTROLLERS_DICT` as a registry, one file per
//! type.
//!
//! A composite type declares its robosuite name and its settings (the
//! config's `composite_controller_specific_configs`, read by serde), and
//! builds a [`CompositeController`] for the loop from the parts the config
//! built, which it may reorder ([`CompositeSettings`]).
//! [`Registry::robosuite`](super::Registry::robosuite) registers BASIC,
//! HYBRID_MOBILE_BASE and WHOLE_BODY_IK, one line each; your own is added
//! with [`Registry::register_composite`](super::Registry::register_composite).

mod basic;
mod hybrid_mobile_base;
mod whole_body_ik;

pub use basic::{BasicComposite, BasicSettings};
pub use hybrid_mobile_base::{HybridMobileBaseComposite, HybridMobileBaseSettings};
pub use whole_body_ik::{WholeBodyIkComposite, WholeBodyIkConfig};

use std::any::Any;
use std::fmt::Debug;

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};

use super::json::{check_keys, fields_of, json_object, At};
use super::PartConfig;
use crate::control_loop::CompositeController;
use crate::controllers::Controller;
use crate::error::Result;
use crate::sim::MjSim;

/// One part as the factory built it, handed to
/// [`CompositeSettings::build`]: its config and its controller.
pub struct BuiltPart {
    /// The part's config (name, type, wiring, settings).
    pub config: PartConfig,
    /// Its controller, built for the sim.
    pub controller: Box<dyn Controller>,
}

/// The settings of one composite type (robosuite's
/// `composite_controller_specific_configs`), read by serde (a missing key
/// or `null` takes the default), and how they build the composite.
/// Implement it on your own settings struct and
/// [`register`](super::Registry::register_composite) it to name your
/// composite in a config's `"type"`.
///
/// ```
/// use mjcontrol::config::{BuiltPart, CompositeSettings, ControllerConfig, Registry};
/// use mjcontrol::control_loop::CompositeController;
/// use mjcontrol::{MjSim, Result};
///
/// /// `"type": "MIRROR"`: the right arm's action drives both arms.
/// #[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
/// struct Mirror {}
///
/// struct MirrorComposite { dim: usize }
/// impl CompositeController for MirrorComposite {
///     fn type_name(&self) -> &str { "MIRROR" }
///     fn driven_parts(&self) -> usize { 1 }
///     fn lead_dim(&self) -> usize { self.dim }
///     fn set_goals(&mut self, _: &MjSim, lead: &[f64], driven: &mut [f64]) -> Result<()> {
///         driven.copy_from_slice(lead);
///         Ok(())
///     }
/// }
///
/// impl CompositeSettings for Mirror {
///     const TYPE: &'static str = "MIRROR";
///     fn build(&self, _: &MjSim, parts: &mut Vec<BuiltPart>) -> Result<Box<dyn CompositeController>> {
///         Ok(Box::new(MirrorComposite { dim: parts[0].controller.control_dim() }))
///     }
/// }
///
/// let mut registry = Registry::robosuite();
/// registry.register_composite::<Mirror>()?;
/// let text = r#"{"type": "MIRROR", "body_parts": {"right": {"type": "JOINT_VELOCITY",
///     "joints": ["joint1", "joint2"]}}}"#;
/// let config = ControllerConfig::from_json_str_with(text, "mirror.json", &registry)?;
/// let sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// let control = config.build_loop(&sim, Some(20.0))?;
/// assert_eq!((control.composite().type_name(), control.action_dim()), ("MIRROR", 2));
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub trait CompositeSettings:
    Serialize + DeserializeOwned + Clone + Debug + PartialEq + Send + Sync + 'static
{
    /// robosuite's type name, e.g. `"WHOLE_BODY_IK"`.
    const TYPE: &'static str;
    /// Keys of `composite_controller_specific_configs` these settings do
    /// not read but accept (robosuite's configs carry them); any other key
    /// that is not a setting is an error. `None`: every key is accepted and
    /// ignored (robosuite's BASIC reads none of them).
    const IGNORED: Option<&'static [&'static str]> = Some(&[]);

    /// Checks the settings as read, before any model is seen: an
    /// [`Error::Config`](crate::Error::Config) whose `field` is the key
    /// (the reader adds the file and path). Default: nothing to check.
    fn check(&self) -> Result<()> {
        Ok(())
    }

    /// Builds the composite for `sim`'s model from the parts the config
    /// built (those the model has, in the config's order), which it may
    /// reorder in place: the loop runs them in the order they are left in.
    fn build(
        &self,
        sim: &MjSim,
        parts: &mut Vec<BuiltPart>,
    ) -> Result<Box<dyn CompositeController>>;
}

/// Settings of any registered composite type, as a [`Composite`] holds them.
pub(crate) trait AnyComposite: Debug + Send + Sync {
    fn type_name(&self) -> &'static str;
    fn build(
        &self,
        sim: &MjSim,
        parts: &mut Vec<BuiltPart>,
    ) -> Result<Box<dyn CompositeController>>;
    fn to_json(&self) -> Map<String, Value>;
    fn clone_box(&self) -> Box<dyn AnyComposite>;
    fn eq_dyn(&self, other: &dyn AnyComposite) -> bool;
    fn as_any(&self) -> &dyn Any;
}

impl<S: CompositeSettings> AnyComposite for S {
    fn type_name(&self) -> &'static str {
        S::TYPE
    }
    fn build(
        &self,
        sim: &MjSim,
        parts: &mut Vec<BuiltPart>,
    ) -> Result<Box<dyn CompositeController>> {
        CompositeSettings::build(self, sim, parts)
    }
    fn to_json(&self) -> Map<String, Value> {
        json_object(self)
    }
    fn clone_box(&self) -> Box<dyn AnyComposite> {
        Box::new(self.clone())
    }
    fn eq_dyn(&self, other: &dyn AnyComposite) -> bool {
        other.as_any().downcast_ref::<S>() == Some(self)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// A config's composite type and its settings (robosuite's composite
/// controller `"type"` and `composite_controller_specific_configs`).
pub struct Composite {
    settings: Held,
}

enum Held {
    Static(&'static dyn AnyComposite),
    Owned(Box<dyn AnyComposite>),
}

#[allow(non_upper_case_globals)]
impl Composite {
    /// `BASIC`: the parts' actions one after another (robosuite's
    /// `CompositeController`).
    pub const Basic: Composite = Composite {
        settings: Held::Static(&BasicSettings {}),
    };
    /// `HYBRID_MOBILE_BASE`: as `BASIC`, with one more entry at the end of
    /// the action: above 0, the arms' operational space controllers update
    /// their goals from the last goal (`"desired"`, the goal moves with
    /// the base), else from the pose reached (`"achieved"`) (robosuite's
    /// `HybridMobileBase`).
    pub const HybridMobileBase: Composite = Composite {
        settings: Held::Static(&HybridMobileBaseSettings {}),
    };

    /// A composite of type `S::TYPE` with `settings`, e.g.
    /// `Composite::new(WholeBodyIkConfig { .. })`.
    pub fn new<S: CompositeSettings>(settings: S) -> Composite {
        Composite {
            settings: Held::Owned(Box::new(settings)),
        }
    }

    fn held(&self) -> &dyn AnyComposite {
        match &self.settings {
            Held::Static(s) => *s,
            Held::Owned(s) => s.as_ref(),
        }
    }

    /// robosuite's type name.
    pub fn type_name(&self) -> &'static str {
        self.held().type_name()
    }

    /// The settings, if they are an `S`, e.g.
    /// `config.composite.settings::<WholeBodyIkConfig>()`.
    pub fn settings<S: CompositeSettings>(&self) -> Option<&S> {
        self.held().as_any().downcast_ref()
    }

    /// Builds the composite for `sim`'s model from the built parts (which
    /// it may reorder into the loop's order).
    pub fn build(
        &self,
        sim: &MjSim,
        parts: &mut Vec<BuiltPart>,
    ) -> Result<Box<dyn CompositeController>> {
        self.held().build(sim, parts)
    }

    /// The settings as `composite_controller_specific_configs` gives them.
    pub(crate) fn to_json(&self) -> Map<String, Value> {
        self.held().to_json()
    }
}

impl Default for Composite {
    fn default() -> Self {
        Composite::Basic
    }
}

impl Clone for Composite {
    fn clone(&self) -> Self {
        match &self.settings {
            Held::Static(s) => Composite {
                settings: Held::Static(*s),
            },
            Held::Owned(s) => Composite {
                settings: Held::Owned(s.clone_box()),
            },
        }
    }
}

impl PartialEq for Composite {
    fn eq(&self, other: &Self) -> bool {
        self.held().eq_dyn(other.held())
    }
}

impl Debug for Composite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        Debug::fmt(self.held(), f)
    }
}

/// Reads one composite type's settings from its
/// `composite_controller_specific_configs` (`None`: absent).
pub(crate) type ReadComposite = fn(&At, Option<&Map<String, Value>>) -> Result<Composite>;

/// One registered composite type.
pub(crate) struct CompositeEntry {
    pub(crate) name: &'static str,
    /// How its settings are read; `None` for a type that is refused.
    pub(crate) read: Option<ReadComposite>,
    /// Why a refused type is refused, and what to use instead.
    pub(crate) refused: &'static str,
}

impl CompositeEntry {
    pub(crate) fn of<S: CompositeSettings>() -> CompositeEntry {
        CompositeEntry {
            name: S::TYPE,
            read: Some(read_composite::<S>),
            refused: "",
        }
    }
}

fn read_composite<S: CompositeSettings>(
    at: &At,
    object: Option<&Map<String, Value>>,
) -> Result<Composite> {
    let empty = Map::new();
    let object = object.unwrap_or(&empty);
    if let Some(ignored) = S::IGNORED {
        let what = format!("{}'s composite_controller_specific_configs", S::TYPE);
        check_keys(
            at,
            object,
            fields_of::<S>(),
            |k| ignored.contains(&k),
            &what,
        )?;
    }
    let settings: S = at.read_settings(object)?;
    match settings.check() {
        Err(crate::Error::Config { field, reason }) => Err(at.child(&field).error(reason)),
        other => other.map(|()| Composite::new(settings)),
    }
}
