//! MjSim against real MuJoCo physics: loading, the guard, warnings, names.

use std::f64::consts::PI;
use std::sync::Arc;

use mjcontrol::sim::{mujoco_version, JointType, MjModel, MjSim, WarningKind};
use mjcontrol::{ElementKind, Error};

const PENDULUM_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/pendulum.xml");

use crate::support::TINY_STACK;

/// A hinge driven by a motor without a ctrl range.
const UNLIMITED_MOTOR: &str = r#"<mujoco><worldbody><body>
    <joint name="j" type="hinge"/><geom size="0.1" mass="1"/></body></worldbody>
  <actuator><motor name="m" joint="j"/></actuator></mujoco>"#;

fn pendulum() -> MjSim {
    MjSim::from_xml_path(PENDULUM_PATH).expect("the shipped pendulum loads")
}

#[test]
fn library_matches_headers() {
    assert_eq!(mujoco_version(), 222, "Debian's libmujoco-dev is 2.2.2");
}

#[test]
fn loads_from_path_and_from_string_identically() {
    let from_path = pendulum();
    let text = std::fs::read_to_string(PENDULUM_PATH).unwrap();
    let from_str = MjSim::from_xml_str(&text).unwrap();
    for sim in [&from_path, &from_str] {
        assert_eq!(
            (sim.model().nq(), sim.model().nv(), sim.model().nu()),
            (1, 1, 1)
        );
        assert_eq!(sim.model().timestep(), 0.001);
        assert_eq!(sim.model().joint_type(0).unwrap(), JointType::Hinge);
        assert_eq!(
            sim.model().actuator_ctrlrange(0).unwrap(),
            Some((-20.0, 20.0))
        );
        assert_eq!(sim.model().actuator_joint(0).unwrap(), Some(0));
        assert_eq!(
            sim.model().joint_axis(0).unwrap(),
            mjcontrol::nalgebra::Vector3::y()
        );
    }
}

fn load_error(result: Result<MjSim, Error>) -> (String, String) {
    match result {
        Err(Error::Load { origin, message }) => (origin, message),
        other => panic!("expected a load error, got {other:?}"),
    }
}

#[test]
fn an_unreadable_model_file_says_why() {
    for (path, why) in [
        ("/no/such/model.xml", std::io::ErrorKind::NotFound),
        ("/tmp", std::io::ErrorKind::Other),
    ] {
        let err = MjSim::from_xml_path(path).unwrap_err();
        match &err {
            Error::Io {
                path: p, source, ..
            } => {
                assert_eq!(p.to_str(), Some(path));
                assert_eq!(source.kind(), why, "{path}");
            }
            other => panic!("expected an I/O error, got {other:?}"),
        }
        assert_eq!(
            err.to_string(),
            format!("cannot read the model file {path}")
        );
    }
    let err = MjSim::from_xml_path("/tmp").unwrap_err().chain();
    assert!(
        err.ends_with("it is a directory, not a regular file"),
        "{err}"
    );
}

#[test]
fn malformed_xml_gives_mujocos_parse_error() {
    let (origin, message) = load_error(MjSim::from_xml_str("<mujoco><worldbody></mujoco>"));
    assert_eq!(origin, "<string>");
    assert!(
        message.contains("XML_ERROR_MISMATCHED_ELEMENT"),
        "{message}"
    );
}

#[test]
fn compile_errors_carry_element_and_line() {
    let xml = "<mujoco>\n<worldbody><body>\n<joint type=\"bogus\"/></body></worldbody></mujoco>";
    let (_, message) = load_error(MjSim::from_xml_str(xml));
    assert!(message.contains("invalid keyword: 'bogus'"), "{message}");
    assert!(message.contains("Element 'joint', line 3"), "{message}");

    let xml = r#"<mujoco><actuator><motor joint="nope"/></actuator></mujoco>"#;
    let (_, message) = load_error(MjSim::from_xml_str(xml));
    assert!(
        message.contains("unknown transmission target 'nope'"),
        "{message}"
    );
}

#[test]
fn stack_overflow_is_an_error_and_poisons_until_reset() {
    let mut sim = MjSim::from_xml_str(TINY_STACK).unwrap();
    let failure = (0..2000).find_map(|_| sim.step().err());
    match failure {
        Some(Error::Mujoco { call, message }) => {
            assert_eq!(call, "mj_step");
            assert!(message.contains("Stack overflow"), "{message}");
        }
        other => panic!("expected MuJoCo's stack overflow, got {other:?}"),
    }
    assert_eq!(sim.poisoned(), Some("Stack overflow"));
    for result in [
        sim.step(),
        sim.step1(),
        sim.step2(),
        sim.forward(),
        sim.set_ctrl(&[]),
    ] {
        match result {
            Err(Error::Poisoned { message }) => assert_eq!(message, "Stack overflow"),
            other => panic!("expected the poisoned error, got {other:?}"),
        }
    }
    let text = sim.step().unwrap_err().to_string();
    assert!(
        text.contains("reset()"),
        "the message says how to recover: {text}"
    );

    sim.reset().unwrap();
    assert_eq!(sim.poisoned(), None);
    assert_eq!(sim.time(), 0.0);
    // Usable again: it runs until the boxes touch and overflow once more.
    let steps_ok = (0..2000).take_while(|_| sim.step().is_ok()).count();
    assert!(
        steps_ok > 100,
        "the boxes fall freely for a while: {steps_ok} steps"
    );
}

#[test]
fn a_mujoco_error_on_one_thread_leaves_another_alone() {
    let failing = std::thread::spawn(|| {
        let mut sim = MjSim::from_xml_str(TINY_STACK).unwrap();
        (0..2000)
            .find_map(|_| sim.step().err())
            .map(|e| e.to_string())
    });
    let healthy = std::thread::spawn(|| {
        let mut sim = pendulum();
        sim.reset_to_keyframe("tilted").unwrap();
        for _ in 0..5000 {
            sim.step().unwrap();
        }
        (sim.time(), sim.qpos()[0])
    });
    let message = failing.join().unwrap().expect("the tiny stack overflows");
    assert!(message.contains("Stack overflow"), "{message}");
    let (time, angle) = healthy.join().unwrap();
    assert!((time - 5.0).abs() < 1e-9);
    assert!(angle.abs() <= 0.0501, "still a small oscillation: {angle}");
}

/// Half-periods from the times of successive downward zero crossings.
#[test]
fn pendulum_small_oscillation_period_matches_theory() {
    let mut sim = pendulum();
    sim.reset_to_keyframe("tilted").unwrap();
    let dt = sim.model().timestep();
    let mut crossings = Vec::new();
    let mut prev = sim.qpos()[0];
    while crossings.len() < 6 {
        sim.step().unwrap();
        let now = sim.qpos()[0];
        if prev > 0.0 && now <= 0.0 {
            // linear interpolation of the crossing inside the step
            crossings.push(sim.time() - dt * now / (now - prev));
        }
        prev = now;
        assert!(sim.time() < 20.0, "the pendulum does not swing");
    }
    let period = (crossings[5] - crossings[0]) / 5.0;
    let expected = 2.0 * PI * (1.0_f64 / 9.81).sqrt();
    assert!(
        (period - expected).abs() / expected < 0.01,
        "period {period} s, expected {expected} s"
    );
}

#[test]
fn unknown_names_list_what_exists() {
    let sim = pendulum();
    let err = sim.model().joint_id("elbow").unwrap_err();
    assert!(matches!(
        &err,
        Error::NotFound { kind: ElementKind::Joint, name, available }
            if name == "elbow" && available == &["hinge"]
    ));
    assert!(err.to_string().contains("\"hinge\""), "{err}");
    let err = sim.model().actuator_id("motor").unwrap_err().to_string();
    assert!(
        err.contains("actuator") && err.contains("\"torque\""),
        "{err}"
    );
    let err = sim.model().site_id("center").unwrap_err().to_string();
    assert!(err.contains("\"tip\""), "{err}");
    let err = sim.model().body_id("base").unwrap_err().to_string();
    assert!(err.contains("\"pole\""), "{err}");
    assert!(matches!(
        sim.model().joint_type(3),
        Err(Error::IndexOutOfRange {
            index: 3,
            count: 1,
            ..
        })
    ));
}

#[test]
fn names_indexes_and_keyframes() {
    let mut sim = pendulum();
    assert_eq!(sim.model().joint_name(0).unwrap(), "hinge");
    assert_eq!(sim.model().actuator_name(0).unwrap(), "torque");
    assert_eq!(sim.model().actuator_id("torque").unwrap(), 0);
    assert_eq!(sim.model().body_id("pole").unwrap(), 1);
    let idx = sim.model().joint_indexes(&["hinge"]).unwrap();
    assert_eq!(
        (idx.joints, idx.qpos, idx.qvel),
        (vec![0], vec![0], vec![0])
    );

    sim.reset_to_keyframe("tilted").unwrap();
    assert_eq!(sim.qpos()[0], 0.05);
    sim.reset().unwrap();
    assert_eq!(sim.qpos()[0], 0.0);
    sim.reset_to_keyframe(0).unwrap();
    assert_eq!(sim.qpos()[0], 0.05);
    let err = sim.reset_to_keyframe("home").unwrap_err().to_string();
    assert!(err.contains("\"tilted\""), "{err}");
    assert!(sim.reset_to_keyframe(1).is_err());

    // The bob hangs 1 m below the hinge at 1.5 m: tip at z = 0.5 at rest.
    sim.reset().unwrap();
    sim.forward().unwrap();
    let tip = sim.site_xpos(sim.model().site_id("tip").unwrap()).unwrap();
    assert!((tip[2] - 0.5).abs() < 1e-12, "{tip:?}");
    assert_eq!(
        sim.site_xmat(0).unwrap(),
        mjcontrol::nalgebra::Rotation3::identity()
    );
    let pose = sim.site_pose(sim.model().site_id("tip").unwrap()).unwrap();
    assert!((pose.translation.vector - tip.coords).norm() < 1e-15);
    assert!(sim.site_xpos(1).is_err());
}

#[test]
fn multi_dof_joint_indexes_cover_every_coordinate() {
    let xml = r#"<mujoco><worldbody>
      <body><joint name="slide" type="slide"/><geom size="0.1" mass="1"/>
        <body><joint name="ball" type="ball"/><geom size="0.1" mass="1"/></body></body>
      <body><freejoint name="free"/><geom size="0.1" mass="1"/></body>
    </worldbody></mujoco>"#;
    let sim = MjSim::from_xml_str(xml).unwrap();
    let idx = sim
        .model()
        .joint_indexes(&["free", "slide", "ball"])
        .unwrap();
    assert_eq!(idx.joints, vec![2, 0, 1]);
    assert_eq!(idx.qpos, vec![5, 6, 7, 8, 9, 10, 11, 0, 1, 2, 3, 4]);
    assert_eq!(idx.qvel, vec![4, 5, 6, 7, 8, 9, 0, 1, 2, 3]);
    assert_eq!(sim.model().joint_type(1).unwrap(), JointType::Ball);
    assert_eq!(sim.model().joint_type(2).unwrap(), JointType::Free);
}

#[test]
fn unlimited_actuator_has_no_ctrlrange() {
    let sim = MjSim::from_xml_str(UNLIMITED_MOTOR).unwrap();
    assert_eq!(sim.model().actuator_ctrlrange(0).unwrap(), None);
}

#[test]
fn nan_velocity_is_reported_as_unstable() {
    let mut sim = pendulum();
    sim.reset_to_keyframe("tilted").unwrap();
    sim.step().unwrap();
    let t = sim.time();
    sim.qvel_mut()[0] = f64::NAN;
    match sim.step() {
        Err(Error::Unstable { warning, time }) => {
            assert!(warning.contains("qvel"), "{warning}");
            assert_eq!(time, t);
        }
        other => panic!("expected Unstable, got {other:?}"),
    }
    // MuJoCo reset the state itself: the pendulum hangs at rest again.
    assert_eq!(sim.qpos()[0], 0.0);
    let warnings = sim.warnings();
    assert_eq!(warnings.len(), 1);
    assert_eq!(warnings[0].kind, WarningKind::BadQvel);
    // Not poisoned: MuJoCo recovered, stepping goes on.
    sim.step().unwrap();
    sim.clear_warnings();
    assert!(sim.warnings().is_empty());
}

#[test]
fn huge_ctrl_on_an_unlimited_motor_is_reported_as_unstable() {
    let mut sim = MjSim::from_xml_str(UNLIMITED_MOTOR).unwrap();
    sim.qvel_mut()[0] = 0.5;
    sim.ctrl_mut()[0] = 1e12;
    let err = sim.step().err();
    assert!(
        matches!(&err, Some(Error::Unstable { warning, time: 0.0 }) if warning.contains("ctrl")),
        "{err:?}"
    );
    // MuJoCo applied no force: the free hinge kept its velocity.
    assert_eq!(sim.actuator_force()[0], 0.0);
    assert_eq!(sim.qvel()[0], 0.5);
    // A second divergence is seen again, not hidden by the first one's count.
    sim.ctrl_mut()[0] = 1e12;
    assert!(matches!(sim.step(), Err(Error::Unstable { .. })));
    assert_eq!(sim.warnings()[0].count, 2);
}

#[test]
fn huge_ctrl_on_a_limited_motor_is_clamped_without_a_warning() {
    // What MuJoCo does, as ctrl_mut's docs say: no Unstable here.
    let mut sim = pendulum();
    sim.ctrl_mut()[0] = 1e12;
    sim.step().unwrap();
    assert_eq!(sim.actuator_force()[0], 20.0, "clamped to ctrlrange");
    assert!(sim.warnings().is_empty());
    sim.ctrl_mut()[0] = f64::NAN;
    assert!(matches!(sim.step(), Err(Error::Unstable { .. })));
}

#[test]
fn checked_ctrl_writes_refuse_bad_input_and_write_nothing() {
    let mut sim = pendulum();
    sim.write_ctrl(&[0], &[1.5]).unwrap();
    assert_eq!(sim.ctrl(), &[1.5]);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(
            sim.write_ctrl(&[0], &[bad]),
            Err(Error::NonFinite { index: 0, .. })
        ));
        assert!(matches!(sim.set_ctrl(&[bad]), Err(Error::NonFinite { .. })));
    }
    assert!(matches!(
        sim.set_ctrl(&[1.0, 2.0]),
        Err(Error::WrongLength {
            expected: 1,
            got: 2,
            ..
        })
    ));
    assert!(matches!(
        sim.write_ctrl(&[1], &[0.0]),
        Err(Error::IndexOutOfRange { index: 1, .. })
    ));
    assert_eq!(sim.ctrl(), &[1.5], "nothing was written");
}

#[test]
fn one_model_shared_by_sims_on_several_threads() {
    let model = Arc::new(MjModel::from_xml_path(PENDULUM_PATH).unwrap());
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let model = Arc::clone(&model);
            std::thread::spawn(move || {
                let mut sim = MjSim::new(model).unwrap();
                sim.reset_to_keyframe("tilted").unwrap();
                for _ in 0..1000 {
                    sim.step().unwrap();
                }
                sim.qpos()[0]
            })
        })
        .collect();
    let angles: Vec<f64> = handles.into_iter().map(|h| h.join().unwrap()).collect();
    assert_eq!(angles[0], angles[1], "same model, same physics");
    assert_eq!(Arc::strong_count(&model), 1);
}

#[test]
fn sims_move_between_threads() {
    let mut sim = pendulum();
    sim.reset_to_keyframe("tilted").unwrap();
    let sim = std::thread::spawn(move || {
        sim.step().unwrap();
        sim
    })
    .join()
    .unwrap();
    assert_eq!(sim.time(), 0.001);
}

#[test]
fn many_sims_created_and_dropped() {
    let model = Arc::new(MjModel::from_xml_path(PENDULUM_PATH).unwrap());
    for i in 0..300 {
        let mut sim = if i % 3 == 0 {
            pendulum()
        } else {
            MjSim::new(Arc::clone(&model)).unwrap()
        };
        sim.step().unwrap();
        drop(sim);
        if i % 50 == 0 {
            let mut broken = MjSim::from_xml_str(TINY_STACK).unwrap();
            assert!((0..2000).any(|_| broken.step().is_err()));
        }
    }
}

#[test]
fn mass_matrix_of_the_pendulum_is_m_l_squared() {
    let mut sim = pendulum();
    sim.forward().unwrap();
    let mut m = [0.0];
    sim.full_mass_matrix(&mut m).unwrap();
    // Point-like bob: m l^2 = 1, plus the sphere's own 2/5 m r^2.
    let expected = 1.0 + 0.4 * 0.005_f64.powi(2);
    assert!((m[0] - expected).abs() < 1e-9, "{}", m[0]);
    assert!(sim.full_mass_matrix(&mut [0.0; 2]).is_err());
}

#[test]
fn a_mass_matrix_block_is_mj_fullms_entries_bit_for_bit() {
    // A base, an arm on it, fingers, and a free object: branching dof trees.
    let mut sim = MjSim::from_xml_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/mobile_manipulator_gripper.xml"
    ))
    .unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let nv = sim.model().nv();
    let mut full = vec![0.0; nv * nv];
    sim.full_mass_matrix(&mut full).unwrap();
    let all: Vec<usize> = (0..nv).collect();
    let reversed: Vec<usize> = (0..nv).rev().collect();
    let scattered: Vec<usize> = (0..nv).filter(|d| d % 3 != 1).rev().collect();
    for dofs in [all, reversed, scattered, vec![nv - 1], vec![]] {
        let n = dofs.len();
        let mut block = vec![f64::NAN; n * n];
        sim.mass_matrix_block(&dofs, &mut block).unwrap();
        for (r, &i) in dofs.iter().enumerate() {
            for (c, &j) in dofs.iter().enumerate() {
                assert_eq!(
                    block[r * n + c].to_bits(),
                    full[i * nv + j].to_bits(),
                    "{i},{j}"
                );
            }
        }
    }
    assert!(
        full.iter().filter(|m| **m != 0.0).count() < nv * nv,
        "some dofs are uncoupled"
    );
    let err = sim.mass_matrix_block(&[0, nv], &mut [0.0; 4]).unwrap_err();
    assert!(err.to_string().contains(&format!("dof {nv}")), "{err}");
    assert!(sim.mass_matrix_block(&[0, 1], &mut [0.0; 3]).is_err());
}

#[test]
fn open_loop_stepping_equals_stepping_by_hand() {
    let ctrl: Vec<f64> = (0..50).map(|i| (i as f64 * 0.3).sin() * 5.0).collect();
    let mut by_hand = pendulum();
    by_hand.reset_to_keyframe("tilted").unwrap();
    for &c in &ctrl {
        by_hand.step1().unwrap();
        by_hand.set_ctrl(&[c]).unwrap();
        by_hand.step2().unwrap();
    }
    let mut open_loop = pendulum();
    open_loop.reset_to_keyframe("tilted").unwrap();
    open_loop.step_open_loop(&ctrl).unwrap();
    assert_eq!(open_loop.qpos(), by_hand.qpos());
    assert_eq!(open_loop.qvel(), by_hand.qvel());
    assert_eq!(open_loop.time(), by_hand.time());

    let arm = MjSim::from_xml_path(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7.xml"));
    let mut arm = arm.unwrap();
    assert!(matches!(
        arm.step_open_loop(&[0.0; 10]),
        Err(Error::WrongLength { .. })
    ));
    let mut bad = [0.0; 14];
    bad[9] = f64::NAN;
    assert!(matches!(
        arm.step_open_loop(&bad),
        Err(Error::NonFinite { index: 9, .. })
    ));
    assert_eq!(arm.time(), 0.0, "nothing ran");
}

#[test]
fn every_dof_is_named_after_its_joint() {
    // The arm's seven hinges, then four unnamed free joints of 6 dofs each.
    let model = MjModel::from_xml_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/arm7_tabletop.xml"
    ))
    .unwrap();
    let names = model.dof_names().unwrap();
    assert_eq!(names.len(), 7 + 4 * 6);
    assert_eq!(names[..2], ["joint1", "joint2"]);
    assert_eq!(names[6], "joint7");
    assert_eq!(names[7], "joint 7[0]");
    assert_eq!(names[12], "joint 7[5]");
    assert_eq!(names[30], "joint 10[5]");
}

/// `forward` refuses a state that is not finite, naming the array and the
/// entry, and leaves the derived quantities as they were (a step reports
/// the same state as a divergence).
#[test]
fn forward_refuses_a_state_that_is_not_finite() {
    let mut sim = pendulum();
    sim.forward().unwrap();
    let before = sim.qpos().to_vec();
    sim.qpos_mut()[0] = f64::NAN;
    let err = sim.forward().unwrap_err();
    assert!(
        matches!(&err, mjcontrol::Error::NonFinite { what, index: 0, .. } if what.starts_with("qpos")),
        "{err}"
    );
    sim.qpos_mut().copy_from_slice(&before);
    sim.qvel_mut()[0] = f64::INFINITY;
    let err = sim.forward().unwrap_err().to_string();
    assert!(err.contains("qvel") && err.contains("inf"), "{err}");
    sim.qvel_mut()[0] = 0.0;
    sim.forward().unwrap();
}
