//! robosuite's `LinearInterpolator` (`docs/behaviour.md` section 3).

use super::ControllerState;
use crate::error::{Error, Result};

/// Ramps the controller's target from the previous goal to the new one over
/// the first `total_steps` substeps of a policy step: robosuite's
/// `LinearInterpolator` (order 1, no orientation).
///
/// Faithful to robosuite, the ramp is not a straight line: each substep
/// returns `start + (goal - start) / (total_steps - step)`, always from the
/// previous goal (not from the last output), reaching the goal on substep
/// `total_steps - 1` and holding it after.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearInterpolator {
    total_steps: f64,
    step: f64,
    start: Vec<f64>,
    goal: Vec<f64>,
}

impl LinearInterpolator {
    /// `total_steps = ceil(ramp_ratio * controller_freq / policy_freq)`, in
    /// robosuite's order of operations.
    ///
    /// FIX (non-positive ramp ratio): `ramp_ratio <= 0` (and non-positive or non-finite frequencies)
    /// are errors; robosuite would divide by zero or never reach the goal.
    pub fn new(
        dim: usize,
        controller_freq: f64,
        policy_freq: f64,
        ramp_ratio: f64,
    ) -> Result<Self> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::Config {
                    field: field.to_owned(),
                    reason: format!("{v} is not a positive number"),
                })
            }
        };
        positive("ramp_ratio", ramp_ratio)?;
        positive("policy_freq", policy_freq)?;
        positive("controller frequency (1 / timestep)", controller_freq)?;
        let total_steps = (ramp_ratio * controller_freq / policy_freq).ceil();
        Ok(LinearInterpolator {
            total_steps,
            step: 0.0,
            start: vec![0.0; dim],
            goal: vec![0.0; dim],
        })
    }

    /// Number of substeps of the ramp.
    pub fn total_steps(&self) -> usize {
        self.total_steps as usize
    }

    /// The current step counter (0 right after [`set_goal`](Self::set_goal)).
    pub fn step(&self) -> usize {
        self.step as usize
    }

    /// Where the current ramp starts (the previous goal).
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// Where the current ramp ends.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.goal.len()
    }

    /// Starts a new ramp from the previous goal to `goal`.
    pub fn set_goal(&mut self, goal: &[f64]) -> Result<()> {
        if goal.len() != self.goal.len() {
            return Err(Error::WrongLength {
                what: "interpolator goal".to_owned(),
                expected: self.goal.len(),
                got: goal.len(),
            });
        }
        self.start.copy_from_slice(&self.goal);
        self.goal.copy_from_slice(goal);
        self.step = 0.0;
        Ok(())
    }

    /// The next interpolated target, written into `out` (of
    /// [`dim`](Self::dim) entries): robosuite's `get_interpolated_goal`.
    pub fn next_into(&mut self, out: &mut [f64]) {
        let remaining = self.total_steps - self.step;
        for ((o, &s), &g) in out.iter_mut().zip(&self.start).zip(&self.goal) {
            *o = s + (g - s) / remaining;
        }
        if self.step < self.total_steps - 1.0 {
            self.step += 1.0;
        }
    }

    /// Back to the state just after construction.
    pub fn reset(&mut self) {
        self.start.fill(0.0);
        self.goal.fill(0.0);
        self.step = 0.0;
    }

    /// The names of the arrays [`save`](Self::save) writes under `prefix`.
    pub(crate) fn fields(prefix: &str) -> [String; 3] {
        ["step", "start", "goal"].map(|f| format!("{prefix}.{f}"))
    }

    /// Saves the ramp (step, start, goal) into `into` under `prefix`.
    pub(crate) fn save(&self, into: &mut ControllerState, prefix: &str) {
        let [step, start, goal] = Self::fields(prefix);
        into.insert(&step, &[self.step]);
        into.insert(&start, &self.start);
        into.insert(&goal, &self.goal);
    }

    /// This interpolator with the ramp [`save`](Self::save) saved under
    /// `prefix`, checked (its dimension, a step within the ramp).
    pub(crate) fn restored(&self, from: &ControllerState, prefix: &str) -> Result<Self> {
        let [step, start, goal] = Self::fields(prefix);
        let steps = self.total_steps.max(1.0) as usize;
        Ok(LinearInterpolator {
            total_steps: self.total_steps,
            step: from.get_index(&step, steps)? as f64,
            start: from.get(&start, self.dim())?.to_vec(),
            goal: from.get(&goal, self.dim())?.to_vec(),
        })
    }
}
