//! The mobile base controller (docs/behaviour.md sections 4-6) against real physics.
#![allow(clippy::needless_range_loop)] // index-by-joint reads best in numeric checks

use std::f64::consts::FRAC_PI_2;

use mjcontrol::controllers::Bounds;
use mjcontrol::controllers::{
    yaw_of, BaseFrame, Controller, ImpedanceMode, JointSet, JointVelocityConfig,
    JointVelocityController, MobileBaseConfig, MobileBaseJointVelocityController,
};
use mjcontrol::sim::MjSim;
use mjcontrol::{ControlLoop, Error};
use nalgebra::{Matrix3, Rotation3};

const BASE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mobile_base.xml");
const LEGACY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mobile_base_legacy.xml");
const MANIPULATOR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mobile_manipulator.xml");
const BASE_JOINTS: [&str; 3] = [
    "joint_mobile_forward",
    "joint_mobile_side",
    "joint_mobile_yaw",
];

fn load(path: &str) -> MjSim {
    let mut sim = MjSim::from_xml_path(path).unwrap();
    sim.forward().unwrap();
    sim
}

fn standard(sim: &MjSim) -> MobileBaseJointVelocityController {
    MobileBaseJointVelocityController::new(sim, &BASE_JOINTS, MobileBaseConfig::default()).unwrap()
}

fn legacy_config() -> MobileBaseConfig {
    MobileBaseConfig {
        frame: BaseFrame::Legacy,
        ..MobileBaseConfig::default()
    }
}

fn legacy(sim: &MjSim) -> MobileBaseJointVelocityController {
    MobileBaseJointVelocityController::new(sim, &BASE_JOINTS, legacy_config()).unwrap()
}

/// Puts the base at yaw `theta` (rad) directly through qpos.
fn set_yaw(sim: &mut MjSim, theta: f64) {
    let yaw = sim
        .model()
        .joint_qpos_addr(sim.model().joint_id("joint_mobile_yaw").unwrap())
        .unwrap();
    sim.qpos_mut()[yaw] = theta;
    sim.forward().unwrap();
}

/// The base's `initial_yaw` or `current_yaw` (rad), as its saved state
/// holds it.
fn yaw(base: &MobileBaseJointVelocityController, which: &str) -> f64 {
    base.save_state().get_scalar(which).unwrap()
}

/// The rotation of the last `set_goal`: current minus initial yaw.
fn theta_of(base: &MobileBaseJointVelocityController) -> f64 {
    yaw(base, "current_yaw") - yaw(base, "initial_yaw")
}

fn center_xy(sim: &MjSim) -> (f64, f64) {
    let p = sim
        .site_xpos(sim.model().site_id("center").unwrap())
        .unwrap();
    (p[0], p[1])
}

fn center_yaw(sim: &MjSim) -> f64 {
    yaw_of(
        &sim.site_xmat(sim.model().site_id("center").unwrap())
            .unwrap(),
    )
}

#[test]
fn yaw_of_rotation_matrices() {
    for theta in [0.0, 0.3, -1.2, 2.9, -3.1] {
        let (s, c) = f64::sin_cos(theta);
        let rz = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let rz = Rotation3::from_matrix_unchecked(rz);
        assert!((yaw_of(&rz) - theta).abs() < 1e-15, "{theta}");
    }
    // Gimbal lock: cy = 0, yaw defined as 0.
    let lock = Matrix3::new(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, -1.0, 0.0, 0.0);
    assert_eq!(yaw_of(&Rotation3::from_matrix_unchecked(lock)), 0.0);
}

#[test]
fn output_maps_the_goal_onto_the_ctrlrange_and_the_loop_clips() {
    let xml = std::fs::read_to_string(BASE)
        .unwrap()
        .replace("ctrlrange=\"-1.5 1.5\"", "ctrlrange=\"-0.5 1.5\"");
    let mut sim = MjSim::from_xml_str(&xml).unwrap();
    sim.forward().unwrap();
    let mut base = standard(&sim);
    base.set_goal(&sim, &[0.4, -2.0, 0.5]).unwrap();
    let out = base.run_controller(&sim).unwrap().to_vec();
    // (hi + lo)/2 + (hi - lo)/2 * goal: [-1, 1], [-1, 1], [-0.5, 1.5]
    assert_eq!(out, vec![0.4, -2.0, 0.5 + 1.0 * 0.5]);
    let mut control = ControlLoop::builder()
        .part("base", base)
        .build(&sim)
        .unwrap();
    control.policy_step(&mut sim, &[0.4, -2.0, 0.5]).unwrap();
    assert_eq!(sim.ctrl(), &[0.4, -1.0, 1.0], "the loop clips to ctrlrange");
}

#[test]
fn rotation_into_the_initial_frame_matches_spec_for_several_angles() {
    for theta in [0.0, 0.4, FRAC_PI_2, -2.0, 3.0] {
        let mut sim = load(BASE);
        let mut base = standard(&sim);
        set_yaw(&mut sim, theta);
        let v = [0.7, -0.3, 0.2];
        base.set_goal(&sim, &v).unwrap();
        let (s, c) = theta.sin_cos();
        let expected = [v[0] * c - v[1] * s, v[0] * s + v[1] * c, v[2]];
        let goal = base.goal().unwrap();
        for i in 0..3 {
            assert!(
                (goal[i] - expected[i]).abs() < 1e-12,
                "theta {theta}: {goal:?} vs {expected:?}"
            );
        }
        assert!((theta_of(&base) - theta).abs() < 1e-12);
        assert_eq!(yaw(&base, "initial_yaw"), 0.0);
    }
}

#[test]
fn legacy_reversed_reorders_then_rotates_backwards() {
    for theta in [0.0, 0.4, FRAC_PI_2, -2.0, 3.0] {
        let mut sim = load(LEGACY);
        let mut base = legacy(&sim);
        set_yaw(&mut sim, theta);
        let v = [0.7, -0.3, 0.2];
        base.set_goal(&sim, &v).unwrap();
        let (s, c) = theta.sin_cos();
        let (r0, r1) = (v[1], v[0]);
        let expected = [r0 * c + r1 * s, -r0 * s + r1 * c, v[2]];
        let goal = base.goal().unwrap();
        for i in 0..3 {
            assert!(
                (goal[i] - expected[i]).abs() < 1e-12,
                "theta {theta}: {goal:?} vs {expected:?}"
            );
        }
    }
}

#[test]
fn legacy_on_the_standard_model_is_the_standard_controller() {
    let mut sim = load(BASE);
    let mut a = standard(&sim);
    let mut b = legacy(&sim);
    for (k, theta) in [0.0, 0.7, -1.9].into_iter().enumerate() {
        set_yaw(&mut sim, theta);
        let action = [0.5 - 0.2 * k as f64, 0.3, -0.4];
        a.set_goal(&sim, &action).unwrap();
        b.set_goal(&sim, &action).unwrap();
        assert_eq!(a.goal(), b.goal());
        assert_eq!(
            a.run_controller(&sim).unwrap(),
            b.run_controller(&sim).unwrap()
        );
    }
}

/// Turns the base to about +90 degrees with yaw commands, stops it, then
/// drives "forward" and returns (heading, direction of travel) in radians.
fn turn_then_forward(
    path: &str,
    build: fn(&MjSim) -> Box<dyn Controller>,
    forward: [f64; 3],
) -> (f64, f64) {
    let mut sim = load(path);
    let mut control = ControlLoop::builder()
        .boxed_part("base", build(&sim))
        .build(&sim)
        .unwrap();
    for _ in 0..60 {
        // yaw ctrl = 1.5 * action rad/s; a proportional turn towards 90 deg
        let a = (2.0 * (FRAC_PI_2 - center_yaw(&sim)) / 1.5).clamp(-1.0, 1.0);
        control.policy_step(&mut sim, &[0.0, 0.0, a]).unwrap();
    }
    for _ in 0..20 {
        control.policy_step(&mut sim, &[0.0; 3]).unwrap();
    }
    let heading = center_yaw(&sim);
    assert!((heading - FRAC_PI_2).abs() < 0.05, "turned to {heading}");
    let (x0, y0) = center_xy(&sim);
    for _ in 0..40 {
        control.policy_step(&mut sim, &forward).unwrap();
    }
    let (x1, y1) = center_xy(&sim);
    assert!(
        ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt() > 0.5,
        "the base moved"
    );
    assert!((center_yaw(&sim) - heading).abs() < 0.01, "without turning");
    (heading, (y1 - y0).atan2(x1 - x0))
}

#[test]
fn forward_moves_along_the_current_heading() {
    let (heading, travel) = turn_then_forward(BASE, |sim| Box::new(standard(sim)), [0.5, 0.0, 0.0]);
    assert!(
        (travel - heading).abs().to_degrees() < 2.0,
        "heading {heading}, travel {travel}"
    );
}

#[test]
fn forward_moves_along_the_current_heading_on_the_legacy_base() {
    let (heading, travel) = turn_then_forward(LEGACY, |sim| Box::new(legacy(sim)), [0.5, 0.0, 0.0]);
    assert!(
        (travel - heading).abs().to_degrees() < 2.0,
        "heading {heading}, travel {travel}"
    );
}

#[test]
fn variable_impedance_modes_update_the_gains_and_drive_the_base() {
    for (mode, dim) in [(ImpedanceMode::Variable, 9), (ImpedanceMode::VariableKp, 6)] {
        let mut sim = load(BASE);
        let config = MobileBaseConfig {
            impedance_mode: mode,
            ..MobileBaseConfig::default()
        };
        let mut base =
            MobileBaseJointVelocityController::new(&sim, &BASE_JOINTS, config.clone()).unwrap();
        assert_eq!(base.control_dim(), dim);
        assert_eq!(base.impedance_mode(), mode);
        let velocity = [0.5, 0.0, 0.0];
        let kp = [400.0, 100.0, -5.0]; // clipped to [0, 300]
        let damping = [0.5, 200.0, 1.0]; // clipped to [0, 100]
        let action: Vec<f64> = match mode {
            ImpedanceMode::Variable => [damping, kp, velocity].concat(),
            _ => [kp, velocity].concat(),
        };
        base.set_goal(&sim, &action).unwrap();
        assert_eq!(base.kp(), &[300.0, 100.0, 0.0]);
        let expected_kd: Vec<f64> = match mode {
            ImpedanceMode::Variable => vec![2.0 * 300f64.sqrt() * 0.5, 2.0 * 10.0 * 100.0, 0.0],
            _ => vec![2.0 * 300f64.sqrt(), 2.0 * 10.0, 0.0],
        };
        assert_eq!(base.kd(), &expected_kd[..]);
        assert_eq!(
            base.goal().unwrap(),
            &velocity,
            "the velocity block, not the gains, is the goal"
        );
        let (lo, hi) = base.control_limits().unwrap();
        assert_eq!(lo.len(), dim);
        assert_eq!(hi[dim - 1], 1.0);

        let base = MobileBaseJointVelocityController::new(&sim, &BASE_JOINTS, config).unwrap();
        let mut control = ControlLoop::builder()
            .part("base", base)
            .build(&sim)
            .unwrap();
        for _ in 0..20 {
            control.policy_step(&mut sim, &action).unwrap();
        }
        let (x, y) = center_xy(&sim);
        assert!(
            x > 0.3 && y.abs() < 0.01,
            "moved forward by {x}, sideways {y}"
        );
    }
}

#[test]
fn set_goal_works_before_reset_goal_and_reset_goal_takes_the_current_frame() {
    let mut sim = load(BASE);
    let mut base = standard(&sim);
    base.set_goal(&sim, &[0.1, 0.2, 0.3]).unwrap();
    set_yaw(&mut sim, 0.8);
    sim.qvel_mut()[0] = 0.25;
    sim.qvel_mut()[2] = -0.5;
    sim.forward().unwrap();
    base.reset_goal(&sim).unwrap();
    assert!((yaw(&base, "initial_yaw") - 0.8).abs() < 1e-12);
    assert_eq!(
        base.goal().unwrap(),
        &[0.25, 0.0, -0.5],
        "the current joint velocities"
    );
    base.set_goal(&sim, &[0.5, 0.0, 0.0]).unwrap();
    assert!(theta_of(&base).abs() < 1e-12);
    assert_eq!(base.goal().unwrap(), &[0.5, 0.0, 0.0]);
}

#[test]
fn the_default_goal_is_the_centre_of_the_ctrlrange() {
    let sim = load(BASE);
    let mut base = standard(&sim);
    assert_eq!(base.goal(), None);
    assert_eq!(base.run_controller(&sim).unwrap(), &[0.0, 0.0, 0.0]);
    assert_eq!(base.goal().unwrap(), &[0.0; 3]);
}

#[test]
fn bad_actions_are_errors_and_change_nothing() {
    let mut sim = load(BASE);
    let mut base = MobileBaseJointVelocityController::new(
        &sim,
        &BASE_JOINTS,
        MobileBaseConfig {
            impedance_mode: ImpedanceMode::VariableKp,
            ..MobileBaseConfig::default()
        },
    )
    .unwrap();
    base.set_goal(&sim, &[10.0, 10.0, 10.0, 0.1, 0.2, 0.3])
        .unwrap();
    let untouched = base.clone();
    set_yaw(&mut sim, 1.0);
    assert!(matches!(
        base.set_goal(&sim, &[0.0; 3]),
        Err(Error::WrongLength {
            expected: 6,
            got: 3,
            ..
        })
    ));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let action = [200.0, 200.0, 200.0, 0.5, bad, 0.0];
        assert!(matches!(
            base.set_goal(&sim, &action),
            Err(Error::NonFinite { index: 4, .. })
        ));
    }
    assert_eq!(base.goal(), untouched.goal());
    assert_eq!(base.kp(), untouched.kp());
    assert_eq!(base.kd(), untouched.kd());
    assert_eq!(yaw(&base, "current_yaw"), yaw(&untouched, "current_yaw"));
}

#[test]
fn construction_errors_are_clear() {
    let sim = load(BASE);
    let err = MobileBaseJointVelocityController::new(
        &sim,
        &BASE_JOINTS,
        MobileBaseConfig {
            naming_prefix: "mobilebase0_".into(),
            ..MobileBaseConfig::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("\"mobilebase0_center\"") && err.contains("its sites are: \"center\""),
        "{err}"
    );

    let err = MobileBaseJointVelocityController::new(
        &sim,
        &BASE_JOINTS[..1],
        MobileBaseConfig::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("at least 2 joints"), "{err}");

    // The config names the valid modes.
    let text = r#"{"type": "JOINT_VELOCITY_LEGACY", "impedance_mode": "impedance"}"#;
    let err = mjcontrol::config::ControllerConfig::from_json_str(text, "base.json")
        .unwrap_err()
        .chain();
    assert!(
        err.contains("impedance_mode") && err.contains("`fixed`, `variable`, `variable_kp`"),
        "{err}"
    );

    let legacy_sim = load(LEGACY);
    let err =
        MobileBaseJointVelocityController::new(&legacy_sim, &BASE_JOINTS[..2], legacy_config())
            .unwrap_err()
            .to_string();
    assert!(err.contains("exactly 3 joints"), "{err}");
    // Not reversed, two joints are fine.
    MobileBaseJointVelocityController::new(&sim, &BASE_JOINTS[..2], legacy_config()).unwrap();

    let config = MobileBaseConfig {
        kp_limits: Bounds {
            min: 10.0.into(),
            max: 1.0.into(),
        },
        ..MobileBaseConfig::default()
    };
    let err = MobileBaseJointVelocityController::new(&sim, &BASE_JOINTS, config).unwrap_err();
    assert!(
        matches!(err, Error::Config { ref field, .. } if field == "kp_limits"),
        "{err}"
    );
}

#[test]
fn built_from_actuators_with_an_explicit_centre_site() {
    let sim = load(MANIPULATOR);
    let config = MobileBaseConfig {
        center_site: Some("mobilebase0_center".into()),
        ..MobileBaseConfig::default()
    };
    let actuators = [
        "mobilebase0_actuator_mobile_forward",
        "mobilebase0_actuator_mobile_side",
        "mobilebase0_actuator_mobile_yaw",
    ];
    let joints = JointSet::from_actuator_names(&sim, &actuators).unwrap();
    let base = MobileBaseJointVelocityController::with_joints(&sim, joints, config).unwrap();
    assert_eq!(base.center_site().1, "mobilebase0_center");
    assert_eq!(
        base.joints().get(0).unwrap().name,
        "mobilebase0_joint_mobile_forward"
    );
    assert_eq!(base.kd(), &[2.0 * 50f64.sqrt(); 3]);
}

#[test]
fn the_mobile_manipulator_runs_base_and_arm_from_one_action() {
    let mut sim = MjSim::from_xml_path(MANIPULATOR).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let base = MobileBaseJointVelocityController::new(
        &sim,
        &BASE_JOINTS.map(|j| format!("mobilebase0_{j}")),
        MobileBaseConfig {
            naming_prefix: "mobilebase0_".into(),
            ..MobileBaseConfig::default()
        },
    )
    .unwrap();
    // Joints 1-6 only: robot0_torq_j7 belongs to neither part.
    let arm_joints: Vec<String> = (1..=6).map(|i| format!("robot0_joint{i}")).collect();
    let arm = JointVelocityController::new(
        &sim,
        &arm_joints,
        JointVelocityConfig::robosuite_default_json(),
    )
    .unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .part("base", base)
        .build(&sim)
        .unwrap();
    assert_eq!(control.action_dim(), 9);
    let j7 = sim.model().actuator_id("robot0_torq_j7").unwrap();
    sim.ctrl_mut()[j7] = 0.75;
    let q1 = sim
        .model()
        .joint_qpos_addr(sim.model().joint_id("robot0_joint1").unwrap())
        .unwrap();
    let q1_start = sim.qpos()[q1];
    // Arm: joint 1 at 0.5 * 0.4 rad/s; base: forward at 0.3 m/s.
    let action = [0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0];
    for _ in 0..20 {
        control.policy_step(&mut sim, &action).unwrap();
    }
    let center = sim
        .site_xpos(sim.model().site_id("mobilebase0_center").unwrap())
        .unwrap();
    assert!(center[0] > 0.2, "the base drove forward: {center:?}");
    let turned = sim.qpos()[q1] - q1_start;
    assert!(
        (turned - 0.2).abs() < 0.02,
        "joint 1 turned {turned} rad in 1 s at 0.2 rad/s"
    );
    assert_eq!(
        sim.ctrl()[j7],
        0.75,
        "the ctrl of neither part is untouched"
    );
}

#[test]
fn the_standard_controller_on_the_legacy_base_goes_astray() {
    // Why the Legacy variant exists: without the reorder, "forward" at a
    // 90 degree heading drives the +x side joint.
    let (heading, travel) =
        turn_then_forward(LEGACY, |sim| Box::new(standard(sim)), [0.5, 0.0, 0.0]);
    assert!(
        (travel - heading).abs().to_degrees() > 45.0,
        "heading {heading}, travel {travel}"
    );
}

#[test]
fn extreme_finite_actions_on_a_turned_base_drive_at_the_bounds() {
    // Turned 45 degrees, forward and side near f64::MAX rotate into
    // infinities (never NaN): the loop clips them to the ctrlrange as
    // robosuite's np.clip does, and the step goes on, arm included.
    let mut sim = MjSim::from_xml_path(MANIPULATOR).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let config = mjcontrol::config::ControllerConfig::from_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/configs/mobile_manipulator.json"
    ))
    .unwrap();
    let mut control = config.build_loop(&sim, None).unwrap();
    // Turned after the controller took its initial frame.
    let yaw = (sim.model().joint_id("mobilebase0_joint_mobile_yaw"))
        .and_then(|j| sim.model().joint_qpos_addr(j))
        .unwrap();
    sim.qpos_mut()[yaw] = std::f64::consts::FRAC_PI_4;
    sim.forward().unwrap();
    let mut action = vec![0.1; 7];
    action.extend([f64::MAX, f64::MAX, -f64::MAX]);
    let mut base_ctrl = Vec::new();
    control
        .policy_step_observed(&mut sim, &action, |_, sim, _| {
            base_ctrl = sim.ctrl()[..3].to_vec(); // actuators 0-2 drive the base
        })
        .unwrap();
    let base = control.part("base").unwrap();
    let goal = base
        .controller_as::<MobileBaseJointVelocityController>()
        .and_then(|b| b.goal())
        .unwrap();
    assert_eq!(goal[1], f64::INFINITY, "the rotation overflowed: {goal:?}");
    assert!(goal.iter().all(|g| !g.is_nan()));
    let limits: Vec<(f64, f64)> = (0..3)
        .map(|a| sim.model().actuator_ctrlrange(a).unwrap().unwrap())
        .collect();
    assert_eq!(base_ctrl[1], limits[1].1, "side at its upper bound");
    assert_eq!(base_ctrl[2], limits[2].0, "yaw at its lower bound");
    assert!(sim.ctrl().iter().all(|c| c.is_finite()));
}
