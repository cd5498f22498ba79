//! robosuite's default stack on a mobile manipulator with a gripper: an
//! operational space controller (OSC_POSE) moving the hand by end-effector
//! deltas in the arm's base frame, robosuite's GRIP gripper, the base's
//! joint velocity controller, all from one robosuite-format config whose
//! parts name nothing: they are found by robosuite's naming.
//!
//! The action is robosuite's layout for this config: hand `x y z ax ay az`
//! (0.05 m and 0.5 rad per policy step at full scale), base `forward side
//! yaw`, then the gripper (> 0 closes). The script moves the hand down,
//! closes the gripper, lifts, and drives the base forward; it prints the
//! hand's position in the arm's base frame and the finger opening after
//! each phase. With BASIC, each delta is taken from the pose the hand has
//! reached (robosuite's "achieved" goal update): the hand follows the
//! deltas as fast as the arm's impedance lets it.
//!
//!     cargo run --release --example pick_motion

use anyhow::Result;
use mjcontrol::config::ControllerConfig;
use mjcontrol::nalgebra::Vector3;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

/// The grip site in the arm's base frame (robosuite's `input_ref_frame =
/// "base"`), and the opening between the fingers.
fn hand(sim: &MjSim) -> Result<(Vector3<f64>, f64)> {
    let grip = sim.site_pose(sim.model().site_id("gripper0_right_grip_site")?)?;
    let base = sim.site_pose(sim.model().site_id("robot0_right_center")?)?;
    let fingers: f64 = [
        "gripper0_right_finger_joint1",
        "gripper0_right_finger_joint2",
    ]
    .iter()
    .map(|j| Ok(sim.qpos()[sim.model().joint_qpos_addr(sim.model().joint_id(j)?)?].abs()))
    .sum::<Result<f64>>()?;
    Ok(((base.inverse() * grip).translation.vector, fingers))
}

fn main() -> Result<()> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("mobile_manipulator_gripper.xml"))?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let mut control: ControlLoop =
        ControllerConfig::from_path(mjcontrol::asset("configs/mobile_manipulator_gripper.json"))?
            .build_loop(&sim, None)?;
    for part in control.parts() {
        println!(
            "part {:<14} action [{}, {})",
            part.name(),
            part.action_offset(),
            part.action_offset() + part.controller().control_dim()
        );
    }
    // (phase, policy steps, action: hand 6, base 3, gripper 1)
    let down = [0.0, 0.0, -0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    let close = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let lift = [0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let drive = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 1.0];
    let (start, _) = hand(&sim)?;
    println!(
        "\n{:<8} {:>8} {:>28} {:>16}",
        "phase", "time s", "hand - start (base frame) m", "opening m"
    );
    for (phase, steps, action) in [
        ("down", 15, down),
        ("close", 10, close),
        ("lift", 15, lift),
        ("drive", 20, drive),
    ] {
        for _ in 0..steps {
            control.policy_step(&mut sim, &action)?;
        }
        let (at, opening) = hand(&sim)?;
        let d = at - start;
        println!(
            "{phase:<8} {:>8.2} {:>9.4} {:>9.4} {:>9.4} {opening:>16.4}",
            sim.time(),
            d.x,
            d.y,
            d.z
        );
    }
    let base = sim.site_xpos(sim.model().site_id("mobilebase0_center")?)?;
    println!(
        "\nbase at x = {:.3} m after driving 1 s at half speed",
        base.x
    );
    Ok(())
}
