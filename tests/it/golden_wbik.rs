//! WHOLE_BODY_IK against robosuite itself: robosuite's shipped whole-body
//! configs (`default_gr1.json`, `default_tiago_whole_body_ik.json`,
//! `default_pandaomron_whole_body_ik.json`, copied unchanged into
//! `tests/data/`) read by [`ControllerConfig::from_path`], built by
//! `build_loop` on `assets/whole_body.xml` and run by
//! [`ControlLoop::policy_step_observed`], compared substep by substep with
//! what robosuite 1.5.2's own `WholeBodyIK` (its `IKSolver`, its
//! JointPositionController, MobileBaseJointVelocityController and
//! SimpleGripController parts, `PandaGripper.format_action`) wrote into
//! `data.ctrl` (`tests/data/robosuite_wbik_*.csv`, recorder
//! `scripts/golden/robosuite_whole_body_ik.py`).
//!
//! Every substep starts from robosuite's recorded state of that substep
//! (qpos, qvel, set before its `mj_step1` through
//! [`ControlLoop::policy_step_with`](mjcontrol::ControlLoop::policy_step_with)),
//! so the comparison is of the controllers from the same states, not of
//! two MuJoCo builds' physics.

use crate::support::{GoldenTable, DATA};
use mjcontrol::config::{Composite, ControllerConfig, WholeBodyIkComposite, WholeBodyIkConfig};
use mjcontrol::controllers::IkRotation;
use mjcontrol::sim::MjSim;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/whole_body.xml");
const SUBSTEPS: usize = 25;
const POLICY_STEPS: usize = 12;
const N: usize = 23;

/// Every control, every substep, in actuator units (Nm, m/s, m): the
/// issue's bound.
const CTRL_TOLERANCE: f64 = 1e-6;
/// The IK's joint goals (rad, m) of each policy step, from the same state
/// and targets (numpy's LU solve and SVD pseudo-inverse against a
/// Cholesky; measured: 3.3e-15).
const Q_DES_TOLERANCE: f64 = 1e-12;

/// How the targets are given to our IK.
#[derive(Clone, Copy, PartialEq)]
enum Targets {
    /// As robosuite was given them (the config unchanged).
    AsGiven,
    /// As robosuite's `solve` saw them after its input frame transform
    /// (world frame, quaternions): the config with `ik_input_ref_frame`
    /// `"world"` and `ik_input_rotation_repr` `"quat_wxyz"`.
    World,
}

/// Runs robosuite's config `config` against recording `scenario`; returns
/// the largest |ctrl difference| and |q_des difference|.
fn replay(scenario: &str, config: &str, targets: Targets, ctrl_tolerance: f64) -> (f64, f64) {
    let q_tolerance = if ctrl_tolerance > CTRL_TOLERANCE {
        FLOAT32_FRAME_Q_TOLERANCE
    } else {
        Q_DES_TOLERANCE
    };
    let table = table(scenario);
    let mut sim = MjSim::from_xml_path(MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let mut config = ControllerConfig::from_path(format!("{DATA}/robosuite_{config}")).unwrap();
    assert_eq!(config.composite.type_name(), "WHOLE_BODY_IK");
    let sites = config
        .composite
        .settings::<WholeBodyIkConfig>()
        .unwrap()
        .ref_name
        .len();
    if targets == Targets::World {
        let mut ik = config
            .composite
            .settings::<WholeBodyIkConfig>()
            .unwrap()
            .clone();
        ik.ik_input_ref_frame = "world".to_owned();
        ik.ik_input_rotation_repr = IkRotation::QuatWxyz;
        config.composite = Composite::new(ik);
    }
    let mut control = config.build_loop(&sim, Some(20.0)).unwrap();
    assert_eq!(control.substeps(), SUBSTEPS);
    let extra = if targets == Targets::World { sites } else { 0 };
    assert_eq!(
        control.action_dim(),
        table.count("action") + extra,
        "{scenario}"
    );
    let (mut worst_ctrl, mut worst_q) = (0.0f64, 0.0f64);
    for k in 0..POLICY_STEPS {
        let first = k * SUBSTEPS;
        let given = table.all(first, "action");
        let action = match targets {
            Targets::AsGiven => given.to_vec(),
            Targets::World => {
                let lead = table.all(first, "world_target");
                [lead, &given[6 * sites..]].concat()
            }
        };
        let mut ctrls: Vec<Vec<f64>> = Vec::with_capacity(SUBSTEPS);
        // Every substep from robosuite's state of that substep.
        let recorded = |s: usize| (table.all(first + s, "qpos"), table.all(first + s, "qvel"));
        control
            .policy_step_with(
                &mut sim,
                &action,
                |at, sim| {
                    let (qpos, qvel) = recorded(at.substep);
                    sim.qpos_mut().copy_from_slice(qpos);
                    sim.qvel_mut().copy_from_slice(qvel);
                    Ok(())
                },
                |_, sim, _| ctrls.push(sim.ctrl().to_vec()),
            )
            .unwrap();
        for (s, ctrl) in ctrls.iter().enumerate() {
            let theirs = table.all(first + s, "ctrl");
            assert_eq!(ctrl.len(), N);
            for (i, (a, b)) in ctrl.iter().zip(theirs).enumerate() {
                let d = (a - b).abs();
                worst_ctrl = worst_ctrl.max(d);
                assert!(
                    d <= ctrl_tolerance,
                    "{scenario}: policy step {k} substep {s} ctrl {i}: ours {a}, robosuite {b}"
                );
            }
        }
        let ik = control.composite_as::<WholeBodyIkComposite>().unwrap();
        let q_des = ik.solver().unwrap().q_des();
        let theirs = table.all(first, "q_des");
        assert_eq!(q_des.len(), theirs.len());
        for (j, (a, b)) in q_des.iter().zip(theirs).enumerate() {
            let d = (a - b).abs();
            worst_q = worst_q.max(d);
            assert!(
                d <= q_tolerance,
                "{scenario}: policy step {k} q_des {j}: ours {a}, robosuite {b}"
            );
        }
    }
    println!("{scenario}: max |ctrl - robosuite| = {worst_ctrl:e}, max |q_des - robosuite| = {worst_q:e}");
    (worst_ctrl, worst_q)
}

#[test]
fn robosuites_tiago_whole_body_ik_agrees_every_substep() {
    // Targets in the world: robosuite's solve is all double precision.
    replay(
        "tiago",
        "default_tiago_whole_body_ik.json",
        Targets::AsGiven,
        CTRL_TOLERANCE,
    );
}

#[test]
fn robosuites_default_gr1_agrees_every_substep_from_its_world_targets() {
    replay("gr1", "default_gr1.json", Targets::World, CTRL_TOLERANCE);
}

#[test]
fn robosuites_pandaomron_whole_body_ik_agrees_every_substep_from_its_world_targets() {
    replay(
        "pandaomron",
        "default_pandaomron_whole_body_ik.json",
        Targets::World,
        CTRL_TOLERANCE,
    );
}

/// Targets in a body's frame ("base", "mobilebase0_base"): robosuite turns
/// them into the world through its single-precision `quat2mat` and
/// `mat2quat`, whose LAPACK `ssyevd` eigenvectors are up to 2.9e-7 off the
/// exact quaternion (measured on 200 random rotations); this crate's
/// `matrix_to_quat` solves the same eigenproblem in double precision
/// before rounding. That moves the goals by up to 3e-7 rad, which
/// JOINT_POSITION's kp = 1000 turns into up to 3.2e-4 Nm (measured). The
/// tests above show that from the world targets robosuite's solve saw the
/// rest agrees to 1e-6.
const FLOAT32_FRAME_TOLERANCE: f64 = 1e-3;
/// Their joint goals (measured: 2.8e-7 rad).
const FLOAT32_FRAME_Q_TOLERANCE: f64 = 1e-6;

#[test]
fn robosuites_default_gr1_agrees_to_robosuites_float32_frame_rounding() {
    replay(
        "gr1",
        "default_gr1.json",
        Targets::AsGiven,
        FLOAT32_FRAME_TOLERANCE,
    );
}

#[test]
fn robosuites_pandaomron_whole_body_ik_agrees_to_robosuites_float32_frame_rounding() {
    replay(
        "pandaomron",
        "default_pandaomron_whole_body_ik.json",
        Targets::AsGiven,
        FLOAT32_FRAME_TOLERANCE,
    );
}

/// robosuite's recording of `scenario`, every substep.
fn table(scenario: &str) -> GoldenTable {
    let table = GoldenTable::read(&format!("robosuite_wbik_{scenario}.csv"));
    assert_eq!(table.rows.len(), POLICY_STEPS * SUBSTEPS, "{scenario}");
    table
}
