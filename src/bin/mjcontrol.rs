//! The `mjcontrol` command line tool.
//!
//! For now: loads the shipped pendulum, swings it for a few seconds under
//! real MuJoCo physics and prints a short summary.

use anyhow::{Context, Result};
use mjcontrol::sim::{mujoco_version, MjSim};

const PENDULUM: &str = include_str!("../../assets/pendulum.xml");

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn run() -> Result<()> {
    let mut sim = MjSim::from_xml_str(PENDULUM).context("loading the shipped pendulum")?;
    sim.reset_to_keyframe("tilted")?;
    let start = sim.qpos()[0];
    let steps = (6.0 / sim.timestep()).round() as usize;
    let (mut lo, mut hi) = (start, start);
    for _ in 0..steps {
        sim.step()?;
        lo = lo.min(sim.qpos()[0]);
        hi = hi.max(sim.qpos()[0]);
    }
    let v = mujoco_version();
    println!("mjcontrol: MuJoCo {}.{}.{}", v / 100, v / 10 % 10, v % 10);
    println!(
        "pendulum: {steps} steps of {} s; hinge angle started at {start:.4} rad, swung over [{lo:.4}, {hi:.4}] rad, now {:.4} rad at t = {:.3} s",
        sim.timestep(),
        sim.qpos()[0],
        sim.time()
    );
    Ok(())
}
