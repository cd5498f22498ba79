//! robosuite's gripper control, checked against robosuite itself and
//! against physics.
//!
//! - `tests/data/robosuite_grip_<scenario>.csv` were recorded from
//!   robosuite 1.5.2's own `SimpleGripController` (built by its
//!   `gripper_controller_factory("GRIP")`) fed through its own
//!   `PandaGripper.format_action`, on `assets/mobile_manipulator_gripper.xml`
//!   (generator: `scripts/golden/robosuite_gripper.py`). Each row is what
//!   the controller read and what it wrote; replaying the policy's actions
//!   and env resets into our controller must give the same formatted
//!   actions, goals, outputs and ctrl, to the bit: the arithmetic is the
//!   same few IEEE operations in the same order.
//! - `robosuite_grip_kinds.csv` / `robosuite_grip_format.csv`: every
//!   gripper class robosuite ships, its `dof`, `speed`, actuator count and
//!   the outputs of its own `format_action` for a table of inputs.

use crate::support::{GoldenTable, DATA};
use mjcontrol::controllers::Bounds;
use mjcontrol::controllers::{
    Controller, GripConfig, GripperFormat, GripperKind, JointVelocityConfig,
    JointVelocityController, ScalarOrList, SimpleGripController,
};
use mjcontrol::{ControlLoop, Error, MjSim};

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/mobile_manipulator_gripper.xml"
);
const PREFIX: &str = "gripper0_right_";
/// The finger joints' qpos and dof addresses in the model.
const FINGERS: [usize; 2] = [10, 11];
const ARM_JOINTS: [&str; 7] = [
    "robot0_joint1",
    "robot0_joint2",
    "robot0_joint3",
    "robot0_joint4",
    "robot0_joint5",
    "robot0_joint6",
    "robot0_joint7",
];

fn data(name: &str) -> String {
    let path = format!("{DATA}/{name}");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn at_home() -> MjSim {
    let mut sim = MjSim::from_xml_path(MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

/// A CSV of numbers with a header, read by column name.
/// Same bits, or both NaN.
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Replays one recorded scenario; returns the largest ctrl difference.
fn replay(scenario: &str, config: GripConfig, reset_goal_first: bool) -> f64 {
    let table = GoldenTable::read(&format!("robosuite_grip_{scenario}.csv"));
    let c = |name: &str| table.column(name);
    let (set_goal, reset, action) = (c("set_goal"), c("reset"), c("action_0"));
    let [qpos, qvel, reset_qvel, formatted, goal, output, ctrl] = [
        "qpos_0",
        "qvel_0",
        "reset_qvel_0",
        "formatted_0",
        "goal_0",
        "output_0",
        "ctrl_0",
    ]
    .map(c);
    let mut sim = at_home();
    let mut grip =
        SimpleGripController::for_gripper(&sim, PREFIX, GripperKind::PandaGripper, config).unwrap();
    assert_eq!(grip.actuators(), &[10, 11]);
    let ranges = grip.gripper_actuators().ctrl_ranges().to_vec();
    if reset_goal_first {
        // robosuite's env reset: reset_goal at the home state (at rest).
        grip.reset_goal(&sim).unwrap();
    }
    let (mut worst, mut clipped, mut goals) = (0.0_f64, 0, 0);
    for (n, row) in table.rows.iter().enumerate() {
        for i in 0..2 {
            sim.qpos_mut()[FINGERS[i]] = row[qpos + i];
            sim.qvel_mut()[FINGERS[i]] = row[qvel + i];
        }
        if row[reset] == 1.0 {
            // robosuite's Robot.reset: a new controller (current_action
            // zero, no goal), then reset_goal on the velocities it read.
            for i in 0..2 {
                sim.qvel_mut()[FINGERS[i]] = row[reset_qvel + i];
            }
            grip.reset(&sim).unwrap();
            grip.reset_goal(&sim).unwrap();
            let g = grip.goal().unwrap();
            assert!(same(g[0], row[reset_qvel]) && same(g[1], row[reset_qvel + 1]));
        }
        if row[set_goal] == 1.0 {
            grip.set_goal(&sim, &[row[action]]).unwrap();
            goals += 1;
            for i in 0..2 {
                assert!(
                    same(grip.format().formatted()[i], row[formatted + i]),
                    "{scenario} row {n}: formatted {:?} vs robosuite {:?}",
                    grip.format().formatted(),
                    &row[formatted..formatted + 2]
                );
            }
        }
        let mut out = [0.0; 2];
        grip.compute(&sim, &mut out).unwrap();
        for i in 0..2 {
            let g = grip.goal().unwrap()[i];
            assert!(
                same(g, row[goal + i]),
                "{scenario} row {n}: goal {i}: {g} vs {}",
                row[goal + i]
            );
            assert!(
                same(out[i], row[output + i]),
                "{scenario} row {n}: output {i}: {} vs robosuite {}",
                out[i],
                row[output + i]
            );
            // The loop's clip, as robosuite's Robot.control (numpy's clip).
            let (lo, hi) = ranges[i];
            let c = out[i].max(lo).min(hi);
            clipped += usize::from(c != out[i]);
            worst = worst.max((c - row[ctrl + i]).abs());
            assert!(
                same(c, row[ctrl + i]),
                "{scenario} row {n}: ctrl {i}: {c} vs robosuite {}",
                row[ctrl + i]
            );
        }
    }
    assert!(goals > 5, "{scenario}: the recording sets goals");
    eprintln!(
        "{scenario}: {} rows, {goals} goals, {clipped} clipped controls; \
         largest ctrl difference from robosuite {worst:e}",
        table.rows.len()
    );
    worst
}

#[test]
fn panda_default_grip_matches_robosuite() {
    assert_eq!(replay("panda_default", GripConfig::default(), true), 0.0);
}

#[test]
fn panda_non_default_limits_match_robosuite() {
    let config = GripConfig {
        input_max: 0.5.into(),
        input_min: (-1.5).into(),
        output_max: ScalarOrList::List(vec![0.8, 1.5]),
        output_min: ScalarOrList::List(vec![-1.0, -0.6]),
        ..GripConfig::default()
    };
    assert_eq!(replay("panda_limits", config, true), 0.0);
}

#[test]
fn panda_without_action_scaling_matches_robosuite() {
    let config = GripConfig {
        use_action_scaling: false,
        ..GripConfig::default()
    };
    assert_eq!(replay("panda_no_scaling", config, true), 0.0);
}

#[test]
fn no_goal_and_env_resets_match_robosuite() {
    assert_eq!(replay("panda_reset", GripConfig::default(), false), 0.0);
}

/// Splits `"1.0 -0.5"` into numbers (`""`: none).
fn floats(field: &str) -> Vec<f64> {
    field
        .split(' ')
        .filter(|f| !f.is_empty())
        .map(|f| f.parse().unwrap())
        .collect()
}

#[test]
fn every_grippers_dof_speed_and_actuators_match_robosuite() {
    let text = data("robosuite_grip_kinds.csv");
    let mut seen = Vec::new();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let kind = GripperKind::from_robosuite_name(f[0]).unwrap();
        assert_eq!(kind.robosuite_name(), f[0]);
        assert_eq!(kind.dof(), f[1].parse::<usize>().unwrap(), "{kind} dof");
        assert_eq!(kind.speed(), f[2].parse::<f64>().unwrap(), "{kind} speed");
        assert_eq!(
            kind.output_len(),
            f[3].parse::<usize>().unwrap(),
            "{kind} actuators"
        );
        seen.push(kind);
    }
    // Every gripper robosuite ships is one of ours, and no other.
    assert_eq!(seen, GripperKind::ALL.to_vec());
}

#[test]
fn every_grippers_format_action_matches_robosuite() {
    let text = data("robosuite_grip_format.csv");
    let mut formats: Vec<GripperFormat> = Vec::new();
    let mut calls = 0;
    for (n, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let kind: GripperKind = f[0].parse().unwrap();
        let format = match formats.iter_mut().find(|g| g.kind() == kind) {
            Some(format) => format,
            None => {
                formats.push(GripperFormat::new(kind));
                formats.last_mut().unwrap()
            }
        };
        if f[2] == "1" {
            format.reset();
        }
        let (action, expected) = (floats(f[3]), floats(f[4]));
        let out = format.format(&action).unwrap();
        assert_eq!(out.len(), expected.len(), "line {n}: {kind}");
        for (o, e) in out.iter().zip(&expected) {
            assert!(
                same(*o, *e),
                "line {}: {kind} {action:?}: {out:?} vs robosuite {expected:?}",
                n + 1
            );
        }
        calls += 1;
    }
    assert_eq!(formats.len(), GripperKind::ALL.len());
    assert_eq!(calls, 40 * GripperKind::ALL.len());
}

/// The arm held still by robosuite's joint velocity controller, and the
/// gripper: robosuite's "right" and "right_gripper" parts.
fn arm_and_gripper(sim: &MjSim) -> ControlLoop {
    let arm = JointVelocityController::new(
        sim,
        &ARM_JOINTS,
        JointVelocityConfig::robosuite_default_json(),
    )
    .unwrap();
    let grip = SimpleGripController::for_gripper(
        sim,
        PREFIX,
        GripperKind::PandaGripper,
        GripConfig::default(),
    )
    .unwrap();
    ControlLoop::builder()
        .part("right", arm)
        .part("right_gripper", grip)
        .build(sim)
        .unwrap()
}

/// Runs `steps` policy steps of gripper action `g`; returns the fingers'
/// positions after each, checking they stay within the joints' ranges.
fn run(sim: &mut MjSim, control: &mut ControlLoop, g: f64, steps: usize) -> Vec<[f64; 2]> {
    let mut action = [0.0; 8];
    action[7] = g;
    (0..steps)
        .map(|_| {
            control
                .policy_step_observed(sim, &action, |_, sim, _| {
                    let (q1, q2) = (sim.qpos()[10], sim.qpos()[11]);
                    // The joint limits are soft constraints: a hair beyond.
                    assert!((-1e-4..=0.04 + 1e-4).contains(&q1), "finger 1 at {q1}");
                    assert!((-0.04 - 1e-4..=1e-4).contains(&q2), "finger 2 at {q2}");
                })
                .unwrap();
            [sim.qpos()[10], sim.qpos()[11]]
        })
        .collect()
}

#[test]
fn the_gripper_closes_holds_and_opens_on_real_physics() {
    let mut sim = at_home();
    let mut control = arm_and_gripper(&sim);
    assert_eq!(control.action_dim(), 8);
    assert_eq!(sim.qpos()[10..12], [0.04, -0.04]);

    // Close: robosuite's current_action starts at 0, the middle of each
    // ctrlrange (0.02 m), and each step moves it 0.2 (0.004 m per finger):
    // the first step's set point is 0.016 m. The fingers follow, mirrored.
    let closing = run(&mut sim, &mut control, 1.0, 20);
    for pair in closing.windows(2) {
        assert!(
            pair[1][0] < pair[0][0] + 1e-9,
            "finger 1 closes: {closing:?}"
        );
        assert!(
            pair[1][1] > pair[0][1] - 1e-9,
            "finger 2 closes: {closing:?}"
        );
    }
    for q in &closing {
        assert!((q[0] + q[1]).abs() < 1e-6, "mirrored: {q:?}");
    }
    let closed = closing[19];
    assert!(closed[0] < 1e-3 && closed[1] > -1e-3, "closed: {closed:?}");
    // One step (0.05 s) towards 0.016 from 0.04, with the model's time
    // constant damping / kp = 0.05 s: about 0.016 + 0.024 / e = 0.0248.
    assert!(
        (closing[0][0] - (0.016 + 0.024 / std::f64::consts::E)).abs() < 1e-3,
        "{closing:?}"
    );

    // A zero action holds the set point: the fingers stay closed.
    let held = run(&mut sim, &mut control, 0.0, 5);
    assert!(held.iter().all(|q| q[0] < 1e-3 && q[1] > -1e-3), "{held:?}");

    // Open: two steps of -1 take the set point 0.4 of the way back, so the
    // fingers settle about 0.008 m open; more steps open them fully.
    let two = run(&mut sim, &mut control, -1.0, 2);
    let settle = run(&mut sim, &mut control, 0.0, 10);
    let q = settle[9];
    assert!(two[1][0] > two[0][0], "finger 1 opens: {two:?}");
    assert!(
        (q[0] - 0.008).abs() < 5e-4 && (q[1] + 0.008).abs() < 5e-4,
        "{q:?}"
    );
    let opening = run(&mut sim, &mut control, -1.0, 20);
    let open = opening[19];
    assert!(open[0] > 0.039 && open[1] < -0.039, "open: {open:?}");

    // The gripper's goal and state are what robosuite's would be.
    let grip = control
        .part("right_gripper")
        .unwrap()
        .controller_as::<SimpleGripController>()
        .unwrap();
    assert_eq!(grip.format().current_action(), &[1.0, -1.0]);
    assert_eq!(
        control.part("right_gripper").unwrap().ctrl(),
        &[0.04, -0.04]
    );
}

#[test]
fn reset_clears_the_grippers_state() {
    let mut sim = at_home();
    let mut control = arm_and_gripper(&sim);
    run(&mut sim, &mut control, 1.0, 3);
    control.reset(&sim).unwrap();
    let grip = control
        .part("right_gripper")
        .unwrap()
        .controller_as::<SimpleGripController>()
        .unwrap();
    assert_eq!(grip.format().current_action(), &[0.0, 0.0]);
    assert_eq!(grip.goal(), None);
    // After the reset one close step is again 0.2 of the way.
    run(&mut sim, &mut control, 1.0, 1);
    let part = control.part("right_gripper").unwrap();
    let ctrl = part.ctrl();
    assert!(
        (ctrl[0] - 0.016).abs() < 1e-15 && (ctrl[1] + 0.016).abs() < 1e-15,
        "{ctrl:?}"
    );
}

fn message(e: &Error) -> String {
    e.chain()
}

#[test]
fn bad_configs_are_errors_that_name_the_field() {
    let sim = at_home();
    let build = |kind, config| SimpleGripController::for_gripper(&sim, PREFIX, kind, config);

    let e = "Robotiq2000".parse::<GripperKind>().unwrap_err();
    let text = message(&e);
    assert!(
        text.contains("gripper") && text.contains("Robotiq2000"),
        "{text}"
    );
    for kind in GripperKind::ALL {
        assert!(text.contains(kind.robosuite_name()), "lists {kind}: {text}");
    }

    let e = build(
        GripperKind::RobotiqThreeFingerGripper,
        GripConfig::default(),
    )
    .unwrap_err();
    let text = message(&e);
    assert!(
        text.contains("actuators") && text.contains("4 controls") && text.contains("2 actuators"),
        "{text}"
    );

    let bad = [
        (
            "interpolation",
            GripConfig {
                interpolation: Some(mjcontrol::controllers::Interpolation::Linear),
                ..GripConfig::default()
            },
        ),
        (
            "input_max",
            GripConfig {
                input_max: ScalarOrList::List(vec![1.0, 1.0, 1.0]),
                ..GripConfig::default()
            },
        ),
        (
            "input_max",
            GripConfig {
                input_max: 0.5.into(),
                input_min: 0.5.into(),
                ..GripConfig::default()
            },
        ),
        (
            "output_min",
            GripConfig {
                output_min: 2.0.into(),
                ..GripConfig::default()
            },
        ),
        (
            "policy_freq",
            GripConfig {
                policy_freq: 0.0,
                ..GripConfig::default()
            },
        ),
        (
            "qpos_limits",
            GripConfig {
                qpos_limits: Some(Bounds {
                    min: 0.04.into(),
                    max: 0.0.into(),
                }),
                ..GripConfig::default()
            },
        ),
    ];
    for (field, config) in bad {
        let e = build(GripperKind::PandaGripper, config).unwrap_err();
        assert!(matches!(e, Error::Config { .. }), "{e:?}");
        assert!(message(&e).contains(field), "{field}: {}", message(&e));
    }

    let e = build(GripperKind::PandaGripper, GripConfig::default());
    assert!(e.is_ok());
    let e = SimpleGripController::for_gripper(
        &sim,
        "gripper1_left_",
        GripperKind::PandaGripper,
        GripConfig::default(),
    )
    .unwrap_err();
    let text = message(&e);
    assert!(
        text.contains("gripper1_left_") && text.contains("gripper0_right_gripper_finger_joint1"),
        "{text}"
    );

    // The config as a robosuite JSON file spells it.
    let config: GripConfig = serde_json::from_str(
        r#"{"input_max": 1, "input_min": -1, "use_action_scaling": false, "interpolation": null,
            "qpos_limits": [[0, -0.04], [0.04, 0]]}"#,
    )
    .unwrap();
    assert!(!config.use_action_scaling);
    let grip = build(GripperKind::PandaGripper, config.clone()).unwrap();
    assert_eq!(
        grip.qpos_limits(),
        Some((&[0.0, -0.04][..], &[0.04, 0.0][..]))
    );
    assert_eq!(config.as_robosuite_robot_passes(20.0).input_max, 1.0.into());
    for (bad, says) in [
        (r#"{"kp": 1}"#, "unknown field `kp`"),
        (r#"{"interpolation": "cubic"}"#, "cubic"),
        (r#"{"input_max": "one"}"#, "a number or a list of numbers"),
    ] {
        let e = serde_json::from_str::<GripConfig>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{bad}: {e}");
    }
}

#[test]
fn bad_actions_are_errors_that_change_nothing() {
    let sim = at_home();
    let mut grip = SimpleGripController::for_gripper(
        &sim,
        PREFIX,
        GripperKind::PandaGripper,
        GripConfig::default(),
    )
    .unwrap();
    grip.set_goal(&sim, &[1.0]).unwrap();
    let (goal, current) = (
        grip.goal().unwrap().to_vec(),
        grip.format().current_action().to_vec(),
    );
    for bad in [&[1.0, 1.0][..], &[], &[f64::NAN], &[f64::INFINITY]] {
        let e = grip.set_goal(&sim, bad).unwrap_err();
        let text = message(&e);
        assert!(text.contains("PandaGripper action"), "{text}");
        assert_eq!(grip.goal().unwrap(), &goal[..]);
        assert_eq!(grip.format().current_action(), &current[..]);
    }
    let mut format = GripperFormat::new(GripperKind::InspireLeftHand);
    let e = format.format(&[0.0; 5]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::WrongLength {
                expected: 6,
                got: 5,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(grip.control_limits(), Some((&[-1.0][..], &[1.0][..])));
    assert_eq!(grip.name(), "GRIP");
}

#[test]
fn reset_goal_takes_the_finger_velocities_and_rejects_bad_ones() {
    let mut sim = at_home();
    let mut grip = SimpleGripController::for_gripper(
        &sim,
        PREFIX,
        GripperKind::PandaGripper,
        GripConfig::default(),
    )
    .unwrap();
    sim.qvel_mut()[10] = -0.1;
    sim.qvel_mut()[11] = 0.3;
    grip.reset_goal(&sim).unwrap();
    assert_eq!(grip.goal(), Some(&[-0.1, 0.3][..]));
    // robosuite's quirk: the velocity goal is mapped onto the ctrlrange
    // like a formatted action, ctrl = centre + half range * qvel.
    let out = grip.run_controller(&sim).unwrap();
    assert_eq!(out, &[0.02 + 0.02 * -0.1, -0.02 + 0.02 * 0.3]);
    sim.qvel_mut()[11] = f64::NAN;
    assert!(grip.reset_goal(&sim).is_err());
    assert_eq!(grip.goal(), Some(&[-0.1, 0.3][..]));
}

#[test]
fn other_grippers_drive_the_same_fingers_their_own_way() {
    // Robotiq85's rule (both actuators alike) on this model's two fingers:
    // the formatting is robosuite's, the mapping onto each ctrlrange ours.
    let sim = at_home();
    let mut grip = SimpleGripController::for_gripper(
        &sim,
        PREFIX,
        GripperKind::Robotiq85Gripper,
        GripConfig::default(),
    )
    .unwrap();
    grip.set_goal(&sim, &[1.0]).unwrap();
    assert_eq!(grip.format().formatted(), &[0.2, 0.2]);
    let out = grip.run_controller(&sim).unwrap();
    assert_eq!(out, &[0.02 + 0.02 * 0.2, -0.02 + 0.02 * 0.2]);
}

/// Two hinged fingers coupled by one fixed tendon that one position-like
/// `general` actuator pulls, as robosuite's xArm7 gripper is driven (its
/// numbers: gain 0.333, bias `0 -100 -10`, ctrlrange `0 255`); no gravity.
const TENDON_GRIPPER: &str = r#"<mujoco>
  <compiler angle="radian"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="right_finger" pos="0 0.05 0">
      <joint name="gripper0_right_right_driver_joint" axis="1 0 0" limited="true" range="0 0.85" damping="0.1" armature="0.005"/>
      <geom type="capsule" size="0.01" fromto="0 0 0 0 0 0.06" mass="0.05" contype="0" conaffinity="0"/>
    </body>
    <body name="left_finger" pos="0 -0.05 0">
      <joint name="gripper0_right_left_driver_joint" axis="1 0 0" limited="true" range="0 0.85" damping="0.1" armature="0.005"/>
      <geom type="capsule" size="0.01" fromto="0 0 0 0 0 0.06" mass="0.05" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <tendon>
    <fixed name="gripper0_right_split">
      <joint joint="gripper0_right_right_driver_joint" coef="0.5"/>
      <joint joint="gripper0_right_left_driver_joint" coef="0.5"/>
    </fixed>
  </tendon>
  <actuator>
    <general name="gripper0_right_fingers_actuator" tendon="gripper0_right_split" ctrllimited="true"
             ctrlrange="0 255" forcelimited="true" forcerange="-50 50" gainprm="0.333"
             biastype="affine" biasprm="0 -100 -10"/>
  </actuator>
</mujoco>"#;

#[test]
fn a_tendon_driven_gripper_is_robosuites_xarm7_and_closes_on_physics() {
    use mjcontrol::controllers::GripperActuators;
    let mut sim = MjSim::from_xml_str(TENDON_GRIPPER).unwrap();
    sim.forward().unwrap();
    let actuators =
        GripperActuators::from_names(&sim, &["gripper0_right_fingers_actuator"]).unwrap();
    assert_eq!(
        GripperKind::recognise(&actuators).unwrap(),
        GripperKind::XArm7Gripper
    );
    let mut grip = SimpleGripController::with_actuators(
        &sim,
        actuators,
        GripperKind::XArm7Gripper,
        GripConfig::default(),
    )
    .unwrap();
    let mut control = ControlLoop::builder()
        .part("right_gripper", grip.clone())
        .build(&sim)
        .unwrap();
    assert_eq!((control.action_dim(), control.substeps()), (1, 25));
    // robosuite's XArm7Gripper: +0.2 a step, held at 1; ctrl = 127.5 +
    // 127.5 current_action, so after five closing steps 255: the servo's
    // rest is where 0.333 ctrl = 100 length, a tendon length of 0.84915.
    let mut ctrl = Vec::new();
    for _ in 0..5 {
        control.policy_step(&mut sim, &[1.0]).unwrap();
        ctrl.push(sim.ctrl()[0]);
    }
    assert_eq!(ctrl, [153.0, 178.5, 204.0, 229.5, 255.0]);
    for _ in 0..80 {
        control.policy_step(&mut sim, &[0.0]).unwrap();
    }
    let rest = 0.333 * 255.0 / 100.0;
    let length = 0.5 * (sim.qpos()[0] + sim.qpos()[1]);
    assert!(
        (length - rest).abs() < 1e-3,
        "tendon length {length}, rest {rest}"
    );
    // reset_goal takes the tendon's velocity (0.5 of each finger's).
    sim.qvel_mut()[0] = 0.4;
    sim.qvel_mut()[1] = 0.2;
    sim.forward().unwrap();
    grip.reset_goal(&sim).unwrap();
    let expected = 0.5 * 0.4 + 0.5 * 0.2;
    assert_eq!(grip.goal(), Some(&[expected][..]));
    // A NaN velocity no longer reaches the tendon: forward refuses it, so
    // the tendon's velocity (and the goal taken from it) stays finite.
    sim.qvel_mut()[0] = f64::NAN;
    let err = sim.forward().unwrap_err().to_string();
    assert!(err.contains("qvel"), "{err}");
    grip.reset_goal(&sim).unwrap();
    assert_eq!(grip.goal(), Some(&[expected][..]));
}

#[test]
fn gripper_actuators_that_drive_no_joint_or_tendon_or_a_ball_are_refused() {
    use mjcontrol::controllers::GripperActuators;
    let sim = MjSim::from_xml_str(
        r#"<mujoco><worldbody>
          <body><joint name="ball" type="ball"/><geom size="0.1" mass="1"/></body>
          <body pos="1 0 0"><joint name="hinge"/><geom size="0.1" mass="1"/>
            <site name="s"/></body>
        </worldbody><actuator>
          <motor name="on_ball" joint="ball" ctrllimited="true" ctrlrange="-1 1"/>
          <motor name="on_site" site="s" gear="1 0 0 0 0 0" ctrllimited="true" ctrlrange="-1 1"/>
          <motor name="unlimited" joint="hinge"/>
        </actuator></mujoco>"#,
    )
    .unwrap();
    for (name, says) in [
        ("on_ball", "ball joint"),
        ("on_site", "neither a joint nor a tendon"),
        ("unlimited", "no control range"),
    ] {
        let err = GripperActuators::from_names(&sim, &[name])
            .unwrap_err()
            .to_string();
        assert!(err.contains(name) && err.contains(says), "{err}");
    }
    let err = GripperActuators::from_names(&sim, &["nope"])
        .unwrap_err()
        .to_string();
    assert!(err.contains("on_ball"), "lists the actuators: {err}");
}
