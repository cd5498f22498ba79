//! robosuite-format configs and the controller factory.

use crate::support;
use mjcontrol::config::{ControllerConfig, Drives, Registry};
use mjcontrol::controllers::{
    BaseFrame, ImpedanceMode, Interpolation, JointVelocityConfig, MobileBaseConfig,
};
use mjcontrol::sim::MjSim;
use mjcontrol::Error;

use crate::support::ASSETS;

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

/// The path of a JSON syntax or type error, and the whole message.
fn json_error(text: &str) -> (String, String) {
    match parse(text) {
        Err(e @ Error::Json { .. }) => {
            let Error::Json { path, .. } = &e else {
                unreachable!()
            };
            (path.clone(), e.chain())
        }
        other => panic!("expected a JSON error, got {other:?}"),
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
        part.settings::<JointVelocityConfig>(),
        Some(&JointVelocityConfig::robosuite_default_json())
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
    let Some(c) = legacy.parts[0].settings::<MobileBaseConfig>() else {
        panic!("{legacy:?}")
    };
    assert_eq!(c.frame, BaseFrame::Legacy);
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
    let (path, message) =
        json_error(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "kp": "high"}}}"#);
    assert_eq!(path, "body_parts.right.kp");
    assert!(
        message.contains("test.json: body_parts.right.kp")
            && message.contains("string \"high\"")
            && message.contains("a number or a list of numbers"),
        "{message}"
    );
    let (path, message) = json_error(r#"{"type": "JOINT_VELOCITY", "velocity_limits": [1, 2, 3]}"#);
    assert_eq!(path, "velocity_limits");
    assert!(message.contains("[min, max]"), "{message}");
    let (path, message) = json_error(r#"{"type": "JOINT_VELOCITY", "output_max": [1, "x"]}"#);
    assert_eq!(path, "output_max[1]");
    assert!(message.contains("a number"), "{message}");
    let (path, message) = json_error(r#"{"type": "JOINT_VELOCITY", "interpolation": "cubic"}"#);
    assert_eq!(path, "interpolation");
    assert!(
        message.contains("\"cubic\"") && message.contains("\"linear\", null or \"null\""),
        "{message}"
    );
    let (path, message) =
        json_error(r#"{"type": "JOINT_VELOCITY_LEGACY", "impedance_mode": "stiff"}"#);
    assert_eq!(path, "impedance_mode");
    assert!(
        message.contains("`fixed`, `variable`, `variable_kp`"),
        "{message}"
    );
    let (path, message) =
        json_error(r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "kp_limits": 5}}}"#);
    assert_eq!(path, "body_parts.base.kp_limits");
    assert!(message.contains("[min, max]"), "{message}");
    let (path, message) = json_error("{ not json");
    assert_eq!(path, ".");
    assert!(message.contains("line 1 column 3"), "{message}");
    let (path, _) = json_error(r#"{"type": "JOINT_VELOCITY"} trailing"#);
    assert_eq!(path, ".");
    let (path, _) = json_error(r#"["JOINT_VELOCITY"]"#);
    assert_eq!(path, ".");
}

#[test]
fn a_string_for_kp_is_a_json_error_at_its_path() {
    let err = parse(r#"{"body_parts": {"arms": {"left": {"type": "JOINT_VELOCITY", "kp": "3"}}}}"#)
        .unwrap_err();
    let Error::Json { origin, path, .. } = &err else {
        panic!("{err:?}")
    };
    assert_eq!(
        (origin.as_str(), path.as_str()),
        ("test.json", "body_parts.arms.left.kp")
    );
    // Display is the outer error only; the chain has serde's words.
    assert!(!err.to_string().contains("invalid type"), "{err}");
    assert!(
        err.chain().contains("invalid type: string \"3\""),
        "{}",
        err.chain()
    );
}

#[test]
fn unknown_keys_name_the_path_the_valid_keys_and_a_likely_key() {
    let (field, reason) = config_error(
        r#"{"type": "BASIC", "body_parts": {"arms": {"right": {"type": "JOINT_VELOCITY", "polcy_freq": 20}}}}"#,
    );
    assert_eq!(field, "test.json: body_parts.arms.right.polcy_freq");
    assert!(
        reason.contains("did you mean \"policy_freq\"")
            && reason.contains("a JOINT_VELOCITY part")
            && reason.contains("type, joints, actuators, input_max"),
        "{reason}"
    );
    let (field, reason) =
        config_error(r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "dampingratio": 1}}}"#);
    assert_eq!(field, "test.json: body_parts.base.dampingratio");
    assert!(
        reason.contains("did you mean \"damping_ratio\"") && reason.contains("center_site"),
        "{reason}"
    );
    let (field, reason) = config_error(r#"{"body_parts": {}, "body_part_order": []}"#);
    assert_eq!(field, "test.json: body_part_order");
    assert!(
        reason.contains("did you mean \"body_part_ordering\""),
        "{reason}"
    );
    let (field, reason) = config_error(r#"{"type": "JOINT_VELOCITY", "gains": 3}"#);
    assert_eq!(field, "test.json: gains");
    assert!(!reason.contains("did you mean"), "{reason}");
}

#[test]
fn a_key_given_twice_is_an_error() {
    let (field, reason) =
        config_error(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "kp": 3, "kp": 5}}}"#);
    assert_eq!(field, "test.json: body_parts.right.kp");
    assert!(reason.contains("twice"), "{reason}");
    let (field, _) = config_error(r#"{"type": "JOINT_VELOCITY", "type": "JOINT_VELOCITY"}"#);
    assert_eq!(field, "test.json: type");
    let (field, _) = config_error(
        r#"{"body_parts": {"arms": {"right": {"type": "JOINT_VELOCITY"}}, "arms": {}}}"#,
    );
    assert_eq!(field, "test.json: body_parts.arms");
}

#[test]
fn a_negative_kp_or_an_inverted_range_is_refused_when_built() {
    let sim = support::arm_at_home();
    let build_error = |settings: &str| {
        let text = format!(
            r#"{{"type": "JOINT_VELOCITY", "actuators": ["torq_j1", "torq_j2", "torq_j3"], {settings}}}"#
        );
        let err = parse(&text).unwrap().build(&sim).err().expect("refused");
        assert!(
            matches!(&err, Error::InPart { part, .. } if part == "right"),
            "{err:?}"
        );
        err.chain()
    };
    let msg = build_error(r#""kp": [1, 2, -0.5]"#);
    assert!(
        msg.contains("kp") && msg.contains("-0.5 is negative"),
        "{msg}"
    );
    let msg = build_error(r#""input_min": 1, "input_max": -1"#);
    assert!(msg.contains("input_min 1 exceeds input_max -1"), "{msg}");
    let msg = build_error(r#""output_min": [0, 0.6, 0], "output_max": 0.5"#);
    assert!(
        msg.contains("output_min 0.6 exceeds output_max 0.5 for dimension 1"),
        "{msg}"
    );
    // Zero holds no velocity but is not nonsense.
    let text = r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j1"], "kp": 0}"#;
    parse(text).unwrap().build(&sim).unwrap();
}

#[test]
fn null_means_the_default() {
    let config = parse(
        r#"{"type": "JOINT_VELOCITY", "kp": null, "velocity_limits": null, "interpolation": "null",
            "joints": null, "use_torque_compensation": null}"#,
    )
    .unwrap();
    assert_eq!(config.parts[0].drives, None);
    assert_eq!(
        config.parts[0].settings::<JointVelocityConfig>(),
        Some(&JointVelocityConfig::default())
    );
    let config = parse(r#"{"type": "JOINT_VELOCITY", "interpolation": "linear"}"#).unwrap();
    let Some(c) = config.parts[0].settings::<JointVelocityConfig>() else {
        panic!()
    };
    assert_eq!(c.interpolation, Some(Interpolation::Linear));
}

#[test]
fn joint_velocity_legacy_is_the_legacy_base_frame() {
    let frame = |text: &str| {
        let config = parse(text).unwrap();
        let part = config.part("base").expect("a base part");
        match part.settings::<MobileBaseConfig>() {
            Some(c) => c.frame,
            None => panic!("{part:?}"),
        }
    };
    assert_eq!(
        frame(r#"{"type": "JOINT_VELOCITY_LEGACY"}"#),
        BaseFrame::Legacy
    );
    assert_eq!(
        frame(r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY_LEGACY"}}}"#),
        BaseFrame::Legacy
    );
    assert_eq!(
        frame(r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY"}}}"#),
        BaseFrame::Standard
    );
    // The frame is the type's to decide, not a key.
    let (field, _) =
        config_error(r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "frame": "legacy"}}}"#);
    assert_eq!(field, "test.json: body_parts.base.frame");
    // And it survives the round trip.
    let config = parse(r#"{"type": "JOINT_VELOCITY_LEGACY", "joints": ["a"]}"#).unwrap();
    let json = config.to_json();
    assert_eq!(
        json["body_parts"]["base"]["type"],
        serde_json::json!("JOINT_VELOCITY_LEGACY")
    );
    assert_eq!(parse(&json.to_string()).unwrap(), config);
}

#[test]
fn a_missing_file_is_an_io_error() {
    let err = ControllerConfig::from_path("/nonexistent/controller.json").unwrap_err();
    assert!(
        matches!(
            &err,
            Error::Io {
                action: "read the config",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(
        err.chain().contains("/nonexistent/controller.json"),
        "{}",
        err.chain()
    );
}

#[test]
fn keys_robosuite_ignores_are_accepted() {
    let config = parse(
        r#"{"type": "JOINT_VELOCITY", "kd": 200, "kv": 200, "input_type": "delta",
            "damping_ratio": 1, "impedance_mode": "fixed", "kp_limits": [0, 300],
            "qpos_limits": null, "ik_verbose": false}"#,
    )
    .unwrap();
    assert_eq!(
        config.parts[0].settings::<JointVelocityConfig>(),
        Some(&JointVelocityConfig::default())
    );
    let config = parse(
        r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "velocity_limits": [-1, 1],
            "ramp_ratio": 0.5, "use_torque_compensation": false, "interpolation": "linear",
            "control_delta": true}},
          "composite_controller_specific_configs": {}}"#,
    )
    .unwrap();
    assert!(config.parts[0].settings::<MobileBaseConfig>().is_some());
    // Ignored, but still well-formed: a misspelt value is not hidden.
    let (path, _) = json_error(
        r#"{"body_parts": {"base": {"type": "JOINT_VELOCITY", "interpolation": "cubic"}}}"#,
    );
    assert_eq!(path, "body_parts.base.interpolation");
}

#[test]
fn unsupported_types_list_the_supported_pairs() {
    let supported = &Registry::robosuite().supported();
    assert_eq!(
        supported,
        "right/left: JOINT_VELOCITY or JOINT_POSITION or JOINT_TORQUE or OSC_POSE or OSC_POSITION; \
         torso/head: JOINT_VELOCITY or JOINT_POSITION; \
         base: JOINT_VELOCITY or JOINT_VELOCITY_LEGACY; legs: JOINT_POSITION or JOINT_TORQUE; \
         right_gripper/left_gripper: GRIP"
    );
    let (field, reason) =
        config_error(r#"{"body_parts": {"arms": {"right": {"type": "IK_POSE"}}}}"#);
    assert_eq!(field, "test.json: body_parts.arms.right.type");
    assert!(
        reason.contains("\"IK_POSE\"")
            && reason.contains("inverse kinematics")
            && reason.contains(supported),
        "{reason}"
    );
    let (_, reason) = config_error(r#"{"body_parts": {"torso": {"type": "OSC_POSE"}}}"#);
    assert!(
        reason.contains("not supported for part \"torso\""),
        "{reason}"
    );
    let (_, reason) =
        config_error(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY_LEGACY"}}}"#);
    assert!(reason.contains(supported), "{reason}");
    let (_, reason) = config_error(r#"{"body_parts": {"wings": {"type": "JOINT_VELOCITY"}}}"#);
    assert!(reason.contains("unknown part \"wings\""), "{reason}");
    let (field, reason) = config_error(
        r#"{"body_parts": {"torso": {"type": "JOINT_VELOCITY", "gripper": {"type": "GRIP"}}}}"#,
    );
    assert_eq!(field, "test.json: body_parts.torso.gripper");
    assert!(
        reason.contains("GRIP") && reason.contains("torso_gripper"),
        "{reason}"
    );
    let (_, reason) = config_error(r#"{"type": "WHOLE_BODY_IK", "body_parts": {}}"#);
    assert!(reason.contains("BASIC"), "{reason}");
    let (_, reason) = config_error(
        r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "center_site": "x"}}}"#,
    );
    assert!(reason.contains("base only"), "{reason}");
    let (field, reason) = config_error(r#"{"type": "JOINT_VELOCITY", "naming_prefix": "robot0_"}"#);
    assert_eq!(field, "test.json: naming_prefix");
    assert!(reason.contains("base only"), "{reason}");
    let (field, reason) = config_error(r#"{"body_parts": {"right": {"kp": 3}}}"#);
    assert_eq!(field, "test.json: body_parts.right");
    assert!(reason.contains("no \"type\""), "{reason}");
    let (field, reason) = config_error(r#"{"type": "BASIC", "body_parts": {}}"#);
    assert_eq!(field, "test.json: body_parts");
    assert!(reason.contains("no body parts"), "{reason}");
    let (field, reason) = config_error(r#"{"type": "JOINT_VELOCITY", "joints": []}"#);
    assert_eq!(field, "test.json: joints");
    assert!(reason.contains("empty"), "{reason}");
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
    let Some(c) = part.settings::<MobileBaseConfig>() else {
        panic!()
    };
    assert_eq!(c.impedance_mode, ImpedanceMode::Variable);
    assert_eq!(c.center_site_name(), "mobilebase0_center");
    assert_eq!(c.kp_limits.max, vec![50.0, 60.0, 70.0].into());
}

#[test]
fn the_factory_reports_missing_or_unknown_elements() {
    let sim = MjSim::from_xml_path(support::ARM7).unwrap();
    let err = parse(ROBOSUITE_JOINT_VELOCITY)
        .unwrap()
        .build(&sim)
        .err()
        .unwrap()
        .chain();
    assert!(
        err.contains("part \"right\"") && err.contains("\"joints\""),
        "{err}"
    );
    let config = parse(r#"{"body_parts": {"right": {"type": "JOINT_VELOCITY", "actuators": ["torq_j1", "torq_j9"]}}}"#).unwrap();
    let err = config.build(&sim).err().unwrap().chain();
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
    assert_eq!(by_joints[0].1.actuators(), by_actuators[0].1.actuators());
}

#[test]
fn a_byte_order_mark_is_skipped_and_plurals_read_right() {
    // Some editors start UTF-8 files with a byte-order mark; the CSV
    // readers skip it, and so does the config reader.
    let with_mark = format!("\u{feff}{ROBOSUITE_JOINT_VELOCITY}");
    assert_eq!(
        parse(&with_mark).unwrap(),
        parse(ROBOSUITE_JOINT_VELOCITY).unwrap()
    );
    let sim = MjSim::from_xml_path(support::ARM7).unwrap();
    let err = sim.model().body_id("hand").unwrap_err().to_string();
    assert!(err.contains("its bodies are: \"world\""), "{err}");
    let err = sim.model().keyframe_id("away").unwrap_err().to_string();
    assert!(err.contains("its keyframes are: \"home\""), "{err}");
}
