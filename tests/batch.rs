//! The batch against lone runs on real physics: every environment's
//! trajectory bit-identical to the same environment run alone through
//! `ControllerConfig::build_loop` + `policy_step`, whatever the thread
//! count; failures isolated by index; resets; the state buffers.
// Reference trajectories read best indexed by (environment, step).
#![allow(clippy::needless_range_loop)]

use std::sync::Arc;

use mjcontrol::batch::{Batch, BatchError};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::JointVelocityConfig;
use mjcontrol::sim::{MjModel, MjSim};
use mjcontrol::Error;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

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

/// Environment `i`'s start: `home`, joint 2 moved by 0.01 i.
fn nudge(i: usize, sim: &mut MjSim) -> mjcontrol::Result<()> {
    sim.qpos_mut()[1] += 0.01 * i as f64;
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
    nudge(i, &mut sim).unwrap();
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

/// Two boxes and too small a stack (tests/control_loop.rs): mj_step fails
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
    let away = |i: usize, sim: &mut MjSim| {
        if i != 1 {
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
    away(0, &mut sim).unwrap();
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
        .contains("has 2 environments"));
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

/// `{"type": "PANICKY"}`: drives joint1 with no torque, or panics in its
/// compute when `panic` is set.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct Panicky {
    panic: bool,
}

struct PanickyController {
    joints: mjcontrol::controllers::JointSet,
    panic: bool,
}

impl mjcontrol::controllers::Controller for PanickyController {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        0
    }
    fn set_goal(&mut self, _: &MjSim, _: &[f64]) -> mjcontrol::Result<()> {
        Ok(())
    }
    fn compute(&mut self, _: &MjSim, ctrl: &mut [f64]) -> mjcontrol::Result<()> {
        assert!(!self.panic, "told to panic");
        ctrl.fill(0.0);
        Ok(())
    }
    fn reset(&mut self, _: &MjSim) -> mjcontrol::Result<()> {
        Ok(())
    }
}

impl mjcontrol::config::ControllerSettings for Panicky {
    const TYPES: &'static [&'static str] = &["PANICKY"];
    const PARTS: &'static [&'static str] = &["right"];
    fn build(
        &self,
        sim: &MjSim,
        part: &mjcontrol::config::PartConfig,
    ) -> mjcontrol::Result<Box<dyn mjcontrol::controllers::Controller>> {
        Ok(Box::new(PanickyController {
            joints: part.joint_set(sim)?,
            panic: self.panic,
        }))
    }
}

#[test]
fn a_panicking_controller_fails_its_environment_and_the_others_step_on() {
    let part = mjcontrol::config::PartConfig::new(
        "right",
        "PANICKY",
        Some(mjcontrol::config::Drives::Joints(vec!["joint1".into()])),
        Panicky::default(),
    )
    .unwrap();
    let config = ControllerConfig {
        parts: vec![part],
        composite: mjcontrol::config::Composite::Basic,
    };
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
    let err = batch.step(&[]).unwrap_err();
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
    batch.step(&[]).unwrap();
    assert!((batch.env(3).unwrap().sim().time() - 0.1).abs() < 1e-12);
}
