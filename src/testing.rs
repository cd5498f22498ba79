//! Helpers the crate's unit tests share.
#![forbid(unsafe_code)]

use std::path::PathBuf;

use crate::config::ControllerConfig;
use crate::control_loop::ControlLoop;
use crate::error::{Error, Result};
use crate::sim::MjSim;

pub(crate) use crate::ASSETS;

pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mjcontrol-unit-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The (line, column) of a `BadInput`, and its reason.
pub(crate) fn bad_at(result: Result<impl std::fmt::Debug>) -> (usize, usize, String) {
    match result {
        Err(Error::BadInput {
            line,
            column,
            reason,
            ..
        }) => (line, column, reason),
        other => panic!("expected a BadInput error, got {other:?}"),
    }
}

pub(crate) fn arm() -> (MjSim, ControlLoop) {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let control = config.build_loop(&sim, None).unwrap();
    (sim, control)
}

/// Held by a test that starts a child process and by one that races file
/// locks: between fork and exec a child holds copies of every descriptor,
/// and so keeps a lock the parent has let go of.
pub(crate) static SPAWNING: std::sync::Mutex<()> = std::sync::Mutex::new(());
