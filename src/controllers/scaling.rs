//! Action scaling (SPEC section 1): robosuite's `Controller.scale_action`.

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
/// per dimension, clipping the input first: robosuite's `scale_action`.
///
/// FIX: `input_max == input_min` in some dimension is a configuration error
/// (robosuite divides by zero).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionScaler {
    input_min: Vec<f64>,
    input_max: Vec<f64>,
    output_min: Vec<f64>,
    output_max: Vec<f64>,
    scale: Vec<f64>,
    input_centre: Vec<f64>,
    output_centre: Vec<f64>,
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
        let input_min = input_min.to_vec(n, "input_min")?;
        let input_max = input_max.to_vec(n, "input_max")?;
        let output_min = output_min.to_vec(n, "output_min")?;
        let output_max = output_max.to_vec(n, "output_max")?;
        for i in 0..n {
            if input_max[i] == input_min[i] {
                return Err(Error::Config {
                    field: "input_max".to_owned(),
                    reason: format!(
                        "input_max and input_min are both {} for dimension {i}; the input range must not be empty",
                        input_max[i]
                    ),
                });
            }
        }
        let scale = (0..n)
            .map(|i| (output_max[i] - output_min[i]).abs() / (input_max[i] - input_min[i]).abs())
            .collect();
        let input_centre = (0..n)
            .map(|i| (input_max[i] + input_min[i]) / 2.0)
            .collect();
        let output_centre = (0..n)
            .map(|i| (output_max[i] + output_min[i]) / 2.0)
            .collect();
        Ok(ActionScaler {
            input_min,
            input_max,
            output_min,
            output_max,
            scale,
            input_centre,
            output_centre,
        })
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    /// Dimension `i` of the scaled action:
    /// `(clip(a, in_min, in_max) - in_centre) * scale + out_centre`.
    ///
    /// # Panics
    /// When `i >= dim()`; callers index with their own validated dimension.
    pub fn scale_one(&self, i: usize, a: f64) -> f64 {
        Dimension {
            input_min: self.input_min[i],
            input_max: self.input_max[i],
            input_centre: self.input_centre[i],
            scale: self.scale[i],
            output_centre: self.output_centre[i],
        }
        .scale(a)
    }

    /// Every dimension's scaling, in order (what a loop over all of them
    /// reads, without indexing).
    pub(crate) fn dimensions(&self) -> impl Iterator<Item = Dimension> + '_ {
        let input = self.input_min.iter().zip(&self.input_max);
        let centres = self.input_centre.iter().zip(&self.output_centre);
        (input.zip(centres).zip(&self.scale)).map(
            |(((&input_min, &input_max), (&input_centre, &output_centre)), &scale)| Dimension {
                input_min,
                input_max,
                input_centre,
                scale,
                output_centre,
            },
        )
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

/// The scaling of one dimension of an [`ActionScaler`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Dimension {
    input_min: f64,
    input_max: f64,
    input_centre: f64,
    scale: f64,
    output_centre: f64,
}

impl Dimension {
    /// `(clip(a, in_min, in_max) - in_centre) * scale + out_centre`.
    #[inline]
    pub(crate) fn scale(&self, a: f64) -> f64 {
        let clipped = super::clip(a, self.input_min, self.input_max);
        (clipped - self.input_centre) * self.scale + self.output_centre
    }
}
