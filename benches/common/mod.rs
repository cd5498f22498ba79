//! What the benches share: the shipped models and a fresh start on them.
#![allow(dead_code)] // each bench uses what it needs

use mjcontrol::sim::MjSim;

/// The crate's models and configs.
pub use mjcontrol::ASSETS;

/// A sim of `assets/<model>`, restarted.
pub fn sim(model: &str) -> MjSim {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
    restart(&mut sim);
    sim
}

/// Back to the first keyframe (or the model's defaults), positions processed.
pub fn restart(sim: &mut MjSim) {
    if sim.model().nkey() > 0 {
        sim.reset_to_keyframe(0).unwrap();
    } else {
        sim.reset().unwrap();
    }
    sim.forward().unwrap();
}
