//! Per-substep controller time of the JointVelocityController on arm7, in
//! the protocol of `bench/compare_robosuite.py`: robosuite's shipped
//! joint_velocity.json config, `set_goal` on the first of every 25
//! substeps, `run_controller` on each, the physics stepped in between (not
//! timed). Prints the median over policy steps, and the physics time.
//!
//!     cargo run --release --example controller_timing

use std::time::Instant;

use anyhow::Result;
use mjcontrol::controllers::{Controller, JointVelocityConfig, JointVelocityController};
use mjcontrol::sim::MjSim;

const ARM7: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7.xml");
const JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];
const POLICY_STEPS: usize = 2000;
const SUBSTEPS: usize = 25;
/// Policy steps per episode (2 s), after which the arm restarts at home.
const EPISODE: usize = 40;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(ARM7)?;
    let mut arm =
        JointVelocityController::new(&sim, &JOINTS, JointVelocityConfig::robosuite_default_json())?;
    let actuators = arm.actuators().to_vec();
    // What an empty timed region costs, to subtract.
    let timer: Vec<f64> = (0..10_000)
        .map(|_| {
            let t = Instant::now();
            t.elapsed().as_nanos() as f64
        })
        .collect();
    let timer = median(timer);

    let mut controller_ns = Vec::with_capacity(POLICY_STEPS);
    let mut physics_ns = Vec::with_capacity(POLICY_STEPS);
    let mut ctrl = [0.0; 7];
    for k in 0..POLICY_STEPS {
        if k % EPISODE == 0 {
            sim.reset_to_keyframe("home")?;
            sim.forward()?;
            arm.reset(&sim)?;
        }
        let action: [f64; 7] = std::array::from_fn(|i| 0.9 * (0.7 * k as f64 + i as f64).sin());
        let (mut controller, mut physics) = (0.0, 0.0);
        for s in 0..SUBSTEPS {
            let t = Instant::now();
            sim.step1()?;
            physics += t.elapsed().as_nanos() as f64;
            let t = Instant::now();
            if s == 0 {
                arm.set_goal(&sim, &action)?;
            }
            ctrl.copy_from_slice(arm.run_controller(&sim)?);
            controller += t.elapsed().as_nanos() as f64 - timer;
            sim.write_ctrl(&actuators, &ctrl)?;
            let t = Instant::now();
            sim.step2()?;
            physics += t.elapsed().as_nanos() as f64;
        }
        controller_ns.push(controller / SUBSTEPS as f64);
        physics_ns.push((physics - 2.0 * SUBSTEPS as f64 * timer) / SUBSTEPS as f64);
    }
    println!("controller_ns_per_substep {:.1}", median(controller_ns));
    println!("physics_ns_per_substep {:.1}", median(physics_ns));
    println!("timer_overhead_ns {timer:.1}");
    Ok(())
}
