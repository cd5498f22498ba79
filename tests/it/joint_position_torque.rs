//! JointPositionController and JointTorqueController (docs/behaviour.md,
//! "Joint position controller", "Joint torque controller") in a control
//! loop on arm7, against physics; their configuration and value errors.
#![allow(clippy::needless_range_loop)] // index-by-joint reads best in numeric checks
#![allow(clippy::approx_constant)] // HOME is arm7's keyframe as written, not pi/4 or pi/2

use crate::support::{arm_at_home, ARM_JOINTS};
use mjcontrol::controllers::Bounds;
use mjcontrol::controllers::{
    Controller, ImpedanceMode, InputType, Interpolation, JointPositionConfig,
    JointPositionController, JointSet, JointTorqueConfig, JointTorqueController, ScalarOrList,
};
use mjcontrol::sim::MjSim;
use mjcontrol::{ControlLoop, Error};

const N: usize = 7;
const HOME: [f64; N] = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398];

fn arm(sim: &MjSim) -> JointSet {
    JointSet::from_joint_names(sim, &ARM_JOINTS).unwrap()
}

/// The PD torque of the last substep before the mass matrix and the bias
/// (robosuite's `desired_torque`), as the controller's saved state holds it.
fn desired_torque(arm: &JointPositionController) -> Vec<f64> {
    arm.save_state().get("desired_torque", N).unwrap().to_vec()
}

fn position(sim: &MjSim, config: JointPositionConfig) -> JointPositionController {
    JointPositionController::new(sim, arm(sim), config).unwrap()
}

fn torque(sim: &MjSim, config: JointTorqueConfig) -> JointTorqueController {
    JointTorqueController::new(sim, arm(sim), config).unwrap()
}

fn loop_of(sim: &MjSim, controller: impl Controller) -> ControlLoop {
    ControlLoop::builder()
        .part("right", controller)
        .build(sim)
        .unwrap()
}

/// The config error's field, or a panic saying what came instead.
fn config_field<T: std::fmt::Debug>(result: Result<T, Error>) -> String {
    match result {
        Err(Error::Config { field, .. }) => field,
        other => panic!("expected a config error, got {other:?}"),
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

// ---- JOINT_POSITION against physics ----

/// With compensation the law is computed torque: `M qacc = M (kp e - kd
/// qvel) + bias - bias - damping qvel`, so each joint's error obeys `e'' +
/// (kd + damping/M) e' + kp e = 0`, nearly decoupled: kp = 50, kd =
/// 2 sqrt(50) is critical damping at 7.07 rad/s (the joints' own damping,
/// 0.1 Nms/rad against M >= 0.5 kg m², adds ~1 %: a slow pole at about
/// 6 rad/s). From 0.25 rad the continuous error after 4 s is below
/// 0.25 * 29 * exp(-6 * 4) ~ 1e-9 rad; the 2 ms Euler loop tracks the
/// continuous one (omega dt = 0.014). 1e-6 rad leaves three orders of
/// magnitude, and no torque here reaches the actuators' limits.
#[test]
fn joint_position_reaches_and_holds_an_absolute_target() {
    let mut sim = arm_at_home();
    let target = [0.25, -0.6, -0.2, -2.1, 0.25, 1.8, 0.6];
    let config = JointPositionConfig {
        input_type: InputType::Absolute,
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut control = loop_of(&sim, position(&sim, config));
    let mut largest: f64 = 0.0;
    for _ in 0..80 {
        control
            .policy_step_observed(&mut sim, &target, |_, sim, _| {
                largest = largest.max(sim.ctrl().iter().map(|c| c.abs()).fold(0.0, f64::max));
            })
            .unwrap();
    }
    assert!(largest < 80.0, "no torque saturates (largest {largest} Nm)");
    let q = &sim.qpos()[..N];
    assert!(max_abs_diff(q, &target) < 1e-6, "reached: {q:?}");
    // Holds: another second at the same goal.
    for _ in 0..20 {
        control.policy_step(&mut sim, &target).unwrap();
    }
    assert!(max_abs_diff(&sim.qpos()[..N], &target) < 1e-6);
    assert!(
        sim.qvel()[..N].iter().all(|v| v.abs() < 1e-5),
        "{:?}",
        &sim.qvel()[..N]
    );
}

/// A zero delta action keeps the goal at the current pose, where the
/// torque is exactly the bias force: the arm at rest stays at rest.
#[test]
fn joint_position_zero_delta_holds_the_pose() {
    let mut sim = arm_at_home();
    let mut control = loop_of(
        &sim,
        position(&sim, JointPositionConfig::robosuite_default_json()),
    );
    for _ in 0..40 {
        control.policy_step(&mut sim, &[0.0; N]).unwrap();
    }
    assert!(
        max_abs_diff(&sim.qpos()[..N], &HOME) < 1e-9,
        "{:?}",
        &sim.qpos()[..N]
    );
}

/// Delta input: each policy step's goal is the positions at its start plus
/// the scaled action, so a steady +1 on joint 1 makes it creep forward at
/// the speed `v` where the PD balances over a policy step `T`: the error
/// falls from 0.05 to `0.05 - v T`, and `kp (0.05 - v T/2) = kd v` gives
/// `v = 2.5 / (14.14 + 1.25) = 0.16 rad/s`. After 1 s, with the first
/// ~0.3 s of spin-up (the slow pole at ~6 rad/s), it has moved 0.1-0.2 rad.
#[test]
fn joint_position_delta_goal_follows_the_joint() {
    let mut sim = arm_at_home();
    let mut control = loop_of(
        &sim,
        position(&sim, JointPositionConfig::robosuite_default_json()),
    );
    let action = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..20 {
        let start = sim.qpos()[0];
        control.policy_step(&mut sim, &action).unwrap();
        let arm = control.parts()[0]
            .controller_as::<JointPositionController>()
            .unwrap();
        // The goal was set after the first substep's mj_step1, whose qpos
        // is the policy step's starting qpos.
        assert_eq!(arm.goal()[0], start + 0.05);
        assert!(sim.qpos()[0] > start);
    }
    assert!(
        (0.1..0.2).contains(&sim.qpos()[0]),
        "moved: {}",
        sim.qpos()[0]
    );
    assert!(
        (0.13..0.19).contains(&sim.qvel()[0]),
        "speed: {}",
        sim.qvel()[0]
    );
}

/// The torque is `M desired + qfrc_bias`, with M the mass matrix of the
/// substep's state (checked against MuJoCo's own, read at the same state).
#[test]
fn joint_position_torque_is_the_mass_matrix_times_the_pd_torque_plus_bias() {
    let mut sim = arm_at_home();
    sim.qvel_mut()
        .copy_from_slice(&[0.1, -0.2, 0.3, 0.1, -0.4, 0.2, 0.5]);
    sim.forward().unwrap();
    let config = JointPositionConfig {
        kp: ScalarOrList::List(vec![10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]),
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    arm.set_goal(&sim, &[0.5, -0.5, 1.0, -1.0, 0.2, 0.0, 1.0])
        .unwrap();
    let tau = arm.run_controller(&sim).unwrap().to_vec();
    let mut mass = vec![0.0; N * N];
    sim.full_mass_matrix(&mut mass).unwrap();
    for i in 0..N {
        let kd = 2.0 * arm.kp()[i].sqrt();
        let desired = (arm.goal()[i] - sim.qpos()[i]) * arm.kp()[i] - sim.qvel()[i] * kd;
        assert!((desired_torque(&arm)[i] - desired).abs() < 1e-12);
    }
    for i in 0..N {
        let m_desired: f64 = (0..N)
            .map(|j| mass[i * N + j] * desired_torque(&arm)[j])
            .sum();
        let expected = m_desired + sim.qfrc_bias()[i];
        assert!(
            (tau[i] - expected).abs() < 1e-12 * (1.0 + expected.abs()),
            "joint {i}"
        );
    }
    // The delta scaled by 0.05 rad per unit, relative to the positions.
    let goal = arm.goal().to_vec();
    let expected: Vec<f64> = [0.5, -0.5, 1.0, -1.0, 0.2, 0.0, 1.0]
        .iter()
        .zip(&HOME)
        .map(|(a, h)| h + a * 0.05)
        .collect();
    assert!(max_abs_diff(&goal, &expected) < 1e-15);
}

/// Interpolation ramps the target from the previous goal, which the
/// controller starts at the current pose: the first target is one
/// `1/total_steps` of the way from home, not from 0 rad.
#[test]
fn joint_position_interpolation_starts_at_the_current_pose() {
    let mut sim = arm_at_home();
    let config = JointPositionConfig {
        interpolation: Some(Interpolation::Linear),
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    sim.step1().unwrap();
    arm.set_goal(&sim, &[1.0; N]).unwrap();
    arm.run_controller(&sim).unwrap();
    assert_eq!(arm.interpolator().unwrap().total_steps(), 5);
    for i in 0..N {
        let expected = HOME[i] + (arm.goal()[i] - HOME[i]) / 5.0;
        assert!((arm.target()[i] - expected).abs() < 1e-15, "joint {i}");
    }
}

#[test]
fn joint_position_variable_modes_take_the_gains_from_the_action() {
    let sim = arm_at_home();
    let config = JointPositionConfig {
        impedance_mode: ImpedanceMode::Variable,
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    assert_eq!(arm.control_dim(), 21);
    let (lo, hi) = arm.control_limits().unwrap();
    assert_eq!(&lo[..7], &[0.0; 7]);
    assert_eq!(
        &hi[..7],
        &[10.0; 7],
        "damping_ratio_limits of the shipped json"
    );
    assert_eq!(&hi[7..14], &[300.0; 7]);
    assert_eq!(&lo[14..], &[-1.0; 7]);
    // [damping, kp, delta]; gains clipped to their limits.
    let mut action = [0.0; 21];
    action[..7].copy_from_slice(&[0.5, 1.0, 20.0, -1.0, 1.0, 1.0, 1.0]);
    action[7..14].copy_from_slice(&[100.0, 400.0, 25.0, 36.0, -5.0, 49.0, 64.0]);
    arm.set_goal(&sim, &action).unwrap();
    assert_eq!(arm.kp(), [100.0, 300.0, 25.0, 36.0, 0.0, 49.0, 64.0]);
    let kd = [10.0, 2.0 * 300f64.sqrt(), 100.0, 0.0, 0.0, 14.0, 16.0];
    assert!(max_abs_diff(arm.kd(), &kd) < 1e-12, "{:?}", arm.kd());
    // reset restores the configured gains (FIX); reset_goal keeps them.
    arm.reset_goal(&sim).unwrap();
    assert_eq!(arm.kp()[1], 300.0);
    arm.reset(&sim).unwrap();
    assert_eq!(arm.kp(), [50.0; 7]);

    let config = JointPositionConfig {
        impedance_mode: ImpedanceMode::VariableKp,
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    assert_eq!(arm.control_dim(), 14);
    let mut action = [0.0; 14];
    action[..7].copy_from_slice(&[4.0, 9.0, 16.0, 25.0, 36.0, 49.0, 64.0]);
    arm.set_goal(&sim, &action).unwrap();
    assert_eq!(
        arm.kd(),
        [4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 16.0],
        "critically damped"
    );
}

#[test]
fn joint_position_qpos_limits_clip_the_goal_and_scalar_bounds_work() {
    let sim = arm_at_home();
    // FIX (scalar qpos_limits): robosuite 1.5.2 raises on these.
    let config = JointPositionConfig {
        qpos_limits: Some(Bounds {
            min: (-0.5).into(),
            max: 0.5.into(),
        }),
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    arm.set_goal(&sim, &[0.0; N]).unwrap();
    let expected: Vec<f64> = HOME.iter().map(|h| h.clamp(-0.5, 0.5)).collect();
    assert_eq!(arm.goal(), &expected[..]);
}

#[test]
fn joint_position_reset_goal_takes_the_current_pose() {
    let mut sim = arm_at_home();
    let mut arm = position(&sim, JointPositionConfig::default());
    assert_eq!(arm.goal(), HOME, "starts at the pose it was built in (FIX)");
    arm.set_goal(&sim, &[1.0; N]).unwrap();
    sim.qpos_mut()[2] = 0.3;
    sim.forward().unwrap();
    arm.reset_goal(&sim).unwrap();
    assert_eq!(arm.goal()[2], 0.3);
    assert_eq!(arm.name(), "JOINT_POSITION");
    assert_eq!(arm.policy_freq(), Some(20.0));
}

/// Without compensation the PD torque goes out as it is: no mass matrix,
/// no bias (faithfully).
#[test]
fn joint_position_without_compensation_sends_the_pd_torque() {
    let sim = arm_at_home();
    let config = JointPositionConfig {
        use_torque_compensation: false,
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    arm.set_goal(&sim, &[1.0; N]).unwrap();
    let tau = arm.run_controller(&sim).unwrap().to_vec();
    // At rest: kp * 0.05.
    assert!(
        tau.iter().all(|&t| (t - 50.0 * 0.05).abs() < 1e-12),
        "{tau:?}"
    );
}

// ---- JOINT_TORQUE against physics ----

/// Every substep's ctrl is the scaled action plus that substep's bias
/// force (clipped to the actuator range).
#[test]
fn joint_torque_ctrl_is_the_scaled_action_plus_compensation() {
    let mut sim = arm_at_home();
    let mut control = loop_of(
        &sim,
        torque(&sim, JointTorqueConfig::robosuite_default_json()),
    );
    let mut checked = 0;
    for k in 0..10 {
        let action: Vec<f64> = (0..N).map(|i| (0.7 * k as f64 + i as f64).sin()).collect();
        control
            .policy_step_observed(&mut sim, &action, |_, sim, _| {
                for i in 0..N {
                    let expected = (action[i] * 0.1 + sim.qfrc_bias()[i]).clamp(-87.0, 87.0);
                    assert_eq!(sim.ctrl()[i], expected, "joint {i}");
                    checked += 1;
                }
            })
            .unwrap();
    }
    assert_eq!(checked, 10 * 25 * N);
}

/// A zero torque action on top of exact gravity compensation: the arm at
/// rest stays at rest.
#[test]
fn joint_torque_zero_action_holds_the_pose() {
    let mut sim = arm_at_home();
    let mut control = loop_of(
        &sim,
        torque(&sim, JointTorqueConfig::robosuite_default_json()),
    );
    for _ in 0..40 {
        control.policy_step(&mut sim, &[0.0; N]).unwrap();
    }
    assert!(max_abs_diff(&sim.qpos()[..N], &HOME) < 1e-9);
}

#[test]
fn joint_torque_goal_is_clipped_to_the_torque_limits() {
    let sim = arm_at_home();
    let config = JointTorqueConfig {
        output_max: 50.0.into(),
        output_min: (-50.0).into(),
        torque_limits: Some(Bounds {
            min: (-5.0).into(),
            max: ScalarOrList::List(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]),
        }),
        ..JointTorqueConfig::default()
    };
    let mut arm = torque(&sim, config);
    assert_eq!(arm.goal(), None);
    arm.set_goal(&sim, &[1.0, 1.0, 1.0, 1.0, -1.0, 0.01, 0.1])
        .unwrap();
    assert_eq!(arm.goal(), Some(&[1.0, 2.0, 3.0, 4.0, -5.0, 0.5, 5.0][..]));
    arm.reset_goal(&sim).unwrap();
    assert_eq!(arm.goal(), Some(&[0.0; N][..]));
    assert_eq!(arm.name(), "JOINT_TORQUE");
    arm.reset(&sim).unwrap();
    assert_eq!(arm.goal(), None);
}

/// Without a goal the first substep sets the goal of a zero action: the
/// centre of the output range.
#[test]
fn joint_torque_without_a_goal_uses_the_output_centre() {
    let sim = arm_at_home();
    let config = JointTorqueConfig {
        output_max: 3.0.into(),
        output_min: (-1.0).into(),
        use_torque_compensation: false,
        ..JointTorqueConfig::default()
    };
    let mut arm = torque(&sim, config);
    assert_eq!(arm.run_controller(&sim).unwrap(), [1.0; N]);
}

// ---- configuration ----

#[test]
fn configs_read_robosuite_json() {
    let json = r#"{"input_max": 1, "input_min": -1, "output_max": 0.05, "output_min": -0.05,
        "kp": 50, "damping_ratio": 1, "impedance_mode": "fixed", "kp_limits": [0, 300],
        "damping_ratio_limits": [0, 10], "qpos_limits": null, "interpolation": null,
        "ramp_ratio": 0.2}"#;
    let config: JointPositionConfig = serde_json::from_str(json).unwrap();
    assert_eq!(config, JointPositionConfig::robosuite_default_json());
    let json = r#"{"input_max": 1, "input_min": -1, "output_max": 0.1, "output_min": -0.1,
        "torque_limits": null, "interpolation": null, "ramp_ratio": 0.2}"#;
    let config: JointTorqueConfig = serde_json::from_str(json).unwrap();
    assert_eq!(config, JointTorqueConfig::robosuite_default_json());

    let json = r#"{"impedance_mode": "variable_kp", "input_type": "delta", "kd": [1, 2, 3, 4, 5, 6, 7],
        "qpos_limits": [[-1, -2, -1, -3, -1, 0, -1], 2], "interpolation": "linear", "use_torque_compensation": false}"#;
    let config: JointPositionConfig = serde_json::from_str(json).unwrap();
    assert_eq!(config.impedance_mode, ImpedanceMode::VariableKp);
    assert_eq!(
        config.kd,
        Some(ScalarOrList::List(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]))
    );
    assert_eq!(config.interpolation, Some(Interpolation::Linear));
    let back: JointPositionConfig =
        serde_json::from_str(&serde_json::to_string(&config).unwrap()).unwrap();
    assert_eq!(back, config);

    for (json, needle) in [
        (r#"{"impedance_mode": "stiff"}"#, "variable_kp"),
        (r#"{"input_type": "relative"}"#, "absolute"),
        (r#"{"kp_limits": [0]}"#, "[min, max]"),
        (r#"{"kpp": 3}"#, "kpp"),
        (r#"{"interpolation": "cubic"}"#, "linear"),
    ] {
        let error = serde_json::from_str::<JointPositionConfig>(json)
            .unwrap_err()
            .to_string();
        assert!(error.contains(needle), "{json}: {error}");
    }
    let error = serde_json::from_str::<JointTorqueConfig>(r#"{"kp": 3}"#)
        .unwrap_err()
        .to_string();
    assert!(error.contains("kp"), "{error}");
}

#[test]
fn bad_joint_position_configs_name_the_field() {
    let sim = arm_at_home();
    let build = |config| JointPositionController::new(&sim, arm(&sim), config);
    let base = JointPositionConfig::robosuite_default_json;
    let list = |v: &[f64]| ScalarOrList::List(v.to_vec());
    let cases: Vec<(JointPositionConfig, &str)> = vec![
        (
            JointPositionConfig {
                kp: list(&[1.0; 6]),
                ..base()
            },
            "kp",
        ),
        (
            JointPositionConfig {
                kp: (-1.0).into(),
                ..base()
            },
            "kp",
        ),
        (
            JointPositionConfig {
                kp: f64::NAN.into(),
                ..base()
            },
            "kp",
        ),
        (
            JointPositionConfig {
                damping_ratio: (-0.5).into(),
                ..base()
            },
            "damping_ratio",
        ),
        (
            JointPositionConfig {
                damping_ratio: list(&[1.0; 8]),
                ..base()
            },
            "damping_ratio",
        ),
        (
            JointPositionConfig {
                kd: Some(list(&[1.0; 3])),
                ..base()
            },
            "kd",
        ),
        (
            JointPositionConfig {
                kd: Some((-2.0).into()),
                ..base()
            },
            "kd",
        ),
        (
            JointPositionConfig {
                kp_limits: Bounds {
                    min: 300.0.into(),
                    max: 0.0.into(),
                },
                ..base()
            },
            "kp_limits",
        ),
        (
            JointPositionConfig {
                kp_limits: Bounds {
                    min: (-1.0).into(),
                    max: 300.0.into(),
                },
                ..base()
            },
            "kp_limits[0]",
        ),
        (
            JointPositionConfig {
                damping_ratio_limits: Bounds {
                    min: 2.0.into(),
                    max: 1.0.into(),
                },
                ..base()
            },
            "damping_ratio_limits",
        ),
        (
            JointPositionConfig {
                qpos_limits: Some(Bounds {
                    min: 1.0.into(),
                    max: (-1.0).into(),
                }),
                ..base()
            },
            "qpos_limits",
        ),
        (
            JointPositionConfig {
                qpos_limits: Some(Bounds {
                    min: list(&[0.0; 2]),
                    max: 1.0.into(),
                }),
                ..base()
            },
            "qpos_limits[0]",
        ),
        (
            JointPositionConfig {
                input_type: InputType::Absolute,
                impedance_mode: ImpedanceMode::Variable,
                ..base()
            },
            "input_type",
        ),
        (
            JointPositionConfig {
                policy_freq: 0.0,
                ..base()
            },
            "policy_freq",
        ),
        (
            JointPositionConfig {
                interpolation: Some(Interpolation::Linear),
                ramp_ratio: 0.0,
                ..base()
            },
            "ramp_ratio",
        ),
        (
            JointPositionConfig {
                input_max: (-1.0).into(),
                ..base()
            },
            "input_max",
        ),
        (
            JointPositionConfig {
                output_min: 1.0.into(),
                ..base()
            },
            "output_min",
        ),
    ];
    for (config, field) in cases {
        let debug = format!("{config:?}");
        assert_eq!(config_field(build(config)), field, "{debug}");
    }
    let error = build(JointPositionConfig {
        input_type: InputType::Absolute,
        impedance_mode: ImpedanceMode::VariableKp,
        ..base()
    })
    .unwrap_err()
    .to_string();
    assert!(
        error.contains("fixed") && error.contains("variable_kp"),
        "{error}"
    );
}

#[test]
fn bad_joint_torque_configs_name_the_field() {
    let sim = arm_at_home();
    let build = |config| JointTorqueController::new(&sim, arm(&sim), config);
    let base = JointTorqueConfig::robosuite_default_json;
    let cases: Vec<(JointTorqueConfig, &str)> = vec![
        (
            JointTorqueConfig {
                torque_limits: Some(Bounds {
                    min: 5.0.into(),
                    max: 1.0.into(),
                }),
                ..base()
            },
            "torque_limits",
        ),
        (
            JointTorqueConfig {
                torque_limits: Some(Bounds {
                    min: 1.0.into(),
                    max: ScalarOrList::List(vec![2.0; 3]),
                }),
                ..base()
            },
            "torque_limits[1]",
        ),
        (
            JointTorqueConfig {
                output_max: ScalarOrList::List(vec![1.0; 2]),
                ..base()
            },
            "output_max",
        ),
        (
            JointTorqueConfig {
                input_min: 2.0.into(),
                ..base()
            },
            "input_min",
        ),
        (
            JointTorqueConfig {
                input_min: 1.0.into(),
                ..base()
            },
            "input_max",
        ),
        (
            JointTorqueConfig {
                policy_freq: f64::INFINITY,
                ..base()
            },
            "policy_freq",
        ),
        (
            JointTorqueConfig {
                interpolation: Some(Interpolation::Linear),
                ramp_ratio: -1.0,
                ..base()
            },
            "ramp_ratio",
        ),
    ];
    for (config, field) in cases {
        let debug = format!("{config:?}");
        assert_eq!(config_field(build(config)), field, "{debug}");
    }
}

// ---- bad values ----

#[test]
fn bad_actions_are_errors_that_change_nothing() {
    let sim = arm_at_home();
    let config = JointPositionConfig {
        impedance_mode: ImpedanceMode::Variable,
        interpolation: Some(Interpolation::Linear),
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    let mut action = [1.0; 21];
    arm.set_goal(&sim, &action).unwrap();
    let (goal, kp, kd) = (arm.goal().to_vec(), arm.kp().to_vec(), arm.kd().to_vec());
    let interp = arm.interpolator().unwrap().clone();
    assert!(matches!(
        arm.set_goal(&sim, &[0.0; 7]),
        Err(Error::WrongLength {
            expected: 21,
            got: 7,
            ..
        })
    ));
    action[3] = 50.0; // a kp
    action[20] = f64::NAN;
    assert!(matches!(
        arm.set_goal(&sim, &action),
        Err(Error::NonFinite { index: 20, .. })
    ));
    action[20] = f64::INFINITY;
    assert!(arm.set_goal(&sim, &action).is_err());
    assert!(arm.set_goal_with_qpos(&sim, &[0.0; 21], &[0.0; 6]).is_err());
    assert_eq!(
        (arm.goal(), arm.kp(), arm.kd()),
        (&goal[..], &kp[..], &kd[..])
    );
    assert_eq!(arm.interpolator(), Some(&interp));

    let mut tor = torque(&sim, JointTorqueConfig::default());
    assert!(matches!(
        tor.set_goal(&sim, &[f64::NAN; 7]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        tor.set_goal(&sim, &[0.0; 8]),
        Err(Error::WrongLength { .. })
    ));
    assert_eq!(tor.goal(), None);
}

#[test]
fn non_finite_state_is_an_error_naming_the_joint() {
    let mut sim = arm_at_home();
    let mut arm = position(&sim, JointPositionConfig::default());
    sim.qpos_mut()[3] = f64::NAN;
    let error = arm.run_controller(&sim).unwrap_err().to_string();
    assert!(error.contains("qpos of joint \"joint4\""), "{error}");
    assert!(arm.set_goal(&sim, &[0.0; N]).is_err());
    assert_eq!(arm.goal(), HOME, "unchanged");

    let mut sim = arm_at_home();
    let mut arm = position(&sim, JointPositionConfig::default());
    sim.qvel_mut()[6] = f64::INFINITY;
    let error = arm.run_controller(&sim).unwrap_err().to_string();
    assert!(error.contains("qvel of joint \"joint7\""), "{error}");
}

#[test]
fn set_goal_with_qpos_overrides_the_delta() {
    let sim = arm_at_home();
    let config = JointPositionConfig {
        qpos_limits: Some(Bounds {
            min: (-1.0).into(),
            max: 1.0.into(),
        }),
        ..JointPositionConfig::robosuite_default_json()
    };
    let mut arm = position(&sim, config);
    arm.set_goal_with_qpos(&sim, &[1.0; N], &[0.1, 0.2, 0.3, -2.0, 0.5, 1.5, 0.7])
        .unwrap();
    assert_eq!(arm.goal(), [0.1, 0.2, 0.3, -1.0, 0.5, 1.0, 0.7]);
}

#[test]
fn both_run_in_one_loop_on_different_joints() {
    let mut sim = arm_at_home();
    let shoulder = JointSet::from_joint_names(&sim, &ARM_JOINTS[..4]).unwrap();
    let wrist = JointSet::from_joint_names(&sim, &ARM_JOINTS[4..]).unwrap();
    let mut control = ControlLoop::builder()
        .part(
            "right",
            JointPositionController::new(&sim, shoulder, JointPositionConfig::default()).unwrap(),
        )
        .part(
            "wrist",
            JointTorqueController::new(&sim, wrist, JointTorqueConfig::default()).unwrap(),
        )
        .build(&sim)
        .unwrap();
    assert_eq!(control.action_dim(), 7);
    for _ in 0..20 {
        control.policy_step(&mut sim, &[0.0; 7]).unwrap();
    }
    assert!(max_abs_diff(&sim.qpos()[..N], &HOME) < 1e-9);
}

/// robosuite-format config files name both types, with robosuite's keys
/// (the shipped jsons' values here), once they are in the registry.
#[test]
fn config_files_build_both_types() {
    use mjcontrol::config::{ControllerConfig, Registry};
    let mut registry = Registry::robosuite();
    // Tolerates the registry listing them itself.
    let _ = registry.register::<JointPositionConfig>();
    let _ = registry.register::<JointTorqueConfig>();
    let text = r#"{"type": "BASIC", "body_parts": {
        "right": {"type": "JOINT_POSITION", "joints": ["joint1", "joint2", "joint3", "joint4"],
                  "input_max": 1, "input_min": -1, "output_max": 0.05, "output_min": -0.05,
                  "kp": 50, "damping_ratio": 1, "impedance_mode": "variable_kp",
                  "kp_limits": [0, 300], "damping_ratio_limits": [0, 10], "qpos_limits": null,
                  "interpolation": null, "ramp_ratio": 0.2},
        "left": {"type": "JOINT_TORQUE", "actuators": ["torq_j5", "torq_j6", "torq_j7"],
                 "input_max": 1, "input_min": -1, "output_max": 0.1, "output_min": -0.1,
                 "torque_limits": null, "interpolation": null, "ramp_ratio": 0.2}}}"#;
    let config = ControllerConfig::from_json_str_with(text, "joint.json", &registry).unwrap();
    let right = config.parts.iter().find(|p| p.name == "right").unwrap();
    let expected = JointPositionConfig {
        impedance_mode: ImpedanceMode::VariableKp,
        ..JointPositionConfig::robosuite_default_json()
    };
    assert_eq!(right.settings::<JointPositionConfig>(), Some(&expected));
    let mut sim = arm_at_home();
    let mut control = config.build_loop(&sim, None).unwrap();
    assert_eq!(control.action_dim(), 2 * 4 + 3);
    let mut action = [0.0; 11];
    action[..4].fill(50.0);
    for _ in 0..10 {
        control.policy_step(&mut sim, &action).unwrap();
    }
    assert!(max_abs_diff(&sim.qpos()[..N], &HOME) < 1e-9);
}
