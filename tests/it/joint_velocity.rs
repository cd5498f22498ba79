//! JointVelocityController (docs/behaviour.md sections 1-3, 6) against real physics.
#![allow(clippy::needless_range_loop)] // index-by-joint reads best in numeric checks

use crate::support::{arm_at_home, substep, ARM7, ARM_JOINTS};
use mjcontrol::controllers::{
    Bounds, Controller, Interpolation, JointSet, JointVelocityConfig, JointVelocityController,
    LinearInterpolator, PidGains, ScalarOrList,
};
use mjcontrol::sim::MjSim;
use mjcontrol::{ControlLoop, Error};

const PENDULUM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/pendulum.xml");

/// The shipped pendulum (1 kg at 1 m, motor range ±20 Nm) at 0.05 rad.
fn pendulum_tilted() -> MjSim {
    let mut sim = MjSim::from_xml_path(PENDULUM).unwrap();
    sim.reset_to_keyframe("tilted").unwrap();
    sim.forward().unwrap();
    sim
}

fn pendulum_controller(sim: &MjSim, config: JointVelocityConfig) -> JointVelocityController {
    JointVelocityController::new(sim, &["hinge"], config).unwrap()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// Each joint's integrated error (robosuite's `summed_err`).
fn summed_err(c: &JointVelocityController) -> Vec<f64> {
    c.pids().iter().map(|p| p.state().summed_error).collect()
}

/// One gain of each joint's PID.
fn gains(c: &JointVelocityController, gain: fn(&PidGains) -> f64) -> Vec<f64> {
    c.pids().iter().map(|p| gain(p.gains())).collect()
}

#[test]
fn scalar_kp_scales_with_the_actuator_range_and_a_list_does_not() {
    let sim = arm_at_home();
    let arm = JointVelocityController::new(
        &sim,
        &ARM_JOINTS,
        JointVelocityConfig::robosuite_default_json(),
    )
    .unwrap();
    // kp = 3 * (hi - lo): ranges ±87 Nm (joints 1-4) and ±12 Nm (5-7).
    let expected = [522.0, 522.0, 522.0, 522.0, 72.0, 72.0, 72.0];
    assert_eq!(gains(&arm, |g| g.p), expected);
    for i in 0..7 {
        assert_eq!(gains(&arm, |g| g.i)[i], expected[i] * 0.005);
        assert_eq!(gains(&arm, |g| g.d)[i], expected[i] * 0.001);
    }

    let config = JointVelocityConfig {
        kp: ScalarOrList::List(vec![3.0; 7]),
        ..JointVelocityConfig::robosuite_default_json()
    };
    let arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    assert_eq!(gains(&arm, |g| g.p), [3.0; 7], "a list is used unscaled");
    assert_eq!(gains(&arm, |g| g.i), [0.015; 7]);
    assert_eq!(gains(&arm, |g| g.d), [0.003; 7]);
    assert_eq!(arm.name(), "JOINT_VELOCITY");
    assert_eq!(arm.control_dim(), 7);
    assert_eq!(arm.control_limits(), Some((&[-1.0; 7][..], &[1.0; 7][..])));
    assert_eq!(arm.actuators(), &[0, 1, 2, 3, 4, 5, 6]);
}

#[test]
fn built_from_actuator_names_equals_built_from_joint_names() {
    let sim = arm_at_home();
    let actuators: Vec<String> = (1..=7).map(|i| format!("torq_j{i}")).collect();
    let by_actuator = JointVelocityController::with_joints(
        &sim,
        JointSet::from_actuator_names(&sim, &actuators).unwrap(),
        JointVelocityConfig::default(),
    )
    .unwrap();
    let by_joint =
        JointVelocityController::new(&sim, &ARM_JOINTS, JointVelocityConfig::default()).unwrap();
    assert_eq!(by_actuator.joints(), by_joint.joints());
    assert_eq!(
        by_joint
            .joints()
            .iter()
            .map(|j| j.name.as_str())
            .collect::<Vec<_>>(),
        ARM_JOINTS
    );
}

#[test]
fn first_substep_torque_is_the_derivative_kick() {
    let mut sim = pendulum_tilted();
    sim.qvel_mut()[0] = 0.3;
    sim.forward().unwrap();
    let mut c = pendulum_controller(&sim, JointVelocityConfig::default());
    // kp = 0.25 * (20 - -20) = 10, ki = 0.05, kd = 0.01.
    let (kp, ki, kd) = (10.0, 0.05, 0.01);
    c.set_goal(&sim, &[0.5]).unwrap();
    let tau = c.run_controller(&sim).unwrap()[0];
    let e = 0.5 - 0.3;
    // Gravity on the 1 kg bob at 1 m: bias = m g l sin(q) at rest speed;
    // the centripetal part does not act about the hinge.
    let bias = 9.81 * 0.05_f64.sin();
    assert!(
        close(sim.qfrc_bias()[0], bias, 1e-12),
        "{}",
        sim.qfrc_bias()[0]
    );
    let expected = kp * e + ki * e + kd * e + bias;
    assert!(close(tau, expected, 1e-12), "{tau} vs {expected}");
    assert!(!c.saturated());
}

/// Torques over many substeps against the closed form of docs/behaviour.md section 2, with the
/// errors read from the simulator before each substep.
#[test]
fn derivative_term_is_the_five_substep_ring_buffer_mean() {
    let mut sim = pendulum_tilted();
    let mut c = pendulum_controller(&sim, JointVelocityConfig::default());
    let (kp, ki, kd) = (10.0, 0.05, 0.01);
    let goal = 0.4;
    c.set_goal(&sim, &[goal]).unwrap();
    let mut errors: Vec<f64> = Vec::new();
    let mut summed = 0.0;
    for t in 1..=15 {
        sim.step1().unwrap();
        let e = goal - sim.qvel()[0];
        let bias = sim.qfrc_bias()[0];
        errors.push(e);
        summed += e;
        let tau = c.run_controller(&sim).unwrap()[0];
        let k = t.min(5);
        // derr_j = e_j - e_(j-1) with e_0 = 0: the mean telescopes.
        let earlier = if t > 5 { errors[t - 6] } else { 0.0 };
        let derivative = (e - earlier) / k as f64;
        let expected = kp * e + ki * summed + kd * derivative + bias;
        assert!(
            close(tau, expected, 1e-12),
            "substep {t}: {tau} vs {expected}"
        );
        assert!(tau.abs() < 20.0, "not saturated");
        sim.write_ctrl(&[0], &[tau]).unwrap();
        sim.step2().unwrap();
    }
    // The pendulum did accelerate (about 4 rad/s^2 for 15 ms), so the
    // errors, and the derivative terms, changed.
    assert!(errors[0] - errors[14] > 0.03, "{errors:?}");
}

#[test]
fn integrator_freezes_after_saturation_and_resumes_after() {
    let mut sim = pendulum_tilted();
    let config = JointVelocityConfig {
        output_max: 100.0.into(),
        output_min: (-100.0).into(),
        ..JointVelocityConfig::default()
    };
    let mut c = pendulum_controller(&sim, config);
    // Goal 100 rad/s: kp * e = 1000 Nm, far beyond the ±20 Nm range.
    c.set_goal(&sim, &[1.0]).unwrap();
    let mut summed = 0.0;
    let mut was_saturated = false;
    let mut saturated_steps = 0;
    let mut resumed_steps = 0;
    for t in 0..40 {
        if t == 10 {
            // A goal within reach: 0.5 rad/s.
            c.set_goal(&sim, &[0.005]).unwrap();
        }
        sim.step1().unwrap();
        let e = c.goal().unwrap()[0] - sim.qvel()[0];
        if !was_saturated {
            summed += e;
        }
        let out = substep_after_step1(&mut sim, &mut c);
        assert!(close(summed_err(&c)[0], summed, 1e-12), "substep {t}");
        was_saturated = out.abs() == 20.0;
        assert_eq!(c.saturated(), was_saturated);
        if t < 10 {
            assert_eq!(out, 20.0, "saturated at the upper limit");
            saturated_steps += 1;
        } else if !was_saturated {
            resumed_steps += 1;
        }
    }
    assert_eq!(saturated_steps, 10);
    assert!(
        resumed_steps > 20,
        "the integrator resumed: {resumed_steps}"
    );
    // Only the first saturated substep added its error.
    assert!(summed < 100.0 + 30.0 * 1.0, "{summed}");
}

fn substep_after_step1(sim: &mut MjSim, c: &mut JointVelocityController) -> f64 {
    let out = c.run_controller(sim).unwrap()[0];
    sim.write_ctrl(&[0], &[out]).unwrap();
    sim.step2().unwrap();
    out
}

#[test]
fn one_saturated_joint_freezes_every_integrator() {
    let mut sim = arm_at_home();
    let config = JointVelocityConfig {
        output_max: 5.0.into(),
        output_min: (-5.0).into(),
        velocity_limits: None,
        ..JointVelocityConfig::robosuite_default_json()
    };
    let mut arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    // Joint 1 asked for 5 rad/s needs 522 * 5 Nm, far beyond its 87 Nm, for
    // a few dozen substeps; joint 5's goal of 0.1 rad/s is within reach.
    arm.set_goal(&sim, &[1.0, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0])
        .unwrap();
    substep(&mut sim, &mut arm);
    assert!(arm.saturated());
    let frozen = summed_err(&arm);
    assert!(frozen[4] != 0.0);
    for _ in 0..5 {
        substep(&mut sim, &mut arm);
        assert!(arm.saturated());
        assert_eq!(
            summed_err(&arm),
            &frozen[..],
            "every joint's integrator holds"
        );
    }
}

#[test]
fn gravity_compensation_holds_the_arm_at_home() {
    let drift = |use_torque_compensation: bool| {
        let mut sim = arm_at_home();
        let home = sim.qpos().to_vec();
        let config = JointVelocityConfig {
            use_torque_compensation,
            ..JointVelocityConfig::robosuite_default_json()
        };
        let arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
        let mut control = ControlLoop::builder()
            .part("right", arm)
            .build(&sim)
            .unwrap();
        assert_eq!(control.substeps(), 25);
        for _ in 0..40 {
            control.policy_step(&mut sim, &[0.0; 7]).unwrap();
        }
        assert!((sim.time() - 2.0).abs() < 1e-9);
        sim.qpos()
            .iter()
            .zip(&home)
            .map(|(q, h)| (q - h).abs())
            .fold(0.0, f64::max)
    };
    let held = drift(true);
    let sagged = drift(false);
    assert!(held < 1e-3, "with compensation the arm drifts {held} rad");
    assert!(
        sagged > 10.0 * 1e-3,
        "without compensation it sags: {sagged} rad"
    );
}

#[test]
fn a_constant_goal_is_tracked_on_every_joint() {
    let mut sim = arm_at_home();
    let config = JointVelocityConfig::robosuite_default_json();
    let arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    let mut control = ControlLoop::builder()
        .part("right", arm)
        .build(&sim)
        .unwrap();
    // Outputs ±0.5 rad/s: action a gives 0.5 a rad/s.
    let action = [0.4, -0.3, 0.5, 0.3, -0.6, 0.4, 0.8];
    for _ in 0..20 {
        control.policy_step(&mut sim, &action).unwrap();
    }
    assert!((sim.time() - 1.0).abs() < 1e-9);
    for (i, a) in action.iter().enumerate() {
        let goal = 0.5 * a;
        let v = sim.qvel()[i];
        assert!(
            (v - goal).abs() < 0.02 * goal.abs(),
            "joint {}: qvel {v}, goal {goal}",
            i + 1
        );
    }
}

#[test]
fn interpolated_targets_follow_robosuites_ramp() {
    let mut sim = arm_at_home();
    let config = JointVelocityConfig {
        interpolation: Some(Interpolation::Linear),
        ..JointVelocityConfig::robosuite_default_json()
    };
    let mut arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    // ceil(0.2 * 500 Hz / 20 Hz) = 5 substeps.
    assert_eq!(arm.interpolator().unwrap().total_steps(), 5);

    let a1 = [0.2, 0.4, -0.6, 0.8, 1.0, -1.0, 0.1];
    let g1: Vec<f64> = a1.iter().map(|a| a * 0.5).collect();
    arm.set_goal(&sim, &a1).unwrap();
    for k in 0..8 {
        substep(&mut sim, &mut arm);
        let remaining = (5 - k.min(4)) as f64;
        for i in 0..7 {
            // From the previous goal (zero) towards g1.
            let expected = 0.0 + (g1[i] - 0.0) / remaining;
            assert_eq!(arm.target()[i], expected, "substep {k}, joint {i}");
        }
    }
    assert_eq!(arm.target(), &g1[..], "holds at the goal");

    // A new goal mid-way starts from the previous goal, not from the
    // target last sent.
    let a2 = [-0.4; 7];
    arm.set_goal(&sim, &a2).unwrap();
    substep(&mut sim, &mut arm);
    let a3 = [0.6; 7];
    arm.set_goal(&sim, &a3).unwrap();
    for k in 0..6 {
        substep(&mut sim, &mut arm);
        let remaining = (5 - k.min(4)) as f64;
        for i in 0..7 {
            let (start, goal) = (-0.2, 0.3);
            assert_eq!(arm.target()[i], start + (goal - start) / remaining);
        }
    }
}

#[test]
fn interpolator_on_its_own() {
    let mut interp = LinearInterpolator::new(2, 500.0, 20.0, 0.2).unwrap();
    assert_eq!(interp.total_steps(), 5);
    interp.set_goal(&[1.0, -2.0]).unwrap();
    let mut out = [0.0; 2];
    let mut seen = Vec::new();
    for _ in 0..7 {
        interp.next_into(&mut out);
        seen.push(out[0]);
    }
    assert_eq!(
        seen,
        vec![1.0 / 5.0, 1.0 / 4.0, 1.0 / 3.0, 1.0 / 2.0, 1.0, 1.0, 1.0]
    );
    assert_eq!(out[1], -2.0);
    assert!(matches!(
        interp.set_goal(&[1.0]),
        Err(Error::WrongLength {
            expected: 2,
            got: 1,
            ..
        })
    ));
    // ceil: 0.2 * 1000 / 30 = 6.67 -> 7.
    assert_eq!(
        LinearInterpolator::new(1, 1000.0, 30.0, 0.2)
            .unwrap()
            .total_steps(),
        7
    );
    for bad in [0.0, -0.2, f64::NAN] {
        assert!(matches!(
            LinearInterpolator::new(1, 500.0, 20.0, bad),
            Err(Error::Config { ref field, .. }) if field == "ramp_ratio"
        ));
    }
}

#[test]
fn goal_is_input_clipped_scaled_and_velocity_limited() {
    let sim = arm_at_home();
    let config = JointVelocityConfig {
        input_max: 2.0.into(),
        input_min: 0.0.into(),
        output_max: 3.0.into(),
        output_min: (-1.0).into(),
        velocity_limits: Some(Bounds {
            min: (-0.8).into(),
            max: ScalarOrList::List(vec![2.5, 2.5, 2.5, 2.5, 0.5, 0.5, 0.5]),
        }),
        ..JointVelocityConfig::default()
    };
    let mut arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    // scale = 4 / 2 = 2; input centre 1, output centre 1.
    arm.set_goal(&sim, &[1.0, 1.5, 5.0, -3.0, 1.5, 0.2, 0.5])
        .unwrap();
    let expected = [
        1.0,  // centre
        2.0,  // (1.5 - 1) * 2 + 1
        2.5,  // clipped to input 2 -> 3, then to the limit 2.5
        -0.8, // clipped to input 0 -> -1, then to -0.8
        0.5,  // 2.0 limited to 0.5 for the wrist
        (0.2 - 1.0) * 2.0 + 1.0,
        0.0, // (0.5 - 1) * 2 + 1
    ];
    assert_eq!(arm.goal().unwrap(), &expected);
}

#[test]
fn without_a_goal_the_centre_of_the_output_range_is_used() {
    let sim = arm_at_home();
    let config = JointVelocityConfig {
        output_max: 1.0.into(),
        output_min: 0.0.into(),
        ..JointVelocityConfig::default()
    };
    let mut arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    assert_eq!(arm.goal(), None);
    arm.run_controller(&sim).unwrap();
    assert_eq!(arm.goal().unwrap(), &[0.5; 7]);
    // reset_goal gives exactly zero, not the centre; PID state stays.
    let summed = summed_err(&arm);
    arm.reset_goal(&sim).unwrap();
    assert_eq!(arm.goal().unwrap(), &[0.0; 7]);
    assert_eq!(summed_err(&arm), summed);
    // reset clears everything.
    arm.reset(&sim).unwrap();
    assert_eq!(arm.goal(), None);
    assert_eq!(summed_err(&arm), [0.0; 7]);
    assert!(arm
        .pids()
        .iter()
        .all(|p| p.state().error_changes.is_empty()));
}

#[test]
fn bad_actions_are_errors_and_change_nothing() {
    let mut sim = arm_at_home();
    let mut arm = JointVelocityController::new(
        &sim,
        &ARM_JOINTS,
        JointVelocityConfig::robosuite_default_json(),
    )
    .unwrap();
    arm.set_goal(&sim, &[0.3; 7]).unwrap();
    for _ in 0..3 {
        substep(&mut sim, &mut arm);
    }
    let mut untouched = arm.clone();
    assert!(matches!(
        arm.set_goal(&sim, &[0.1; 6]),
        Err(Error::WrongLength {
            expected: 7,
            got: 6,
            ..
        })
    ));
    let msg = arm.set_goal(&sim, &[0.1; 8]).unwrap_err().to_string();
    assert!(msg.contains("expected 7") && msg.contains("got 8"), "{msg}");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut action = [0.1; 7];
        action[3] = bad;
        assert!(matches!(
            arm.set_goal(&sim, &action),
            Err(Error::NonFinite { index: 3, .. })
        ));
    }
    sim.step1().unwrap();
    let a = arm.run_controller(&sim).unwrap().to_vec();
    let b = untouched.run_controller(&sim).unwrap().to_vec();
    assert_eq!(
        a, b,
        "identical to a controller that never saw the bad calls"
    );
    assert_eq!(summed_err(&arm), summed_err(&untouched));
}

#[test]
fn a_diverged_state_is_refused_before_it_reaches_the_integrator() {
    // In model order the state is read a block at a time; reversed, a joint
    // at a time.
    let mut reversed = ARM_JOINTS;
    reversed.reverse();
    for joints in [ARM_JOINTS, reversed] {
        let mut sim = arm_at_home();
        let mut arm =
            JointVelocityController::new(&sim, &joints, JointVelocityConfig::default()).unwrap();
        for bad in [f64::NAN, f64::INFINITY] {
            sim.qvel_mut()[2] = bad;
            let err = arm.run_controller(&sim).unwrap_err().to_string();
            assert!(err.contains("joint3"), "{err}");
            assert_eq!(summed_err(&arm), [0.0; 7]);
        }
    }
}

const BAD_JOINTS: &str = r#"<mujoco><worldbody>
  <body><joint name="ball" type="ball"/><geom size="0.1" mass="1"/>
    <body pos="0 0 -0.3"><joint name="hinge" type="hinge"/><geom size="0.1" mass="1"/>
      <body pos="0 0 -0.3"><joint name="twice" type="hinge"/><geom size="0.1" mass="1"/>
        <body pos="0 0 -0.3"><joint name="idle" type="hinge"/><geom size="0.1" mass="1"/></body>
      </body></body></body>
  </worldbody>
  <actuator>
    <motor name="ball_motor" joint="ball" ctrllimited="true" ctrlrange="-1 1"/>
    <motor name="unlimited_motor" joint="hinge"/>
    <motor name="first" joint="twice" ctrllimited="true" ctrlrange="-1 1"/>
    <motor name="second" joint="twice" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator></mujoco>"#;

#[test]
fn unusable_joints_and_actuators_are_construction_errors() {
    let sim = MjSim::from_xml_str(BAD_JOINTS).unwrap();
    let build = |joints: &[&str]| {
        JointVelocityController::new(&sim, joints, JointVelocityConfig::default())
            .unwrap_err()
            .to_string()
    };
    let msg = build(&["ball"]);
    assert!(
        msg.contains("\"ball\"") && msg.contains("ball joint") && msg.contains("hinge or slide"),
        "{msg}"
    );
    let msg = build(&["hinge"]);
    assert!(
        msg.contains("\"unlimited_motor\"") && msg.contains("no control range"),
        "{msg}"
    );
    let msg = build(&["elbow"]);
    assert!(
        msg.contains("\"elbow\"") && msg.contains("\"ball\", \"hinge\", \"twice\", \"idle\""),
        "{msg}"
    );
    let msg = build(&["twice"]);
    assert!(msg.contains("first") && msg.contains("second"), "{msg}");
    let msg = build(&["idle"]);
    assert!(msg.contains("no actuator"), "{msg}");
    // Naming the actuator resolves the ambiguity.
    let c = JointVelocityController::with_joints(
        &sim,
        JointSet::from_actuator_names(&sim, &["second"]).unwrap(),
        JointVelocityConfig::default(),
    )
    .unwrap();
    assert_eq!(c.actuators(), &[3]);
}

#[test]
fn invalid_configs_are_errors_naming_the_field() {
    let sim = arm_at_home();
    let build = |config: JointVelocityConfig| {
        JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap_err()
    };
    let field = |e: Error| match e {
        Error::Config { field, .. } => field,
        other => panic!("expected a config error, got {other:?}"),
    };
    assert_eq!(
        field(build(JointVelocityConfig {
            kp: ScalarOrList::List(vec![1.0; 6]),
            ..Default::default()
        })),
        "kp"
    );
    // A scalar kp is scaled by the control range (174 Nm for joint 1):
    // 1e307 x 174 overflows to infinity.
    let overflow = build(JointVelocityConfig {
        kp: 1e307.into(),
        ..Default::default()
    });
    assert!(overflow.to_string().contains("\"joint1\""), "{overflow}");
    assert_eq!(field(overflow), "kp");
    assert_eq!(
        field(build(JointVelocityConfig {
            input_min: 1.0.into(),
            ..Default::default()
        })),
        "input_max"
    );
    assert_eq!(
        field(build(JointVelocityConfig {
            output_max: ScalarOrList::List(vec![1.0; 3]),
            ..Default::default()
        })),
        "output_max"
    );
    assert_eq!(
        field(build(JointVelocityConfig {
            interpolation: Some(Interpolation::Linear),
            ramp_ratio: 0.0,
            ..Default::default()
        })),
        "ramp_ratio"
    );
    assert_eq!(
        field(build(JointVelocityConfig {
            policy_freq: 0.0,
            ..Default::default()
        })),
        "policy_freq"
    );
    let limits = Some(Bounds {
        min: 1.0.into(),
        max: (-1.0).into(),
    });
    assert_eq!(
        field(build(JointVelocityConfig {
            velocity_limits: limits,
            ..Default::default()
        })),
        "velocity_limits"
    );
}

#[test]
fn a_loop_refuses_a_controller_of_another_model() {
    let arm_sim = arm_at_home();
    let arm = JointVelocityController::new(&arm_sim, &ARM_JOINTS, JointVelocityConfig::default())
        .unwrap();
    assert_eq!(arm.model_id(), Some(arm_sim.model().id()));
    // Same file, another load: another model.
    let other = MjSim::from_xml_path(ARM7).unwrap();
    let err = ControlLoop::builder()
        .part("right", arm.clone())
        .build(&other)
        .unwrap_err();
    assert!(matches!(err.root(), Error::ModelMismatch { .. }), "{err:?}");
    // A sim sharing the model is fine.
    let shared = MjSim::new(arm_sim.model().clone()).unwrap();
    ControlLoop::builder()
        .part("right", arm)
        .build(&shared)
        .unwrap();
}

#[test]
fn negative_kp_and_inverted_ranges_are_config_errors() {
    let sim = arm_at_home();
    let build = |config: JointVelocityConfig| {
        JointVelocityController::new(&sim, &ARM_JOINTS, config)
            .unwrap_err()
            .to_string()
    };
    let msg = build(JointVelocityConfig {
        kp: (-3.0).into(),
        ..JointVelocityConfig::default()
    });
    assert!(msg.contains("kp") && msg.contains("negative"), "{msg}");
    let mut kp = vec![3.0; 7];
    kp[4] = -1.0;
    let msg = build(JointVelocityConfig {
        kp: kp.into(),
        ..JointVelocityConfig::default()
    });
    assert!(msg.contains("-1 is negative"), "{msg}");
    let msg = build(JointVelocityConfig {
        input_min: 1.0.into(),
        input_max: (-1.0).into(),
        ..JointVelocityConfig::default()
    });
    assert!(msg.contains("input_min 1 exceeds input_max -1"), "{msg}");
    let msg = build(JointVelocityConfig {
        output_min: 0.5.into(),
        output_max: (-0.5).into(),
        ..JointVelocityConfig::default()
    });
    assert!(
        msg.contains("output_min 0.5 exceeds output_max -0.5"),
        "{msg}"
    );
}
