//! The settings robosuite's controllers share, in one place: goal
//! interpolation, the input type, the impedance mode and `[min, max]`
//! bounds, each as robosuite's JSON spells it.

use super::ScalarOrList;
use crate::error::{Error, Result};

/// Goal interpolation: robosuite's `interpolation` setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// robosuite's `"linear"`: a [`LinearInterpolator`](super::LinearInterpolator).
    Linear,
}

/// serde `deserialize_with` for robosuite's `interpolation`: `"linear"`,
/// or `null` or `"null"` (robosuite writes both) for none.
pub(crate) fn deserialize_interpolation<'de, D: serde::Deserializer<'de>>(
    deserializer: D,
) -> std::result::Result<Option<Interpolation>, D::Error> {
    struct Visitor;
    impl<'de> serde::de::Visitor<'de> for Visitor {
        type Value = Option<Interpolation>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("\"linear\", null or \"null\"")
        }
        fn visit_none<E>(self) -> std::result::Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_unit<E>(self) -> std::result::Result<Self::Value, E> {
            Ok(None)
        }
        fn visit_some<D: serde::Deserializer<'de>>(
            self,
            d: D,
        ) -> std::result::Result<Self::Value, D::Error> {
            d.deserialize_any(self)
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<Self::Value, E> {
            match v {
                "linear" => Ok(Some(Interpolation::Linear)),
                "null" => Ok(None),
                other => Err(E::invalid_value(serde::de::Unexpected::Str(other), &self)),
            }
        }
    }
    deserializer.deserialize_option(Visitor)
}

/// What the position part of an action means: robosuite's `input_type`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum InputType {
    /// `"delta"` (the default): a scaled offset from the joint positions
    /// at the policy step's start.
    #[default]
    Delta,
    /// `"absolute"`: the goal joint positions themselves, in radians (or
    /// metres), unscaled and unclipped (faithfully); only with
    /// [`ImpedanceMode::Fixed`].
    Absolute,
}

/// robosuite's `impedance_mode` (joint position, mobile base and
/// operational space controllers): which gains are part of the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ImpedanceMode {
    /// `"fixed"`: the action is `[goal(n)]`.
    Fixed,
    /// `"variable"`: the action is `[damping_ratio(n), kp(n), goal(n)]`.
    Variable,
    /// `"variable_kp"`: the action is `[kp(n), goal(n)]`.
    VariableKp,
}

impl ImpedanceMode {
    /// How many action entries per joint: 1, 3 or 2.
    pub(crate) fn blocks(self) -> usize {
        match self {
            ImpedanceMode::Fixed => 1,
            ImpedanceMode::Variable => 3,
            ImpedanceMode::VariableKp => 2,
        }
    }

    /// What entry `entry` of an action laid out robosuite's way means:
    /// `[damping ratios], [kp], goal` blocks of `n` entries each, the
    /// goal's entries named by `goal`.
    pub(crate) fn action_label(
        self,
        n: usize,
        entry: usize,
        goal: impl Fn(usize) -> String,
    ) -> String {
        let n = n.max(1);
        let (block, i) = (entry / n, entry % n);
        match (self, block) {
            (ImpedanceMode::Variable, 0) => format!("damping ratio of {}", goal(i)),
            (ImpedanceMode::Variable, 1) | (ImpedanceMode::VariableKp, 0) => {
                format!("kp of {}", goal(i))
            }
            _ => goal(i),
        }
    }
}

/// A `[min, max]` pair of bounds, each one number or one per dimension:
/// robosuite's `velocity_limits`, `kp_limits`, `damping_ratio_limits`,
/// `qpos_limits`, `torque_limits`, `position_limits`,
/// `orientation_limits`. In JSON, `[min, max]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Lower bound(s).
    pub min: ScalarOrList,
    /// Upper bound(s).
    pub max: ScalarOrList,
}

impl Bounds {
    /// `[min, max]` with one number each.
    pub fn new(min: f64, max: f64) -> Self {
        Bounds {
            min: min.into(),
            max: max.into(),
        }
    }

    /// The bounds of `n` entries (each a `what`: `joint`, `actuator`), as
    /// robosuite's `nums2array` spreads them; a minimum above its maximum is
    /// an error naming `field`.
    pub(crate) fn resolve(
        &self,
        n: usize,
        field: &str,
        what: &str,
    ) -> Result<(Vec<f64>, Vec<f64>)> {
        let lo = self.min.to_vec(n, &format!("{field}[0]"))?;
        let hi = self.max.to_vec(n, &format!("{field}[1]"))?;
        if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
            return Err(Error::Config {
                field: field.to_owned(),
                reason: format!("minimum {} exceeds maximum {} for {what} {i}", lo[i], hi[i]),
            });
        }
        Ok((lo, hi))
    }
}

impl serde::Serialize for Bounds {
    fn serialize<S: serde::Serializer>(
        &self,
        serializer: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        serde::Serialize::serialize(&(&self.min, &self.max), serializer)
    }
}

impl<'de> serde::Deserialize<'de> for Bounds {
    fn deserialize<D: serde::Deserializer<'de>>(
        deserializer: D,
    ) -> std::result::Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Bounds;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("[min, max]")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Bounds, A::Error> {
                use serde::de::Error as _;
                let min = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(0, &self))?;
                let max = seq
                    .next_element()?
                    .ok_or_else(|| A::Error::invalid_length(1, &self))?;
                let mut len = 2;
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len > 2 {
                    return Err(A::Error::invalid_length(len, &self));
                }
                Ok(Bounds { min, max })
            }
        }
        deserializer.deserialize_seq(Visitor)
    }
}
