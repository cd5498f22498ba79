//! Your own controller type on the command line: a binary of your own that
//! is `mjcontrol` with one more type in its registry.
//!
//! `JOINT_IMPEDANCE` (a user's, not robosuite's) holds its joints at the
//! posture they start in plus the action (radians, scaled by
//! `action_scale`): `tau = kp (q_goal - q) - kd qdot + qfrc_bias`, the
//! gravity compensation robosuite's joint controllers add. Every
//! subcommand is there, and `--config` files may name the new type:
//!
//! ```sh
//! cargo build --release --example my_mjcontrol
//! target/release/examples/my_mjcontrol replay --model assets/arm7.xml \
//!   --config my_config.json --keyframe home --actions actions.csv --trace trace.csv
//! ```
//!
//! with `my_config.json`:
//!
//! ```json
//! {"type": "BASIC", "body_parts": {"right": {"type": "JOINT_IMPEDANCE",
//!   "actuators": ["torq_j1", "torq_j2", "torq_j3", "torq_j4", "torq_j5", "torq_j6", "torq_j7"],
//!   "kp": 200, "kd": 20, "action_scale": 0.2}}}
//! ```

use mjcontrol::config::{ControllerSettings, PartConfig, Registry, JOINT_PARTS};
use mjcontrol::controllers::{Controller, JointSet};
use mjcontrol::{Error, MjSim, Result};

/// `JOINT_IMPEDANCE`'s settings, as a config's part object holds them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JointImpedanceSettings {
    /// Stiffness, N m / rad.
    pub kp: f64,
    /// Damping, N m s / rad.
    pub kd: f64,
    /// Radians per unit of action.
    pub action_scale: f64,
}

impl Default for JointImpedanceSettings {
    fn default() -> Self {
        JointImpedanceSettings {
            kp: 100.0,
            kd: 10.0,
            action_scale: 0.1,
        }
    }
}

impl ControllerSettings for JointImpedanceSettings {
    const TYPES: &'static [&'static str] = &["JOINT_IMPEDANCE"];
    const PARTS: &'static [&'static str] = JOINT_PARTS;

    fn build(&self, sim: &MjSim, part: &PartConfig) -> Result<Box<dyn Controller>> {
        if !(self.kp >= 0.0 && self.kd >= 0.0 && self.action_scale.is_finite()) {
            return Err(Error::Config {
                field: "kp, kd, action_scale".to_owned(),
                reason: "kp and kd must be >= 0 and action_scale finite".to_owned(),
            });
        }
        let joints = part.joint_set(sim)?;
        let posture: Vec<f64> = joints.iter().map(|j| sim.qpos()[j.qpos]).collect();
        Ok(Box::new(JointImpedance {
            goal: posture.clone(),
            posture,
            joints,
            settings: self.clone(),
        }))
    }
}

/// The controller: a PD with gravity compensation about a goal posture.
struct JointImpedance {
    joints: JointSet,
    posture: Vec<f64>,
    goal: Vec<f64>,
    settings: JointImpedanceSettings,
}

impl Controller for JointImpedance {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        self.joints.len()
    }
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> Result<()> {
        for ((goal, q0), a) in self.goal.iter_mut().zip(&self.posture).zip(action) {
            *goal = q0 + self.settings.action_scale * a;
        }
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        let (qpos, qvel, bias) = (sim.qpos(), sim.qvel(), sim.qfrc_bias());
        let JointImpedanceSettings { kp, kd, .. } = self.settings;
        for ((c, joint), goal) in ctrl.iter_mut().zip(&self.joints).zip(&self.goal) {
            *c = kp * (goal - qpos[joint.qpos]) - kd * qvel[joint.dof] + bias[joint.dof];
        }
        Ok(())
    }
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        for (q0, joint) in self.posture.iter_mut().zip(&self.joints) {
            *q0 = sim.qpos()[joint.qpos];
        }
        self.goal.clone_from(&self.posture);
        Ok(())
    }
    fn name(&self) -> &str {
        "JOINT_IMPEDANCE"
    }
}

fn main() {
    let mut registry = Registry::robosuite();
    if let Err(e) = registry.register::<JointImpedanceSettings>() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
    mjcontrol::cli::main_with(registry)
}
