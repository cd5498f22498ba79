//! Your own controller on mjcontrol's loop.
//!
//! A joint-space PD with gravity compensation holds arm7's wrist (joints
//! 5-7) in its starting posture, while robosuite's JointVelocityController
//! drives the shoulder and elbow (joints 1-4) from actions. Both are parts
//! of one `ControlLoop`: one action vector (here 4 wide: the PD takes
//! none), controls written every physics substep.
//!
//! ```sh
//! cargo run --release --example custom_controller
//! ```

use mjcontrol::controllers::{Controller, JointSet, JointVelocityConfig, JointVelocityController};
use mjcontrol::{ControlLoop, MjSim, Result};

/// Holds its joints at a posture: `tau = kp (q0 - q) - kd qvel + qfrc_bias`.
pub struct HoldPosture {
    joints: JointSet,
    posture: Vec<f64>,
    kp: f64,
    kd: f64,
}

impl HoldPosture {
    /// Holds the named joints where they are now.
    pub fn here<S: AsRef<str>>(sim: &MjSim, joints: &[S], kp: f64, kd: f64) -> Result<Self> {
        let joints = JointSet::from_joint_names(sim, joints)?;
        let posture = joints.iter().map(|j| sim.qpos()[j.qpos]).collect();
        Ok(HoldPosture {
            joints,
            posture,
            kp,
            kd,
        })
    }
}

impl Controller for HoldPosture {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        0
    }
    fn set_goal(&mut self, _: &MjSim, _: &[f64]) -> Result<()> {
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let (qpos, qvel, bias) = (sim.qpos(), sim.qvel(), sim.qfrc_bias());
        for ((c, joint), q0) in ctrl.iter_mut().zip(&self.joints).zip(&self.posture) {
            *c = self.kp * (q0 - qpos[joint.qpos]) - self.kd * qvel[joint.dof] + bias[joint.dof];
        }
        Ok(())
    }
    fn reset(&mut self, _: &MjSim) -> Result<()> {
        Ok(())
    }
    fn name(&self) -> &str {
        "HOLD_POSTURE"
    }
}

/// What a run of the example did.
pub struct Outcome {
    /// The largest distance of a held joint from its posture (rad).
    pub worst_hold_error: f64,
    /// The shoulder and elbow joints' mean velocity over the last second,
    /// beside the goal the arm controller was given (rad/s).
    pub arm_velocity: Vec<(f64, f64)>,
}

/// Runs 3 s: the shoulder and elbow turn at constant commanded velocities.
pub fn run() -> Result<Outcome> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let arm_joints = ["joint1", "joint2", "joint3", "joint4"];
    let arm = JointVelocityController::new(
        &sim,
        &arm_joints,
        JointVelocityConfig::robosuite_default_json(),
    )?;
    let wrist = HoldPosture::here(&sim, &["joint5", "joint6", "joint7"], 60.0, 4.0)?;
    let held: Vec<(usize, f64)> = wrist
        .joints
        .iter()
        .zip(&wrist.posture)
        .map(|(j, &q)| (j.qpos, q))
        .collect();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .part("wrist", wrist)
        .build(&sim)?;

    let action = [0.4, -0.3, 0.2, 0.5]; // ±1 maps to ±0.5 rad/s
    let steps = (3.0 * control.control_freq()) as usize;
    let last_second = steps - control.control_freq() as usize;
    let mut worst_hold_error: f64 = 0.0;
    let mut velocity_sum = [0.0; 4];
    let mut samples = 0.0;
    for step in 0..steps {
        control.policy_step_observed(&mut sim, &action, |_, sim, _| {
            for &(q, q0) in &held {
                worst_hold_error = worst_hold_error.max((sim.qpos()[q] - q0).abs());
            }
            if step >= last_second {
                for (sum, v) in velocity_sum.iter_mut().zip(sim.qvel()) {
                    *sum += v;
                }
                samples += 1.0;
            }
        })?;
    }
    let right = control.part("right")?;
    let goal = right
        .controller_as::<JointVelocityController>()
        .and_then(|arm| arm.goal())
        .unwrap_or(&[]);
    let arm_velocity = velocity_sum
        .iter()
        .zip(goal)
        .map(|(s, &g)| (s / samples, g))
        .collect();
    Ok(Outcome {
        worst_hold_error,
        arm_velocity,
    })
}

#[allow(dead_code)] // the test includes this file and calls run()
fn main() -> Result<()> {
    let outcome = run()?;
    println!("shoulder and elbow (JointVelocityController), last second of 3 s:");
    println!("  {:<8} {:>12} {:>12}", "joint", "goal rad/s", "mean rad/s");
    for (i, (mean, goal)) in outcome.arm_velocity.iter().enumerate() {
        println!("  joint{:<3} {goal:>12.4} {mean:>12.4}", i + 1);
    }
    println!(
        "wrist (HoldPosture, a user's controller): at most {:.2e} rad from its posture",
        outcome.worst_hold_error
    );
    Ok(())
}
