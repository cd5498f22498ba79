//! [`ControllerState`]: what a controller remembers between calls, as a
//! value that can be kept, serialised and put back
//! ([`Controller::save_state`](super::Controller::save_state)).

use std::collections::BTreeMap;

use crate::error::{Error, Result};

/// A controller's state, saved by
/// [`Controller::save_state`](super::Controller::save_state) and put back
/// by [`Controller::restore_state`](super::Controller::restore_state):
/// everything its next [`set_goal`](super::Controller::set_goal) and
/// [`compute`](super::Controller::compute) read that the sim does not hold
/// (goals, interpolators, PID histories, a gripper's running value).
///
/// It is opaque to the loop: the name of the controller that saved it
/// ([`Controller::name`](super::Controller::name)) and named arrays of
/// numbers, whose meaning is the controller's own (flags and counters are
/// stored as numbers too: 0 or 1, whole numbers). It implements serde's
/// `Serialize` and `Deserialize` (as `{"controller": ..., "values": {name:
/// [numbers]}}`); numbers round-trip exactly in binary formats and in JSON
/// with `serde_json`'s `float_roundtrip` feature, which this crate turns
/// on. Plain numbers rather than opaque bytes, so the file stays readable
/// and any serde format carries it; JSON cannot hold NaN or infinities,
/// which no state of this crate's controllers holds ([`get`](Self::get)
/// refuses them).
///
/// ```
/// use mjcontrol::controllers::ControllerState;
///
/// let mut state = ControllerState::new("MY_PD");
/// state.insert("goal", &[0.5, -0.25]);
/// state.insert("has_goal", &[1.0]);
/// assert_eq!(state.get("goal", 2)?, &[0.5, -0.25]);
/// assert!(state.get_flag("has_goal")?);
/// assert!(state.get("goal", 3).is_err()); // the wrong length
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerState {
    controller: String,
    values: BTreeMap<String, Vec<f64>>,
}

impl ControllerState {
    /// An empty state of the controller called `controller` (what a
    /// controller without state saves).
    pub fn new(controller: impl Into<String>) -> Self {
        ControllerState {
            controller: controller.into(),
            values: BTreeMap::new(),
        }
    }

    /// The name of the controller that saved it.
    pub fn controller(&self) -> &str {
        &self.controller
    }

    /// Whether it holds nothing (a controller without state).
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The names of the arrays it holds, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> + '_ {
        self.values.keys().map(String::as_str)
    }

    /// Stores `values` under `name` (replacing what was there).
    pub fn insert(&mut self, name: &str, values: &[f64]) {
        self.values.insert(name.to_owned(), values.to_vec());
    }

    /// Stores a flag under `name`, as 0 or 1.
    pub fn insert_flag(&mut self, name: &str, flag: bool) {
        self.insert(name, &[f64::from(u8::from(flag))]);
    }

    /// The `len` values stored under `name`. Missing, of another length,
    /// or holding a NaN or infinity: an [`Error::Snapshot`] that names the
    /// controller and the array.
    pub fn get(&self, name: &str, len: usize) -> Result<&[f64]> {
        let values = self.values.get(name).ok_or_else(|| {
            self.error(format!(
                "it has no {name:?}; it has: {}",
                self.names().collect::<Vec<_>>().join(", ")
            ))
        })?;
        if values.len() != len {
            return Err(self.error(format!(
                "{name:?} has {} values, this controller's {len}",
                values.len()
            )));
        }
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            return Err(self.error(format!("{name:?} holds {v}, not a finite number")));
        }
        Ok(values)
    }

    /// Copies the values stored under `name` into `into` (as
    /// [`get`](Self::get), with `into`'s length).
    pub fn read_into(&self, name: &str, into: &mut [f64]) -> Result<()> {
        into.copy_from_slice(self.get(name, into.len())?);
        Ok(())
    }

    /// The one value stored under `name` (as [`get`](Self::get)).
    pub fn get_scalar(&self, name: &str) -> Result<f64> {
        Ok(self.get(name, 1)?[0])
    }

    /// The flag stored under `name`: 0 or 1, anything else is an error.
    pub fn get_flag(&self, name: &str) -> Result<bool> {
        match self.get_scalar(name)? {
            0.0 => Ok(false),
            1.0 => Ok(true),
            other => Err(self.error(format!("{name:?} is {other}, not a flag (0 or 1)"))),
        }
    }

    /// The whole number stored under `name`, below `limit`.
    pub fn get_index(&self, name: &str, limit: usize) -> Result<usize> {
        let v = self.get_scalar(name)?;
        if v >= 0.0 && v.fract() == 0.0 && v < limit as f64 {
            Ok(v as usize)
        } else {
            Err(self.error(format!(
                "{name:?} is {v}, not a whole number from 0 to {}",
                limit.saturating_sub(1)
            )))
        }
    }

    /// Fails unless it was saved by a controller called `controller` and
    /// holds exactly the arrays `names` (any order): the first check of a
    /// [`restore_state`](super::Controller::restore_state).
    pub fn expect<S: AsRef<str>>(&self, controller: &str, names: &[S]) -> Result<()> {
        let names: Vec<&str> = names.iter().map(AsRef::as_ref).collect();
        if self.controller != controller {
            return Err(Error::Snapshot {
                reason: format!(
                    "the state is of a {:?} controller, not of this {controller:?} one",
                    self.controller
                ),
            });
        }
        if let Some(extra) = self.names().find(|n| !names.contains(n)) {
            return Err(self.error(match names.is_empty() {
                true => format!(
                    "it holds {extra:?}, but this controller keeps no state (one that does \
                     implements save_state and restore_state)"
                ),
                false => format!(
                    "it holds {extra:?}, which this controller does not keep; it keeps: {}",
                    names.join(", ")
                ),
            }));
        }
        if let Some(missing) = names.iter().find(|n| !self.values.contains_key(**n)) {
            return Err(self.error(format!("it has no {missing:?}")));
        }
        Ok(())
    }

    /// [`expect`](Self::expect) with the controller's name and arrays of
    /// `own`, what the restoring controller saves itself
    /// ([`save_state`](super::Controller::save_state)): a restore takes
    /// exactly what a save of the same controller gives.
    pub fn expect_like(&self, own: &ControllerState) -> Result<()> {
        let names: Vec<&str> = own.names().collect();
        self.expect(own.controller(), &names)
    }

    fn error(&self, what: String) -> Error {
        Error::Snapshot {
            reason: format!("the {:?} controller's state: {what}", self.controller),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn getters_check_names_lengths_values_and_kinds() {
        let mut state = ControllerState::new("PD");
        state.insert("goal", &[1.0, 2.0]);
        state.insert("bad", &[f64::NAN]);
        state.insert("flag", &[0.5]);
        state.insert("step", &[3.0]);
        let err = |r: Result<()>| r.unwrap_err().to_string();
        assert!(err(state.get("nope", 1).map(drop))
            .contains("no \"nope\"; it has: bad, flag, goal, step"));
        assert!(err(state.get("goal", 3).map(drop))
            .contains("\"goal\" has 2 values, this controller's 3"));
        assert!(err(state.get("bad", 1).map(drop)).contains("holds NaN"));
        assert!(err(state.get_flag("flag").map(drop)).contains("not a flag"));
        assert_eq!(state.get_index("step", 4).unwrap(), 3);
        assert!(err(state.get_index("step", 3).map(drop)).contains("from 0 to 2"));
        let mut goal = [0.0; 2];
        state.read_into("goal", &mut goal).unwrap();
        assert_eq!(goal, [1.0, 2.0]);
        let mut short = [9.0; 1];
        assert!(state.read_into("goal", &mut short).is_err());
        assert_eq!(short, [9.0]);
    }

    #[test]
    fn expect_wants_the_controller_and_exactly_its_arrays() {
        let mut state = ControllerState::new("PD");
        state.insert("goal", &[1.0]);
        assert!(state.expect("PD", &["goal"]).is_ok());
        let err = |r: Result<()>| r.unwrap_err().to_string();
        assert!(err(state.expect("OSC_POSE", &["goal"])).contains("is of a \"PD\" controller"));
        assert!(err(state.expect("PD", &["goal", "kp"])).contains("it has no \"kp\""));
        assert!(err(state.expect::<&str>("PD", &[])).contains("keeps no state"));
        assert!(err(state.expect("PD", &["kp"])).contains("it keeps: kp"));
    }
}
