//! The crate's errors matched on, not read: real mistakes on the shipped
//! models give the variant and fields a caller acts on (issue 28 item 3).

use std::sync::Arc;

use mjcontrol::batch::{Batch, BatchError};
use mjcontrol::config::ControllerConfig;
use mjcontrol::error::{Indexed, Runner, Unusable};
use mjcontrol::nalgebra::Point3;
use mjcontrol::sim::JointType;
use mjcontrol::{ElementKind, Error, MjModel, MjSim};

use crate::support::{ARM7, ASSETS};

/// `config` (robosuite's JSON, one part) built on `sim`: its error, without
/// the part it is in.
fn build_error(sim: &MjSim, config: &str) -> Error {
    let config = ControllerConfig::from_json_str(config, "test.json").unwrap();
    config.build_loop(sim, None).unwrap_err()
}

/// arm7's robot as a model of its own, `edit` applied to its text.
fn arm_robot_with(edit: impl FnOnce(String) -> String) -> MjSim {
    let text = std::fs::read_to_string(format!("{ASSETS}/arm7_robot.xml")).unwrap();
    MjSim::from_xml_str(&edit(text)).unwrap()
}

#[test]
fn a_joint_velocity_config_on_a_joint_no_actuator_drives_names_the_joint() {
    let sim = arm_robot_with(|text| {
        let motor = r#"<motor name="torq_j7" joint="joint7" ctrlrange="-12 12"/>"#;
        assert!(text.contains(motor));
        text.replace(motor, "")
    });
    let err = build_error(
        &sim,
        r#"{"type": "JOINT_VELOCITY", "joints": ["joint1", "joint7"]}"#,
    );
    let joint7 = sim.model().joint_id("joint7").unwrap();
    match err.root() {
        Error::UnusableElement {
            kind: ElementKind::Joint,
            id,
            name,
            why: Unusable::NoActuator { actuators },
        } => {
            assert_eq!((*id, name.as_str()), (joint7, "joint7"));
            let motors: Vec<String> = (1..=6).map(|j| format!("torq_j{j}")).collect();
            assert_eq!(actuators, &motors);
        }
        other => panic!("{other:?}"),
    }
    let chain = err.chain();
    assert!(
        chain.contains(
            "joint \"joint7\": no actuator drives it; the model's actuators are: torq_j1, "
        ),
        "{chain}"
    );
}

#[test]
fn a_joint_listed_twice_and_an_actuator_without_a_range_are_the_elements_at_fault() {
    let sim = MjSim::from_xml_path(ARM7).unwrap();
    let err = build_error(
        &sim,
        r#"{"type": "JOINT_VELOCITY", "joints": ["joint2", "joint2"]}"#,
    );
    assert!(
        matches!(err.root(), Error::UnusableElement {
            kind: ElementKind::Joint, name, why: Unusable::ListedTwice, ..
        } if name == "joint2"),
        "{err:?}"
    );

    // Joints 1 to 4's motors lose their range; only torq_j3 is asked for.
    let sim = arm_robot_with(|text| text.replace(r#" ctrlrange="-87 87""#, ""));
    let err = build_error(
        &sim,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j3"]}"#,
    );
    let torq_j3 = sim.model().actuator_id("torq_j3").unwrap();
    assert!(
        matches!(err.root(), Error::UnusableElement {
            kind: ElementKind::Actuator, id, name, why: Unusable::NoControlRange
        } if *id == torq_j3 && name == "torq_j3"),
        "{err:?}"
    );
}

#[test]
fn a_ball_joint_is_not_one_dof_for_a_joint_controller() {
    // The arm's first joint made a ball joint.
    let sim = arm_robot_with(|text| {
        let joint = r#"<joint name="joint1" range="-2.8973 2.8973"/>"#;
        assert!(text.contains(joint));
        text.replace(joint, r#"<joint name="joint1" type="ball"/>"#)
    });
    let err = build_error(
        &sim,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j1"]}"#,
    );
    assert!(
        matches!(err.root(), Error::UnusableElement {
            kind: ElementKind::Joint, name, why: Unusable::NotOneDof { found: JointType::Ball }, ..
        } if name == "joint1"),
        "{err:?}"
    );
    let chain = err.chain();
    assert!(
        chain.ends_with(
            "joint \"joint1\": it is a ball joint; joint velocity control needs 1-DoF joints \
             (hinge or slide)"
        ),
        "{chain}"
    );
}

#[test]
fn a_gripper_config_on_the_arms_motors_is_a_config_error_not_a_gripper() {
    let sim = MjSim::from_xml_path(ARM7).unwrap();
    // Motors of hinge joints with ranges: usable actuators, but no gripper
    // robosuite has, so the config must name the gripper.
    let err = build_error(
        &sim,
        r#"{"type": "GRIP", "actuators": ["torq_j6", "torq_j7"]}"#,
    );
    assert!(
        matches!(err.root(), Error::Config { field, reason } if field == "gripper_type"
            && reason.contains("\"torq_j6\"")),
        "{err:?}"
    );
    // The same actuator twice is the actuator's fault.
    let err = build_error(
        &sim,
        r#"{"type": "GRIP", "actuators": ["torq_j6", "torq_j6"]}"#,
    );
    let torq_j6 = sim.model().actuator_id("torq_j6").unwrap();
    assert!(
        matches!(err.root(), Error::UnusableElement {
            kind: ElementKind::Actuator, id, name, why: Unusable::ListedTwice
        } if *id == torq_j6 && name == "torq_j6"),
        "{err:?}"
    );
}

#[test]
fn a_block_of_the_tabletop_is_no_mocap_body() {
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7_tabletop.xml")).unwrap();
    let block = sim.model().body_id("block1").unwrap();
    let err = sim.set_mocap_pos(block, Point3::origin()).unwrap_err();
    match &err {
        Error::UnusableElement {
            kind: ElementKind::Body,
            id,
            name,
            why: Unusable::NotMocap { mocap_bodies },
        } => {
            assert_eq!((*id, name.as_str()), (block, "block1"));
            assert!(mocap_bodies.is_empty());
        }
        other => panic!("{other:?}"),
    }
    assert!(
        err.to_string()
            .ends_with("the model's mocap bodies are: (none)"),
        "{err}"
    );
}

#[test]
fn indexes_beyond_the_dofs_and_contacts_say_how_many_there_are() {
    let mut sim = MjSim::from_xml_path(ARM7).unwrap();
    sim.forward().unwrap();
    let mut out = [0.0; 4];
    let err = sim.mass_matrix_block(&[0, 7], &mut out).unwrap_err();
    assert!(
        matches!(
            err,
            Error::IndexBeyond {
                what: Indexed::Dof,
                index: 7,
                count: 7
            }
        ),
        "{err:?}"
    );
    assert_eq!(err.to_string(), "dof 7: the model has 7 dofs (0 to 6)");
    let err = sim.contact(0).map(|_| ()).unwrap_err();
    assert!(
        matches!(
            err,
            Error::IndexBeyond {
                what: Indexed::Contact,
                index: 0,
                count: 0
            }
        ),
        "{err:?}"
    );
}

#[test]
fn an_rk4_model_and_a_batch_of_nothing_are_refused_with_what_to_change() {
    let sim = arm_robot_with(|text| text.replace("integrator=\"Euler\"", "integrator=\"RK4\""));
    let err = build_error(
        &sim,
        r#"{"type": "JOINT_VELOCITY", "actuators": ["torq_j1"]}"#,
    );
    assert!(
        matches!(err.root(), Error::UnsupportedModel { what, .. } if what.contains("RK4")),
        "{err:?}"
    );

    let model = Arc::new(MjModel::from_xml_path(ARM7).unwrap());
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
    for (envs, threads) in [(0, 1), (2, 0)] {
        let err = Batch::builder(Arc::clone(&model), config.clone())
            .envs(envs)
            .threads(threads)
            .build()
            .map(|_| ())
            .unwrap_err();
        assert!(
            matches!(
                err,
                BatchError::Batch(Error::RunOptions {
                    runner: Runner::Batch,
                    ..
                })
            ),
            "{err:?}"
        );
    }
}

#[test]
fn a_model_of_newer_mujoco_names_the_library_s_adapter() {
    let xml = r#"<mujoco><asset>
        <mesh name="m" inertia="shell" vertex="0 0 0  0.1 0 0  0 0.1 0  0 0 0.1"/>
      </asset><worldbody><geom type="mesh" mesh="m"/></worldbody></mujoco>"#;
    let err = MjModel::from_xml_str(xml).unwrap_err();
    match &err {
        Error::NewerMjcf { construct, .. } => {
            assert_eq!(
                (construct.element, construct.attribute),
                ("mesh", "inertia")
            );
        }
        other => panic!("{other:?}"),
    }
    let text = err.to_string();
    assert!(
        text.ends_with("mjcontrol::adapt::adapt_file rewrites it for 2.2.2"),
        "{text}"
    );
}

#[test]
fn the_library_names_no_command_line_flag() {
    let err = Error::DroppedPhysics {
        warning: "contact buffer full (1 contacts), contacts were dropped".to_owned(),
        attribute: "nconmax",
        time: 0.5,
    };
    let text = err.to_string();
    assert!(
        text.ends_with("(or accept dropped contacts: MjSim::set_allow_dropped_contacts)"),
        "{text}"
    );
    assert!(!text.contains("--"), "{text}");
}
