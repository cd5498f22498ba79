//! Drives the holonomic base through a 1 m square with robosuite's
//! MobileBaseJointVelocityController: forward 2 s at 0.5 m/s, turn 90
//! degrees, and again, four times. Actions are in the base's current frame,
//! so "forward" always follows the heading. Prints the pose after each leg.
//!
//!     cargo run --release --example mobile_base

use std::f64::consts::{FRAC_PI_2, PI};

use anyhow::{bail, Result};
use mjcontrol::controllers::{yaw_of, MobileBaseConfig, MobileBaseJointVelocityController};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

const JOINTS: [&str; 3] = [
    "joint_mobile_forward",
    "joint_mobile_side",
    "joint_mobile_yaw",
];
/// The yaw actuator's ctrlrange is ±1.5 rad/s for actions ±1.
const YAW_RATE_PER_ACTION: f64 = 1.5;

fn wrap(angle: f64) -> f64 {
    (angle + PI).rem_euclid(2.0 * PI) - PI
}

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_base.xml"))?;
    sim.forward()?;
    let base = MobileBaseJointVelocityController::new(&sim, &JOINTS, MobileBaseConfig::default())?;
    let mut control = ControlLoop::builder().part("base", base).build(&sim)?;
    let site = sim.model().site_id("center")?;
    let pose = |sim: &MjSim| -> Result<(f64, f64, f64)> {
        let p = sim.site_xpos(site)?;
        Ok((p[0], p[1], yaw_of(&sim.site_xmat(site)?)))
    };
    let freq = control.control_freq();
    let steps = |seconds: f64| (seconds * freq).round() as usize;

    println!(
        "{:<14} {:>8} {:>8} {:>10} {:>14}",
        "leg", "x [m]", "y [m]", "yaw [deg]", "heading error"
    );
    let mut heading = 0.0;
    let mut worst: f64 = 0.0;
    for side in 1..=4 {
        for _ in 0..steps(2.0) {
            control.policy_step(&mut sim, &[0.5, 0.0, 0.0])?;
        }
        let (x, y, yaw) = pose(&sim)?;
        println!(
            "{:<14} {x:>8.3} {y:>8.3} {:>10.2} {:>12.2} deg",
            format!("forward {side}"),
            yaw.to_degrees(),
            wrap(yaw - heading).to_degrees()
        );
        heading = wrap(heading + FRAC_PI_2);
        // Turn on the spot: a proportional yaw-rate command towards the
        // new heading, then a moment to settle.
        for _ in 0..steps(3.0) {
            let error = wrap(heading - pose(&sim)?.2);
            let action = (2.0 * error / YAW_RATE_PER_ACTION).clamp(-1.0, 1.0);
            control.policy_step(&mut sim, &[0.0, 0.0, action])?;
        }
        let (x, y, yaw) = pose(&sim)?;
        let error = wrap(yaw - heading);
        worst = worst.max(error.abs());
        println!(
            "{:<14} {x:>8.3} {y:>8.3} {:>10.2} {:>12.2} deg",
            format!("turn {side}"),
            yaw.to_degrees(),
            error.to_degrees()
        );
    }
    let (x, y, _) = pose(&sim)?;
    let miss = (x * x + y * y).sqrt();
    println!(
        "back at the start within {:.3} m after {:.1} s; worst heading error {:.2} deg",
        miss,
        sim.time(),
        worst.to_degrees()
    );
    if miss > 0.1 || worst.to_degrees() > 2.0 {
        bail!(
            "the square did not close: {miss:.3} m off, heading error {:.2} deg",
            worst.to_degrees()
        );
    }
    Ok(())
}
