//! `BASIC`: robosuite's `CompositeController`, the parts' actions one
//! after another, in the config's order.

use super::{BuiltPart, CompositeSettings};
use crate::control_loop::CompositeController;
use crate::error::Result;
use crate::sim::MjSim;

/// BASIC's settings: none (robosuite's `CompositeController` reads no
/// `composite_controller_specific_configs` key this crate does not take
/// elsewhere; the others are ignored).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BasicSettings {}

impl CompositeSettings for BasicSettings {
    const TYPE: &'static str = "BASIC";
    const IGNORED: Option<&'static [&'static str]> = None;

    fn build(&self, _: &MjSim, _: &mut Vec<BuiltPart>) -> Result<Box<dyn CompositeController>> {
        Ok(Box::new(BasicComposite))
    }
}

/// robosuite's `CompositeController.set_goal`: each part takes its slice
/// of the action, in part order.
#[derive(Debug, Clone, Copy, Default)]
pub struct BasicComposite;

impl CompositeController for BasicComposite {
    fn type_name(&self) -> &str {
        BasicSettings::TYPE
    }
}
