//! The per-gripper action formatting of robosuite's gripper models
//! (`GripperModel.format_action`, `dof`, `speed`), which robosuite's
//! `CompositeController.set_goal` applies to a gripper's slice of the
//! action before the controller sees it (`docs/behaviour.md`, section
//! "Gripper"), and which gripper a model's actuators are.

use super::clip;
use super::gripper::GripperActuators;
use crate::error::{check_values, Error, Result};

/// A gripper robosuite 1.5.2 ships (its `GRIPPER_MAPPING`), for its
/// action formatting: how many action dimensions the policy gives it
/// ([`dof`](Self::dof)), how many controls it makes of them, one per
/// actuator ([`output_len`](Self::output_len)), and the rule
/// ([`GripperFormat`]).
///
/// "Accumulating" below means: the gripper keeps `current_action` between
/// policy steps, and each step adds `speed * sign(action)` to it (numpy's
/// `sign`: 0 for ±0) and clips it to `[-1, 1]`, so a held action moves the
/// fingers `speed` of their range per policy step, and a zero holds them.
/// robosuite's `Robot.reset` sets `current_action` back to zero
/// ([`GripperFormat::reset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GripperKind {
    /// robosuite's `PandaGripper` (dof 1, speed 0.2, 2 actuators):
    /// accumulating, the two fingers in opposite directions,
    /// `current += [-1, 1] * speed * sign(a)`. -1 opens, +1 closes.
    PandaGripper,
    /// robosuite's `RethinkGripper` (dof 1, speed 0.2, 2 actuators):
    /// accumulating, `current += [1, -1] * speed * sign(a)`.
    RethinkGripper,
    /// robosuite's `Robotiq85Gripper` (dof 1, speed 0.2, 2 actuators):
    /// accumulating, both actuators alike, `current = current * [1, 1] +
    /// speed * sign(a)`.
    Robotiq85Gripper,
    /// robosuite's `Robotiq140Gripper` (dof 1, speed 0.2, 2 actuators):
    /// accumulating, `current += [1, -1] * speed * sign(a)`.
    Robotiq140Gripper,
    /// robosuite's `RobotiqThreeFingerGripper` (dof 1, speed 0.2, 4
    /// actuators): accumulates `speed * a` (the action itself, not its
    /// sign), and gives `[c, c, c, -1]`: three fingers alike, the scissor
    /// joint held at -1.
    RobotiqThreeFingerGripper,
    /// robosuite's `RobotiqThreeFingerDexterousGripper` (dof 4, speed 0.2,
    /// 4 actuators): each dimension accumulating on its own,
    /// `current += speed * sign(a)`.
    RobotiqThreeFingerDexterousGripper,
    /// robosuite's `JacoThreeFingerGripper` (dof 1, speed 0.01, 3
    /// actuators): accumulating with the opposite sign, `current -= speed *
    /// sign(a)`, given to all three fingers.
    JacoThreeFingerGripper,
    /// robosuite's `JacoThreeFingerDexterousGripper` (dof 3, speed 0.01, 3
    /// actuators): each dimension `current -= speed * sign(a)`.
    JacoThreeFingerDexterousGripper,
    /// robosuite's `BDGripper` (Spot's; dof 1, speed 0.2, 1 actuator):
    /// accumulating, `current += [1] * speed * sign(a)`.
    BDGripper,
    /// robosuite's `XArm7Gripper` (dof 1, speed 0.2, 1 actuator, on a
    /// tendon): accumulating, `current += speed * sign(a)`.
    XArm7Gripper,
    /// robosuite's `InspireLeftHand` (dof 6, speed 0.15 unused, 12
    /// actuators): no state; action `i` is copied to the joints of finger
    /// `i`, by indices `[0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4, 5]`.
    InspireLeftHand,
    /// robosuite's `InspireRightHand`: as [`InspireLeftHand`](Self::InspireLeftHand).
    InspireRightHand,
    /// robosuite's `FourierLeftHand` (dof 6, speed 0.15 unused, 11
    /// actuators): no state; indices `[0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5]`.
    FourierLeftHand,
    /// robosuite's `FourierRightHand`: as [`FourierLeftHand`](Self::FourierLeftHand).
    FourierRightHand,
    /// robosuite's `WipingGripper` (no actuators, dof 0): the action as
    /// given (empty).
    WipingGripper,
    /// robosuite's `NullGripper`, the `None` entry of `GRIPPER_MAPPING` (no
    /// actuators, dof 0): the action as given (empty).
    NullGripper,
}

/// Copies of a hand's actions, one per actuator: robosuite's indices.
const INSPIRE_INDICES: [usize; 12] = [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4, 5];
const FOURIER_INDICES: [usize; 11] = [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5];

impl GripperKind {
    /// Every gripper, in robosuite's `GRIPPER_MAPPING` order.
    pub const ALL: [GripperKind; 16] = [
        GripperKind::RethinkGripper,
        GripperKind::PandaGripper,
        GripperKind::JacoThreeFingerGripper,
        GripperKind::JacoThreeFingerDexterousGripper,
        GripperKind::WipingGripper,
        GripperKind::Robotiq85Gripper,
        GripperKind::Robotiq140Gripper,
        GripperKind::RobotiqThreeFingerGripper,
        GripperKind::RobotiqThreeFingerDexterousGripper,
        GripperKind::BDGripper,
        GripperKind::InspireLeftHand,
        GripperKind::InspireRightHand,
        GripperKind::FourierLeftHand,
        GripperKind::FourierRightHand,
        GripperKind::XArm7Gripper,
        GripperKind::NullGripper,
    ];

    /// robosuite's class name, e.g. `"PandaGripper"`.
    pub fn robosuite_name(self) -> &'static str {
        match self {
            GripperKind::PandaGripper => "PandaGripper",
            GripperKind::RethinkGripper => "RethinkGripper",
            GripperKind::Robotiq85Gripper => "Robotiq85Gripper",
            GripperKind::Robotiq140Gripper => "Robotiq140Gripper",
            GripperKind::RobotiqThreeFingerGripper => "RobotiqThreeFingerGripper",
            GripperKind::RobotiqThreeFingerDexterousGripper => "RobotiqThreeFingerDexterousGripper",
            GripperKind::JacoThreeFingerGripper => "JacoThreeFingerGripper",
            GripperKind::JacoThreeFingerDexterousGripper => "JacoThreeFingerDexterousGripper",
            GripperKind::BDGripper => "BDGripper",
            GripperKind::XArm7Gripper => "XArm7Gripper",
            GripperKind::InspireLeftHand => "InspireLeftHand",
            GripperKind::InspireRightHand => "InspireRightHand",
            GripperKind::FourierLeftHand => "FourierLeftHand",
            GripperKind::FourierRightHand => "FourierRightHand",
            GripperKind::WipingGripper => "WipingGripper",
            GripperKind::NullGripper => "NullGripper",
        }
    }

    /// The gripper whose actuators these are, told by the ends of their
    /// names (robosuite's gripper models name them): Panda's
    /// `gripper_finger_joint1/2`, Rethink's `gripper_r/l_finger_joint`,
    /// Jaco's `thumb`, `index`, `pinky`, xArm7's `fingers_actuator`, the BD
    /// gripper's `arm_f1x`, Robotiq's three-finger `finger_1`, `finger_2`,
    /// `middle_finger`, `finger_scissor`, the Fourier hands' eleven
    /// `L_*_joint_drive` / `R_*_joint_drive`, the Inspire hands' twelve
    /// `*_drive`. Robotiq's 85 and 140 grippers
    /// share `finger_1/2` and differ in the second finger's control range,
    /// which robosuite's 140 model makes negative (its `format_action`
    /// drives the two fingers in opposite directions, the 85's in the
    /// same): that range tells them apart. robosuite's two Inspire hands
    /// have the same actuator names (and format actions alike): a hand
    /// whose actuators' names contain `left` (robosuite's
    /// `gripper0_left_` prefix) is the left one. The dexterous Robotiq and
    /// Jaco grippers share their models with the plain ones and are
    /// recognised as those; name them with `gripper_type`, as any other
    /// gripper the error lists.
    pub fn recognise(actuators: &GripperActuators) -> Result<GripperKind> {
        const FOURIER: [&str; 11] = [
            "pinky_intermediate_joint_drive",
            "pinky_proximal_joint_drive",
            "ring_intermediate_joint_drive",
            "ring_proximal_joint_drive",
            "middle_intermediate_joint_drive",
            "middle_proximal_joint_drive",
            "index_intermediate_joint_drive",
            "index_proximal_joint_drive",
            "thumb_distal_joint_drive",
            "thumb_proximal_pitch_joint_drive",
            "thumb_proximal_yaw_joint_drive",
        ];
        const INSPIRE: [&str; 12] = [
            "pinky_distal_drive",
            "pinky_proximal_drive",
            "ring_distal_drive",
            "ring_proximal_drive",
            "middle_distal_drive",
            "middle_proximal_drive",
            "index_distal_drive",
            "index_proximal_drive",
            "thumb_distal_drive",
            "thumb_middle_drive",
            "thumb_proximal_2_drive",
            "thumb_proximal_1_drive",
        ];
        let names = actuators.names();
        let fourier = |side: &str| {
            names.len() == FOURIER.len()
                && (names.iter().zip(FOURIER)).all(|(n, e)| n.ends_with(&format!("{side}_{e}")))
        };
        if fourier("L") {
            return Ok(GripperKind::FourierLeftHand);
        }
        if fourier("R") {
            return Ok(GripperKind::FourierRightHand);
        }
        const SIGNATURES: [(GripperKind, &[&str]); 7] = [
            (
                GripperKind::RobotiqThreeFingerGripper,
                &["finger_1", "finger_2", "middle_finger", "finger_scissor"],
            ),
            (GripperKind::InspireRightHand, &INSPIRE),
            (
                GripperKind::PandaGripper,
                &["gripper_finger_joint1", "gripper_finger_joint2"],
            ),
            (
                GripperKind::RethinkGripper,
                &["gripper_r_finger_joint", "gripper_l_finger_joint"],
            ),
            (
                GripperKind::JacoThreeFingerGripper,
                &["thumb", "index", "pinky"],
            ),
            (GripperKind::XArm7Gripper, &["fingers_actuator"]),
            (GripperKind::BDGripper, &["arm_f1x"]),
        ];
        let matches = |ends: &[&str]| {
            names.len() == ends.len() && names.iter().zip(ends).all(|(n, e)| n.ends_with(e))
        };
        let robotiq =
            matches(&["finger_1", "finger_2"]).then(|| match actuators.ctrl_ranges().get(1) {
                Some(&(lo, hi)) if lo < 0.0 && hi <= 0.0 => GripperKind::Robotiq140Gripper,
                _ => GripperKind::Robotiq85Gripper,
            });
        SIGNATURES
            .iter()
            .find(|(_, ends)| matches(ends))
            .map(|&(kind, _)| match kind {
                GripperKind::InspireRightHand if names.iter().any(|n| n.contains("left")) => {
                    GripperKind::InspireLeftHand
                }
                kind => kind,
            })
            .or(robotiq)
            .ok_or_else(|| Error::Config {
                field: "gripper_type".to_owned(),
                reason: format!(
                    "the actuators {names:?} do not tell which gripper this is; give robosuite's \
                     class name, one of: {}",
                    GripperKind::ALL.map(GripperKind::robosuite_name).join(", ")
                ),
            })
    }

    /// Whether it is one of Robotiq's grippers (whose actuators are named
    /// alike).
    pub(crate) fn is_robotiq(self) -> bool {
        matches!(
            self,
            GripperKind::Robotiq85Gripper | GripperKind::Robotiq140Gripper
        )
    }

    /// The gripper of robosuite's class name `name`. An unknown name is an
    /// error that lists robosuite's grippers.
    pub fn from_robosuite_name(name: &str) -> Result<GripperKind> {
        GripperKind::ALL
            .into_iter()
            .find(|kind| kind.robosuite_name() == name)
            .ok_or_else(|| Error::Config {
                field: "gripper".to_owned(),
                reason: format!(
                    "unknown gripper {name:?}; robosuite's grippers are: {}",
                    GripperKind::ALL.map(GripperKind::robosuite_name).join(", ")
                ),
            })
    }

    /// The number of action dimensions the policy gives this gripper
    /// (robosuite's `dof`, by which `CompositeController` splits the
    /// action).
    pub fn dof(self) -> usize {
        match self {
            GripperKind::RobotiqThreeFingerDexterousGripper => 4,
            GripperKind::JacoThreeFingerDexterousGripper => 3,
            GripperKind::InspireLeftHand
            | GripperKind::InspireRightHand
            | GripperKind::FourierLeftHand
            | GripperKind::FourierRightHand => 6,
            GripperKind::WipingGripper | GripperKind::NullGripper => 0,
            _ => 1,
        }
    }

    /// How far one policy step moves `current_action` (robosuite's
    /// `speed`; 0 for the grippers without one, unused by the hands).
    pub fn speed(self) -> f64 {
        match self {
            GripperKind::JacoThreeFingerGripper | GripperKind::JacoThreeFingerDexterousGripper => {
                0.01
            }
            GripperKind::InspireLeftHand
            | GripperKind::InspireRightHand
            | GripperKind::FourierLeftHand
            | GripperKind::FourierRightHand => 0.15,
            GripperKind::WipingGripper | GripperKind::NullGripper => 0.0,
            _ => 0.2,
        }
    }

    /// The number of controls the formatted action has: one per actuator
    /// of robosuite's gripper model (its `actuators`).
    pub fn output_len(self) -> usize {
        match self {
            GripperKind::PandaGripper
            | GripperKind::RethinkGripper
            | GripperKind::Robotiq85Gripper
            | GripperKind::Robotiq140Gripper => 2,
            GripperKind::RobotiqThreeFingerGripper
            | GripperKind::RobotiqThreeFingerDexterousGripper => 4,
            GripperKind::JacoThreeFingerGripper | GripperKind::JacoThreeFingerDexterousGripper => 3,
            GripperKind::BDGripper | GripperKind::XArm7Gripper => 1,
            GripperKind::InspireLeftHand | GripperKind::InspireRightHand => 12,
            GripperKind::FourierLeftHand | GripperKind::FourierRightHand => 11,
            GripperKind::WipingGripper | GripperKind::NullGripper => 0,
        }
    }

    /// The length of `current_action` once formatted (robosuite starts it
    /// as `zeros(dof)`, which numpy broadcasts to this length on the first
    /// call: the same numbers); 0 for the grippers without state.
    fn state_len(self) -> usize {
        match self {
            GripperKind::PandaGripper
            | GripperKind::RethinkGripper
            | GripperKind::Robotiq85Gripper
            | GripperKind::Robotiq140Gripper => 2,
            GripperKind::InspireLeftHand
            | GripperKind::InspireRightHand
            | GripperKind::FourierLeftHand
            | GripperKind::FourierRightHand
            | GripperKind::WipingGripper
            | GripperKind::NullGripper => 0,
            other => other.dof(),
        }
    }
}

impl std::fmt::Display for GripperKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.robosuite_name())
    }
}

impl std::str::FromStr for GripperKind {
    type Err = Error;
    fn from_str(name: &str) -> Result<GripperKind> {
        GripperKind::from_robosuite_name(name)
    }
}

/// Written as robosuite's class name.
impl serde::Serialize for GripperKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.robosuite_name())
    }
}

/// Reads robosuite's class name, e.g. `"PandaGripper"`; another name is an
/// error that lists robosuite's grippers.
impl<'de> serde::Deserialize<'de> for GripperKind {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        GripperKind::from_robosuite_name(&name).map_err(serde::de::Error::custom)
    }
}

/// Fails unless `action` has `kind.dof()` finite values; the error names
/// the gripper (and allocates only then).
pub(crate) fn check_action(kind: GripperKind, action: &[f64]) -> Result<()> {
    check_values("gripper action", action, kind.dof()).map_err(|e| match e {
        Error::WrongLength { expected, got, .. } => Error::WrongLength {
            what: format!("{kind} action (GRIP)"),
            expected,
            got,
        },
        Error::NonFinite { index, value, .. } => Error::NonFinite {
            what: format!("{kind} action (GRIP)"),
            index,
            value,
        },
        other => other,
    })
}

/// numpy's `sign`: -1, 0 (for both zeros) or 1; NaN stays NaN.
fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else if x == 0.0 {
        0.0
    } else {
        x
    }
}

/// One gripper's action formatting and the state it keeps between policy
/// steps: robosuite's gripper model (`format_action` and
/// `current_action`), without its XML.
///
/// ```
/// use mjcontrol::controllers::{GripperFormat, GripperKind};
///
/// let mut panda = GripperFormat::new(GripperKind::PandaGripper);
/// assert_eq!(panda.format(&[1.0])?, &[-0.2, 0.2]); // closing, one step
/// assert_eq!(panda.format(&[0.7])?, &[-0.4, 0.4]); // only the sign counts
/// assert_eq!(panda.format(&[0.0])?, &[-0.4, 0.4]); // zero holds
/// panda.reset();
/// assert_eq!(panda.format(&[-1.0])?, &[0.2, -0.2]); // opening
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct GripperFormat {
    kind: GripperKind,
    /// robosuite's `current_action`.
    pub(crate) current: Vec<f64>,
    /// The formatted action of the last call.
    pub(crate) out: Vec<f64>,
}

impl GripperFormat {
    /// The formatting of `kind`, with `current_action` zero.
    pub fn new(kind: GripperKind) -> GripperFormat {
        GripperFormat {
            kind,
            current: vec![0.0; kind.state_len()],
            out: vec![0.0; kind.output_len()],
        }
    }

    /// The gripper (robosuite's gripper model class).
    pub fn kind(&self) -> GripperKind {
        self.kind
    }

    /// robosuite's `current_action` (empty for the grippers without
    /// state).
    pub fn current_action(&self) -> &[f64] {
        &self.current
    }

    /// The formatted action of the last [`format`](Self::format) (zeros
    /// before the first).
    pub fn formatted(&self) -> &[f64] {
        &self.out
    }

    /// `current_action = zeros(dof)`, as robosuite's `Robot.reset` does.
    pub fn reset(&mut self) {
        self.current.fill(0.0);
        self.out.fill(0.0);
    }

    /// robosuite's `format_action`: the gripper's controls, one per
    /// actuator, for one policy step's action of [`dof`](GripperKind::dof)
    /// values. A wrong length (robosuite asserts) or a NaN or infinite
    /// value is an error that changes nothing (FIX: robosuite takes the
    /// sign of an infinity and propagates NaN).
    pub fn format(&mut self, action: &[f64]) -> Result<&[f64]> {
        check_action(self.kind, action)?;
        self.format_checked(action);
        Ok(&self.out)
    }

    /// [`format`](Self::format) of an action already checked.
    pub(crate) fn format_checked(&mut self, action: &[f64]) {
        let speed = self.kind.speed();
        let (cur, out) = (&mut self.current, &mut self.out);
        // robosuite's expressions, in numpy's order of operations.
        let mut accumulate = |dir: [f64; 2], a: f64| {
            let s = sign(a);
            for (c, d) in cur.iter_mut().zip(dir) {
                *c = clip(*c + d * speed * s, -1.0, 1.0);
            }
            out.copy_from_slice(cur);
        };
        match self.kind {
            GripperKind::PandaGripper => accumulate([-1.0, 1.0], action[0]),
            GripperKind::RethinkGripper | GripperKind::Robotiq140Gripper => {
                accumulate([1.0, -1.0], action[0])
            }
            GripperKind::Robotiq85Gripper => {
                // current * [1, 1] + speed * sign(a)
                let delta = speed * sign(action[0]);
                for c in cur.iter_mut() {
                    *c = clip(*c * 1.0 + delta, -1.0, 1.0);
                }
                out.copy_from_slice(cur);
            }
            GripperKind::RobotiqThreeFingerGripper => {
                cur[0] = clip(cur[0] + speed * action[0], -1.0, 1.0);
                out[..3].fill(cur[0]);
                out[3] = -1.0;
            }
            GripperKind::RobotiqThreeFingerDexterousGripper
            | GripperKind::BDGripper
            | GripperKind::XArm7Gripper => {
                for (c, &a) in cur.iter_mut().zip(action) {
                    *c = clip(*c + speed * sign(a), -1.0, 1.0);
                }
                out.copy_from_slice(cur);
            }
            GripperKind::JacoThreeFingerGripper => {
                cur[0] = clip(cur[0] - speed * sign(action[0]), -1.0, 1.0);
                out.fill(cur[0]);
            }
            GripperKind::JacoThreeFingerDexterousGripper => {
                for (c, &a) in cur.iter_mut().zip(action) {
                    *c = clip(*c - speed * sign(a), -1.0, 1.0);
                }
                out.copy_from_slice(cur);
            }
            GripperKind::InspireLeftHand | GripperKind::InspireRightHand => {
                for (o, &i) in out.iter_mut().zip(&INSPIRE_INDICES) {
                    *o = action[i];
                }
            }
            GripperKind::FourierLeftHand | GripperKind::FourierRightHand => {
                for (o, &i) in out.iter_mut().zip(&FOURIER_INDICES) {
                    *o = action[i];
                }
            }
            GripperKind::WipingGripper | GripperKind::NullGripper => {}
        }
    }
}
