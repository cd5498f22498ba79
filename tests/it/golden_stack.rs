//! The whole stack against robosuite itself: robosuite's default configs
//! (`default_panda.json`, `default_pandaomron.json`) read by
//! [`ControllerConfig::from_path`], built by `build_loop` on
//! `assets/mobile_manipulator_gripper.xml` and run by
//! [`ControlLoop::policy_step`], compared substep by substep with what
//! robosuite 1.5.2's own composite controllers (`CompositeController`,
//! `HybridMobileBase`, their part controllers, `PandaGripper.format_action`,
//! driven in `Robot.control`'s order) wrote into `data.ctrl`
//! (`tests/data/robosuite_stack_*.csv`, recorder
//! `scripts/golden/robosuite_stack.py`).
//!
//! The loop runs freely within each policy step; before each policy step
//! the recorded state (qpos, qvel) of its first substep is set into our sim
//! (`mj_step1` does not change them), so that the two MuJoCo builds'
//! physics cannot drift apart over the 12 policy steps. A second, fully
//! free run measures that drift.
//!
//! What agrees, and how closely (the numbers are printed):
//! - the gripper's ctrl, exactly (it depends on the actions only);
//! - the base's ctrl, to the rounding of robosuite's single-precision yaw
//!   (`mat2euler` works in `float32`), once robosuite's base frame rotation
//!   is turned round (see below);
//! - the arm's torques, to the two MuJoCo builds' physics: MuJoCo 2.2.2's
//!   compiler diagonalises the links' full inertias slightly differently
//!   from the recorder's mujoco, so the mass matrix and bias forces differ
//!   in the 8th digit (`src/controllers/osc_golden.rs` measures it: from the same
//!   recorded state, the OSC's arithmetic agrees to ~1e-13), which the
//!   operational space inertia and 24 free substeps amplify.
//!
//! What differs, and why:
//! - robosuite 1.5.2's `MobileBaseJointVelocityController` turns the
//!   action's (x, y) from the current base frame into the joints' frame by
//!   `R(-theta)`; this crate (docs/behaviour.md section 4) by `R(+theta)`,
//!   which is what drives a base whose slides act in the initial frame the
//!   way it is told. Scenario `pandaomron` is robosuite as it is: the test
//!   checks that each side does what its formula says; scenario
//!   `pandaomron_plus_theta` is robosuite with that rotation turned round,
//!   and the whole stack agrees with it.
//! - robosuite's `FixedBaseRobot.control` refreshes the arm's base frame
//!   before `set_goal`; `WheeledRobot.control` does not (its `update_state`
//!   is commented out). This crate follows robosuite's class for the model:
//!   on this one, with robosuite's mobile base, WheeledRobot's order, where
//!   `set_goal` sees the previous substep's base pose. Scenario `panda`
//!   (FixedBaseRobot order, on this model whose base can move) therefore
//!   differs by the base's motion in one physics step, and agrees once the
//!   OSC is told to refresh its base frame (`refresh_origin_at_goal`, what
//!   a model without a mobile base gets); `panda_wheeled` (the same config
//!   in WheeledRobot order) agrees as built.

use crate::support::{GoldenTable, DATA};

use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::{
    GoalUpdateMode, MobileBaseJointVelocityController, OperationalSpaceController, OscConfig,
};
use mjcontrol::nalgebra::{Rotation2, Vector2};
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/mobile_manipulator_gripper.xml"
);

const SUBSTEPS: usize = 25;
const POLICY_STEPS: usize = 12;
const NQ: usize = 12;
const NU: usize = 12;

/// Arm torques, relative to the row's largest robosuite torque (or 1 Nm),
/// on the substeps whose state is robosuite's (each policy step's first):
/// the two MuJoCo builds' mass matrices and bias forces differ, and the
/// goal is set in the base frame of the previous substep, which ran on our
/// physics. Measured: 4e-9 (1e-8 to 8e-8 Nm); 2.4e-8 at BASIC's policy
/// step 11, after the event of step 10 (below) moved our base by 1e-8 m.
const SYNCED_ARM_TOLERANCE: f64 = 5e-8;
/// The same on every substep, 24 of which run on our physics. Measured:
/// 2e-8 (HYBRID), 7e-7 (BASIC: there the base, held by its joints' friction
/// loss, creeps at ~1e-4 m/s, and at substep 4 of policy step 10 the two
/// builds' constraint solutions part by ~1e-6 m/s in the base's and arm's
/// velocities, 1.4e-5 Nm in the torques that follow).
const ARM_TOLERANCE: f64 = 5e-6;
/// Base ctrl: robosuite's yaw from `float32` matrix entries (`mat2euler`)
/// against our f64, times velocities of at most 1. Measured: 1.6e-8.
const BASE_TOLERANCE: f64 = 1e-7;

/// Actuator ids of the model by role (base 0-2, arm 3-9, gripper 10-11 in
/// this model; looked up by name).
struct Actuators {
    base: Vec<usize>,
    arm: Vec<usize>,
    gripper: Vec<usize>,
}

fn actuators(sim: &MjSim) -> Actuators {
    let ids = |names: Vec<String>| -> Vec<usize> {
        names
            .iter()
            .map(|n| sim.model().actuator_id(n).unwrap())
            .collect()
    };
    Actuators {
        base: ids(["forward", "side", "yaw"]
            .iter()
            .map(|n| format!("mobilebase0_actuator_mobile_{n}"))
            .collect()),
        arm: ids((1..=7).map(|j| format!("robot0_torq_j{j}")).collect()),
        gripper: ids((1..=2)
            .map(|j| format!("gripper0_right_gripper_finger_joint{j}"))
            .collect()),
    }
}

/// What our loop did on each substep.
struct OurRow {
    ctrl: Vec<f64>,
    qpos: Vec<f64>,
    desired: Option<bool>,
    base_goal: Option<Vec<f64>>,
}

fn build(robot: &str) -> (MjSim, ControlLoop) {
    build_in_order(robot, None)
}

/// [`build`], the arm's OSC told which robosuite robot class's order to
/// follow (`Some(true)`: `FixedBaseRobot`'s, the base frame refreshed
/// before `set_goal`; `None`: the class robosuite gives this model, a
/// `WheeledRobot`).
fn build_in_order(robot: &str, refresh_origin_at_goal: Option<bool>) -> (MjSim, ControlLoop) {
    let mut sim = MjSim::from_xml_path(MODEL).unwrap();
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    let mut config =
        ControllerConfig::from_path(format!("{DATA}/robosuite_default_{robot}.json")).unwrap();
    for part in &mut config.parts {
        if let Some(osc) = part.settings_mut::<OscConfig>() {
            osc.refresh_origin_at_goal = refresh_origin_at_goal;
        }
    }
    let control = config.build_loop(&sim, None).unwrap();
    (sim, control)
}

/// Runs our loop on the recorded actions; with `sync`, the recorded state
/// of each policy step's first substep is set first.
fn run(robot: &str, table: &GoldenTable, sync: bool) -> Vec<OurRow> {
    run_in_order(robot, table, sync, None)
}

/// [`run`] in a given robot class's order (see [`build_in_order`]).
fn run_in_order(
    robot: &str,
    table: &GoldenTable,
    sync: bool,
    refresh: Option<bool>,
) -> Vec<OurRow> {
    let (mut sim, mut control) = build_in_order(robot, refresh);
    assert_eq!(control.substeps(), SUBSTEPS);
    let adim = table.count("action");
    assert_eq!(control.action_dim(), adim, "the action layouts agree");
    let mut ours = Vec::with_capacity(table.rows.len());
    for k in 0..POLICY_STEPS {
        let r0 = k * SUBSTEPS;
        if sync {
            sim.qpos_mut().copy_from_slice(table.block(r0, "qpos", NQ));
            sim.qvel_mut().copy_from_slice(table.block(r0, "qvel", NQ));
        }
        let action = table.block(r0, "action", adim).to_vec();
        control
            .policy_step_observed(&mut sim, &action, |at, sim, parts| {
                assert_eq!((at.policy_step, at.substep), (k, ours.len() - r0));
                let part = |name: &str| parts.iter().find(|p| p.name() == name);
                let desired = part("right")
                    .and_then(|p| p.controller_as::<OperationalSpaceController>())
                    .map(|osc| osc.goal_update_mode() == GoalUpdateMode::Desired);
                let base_goal = part("base")
                    .and_then(|p| p.controller_as::<MobileBaseJointVelocityController>())
                    .and_then(|b| b.goal().map(|g| g.to_vec()));
                ours.push(OurRow {
                    ctrl: sim.ctrl().to_vec(),
                    qpos: sim.qpos().to_vec(),
                    desired,
                    base_goal,
                });
            })
            .unwrap();
    }
    assert_eq!(ours.len(), table.rows.len());
    ours
}

#[derive(Debug, Default, Clone, Copy)]
struct Gaps {
    arm_abs: f64,
    arm_rel: f64,
    base_abs: f64,
    gripper_abs: f64,
    qpos_abs: f64,
}

impl Gaps {
    fn of(
        table: &GoldenTable,
        ours: &[OurRow],
        acts: &Actuators,
        rows: impl Iterator<Item = usize>,
    ) -> Gaps {
        let mut g = Gaps::default();
        let gap = |ids: &[usize], a: &[f64], b: &[f64]| {
            ids.iter().fold(0.0f64, |m, &i| m.max((a[i] - b[i]).abs()))
        };
        for r in rows {
            let theirs = table.block(r, "ctrl", NU);
            let ctrl = &ours[r].ctrl;
            let arm = gap(&acts.arm, ctrl, theirs);
            let scale = acts.arm.iter().fold(1.0f64, |m, &i| m.max(theirs[i].abs()));
            g.arm_abs = g.arm_abs.max(arm);
            g.arm_rel = g.arm_rel.max(arm / scale);
            g.base_abs = g.base_abs.max(gap(&acts.base, ctrl, theirs));
            g.gripper_abs = g.gripper_abs.max(gap(&acts.gripper, ctrl, theirs));
            let qpos = table.block(r, "qpos", NQ);
            g.qpos_abs = g
                .qpos_abs
                .max((0..NQ).fold(0.0f64, |m, i| m.max((ours[r].qpos[i] - qpos[i]).abs())));
        }
        g
    }
}

fn all_rows() -> std::ops::Range<usize> {
    0..POLICY_STEPS * SUBSTEPS
}

/// Each policy step's first substep, whose state is robosuite's.
fn synced_rows() -> impl Iterator<Item = usize> {
    (0..POLICY_STEPS).map(|k| k * SUBSTEPS)
}

/// The checks every scenario shares: the qpos we were given is the one
/// recorded (sync), the arm's goal update mode and the gripper's ctrl.
fn common_checks(name: &str, table: &GoldenTable, ours: &[OurRow], acts: &Actuators) {
    for (r, row) in ours.iter().enumerate() {
        let theirs = table.block(r, "ctrl", NU);
        for &i in &acts.gripper {
            assert_eq!(row.ctrl[i], theirs[i], "{name} row {r}: gripper ctrl {i}");
        }
        let desired = table.value(r, "desired") == 1.0;
        assert_eq!(
            row.desired,
            Some(desired),
            "{name} row {r}: goal update mode"
        );
    }
    for k in 0..POLICY_STEPS {
        let r = k * SUBSTEPS;
        assert_eq!(&ours[r].qpos[..], table.block(r, "qpos", NQ), "{name} sync");
    }
}

fn report(name: &str, what: &str, g: &Gaps) {
    eprintln!(
        "{name} ({what}): arm torque gap {:e} Nm ({:e} rel), base ctrl {:e}, gripper ctrl {:e}, qpos {:e}",
        g.arm_abs, g.arm_rel, g.base_abs, g.gripper_abs, g.qpos_abs
    );
}

/// `R(angle) * (x, y)`.
fn rotate(angle: f64, x: f64, y: f64) -> Vector2<f64> {
    Rotation2::new(angle) * Vector2::new(x, y)
}

#[test]
fn basic_panda_default_in_wheeled_robot_order_matches_robosuite() {
    let name = "panda_wheeled";
    let table = table(name);
    let ours = run("panda", &table, true);
    let (sim, _) = build("panda");
    let acts = actuators(&sim);
    common_checks(name, &table, &ours, &acts);
    let g = Gaps::of(&table, &ours, &acts, synced_rows());
    report(name, "policy substeps, robosuite's state", &g);
    assert!(g.arm_rel <= SYNCED_ARM_TOLERANCE, "{g:?}");
    let g = Gaps::of(&table, &ours, &acts, all_rows());
    report(name, "re-synced each policy step", &g);
    // The base's actuators are no part's: 0 in both, untouched.
    for (r, row) in ours.iter().enumerate() {
        for &i in &acts.base {
            assert_eq!(row.ctrl[i], 0.0, "row {r}");
            assert_eq!(table.block(r, "ctrl", NU)[i], 0.0, "row {r}");
        }
    }
    assert!(g.arm_rel <= ARM_TOLERANCE, "{g:?}");
    let free = run("panda", &table, false);
    let f = Gaps::of(&table, &free, &acts, all_rows());
    report(name, "free run", &f);
    assert!(
        f.arm_rel <= 10.0 * ARM_TOLERANCE && f.qpos_abs < 1e-6,
        "{f:?}"
    );
}

#[test]
fn hybrid_pandaomron_default_matches_robosuite_with_the_base_rotation_turned_round() {
    let name = "pandaomron_plus_theta";
    let table = table(name);
    let ours = run("pandaomron", &table, true);
    let (sim, _) = build("pandaomron");
    let acts = actuators(&sim);
    common_checks(name, &table, &ours, &acts);
    let g = Gaps::of(&table, &ours, &acts, synced_rows());
    report(name, "policy substeps, robosuite's state", &g);
    assert!(g.arm_rel <= SYNCED_ARM_TOLERANCE, "{g:?}");
    let g = Gaps::of(&table, &ours, &acts, all_rows());
    report(name, "re-synced each policy step", &g);
    assert!(g.arm_rel <= ARM_TOLERANCE, "{g:?}");
    assert!(g.base_abs <= BASE_TOLERANCE, "{g:?}");
    // The base's goal, and its yaw velocity exactly (it is not rotated).
    let yaw = acts.base[2];
    for (r, row) in ours.iter().enumerate() {
        let goal = row.base_goal.as_ref().unwrap();
        let theirs = table.block(r, "base_goal", 3);
        for i in 0..3 {
            assert!((goal[i] - theirs[i]).abs() <= BASE_TOLERANCE, "row {r}");
        }
        assert_eq!(goal[2], theirs[2], "row {r}");
        assert_eq!(row.ctrl[yaw], table.block(r, "ctrl", NU)[yaw], "row {r}");
    }
    let free = run("pandaomron", &table, false);
    let f = Gaps::of(&table, &free, &acts, all_rows());
    report(name, "free run", &f);
    assert!(
        f.arm_rel <= 10.0 * ARM_TOLERANCE && f.qpos_abs < 1e-5,
        "{f:?}"
    );
}

#[test]
fn robosuites_own_base_rotation_is_the_other_way_round() {
    let name = "pandaomron";
    let table = table(name);
    let ours = run("pandaomron", &table, true);
    let (sim, _) = build("pandaomron");
    let acts = actuators(&sim);
    common_checks(name, &table, &ours, &acts);
    let adim = table.count("action");
    let mut differ = 0.0f64;
    for k in 0..POLICY_STEPS {
        let r = k * SUBSTEPS;
        let action = table.block(r, "action", adim);
        let (x, y) = (action[6], action[7]);
        // The base starts at yaw 0: theta is the yaw joint's position.
        let theta = table.value(r, "qpos_2");
        let theirs = table.block(r, "ctrl", NU);
        let theirs = Vector2::new(theirs[acts.base[0]], theirs[acts.base[1]]);
        let ours_xy = Vector2::new(ours[r].ctrl[acts.base[0]], ours[r].ctrl[acts.base[1]]);
        // robosuite 1.5.2: R(-theta); this crate: R(+theta) (both with the
        // actuators' ctrlrange (-1, 1): ctrl = goal).
        let robosuite = rotate(-theta, x, y);
        let crate_ = rotate(theta, x, y);
        assert!(
            (theirs - robosuite).norm() <= BASE_TOLERANCE,
            "step {k}: {theirs:?} {robosuite:?}"
        );
        assert!(
            (ours_xy - crate_).norm() <= BASE_TOLERANCE,
            "step {k}: {ours_xy:?} {crate_:?}"
        );
        differ = differ.max((theirs - ours_xy).norm());
        // The yaw velocity is not rotated: the same.
        assert_eq!(
            ours[r].ctrl[acts.base[2]],
            table.block(r, "ctrl", NU)[acts.base[2]]
        );
    }
    eprintln!("{name}: base ctrl (x, y) differs by up to {differ:e} (R(-theta) vs R(+theta))");
    assert!(differ > 0.01, "the recording turns the base: {differ}");
    // Before the base moves, all agrees (policy step 0).
    let g = Gaps::of(&table, &ours, &acts, 0..SUBSTEPS);
    report(name, "policy step 0", &g);
    assert!(
        g.arm_rel <= SYNCED_ARM_TOLERANCE && g.base_abs == 0.0,
        "{g:?}"
    );
    let g = Gaps::of(&table, &ours, &acts, all_rows());
    report(name, "all steps, re-synced", &g);
}

#[test]
fn basic_panda_default_in_fixed_base_robot_order_is_ours_when_the_base_frame_is_refreshed() {
    let name = "panda";
    let table = table(name);
    let wheeled = self::table("panda_wheeled");
    let ours = run("panda", &table, true);
    let (sim, _) = build("panda");
    let acts = actuators(&sim);
    common_checks(name, &table, &ours, &acts);
    // Policy step 0: the base frame at reset is the first substep's, so the
    // two orders are the same.
    let g = Gaps::of(&table, &ours, &acts, 0..SUBSTEPS);
    report(name, "policy step 0", &g);
    assert!(g.arm_rel <= SYNCED_ARM_TOLERANCE, "{g:?}");
    // Row 25 has the same state in both recordings (the orders differ first
    // at its set_goal): robosuite's own two orders differ there by the base
    // frame refresh, and we are on WheeledRobot's side.
    let r = SUBSTEPS;
    assert_eq!(
        table.rows[r][..3 + 2 * NQ],
        wheeled.rows[r][..3 + 2 * NQ],
        "same state"
    );
    let fixed = table.block(r, "ctrl", NU);
    let wheel = wheeled.block(r, "ctrl", NU);
    let order_gap = acts
        .arm
        .iter()
        .fold(0.0f64, |m, &i| m.max((fixed[i] - wheel[i]).abs()));
    let ours_gap = acts
        .arm
        .iter()
        .fold(0.0f64, |m, &i| m.max((ours[r].ctrl[i] - wheel[i]).abs()));
    eprintln!("{name}: row {r}: FixedBase vs Wheeled order in robosuite {order_gap:e} Nm; ours vs Wheeled {ours_gap:e} Nm");
    assert!(
        ours_gap * 100.0 < order_gap,
        "{ours_gap:e} vs {order_gap:e}"
    );
    let g = Gaps::of(&table, &ours, &acts, all_rows());
    report(name, "all steps, re-synced", &g);
    // Told to follow FixedBaseRobot's order (as ControllerConfig::build
    // does on a robot without a mobile base), ours agrees with it.
    let fixed_order = run_in_order("panda", &table, true, Some(true));
    let g = Gaps::of(&table, &fixed_order, &acts, synced_rows());
    report(name, "FixedBaseRobot order, policy substeps", &g);
    assert!(g.arm_rel <= SYNCED_ARM_TOLERANCE, "{g:?}");
}

/// robosuite's recording of `scenario`, every substep.
fn table(scenario: &str) -> GoldenTable {
    let table = GoldenTable::read(&format!("robosuite_stack_{scenario}.csv"));
    assert_eq!(table.rows.len(), POLICY_STEPS * SUBSTEPS, "{scenario}");
    table
}
