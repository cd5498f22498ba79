//! Cross-check against robosuite itself: the golden trajectories in
//! `tests/data/robosuite_jp_*.csv` and `robosuite_jt_*.csv` were recorded
//! from robosuite 1.5.2's own JointPositionController and
//! JointTorqueController on arm7 (generator:
//! scripts/golden/robosuite_joint_position.py; columns and scenarios:
//! tests/data/robosuite_jp_jt_README.md). Each row is the state the
//! controller read and what it computed; replaying the states into this
//! crate's controllers must give the same numbers.
//!
//! What must agree how closely:
//! - the goal, the interpolated target, the gains and the PD torque before
//!   the mass matrix (JOINT_POSITION), the goal torque (JOINT_TORQUE): the
//!   same operations on the same bits, so exactly;
//! - the output torque: it adds the mass matrix product and the bias
//!   forces, which two MuJoCo builds (2.2.2 here, the Python package there)
//!   compute slightly differently; beyond those measured gaps the torques
//!   must agree to `CONTROLLER_TOLERANCE` (numpy's matrix-vector product
//!   sums in another order than ours).
#![allow(clippy::needless_range_loop)] // index-by-joint reads best in numeric checks
#![allow(clippy::approx_constant)] // HOME is arm7's keyframe as written, not pi/4 or pi/2

use crate::support::{GoldenTable, ARM7, ARM_JOINTS};
use mjcontrol::controllers::Bounds;
use mjcontrol::controllers::{
    Controller, ImpedanceMode, InputType, Interpolation, JointPositionConfig,
    JointPositionController, JointSet, JointTorqueConfig, JointTorqueController, ScalarOrList,
};
use mjcontrol::sim::MjSim;

/// How far the two MuJoCo builds' bias forces may differ (Nm).
const BIAS_TOLERANCE: f64 = 1e-6;
/// How far their mass matrices may differ (kg m²; arm7's entries are
/// between about 1e-3 and 3, armature included).
const MASS_TOLERANCE: f64 = 1e-7;
/// How far the controllers' own arithmetic may differ (relative).
const CONTROLLER_TOLERANCE: f64 = 1e-12;
const N: usize = 7;
const HOME: [f64; N] = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398];

/// One recorded file: its columns by name, its rows.
/// The PD torque of the last substep before the mass matrix and the bias
/// (robosuite's `desired_torque`), as the controller's saved state holds it.
fn desired_torque(arm: &JointPositionController) -> Vec<f64> {
    arm.save_state().get("desired_torque", N).unwrap().to_vec()
}

/// The recorded state into `sim`, processed.
fn load_state(sim: &mut MjSim, table: &GoldenTable, row: usize) {
    sim.qpos_mut().copy_from_slice(table.block(row, "qpos", N));
    sim.qvel_mut().copy_from_slice(table.block(row, "qvel", N));
    sim.forward().unwrap();
}

/// `|ours - recorded|` of each joint's bias force, checked small.
fn bias_gap(sim: &MjSim, table: &GoldenTable, row: usize, what: &str) -> Vec<f64> {
    let recorded = table.block(row, "qfrc_bias", N);
    let gap: Vec<f64> = (0..N)
        .map(|i| (sim.qfrc_bias()[i] - recorded[i]).abs())
        .collect();
    assert!(
        gap.iter().all(|&g| g < BIAS_TOLERANCE),
        "{what} row {row}: qfrc_bias gap {gap:?}"
    );
    gap
}

fn arm(sim: &MjSim) -> JointSet {
    JointSet::from_joint_names(sim, &ARM_JOINTS).unwrap()
}

fn home_sim() -> MjSim {
    let mut sim = MjSim::from_xml_path(ARM7).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

/// What a replay measured, for the report on stderr.
#[derive(Default)]
struct Agreement {
    /// Largest |ours - robosuite| torque (Nm), and relative to |robosuite|.
    max_abs: f64,
    max_rel: f64,
    /// Largest torque difference beyond the physics gaps, relative to 1 + |tau|.
    beyond_gap: f64,
    /// Largest physics gaps seen.
    bias_gap: f64,
    mass_gap: f64,
}

impl Agreement {
    fn torque(&mut self, ours: f64, theirs: f64, gap: f64) {
        let d = (ours - theirs).abs();
        self.max_abs = self.max_abs.max(d);
        if theirs != 0.0 {
            self.max_rel = self.max_rel.max(d / theirs.abs());
        }
        self.beyond_gap = self
            .beyond_gap
            .max((d - gap).max(0.0) / (1.0 + theirs.abs()));
    }
    fn report(&self, what: &str) {
        eprintln!(
            "{what}: torque max abs diff {:e} Nm, max rel diff {:e}; beyond the physics gaps {:e} \
             (relative); largest gaps: qfrc_bias {:e} Nm, mass matrix {:e}",
            self.max_abs, self.max_rel, self.beyond_gap, self.bias_gap, self.mass_gap
        );
    }
}

/// Replays a JOINT_POSITION recording; returns the controller as it ended.
fn replay_position(scenario: &str, config: JointPositionConfig) -> JointPositionController {
    let what = format!("jp_{scenario}");
    let table = table(&what);
    let mut sim = home_sim();
    let nv = sim.model().nv();
    let mut arm = JointPositionController::new(&sim, arm(&sim), config).unwrap();
    assert_eq!(
        arm.control_dim(),
        table.count("action"),
        "{what}: control_dim"
    );
    // As the recorder (and robosuite's Robot.reset) did.
    arm.reset_goal(&sim).unwrap();
    let variable = table.has("kp_0");
    let mut mass = vec![0.0; nv * nv];
    let mut agreement = Agreement::default();
    for row in 0..table.rows.len() {
        load_state(&mut sim, &table, row);
        let bias_gap = bias_gap(&sim, &table, row, &what);
        // MuJoCo 2.2.2 here, the Python package there: the compilers' link
        // inertias (diagonalised from fullinertia) differ by ~1e-8
        // relative, and so does the mass matrix.
        sim.full_mass_matrix(&mut mass).unwrap();
        let mut mass_gap = [[0.0; N]; N];
        for r in 0..N {
            for c in 0..=r {
                let recorded = table.value(row, &format!("mass_{r}_{c}"));
                let gap = (mass[r * nv + c] - recorded).abs();
                assert!(
                    gap <= MASS_TOLERANCE,
                    "{what} row {row}: mass matrix ({r}, {c}) {} vs {recorded}",
                    mass[r * nv + c]
                );
                (mass_gap[r][c], mass_gap[c][r]) = (gap, gap);
                agreement.mass_gap = agreement.mass_gap.max(gap);
            }
        }
        agreement.bias_gap = agreement
            .bias_gap
            .max(bias_gap.iter().cloned().fold(0.0, f64::max));
        if table.value(row, "substep") == 0.0 {
            let action = table.block(row, "action", table.count("action"));
            arm.set_goal(&sim, action).unwrap();
        }
        let torque = arm.run_controller(&sim).unwrap().to_vec();

        // The controller's own arithmetic, on the same bits: exact.
        assert_eq!(
            arm.target(),
            table.block(row, "desired_qpos", N),
            "{what} row {row}: desired_qpos"
        );
        if variable {
            assert_eq!(arm.kp(), table.block(row, "kp", N), "{what} row {row}: kp");
            assert_eq!(arm.kd(), table.block(row, "kd", N), "{what} row {row}: kd");
        }
        let desired = table.block(row, "desired_torque", N);
        assert_eq!(
            &desired_torque(&arm)[..],
            desired,
            "{what} row {row}: desired_torque"
        );

        let expected = table.block(row, "torque", N);
        for i in 0..N {
            // tau = M desired + bias: each build's M and bias enter once.
            let gap = if arm.uses_torque_compensation() {
                bias_gap[i]
                    + (0..N)
                        .map(|j| mass_gap[i][j] * desired[j].abs())
                        .sum::<f64>()
            } else {
                0.0
            };
            let allowed = gap + CONTROLLER_TOLERANCE * (1.0 + expected[i].abs());
            assert!(
                (torque[i] - expected[i]).abs() <= allowed,
                "{what} row {row} joint {i}: {} vs robosuite {} (allowed {allowed:e})",
                torque[i],
                expected[i]
            );
            agreement.torque(torque[i], expected[i], gap);
        }
    }
    agreement.report(&what);
    arm
}

/// Replays a JOINT_TORQUE recording; returns the controller as it ended
/// and how many goal entries sat on a torque limit.
fn replay_torque(scenario: &str, config: JointTorqueConfig) -> (JointTorqueController, usize) {
    let what = format!("jt_{scenario}");
    let table = table(&what);
    let mut sim = home_sim();
    let mut arm = JointTorqueController::new(&sim, arm(&sim), config).unwrap();
    assert_eq!(
        arm.control_dim(),
        table.count("action"),
        "{what}: control_dim"
    );
    arm.reset_goal(&sim).unwrap();
    let mut agreement = Agreement::default();
    let mut at_limit = 0;
    for row in 0..table.rows.len() {
        load_state(&mut sim, &table, row);
        let bias_gap = bias_gap(&sim, &table, row, &what);
        agreement.bias_gap = agreement
            .bias_gap
            .max(bias_gap.iter().cloned().fold(0.0, f64::max));
        if table.value(row, "substep") == 0.0 {
            arm.set_goal(&sim, table.block(row, "action", N)).unwrap();
            let (lo, hi) = arm.torque_limits();
            let goal = arm.goal().unwrap();
            at_limit += (0..N)
                .filter(|&i| goal[i] == lo[i] || goal[i] == hi[i])
                .count();
        }
        let torque = arm.run_controller(&sim).unwrap().to_vec();
        assert_eq!(
            arm.current_torque(),
            table.block(row, "current_torque", N),
            "{what} row {row}: current_torque"
        );
        let expected = table.block(row, "torque", N);
        for i in 0..N {
            let allowed = bias_gap[i] + CONTROLLER_TOLERANCE * (1.0 + expected[i].abs());
            assert!(
                (torque[i] - expected[i]).abs() <= allowed,
                "{what} row {row} joint {i}: {} vs robosuite {}",
                torque[i],
                expected[i]
            );
            agreement.torque(torque[i], expected[i], bias_gap[i]);
        }
    }
    agreement.report(&what);
    (arm, at_limit)
}

fn shipped() -> JointPositionConfig {
    JointPositionConfig::robosuite_default_json()
}

#[test]
fn joint_position_shipped_config_matches_robosuite() {
    let arm = replay_position("default", shipped());
    assert_eq!(arm.kp(), [50.0; N]);
    assert_eq!(arm.kd(), [2.0 * 50f64.sqrt(); N]);
}

#[test]
fn joint_position_variable_impedance_matches_robosuite() {
    let config = JointPositionConfig {
        impedance_mode: ImpedanceMode::Variable,
        ..shipped()
    };
    replay_position("variable", config);
}

#[test]
fn joint_position_variable_kp_matches_robosuite() {
    let config = JointPositionConfig {
        impedance_mode: ImpedanceMode::VariableKp,
        ..shipped()
    };
    replay_position("variable_kp", config);
}

#[test]
fn joint_position_absolute_input_matches_robosuite() {
    let config = JointPositionConfig {
        input_type: InputType::Absolute,
        ..shipped()
    };
    replay_position("absolute", config);
}

#[test]
fn joint_position_qpos_limits_match_robosuite() {
    let lo: Vec<f64> = HOME.iter().map(|h| h - 0.03).collect();
    let hi: Vec<f64> = HOME.iter().map(|h| h + 0.03).collect();
    let config = JointPositionConfig {
        qpos_limits: Some(Bounds {
            min: ScalarOrList::List(lo.clone()),
            max: ScalarOrList::List(hi.clone()),
        }),
        ..shipped()
    };
    let arm = replay_position("qpos_limits", config);
    // The recording clips (its README counts 47 of 84 goal entries): the
    // last goal is on a bound somewhere.
    let goal = arm.goal();
    assert!(
        (0..N).any(|i| goal[i] == lo[i] || goal[i] == hi[i]),
        "{goal:?}"
    );
}

#[test]
fn joint_position_linear_interpolation_matches_robosuite() {
    let config = JointPositionConfig {
        interpolation: Some(Interpolation::Linear),
        ramp_ratio: 0.5,
        ..shipped()
    };
    let arm = replay_position("linear", config);
    // ceil(0.5 * 500 / 20) = ceil(12.5)
    assert_eq!(arm.interpolator().unwrap().total_steps(), 13);
}

#[test]
fn joint_position_list_gains_match_robosuite() {
    let config = JointPositionConfig {
        kp: ScalarOrList::List(vec![100.0, 80.0, 60.0, 40.0, 30.0, 20.0, 10.0]),
        damping_ratio: ScalarOrList::List(vec![1.0, 0.8, 1.2, 0.5, 1.0, 2.0, 0.7]),
        ..shipped()
    };
    replay_position("list_gains", config);
}

#[test]
fn joint_position_without_compensation_matches_robosuite() {
    let config = JointPositionConfig {
        use_torque_compensation: false,
        kd: Some(ScalarOrList::List(vec![
            20.0, 18.0, 16.0, 14.0, 4.0, 3.0, 2.0,
        ])),
        ..shipped()
    };
    let arm = replay_position("no_compensation", config);
    assert_eq!(arm.kd(), [20.0, 18.0, 16.0, 14.0, 4.0, 3.0, 2.0]);
}

#[test]
fn joint_torque_shipped_config_matches_robosuite() {
    let (arm, at_limit) = replay_torque("default", JointTorqueConfig::robosuite_default_json());
    // Default torque limits: the actuators' ranges.
    assert_eq!(
        arm.torque_limits().1,
        [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
    assert_eq!(at_limit, 0);
}

#[test]
fn joint_torque_limits_and_ranges_match_robosuite() {
    let config = JointTorqueConfig {
        input_max: 2.0.into(),
        input_min: (-2.0).into(),
        output_max: ScalarOrList::List(vec![20.0, 20.0, 20.0, 20.0, 5.0, 5.0, 5.0]),
        output_min: ScalarOrList::List(vec![-20.0, -20.0, -20.0, -20.0, -5.0, -5.0, -5.0]),
        torque_limits: Some(Bounds {
            min: ScalarOrList::List(vec![-10.0, -10.0, -10.0, -10.0, -3.0, -3.0, -3.0]),
            max: ScalarOrList::List(vec![15.0, 15.0, 15.0, 15.0, 4.0, 4.0, 4.0]),
        }),
        ..JointTorqueConfig::robosuite_default_json()
    };
    let (_, at_limit) = replay_torque("limits", config);
    // The recorder counted 54 goal entries clipped to torque_limits.
    assert_eq!(at_limit, 54);
}

#[test]
fn joint_torque_linear_interpolation_matches_robosuite() {
    let config = JointTorqueConfig {
        output_max: 5.0.into(),
        output_min: (-5.0).into(),
        interpolation: Some(Interpolation::Linear),
        ramp_ratio: 0.2,
        ..JointTorqueConfig::robosuite_default_json()
    };
    let (arm, _) = replay_torque("linear", config);
    assert_eq!(arm.interpolator().unwrap().total_steps(), 5);
}

/// robosuite's recording `name`: 12 policy steps of 25 substeps.
fn table(name: &str) -> GoldenTable {
    let table = GoldenTable::read(&format!("robosuite_{name}.csv"));
    assert_eq!(
        table.rows.len(),
        300,
        "{name}: 12 policy steps of 25 substeps"
    );
    table
}
