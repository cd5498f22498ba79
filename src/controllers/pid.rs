//! The velocity PID of one joint: gains, state and the command apart, in
//! the shape of ros2 control_toolbox's `Pid`, with robosuite's arithmetic.

use super::{ControllerState, RingBuffer};
use crate::error::{Error, Result};

/// How many substeps the derivative term averages over (robosuite:
/// `RingBuffer(dim, length=5)`).
pub const DERIVATIVE_WINDOW: usize = 5;

/// The gains of one joint (robosuite's `kp`, `ki`, `kd` entries).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// Proportional gain.
    pub p: f64,
    /// Integral gain (robosuite: `0.005 * kp`).
    pub i: f64,
    /// Derivative gain (robosuite: `0.001 * kp`).
    pub d: f64,
}

impl PidGains {
    /// robosuite's JointVelocityController gains for `kp`: `ki = 0.005 kp`,
    /// `kd = 0.001 kp`.
    pub fn robosuite(kp: f64) -> Self {
        PidGains {
            p: kp,
            i: 0.005 * kp,
            d: 0.001 * kp,
        }
    }
}

/// What one joint's PID remembers between substeps (robosuite's
/// `last_err`, `summed_err` and `derr_buf` entries), and the terms of the
/// last command, for inspection.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidState {
    /// The error of the last substep (`last_err`).
    pub last_error: f64,
    /// The integrated error (`summed_err`).
    pub summed_error: f64,
    /// The error's change over the last substeps (`derr_buf`).
    pub error_changes: RingBuffer<DERIVATIVE_WINDOW>,
    /// The proportional, integral and derivative terms of the last command.
    pub terms: [f64; 3],
}

/// One joint's velocity PID: `p e + i Σe + d mean(Δe over the last 5
/// substeps)`, robosuite's arithmetic in robosuite's order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    gains: PidGains,
    state: PidState,
}

impl Pid {
    /// A PID with these gains and a cleared state.
    pub fn new(gains: PidGains) -> Self {
        Pid {
            gains,
            state: PidState::default(),
        }
    }

    /// The command for `error`: the error's change goes into the
    /// derivative window, the error into the integral unless
    /// `hold_integral` (robosuite holds it while the last output was
    /// saturated), then `((p e + i Σe) + d mean(Δe))`.
    pub fn compute(&mut self, error: f64, hold_integral: bool) -> f64 {
        let state = &mut self.state;
        state.error_changes.push(error - state.last_error);
        state.last_error = error;
        if !hold_integral {
            state.summed_error += error;
        }
        let g = &self.gains;
        state.terms = [
            g.p * error,
            g.i * state.summed_error,
            g.d * state.error_changes.mean(),
        ];
        let [p, i, d] = state.terms;
        p + i + d
    }

    /// The gains (robosuite's `kp`, `ki`, `kd` entries of this joint).
    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// The state (robosuite's `last_err`, `summed_err`, `derr_buf` entries
    /// of this joint) and the terms of the last command.
    pub fn state(&self) -> &PidState {
        &self.state
    }

    /// Clears the state; the gains stay.
    pub fn reset(&mut self) {
        self.state = PidState::default();
    }
}

/// The arrays [`save_pid_states`] writes.
pub(crate) const PID_FIELDS: [&str; 6] = [
    "pid.last_error",
    "pid.summed_error",
    "pid.terms",
    "pid.window",
    "pid.window_next",
    "pid.window_len",
];

/// Saves the states of `pids` (one per joint) into `into`, under
/// [`PID_FIELDS`]: per joint its last error, integral, terms (3 each) and
/// derivative window (its slots, next slot and count).
pub(crate) fn save_pid_states(pids: &[Pid], into: &mut ControllerState) {
    let column = |f: &dyn Fn(&PidState) -> Vec<f64>| -> Vec<f64> {
        pids.iter().flat_map(|p| f(&p.state)).collect()
    };
    let values = [
        column(&|s| vec![s.last_error]),
        column(&|s| vec![s.summed_error]),
        column(&|s| s.terms.to_vec()),
        column(&|s| s.error_changes.raw().0.to_vec()),
        column(&|s| vec![s.error_changes.raw().1 as f64]),
        column(&|s| vec![s.error_changes.raw().2 as f64]),
    ];
    for (name, values) in PID_FIELDS.iter().zip(values) {
        into.insert(name, &values);
    }
}

/// The states [`save_pid_states`] saved for `n` joints, checked.
pub(crate) fn load_pid_states(n: usize, from: &ControllerState) -> Result<Vec<PidState>> {
    const W: usize = DERIVATIVE_WINDOW;
    let last = from.get(PID_FIELDS[0], n)?;
    let summed = from.get(PID_FIELDS[1], n)?;
    let terms = from.get(PID_FIELDS[2], 3 * n)?;
    let window = from.get(PID_FIELDS[3], W * n)?;
    let next = from.get(PID_FIELDS[4], n)?;
    let len = from.get(PID_FIELDS[5], n)?;
    (0..n)
        .map(|j| {
            let mut slots = [0.0; W];
            slots.copy_from_slice(&window[W * j..W * (j + 1)]);
            let whole = |v: f64| (v >= 0.0 && v.fract() == 0.0).then_some(v as usize);
            let error_changes = whole(next[j])
                .zip(whole(len[j]))
                .and_then(|(next, len)| RingBuffer::from_raw(slots, next, len))
                .ok_or_else(|| Error::Snapshot {
                    reason: format!(
                        "the PID state of joint {j}: window_next {} and window_len {} are not \
                         those of a window of {W}",
                        next[j], len[j]
                    ),
                })?;
            Ok(PidState {
                last_error: last[j],
                summed_error: summed[j],
                error_changes,
                terms: [terms[3 * j], terms[3 * j + 1], terms[3 * j + 2]],
            })
        })
        .collect()
}

impl Pid {
    /// Replaces the state (a restored snapshot's); the gains stay.
    pub(crate) fn set_state(&mut self, state: PidState) {
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_command_from_one_error() {
        let mut pid = Pid::new(PidGains {
            p: 2.0,
            i: 0.5,
            d: 10.0,
        });
        // Error 1 from rest: Δe = 1, Σe = 1.
        assert_eq!(pid.compute(1.0, false), 2.0 + 0.5 + 10.0);
        // Error 3, integral held: Δe = 2 (window mean 1.5), Σe stays 1.
        assert_eq!(pid.compute(3.0, true), 6.0 + 0.5 + 15.0);
        assert_eq!(pid.state().terms, [6.0, 0.5, 15.0]);
        assert_eq!(pid.state().summed_error, 1.0);
        pid.reset();
        assert_eq!(pid.state(), &PidState::default());
        assert_eq!(pid.gains().p, 2.0);
    }
}
