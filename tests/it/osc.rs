//! The operational space controller in a control loop with real physics,
//! its configuration and action errors (its allocations: tests/no_alloc.rs).

use crate::support::{arm_at_home, ARM_JOINTS};
use mjcontrol::controllers::{
    Bounds, Controller, GoalUpdateMode, ImpedanceMode, InputType, Interpolation, JointSet,
    OperationalSpaceController, OscConfig,
};
use mjcontrol::error::Error;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;
use nalgebra::{Matrix3, Rotation3, Vector3};

fn osc(sim: &MjSim, config: OscConfig) -> mjcontrol::Result<OperationalSpaceController> {
    let joints = JointSet::from_joint_names(sim, &ARM_JOINTS)?;
    OperationalSpaceController::new(sim, joints, "flange", Some("right_center"), config)
}

fn flange(sim: &MjSim) -> (Vector3<f64>, Matrix3<f64>) {
    let id = sim.model().site_id("flange").unwrap();
    (
        sim.site_xpos(id).unwrap().coords,
        *sim.site_xmat(id).unwrap().matrix(),
    )
}

/// Angle of the rotation between two orientations.
fn angle_between(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    Rotation3::from_matrix_unchecked(a.transpose() * b).angle()
}

/// An absolute goal 5 cm / -3 cm / 4 cm away, with the starting
/// orientation turned by 0.2 rad. At rest the nullspace torques cannot hold
/// a task error up (their range is M⁻¹-orthogonal to Jᵀ's) and gravity is
/// compensated, so the static error is zero and the flange converges to the
/// goal: most of the way within the first 0.5 s (the critically damped
/// kp = 150 task-space spring, time constant 1/sqrt(150) = 0.08 s), then a
/// slower mode (the uncoupled position/orientation inertias and the
/// nullspace pull, about a factor 10 per second on this arm) decays. After
/// 6 s that leaves far less than 0.1 mm and 0.1 mrad.
#[test]
fn tracks_an_absolute_goal_with_real_physics() {
    let mut sim = arm_at_home();
    let (p0, r0) = flange(&sim);
    let config = OscConfig {
        input_type: InputType::Absolute,
        ..OscConfig::robosuite_osc_pose_json()
    };
    let arm = osc(&sim, config).unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    // link0 is the world frame in arm7: base and world goals coincide.
    let goal_pos = p0 + Vector3::new(0.05, -0.03, 0.04);
    let turn = Rotation3::from_scaled_axis(Vector3::new(0.1, -0.1, 0.14));
    let goal_ori = turn.matrix() * r0;
    let rotvec = Rotation3::from_matrix(&goal_ori).scaled_axis();
    let action = [
        goal_pos[0],
        goal_pos[1],
        goal_pos[2],
        rotvec[0],
        rotvec[1],
        rotvec[2],
    ];
    for _ in 0..120 {
        control.policy_step(&mut sim, &action).unwrap();
    }
    sim.forward().unwrap();
    let (p, r) = flange(&sim);
    let error = (p - goal_pos).norm();
    let angle = angle_between(&r, &goal_ori);
    assert!(error < 1e-4, "position error {error} m");
    assert!(angle < 1e-4, "orientation error {angle} rad");
    // It did move: 7 cm and 0.2 rad.
    assert!((p - p0).norm() > 0.06 && angle_between(&r, &r0) > 0.19);
}

/// A delta in the "desired" mode moves the goal once; zero actions then
/// keep it there (robosuite's HYBRID_MOBILE_BASE base mode), so the flange
/// reaches start + delta (0.6 * 5 cm etc.).
#[test]
fn desired_mode_reaches_a_delta_target() {
    let mut sim = arm_at_home();
    let (p0, _) = flange(&sim);
    let mut arm = osc(&sim, OscConfig::robosuite_osc_position_json()).unwrap();
    arm.set_goal_update_mode(GoalUpdateMode::Desired);
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    control.policy_step(&mut sim, &[0.6, -0.4, 0.5]).unwrap();
    for _ in 0..40 {
        control.policy_step(&mut sim, &[0.0, 0.0, 0.0]).unwrap();
    }
    sim.forward().unwrap();
    let (p, _) = flange(&sim);
    let target = p0 + Vector3::new(0.03, -0.02, 0.025);
    assert!((p - target).norm() < 1e-3, "{}", (p - target).norm());
}

/// In the default "achieved" mode each delta is from where the flange is:
/// a step of +1 along x moves it along +x, and a zero action holds it.
#[test]
fn achieved_mode_moves_from_the_current_pose() {
    let mut sim = arm_at_home();
    let (p0, _) = flange(&sim);
    let arm = osc(&sim, OscConfig::robosuite_osc_pose_json()).unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    control
        .policy_step(&mut sim, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    sim.forward().unwrap();
    let (p1, _) = flange(&sim);
    let moved = p1 - p0;
    assert!(moved.x > 0.005 && moved.x < 0.05, "{moved:?}");
    assert!(
        moved.y.abs() < 0.2 * moved.x && moved.z.abs() < 0.2 * moved.x,
        "{moved:?}"
    );
}

#[test]
fn the_limits_and_names_are_robosuites() {
    let sim = arm_at_home();
    let arm = osc(&sim, OscConfig::robosuite_osc_pose_json()).unwrap();
    assert_eq!(arm.name(), "OSC_POSE");
    assert_eq!(arm.control_dim(), 6);
    assert_eq!(arm.control_limits(), Some((&[-1.0; 6][..], &[1.0; 6][..])));
    assert_eq!(arm.policy_freq(), Some(20.0));
    assert_eq!(arm.initial_joint(), sim.qpos());
    let variable = OscConfig {
        impedance_mode: ImpedanceMode::Variable,
        ..OscConfig::robosuite_osc_position_json()
    };
    let arm = osc(&sim, variable).unwrap();
    assert_eq!(arm.name(), "OSC_POSITION");
    assert_eq!(arm.control_dim(), 15);
    let (lo, hi) = arm.control_limits().unwrap();
    assert_eq!(lo, [&[0.0; 12][..], &[-1.0; 3]].concat());
    assert_eq!(hi, [&[10.0; 6][..], &[300.0; 6], &[1.0; 3]].concat());
}

/// robosuite's shipped osc_pose.json (without its "type", which the config
/// reader takes apart) reads as `robosuite_osc_pose_json`.
#[test]
fn shipped_json_reads_as_the_preset() {
    let json = r#"{
        "input_max": 1, "input_min": -1,
        "output_max": [0.05, 0.05, 0.05, 0.5, 0.5, 0.5],
        "output_min": [-0.05, -0.05, -0.05, -0.5, -0.5, -0.5],
        "kp": 150, "damping_ratio": 1, "impedance_mode": "fixed",
        "kp_limits": [0, 300], "damping_ratio_limits": [0, 10],
        "position_limits": null, "orientation_limits": null,
        "uncouple_pos_ori": true, "input_type": "delta", "input_ref_frame": "base",
        "interpolation": null, "ramp_ratio": 0.2
    }"#;
    let config: OscConfig = serde_json::from_str(json).unwrap();
    assert_eq!(config, OscConfig::robosuite_osc_pose_json());
    let linear: OscConfig = serde_json::from_str(r#"{"interpolation": "linear"}"#).unwrap();
    assert_eq!(linear.interpolation, Some(Interpolation::Linear));
}

fn config_field(result: mjcontrol::Result<OperationalSpaceController>) -> String {
    match result {
        Err(Error::Config { field, .. }) => field,
        other => panic!("expected a config error, got {other:?}"),
    }
}

#[test]
fn bad_configs_name_the_field() {
    let sim = arm_at_home();
    let pose = OscConfig::robosuite_osc_pose_json;
    let cases: Vec<(OscConfig, &str)> = vec![
        (
            OscConfig {
                kp: (-1.0).into(),
                ..pose()
            },
            "kp",
        ),
        (
            OscConfig {
                kp: vec![150.0; 5].into(),
                ..pose()
            },
            "kp",
        ),
        (
            OscConfig {
                damping_ratio: (-0.5).into(),
                ..pose()
            },
            "damping_ratio",
        ),
        (
            OscConfig {
                kp_limits: Bounds::new(300.0, 0.0),
                ..pose()
            },
            "kp_limits",
        ),
        (
            OscConfig {
                kp_limits: Bounds::new(-1.0, 300.0),
                ..pose()
            },
            "kp_limits",
        ),
        (
            OscConfig {
                damping_ratio_limits: Bounds::new(2.0, 1.0),
                ..pose()
            },
            "damping_ratio_limits",
        ),
        (
            OscConfig {
                position_limits: Some(Bounds::new(-1.0, 1.0)),
                ..pose()
            },
            "position_limits",
        ),
        (
            OscConfig {
                orientation_limits: Some(Bounds::new(-1.0, 1.0)),
                ..pose()
            },
            "orientation_limits",
        ),
        (
            OscConfig {
                policy_freq: 0.0,
                ..pose()
            },
            "policy_freq",
        ),
        (
            OscConfig {
                interpolation: Some(Interpolation::Linear),
                ramp_ratio: 0.0,
                ..pose()
            },
            "ramp_ratio",
        ),
        (
            OscConfig {
                input_max: (-1.0).into(),
                ..pose()
            },
            "input_max",
        ),
        // OSC_POSITION with OSC_POSE's six outputs.
        (
            OscConfig {
                output_max: pose().output_max,
                ..OscConfig::robosuite_osc_position_json()
            },
            "output_max",
        ),
    ];
    for (config, field) in cases {
        assert_eq!(config_field(osc(&sim, config.clone())), field, "{config:?}");
    }
    // Unknown names list what exists.
    let joints = JointSet::from_joint_names(&sim, &ARM_JOINTS).unwrap();
    let err =
        OperationalSpaceController::new(&sim, joints.clone(), "hand", None, pose()).unwrap_err();
    assert!(err.to_string().contains("flange"), "{err}");
    let err =
        OperationalSpaceController::new(&sim, joints, "flange", Some("base"), pose()).unwrap_err();
    assert!(err.to_string().contains("right_center"), "{err}");
    // An unknown key in a config file.
    let err = serde_json::from_str::<OscConfig>(r#"{"kp_limit": [0, 1]}"#).unwrap_err();
    assert!(err.to_string().contains("kp_limit"), "{err}");
}

#[test]
fn bad_actions_are_errors_that_change_nothing() {
    let sim = arm_at_home();
    let mut arm = osc(&sim, OscConfig::robosuite_osc_pose_json()).unwrap();
    let (goal, kp) = (*arm.goal_pos(), *arm.kp());
    assert!(matches!(
        arm.set_goal(&sim, &[0.0; 5]),
        Err(Error::WrongLength {
            expected: 6,
            got: 5,
            ..
        })
    ));
    assert!(matches!(
        arm.set_goal(&sim, &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]),
        Err(Error::NonFinite { index: 2, .. })
    ));
    assert_eq!((*arm.goal_pos(), *arm.kp()), (goal, kp));
    let mut variable = osc(
        &sim,
        OscConfig {
            impedance_mode: ImpedanceMode::Variable,
            ..OscConfig::robosuite_osc_pose_json()
        },
    )
    .unwrap();
    let mut action = [0.5; 18];
    action[7] = f64::INFINITY;
    assert!(variable.set_goal(&sim, &action).is_err());
    assert_eq!(*variable.kp(), [150.0; 6]);
}

/// robosuite's `reset`: the posture and goal become the current ones.
#[test]
fn reset_takes_the_current_posture() {
    let mut sim = arm_at_home();
    let mut arm = osc(&sim, OscConfig::robosuite_osc_pose_json()).unwrap();
    sim.qpos_mut()[0] = 0.3;
    sim.forward().unwrap();
    arm.reset(&sim).unwrap();
    assert_eq!(arm.initial_joint(), sim.qpos());
    assert_eq!(*arm.goal_pos(), flange(&sim).0);
}

/// A robosuite-style part config, with the wiring keys.
#[test]
fn builds_from_a_config_file() {
    let registry = mjcontrol::config::Registry::robosuite();
    let json = r#"{
        "type": "OSC_POSITION",
        "joints": ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"],
        "ref_name": "flange", "origin_site": "right_center",
        "input_max": 1, "input_min": -1,
        "output_max": [0.05, 0.05, 0.05], "output_min": [-0.05, -0.05, -0.05],
        "kp": 150, "damping_ratio": 1, "impedance_mode": "fixed",
        "kp_limits": [0, 300], "damping_ratio_limits": [0, 10], "position_limits": null,
        "input_type": "delta", "input_ref_frame": "base", "interpolation": null, "ramp_ratio": 0.2
    }"#;
    let config =
        mjcontrol::config::ControllerConfig::from_json_str_with(json, "osc.json", &registry)
            .unwrap();
    let mut sim = arm_at_home();
    let mut control = config.build_loop(&sim, None).unwrap();
    assert_eq!(control.action_dim(), 3);
    control.policy_step(&mut sim, &[0.5, 0.0, 0.0]).unwrap();
    // Without ref_name: robosuite's grip site, which arm7 does not have.
    let err = mjcontrol::config::ControllerConfig::from_json_str_with(
        &json.replace(r#""ref_name": "flange","#, ""),
        "osc.json",
        &registry,
    )
    .and_then(|c| c.build_loop(&sim, None).map(drop))
    .unwrap_err();
    assert!(
        err.chain().contains("\"gripper0_right_grip_site\"") && err.chain().contains("\"flange\""),
        "{err:?}"
    );
}
