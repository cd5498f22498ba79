//! examples/custom_controller.rs: a user's controller driving one part of
//! the loop while robosuite's JointVelocityController drives another.

#[path = "../../examples/custom_controller.rs"]
mod example;

#[test]
fn a_users_posture_hold_beside_robosuites_arm_controller() {
    let outcome = example::run().unwrap();
    // The PD holds the wrist while the arm beneath it swings.
    assert!(
        outcome.worst_hold_error < 0.02,
        "wrist drifted {} rad",
        outcome.worst_hold_error
    );
    // The arm tracks its velocity goals (the scaled actions: 0.5 * action).
    let goals = [0.2, -0.15, 0.1, 0.25];
    assert_eq!(outcome.arm_velocity.len(), 4);
    for ((mean, goal), expected) in outcome.arm_velocity.iter().zip(goals) {
        assert_eq!(*goal, expected);
        assert!((mean - goal).abs() < 0.02, "mean {mean} vs goal {goal}");
    }
}
