//! Base and arm of the mobile manipulator driven together through one action
//! vector: `[arm (7), base (3)]`, as robosuite lays out a composite
//! controller's action. The base drives an arc (forward while turning) as
//! the arm waves joints 1 and 4; prints base pose and arm tracking each
//! second.
//!
//!     cargo run --release --example mobile_manipulator

use anyhow::{bail, Result};
use mjcontrol::controllers::{
    yaw_of, JointVelocityConfig, JointVelocityController, MobileBaseConfig,
    MobileBaseJointVelocityController,
};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator.xml"))?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let arm_joints: Vec<String> = (1..=7).map(|i| format!("robot0_joint{i}")).collect();
    let base_joints = ["forward", "side", "yaw"].map(|j| format!("mobilebase0_joint_mobile_{j}"));
    let arm = JointVelocityController::new(
        &sim,
        &arm_joints,
        JointVelocityConfig::robosuite_default_json(),
    )?;
    let base = MobileBaseJointVelocityController::new(
        &sim,
        &base_joints,
        MobileBaseConfig {
            naming_prefix: "mobilebase0_".into(),
            ..MobileBaseConfig::default()
        },
    )?;
    let arm_dofs: Vec<usize> = arm.joints().iter().map(|j| j.dof).collect();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .part("base", base)
        .build(&sim)?;
    let site = sim.model().site_id("mobilebase0_center")?;
    println!(
        "action layout: right 0..7, base 7..10 ({} values per policy step)",
        control.action_dim()
    );
    println!(
        "{:>5} {:>8} {:>8} {:>10} {:>22}",
        "t [s]", "x [m]", "y [m]", "yaw [deg]", "arm RMS vel err [rad/s]"
    );

    let mut sq_err = 0.0;
    let mut samples = 0usize;
    let mut worst_rms: f64 = 0.0;
    for k in 0..(6.0 * control.control_freq()) as usize {
        let t = k as f64 / control.control_freq();
        let wave = (std::f64::consts::PI * t).sin();
        // arm: joints 1 and 4 at ±0.25 rad/s; base: 0.4 m/s forward, 0.3 rad/s yaw
        let mut action = [0.0; 10];
        action[0] = 0.5 * wave;
        action[3] = -0.5 * wave;
        action[7] = 0.4;
        action[9] = 0.2;
        let goal: Vec<f64> = action[..7].iter().map(|a| 0.5 * a).collect();
        control.policy_step_observed(&mut sim, &action, |_, sim, _| {
            for (i, &d) in arm_dofs.iter().enumerate() {
                let e = goal[i] - sim.qvel()[d];
                sq_err += e * e;
            }
            samples += 7;
        })?;
        if (k + 1) % 20 == 0 {
            let p = sim.site_xpos(site)?;
            let yaw = yaw_of(&sim.site_xmat(site)?);
            let rms = (sq_err / samples as f64).sqrt();
            worst_rms = worst_rms.max(rms);
            println!(
                "{:>5.1} {:>8.3} {:>8.3} {:>10.2} {:>22.5}",
                sim.time(),
                p[0],
                p[1],
                yaw.to_degrees(),
                rms
            );
            sq_err = 0.0;
            samples = 0;
        }
    }
    // An arc of radius v / omega = 0.4 / 0.3 m: after 6 s the base has
    // turned 1.8 rad.
    let yaw = yaw_of(&sim.site_xmat(site)?);
    if (yaw - 1.8).abs() > 0.1 || worst_rms > 0.05 {
        bail!("the run went wrong: yaw {yaw:.3} rad (expected about 1.8), arm RMS error {worst_rms:.4} rad/s");
    }
    Ok(())
}
