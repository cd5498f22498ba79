//! The batch against lone runs on real physics: every environment's
//! trajectory bit-identical to the same environment run alone through
//! `ControllerConfig::build_loop` + `policy_step`, whatever the thread
//! count; failures isolated by index; resets; the state buffers.

// Reference trajectories read best indexed by (environment, step).
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use mjcontrol::batch::{episode_seed, Batch, BatchError, EnvEpisode, EnvStep};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::JointVelocityConfig;
use mjcontrol::sim::{MjModel, MjSim};
use mjcontrol::Error;

use crate::support::{self, Panicky, ASSETS};

fn arm_model() -> Arc<MjModel> {
    Arc::new(MjModel::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap())
}

fn arm_config() -> ControllerConfig {
    ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap()
}

/// Environment `i`'s kp.
fn kp(i: usize) -> f64 {
    1.0 + 0.75 * i as f64
}

fn set_kp(i: usize, config: &mut ControllerConfig) {
    match config.parts[0].settings_mut::<JointVelocityConfig>() {
        Some(arm) => arm.kp = kp(i).into(),
        None => panic!("not an arm: {:?}", config.parts[0]),
    }
}

/// Environment `i`'s first episode, as the batch's `init` sees it.
fn start(i: usize) -> EnvEpisode {
    EnvEpisode {
        index: i,
        episode: 0,
        seed: episode_seed(0, i, 0),
    }
}

/// Environment `i`'s start: `home`, joint 2 moved by 0.01 i.
fn nudge(start: EnvEpisode, sim: &mut MjSim) -> mjcontrol::Result<()> {
    sim.qpos_mut()[1] += 0.01 * start.index as f64;
    Ok(())
}

/// Environment `i`'s action at policy step `k`.
fn action(i: usize, k: usize) -> [f64; 7] {
    std::array::from_fn(|j| (0.3 * (k + 2 * i + j) as f64).sin() * 0.8)
}

fn actions(n: usize, k: usize) -> Vec<f64> {
    (0..n).flat_map(|i| action(i, k)).collect()
}

fn arm_batch(n: usize, threads: usize) -> Batch {
    Batch::builder(arm_model(), arm_config())
        .envs(n)
        .keyframe("home")
        .init(nudge)
        .vary_config(set_kp)
        .threads(threads)
        .build()
        .unwrap()
}

/// The error and its causes, `a: b: c`.
fn chain(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut cause = err.source();
    while let Some(e) = cause {
        text = format!("{text}: {e}");
        cause = e.source();
    }
    text
}

/// qpos, qvel and ctrl as bits.
type State = (Vec<u64>, Vec<u64>, Vec<u64>);

fn state(sim: &MjSim) -> State {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
    (bits(sim.qpos()), bits(sim.qvel()), bits(sim.ctrl()))
}

/// Environment `i` alone: its own model, sim and loop, `steps` policy
/// steps; the state after each.
fn solo(i: usize, steps: usize) -> Vec<State> {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    nudge(start(i), &mut sim).unwrap();
    sim.forward().unwrap();
    let mut config = arm_config();
    set_kp(i, &mut config);
    let mut control = config.build_loop(&sim, None).unwrap();
    (0..steps)
        .map(|k| {
            control.policy_step(&mut sim, &action(i, k)).unwrap();
            state(&sim)
        })
        .collect()
}

#[test]
fn every_environment_matches_its_lone_run_whatever_the_threads() {
    const N: usize = 6;
    const STEPS: usize = 12;
    let reference: Vec<Vec<State>> = (0..N).map(|i| solo(i, STEPS)).collect();
    // The gains differ, so the environments do too.
    assert_ne!(reference[0][STEPS - 1], reference[1][STEPS - 1]);
    for threads in [1, 2, 3, 4] {
        let mut batch = arm_batch(N, threads);
        assert_eq!(batch.threads(), threads);
        assert_eq!((batch.num_envs(), batch.action_dim()), (N, 7));
        for k in 0..STEPS {
            batch.step(&actions(N, k)).unwrap();
            for (i, env) in batch.envs().enumerate() {
                assert_eq!(env.index(), i);
                assert_eq!(
                    state(env.sim()),
                    reference[i][k],
                    "env {i}, step {k}, {threads} threads"
                );
                assert_eq!(env.control().policy_steps(), k + 1);
            }
        }
    }
}

#[test]
fn more_threads_than_environments_use_one_per_environment() {
    let mut batch = arm_batch(2, 8);
    assert_eq!(batch.threads(), 2);
    batch.step(&actions(2, 0)).unwrap();
    assert_eq!(state(batch.env(1).unwrap().sim()), solo(1, 1)[0]);
}

#[test]
fn a_nan_action_fails_its_environment_only_until_it_is_reset() {
    const N: usize = 4;
    let reference: Vec<Vec<State>> = (0..N).map(|i| solo(i, 8)).collect();
    let mut batch = arm_batch(N, 2);
    for k in 0..3 {
        batch.step(&actions(N, k)).unwrap();
    }
    let mut bad = actions(N, 3);
    bad[2 * 7 + 4] = f64::NAN;
    let Err(BatchError::Envs(failures)) = batch.step(&bad) else {
        panic!("the NaN action was taken");
    };
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0].index, 2);
    assert!(
        matches!(failures[0].error.root(), Error::NonFinite { index: 4, .. }),
        "{:?}",
        failures[0].error
    );
    let err = BatchError::Envs(failures);
    assert_eq!(err.to_string(), "1 environment failed (2)");
    assert_eq!(
        chain(&err),
        "1 environment failed (2): environment 2: action: entry 4 is NaN, not a finite number"
    );
    // Later steps skip it (its state is as after step 2: the bad action
    // changed nothing); the others step on.
    for k in 4..8 {
        batch.step(&actions(N, k)).unwrap();
    }
    for i in [0, 1, 3] {
        assert_eq!(state(batch.env(i).unwrap().sim()), reference[i][7]);
    }
    let failed = batch.env(2).unwrap();
    assert_eq!(state(failed.sim()), reference[2][2]);
    assert!(failed.failure().unwrap().contains("not a finite number"));
    assert_eq!(batch.failed().collect::<Vec<_>>(), [2]);

    // Reset: back to its start, then its lone run again.
    batch.reset_env(2).unwrap();
    assert_eq!(batch.failed().count(), 0);
    assert_eq!(batch.env(2).unwrap().control().policy_steps(), 0);
    for k in 0..3 {
        batch.step(&actions(N, k)).unwrap();
        assert_eq!(state(batch.env(2).unwrap().sim()), reference[2][k]);
    }
    // And reset() restarts them all.
    batch.reset().unwrap();
    batch.step(&actions(N, 0)).unwrap();
    for (i, env) in batch.envs().enumerate() {
        assert_eq!(state(env.sim()), reference[i][0]);
    }
}

#[test]
fn a_divergence_fails_its_environment_only() {
    const N: usize = 3;
    let reference: Vec<Vec<State>> = (0..N).map(|i| solo(i, 4)).collect();
    let mut batch = arm_batch(N, 3);
    batch.step(&actions(N, 0)).unwrap();
    batch.env_mut(0).unwrap().sim_mut().qvel_mut()[3] = 1e12;
    let Err(BatchError::Envs(failures)) = batch.step(&actions(N, 1)) else {
        panic!("no divergence");
    };
    assert_eq!(failures.iter().map(|f| f.index).collect::<Vec<_>>(), [0]);
    assert!(matches!(failures[0].error.root(), Error::Unstable { .. }));
    for k in 2..4 {
        batch.step(&actions(N, k)).unwrap();
    }
    for i in 1..N {
        assert_eq!(state(batch.env(i).unwrap().sim()), reference[i][3]);
    }
    batch.reset_env(0).unwrap();
    batch.step(&actions(N, 0)).unwrap();
    assert_eq!(state(batch.env(0).unwrap().sim()), reference[0][0]);
}

/// Two boxes and too small a stack (tests/it/control_loop.rs): mj_step fails
/// once a box touches something (the lower one lands on the plane in the
/// sixth policy step). `init` lifts both boxes high in all environments
/// but 1.
const STACK_XML: &str = r#"<mujoco><size nstack="200"/><option timestep="0.002"/>
  <worldbody><geom type="plane" size="5 5 0.1"/>
    <body pos="0 0 0.5"><joint name="drop" type="slide" axis="0 0 1"/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body pos="0.05 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
  <actuator><motor name="lift" joint="drop" ctrllimited="true" ctrlrange="-1 1"/></actuator></mujoco>"#;

const STACK_CONFIG: &str = r#"{"type": "JOINT_VELOCITY", "joints": ["drop"], "kp": 3.0}"#;

#[test]
fn a_mujoco_error_fails_its_environment_only() {
    let model = Arc::new(MjModel::from_xml_str(STACK_XML).unwrap());
    let config = ControllerConfig::from_json_str(STACK_CONFIG, "stack").unwrap();
    let away = |start: EnvEpisode, sim: &mut MjSim| {
        if start.index != 1 {
            // Both boxes high above: they touch nothing in this test.
            sim.qpos_mut()[0] = 100.0;
            sim.qpos_mut()[3] = 1000.0;
        }
        Ok(())
    };
    let mut batch = Batch::builder(model, config.clone())
        .envs(3)
        .init(away)
        .threads(2)
        .build()
        .unwrap();
    let failures = (0..30).find_map(|_| batch.step(&[0.0; 3]).err());
    let Some(BatchError::Envs(failures)) = failures else {
        panic!("no MuJoCo error: {failures:?}");
    };
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0].index, 1);
    assert!(
        matches!(&failures[0].error, Error::Mujoco { message, .. } if message.contains("Stack overflow")),
        "{:?}",
        failures[0].error
    );
    let failed = batch.env(1).unwrap();
    assert!(failed.sim().poisoned().is_some());
    let steps = failed.control().policy_steps();
    // The others step on, as they would alone.
    for _ in 0..5 {
        batch.step(&[0.0; 3]).unwrap();
    }
    let mut sim = MjSim::from_xml_str(STACK_XML).unwrap();
    away(start(0), &mut sim).unwrap();
    sim.forward().unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    for _ in 0..steps + 6 {
        control.policy_step(&mut sim, &[0.0]).unwrap();
    }
    assert_eq!(state(batch.env(0).unwrap().sim()), state(&sim));
    assert_eq!(state(batch.env(2).unwrap().sim()), state(&sim));
    assert_eq!(batch.env(1).unwrap().control().policy_steps(), steps);
    // A reset clears the poison.
    batch.reset_env(1).unwrap();
    assert!(batch.env(1).unwrap().sim().poisoned().is_none());
    batch.step(&[0.0; 3]).unwrap();
}

#[test]
fn actions_of_the_wrong_length_step_nothing() {
    let mut batch = arm_batch(3, 2);
    let err = batch.step(&[0.0; 20]).unwrap_err();
    assert!(
        matches!(
            err,
            BatchError::Batch(Error::WrongLength {
                expected: 21,
                got: 20,
                ..
            })
        ),
        "{err:?}"
    );
    assert!(batch.envs().all(|e| e.sim().time() == 0.0));
}

#[test]
fn fill_state_copies_every_environment_and_checks_lengths() {
    const N: usize = 3;
    let mut batch = arm_batch(N, 2);
    for k in 0..2 {
        batch.step(&actions(N, k)).unwrap();
    }
    let (nq, nv, nu) = (7, 7, 7);
    let (mut qpos, mut qvel, mut ctrl) = (vec![0.0; N * nq], vec![0.0; N * nv], vec![0.0; N * nu]);
    batch.fill_state(&mut qpos, &mut qvel, &mut ctrl).unwrap();
    for (i, reference) in (0..N).map(|i| (i, solo(i, 2))) {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let row = i * 7..(i + 1) * 7;
        assert_eq!(
            (
                bits(&qpos[row.clone()]),
                bits(&qvel[row.clone()]),
                bits(&ctrl[row])
            ),
            reference[1],
            "env {i}"
        );
    }
    let mut short = vec![-1.0; N * nv - 1];
    let err = batch
        .fill_state(&mut qpos, &mut short, &mut ctrl)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "batch qvel buffer (3 environments × 7): expected 21 values, got 20"
    );
    let mut fresh = vec![-1.0; N * nq];
    let err = batch.fill_state(&mut fresh, &mut short, &mut ctrl);
    assert!(err.is_err());
    assert!(fresh.iter().all(|&x| x == -1.0), "written before the check");
    // An environment whose sim was replaced by another model's is an error
    // (it panicked on the slice lengths), and nothing is written.
    let pendulum = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/pendulum.xml");
    *batch.env_mut(1).unwrap().sim_mut() = MjSim::from_xml_path(pendulum).unwrap();
    let mut qvel = vec![-1.0; N * nv];
    let err = batch
        .fill_state(&mut fresh, &mut qvel, &mut ctrl)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("environment 1") && err.contains("another model"),
        "{err}"
    );
    assert!(
        fresh.iter().chain(&qvel).all(|&x| x == -1.0),
        "nothing written"
    );
}

#[test]
fn builder_errors_name_what_is_wrong() {
    let build = |b: mjcontrol::batch::BatchBuilder| b.build().unwrap_err().to_string();
    let builder = || Batch::builder(arm_model(), arm_config());
    assert!(build(builder().envs(0)).contains("no environments"));
    assert!(build(builder().threads(0)).contains("0 threads"));
    let unknown = build(builder().keyframe("nowhere"));
    assert!(unknown.contains("\"home\""), "{unknown}");
    assert!(build(builder().keyframe(3)).contains("keyframe index 3"));
    // A config that cannot be built, and one that changes the action's
    // length, fail by environment.
    let err = builder()
        .envs(3)
        .vary_config(|i, c| {
            if i == 2 {
                if let Some(arm) = c.parts[0].settings_mut::<JointVelocityConfig>() {
                    arm.kp = (-1.0).into();
                }
            }
        })
        .build()
        .unwrap_err();
    let BatchError::Envs(failures) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(failures[0].index, 2);
    assert!(err.to_string().contains("(2)"));
    let err = builder()
        .envs(2)
        .vary_config(|i, c| {
            if i == 1 {
                c.parts[0].drives = Some(mjcontrol::config::Drives::Joints(vec!["joint1".into()]));
            }
        })
        .build()
        .unwrap_err();
    let chain = chain(&err);
    assert!(
        chain.contains("environment 1's action has 1 values"),
        "{chain}"
    );
    let mut batch = builder().envs(2).threads(1).build().unwrap();
    assert!(batch
        .reset_env(2)
        .unwrap_err()
        .to_string()
        .contains("no environment 2: the batch has 2 (0 to 1)"));
}

#[test]
fn the_mobile_manipulator_matches_its_lone_run() {
    let model =
        Arc::new(MjModel::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap());
    let config =
        ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json")).unwrap();
    let act = |i: usize, k: usize| -> [f64; 10] {
        std::array::from_fn(|j| (0.2 * (k + 3 * i + j) as f64).cos() * 0.6)
    };
    let mut batch = Batch::builder(Arc::clone(&model), config.clone())
        .envs(3)
        .keyframe("home")
        .threads(2)
        .build()
        .unwrap();
    for k in 0..5 {
        let a: Vec<f64> = (0..3).flat_map(|i| act(i, k)).collect();
        batch.step(&a).unwrap();
    }
    for i in 0..3 {
        let mut sim = MjSim::new(Arc::clone(&model)).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let mut control = config.build_loop(&sim, None).unwrap();
        for k in 0..5 {
            control.policy_step(&mut sim, &act(i, k)).unwrap();
        }
        assert_eq!(state(batch.env(i).unwrap().sim()), state(&sim), "env {i}");
    }
}

#[test]
fn a_batch_is_send() {
    fn send<T: Send>() {}
    send::<Batch>();
}

#[test]
fn a_panicking_controller_fails_its_environment_and_the_others_step_on() {
    let config = support::joint1_config("PANICKY", Panicky::default());
    // Two threads: environments 0 and 1 on the worker, 2 and 3 here; 1
    // panics, so 0 before it and 2, 3 on the other thread must step.
    let mut batch = Batch::builder(arm_model(), config)
        .envs(4)
        .keyframe("home")
        .vary_config(|i, c| c.parts[0].settings_mut::<Panicky>().unwrap().panic = i == 1)
        .control_freq(20.0)
        .threads(2)
        .build()
        .unwrap();
    let err = batch.step(&[0.0; 4]).unwrap_err();
    let BatchError::Envs(failures) = &err else {
        panic!("{err:?}")
    };
    assert_eq!(failures.len(), 1);
    assert_eq!(failures[0].index, 1);
    assert!(
        matches!(&failures[0].error.root(), Error::Panicked { message, .. } if message == "told to panic"),
        "{:?}",
        failures[0].error
    );
    assert_eq!(batch.failed().collect::<Vec<_>>(), [1]);
    for i in [0, 2, 3] {
        let time = batch.env(i).unwrap().sim().time();
        assert!((time - 0.05).abs() < 1e-12, "env {i} at {time}");
    }
    // The failed environment is skipped from now on; the others go on.
    batch.step(&[0.0; 4]).unwrap();
    assert!((batch.env(3).unwrap().sim().time() - 0.1).abs() < 1e-12);
}

/// A user's own controller: a PD pull of every joint to a set point the
/// action gives, `ctrl = kp (a - q) - kd qd`, in velocity units clipped by
/// the loop (the arm's actuators are velocity servos).
struct PullTo {
    joints: mjcontrol::controllers::JointSet,
    kp: f64,
    target: Vec<f64>,
}

impl mjcontrol::controllers::Controller for PullTo {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        self.joints.len()
    }
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> mjcontrol::Result<()> {
        self.target.copy_from_slice(action);
        Ok(())
    }
    fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> mjcontrol::Result<()> {
        for ((c, joint), t) in ctrl.iter_mut().zip(&self.joints).zip(&self.target) {
            *c = self.kp * (t - sim.qpos()[joint.qpos]);
        }
        Ok(())
    }
    fn reset(&mut self, _: &MjSim) -> mjcontrol::Result<()> {
        self.target.fill(0.0);
        Ok(())
    }
}

const JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];

/// A 20 Hz loop of [`PullTo`] on `joints` at gain `kp`.
fn pull_loop_on(
    sim: &MjSim,
    joints: &[&str],
    kp: f64,
) -> mjcontrol::Result<mjcontrol::ControlLoop> {
    let joints = mjcontrol::controllers::JointSet::from_joint_names(sim, joints)?;
    let n = joints.len();
    mjcontrol::ControlLoop::builder()
        .control_freq(20.0)
        .part(
            "arm",
            PullTo {
                joints,
                kp,
                target: vec![0.0; n],
            },
        )
        .build(sim)
}

/// Environment `i`'s loop: the arm's seven joints at gain `1 + i`.
fn pull_loop(i: usize, sim: &MjSim) -> mjcontrol::Result<mjcontrol::ControlLoop> {
    pull_loop_on(sim, &JOINTS, 1.0 + i as f64)
}

#[test]
fn a_factory_runs_a_users_own_controller_as_a_lone_loop_would() {
    let model = arm_model();
    let mut batch = Batch::with_loops(Arc::clone(&model), pull_loop)
        .envs(3)
        .keyframe("home")
        .threads(2)
        .build()
        .unwrap();
    let mut lone = Vec::new();
    for i in 0..3 {
        let mut sim = MjSim::new(Arc::clone(&model)).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let control = pull_loop(i, &sim).unwrap();
        lone.push((sim, control));
    }
    for k in 0..20 {
        batch.step(&actions(3, k)).unwrap();
        for (i, (sim, control)) in lone.iter_mut().enumerate() {
            control.policy_step(sim, &action(i, k)).unwrap();
        }
    }
    for (i, (sim, _)) in lone.iter().enumerate() {
        assert_eq!(
            state(batch.env(i).unwrap().sim()),
            state(sim),
            "environment {i}"
        );
    }
    // Each pulled its joints at its own gain: the environments differ.
    let q = |i: usize| batch.env(i).unwrap().sim().qpos()[0];
    assert_ne!(q(2), q(0));
}

#[test]
fn factory_errors_are_the_batchs_and_name_the_environment() {
    let model = arm_model();
    // A setting that only a config can take.
    let err = Batch::with_loops(Arc::clone(&model), pull_loop)
        .vary_config(set_kp)
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("vary_config"), "{err}");
    let err = Batch::with_loops(Arc::clone(&model), pull_loop)
        .control_freq(10.0)
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("control_freq"), "{err}");
    // A loop of another model, a loop of another action length, a factory
    // that fails and one that panics.
    let other = arm_model();
    let err = Batch::with_loops(Arc::clone(&model), |_, _| {
        let sim = MjSim::new(Arc::clone(&other))?;
        pull_loop(0, &sim)
    })
    .build()
    .unwrap_err();
    assert!(chain(&err).contains("model"), "{}", chain(&err));
    let err = Batch::with_loops(Arc::clone(&model), |i, sim| {
        pull_loop_on(sim, &JOINTS[..7 - i], 1.0)
    })
    .envs(2)
    .build()
    .unwrap_err();
    assert!(chain(&err).contains("environment 1"), "{}", chain(&err));
    let err = Batch::with_loops(Arc::clone(&model), |_, sim| {
        mjcontrol::controllers::JointSet::from_joint_names(sim, &["no_such_joint"])?;
        unreachable!()
    })
    .build()
    .unwrap_err();
    assert!(chain(&err).contains("no_such_joint"), "{}", chain(&err));
    let err = Batch::with_loops(model, |_, _| panic!("my factory broke"))
        .build()
        .unwrap_err();
    assert!(chain(&err).contains("my factory broke"), "{}", chain(&err));
}

#[test]
fn init_gets_each_episodes_index_count_and_a_reproducible_seed() {
    use std::sync::Mutex;
    let seen = Arc::new(Mutex::new(Vec::new()));
    let run = |seed: u64| {
        seen.lock().unwrap().clear();
        let log = Arc::clone(&seen);
        let mut batch = Batch::builder(arm_model(), arm_config())
            .envs(3)
            .keyframe("home")
            .seed(seed)
            .init(move |start, sim| {
                log.lock().unwrap().push(start);
                // A start drawn from the seed: reproducible per episode.
                sim.qpos_mut()[0] = (start.seed % 1000) as f64 * 1e-3;
                Ok(())
            })
            .threads(2)
            .build()
            .unwrap();
        batch.reset_env(1).unwrap();
        batch.reset().unwrap();
        let q0: Vec<f64> = batch.envs().map(|e| e.sim().qpos()[0]).collect();
        (
            seen.lock().unwrap().clone(),
            q0,
            batch.env(1).unwrap().episode(),
        )
    };
    let (starts, q0, episode) = run(7);
    let expected: Vec<(usize, u64)> = vec![(0, 0), (1, 0), (2, 0), (1, 1), (0, 1), (1, 2), (2, 1)];
    let got: Vec<(usize, u64)> = starts.iter().map(|s| (s.index, s.episode)).collect();
    assert_eq!(got, expected);
    assert!(starts
        .iter()
        .all(|s| s.seed == episode_seed(7, s.index, s.episode)));
    assert_eq!(episode, 2);
    // The same batch seed gives the same starts; another gives others.
    assert_eq!(run(7).1, q0);
    assert_ne!(run(8).1, q0);
    let mut seeds: Vec<u64> = (0..4)
        .flat_map(|i| (0..4).map(move |e| episode_seed(7, i, e)))
        .collect();
    seeds.sort();
    seeds.dedup();
    assert_eq!(seeds.len(), 16, "neighbouring episodes get different seeds");
}

/// Observations: joint 1's position and velocity; the episode is cut short
/// after 5 policy steps.
fn observe(step: &mut EnvStep<'_>) -> mjcontrol::Result<()> {
    step.observation[0] = step.sim.qpos()[0];
    step.observation[1] = step.sim.qvel()[0];
    step.truncated = step.control.policy_steps() == 5;
    if step.episode.index == 2 && step.control.policy_steps() == 3 && step.episode.episode == 0 {
        step.terminated = true;
    }
    Ok(())
}

#[test]
fn after_step_writes_observations_on_the_workers_and_auto_reset_starts_the_next_episode() {
    use std::sync::Mutex;
    let threads_seen = Arc::new(Mutex::new(std::collections::BTreeSet::new()));
    let log = Arc::clone(&threads_seen);
    let mut batch = Batch::builder(arm_model(), arm_config())
        .envs(3)
        .keyframe("home")
        .init(nudge)
        .after_step(2, move |step| {
            if !step.after_reset {
                let name = std::thread::current().name().unwrap_or("").to_owned();
                log.lock().unwrap().insert((step.episode.index, name));
            }
            observe(step)
        })
        .auto_reset(true)
        .threads(2)
        .build()
        .unwrap();
    assert_eq!(batch.observation_dim(), 2);
    let mut obs = vec![f64::NAN; 6];
    batch.fill_observations(&mut obs).unwrap();
    // The first observation of each episode: the start state.
    for i in 0..3 {
        assert_eq!(obs[2 * i], batch.env(i).unwrap().sim().qpos()[0]);
        assert_eq!(obs[2 * i + 1], 0.0);
    }
    let (mut terminated, mut truncated) = ([false; 3], [false; 3]);
    let mut last = [0.0; 3];
    for k in 0..5 {
        batch.step(&actions(3, k)).unwrap();
        batch
            .fill_episode_ends(&mut terminated, &mut truncated)
            .unwrap();
        batch.fill_observations(&mut obs).unwrap();
        let env2 = batch.env(2).unwrap();
        if k == 2 {
            // Environment 2 ended (terminated) at its 3rd step and restarted.
            assert_eq!((terminated, truncated), ([false, false, true], [false; 3]));
            assert_eq!(env2.episode(), 1);
            // Its last observation was of a moving arm, the new one at rest.
            assert_ne!(env2.final_observation()[0], last[2]);
            assert_ne!(env2.final_observation()[1], 0.0);
            assert_eq!(obs[5], 0.0);
            assert_eq!(obs[4], env2.sim().qpos()[0], "the new episode's first");
            assert_eq!(env2.control().policy_steps(), 0);
        }
        for i in 0..3 {
            last[i] = obs[2 * i];
        }
    }
    // Environments 0 and 1 were cut short at their 5th step; 2 is 2 steps
    // into its second episode.
    assert_eq!((terminated, truncated), ([false; 3], [true, true, false]));
    for i in 0..2 {
        let env = batch.env(i).unwrap();
        assert_eq!(env.episode(), 1);
        assert_ne!(env.final_observation()[0], obs[2 * i]);
        assert_eq!(obs[2 * i], env.sim().qpos()[0]);
        assert_eq!(obs[2 * i + 1], 0.0, "at rest at the start");
    }
    assert_eq!(batch.env(2).unwrap().control().policy_steps(), 2);
    // Environment 0 (the first shard) was stepped on a worker thread, 2
    // (the last shard) on this one.
    let seen = threads_seen.lock().unwrap().clone();
    assert!(seen
        .iter()
        .any(|(i, t)| *i == 0 && t.starts_with("mjcontrol-batch-")));
    assert!(seen
        .iter()
        .all(|(i, t)| *i != 2 || !t.starts_with("mjcontrol-batch-")));
    // Wrong buffer lengths are errors.
    assert!(batch.fill_observations(&mut [0.0; 5]).is_err());
    assert!(batch
        .fill_episode_ends(&mut [false; 2], &mut [false; 3])
        .is_err());
}

#[test]
fn a_failing_or_panicking_hook_fails_its_environment_only() {
    let mut batch = Batch::builder(arm_model(), arm_config())
        .envs(3)
        .keyframe("home")
        .after_step(0, |step| match (step.after_reset, step.episode.index) {
            // The user's own error type, kept as the source.
            (false, 0) => Err(mjcontrol::Error::user(
                "my observation",
                std::io::Error::other("my hook refused"),
            )),
            (false, 1) => panic!("my hook panicked"),
            _ => Ok(()),
        })
        .threads(2)
        .build()
        .unwrap();
    let Err(BatchError::Envs(failures)) = batch.step(&actions(3, 0)) else {
        panic!("the hooks did not fail");
    };
    let indexes: Vec<usize> = failures.iter().map(|f| f.index).collect();
    assert_eq!(indexes, [0, 1]);
    assert!(chain(&failures[0]).contains("my observation failed: my hook refused"));
    assert!(chain(&failures[1]).contains("my hook panicked"));
    assert_eq!(batch.env(2).unwrap().control().policy_steps(), 1);
}

#[test]
fn action_bounds_and_names_come_from_the_parts() {
    let batch = Batch::builder(arm_model(), arm_config()).build().unwrap();
    let control = batch.env(0).unwrap().control();
    let (low, high) = batch.action_bounds();
    assert_eq!((low.len(), batch.action_names().len()), (7, 7));
    let (lo, hi) = control.parts()[0].controller().control_limits().unwrap();
    assert_eq!((low, high), (lo, hi));
    assert!(batch.action_names()[0].starts_with(&format!("{}: ", control.parts()[0].name())));
    assert!(
        batch.action_names()[0].contains("joint1"),
        "{:?}",
        batch.action_names()
    );
    // A part that states no limits is unbounded.
    let batch = Batch::with_loops(arm_model(), pull_loop).build().unwrap();
    assert!(batch
        .action_bounds()
        .0
        .iter()
        .all(|v| *v == f64::NEG_INFINITY));
    assert_eq!(batch.action_names()[6], "arm: entry 6");
}

/// Sizes that no memory holds are an error naming them, not a "capacity
/// overflow" panic.
#[test]
fn impossible_sizes_are_errors_not_panics() {
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let err = Batch::builder(arm_model(), config.clone())
        .envs(usize::MAX)
        .threads(1)
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("cannot be held in memory"), "{err}");
    let err = Batch::builder(arm_model(), config)
        .envs(2)
        .after_step(usize::MAX, |_| Ok(()))
        .threads(1)
        .build()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("observation values") && err.contains("cannot be held"),
        "{err}"
    );
}
