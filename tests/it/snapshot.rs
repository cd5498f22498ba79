//! Whole-loop snapshots (`ControlLoop::snapshot`, `restore`, `LoopSnapshot`)
//! and `State` snapshots across loads and processes: a rerun after a
//! restore sends the same controls, bit for bit, on robosuite's default
//! stacks.

use mjcontrol::batch::Batch;
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::{
    Controller, ControllerState, ImpedanceMode, Interpolation, JointVelocityConfig, OscConfig,
};
use mjcontrol::sim::MjSim;
use mjcontrol::{ControlLoop, Error, LoopSnapshot, MjModel, StartState};

use crate::support::{scratch_dir, ASSETS, DATA};

const GRIPPER_MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/mobile_manipulator_gripper.xml"
);

/// The steps compared after a restore.
const RERUN: usize = 50;

/// robosuite's default `robot` config (`panda`: OSC_POSE + GRIP;
/// `pandaomron`: with the torso's JOINT_POSITION, the base's
/// JOINT_VELOCITY and HYBRID_MOBILE_BASE's mode entry) on the gripper
/// model at `home`; `vary` may change its settings first.
fn stack(robot: &str, vary: impl Fn(&mut ControllerConfig)) -> (MjSim, ControlLoop) {
    let mut sim = MjSim::from_xml_path(GRIPPER_MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let mut config =
        ControllerConfig::from_path(format!("{DATA}/robosuite_default_{robot}.json")).unwrap();
    vary(&mut config);
    let control = config.build_loop(&sim, None).unwrap();
    (sim, control)
}

/// The action of policy step `k` of trajectory `seed`: every entry moving
/// (arm deltas, gains, base), the gripper closing and opening by turns,
/// the mode entry flipping.
fn action(control: &ControlLoop, seed: u64, k: usize) -> Vec<f64> {
    let (low, high) = control.action_bounds();
    (0..control.action_dim())
        .map(|i| {
            let phase = (k as f64 * 0.37 + i as f64 * 1.3 + seed as f64 * 2.1).sin();
            let (lo, hi) = (low[i].max(-1.0), high[i].min(1.0));
            let mid = 0.5 * (lo + hi);
            mid + 0.3 * (hi - lo) * phase
        })
        .collect()
}

/// Runs policy steps `from..from + n` of trajectory `seed`; every
/// substep's `data.ctrl`, as bits.
fn run(sim: &mut MjSim, control: &mut ControlLoop, seed: u64, from: usize, n: usize) -> Vec<u64> {
    let mut bits = Vec::new();
    for k in from..from + n {
        let a = action(control, seed, k);
        control
            .policy_step_observed(sim, &a, |_, sim, _| {
                bits.extend(sim.ctrl().iter().map(|c| c.to_bits()))
            })
            .unwrap();
    }
    bits
}

/// The largest difference between two runs' controls.
fn gap(a: &[u64], b: &[u64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (f64::from_bits(*x) - f64::from_bits(*y)).abs())
        .fold(0.0, f64::max)
}

/// 20 steps in, snapshot, `RERUN` steps, restore, the same `RERUN` steps
/// again: the controls agree bit for bit. Restoring the sim's `State`
/// alone (the report) reruns differently.
fn reruns_bit_for_bit(robot: &str, vary: impl Fn(&mut ControllerConfig)) {
    let (mut sim, mut control) = stack(robot, vary);
    run(&mut sim, &mut control, 1, 0, 20);
    let snapshot = control.snapshot(&sim).unwrap();
    let first = run(&mut sim, &mut control, 1, 20, RERUN);
    assert_eq!(first.len(), RERUN * control.substeps() * sim.model().nu());

    control.restore(&mut sim, &snapshot).unwrap();
    assert_eq!(control.policy_steps(), 20);
    let again = run(&mut sim, &mut control, 1, 20, RERUN);
    assert!(
        first == again,
        "{robot}: the rerun differs by {}",
        gap(&first, &again)
    );

    // The physics alone is not enough: the controllers went on from step 70.
    sim.restore_state(snapshot.state()).unwrap();
    let physics_only = run(&mut sim, &mut control, 1, 20, RERUN);
    let g = gap(&first, &physics_only);
    assert!(
        g > 1e-3,
        "{robot}: restoring the physics alone reran within {g}"
    );
}

#[test]
fn loop_snapshot_reruns_robosuites_default_panda_stack_bit_for_bit() {
    reruns_bit_for_bit("panda", |_| {});
}

#[test]
fn loop_snapshot_reruns_robosuites_default_pandaomron_stack_bit_for_bit() {
    reruns_bit_for_bit("pandaomron", |_| {});
}

/// The OSC's interpolators and variable gains, and a joint velocity
/// controller's PID histories, saturation flag and interpolator.
#[test]
fn loop_snapshot_holds_interpolators_variable_gains_and_pid_histories() {
    reruns_bit_for_bit("pandaomron", |config| {
        for part in &mut config.parts {
            if let Some(osc) = part.settings_mut::<OscConfig>() {
                osc.interpolation = Some(Interpolation::Linear);
                osc.impedance_mode = ImpedanceMode::Variable;
            }
        }
    });

    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let mut config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let arm = config.parts[0]
        .settings_mut::<JointVelocityConfig>()
        .unwrap();
    arm.interpolation = Some(Interpolation::Linear);
    arm.kp = 40.0.into(); // saturates the 12 Nm wrist motors now and then
    let mut control = config.build_loop(&sim, None).unwrap();
    run(&mut sim, &mut control, 3, 0, 7);
    let snapshot = control.snapshot(&sim).unwrap();
    let (_, saved) = snapshot.parts().next().unwrap();
    assert!(saved
        .get("pid.window_len", 7)
        .unwrap()
        .iter()
        .all(|&n| n == 5.0));
    let first = run(&mut sim, &mut control, 3, 7, RERUN);
    control.restore(&mut sim, &snapshot).unwrap();
    assert!(first == run(&mut sim, &mut control, 3, 7, RERUN));
}

/// Restored in the middle of another trajectory, into the loop that ran
/// it and into a loop built afresh on another sim of the model: the
/// snapshot's steps run again exactly.
#[test]
fn restore_in_the_middle_of_another_trajectory_reproduces() {
    let (mut sim, mut control) = stack("pandaomron", |_| {});
    run(&mut sim, &mut control, 1, 0, 15);
    let snapshot = control.snapshot(&sim).unwrap();
    let first = run(&mut sim, &mut control, 1, 15, RERUN);

    // Another trajectory from the start, stopped half-way.
    let (mut other_sim, mut other) = stack("pandaomron", |_| {});
    run(&mut other_sim, &mut other, 2, 0, 33);
    other.restore(&mut other_sim, &snapshot).unwrap();
    assert!(first == run(&mut other_sim, &mut other, 1, 15, RERUN));

    // The first loop, 30 steps into trajectory 2 after its own run.
    run(&mut sim, &mut control, 2, 0, 30);
    control.restore(&mut sim, &snapshot).unwrap();
    assert!(first == run(&mut sim, &mut control, 1, 15, RERUN));
}

/// Through JSON onto the model file loaded again (a new `MjModel`, as
/// another process would load it): the same controls, bit for bit. Before
/// snapshots were checked by content, this was "built for model #1 but
/// given a sim of model #2".
#[test]
fn loop_snapshot_restores_through_json_onto_the_model_loaded_again() {
    let (mut sim, mut control) = stack("panda", |_| {});
    run(&mut sim, &mut control, 1, 0, 12);
    let snapshot = control.snapshot(&sim).unwrap();
    let first = run(&mut sim, &mut control, 1, 12, RERUN);
    let json = serde_json::to_string(&snapshot).unwrap();
    drop((sim, control));

    let read: LoopSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(read, snapshot);
    let (mut sim, mut control) = stack("panda", |_| {});
    run(&mut sim, &mut control, 4, 0, 5);
    control.restore(&mut sim, &read).unwrap();
    assert!(first == run(&mut sim, &mut control, 1, 12, RERUN));
}

/// Every number of a state comes back from JSON with the same bits
/// (serde_json's float_roundtrip: without it some last digits differ).
#[test]
fn state_round_trips_through_json_bit_for_bit() {
    let mut sim = MjSim::from_xml_path(GRIPPER_MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let mut x = 0x9e37_79b9_7f4a_7c15_u64;
    for q in sim.qvel_mut() {
        // Finite numbers of every exponent and mantissa.
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let v = f64::from_bits(x);
        *q = if v.is_finite() { v } else { v.to_bits() as f64 };
    }
    let state = sim.state();
    let read: mjcontrol::sim::State =
        serde_json::from_str(&serde_json::to_string(&state).unwrap()).unwrap();
    let bits = |s: &mjcontrol::sim::State| s.qvel().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&read), bits(&state));
    assert_eq!(read, state);
}

/// The test binary runs itself once more, as another process: the child
/// reads a snapshot written here, loads the model itself, restores and
/// reruns, and its controls are the parent's.
#[test]
fn loop_snapshot_restores_in_another_process() {
    let dir = scratch_dir("snapshot", "process");
    let (mut sim, mut control) = stack("pandaomron", |_| {});
    run(&mut sim, &mut control, 1, 0, 9);
    let snapshot = control.snapshot(&sim).unwrap();
    let first = run(&mut sim, &mut control, 1, 9, RERUN);
    std::fs::write(
        dir.join("snapshot.json"),
        serde_json::to_vec(&snapshot).unwrap(),
    )
    .unwrap();
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "snapshot::restore_in_this_process",
            "--ignored",
            "--nocapture",
        ])
        .env("MJCONTROL_SNAPSHOT_DIR", &dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let theirs: Vec<u64> =
        serde_json::from_slice(&std::fs::read(dir.join("ctrl.json")).unwrap()).unwrap();
    assert!(
        first == theirs,
        "the other process's rerun differs by {}",
        gap(&first, &theirs)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The child of [`loop_snapshot_restores_in_another_process`].
#[test]
#[ignore = "run by loop_snapshot_restores_in_another_process in a child process"]
fn restore_in_this_process() {
    let dir = std::path::PathBuf::from(std::env::var_os("MJCONTROL_SNAPSHOT_DIR").unwrap());
    let snapshot: LoopSnapshot =
        serde_json::from_slice(&std::fs::read(dir.join("snapshot.json")).unwrap()).unwrap();
    let (mut sim, mut control) = stack("pandaomron", |_| {});
    control.restore(&mut sim, &snapshot).unwrap();
    let ctrl = run(&mut sim, &mut control, 1, 9, RERUN);
    std::fs::write(dir.join("ctrl.json"), serde_json::to_vec(&ctrl).unwrap()).unwrap();
}

/// The same file loaded twice, or its text loaded from a string: one
/// digest, and a `State` of one restores into the other. Another model's
/// state is refused with an error that says it is a snapshot of another
/// model.
#[test]
fn states_are_checked_by_model_content() {
    let path = format!("{ASSETS}/pendulum.xml");
    let a = MjModel::from_xml_path(&path).unwrap();
    let b = MjModel::from_xml_path(&path).unwrap();
    let c = MjModel::from_xml_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_ne!(a.id(), b.id());
    assert_eq!(a.digest(), b.digest());
    assert_eq!(a.digest(), c.digest());
    assert_eq!(a.digest().to_string().len(), 64);

    let mut one = MjSim::from_xml_path(&path).unwrap();
    one.reset_to_keyframe("tilted").unwrap();
    for _ in 0..50 {
        one.step().unwrap();
    }
    let state = one.state();
    let mut two = MjSim::from_xml_path(&path).unwrap();
    two.restore_state(&state).unwrap();
    for _ in 0..50 {
        one.step().unwrap();
        two.step().unwrap();
    }
    assert_eq!(one.qpos()[0].to_bits(), two.qpos()[0].to_bits());
    let mut into = two.state();
    one.save_state(&mut into).unwrap();

    // Another model: the same sizes, a heavier bob.
    let heavier = std::fs::read_to_string(&path)
        .unwrap()
        .replace("mass=\"1\"", "mass=\"2\"");
    let mut other = MjSim::from_xml_str(&heavier).unwrap();
    assert_ne!(other.model().digest(), a.digest());
    let before = other.state();
    let err = other.restore_state(&state).unwrap_err();
    assert!(matches!(err, Error::SnapshotModel { .. }), "{err:?}");
    let text = err.to_string();
    assert!(
        text.contains("the state is a snapshot of another model"),
        "{text}"
    );
    assert!(text.contains(&state.model_digest().short()), "{text}");
    assert_eq!(other.state(), before);
    assert!(other.save_state(&mut into).is_err());
}

/// A state read from a damaged file: arrays of the wrong length are an
/// error naming the array, and nothing is written.
#[test]
fn a_state_of_the_wrong_shape_is_refused_whole() {
    let mut sim = MjSim::from_xml_path(GRIPPER_MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    let mut json: serde_json::Value = serde_json::to_value(sim.state()).unwrap();
    json["time"] = 7.0.into();
    json["qvel"].as_array_mut().unwrap().pop();
    let damaged: mjcontrol::sim::State = serde_json::from_value(json).unwrap();
    let before = sim.state();
    let err = sim.restore_state(&damaged).unwrap_err();
    assert!(
        err.to_string()
            .contains("qvel has 11 values, the model's 12"),
        "{err}"
    );
    assert_eq!(sim.state(), before);
}

/// Snapshots of another loop, or damaged in their second part (which
/// fails after the first part was restored), change nothing: neither the
/// sim nor any controller.
#[test]
fn a_snapshot_that_does_not_fit_changes_nothing() {
    let (mut sim, mut control) = stack("pandaomron", |_| {});
    run(&mut sim, &mut control, 1, 0, 10);
    let snapshot = control.snapshot(&sim).unwrap();
    run(&mut sim, &mut control, 2, 0, 4);
    let before = control.snapshot(&sim).unwrap();
    let unchanged = |control: &ControlLoop, sim: &MjSim| control.snapshot(sim).unwrap() == before;

    // Another loop: the Panda stack has no torso or base.
    let (panda_sim, panda) = stack("panda", |_| {});
    let err = control
        .restore(&mut sim, &panda.snapshot(&panda_sim).unwrap())
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("it is of a loop with parts [right, right_gripper]"),
        "{err}"
    );
    assert!(unchanged(&control, &sim));

    // The gripper's state one value short: the arm was restored first.
    let mut json = serde_json::to_value(&snapshot).unwrap();
    let parts = json["parts"].as_array_mut().unwrap();
    let names: Vec<&str> = parts.iter().map(|p| p["name"].as_str().unwrap()).collect();
    let grip = names.iter().position(|n| *n == "right_gripper").unwrap();
    assert!(grip > 0);
    parts[grip]["controller"]["values"]["current_action"]
        .as_array_mut()
        .unwrap()
        .pop();
    let damaged: LoopSnapshot = serde_json::from_value(json).unwrap();
    let err = control.restore(&mut sim, &damaged).unwrap_err();
    let text = err.chain();
    assert!(text.contains("part \"right_gripper\""), "{text}");
    assert!(
        text.contains("\"current_action\" has 1 values, this controller's 2"),
        "{text}"
    );
    assert!(unchanged(&control, &sim));

    // A snapshot of another model.
    let mut arm = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let arm_loop = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json"))
        .unwrap()
        .build_loop(&arm, None)
        .unwrap();
    let err = control
        .restore(&mut sim, &arm_loop.snapshot(&arm).unwrap())
        .unwrap_err();
    assert!(matches!(err, Error::SnapshotModel { .. }), "{err:?}");
    assert!(unchanged(&control, &sim));
    // And a sim of another model than the loop's.
    assert!(matches!(
        control.restore(&mut arm, &snapshot),
        Err(Error::ModelMismatch { .. })
    ));

    control.restore(&mut sim, &snapshot).unwrap();
    assert_eq!(control.snapshot(&sim).unwrap(), snapshot);
}

/// A user's controller that keeps nothing needs no code: the default
/// saves an empty state and restores only an empty one of its name.
#[test]
fn a_stateless_controller_needs_nothing_and_refuses_state() {
    struct Hold(Vec<usize>);
    impl Controller for Hold {
        fn actuators(&self) -> &[usize] {
            &self.0
        }
        fn control_dim(&self) -> usize {
            0
        }
        fn set_goal(&mut self, _: &MjSim, _: &[f64]) -> mjcontrol::Result<()> {
            Ok(())
        }
        fn compute(&mut self, sim: &MjSim, ctrl: &mut [f64]) -> mjcontrol::Result<()> {
            ctrl[0] = -sim.qvel()[0];
            Ok(())
        }
        fn reset(&mut self, _: &MjSim) -> mjcontrol::Result<()> {
            Ok(())
        }
    }
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    let mut control = ControlLoop::builder()
        .part("hold", Hold(vec![0]))
        .control_freq(20.0)
        .build(&sim)
        .unwrap();
    control.policy_step(&mut sim, &[]).unwrap();
    let snapshot = control.snapshot(&sim).unwrap();
    assert!(snapshot
        .parts()
        .all(|(_, s)| s.is_empty() && s.controller() == "CUSTOM"));
    control.restore(&mut sim, &snapshot).unwrap();

    let mut hold = Hold(vec![0]);
    let mut state = ControllerState::new("CUSTOM");
    state.insert("goal", &[1.0]);
    let err = hold.restore_state(&state).unwrap_err().to_string();
    assert!(err.contains("keeps no state"), "{err}");
    let err = hold
        .restore_state(&ControllerState::new("GRIP"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("is of a \"GRIP\" controller"), "{err}");
}

/// One environment of a batch snapshotted and restored: it reruns bit for
/// bit, and the others are untouched; another environment restored from
/// it follows the same trajectory.
#[test]
fn batch_snapshots_and_restores_one_environment() {
    let model = MjModel::from_xml_path(GRIPPER_MODEL).unwrap();
    let config =
        ControllerConfig::from_path(format!("{DATA}/robosuite_default_pandaomron.json")).unwrap();
    let mut batch = Batch::builder(model, config)
        .envs(3)
        .keyframe("home")
        .threads(2)
        .build()
        .unwrap();
    let dim = batch.action_dim();
    let actions = |k: usize| -> Vec<f64> {
        (0..3 * dim)
            .map(|i| 0.4 * ((k * 7 + i) as f64 * 0.61).sin())
            .collect()
    };
    let ctrl_bits = |batch: &Batch, i: usize| -> Vec<u64> {
        batch
            .env(i)
            .unwrap()
            .sim()
            .ctrl()
            .iter()
            .map(|c| c.to_bits())
            .collect()
    };
    for k in 0..8 {
        batch.step(&actions(k)).unwrap();
    }
    let snapshot = batch.snapshot_env(1).unwrap();
    let mut first = Vec::new();
    for k in 8..8 + RERUN {
        batch.step(&actions(k)).unwrap();
        first.push(ctrl_bits(&batch, 1));
    }
    let env0 = batch.snapshot_env(0).unwrap();
    batch.restore_env(1, &snapshot).unwrap();
    assert_eq!(batch.snapshot_env(0).unwrap(), env0);
    assert_eq!(batch.env(1).unwrap().control().policy_steps(), 8);

    // Environment 2 gets environment 1's snapshot and its row of actions.
    batch.restore_env(2, &snapshot).unwrap();
    for (n, k) in (8..8 + RERUN).enumerate() {
        let mut a = actions(k);
        let (row1, row2) = (dim..2 * dim, 2 * dim..3 * dim);
        let copy = a[row1].to_vec();
        a[row2].copy_from_slice(&copy);
        batch.step(&a).unwrap();
        assert!(
            ctrl_bits(&batch, 1) == first[n],
            "environment 1 at step {k}"
        );
        assert!(
            ctrl_bits(&batch, 2) == first[n],
            "environment 2 at step {k}"
        );
    }

    assert!(matches!(
        batch.restore_env(3, &snapshot),
        Err(mjcontrol::batch::BatchError::Batch(
            Error::NoSuchEnvironment { .. }
        ))
    ));
    assert!(batch.snapshot_env(3).is_err());

    // A batch that starts from the snapshot: every environment, at
    // construction and after each reset, is the snapshot (its physics, its
    // controllers, its step count) after `mj_forward` (as every start
    // state), and steps as environment 1 does from there.
    batch.restore_env(1, &snapshot).unwrap();
    batch.env_mut(1).unwrap().sim_mut().forward().unwrap();
    let mut forwarded = Vec::new();
    for k in 8..8 + RERUN {
        batch.step(&actions(k)).unwrap();
        forwarded.push(ctrl_bits(&batch, 1));
    }
    let config =
        ControllerConfig::from_path(format!("{DATA}/robosuite_default_pandaomron.json")).unwrap();
    let mut from = Batch::builder(batch.model().clone(), config)
        .envs(2)
        .start(StartState::Snapshot(snapshot.clone()))
        .threads(2)
        .build()
        .unwrap();
    for round in 0..2 {
        for i in 0..2 {
            let got = from.snapshot_env(i).unwrap();
            assert_eq!(got.state().qpos(), snapshot.state().qpos(), "env {i}");
            assert_eq!(got.policy_steps(), 8);
            assert!(got.parts().eq(snapshot.parts()), "env {i}, round {round}");
        }
        for (n, k) in (8..8 + RERUN).enumerate() {
            let row1 = actions(k)[dim..2 * dim].to_vec();
            from.step(&row1.repeat(2)).unwrap();
            for i in 0..2 {
                assert!(ctrl_bits(&from, i) == forwarded[n], "env {i} at step {k}");
            }
        }
        from.reset().unwrap();
    }
}
