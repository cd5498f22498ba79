//! robosuite's own default configs, as they are, on a model with
//! robosuite's names: the parts found by robosuite's naming, the parts the
//! model lacks skipped, the action laid out as robosuite lays it out, and
//! HYBRID_MOBILE_BASE's mode entry switching the arm's goal update mode.

use mjcontrol::config::{Composite, ControllerConfig};
use mjcontrol::controllers::{
    GoalUpdateMode, MobileBaseJointVelocityController, OperationalSpaceController,
    SimpleGripController,
};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

use crate::support::{ASSETS, DATA};

fn gripper_robot() -> MjSim {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator_gripper.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

fn robosuite_config(robot: &str) -> ControllerConfig {
    robosuite_config_file(&format!("default_{robot}"))
}

fn robosuite_config_file(name: &str) -> ControllerConfig {
    ControllerConfig::from_path(format!("{DATA}/robosuite_{name}.json")).unwrap()
}

/// (part, action offset, control dim, actuator names) of each part.
fn layout(sim: &MjSim, control: &ControlLoop) -> Vec<(String, usize, usize, Vec<String>)> {
    let names = sim.model().names(mjcontrol::ElementKind::Actuator);
    control
        .parts()
        .iter()
        .map(|p| {
            let actuators = p.controller().actuators();
            (
                p.name().to_owned(),
                p.action_offset(),
                p.controller().control_dim(),
                actuators.iter().map(|&a| names[a].clone()).collect(),
            )
        })
        .collect()
}

fn strings(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn arm_actuators() -> Vec<String> {
    (1..=7).map(|j| format!("robot0_torq_j{j}")).collect()
}

#[test]
fn robosuites_panda_default_runs_unchanged() {
    let sim = gripper_robot();
    let config = robosuite_config("panda");
    assert_eq!(config.composite, Composite::Basic);
    let names: Vec<&str> = config.parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["right", "right_gripper"]);
    let control = config.build_loop(&sim, None).unwrap();
    // robosuite: {'right': (0, 6), 'right_gripper': (6, 7)}, 7 in all.
    let gripper = strings(&[
        "gripper0_right_gripper_finger_joint1",
        "gripper0_right_gripper_finger_joint2",
    ]);
    assert_eq!(
        layout(&sim, &control),
        [
            ("right".to_owned(), 0, 6, arm_actuators()),
            ("right_gripper".to_owned(), 6, 1, gripper),
        ]
    );
    assert_eq!(control.action_dim(), 7);
    assert!(control
        .part("right_gripper")
        .unwrap()
        .controller_as::<SimpleGripController>()
        .is_some());
}

#[test]
fn robosuites_pandaomron_default_skips_the_torso_and_ends_with_the_mode() {
    let sim = gripper_robot();
    let config = robosuite_config("pandaomron");
    assert_eq!(config.composite, Composite::HybridMobileBase);
    // The model has no torso (robosuite's PandaOmron has a lift): the part
    // is skipped, as robosuite skips what a robot lacks.
    assert_eq!(config.absent_parts(&sim), ["torso"]);
    let control = config.build_loop(&sim, None).unwrap();
    // robosuite on PandaOmron: {'right': (0, 6), 'torso': (6, 7), 'base':
    // (7, 10), 'right_gripper': (10, 11)}, mode at 11; without the torso:
    let base = strings(&[
        "mobilebase0_actuator_mobile_forward",
        "mobilebase0_actuator_mobile_side",
        "mobilebase0_actuator_mobile_yaw",
    ]);
    let gripper = strings(&[
        "gripper0_right_gripper_finger_joint1",
        "gripper0_right_gripper_finger_joint2",
    ]);
    assert_eq!(
        layout(&sim, &control),
        [
            ("right".to_owned(), 0, 6, arm_actuators()),
            ("base".to_owned(), 6, 3, base),
            ("right_gripper".to_owned(), 9, 1, gripper),
        ]
    );
    assert_eq!(control.action_dim(), 11, "the mode entry last");
    // The base found by naming has robosuite's frame site.
    let base = control.part("base").unwrap();
    let base = base
        .controller_as::<MobileBaseJointVelocityController>()
        .unwrap();
    assert_eq!(base.center_site().1, "mobilebase0_center");
}

/// The flange in the arm's base frame (`robot0_right_center`).
fn flange_in_base(sim: &MjSim) -> mjcontrol::nalgebra::Vector3<f64> {
    let flange = sim
        .site_pose(sim.model().site_id("robot0_flange").unwrap())
        .unwrap();
    let base = sim
        .site_pose(sim.model().site_id("robot0_right_center").unwrap())
        .unwrap();
    (base.inverse() * flange).translation.vector
}

#[test]
fn the_mode_entry_sets_the_arms_goal_update_mode_each_policy_step() {
    let mut sim = gripper_robot();
    let mut control = robosuite_config("pandaomron")
        .build_loop(&sim, None)
        .unwrap();
    let mode = |control: &ControlLoop| {
        control
            .part("right")
            .unwrap()
            .controller_as::<OperationalSpaceController>()
            .unwrap()
            .goal_update_mode()
    };
    // One step in arm mode first: robosuite's reset_goal leaves the goal
    // in world coordinates even for base-frame input, so "desired" right
    // after a reset would steer to the world pose read as a base-frame one
    // (robosuite's quirk, kept; docs/behaviour.md).
    let mut action = [0.0; 11];
    action[10] = -1.0;
    control.policy_step(&mut sim, &action).unwrap();
    assert_eq!(mode(&control), GoalUpdateMode::Achieved);
    // Arm still, base forward at half its speed, gripper held; base mode.
    action[6] = 0.5;
    action[10] = 1.0;
    let start = flange_in_base(&sim);
    for _ in 0..20 {
        control.policy_step(&mut sim, &action).unwrap();
        assert_eq!(mode(&control), GoalUpdateMode::Desired);
    }
    // The base moved about 0.5 m (1 s at 0.5 m/s, less the start)...
    let base = sim
        .site_xpos(sim.model().site_id("mobilebase0_center").unwrap())
        .unwrap();
    assert!(base.x > 0.3, "{base:?}");
    // ...and the arm held its goal in the base frame: the OSC's stiffness
    // (kp 150) against the base's acceleration leaves millimetres.
    let moved = (flange_in_base(&sim) - start).norm();
    assert!(moved < 0.01, "{moved}");
    action[10] = -1.0;
    control.policy_step(&mut sim, &action).unwrap();
    assert_eq!(mode(&control), GoalUpdateMode::Achieved);
    action[10] = 0.0;
    control.policy_step(&mut sim, &action).unwrap();
    assert_eq!(mode(&control), GoalUpdateMode::Achieved, "0 is not > 0");
}

/// A gripper of `names` (after `gripper0_right_`) with these control ranges.
fn gripper_model(fingers: &[(&str, f64, f64)]) -> MjSim {
    let mut bodies = String::new();
    let mut actuators = String::new();
    for (i, (name, lo, hi)) in fingers.iter().enumerate() {
        bodies += &format!(
            r#"<body pos="{i} 0 0"><joint name="j{i}" type="slide"/><geom size="0.01" mass="0.1"/></body>"#
        );
        actuators += &format!(
            r#"<position name="gripper0_right_{name}" joint="j{i}" kp="10" ctrllimited="true" ctrlrange="{lo} {hi}"/>"#
        );
    }
    MjSim::from_xml_str(&format!(
        "<mujoco><worldbody>{bodies}</worldbody><actuator>{actuators}</actuator></mujoco>"
    ))
    .unwrap()
}

#[test]
fn a_gripper_found_by_naming_is_told_by_its_actuators() {
    use mjcontrol::controllers::{GripperActuators, GripperKind};
    let kind = |fingers: &[(&str, f64, f64)]| {
        let sim = gripper_model(fingers);
        let names: Vec<String> = fingers
            .iter()
            .map(|(n, _, _)| format!("gripper0_right_{n}"))
            .collect();
        GripperKind::recognise(&GripperActuators::from_names(&sim, &names).unwrap())
    };
    let cases = [
        (
            vec![
                ("gripper_finger_joint1", 0.0, 0.04),
                ("gripper_finger_joint2", -0.04, 0.0),
            ],
            GripperKind::PandaGripper,
        ),
        // robosuite's Robotiq 85 (UR5e, Kinova3, Tiago) and 140 (IIWA).
        (
            vec![("finger_1", 0.0, 0.8), ("finger_2", 0.0, 0.8)],
            GripperKind::Robotiq85Gripper,
        ),
        (
            vec![("finger_1", 0.0, 0.7), ("finger_2", -0.7, 0.0)],
            GripperKind::Robotiq140Gripper,
        ),
        (
            vec![
                ("thumb", 0.0, 1.51),
                ("index", 0.0, 1.51),
                ("pinky", 0.0, 1.51),
            ],
            GripperKind::JacoThreeFingerGripper,
        ),
        // robosuite's xArm7 gripper (a tendon in robosuite's model: the
        // name tells it) and the BD gripper (SpotWithArm).
        (
            vec![("fingers_actuator", 0.0, 255.0)],
            GripperKind::XArm7Gripper,
        ),
        (vec![("arm_f1x", -1.57, 0.0)], GripperKind::BDGripper),
    ];
    for (fingers, expected) in cases {
        assert_eq!(kind(&fingers).unwrap(), expected, "{fingers:?}");
    }
    let err = kind(&[("claw", 0.0, 1.0)]).unwrap_err().to_string();
    assert!(
        err.contains("gripper_type") && err.contains("WipingGripper"),
        "{err}"
    );
}

#[test]
fn a_gripper_type_that_contradicts_the_actuators_is_refused() {
    let sim = gripper_robot();
    let text = std::fs::read_to_string(format!("{ASSETS}/configs/mobile_manipulator_gripper.json"))
        .unwrap();
    let with = |kind: &str| {
        let config = text.replace(
            r#""type": "GRIP""#,
            &format!(r#""type": "GRIP", "gripper_type": "{kind}""#),
        );
        ControllerConfig::from_json_str(&config, "config.json")
            .unwrap()
            .build_loop(&sim, None)
            .map(|_| ())
    };
    with("PandaGripper").unwrap();
    let err = with("JacoThreeFingerGripper").unwrap_err().chain();
    assert!(
        err.contains("gripper_type: JacoThreeFingerGripper contradicts")
            && err.contains("robosuite's PandaGripper"),
        "{err}"
    );
}

#[test]
fn robosuites_basic_json_skips_every_part_the_robot_lacks() {
    // robosuite's fallback config names both arms, torso, head, base and
    // legs; this robot has one arm, a base and a gripper.
    let sim = gripper_robot();
    let config = robosuite_config_file("basic");
    assert_eq!(
        config.absent_parts(&sim),
        ["left", "torso", "head", "legs", "left_gripper"]
    );
    let control = config.build_loop(&sim, None).unwrap();
    let names: Vec<&str> = control.parts().iter().map(|p| p.name()).collect();
    assert_eq!(names, ["right", "base", "right_gripper"]);
    assert_eq!(control.action_dim(), 6 + 3 + 1);
}

fn whole_body() -> MjSim {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/whole_body.xml")).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

#[test]
fn robosuites_gr1_default_lays_out_the_ik_targets_then_the_grippers() {
    use mjcontrol::config::WholeBodyIkConfig;
    let sim = whole_body();
    let config = robosuite_config("gr1");
    assert_eq!(config.composite.type_name(), "WHOLE_BODY_IK");
    let ik = config.composite.settings::<WholeBodyIkConfig>().unwrap();
    assert_eq!(ik.ik_input_ref_frame, "base");
    assert_eq!(ik.nullspace_joint_weights["robot0_torso_waist_roll"], 500.0);
    // head and legs: not in this model, skipped as robosuite skips them.
    assert_eq!(config.absent_parts(&sim), ["head", "legs"]);
    let control = config.build_loop(&sim, None).unwrap();
    // robosuite's _action_split_indexes: actuation parts first, in
    // actuation_part_names order (torso, right, left, base), then the rest.
    let names: Vec<&str> = control.parts().iter().map(|p| p.name()).collect();
    assert_eq!(
        names,
        [
            "torso",
            "right",
            "left",
            "base",
            "right_gripper",
            "left_gripper"
        ]
    );
    let driven: Vec<bool> = control.parts().iter().map(|p| p.is_driven()).collect();
    assert_eq!(driven, [true, true, true, true, false, false]);
    let offsets: Vec<usize> = control.parts().iter().map(|p| p.action_offset()).collect();
    assert_eq!(offsets, [0, 2, 9, 16, 19, 20]);
    // robosuite's _whole_body_controller_action_split_indexes: right (6),
    // left (6), right_gripper, left_gripper.
    assert_eq!(control.action_dim(), 14);
    let labels = control.action_names();
    assert!(
        labels[0].starts_with("right: gripper0_right_grip_site target x"),
        "{labels:?}"
    );
    assert!(
        labels[11].starts_with("left: gripper0_left_grip_site target az"),
        "{labels:?}"
    );
    assert!(labels[12].starts_with("right_gripper: "), "{labels:?}");
    assert!(labels[13].starts_with("left_gripper: "), "{labels:?}");
    let (low, high) = control.action_bounds();
    assert!(
        low[..12].iter().all(|v| v.is_infinite()) && high[..12].iter().all(|v| v.is_infinite())
    );
    assert_eq!((low[12], high[13]), (-1.0, 1.0));
}

#[test]
fn the_ik_goals_are_the_driven_parts_actions() {
    use mjcontrol::config::WholeBodyIkComposite;
    let mut sim = whole_body();
    let config = robosuite_config_file("default_tiago_whole_body_ik");
    let mut control = config.build_loop(&sim, None).unwrap();
    // Targets at the hands' current poses (world frame, zero rotation
    // vectors), the base still, the grippers closing.
    let mut action = Vec::new();
    for site in ["gripper0_right_grip_site", "gripper0_left_grip_site"] {
        let p = sim.site_xpos(sim.model().site_id(site).unwrap()).unwrap();
        action.extend([p.x, p.y, p.z + 0.05, 0.0, 0.0, 0.0]);
    }
    action.extend([0.0, 0.0, 0.0, 1.0, 1.0]);
    assert_eq!(control.action_dim(), action.len());
    control.policy_step(&mut sim, &action).unwrap();
    let ik = control.composite_as::<WholeBodyIkComposite>().unwrap();
    let q_des = ik.solver().unwrap().q_des().to_vec();
    assert_eq!(q_des.len(), 16);
    let mut at = 0;
    for part in control.parts().iter().filter(|p| p.is_driven()) {
        let n = part.goal().len();
        assert_eq!(part.goal(), &q_des[at..at + n], "{}", part.name());
        at += n;
    }
    assert_eq!(at, 16);
    let base = control.part("base").unwrap();
    assert_eq!(base.goal(), &[0.0, 0.0, 0.0]);
    // The hands rose towards their targets.
    let p = sim
        .site_xpos(sim.model().site_id("gripper0_right_grip_site").unwrap())
        .unwrap();
    assert!(p.z > action[2] - 0.05, "{p}");
}

#[test]
fn skip_wbc_action_takes_the_parts_own_actions_actuation_parts_first() {
    let sim = whole_body();
    let text =
        std::fs::read_to_string(format!("{DATA}/robosuite_default_tiago_whole_body_ik.json"))
            .unwrap()
            .replacen("\"ref_name\"", "\"skip_wbc_action\": true, \"ref_name\"", 1);
    let config = ControllerConfig::from_json_str(&text, "skip.json").unwrap();
    let control = config.build_loop(&sim, None).unwrap();
    let names: Vec<&str> = control.parts().iter().map(|p| p.name()).collect();
    assert_eq!(
        names,
        [
            "torso",
            "right",
            "left",
            "base",
            "right_gripper",
            "left_gripper"
        ]
    );
    assert!(control.parts().iter().all(|p| !p.is_driven()));
    // torso 2, arms 7 + 7, base 3, grippers 1 + 1.
    assert_eq!(control.action_dim(), 21);
}

#[test]
fn whole_body_ik_configs_round_trip_and_bad_ones_say_what_is_wrong() {
    let config = robosuite_config("gr1");
    let again =
        ControllerConfig::from_json_str(&config.to_json().to_string(), "again.json").unwrap();
    assert_eq!(again, config);
    let error = |text: &str| match ControllerConfig::from_json_str(text, "test.json") {
        Err(mjcontrol::Error::Config { field, reason }) => (field, reason),
        other => panic!("{other:?}"),
    };
    let (field, reason) = error(
        r#"{"type": "WHOLE_BODY_MINK_IK", "body_parts": {"right": {"type": "JOINT_POSITION"}}}"#,
    );
    assert_eq!(field, "test.json: type");
    assert!(
        reason.contains("mink") && reason.contains("use \"WHOLE_BODY_IK\""),
        "{reason}"
    );
    let (_, reason) = error(r#"{"type": "WHOLE_BODY", "body_parts": {}}"#);
    assert!(
        reason.contains("BASIC, HYBRID_MOBILE_BASE, WHOLE_BODY_IK"),
        "{reason}"
    );
    let ik = |specific: &str| {
        format!(
            r#"{{"type": "WHOLE_BODY_IK", "composite_controller_specific_configs": {specific},
                "body_parts": {{"right": {{"type": "JOINT_POSITION", "input_type": "absolute"}}}}}}"#
        )
    };
    let (field, reason) = error(&ik(
        r#"{"ref_name": ["gripper0_right_grip_site"], "actuation_part_names": ["right"], "ik_input_type": "delta"}"#,
    ));
    assert_eq!(
        field,
        "test.json: composite_controller_specific_configs.ik_input_type"
    );
    assert!(reason.contains("absolute"), "{reason}");
    let (field, _) = error(&ik(r#"{"actuation_part_names": ["right"]}"#));
    assert_eq!(
        field,
        "test.json: composite_controller_specific_configs.ref_name"
    );
    let (field, reason) = error(&ik(
        r#"{"ref_name": ["s"], "actuation_part_names": ["right"], "ik_max_dqq": 2}"#,
    ));
    assert_eq!(
        field,
        "test.json: composite_controller_specific_configs.ik_max_dqq"
    );
    assert!(reason.contains("did you mean \"ik_max_dq\""), "{reason}");
    let message = ControllerConfig::from_json_str(
        &ik(r#"{"ref_name": ["s"], "actuation_part_names": ["right"], "ik_input_rotation_repr": "mat"}"#),
        "test.json",
    )
    .unwrap_err();
    let source = std::error::Error::source(&message).map(|e| e.to_string());
    let message = format!("{message}: {source:?}");
    assert!(
        message.contains("ik_input_rotation_repr") && message.contains("axis_angle"),
        "{message}"
    );
    // On a model: an actuation part with more action entries than joints.
    let sim = whole_body();
    let text =
        ik(r#"{"ref_name": ["gripper0_right_grip_site"], "actuation_part_names": ["right"]}"#)
            .replace(
                r#""input_type": "absolute""#,
                r#""input_type": "delta", "impedance_mode": "variable_kp""#,
            );
    let config = ControllerConfig::from_json_str(&text, "test.json").unwrap();
    let message = config.build_loop(&sim, Some(20.0)).unwrap_err().to_string();
    assert!(message.contains("one goal per joint"), "{message}");
}

/// robosuite's hands and three-finger gripper by their actuators' names
/// (robosuite's `fourier_*_hand.xml`, `inspire_*_hand.xml`,
/// `robotiq_gripper_s.xml`), under the gripper's prefix.
#[test]
fn robosuites_hands_are_told_by_their_actuators() {
    use mjcontrol::controllers::{GripperActuators, GripperKind};
    let kind = |prefix: &str, names: &[String]| {
        let mut bodies = String::new();
        let mut actuators = String::new();
        for (i, name) in names.iter().enumerate() {
            bodies += &format!(
                r#"<body pos="{i} 0 0"><joint name="j{i}" type="hinge"/><geom size="0.01" mass="0.1"/></body>"#
            );
            actuators += &format!(
                r#"<position name="{prefix}{name}" joint="j{i}" kp="10" ctrllimited="true" ctrlrange="0 1.5"/>"#
            );
        }
        let sim = MjSim::from_xml_str(&format!(
            "<mujoco><worldbody>{bodies}</worldbody><actuator>{actuators}</actuator></mujoco>"
        ))
        .unwrap();
        let full: Vec<String> = names.iter().map(|n| format!("{prefix}{n}")).collect();
        GripperKind::recognise(&GripperActuators::from_names(&sim, &full).unwrap())
    };
    let fourier = |side: &str| -> Vec<String> {
        [
            "pinky_intermediate",
            "pinky_proximal",
            "ring_intermediate",
            "ring_proximal",
            "middle_intermediate",
            "middle_proximal",
            "index_intermediate",
            "index_proximal",
            "thumb_distal",
            "thumb_proximal_pitch",
            "thumb_proximal_yaw",
        ]
        .iter()
        .map(|f| format!("{side}_{f}_joint_drive"))
        .collect()
    };
    let inspire: Vec<String> = [
        "pinky_distal",
        "pinky_proximal",
        "ring_distal",
        "ring_proximal",
        "middle_distal",
        "middle_proximal",
        "index_distal",
        "index_proximal",
        "thumb_distal",
        "thumb_middle",
        "thumb_proximal_2",
        "thumb_proximal_1",
    ]
    .iter()
    .map(|f| format!("{f}_drive"))
    .collect();
    let robotiq3: Vec<String> = ["finger_1", "finger_2", "middle_finger", "finger_scissor"]
        .map(String::from)
        .to_vec();
    let cases = [
        ("gripper0_left_", fourier("L"), GripperKind::FourierLeftHand),
        (
            "gripper0_right_",
            fourier("R"),
            GripperKind::FourierRightHand,
        ),
        (
            "gripper0_left_",
            inspire.clone(),
            GripperKind::InspireLeftHand,
        ),
        (
            "gripper0_right_",
            inspire.clone(),
            GripperKind::InspireRightHand,
        ),
        (
            "gripper0_right_",
            robotiq3,
            GripperKind::RobotiqThreeFingerGripper,
        ),
    ];
    for (prefix, names, expected) in cases {
        assert_eq!(kind(prefix, &names).unwrap(), expected, "{prefix}{names:?}");
        assert_eq!(
            expected.dof(),
            GripperKind::from_robosuite_name(expected.robosuite_name())
                .unwrap()
                .dof()
        );
    }
    // A Fourier hand with one actuator missing is not one.
    let err = kind("gripper0_right_", &fourier("R")[..10])
        .unwrap_err()
        .to_string();
    assert!(err.contains("gripper_type"), "{err}");
}
