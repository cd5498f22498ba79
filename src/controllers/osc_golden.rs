//! Cross-check against robosuite itself (a unit test: it feeds recorded
//! states in through the controller's crate-internal
//! `state_mut`/`set_goal_from_state`/`run_from_state`): the golden trajectories in
//! `tests/data/robosuite_osc_*.csv` were recorded from robosuite 1.5.2's own
//! OperationalSpaceController on arm7 and on arm7_mounted (generator:
//! scripts/golden/robosuite_osc.py). Each row is the state the controller
//! read (after `mj_step1`) and the torques it returned.
//!
//! Two replays per scenario:
//! - **the recorded state** fed straight into the controller
//!   (`OperationalSpaceController::state_mut`): same inputs, so any
//!   difference is the controllers' arithmetic. robosuite inverts with
//!   LAPACK (LU for `M⁻¹`, SVD for `pinv`) and multiplies with BLAS; we use
//!   nalgebra (Cholesky, SVD) and plain loops, so the torques agree to
//!   rounding times the conditioning of `M` and `Λ`, not bit for bit.
//! - **the recorded joint state** set into our MuJoCo 2.2.2 sim (`qpos`,
//!   `qvel`, `mj_forward`), the controller reading everything from it: this
//!   adds the two MuJoCo builds' differences (kinematics agree to ~1e-15;
//!   their compilers' link inertias differ by ~3e-8 relative, so the mass
//!   matrix and the Coriolis part of the bias forces differ in the 8th
//!   digit), which the tolerance allows for in proportion.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};

use super::{
    Controller, GoalUpdateMode, ImpedanceMode, InputRefFrame, InputType, Interpolation, JointSet,
    OperationalSpaceController, OscConfig,
};
use crate::sim::MjSim;

/// The recordings of robosuite itself.
const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
const ARM7: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7.xml");
const ARM_JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];

const MOUNTED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/arm7_mounted.xml");

/// Torques from the recorded state: relative to the largest torque of the
/// row (or 1 Nm). Measured: ~1e-13 (see the printed numbers).
const ARITHMETIC_TOLERANCE: f64 = 1e-9;
/// The same with robosuite's single-precision `mat2quat` in the loop
/// (orientation interpolation): LAPACK's `ssyevd` against our
/// double-precision eigenvector rounded to `float32`, a few `float32` ulps
/// (~1e-7) of the orientation error.
const FLOAT32_TOLERANCE: f64 = 1e-5;

struct Table {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn load(scenario: &str) -> Table {
        let path = format!("{DATA}/robosuite_osc_{scenario}.csv");
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let columns = lines
            .next()
            .unwrap()
            .split(',')
            .enumerate()
            .map(|(i, name)| (name.to_owned(), i))
            .collect();
        let rows = lines
            .map(|line| line.split(',').map(|f| f.parse().unwrap()).collect())
            .collect();
        Table { columns, rows }
    }
    /// The `n`-value block `prefix_0 .. prefix_{n-1}` of row `r`.
    fn block(&self, r: usize, prefix: &str, n: usize) -> Vec<f64> {
        let start = self.columns[&format!("{prefix}_0")];
        assert_eq!(
            self.columns.get(&format!("{prefix}_{}", n - 1)),
            Some(&(start + n - 1))
        );
        self.rows[r][start..start + n].to_vec()
    }
    fn count(&self, prefix: &str) -> usize {
        (0..)
            .take_while(|i| self.columns.contains_key(&format!("{prefix}_{i}")))
            .count()
    }
    fn vec3(&self, r: usize, prefix: &str) -> Vector3<f64> {
        Vector3::from_column_slice(&self.block(r, prefix, 3))
    }
    fn mat3(&self, r: usize, prefix: &str) -> Matrix3<f64> {
        Matrix3::from_row_slice(&self.block(r, prefix, 9))
    }
}

struct Scenario {
    name: &'static str,
    model: &'static str,
    config: OscConfig,
    mode: GoalUpdateMode,
}

fn pose() -> OscConfig {
    OscConfig::robosuite_osc_pose_json()
}
fn position() -> OscConfig {
    OscConfig::robosuite_osc_position_json()
}

fn scenario(name: &'static str) -> Scenario {
    let (model, config, mode) = match name {
        "pose" => (ARM7, pose(), GoalUpdateMode::Achieved),
        "position" => (ARM7, position(), GoalUpdateMode::Achieved),
        "variable" => (
            ARM7,
            OscConfig {
                impedance_mode: ImpedanceMode::Variable,
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        "variable_kp" => (
            ARM7,
            OscConfig {
                impedance_mode: ImpedanceMode::VariableKp,
                ..position()
            },
            GoalUpdateMode::Achieved,
        ),
        "absolute" => (
            ARM7,
            OscConfig {
                input_type: InputType::Absolute,
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        "coupled" => (
            ARM7,
            OscConfig {
                uncouple_pos_ori: false,
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        "linear" => (
            ARM7,
            OscConfig {
                interpolation: Some(Interpolation::Linear),
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        "linear_position" => (
            ARM7,
            OscConfig {
                interpolation: Some(Interpolation::Linear),
                ramp_ratio: 0.5,
                ..position()
            },
            GoalUpdateMode::Achieved,
        ),
        "desired" => (ARM7, pose(), GoalUpdateMode::Desired),
        "mounted_base" => (MOUNTED, pose(), GoalUpdateMode::Achieved),
        "mounted_world" => (
            MOUNTED,
            OscConfig {
                input_ref_frame: InputRefFrame::World,
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        "mounted_desired" => (MOUNTED, pose(), GoalUpdateMode::Desired),
        "mounted_absolute" => (
            MOUNTED,
            OscConfig {
                input_type: InputType::Absolute,
                ..pose()
            },
            GoalUpdateMode::Achieved,
        ),
        other => panic!("no scenario {other}"),
    };
    Scenario {
        name,
        model,
        config,
        mode,
    }
}

fn build(s: &Scenario) -> (MjSim, OperationalSpaceController) {
    let mut sim = MjSim::from_xml_path(s.model).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let joints = JointSet::from_joint_names(&sim, &ARM_JOINTS).unwrap();
    let mut osc = OperationalSpaceController::new(
        &sim,
        joints,
        "flange",
        Some("right_center"),
        s.config.clone(),
    )
    .unwrap();
    osc.set_goal_update_mode(s.mode);
    (sim, osc)
}

fn max_rel(ours: &[f64], theirs: &[f64]) -> (f64, f64) {
    let scale = theirs.iter().fold(1.0f64, |m, t| m.max(t.abs()));
    let abs = ours
        .iter()
        .zip(theirs)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    (abs, abs / scale)
}

/// Replays the recorded state itself; returns (max abs, max rel) torque gap.
fn replay_state(s: &Scenario, table: &Table) -> (f64, f64) {
    let (_sim, mut osc) = build(s);
    let adim = table.count("action");
    assert_eq!(adim, osc.control_dim());
    let (mut worst_abs, mut worst_rel) = (0.0f64, 0.0f64);
    for r in 0..table.rows.len() {
        {
            let st = osc.state_mut();
            st.ref_pos = table.vec3(r, "ref_pos");
            st.ref_ori = table.mat3(r, "ref_ori");
            st.ref_pos_vel = table.vec3(r, "ref_pos_vel");
            st.ref_ori_vel = table.vec3(r, "ref_ori_vel");
            st.base_pos = table.vec3(r, "base_pos");
            st.base_ori = table.mat3(r, "base_ori");
            st.base_pos_vel = table.vec3(r, "base_pos_vel");
            st.base_ori_vel = table.vec3(r, "base_ori_vel");
            let jac = table.block(r, "jac", 42);
            for i in 0..6 {
                for j in 0..7 {
                    st.jacobian[(i, j)] = jac[7 * i + j];
                }
            }
            let mass = table.block(r, "mass", 49);
            for i in 0..7 {
                for j in 0..7 {
                    st.mass_matrix[(i, j)] = mass[7 * i + j];
                }
            }
            st.joint_pos = table.block(r, "qpos", 7);
            st.joint_vel = table.block(r, "qvel", 7);
            st.bias = table.block(r, "qfrc_bias", 7);
        }
        if table.rows[r][1] == 0.0 {
            osc.set_goal_from_state(&table.block(r, "action", adim))
                .unwrap();
        }
        let torque = osc.run_from_state().unwrap().to_vec();
        let (abs, rel) = max_rel(&torque, &table.block(r, "torque", 7));
        worst_abs = worst_abs.max(abs);
        worst_rel = worst_rel.max(rel);
    }
    (worst_abs, worst_rel)
}

/// Replays the recorded joint state through our sim; returns (max abs, max
/// rel) torque gap and the largest relative mass-matrix gap.
fn replay_sim(s: &Scenario, table: &Table) -> (f64, f64, f64) {
    let (mut sim, mut osc) = build(s);
    let adim = table.count("action");
    let (mut worst_abs, mut worst_rel, mut worst_mass) = (0.0f64, 0.0f64, 0.0f64);
    let mut torque = [0.0; 7];
    for r in 0..table.rows.len() {
        sim.qpos_mut().copy_from_slice(&table.block(r, "qpos", 7));
        sim.qvel_mut().copy_from_slice(&table.block(r, "qvel", 7));
        sim.forward().unwrap();
        if table.rows[r][1] == 0.0 {
            osc.set_goal(&sim, &table.block(r, "action", adim)).unwrap();
        }
        osc.compute(&sim, &mut torque).unwrap();
        // Kinematics: the same to rounding.
        let st = osc.state();
        let (kin, _) = max_rel(
            st.jacobian.as_slice(),
            &transpose_rows(&table.block(r, "jac", 42), 6, 7),
        );
        assert!(kin < 1e-12, "{} row {r}: Jacobian gap {kin:e}", s.name);
        let (pos, _) = max_rel(st.ref_pos.as_slice(), &table.block(r, "ref_pos", 3));
        assert!(pos < 1e-12, "{} row {r}: site position gap {pos:e}", s.name);
        let (_, mass) = max_rel(
            st.mass_matrix.as_slice(),
            &transpose_rows(&table.block(r, "mass", 49), 7, 7),
        );
        worst_mass = worst_mass.max(mass);
        let (abs, rel) = max_rel(&torque, &table.block(r, "torque", 7));
        worst_abs = worst_abs.max(abs);
        worst_rel = worst_rel.max(rel);
    }
    (worst_abs, worst_rel, worst_mass)
}

/// Row-major `rows x cols` into nalgebra's column-major order.
fn transpose_rows(v: &[f64], rows: usize, cols: usize) -> Vec<f64> {
    let mut out = vec![0.0; v.len()];
    for i in 0..rows {
        for j in 0..cols {
            out[j * rows + i] = v[i * cols + j];
        }
    }
    out
}

fn check(name: &'static str, arithmetic_tolerance: f64) {
    let s = scenario(name);
    let table = Table::load(name);
    assert_eq!(table.rows.len(), 300);
    let (abs, rel) = replay_state(&s, &table);
    eprintln!("{name}: recorded state: torque gap {abs:e} Nm, {rel:e} relative");
    assert!(
        rel <= arithmetic_tolerance,
        "{name}: torques from the recorded state differ by {rel:e} (relative)"
    );
    let (abs_sim, rel_sim, mass) = replay_sim(&s, &table);
    eprintln!(
        "{name}: through MuJoCo 2.2.2: torque gap {abs_sim:e} Nm, {rel_sim:e} relative (mass matrix gap {mass:e})"
    );
    // The mass matrix enters M⁻¹, Λ and the nullspace projection: allow
    // 1000 times its relative gap (the conditioning of Λ and M at these
    // postures is below ~1e2), plus the arithmetic tolerance.
    assert!(mass < 1e-6, "{name}: mass matrix gap {mass:e}");
    assert!(
        rel_sim <= 1e3 * mass.max(1e-12) + arithmetic_tolerance,
        "{name}: torques through our sim differ by {rel_sim:e} (relative; mass gap {mass:e})"
    );
}

#[test]
fn osc_pose_shipped_json_matches_robosuite() {
    check("pose", ARITHMETIC_TOLERANCE);
}

#[test]
fn osc_position_shipped_json_matches_robosuite() {
    check("position", ARITHMETIC_TOLERANCE);
}

#[test]
fn variable_impedance_matches_robosuite() {
    check("variable", ARITHMETIC_TOLERANCE);
}

#[test]
fn variable_kp_matches_robosuite() {
    check("variable_kp", ARITHMETIC_TOLERANCE);
}

#[test]
fn absolute_input_matches_robosuite() {
    check("absolute", ARITHMETIC_TOLERANCE);
}

#[test]
fn coupled_position_orientation_matches_robosuite() {
    check("coupled", ARITHMETIC_TOLERANCE);
}

#[test]
fn linear_interpolation_matches_robosuite() {
    check("linear", FLOAT32_TOLERANCE);
}

#[test]
fn linear_interpolation_of_position_matches_robosuite() {
    check("linear_position", ARITHMETIC_TOLERANCE);
}

#[test]
fn desired_goal_update_mode_matches_robosuite() {
    check("desired", ARITHMETIC_TOLERANCE);
}

#[test]
fn base_frame_on_a_moved_base_matches_robosuite() {
    check("mounted_base", ARITHMETIC_TOLERANCE);
}

#[test]
fn world_frame_on_a_moved_base_matches_robosuite() {
    check("mounted_world", ARITHMETIC_TOLERANCE);
}

#[test]
fn desired_mode_on_a_moved_base_matches_robosuite() {
    check("mounted_desired", ARITHMETIC_TOLERANCE);
}

#[test]
fn absolute_input_on_a_moved_base_matches_robosuite() {
    check("mounted_absolute", ARITHMETIC_TOLERANCE);
}

/// The frames matter on the moved base: the same actions give other
/// torques in the world frame than in the base frame (robosuite's numbers).
#[test]
fn base_and_world_frames_differ_on_the_moved_base() {
    let base = Table::load("mounted_base");
    let world = Table::load("mounted_world");
    let (abs, _) = max_rel(&base.block(30, "torque", 7), &world.block(30, "torque", 7));
    assert!(abs > 0.1, "{abs}");
}
