//! robosuite-format configs and the controller factory.

mod common;

use mjcontrol::config::{ControllerConfig, ControllerKind, Drives};
use mjcontrol::controllers::{ImpedanceMode, JointVelocityConfig};
use mjcontrol::sim::MjSim;
use mjcontrol::Error;

const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

/// robosuite's shipped `controllers/config/default/parts/joint_velocity.json`.
const ROBOSUITE_JOINT_VELOCITY: &str = r#"{
    "type" : "JOINT_VELOCITY",
    "input_max": 1,
    "input_min": -1,
    "output_max": 0.5,
    "output_min": -0.5,
    "kp": 3.0,
    "velocity_limits": [-1,1],
    "interpolation": null,
    "ramp_ratio": 0.2
  }"#;

fn parse(text: &str) -> Result<ControllerConfig, Error> {
    ControllerConfig::from_json_str(text, "test.json")
}

fn config_error(text: &str) -> (String, String) {
    match parse(text) {
        Err(Error::Config { field, reason }) => (field, reason),
        other => panic!("expected a config error, got {other:?}"),
    }
}

#[test]
fn robosuites_own_joint_velocity_json_parses() {
    let config = parse(ROBOSUITE_JOINT_VELOCITY).unwrap();
    assert_eq!(config.parts.len(), 1);
    let part = &config.parts[0];
    assert_eq!(part.name, "right");
    assert_eq!(part.drives, None);
    assert_eq!(
        part.controller,
        ControllerKind::JointVelocity(JointVelocityConfig::robosuite_default_json())
    );
}

#[test]
fn every_shipped_config_round_trips_and_builds_on_its_model() {
    let cases = [
        ("arm.json", "arm7.xml", vec![("right", "JOINT_VELOCITY", 7)]),
        (
            "base.json",
            "mobile_base.xml",
            vec![("base", "JOINT_VELOCITY", 3)],
        ),
        (
            "legacy_base.json",
            "mobile_base_legacy.xml",
            vec![("base", "JOINT_VELOCITY", 3)],
        ),
        (
            "mobile_manipulator.json",
            "mobile_manipulator.xml",
            vec![
                ("right", "JOINT_VELOCITY", 7),
                ("base", "JOINT_VELOCITY", 3),
            ],
        ),
    ];
    for (file, model, expected) in cases {
        let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{file}")).unwrap();
        let text = serde_json::to_string_pretty(&config.to_json()).unwrap();
        assert_eq!(
            ControllerConfig::from_json_str(&text, file).unwrap(),
            config,
            "{file} round trip"
        );
        let sim = MjSim::from_xml_path(format!("{ASSETS}/{model}")).unwrap();
        let parts = config.build(&sim).unwrap();
        let got: Vec<(&str, &str, usize)> = parts
            .iter()
            .map(|(n, c)| (n.as_str(), c.name(), c.control_dim()))
            .collect();
        assert_eq!(got, expected, "{file}");
    }
    let legacy = ControllerConfig::from_path(format!("{ASSETS}/configs/legacy_base.json")).unwrap();
    assert!(matches!(
        legacy.parts[0].controller,
        ControllerKind::LegacyMobileBase(_)
    ));
}

#[test]
fn robosuite_arms_grouping_file_order_and_explicit_ordering() {
    let text = r#"{"type": "BASIC", "body_parts": {
        "base": {"type": "JOINT_VELOCITY", "joints": ["a", "b"]},
        "arms": {"right": {"type": "JOINT_VELOCITY", "joints": ["r"]},
                 "left": {"type": "JOINT_VELOCITY", "joints": ["l"]}}
    }}"#;
    let names = |c: &ControllerConfig| c.parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&parse(text).unwrap()), ["base", "right", "left"]);
    let ordered = text.replacen(
        "\"body_parts\"",
        "\"body_part_ordering\": [\"left\", \"right\", \"base\"], \"body_parts\"",
        1,
    );
    assert_eq!(names(&parse(&ordered).unwrap()), ["left", "right", "base"]);
    let bad = text.replacen(
        "\"body_parts\"",
        "\"body_part_ordering\": [\"left\", \"torso\"], \"body_parts\"",
        1,
    );
    let (field, reason) = config_error(&bad);
    assert_eq!(field, "test.json: body_part_ordering");
    assert!(reason.contains("\"torso\" is not a body part"), "{reason}");
    let short = text.replacen(
        "\"body_parts\"",
        "\"body_part_ordering\": [\"left\", \"right\"], \"body_parts\"",
        1,
    );
    assert!(config_error(&short).1.contains("does not list base"));
}

#[test]
fn misspelt_keys_and_wrong_types_name_the_key_and_file() {
    let (field, reason) = config_error(r#"{"type": "JOINT_VELOCITY", "kpp": 3}"#);
    assert_eq!(field, "test.json: kpp");
    assert!(
        reason.contains("did you mean \"kp\"") && reason.contains("velocity_limits"),
        "{reason}"
    );
    let (field, reason) =
        config_error(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "kp": "high"}}}"#);
    assert_eq!(field, "test.json: body_parts.right.kp");
    assert!(reason.contains("the string \"high\""), "{reason}");
    let (field, _) = config_error(r#"{"type": "JOINT_VELOCITY", "velocity_limits": [1, 2, 3]}"#);
    assert_eq!(field, "test.json: velocity_limits");
    let (field, _) = config_error(r#"{"type": "JOINT_VELOCITY", "output_max": [1, "x"]}"#);
    assert_eq!(field, "test.json: output_max.[1]");
    let (field, reason) = config_error(r#"{"type": "JOINT_VELOCITY", "interpolation": "cubic"}"#);
    assert_eq!(field, "test.json: interpolation");
    assert!(reason.contains("\"linear\""), "{reason}");
    let (field, reason) =
        config_error(r#"{"type": "JOINT_VELOCITY_LEGACY", "impedance_mode": "stiff"}"#);
    assert_eq!(field, "test.json: impedance_mode");
    assert!(
        reason.contains("fixed, variable, variable_kp") && !reason.contains("invalid"),
        "{reason}"
    );
    let (_, reason) = config_error("{ not json");
    assert!(reason.contains("not valid JSON"), "{reason}");
}

#[test]
fn keys_robosuite_ignores_are_accepted() {
    let config = parse(
        r#"{"type": "JOINT_VELOCITY", "kd": 200, "kv": 200, "input_type": "delta",
            "damping_ratio": 1, "impedance_mode": "fixed", "kp_limits": [0, 300]}"#,
    )
    .unwrap();
    assert!(matches!(
        config.parts[0].controller,
        ControllerKind::JointVelocity(_)
    ));
}

#[test]
fn unsupported_types_list_the_supported_pairs() {
    let supported =
        "right/left/torso/head: JOINT_VELOCITY; base: JOINT_VELOCITY or JOINT_VELOCITY_LEGACY";
    let (field, reason) =
        config_error(r#"{"body_parts": {"arms": {"right": {"type": "OSC_POSE"}}}}"#);
    assert_eq!(field, "test.json: body_parts.arms.right.type");
    assert!(
        reason.contains("\"OSC_POSE\"") && reason.contains(supported),
        "{reason}"
    );
    let (_, reason) =
        config_error(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY_LEGACY"}}}"#);
    assert!(reason.contains(supported), "{reason}");
    let (_, reason) = config_error(r#"{"body_parts": {"legs": {"type": "JOINT_VELOCITY"}}}"#);
    assert!(reason.contains("unknown part \"legs\""), "{reason}");
    let (field, reason) = config_error(
        r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "gripper": {"type": "GRIP"}}}}"#,
    );
    assert_eq!(field, "test.json: body_parts.right.gripper");
    assert!(reason.contains("GRIP"), "{reason}");
    let (_, reason) = config_error(r#"{"type": "WHOLE_BODY_IK", "body_parts": {}}"#);
    assert!(reason.contains("BASIC"), "{reason}");
    let (_, reason) = config_error(
        r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "center_site": "x"}}}"#,
    );
    assert!(reason.contains("base only"), "{reason}");
}

#[test]
fn base_settings_are_read() {
    let config = parse(
        r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "actuators": ["a", "b", "c"],
            "impedance_mode": "variable", "kp": [10, 20, 30], "kp_limits": [1, [50, 60, 70]],
            "damping_ratio_limits": [0, 2], "naming_prefix": "mobilebase0_", "interpolation": "linear"}}}"#,
    )
    .unwrap();
    let part = &config.parts[0];
    assert_eq!(
        part.drives,
        Some(Drives::Actuators(vec!["a".into(), "b".into(), "c".into()]))
    );
    let ControllerKind::MobileBase(c) = &part.controller else {
        panic!()
    };
    assert_eq!(c.impedance_mode, ImpedanceMode::Variable);
    assert_eq!(c.center_site_name(), "mobilebase0_center");
    assert_eq!(c.kp_limits.1, vec![50.0, 60.0, 70.0].into());
}

#[test]
fn the_factory_reports_missing_or_unknown_elements() {
    let sim = MjSim::from_xml_path(common::ARM7).unwrap();
    let err = parse(ROBOSUITE_JOINT_VELOCITY)
        .unwrap()
        .build(&sim)
        .err()
        .unwrap()
        .to_string();
    assert!(
        err.contains("part \"right\"") && err.contains("\"joints\""),
        "{err}"
    );
    let config = parse(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "actuators": ["torq_j1", "torq_j9"]}}}"#).unwrap();
    let err = config.build(&sim).err().unwrap().to_string();
    assert!(
        err.contains("\"torq_j9\"") && err.contains("\"torq_j7\""),
        "{err}"
    );
    let (_, reason) =
        config_error(r#"{"type": "JOINT_VELOCITY", "joints": ["a"], "actuators": ["b"]}"#);
    assert!(reason.contains("not both"), "{reason}");
    // Joints and actuators name the same thing.
    let by_joints = parse(r#"{"type": "JOINT_VELOCITY", "joints": ["joint1", "joint2"]}"#)
        .unwrap()
        .build(&sim)
        .unwrap();
    let by_actuators = parse(r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j1", "torq_j2"]}"#)
        .unwrap()
        .build(&sim)
        .unwrap();
    assert_eq!(by_joints[0].1.joints(), by_actuators[0].1.joints());
}
