//! The subcommands, one module each: its `Args` (whose doc comment is the
//! subcommand's help) and `run`, which checks the paths, calls the
//! library and says what it did.

use std::io::Write;

use crate::sim::mujoco_version;
use anyhow::{Context, Result};

pub mod adapt;
pub mod demo;
pub mod gather;
pub mod inspect;
pub mod plot;
pub mod render;
pub mod replay;
pub mod rollout;

/// Why a part of the config is skipped, as robosuite warns of it.
const SKIPPED_BECAUSE: &str = "the config names no joints or actuators for it and robosuite's \
                               naming finds none in this model";

/// One line per skipped part (`replay`, `rollout`, `replay --demo`).
fn say_skipped(out: &mut impl Write, skipped: &[String]) -> Result<()> {
    for part in skipped {
        say!(out, "skipped part {part:?}: {SKIPPED_BECAUSE}");
    }
    Ok(())
}

/// `mj_version()` as `2.2.2`.
fn mujoco_version_text() -> String {
    let v = mujoco_version();
    format!("{}.{}.{}", v / 100, v / 10 % 10, v % 10)
}
