//! Drives arm7 (a Franka-Panda-like 7-DoF arm) with robosuite's
//! JointVelocityController: a smooth per-joint velocity profile at a 20 Hz
//! policy rate over 500 Hz physics, then a per-joint tracking table.
//!
//!     cargo run --release --example arm_velocity
//!
//! Exits non-zero when tracking is clearly broken.

use anyhow::{bail, Result};
use mjcontrol::controllers::{JointVelocityConfig, JointVelocityController};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

const JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];
const SECONDS: f64 = 4.0;
/// robosuite's shipped joint_velocity.json maps actions ±1 to ±0.5 rad/s.
const OUTPUT_MAX: f64 = 0.5;
/// RMS velocity error beyond which the run counts as broken (rad/s).
const BROKEN_RMS: f64 = 0.05;

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
    sim.reset_to_keyframe("home")?;
    let config = JointVelocityConfig::robosuite_default_json();
    let arm = JointVelocityController::new(&sim, &JOINTS, config)?;
    let limits: Vec<f64> = arm.joints().iter().map(|j| j.ctrl_range.1).collect();
    let mut control = ControlLoop::builder().part("right", arm).build(&sim)?;

    let policy_steps = (SECONDS * control.control_freq()).round() as usize;
    let dt_policy = 1.0 / control.control_freq();
    let mut sq_err = [0.0; 7];
    let mut peak = [0.0_f64; 7];
    let mut saturated = [0usize; 7];
    let mut substeps = 0usize;

    for k in 0..policy_steps {
        // Smooth profile: each joint its own sine, periods 2-3.5 s.
        let t = k as f64 * dt_policy;
        let action: Vec<f64> = (0..7)
            .map(|i| {
                0.6 * (2.0 * std::f64::consts::PI * t / (2.0 + 0.25 * i as f64) + i as f64).sin()
            })
            .collect();
        let goal: Vec<f64> = action.iter().map(|a| a * OUTPUT_MAX).collect();
        control.policy_step_observed(&mut sim, &action, |_, sim, _| {
            for i in 0..7 {
                let e = goal[i] - sim.qvel()[i];
                sq_err[i] += e * e;
                let torque = sim.ctrl()[i];
                peak[i] = peak[i].max(torque.abs());
                if torque.abs() >= limits[i] {
                    saturated[i] += 1;
                }
            }
            substeps += 1;
        })?;
    }

    println!(
        "arm7, JOINT_VELOCITY (robosuite's shipped config), {policy_steps} policy steps at {} Hz, {} substeps each, t = {:.2} s",
        control.control_freq(),
        control.substeps(),
        sim.time()
    );
    println!(
        "{:<8} {:>16} {:>14} {:>12} {:>12}",
        "joint", "RMS vel err", "peak |torque|", "limit", "saturated"
    );
    let mut worst: f64 = 0.0;
    for i in 0..7 {
        let rms = (sq_err[i] / substeps as f64).sqrt();
        worst = worst.max(rms);
        println!(
            "{:<8} {:>12.5} rad/s {:>11.3} Nm {:>9.0} Nm {:>11.2}%",
            JOINTS[i],
            rms,
            peak[i],
            limits[i],
            100.0 * saturated[i] as f64 / substeps as f64
        );
    }
    if worst > BROKEN_RMS {
        bail!("tracking is broken: worst RMS velocity error {worst:.4} rad/s exceeds {BROKEN_RMS} rad/s");
    }
    println!("worst RMS velocity error {worst:.5} rad/s (the goal moves in 20 Hz steps; the PID catches up within a few substeps)");
    Ok(())
}
