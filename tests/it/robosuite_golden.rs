//! Cross-check against robosuite itself: the golden trajectories in
//! `tests/data/robosuite_jv_*.csv` were recorded from robosuite 1.5.2's own
//! JointVelocityController on arm7 (generator: scripts/golden/). Each row is
//! the state the controller read and the torque it returned; replaying the
//! states into this crate's controller must give the same torques.

use crate::support::{ARM7, ARM_JOINTS, DATA};
use mjcontrol::controllers::{
    Bounds, Controller, Interpolation, JointVelocityConfig, JointVelocityController, ScalarOrList,
};
use mjcontrol::sim::MjSim;

/// How far the two MuJoCo builds' bias forces may differ (Nm); see `replay`.
const PHYSICS_TOLERANCE: f64 = 1e-6;
/// How far the controllers' own arithmetic may differ (relative).
const CONTROLLER_TOLERANCE: f64 = 1e-12;

struct Row {
    substep: usize,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    qfrc_bias: Vec<f64>,
    action: Vec<f64>,
    torque: Vec<f64>,
}

fn rows(scenario: &str) -> Vec<Row> {
    let path = format!("{DATA}/robosuite_jv_{scenario}.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 2 + 5 * 7, "{path}: header");
    assert_eq!(header[2], "qpos_0");
    assert_eq!(header[30], "torque_0");
    lines
        .map(|line| {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            let block = |k: usize| v[2 + 7 * k..2 + 7 * (k + 1)].to_vec();
            Row {
                substep: v[1] as usize,
                qpos: block(0),
                qvel: block(1),
                qfrc_bias: block(2),
                action: block(3),
                torque: block(4),
            }
        })
        .collect()
}

/// Replays `scenario` row by row and compares the torques.
fn replay(scenario: &str, config: JointVelocityConfig) {
    let mut sim = MjSim::from_xml_path(ARM7).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let mut arm = JointVelocityController::new(&sim, &ARM_JOINTS, config).unwrap();
    let rows = rows(scenario);
    assert_eq!(rows.len(), 300);
    let mut worst: f64 = 0.0;
    let mut clipped = 0;
    for (n, row) in rows.iter().enumerate() {
        sim.qpos_mut().copy_from_slice(&row.qpos);
        sim.qvel_mut().copy_from_slice(&row.qvel);
        sim.forward().unwrap();
        // MuJoCo 2.2.2 here, 4.0.1 there: their compilers' link inertias
        // (diagonalised from fullinertia) differ by ~3e-8 relative, so the
        // Coriolis part of qfrc_bias differs by up to ~1e-7 Nm at these
        // speeds (gravity agrees to 1e-15).
        let bias_gap: Vec<f64> = (0..7)
            .map(|i| (sim.qfrc_bias()[i] - row.qfrc_bias[i]).abs())
            .collect();
        assert!(
            bias_gap.iter().all(|&g| g < PHYSICS_TOLERANCE),
            "{scenario} row {n}: qfrc_bias gap {bias_gap:?}"
        );
        if row.substep == 0 {
            arm.set_goal(&sim, &row.action).unwrap();
        }
        let torque = arm.run_controller(&sim).unwrap();
        // The bias enters the torque once, unintegrated: beyond that gap the
        // controllers must agree to rounding.
        for i in 0..7 {
            let d = (torque[i] - row.torque[i]).abs();
            let allowed = bias_gap[i] + CONTROLLER_TOLERANCE * (1.0 + row.torque[i].abs());
            assert!(
                d <= allowed,
                "{scenario} row {n} joint {i}: {} vs robosuite {}",
                torque[i],
                row.torque[i]
            );
            worst = worst.max(d - bias_gap[i]);
        }
        clipped += usize::from(arm.saturated());
    }
    assert!(
        clipped > 0,
        "{scenario}: the recording exercises saturation"
    );
    eprintln!(
        "{scenario}: largest torque difference from robosuite beyond the bias gap: {worst:e} Nm"
    );
}

fn shipped() -> JointVelocityConfig {
    JointVelocityConfig::robosuite_default_json()
}

#[test]
fn shipped_config_matches_robosuite() {
    replay("shipped", shipped());
}

#[test]
fn linear_interpolation_matches_robosuite() {
    let config = JointVelocityConfig {
        interpolation: Some(Interpolation::Linear),
        ramp_ratio: 0.2,
        ..shipped()
    };
    replay("linear", config);
}

#[test]
fn saturating_run_matches_robosuite() {
    let config = JointVelocityConfig {
        output_max: 5.0.into(),
        output_min: (-5.0).into(),
        velocity_limits: None,
        ..shipped()
    };
    replay("saturating", config);
}

#[test]
fn list_kp_matches_robosuite() {
    let config = JointVelocityConfig {
        kp: ScalarOrList::List(vec![50.0; 7]),
        output_max: 1.0.into(),
        output_min: (-1.0).into(),
        velocity_limits: None::<Bounds>,
        ..shipped()
    };
    replay("list_kp", config);
}
