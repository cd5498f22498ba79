//! What a part drives when its config does not say: robosuite's naming
//! (`docs/behaviour.md`, "Parts found by robosuite's naming").
//!
//! robosuite prefixes every name of a robot's MJCF (`robot0_`, the base's
//! `mobilebase0_` or `leg0_`, the grippers' `gripper0_right_` and
//! `gripper0_left_`) and gives each body part the actuators whose full
//! names match, first match first: `torso`, then `mobile` (the base),
//! `head`, `leg`; the rest are the arms', the first half the right arm's
//! and the second the left's when the robot has two (its MJCF then has a
//! site `robot0_left_center`). A gripper part gets the actuators of its
//! gripper's prefix. Parts are resolved by their actuators, in the model's
//! order (robosuite's order for its own models).

use crate::error::ElementKind;
use crate::sim::MjSim;

/// The robot's own prefix (robosuite's robot `idn` 0).
pub(crate) const ROBOT_PREFIX: &str = "robot0_";
/// The prefix of robosuite's mobile bases (`mobilebase{idn}_`).
pub const ROBOSUITE_BASE_PREFIX: &str = "mobilebase0_";
/// The prefixes of the bases robosuite mounts a robot on.
const BASE_PREFIXES: [&str; 2] = [ROBOSUITE_BASE_PREFIX, "leg0_"];

/// The body part robosuite gives a robot or base actuator called `name`
/// (`ManipulatorModel.update_actuators`).
fn part_of(name: &str) -> &'static str {
    if name.contains("torso") {
        "torso"
    } else if name.contains("mobile") {
        "base"
    } else if name.contains("head") {
        "head"
    } else if name.contains("leg") {
        "legs"
    } else {
        "arms"
    }
}

/// The prefix of the gripper of arm `arm`.
pub(crate) fn gripper_prefix(arm: &str) -> String {
    format!("gripper0_{arm}_")
}

/// The site robosuite's arm controllers take as their end effector
/// (the gripper's `grip_site`).
pub(crate) fn grip_site(arm: &str) -> String {
    format!("{}grip_site", gripper_prefix(arm))
}

/// The site whose frame is an arm's "base" frame (robosuite's origin of
/// `input_ref_frame = "base"`).
pub(crate) fn arm_center_site(arm: &str) -> String {
    format!("{ROBOT_PREFIX}{arm}_center")
}

/// The names of the actuators robosuite's naming gives `part` in `sim`'s
/// model, in the model's order; empty when the model has no such part.
pub(crate) fn part_actuators(sim: &MjSim, part: &str) -> Vec<String> {
    let names = sim.model().names(ElementKind::Actuator);
    if let Some(arm) = part.strip_suffix("_gripper") {
        let prefix = gripper_prefix(arm);
        return names
            .into_iter()
            .filter(|n| n.starts_with(&prefix))
            .collect();
    }
    let robot: Vec<String> = names
        .into_iter()
        .filter(|n| n.starts_with(ROBOT_PREFIX) || BASE_PREFIXES.iter().any(|p| n.starts_with(p)))
        .collect();
    match part {
        "right" | "left" => {
            let arms: Vec<String> = robot.into_iter().filter(|n| part_of(n) == "arms").collect();
            let two_arms = sim.model().site_id(&arm_center_site("left")).is_ok();
            let split = if two_arms { arms.len() / 2 } else { arms.len() };
            match (part, two_arms) {
                ("right", _) => arms[..split].to_vec(),
                (_, true) => arms[split..].to_vec(),
                _ => Vec::new(),
            }
        }
        _ => robot.into_iter().filter(|n| part_of(n) == part).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_are_found_by_robosuites_first_matching_substring() {
        assert_eq!(part_of("mobilebase0_actuator_torso_height"), "torso");
        assert_eq!(part_of("mobilebase0_actuator_mobile_yaw"), "base");
        assert_eq!(part_of("robot0_torq_head_pitch"), "head");
        assert_eq!(part_of("leg0_fr_hx_leg"), "legs");
        assert_eq!(part_of("robot0_torq_j1"), "arms");
    }
}
