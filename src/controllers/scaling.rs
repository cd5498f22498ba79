//! Action scaling (`docs/behaviour.md` section 1): robosuite's `Controller.scale_action`.

use crate::error::{Error, Result};

/// A configuration value that is either one number for every joint or a list
/// of exactly one per joint (robosuite's `nums2array` inputs).
#[derive(Debug, Clone, PartialEq)]
pub enum ScalarOrList {
    /// The same value for every joint.
    Scalar(f64),
    /// One value per joint.
    List(Vec<f64>),
}

impl From<f64> for ScalarOrList {
    fn from(v: f64) -> Self {
        ScalarOrList::Scalar(v)
    }
}

impl From<Vec<f64>> for ScalarOrList {
    fn from(v: Vec<f64>) -> Self {
        ScalarOrList::List(v)
    }
}

impl From<&[f64]> for ScalarOrList {
    fn from(v: &[f64]) -> Self {
        ScalarOrList::List(v.to_vec())
    }
}

impl ScalarOrList {
    /// The per-joint values for `n` joints (robosuite's `nums2array`). A list
    /// of another length, or a non-finite value, is an error naming `field`.
    pub fn to_vec(&self, n: usize, field: &str) -> Result<Vec<f64>> {
        let values = match self {
            ScalarOrList::Scalar(v) => vec![*v; n],
            ScalarOrList::List(list) if list.len() == n => list.clone(),
            ScalarOrList::List(list) => {
                return Err(Error::Config {
                    field: field.to_owned(),
                    reason: format!(
                        "a list of {} values was given for {n} joint{}; give one number or {n}",
                        list.len(),
                        if n == 1 { "" } else { "s" }
                    ),
                })
            }
        };
        if let Some(bad) = values.iter().find(|v| !v.is_finite()) {
            return Err(Error::Config {
                field: field.to_owned(),
                reason: format!("{bad} is not a finite number"),
            });
        }
        Ok(values)
    }
}

/// Maps actions from `[input_min, input_max]` to `[output_min, output_max]`
/// per dimension, clipping the input first: robosuite's `scale_action`,
/// `(clip(a, in_min, in_max) - in_centre) * scale + out_centre` with
/// `scale = |out_max - out_min| / |in_max - in_min|`.
///
/// FIX (empty input range): `input_max == input_min` in some dimension is
/// a configuration error (robosuite divides by zero); so is a minimum above
/// its maximum, input or output (robosuite's `abs` hides the swap).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionScaler {
    input_min: Vec<f64>,
    input_max: Vec<f64>,
    output_min: Vec<f64>,
    output_max: Vec<f64>,
}

impl ActionScaler {
    /// Builds the scaler for `n` dimensions.
    pub fn new(
        n: usize,
        input_min: &ScalarOrList,
        input_max: &ScalarOrList,
        output_min: &ScalarOrList,
        output_max: &ScalarOrList,
    ) -> Result<Self> {
        let scaler = ActionScaler {
            input_min: input_min.to_vec(n, "input_min")?,
            input_max: input_max.to_vec(n, "input_max")?,
            output_min: output_min.to_vec(n, "output_min")?,
            output_max: output_max.to_vec(n, "output_max")?,
        };
        let ranges = [
            ("input", &scaler.input_min, &scaler.input_max),
            ("output", &scaler.output_min, &scaler.output_max),
        ];
        for (what, min, max) in ranges {
            let inverted = min.iter().zip(max.iter()).enumerate();
            if let Some((i, (lo, hi))) = inverted.clone().find(|(_, (lo, hi))| lo > hi) {
                return Err(Error::Config {
                    field: format!("{what}_min"),
                    reason: format!(
                        "{what}_min {lo} exceeds {what}_max {hi} for dimension {i}; give the minimum first"
                    ),
                });
            }
        }
        let inputs = scaler.input_min.iter().zip(&scaler.input_max);
        if let Some((i, (lo, _))) = inputs.enumerate().find(|(_, (lo, hi))| lo == hi) {
            return Err(Error::Config {
                field: "input_max".to_owned(),
                reason: format!(
                    "input_max and input_min are both {lo} for dimension {i}; the input range must not be empty"
                ),
            });
        }
        Ok(scaler)
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.input_min.len()
    }

    /// The scaled action, one value per dimension, into `out`.
    pub fn scale_into(&self, action: impl Iterator<Item = f64>, out: &mut [f64]) {
        let inputs = self.input_min.iter().zip(&self.input_max);
        let outputs = self.output_min.iter().zip(&self.output_max);
        for ((o, a), ((&in_min, &in_max), (&out_min, &out_max))) in
            out.iter_mut().zip(action).zip(inputs.zip(outputs))
        {
            // robosuite's order of operations, for the same bits.
            let scale = (out_max - out_min).abs() / (in_max - in_min).abs();
            let in_centre = (in_max + in_min) / 2.0;
            let out_centre = (out_max + out_min) / 2.0;
            *o = (super::clip(a, in_min, in_max) - in_centre) * scale + out_centre;
        }
    }

    /// The input bounds (robosuite's `control_limits`).
    pub fn input_limits(&self) -> (&[f64], &[f64]) {
        (&self.input_min, &self.input_max)
    }

    /// The output bounds.
    pub fn output_limits(&self) -> (&[f64], &[f64]) {
        (&self.output_min, &self.output_max)
    }
}

// serde: how config files (`crate::config`) spell these values.

impl serde::Serialize for ScalarOrList {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            ScalarOrList::Scalar(v) => serializer.serialize_f64(*v),
            ScalarOrList::List(list) => serde::Serialize::serialize(list, serializer),
        }
    }
}

/// Reads `3` or `[1, 2, 3]`; anything else is an error that says so.
impl<'de> serde::Deserialize<'de> for ScalarOrList {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Number(f64);
        impl<'de> serde::Deserialize<'de> for Number {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                d.deserialize_any(NumberVisitor).map(Number)
            }
        }
        struct NumberVisitor;
        impl serde::de::Visitor<'_> for NumberVisitor {
            type Value = f64;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E>(self, v: f64) -> Result<f64, E> {
                Ok(v)
            }
            fn visit_i64<E>(self, v: i64) -> Result<f64, E> {
                Ok(v as f64)
            }
            fn visit_u64<E>(self, v: u64) -> Result<f64, E> {
                Ok(v as f64)
            }
        }
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = ScalarOrList;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or a list of numbers")
            }
            fn visit_f64<E>(self, v: f64) -> Result<ScalarOrList, E> {
                Ok(ScalarOrList::Scalar(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<ScalarOrList, E> {
                Ok(ScalarOrList::Scalar(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<ScalarOrList, E> {
                Ok(ScalarOrList::Scalar(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ScalarOrList, A::Error> {
                let mut list = Vec::with_capacity(seq.size_hint().unwrap_or(0));
                while let Some(Number(v)) = seq.next_element()? {
                    list.push(v);
                }
                Ok(ScalarOrList::List(list))
            }
        }
        deserializer.deserialize_any(Visitor)
    }
}
