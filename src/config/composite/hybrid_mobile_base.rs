//! `HYBRID_MOBILE_BASE`: robosuite's `HybridMobileBase`, BASIC with a mode
//! entry at the end of the action.

use super::{BuiltPart, CompositeSettings};
use crate::control_loop::CompositeController;
use crate::error::Result;
use crate::sim::MjSim;

/// HYBRID_MOBILE_BASE's settings: none (as BASIC's).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HybridMobileBaseSettings {}

impl CompositeSettings for HybridMobileBaseSettings {
    const TYPE: &'static str = "HYBRID_MOBILE_BASE";
    const IGNORED: Option<&'static [&'static str]> = None;

    fn build(&self, _: &MjSim, _: &mut Vec<BuiltPart>) -> Result<Box<dyn CompositeController>> {
        Ok(Box::new(HybridMobileBaseComposite))
    }
}

/// robosuite's `HybridMobileBase.set_goal`: the last action entry, above 0,
/// sets the arms' goal update mode to `"desired"` (the goal moves with the
/// base), else `"achieved"`, before each part takes its slice.
#[derive(Debug, Clone, Copy, Default)]
pub struct HybridMobileBaseComposite;

impl CompositeController for HybridMobileBaseComposite {
    fn type_name(&self) -> &str {
        HybridMobileBaseSettings::TYPE
    }
    fn has_mode_entry(&self) -> bool {
        true
    }
}
