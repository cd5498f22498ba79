//! Watching a controlled run as it happens: the mobile manipulator's
//! control loop renders a frame after every other policy step (10 frames a
//! second at 20 Hz) from a camera that follows the base, straight into a
//! GIF. No trace is written; compare `mjcontrol render`, which draws a
//! trace afterwards.
//!
//!     cargo run --release --example watch     # writes watch.gif

use std::path::Path;

use anyhow::Result;
use mjcontrol::config::ControllerConfig;
use mjcontrol::files::Existing;
use mjcontrol::render::files::GifWriter;
use mjcontrol::render::{Camera, Orbit, Renderer};
use mjcontrol::MjSim;
use mjcontrol::ASSETS;

const SECONDS: f64 = 4.0;

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml"))?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json"))?;
    let mut control = config.build_loop(&sim, None)?;

    let (width, height) = (320, 240);
    let mut renderer = Renderer::new(sim.model(), width, height)?;
    let camera = Camera::Tracking {
        body: "mobilebase0_base".into(),
        orbit: Orbit::default(),
    };
    let fps = 10.0;
    let mut gif = GifWriter::create(
        Path::new("watch.gif"),
        width,
        height,
        fps,
        Existing::ReplaceFile,
    )?;
    let every = (control.control_freq() / fps).round() as usize;

    let steps = (SECONDS * control.control_freq()) as usize;
    for k in 0..steps {
        let t = k as f64 / control.control_freq();
        // The arm swings joint 1, the base drives forward while turning.
        let mut action = [0.0; 10];
        action[0] = 0.6 * (std::f64::consts::PI * t).sin();
        action[7] = 0.4;
        action[9] = 0.25;
        control.policy_step(&mut sim, &action)?;
        if k % every == 0 {
            // After a step MuJoCo's positions are those the step started
            // from; forward() brings them to the state now.
            sim.forward()?;
            gif.add(renderer.render(&sim, &camera)?)?;
        }
    }
    let frames = gif.frames();
    let path = gif.finish()?;
    println!("{frames} frames of {width}x{height} in {}", path.display());
    Ok(())
}
