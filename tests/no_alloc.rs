//! No heap allocation per policy step after construction: a counting global
//! allocator (per thread, so the test harness's own threads do not count)
//! around 100 policy steps of the arm and of the mobile manipulator, of the
//! gripper, joint position and torque controllers, and of the whole loop
//! robosuite's own default_pandaomron.json builds (OSC_POSE, GRIP, the
//! base, HYBRID_MOBILE_BASE's mode entry), bare and replayed into a trace;
//! and the sim's per-step views and snapshots; the OSC alone with each of
//! its settings.

#[path = "it/support.rs"]
mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::Bounds;
use mjcontrol::controllers::{
    Controller, ImpedanceMode, InputType, Interpolation, JointSet, OperationalSpaceController,
    OscConfig,
};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// Every thread's allocations, for the batch test (which runs alone in a
/// child process, so that only its own threads count).
static ALL_THREADS: AtomicU64 = AtomicU64::new(0);

// SAFETY: defers every call to the system allocator; the counter is a
// const-initialised thread-local Cell, which itself never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        ALL_THREADS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as our caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as our caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        ALL_THREADS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as our caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

use support::ASSETS;

/// Allocations during 100 policy steps (after one warm-up step).
fn count_policy_steps(model: &str, config: &str, action: &[f64]) -> u64 {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    control.policy_step(&mut sim, action).unwrap();
    let before = allocations();
    for k in 0..100 {
        // A different action each step, so every code path of set_goal runs.
        let scale = (k as f64 * 0.1).sin();
        let action: [f64; 10] =
            std::array::from_fn(|i| action.get(i).copied().unwrap_or(0.0) * scale);
        control
            .policy_step(&mut sim, &action[..control.action_dim()])
            .unwrap();
    }
    let counted = allocations() - before;
    assert!((sim.time() - 101.0 * 0.05).abs() < 1e-9);
    counted
}

#[test]
fn policy_steps_do_not_allocate() {
    // The counter sees this thread's allocations: check it works.
    let before = allocations();
    let v = vec![1u8; 16];
    assert_eq!(allocations() - before, 1);
    drop(v);

    let arm = count_policy_steps(
        "arm7.xml",
        "arm.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1],
    );
    assert_eq!(arm, 0, "allocations in 100 arm policy steps");
    let manipulator = count_policy_steps(
        "mobile_manipulator.xml",
        "mobile_manipulator.json",
        &[0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1, 0.5, -0.2, 0.3],
    );
    assert_eq!(
        manipulator, 0,
        "allocations in 100 mobile manipulator policy steps"
    );
}

#[test]
fn replay_into_a_trace_does_not_allocate() {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config =
        ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    let actions: Vec<[f64; 10]> = (0..100)
        .map(|k| std::array::from_fn(|i| ((k + i) as f64 * 0.1).sin() * 0.5))
        .collect();
    let counted = replay_allocations(&mut sim, &mut control, &actions, "mm");
    assert_eq!(counted, 0);
}

/// The first `n` rows of some actions.
struct First<'a, A>(&'a mut A, usize);

impl<A: mjcontrol::replay::Actions> mjcontrol::replay::Actions for First<'_, A> {
    fn next_action(&mut self) -> Option<mjcontrol::Result<&[f64]>> {
        self.1 = self.1.checked_sub(1)?;
        self.0.next_action()
    }
}

#[test]
fn replaying_actions_streamed_from_a_file_does_not_allocate() {
    use mjcontrol::files::ActionsFile;
    use mjcontrol::replay::Replay;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    let path = std::env::temp_dir().join(format!("mjcontrol-stream-{}.csv", std::process::id()));
    let mut text = String::from("j1,j2,j3,j4,j5,j6,j7\n");
    for k in 0..100 {
        let row: Vec<String> = (0..7)
            .map(|i| format!("{:+.6}", ((k + i) as f64 * 0.1).sin() * 0.5))
            .collect();
        text += &(row.join(",") + "\n");
    }
    std::fs::write(&path, text).unwrap();
    let mut stream = ActionsFile::open(&path, 7).unwrap().stream().unwrap();
    let mut replay = Replay::new(&sim, &mut control).unwrap();
    // The header and the first row fill the reader's buffers.
    replay
        .run_actions(&mut sim, &mut First(&mut stream, 1), ())
        .unwrap();
    let before = allocations();
    let summary = replay.run_actions(&mut sim, &mut stream, ()).unwrap();
    assert_eq!(allocations() - before, 0, "allocations in 99 streamed rows");
    assert_eq!(summary.policy_steps, 99);
    std::fs::remove_file(path).unwrap();
}

/// Allocations while `actions[1..]` are replayed into a trace through
/// `control` (the first row, replayed before, fills the writer's buffers).
fn replay_allocations<A: AsRef<[f64]>>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: &[A],
    name: &str,
) -> u64 {
    use mjcontrol::replay::Replay;
    use mjcontrol::trace::TraceWriter;
    let path =
        std::env::temp_dir().join(format!("mjcontrol-alloc-{name}-{}.csv", std::process::id()));
    let mut replay = Replay::new(sim, control).unwrap();
    let mut trace = TraceWriter::create(
        &path,
        sim,
        replay.cmd_columns(),
        mjcontrol::files::Existing::ReplaceFile,
    )
    .unwrap();
    replay.run(sim, &actions[..1], &mut trace).unwrap();
    let before = allocations();
    replay.run(sim, &actions[1..], &mut trace).unwrap();
    let counted = allocations() - before;
    trace.finish().unwrap();
    std::fs::remove_file(path).unwrap();
    counted
}

/// Set in the child process that runs the batch test alone.
const BATCH_CHILD: &str = "MJCONTROL_NO_ALLOC_BATCH_CHILD";

/// Allocations on all threads during 100 batch steps of `n` environments
/// on `threads` threads (after one warm-up step).
fn count_batch_steps(model: &str, config: &str, n: usize, threads: usize) -> u64 {
    use mjcontrol::batch::Batch;
    use mjcontrol::observation::ObservationSpec;
    use mjcontrol::MjModel;
    use std::sync::Arc;
    let model = MjModel::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}")).unwrap();
    // With a hook on every environment writing declared observations, as
    // the Python VectorEnv's: every kind of term but sensors (which these
    // models have none of).
    let (site, body) = match model.site_id("flange") {
        Ok(_) => ("flange", "link7"),
        Err(_) => ("robot0_flange", "mobilebase0_base"),
    };
    let terms = [
        "qpos".to_owned(),
        "qvel".to_owned(),
        "ctrl".to_owned(),
        "joint_pos:".to_owned() + model.joint_name(0).unwrap().as_str(),
        "joint_vel:".to_owned() + model.joint_name(0).unwrap().as_str(),
        format!("site_pos:{site}"),
        format!("site_quat:{site}"),
        format!("body_pos:{body}"),
        format!("body_quat:{body}"),
        format!("contact_force:world:{body}"),
    ];
    let spec = Arc::new(ObservationSpec::new(&model, &terms).unwrap());
    let hook_spec = Arc::clone(&spec);
    let mut batch = Batch::builder(model, config)
        .envs(n)
        .keyframe("home")
        .after_step(spec.dim(), move |step| {
            hook_spec.fill(step.sim, step.observation)?;
            step.reward = step.observation[0];
            step.truncated = step.control.policy_steps() > 1000;
            Ok(())
        })
        .threads(threads)
        .build()
        .unwrap();
    assert_eq!(batch.threads(), threads);
    let dim = batch.action_dim();
    let mut actions = vec![0.1; n * dim];
    batch.step(&actions).unwrap();
    let mut observations = vec![0.0; n * spec.dim()];
    let before = ALL_THREADS.load(Ordering::SeqCst);
    for k in 0..100 {
        for (j, a) in actions.iter_mut().enumerate() {
            *a = ((k * 7 + j) as f64 * 0.1).sin() * 0.5;
        }
        batch.step(&actions).unwrap();
    }
    batch.fill_observations(&mut observations).unwrap();
    let counted = ALL_THREADS.load(Ordering::SeqCst) - before;
    assert!(batch.envs().all(|e| e.control().policy_steps() == 101));
    counted
}

#[test]
fn batch_steps_do_not_allocate_on_any_thread() {
    // The test harness runs tests side by side, whose allocations the
    // process-wide counter would see: run this one alone, in a child.
    if std::env::var_os(BATCH_CHILD).is_none() {
        let name = "batch_steps_do_not_allocate_on_any_thread";
        let child = std::process::Command::new(std::env::current_exe().unwrap())
            .args([name, "--exact", "--test-threads=1", "--nocapture"])
            .env(BATCH_CHILD, "1")
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&child.stdout);
        assert!(
            child.status.success() && stdout.contains("1 passed"),
            "{stdout}{}",
            String::from_utf8_lossy(&child.stderr)
        );
        return;
    }
    // The counter sees other threads' allocations: check it works.
    let before = ALL_THREADS.load(Ordering::SeqCst);
    std::thread::spawn(|| drop(vec![1u8; 16])).join().unwrap();
    assert!(ALL_THREADS.load(Ordering::SeqCst) - before >= 2);

    for threads in [1, 2, 3] {
        let arm = count_batch_steps("arm7.xml", "arm.json", 6, threads);
        assert_eq!(
            arm, 0,
            "allocations in 100 steps of 6 arms on {threads} threads"
        );
    }
    let manipulators = count_batch_steps("mobile_manipulator.xml", "mobile_manipulator.json", 4, 2);
    assert_eq!(
        manipulators, 0,
        "allocations in 100 steps of 4 mobile manipulators on 2 threads"
    );
}

#[test]
fn gripper_policy_steps_do_not_allocate() {
    use mjcontrol::controllers::{
        GripConfig, GripperKind, JointVelocityConfig, JointVelocityController, SimpleGripController,
    };
    use mjcontrol::ControlLoop;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator_gripper.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let joints: Vec<String> = (1..=7).map(|i| format!("robot0_joint{i}")).collect();
    let arm =
        JointVelocityController::new(&sim, &joints, JointVelocityConfig::robosuite_default_json())
            .unwrap();
    let kind = GripperKind::PandaGripper;
    let grip =
        SimpleGripController::for_gripper(&sim, "gripper0_right_", kind, GripConfig::default())
            .unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .part("right_gripper", grip)
        .build(&sim)
        .unwrap();
    let mut action = [0.0; 8];
    control.policy_step(&mut sim, &action).unwrap();
    let before = allocations();
    for k in 0..100 {
        // Closing, holding, opening and a fraction: every path of set_goal.
        action[7] = [1.0, 0.0, -1.0, 0.3][k % 4];
        control.policy_step(&mut sim, &action).unwrap();
    }
    control.reset(&sim).unwrap();
    let part = control
        .parts_mut()
        .iter_mut()
        .find(|p| p.name() == "right_gripper")
        .unwrap();
    part.controller_mut().reset_goal(&sim).unwrap();
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 gripper policy steps"
    );
}

#[test]
fn joint_position_and_torque_policy_steps_do_not_allocate() {
    use mjcontrol::controllers::{
        ImpedanceMode, Interpolation, JointPositionConfig, JointPositionController, JointSet,
        JointTorqueConfig, JointTorqueController,
    };
    use mjcontrol::ControlLoop;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let names = [
        "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
    ];
    let shoulder = JointSet::from_joint_names(&sim, &names[..4]).unwrap();
    let wrist = JointSet::from_joint_names(&sim, &names[4..]).unwrap();
    // Every branch that runs per step: variable gains, limits, interpolation.
    let position = JointPositionConfig {
        impedance_mode: ImpedanceMode::Variable,
        qpos_limits: Some(Bounds {
            min: (-3.0).into(),
            max: 3.0.into(),
        }),
        interpolation: Some(Interpolation::Linear),
        ..JointPositionConfig::robosuite_default_json()
    };
    let torque = JointTorqueConfig {
        interpolation: Some(Interpolation::Linear),
        ..JointTorqueConfig::robosuite_default_json()
    };
    let mut control = ControlLoop::builder()
        .part(
            "right",
            JointPositionController::new(&sim, shoulder, position).unwrap(),
        )
        .part(
            "wrist",
            JointTorqueController::new(&sim, wrist, torque).unwrap(),
        )
        .build(&sim)
        .unwrap();
    let mut action = [0.0; 15];
    control.policy_step(&mut sim, &action).unwrap();
    let before = allocations();
    for k in 0..100 {
        for (j, a) in action.iter_mut().enumerate() {
            *a = ((k * 7 + j) as f64 * 0.1).sin();
        }
        action[..4].fill(1.0); // damping ratios
        action[4..8].fill(50.0); // kp
        control.policy_step(&mut sim, &action).unwrap();
    }
    control.reset(&sim).unwrap();
    for part in control.parts_mut() {
        part.controller_mut().reset_goal(&sim).unwrap();
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 joint position/torque policy steps"
    );
}

/// robosuite's default_pandaomron.json, unchanged, on our robosuite-named
/// mobile manipulator (the torso skipped: the model has none): the loop
/// the config builds, 100 policy steps with every per-step path of its
/// parts (arm deltas, the base, closing / holding / opening / a fraction
/// of the gripper, the mode entry flipping the OSC between "achieved" and
/// "desired" goals), then the same loop replayed into a trace.
#[test]
fn robosuites_pandaomron_default_loop_does_not_allocate() {
    let config = ControllerConfig::from_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/robosuite_default_pandaomron.json"
    ))
    .unwrap();
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator_gripper.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    assert_eq!(config.absent_parts(&sim), ["torso"]);
    let mut control = config.build_loop(&sim, None).unwrap();
    let names: Vec<&str> = control.parts().iter().map(|p| p.name()).collect();
    assert_eq!(names, ["right", "base", "right_gripper"]);
    // Arm (6), base (3), gripper, mode: 11.
    assert_eq!(control.action_dim(), 11);
    let action = |k: usize| -> [f64; 11] {
        let mut a: [f64; 11] = std::array::from_fn(|i| 0.5 * ((k * 7 + i) as f64 * 0.1).sin());
        a[9] = [1.0, 0.0, -1.0, 0.3][k % 4];
        a[10] = if (k / 10) % 2 == 1 { 1.0 } else { -1.0 };
        a
    };
    control.policy_step(&mut sim, &action(0)).unwrap();
    let before = allocations();
    for k in 1..=100 {
        control.policy_step(&mut sim, &action(k)).unwrap();
    }
    control.reset(&sim).unwrap();
    for part in control.parts_mut() {
        part.controller_mut().reset_goal(&sim).unwrap();
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 policy steps of robosuite's default PandaOmron loop"
    );

    let actions: Vec<[f64; 11]> = (0..101).map(action).collect();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    control.reset(&sim).unwrap();
    assert_eq!(
        replay_allocations(&mut sim, &mut control, &actions, "pandaomron"),
        0,
        "allocations replaying robosuite's default PandaOmron loop into a trace"
    );
}

/// robosuite's shipped whole-body IK configs, unchanged, on our whole-body
/// model: 100 policy steps (each an IK solve: Jacobians, the damped solve,
/// the nullspace projection, the max_dq scalings; then the JOINT_POSITION,
/// base and gripper parts), then the GR1 loop replayed into a trace.
#[test]
fn robosuites_whole_body_ik_loops_do_not_allocate() {
    for (file, dim) in [
        ("robosuite_default_gr1.json", 14),
        ("robosuite_default_tiago_whole_body_ik.json", 17),
        ("robosuite_default_pandaomron_whole_body_ik.json", 19),
    ] {
        let config = ControllerConfig::from_path(format!(
            "{}/tests/data/{file}",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/whole_body.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let mut control = config.build_loop(&sim, Some(20.0)).unwrap();
        assert_eq!(control.action_dim(), dim, "{file}");
        // Targets near the hands' start poses (in whichever frame: the IK
        // solves either way), the other entries small.
        let start: Vec<f64> = ["gripper0_right_grip_site", "gripper0_left_grip_site"]
            .iter()
            .flat_map(|s| {
                let p = sim.site_xpos(sim.model().site_id(s).unwrap()).unwrap();
                [p.x, p.y, p.z, 0.0, 0.0, 0.0]
            })
            .collect();
        let action = |k: usize| -> Vec<f64> {
            (0..dim)
                .map(|i| match start.get(i) {
                    Some(v) => v + 0.05 * ((k + i) as f64 * 0.3).sin(),
                    None => 0.3 * ((k * 7 + i) as f64 * 0.1).sin(),
                })
                .collect()
        };
        let actions: Vec<Vec<f64>> = (0..101).map(action).collect();
        {
            use mjcontrol::config::WholeBodyIkComposite;
            let mut solver = control
                .composite_as::<WholeBodyIkComposite>()
                .unwrap()
                .solver()
                .unwrap()
                .clone();
            let mut q = vec![0.0; solver.joint_count()];
            let lead = &actions[0][..solver.control_dim()];
            solver.solve(&sim, lead, &mut q).unwrap();
            let before = allocations();
            solver.solve(&sim, lead, &mut q).unwrap();
            assert_eq!(
                allocations() - before,
                0,
                "allocations in an IK solve of {file}"
            );
        }
        control.policy_step(&mut sim, &actions[0]).unwrap();
        let before = allocations();
        for action in &actions[1..] {
            control.policy_step(&mut sim, action).unwrap();
        }
        control.reset(&sim).unwrap();
        assert_eq!(
            allocations() - before,
            0,
            "allocations in 100 policy steps of {file}"
        );
        if file != "robosuite_default_gr1.json" {
            continue;
        }
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        control.reset(&sim).unwrap();
        assert_eq!(
            replay_allocations(&mut sim, &mut control, &actions, "wbik"),
            0,
            "allocations replaying {file} into a trace"
        );
    }
}

/// The views a user's own loop reads and writes every step (tests/it/sim_views.rs
/// checks their values): none allocates, nor does saving a snapshot into
/// one made before or restoring it.
#[test]
fn per_step_sim_views_do_not_allocate() {
    use mjcontrol::nalgebra::{Point3, UnitQuaternion};
    use mjcontrol::sim::VelocityFrame;
    let mut sim = MjSim::from_xml_str(
        r#"<mujoco><worldbody><geom type="plane" size="2 2 0.1"/>
          <body name="box" pos="0 0 0.1"><freejoint/>
            <geom type="box" size="0.1 0.1 0.1" mass="2"/><site name="top" pos="0 0 0.1"/></body>
          <body name="target" mocap="true"><geom size="0.05" contype="0" conaffinity="0"/></body>
        </worldbody><sensor><framepos name="top_pos" objtype="site" objname="top"/></sensor></mujoco>"#,
    )
    .unwrap();
    let (body, site) = (
        sim.model().body_id("box").unwrap(),
        sim.model().site_id("top").unwrap(),
    );
    let target = sim.model().body_id("target").unwrap();
    let sensor = sim.model().sensor_id("top_pos").unwrap();
    let nv = sim.model().nv();
    let (mut jacp, mut jacr) = (vec![0.0; 3 * nv], vec![0.0; 3 * nv]);
    let mut state = sim.state();
    let start = sim.state();
    let before = allocations();
    let mut sum = 0.0;
    for k in 0..100 {
        sim.set_mocap_pos(target, Point3::new(0.0, 0.0, k as f64 * 0.01))
            .unwrap();
        sim.set_mocap_quat(target, UnitQuaternion::identity())
            .unwrap();
        sim.set_xfrc_applied(body, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
            .unwrap();
        sim.qfrc_applied_mut()[0] = 0.1;
        sim.step().unwrap();
        sim.refresh_kinematics().unwrap();
        sum += sim.body_velocity(body, VelocityFrame::World).unwrap()[5];
        sum += sim.site_velocity(site, VelocityFrame::Local).unwrap()[3];
        sum += sim.body_pose(body).unwrap().translation.z + sim.body_xipos(body).unwrap().z;
        sim.body_com_jacobian(body, &mut jacp, &mut jacr).unwrap();
        sum += sim.sensor_data(sensor).unwrap()[2] + sim.qacc()[2];
        for contact in sim.contacts().unwrap() {
            sum += contact.force()[0] + contact.dist() + contact.normal().z;
        }
        sim.save_state(&mut state).unwrap();
        if k % 10 == 9 {
            sim.restore_state(&start).unwrap();
        }
    }
    assert_eq!(
        allocations() - before,
        0,
        "allocations in 100 steps of views"
    );
    assert!(sum.is_finite());
}

/// No allocation per policy step of the operational space controller
/// alone (set_goal and 25 computes), with every code path: variable gains,
/// absolute goals, both interpolators.
#[test]
fn osc_policy_steps_do_not_allocate_with_any_setting() {
    let before = allocations();
    let v = vec![1u8; 16];
    assert_eq!(allocations() - before, 1);
    drop(v);
    let configs = [
        OscConfig {
            impedance_mode: ImpedanceMode::Variable,
            ..OscConfig::robosuite_osc_pose_json()
        },
        OscConfig {
            interpolation: Some(Interpolation::Linear),
            ..OscConfig::robosuite_osc_pose_json()
        },
        OscConfig {
            input_type: InputType::Absolute,
            uncouple_pos_ori: false,
            ..OscConfig::robosuite_osc_pose_json()
        },
    ];
    for config in configs {
        let mut sim = support::arm_at_home();
        let p0 = sim
            .site_xpos(sim.model().site_id("flange").unwrap())
            .unwrap()
            .coords;
        let absolute = config.input_type == InputType::Absolute;
        let joints = JointSet::from_joint_names(&sim, &support::ARM_JOINTS).unwrap();
        let arm =
            OperationalSpaceController::new(&sim, joints, "flange", Some("right_center"), config)
                .unwrap();
        let dim = arm.control_dim();
        let mut control = ControlLoop::builder()
            .part("right", arm)
            .build(&sim)
            .unwrap();
        let mut action = [0.0; 18];
        control.policy_step(&mut sim, &action[..dim]).unwrap();
        let before = allocations();
        for k in 0..20 {
            for (i, a) in action.iter_mut().enumerate() {
                *a = (0.3 * k as f64 + i as f64).sin();
            }
            if absolute {
                for i in 0..3 {
                    action[i] = p0[i] + 0.02 * action[i];
                }
            }
            control.policy_step(&mut sim, &action[..dim]).unwrap();
        }
        assert_eq!(allocations() - before, 0);
    }
}

/// A dataset's recorder, fed a second demo no longer than its first,
/// records every policy step into the buffers the first left (its
/// observation rows, states, actions and rewards).
#[cfg(feature = "hdf5")]
#[test]
fn recording_a_demo_again_does_not_allocate() {
    use mjcontrol::dataset::DemoRecorder;
    use mjcontrol::observation::ObservationSpec;
    use mjcontrol::replay::Replay;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config =
        ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json")).unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    let terms = [
        "qpos",
        "qvel",
        "ctrl",
        "site_pos:robot0_flange",
        "body_quat:robot0_link7",
    ];
    let spec = ObservationSpec::new(sim.model(), &terms).unwrap();
    let reward = |sim: &MjSim| sim.qpos()[0];
    let mut recorder = DemoRecorder::new(&spec, Some(&reward));
    let actions: Vec<[f64; 10]> = (0..100)
        .map(|k| std::array::from_fn(|i| ((k + i) as f64 * 0.1).sin() * 0.5))
        .collect();
    let mut replay = Replay::new(&sim, &mut control).unwrap();
    replay.run(&mut sim, &actions, &mut recorder).unwrap();
    assert_eq!(recorder.len(), 100);
    let before = allocations();
    replay.run(&mut sim, &actions, &mut recorder).unwrap();
    assert_eq!(allocations() - before, 0);
    assert_eq!(recorder.len(), 100, "the second demo replaced the first");
}
