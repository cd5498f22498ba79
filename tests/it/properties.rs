//! Property tests through `ControlLoop` on the mobile manipulator: random
//! configs, within and beyond the valid ranges, and random action
//! sequences with NaN, ±inf, ±f64::MAX and subnormals. Every call either
//! succeeds with every ctrl finite and within its ctrlrange, or fails and
//! leaves the sim and the controllers exactly as they were.

use mjcontrol::controllers::{
    Bounds, ImpedanceMode, Interpolation, JointVelocityConfig, JointVelocityController,
    MobileBaseConfig, MobileBaseJointVelocityController, ScalarOrList,
};
use mjcontrol::{ControlLoop, MjSim};
use proptest::prelude::*;

const MANIPULATOR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/mobile_manipulator.xml");

fn arm_joints() -> Vec<String> {
    (1..=7).map(|i| format!("robot0_joint{i}")).collect()
}

fn base_joints() -> Vec<String> {
    ["forward", "side", "yaw"]
        .map(|j| format!("mobilebase0_joint_mobile_{j}"))
        .to_vec()
}

/// An action row: mostly finite (ordinary or extreme), sometimes with any
/// number at all.
fn action_row() -> impl Strategy<Value = Vec<f64>> {
    let finite = prop_oneof![
        8 => -2.0..2.0f64,
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE / 4.0), // subnormal
        1 => -1e300..1e300f64,
    ];
    prop_oneof![
        3 => prop::collection::vec(finite, 16),
        1 => prop::collection::vec(any_number(), 16),
    ]
}

/// Numbers of every kind an action can hold.
fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -2.0..2.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE / 4.0), // subnormal
        1 => -1e300..1e300f64,
    ]
}

/// A kp: mostly valid, sometimes negative, huge or a list.
fn kp() -> impl Strategy<Value = ScalarOrList> {
    prop_oneof![
        4 => (0.0..50.0f64).prop_map(ScalarOrList::Scalar),
        1 => (-5.0..0.0f64).prop_map(ScalarOrList::Scalar),
        1 => Just(ScalarOrList::Scalar(1e300)),
        2 => prop::collection::vec(0.0..500.0f64, 6..=8).prop_map(ScalarOrList::List),
    ]
}

fn arm_config() -> impl Strategy<Value = JointVelocityConfig> {
    // Output range: mostly ordered, sometimes inverted (a config error).
    let output = prop_oneof![
        5 => (0.0..2.0f64, 0.01..2.0f64).prop_map(|(lo, hi)| (-lo, hi)),
        1 => (0.1..2.0f64).prop_map(|x| (x, -x)),
    ];
    // Ramp ratio: mostly valid, sometimes not positive (a config error).
    let ramp_ratio = prop_oneof![5 => 0.05..1.0f64, 1 => -0.5..=0.0f64];
    (kp(), output, any::<bool>(), any::<bool>(), ramp_ratio).prop_map(
        |(kp, (output_min, output_max), limits, linear, ramp_ratio)| JointVelocityConfig {
            kp,
            output_min: output_min.into(),
            output_max: output_max.into(),
            velocity_limits: limits.then(|| Bounds {
                min: (-0.7).into(),
                max: 0.9.into(),
            }),
            interpolation: linear.then_some(Interpolation::Linear),
            ramp_ratio,
            ..JointVelocityConfig::default()
        },
    )
}

fn base_config() -> impl Strategy<Value = MobileBaseConfig> {
    let mode = prop_oneof![
        Just(ImpedanceMode::Fixed),
        Just(ImpedanceMode::Variable),
        Just(ImpedanceMode::VariableKp)
    ];
    (mode, -10.0..400.0f64).prop_map(|(impedance_mode, kp)| MobileBaseConfig {
        impedance_mode,
        kp: kp.into(),
        naming_prefix: "mobilebase0_".into(),
        ..MobileBaseConfig::default()
    })
}

/// Everything a policy step can change, as exact text (f64's Debug
/// round-trips): the sim's state and each controller's whole state.
fn snapshot(sim: &MjSim, control: &ControlLoop) -> String {
    let parts = control.parts();
    format!(
        "{:?} {:?} {:?} {:?} {:?} {:?} {:?}",
        sim.time(),
        sim.qpos(),
        sim.qvel(),
        sim.ctrl(),
        sim.act(),
        parts[0].controller_as::<JointVelocityController>(),
        parts[1].controller_as::<MobileBaseJointVelocityController>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn every_policy_step_succeeds_within_limits_or_changes_nothing(
        arm in arm_config(),
        base in base_config(),
        steps in prop::collection::vec(action_row(), 1..12),
    ) {
        let mut sim = MjSim::from_xml_path(MANIPULATOR).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let built = JointVelocityController::new(&sim, &arm_joints(), arm)
            .and_then(|arm| Ok((arm, MobileBaseJointVelocityController::new(&sim, &base_joints(), base)?)))
            .and_then(|(arm, base)| ControlLoop::builder().part("right", arm).part("base", base).build(&sim));
        // Beyond the valid ranges: an error, and nothing to run.
        let Ok(mut control) = built else {
            return Ok(());
        };
        let limits: Vec<Option<(f64, f64)>> =
            (0..sim.model().nu()).map(|a| sim.model().actuator_ctrlrange(a).unwrap()).collect();
        for row in &steps {
            let action = &row[..control.action_dim().min(row.len())];
            let before = snapshot(&sim, &control);
            match control.policy_step(&mut sim, action) {
                Ok(()) => {
                    for (c, limit) in sim.ctrl().iter().zip(&limits) {
                        prop_assert!(c.is_finite(), "ctrl {:?}", sim.ctrl());
                        if let Some((lo, hi)) = limit {
                            prop_assert!(lo <= c && c <= hi, "ctrl {:?}", sim.ctrl());
                        }
                    }
                }
                Err(e) => {
                    prop_assert_eq!(snapshot(&sim, &control), before, "after {}", e.chain());
                }
            }
        }
    }
}
