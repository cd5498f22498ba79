//! A reinforcement-learning style loop over 8 environments: your own
//! controller in every one, observations read on the worker threads, and
//! episodes that end and restart by themselves.
//!
//!     cargo run --release --example rl_loop
//!
//! Each environment is the arm beside a table of blocks
//! (`assets/arm7_tabletop.xml`). The controller is the user's: a PD pull
//! of each joint towards the position the action names, plus gravity
//! compensation, sent to the arm's torque motors (no robosuite controller
//! involved).
//! After every policy step a hook on the thread that stepped the
//! environment writes its observation: the flange's position (a body
//! pose), block 1's velocity (a `framelinvel` sensor) and the normal force
//! the table exerts on block 1 (its contacts). An episode is cut short
//! after 40 policy steps (2 s) and restarts at once from `home` with its
//! joints moved by a few hundredths of a radian, drawn from the episode's
//! seed. The "policy" steers each arm's joints towards a posture of its
//! own; the reward is how close the flange is to where that posture puts
//! it.

use mjcontrol::batch::{Batch, EnvEpisode, EnvStep};
use mjcontrol::controllers::{Controller, ControllerState, JointSet};
use mjcontrol::{ControlLoop, MjModel, MjSim, Result};

const ENVS: usize = 8;
const STEPS: usize = 120;
const EPISODE: usize = 40;
const JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];
/// Flange position (3), block 1's velocity (3), the table's normal force
/// on block 1 (1).
const OBSERVATION: usize = 7;

/// The user's controller: `ctrl = kp (target - q) - kd q̇ + qfrc_bias`,
/// the targets being the action (joint positions, rad).
struct PullTo {
    joints: JointSet,
    kp: f64,
    kd: f64,
    targets: Vec<f64>,
}

impl Controller for PullTo {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        self.joints.len()
    }
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> Result<()> {
        self.targets.copy_from_slice(action);
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> Result<()> {
        for ((c, joint), target) in ctrl.iter_mut().zip(&self.joints).zip(&self.targets) {
            let (q, qd) = (sim.qpos()[joint.qpos], sim.qvel()[joint.dof]);
            *c = self.kp * (target - q) - self.kd * qd + sim.qfrc_bias()[joint.dof];
        }
        Ok(())
    }
    fn reset(&mut self, sim: &MjSim) -> Result<()> {
        for (t, joint) in self.targets.iter_mut().zip(&self.joints) {
            *t = sim.qpos()[joint.qpos];
        }
        Ok(())
    }
    fn action_label(&self, entry: usize) -> String {
        let name = self.joints.get(entry).map_or("?", |j| j.name.as_str());
        format!("{name} target (rad)")
    }
    /// The targets are what it keeps between calls: a loop snapshot holds
    /// them (`ControlLoop::snapshot`, `Batch::snapshot_env`).
    fn save_state(&self) -> ControllerState {
        let mut state = ControllerState::new(self.name());
        state.insert("targets", &self.targets);
        state
    }
    fn restore_state(&mut self, state: &ControllerState) -> Result<()> {
        state.expect(self.name(), &["targets"])?;
        state.read_into("targets", &mut self.targets)
    }
}

/// Environment `i`'s loop: the user's controller on the arm, 20 Hz.
pub fn build_loop(_i: usize, sim: &MjSim) -> Result<ControlLoop> {
    let joints = JointSet::from_joint_names(sim, &JOINTS)?;
    let mut arm = PullTo {
        kp: 200.0,
        kd: 20.0,
        targets: vec![0.0; joints.len()],
        joints,
    };
    arm.reset(sim)?;
    ControlLoop::builder()
        .control_freq(20.0)
        .part("arm", arm)
        .build(sim)
}

/// Each episode's start: `home`, each arm joint moved by up to ±0.05 rad,
/// drawn from the episode's seed (so a run is reproducible).
fn init(start: EnvEpisode, sim: &mut MjSim) -> Result<()> {
    let mut state = start.seed;
    for q in &mut sim.qpos_mut()[..JOINTS.len()] {
        // xorshift64: plenty for a start-state jitter.
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        *q += 0.05 * ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0);
    }
    Ok(())
}

/// What the model says is where (looked up once, copied into the hook).
#[derive(Clone, Copy)]
struct Ids {
    flange_body: usize,
    block_sensor: usize,
    block_body: usize,
    table_geom: usize,
}

/// The hook: the observation, and the episode's end.
fn observe(ids: Ids, step: &mut EnvStep<'_>) -> Result<()> {
    let sim = &*step.sim;
    let flange = sim.body_pose(ids.flange_body)?.translation.vector;
    let block_velocity = sim.sensor_data(ids.block_sensor)?;
    let mut normal_force = 0.0;
    for contact in sim.contacts()? {
        let bodies = [
            sim.model().geom_body(contact.geom1())?,
            sim.model().geom_body(contact.geom2())?,
        ];
        if bodies.contains(&ids.block_body)
            && (contact.geom1() == ids.table_geom || contact.geom2() == ids.table_geom)
        {
            // The contact frame's first axis is the normal.
            normal_force += contact.force()[0];
        }
    }
    let obs = &mut *step.observation;
    obs[..3].copy_from_slice(flange.as_slice());
    obs[3..6].copy_from_slice(block_velocity);
    obs[6] = normal_force;
    step.truncated = step.control.policy_steps() == EPISODE;
    Ok(())
}

/// What a run saw, for the test that runs this example.
pub struct Outcome {
    /// The observation width and the action's bounds and names.
    pub observation_dim: usize,
    pub action_names: Vec<String>,
    /// Episodes ended (truncated) over all environments.
    pub episodes_ended: usize,
    /// The table's normal force on block 1 (N), per environment, at the
    /// last step (the ended episode's final observation): block 1 rests on
    /// the table in every one.
    pub block_support: Vec<f64>,
    /// Each environment's mean reward (minus the flange's distance to the
    /// point its posture target puts it at, m) over its last episode's
    /// second half, and over its first episode's first steps.
    pub early_reward: Vec<f64>,
    pub late_reward: Vec<f64>,
}

pub fn run() -> anyhow::Result<Outcome> {
    let model = MjModel::from_xml_path(mjcontrol::asset("arm7_tabletop.xml"))?;
    let ids = Ids {
        flange_body: model.body_id("link7")?,
        block_sensor: model.sensor_id("block1_linvel")?,
        block_body: model.body_id("block1")?,
        table_geom: model.geom_id("table")?,
    };
    let mut batch = Batch::with_loops(model, build_loop)
        .envs(ENVS)
        .keyframe("home")
        .seed(2026)
        .init(init)
        .after_step(OBSERVATION, move |step| observe(ids, step))
        .auto_reset(true)
        .threads(2)
        .build()?;
    let dim = batch.action_dim();
    // The posture each environment is asked to hold, and where it puts the
    // flange (found by putting the arm there once).
    let postures: Vec<Vec<f64>> = (0..ENVS)
        .map(|i| {
            let home = &batch.env(i).expect("environment").sim().qpos()[..dim];
            home.iter()
                .enumerate()
                .map(|(j, q)| q + 0.3 * ((i + 2 * j) as f64).sin())
                .collect()
        })
        .collect();
    let goals = goal_positions(&postures)?;
    let mut actions = vec![0.0; ENVS * dim];
    for (row, posture) in actions.chunks_mut(dim).zip(&postures) {
        row.copy_from_slice(posture);
    }
    let mut observations = vec![0.0; ENVS * OBSERVATION];
    let (mut terminated, mut truncated) = (vec![false; ENVS], vec![false; ENVS]);
    let mut rewards = vec![Vec::new(); ENVS];
    let mut episodes_ended = 0;
    let mut block_support = vec![0.0; ENVS];
    for _ in 0..STEPS {
        batch.step(&actions)?;
        batch.fill_observations(&mut observations)?;
        batch.fill_episode_ends(&mut terminated, &mut truncated)?;
        for (i, env) in batch.envs().enumerate() {
            // An ended episode's last observation is its final one.
            let obs = match truncated[i] {
                true => env.final_observation(),
                false => &observations[i * OBSERVATION..(i + 1) * OBSERVATION],
            };
            let distance = (0..3).map(|k| (obs[k] - goals[i][k]).powi(2)).sum::<f64>();
            rewards[i].push(-distance.sqrt());
            block_support[i] = obs[6];
        }
        episodes_ended += truncated.iter().filter(|t| **t).count();
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Ok(Outcome {
        observation_dim: batch.observation_dim(),
        action_names: batch.action_names().to_vec(),
        episodes_ended,
        block_support,
        early_reward: rewards.iter().map(|r| mean(&r[..5])).collect(),
        late_reward: rewards
            .iter()
            .map(|r| mean(&r[STEPS - EPISODE / 2..]))
            .collect(),
    })
}

/// Where each posture puts the flange: the arm set there, kinematics run.
fn goal_positions(postures: &[Vec<f64>]) -> Result<Vec<[f64; 3]>> {
    let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7_tabletop.xml"))?;
    let flange = sim.model().body_id("link7")?;
    postures
        .iter()
        .map(|posture| {
            sim.reset_to_keyframe("home")?;
            sim.qpos_mut()[..posture.len()].copy_from_slice(posture);
            sim.refresh_kinematics()?;
            let p = sim.body_pose(flange)?.translation.vector;
            Ok([p.x, p.y, p.z])
        })
        .collect()
}

#[allow(dead_code)]
fn main() -> anyhow::Result<()> {
    let outcome = run()?;
    println!(
        "{ENVS} environments, {STEPS} policy steps, {} episodes ended; observation {} values; \
         action: {}",
        outcome.episodes_ended,
        outcome.observation_dim,
        outcome.action_names.join(", ")
    );
    for i in 0..ENVS {
        println!(
            "env {i}: reward {:+.3} m early, {:+.4} m late; block 1 held up by {:.3} N",
            outcome.early_reward[i], outcome.late_reward[i], outcome.block_support[i]
        );
    }
    Ok(())
}
