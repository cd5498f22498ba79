//! [`State`]: a snapshot of the physics state, saved and restored bit for
//! bit, in this process or (through serde) in another.

use super::model::raw_slice;
use super::{MjSim, ModelDigest};
use crate::error::{Error, Result};

/// A snapshot of a sim's physics state: what the next MuJoCo step depends
/// on, so that restoring it and stepping again gives the same numbers, bit
/// for bit.
///
/// It holds `time`, `qpos`, `qvel`, `act`, `ctrl`, `qacc_warmstart` (the
/// constraint solver's warm start), `mocap_pos`, `mocap_quat`, `userdata`,
/// `qfrc_applied` and `xfrc_applied` (MuJoCo's `mjSTATE_INTEGRATION` of
/// later versions, with the applied forces). Derived quantities (poses,
/// contacts, sensors) are not saved: they are recomputed by the next step
/// or [`forward`](MjSim::forward).
///
/// **The physics only**: a controller's goals, interpolators, PID
/// histories or a gripper's running value are not in it, so a
/// [`ControlLoop`](crate::ControlLoop) stepped again after
/// [`restore_state`](MjSim::restore_state) continues from where *it* was,
/// not from where it was when the state was saved. To rerun a controlled
/// trajectory, snapshot the loop with it:
/// [`ControlLoop::snapshot`](crate::ControlLoop::snapshot) (a
/// [`LoopSnapshot`](crate::LoopSnapshot): this state and every part's
/// controller state).
///
/// A snapshot belongs to the model it was saved from, by content (its
/// [`ModelDigest`]): it restores into any sim of that model, loaded again
/// in this process or another; a snapshot of another model is an
/// [`Error::SnapshotModel`]. It implements serde's `Serialize` and
/// `Deserialize` (fields `model`, the digest as hex, `time` and one array
/// per field above): write it with any serde format and read it back to
/// restore it elsewhere (a `State` comes from [`MjSim::state`] or from a
/// deserialiser: there is no other constructor). Numbers round-trip
/// exactly in binary formats, and in JSON with `serde_json`'s
/// `float_roundtrip` feature, which this crate turns on (cargo unifies
/// features, so every `serde_json` in a build with this crate has it).
/// JSON has no NaN or infinity: a state holding one writes `null` there
/// and fails to read back.
///
/// ```
/// use mjcontrol::MjSim;
/// let mut sim = MjSim::from_xml_path(mjcontrol::asset("pendulum.xml"))?;
/// sim.reset_to_keyframe("tilted")?;
/// let start = sim.state();
/// for _ in 0..100 {
///     sim.step()?;
/// }
/// let after = sim.qpos()[0];
/// sim.restore_state(&start)?;
/// for _ in 0..100 {
///     sim.step()?;
/// }
/// assert_eq!(sim.qpos()[0].to_bits(), after.to_bits());
/// # Ok::<(), mjcontrol::Error>(())
/// ```
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// The id of the model loaded in this process it was saved from (0
    /// when read from elsewhere): restoring into that very model needs no
    /// digest comparison.
    #[serde(skip)]
    model_id: u64,
    model: ModelDigest,
    time: f64,
    qpos: Vec<f64>,
    qvel: Vec<f64>,
    act: Vec<f64>,
    ctrl: Vec<f64>,
    qacc_warmstart: Vec<f64>,
    mocap_pos: Vec<f64>,
    mocap_quat: Vec<f64>,
    userdata: Vec<f64>,
    qfrc_applied: Vec<f64>,
    xfrc_applied: Vec<f64>,
}

/// Equal when of the same model content with the same numbers (whichever
/// load or process saved them).
impl PartialEq for State {
    fn eq(&self, other: &State) -> bool {
        self.model == other.model && self.time == other.time && self.arrays() == other.arrays()
    }
}

/// How many arrays a [`State`] holds (besides the time).
const ARRAYS: usize = 10;

/// The arrays' names, in [`State`]'s order.
const NAMES: [&str; ARRAYS] = [
    "qpos",
    "qvel",
    "act",
    "ctrl",
    "qacc_warmstart",
    "mocap_pos",
    "mocap_quat",
    "userdata",
    "qfrc_applied",
    "xfrc_applied",
];

impl State {
    /// The content digest of the model it was saved from.
    pub fn model_digest(&self) -> ModelDigest {
        self.model
    }
    /// Simulation time (`data.time`).
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Joint positions (`qpos`).
    pub fn qpos(&self) -> &[f64] {
        &self.qpos
    }
    /// Joint velocities (`qvel`).
    pub fn qvel(&self) -> &[f64] {
        &self.qvel
    }
    /// Actuator activations (`act`).
    pub fn act(&self) -> &[f64] {
        &self.act
    }
    /// Controls (`ctrl`).
    pub fn ctrl(&self) -> &[f64] {
        &self.ctrl
    }

    fn arrays_mut(&mut self) -> [&mut Vec<f64>; ARRAYS] {
        [
            &mut self.qpos,
            &mut self.qvel,
            &mut self.act,
            &mut self.ctrl,
            &mut self.qacc_warmstart,
            &mut self.mocap_pos,
            &mut self.mocap_quat,
            &mut self.userdata,
            &mut self.qfrc_applied,
            &mut self.xfrc_applied,
        ]
    }

    fn arrays(&self) -> [&[f64]; ARRAYS] {
        [
            &self.qpos,
            &self.qvel,
            &self.act,
            &self.ctrl,
            &self.qacc_warmstart,
            &self.mocap_pos,
            &self.mocap_quat,
            &self.userdata,
            &self.qfrc_applied,
            &self.xfrc_applied,
        ]
    }
}

impl MjSim {
    /// The data's state arrays, in [`State`]'s order: each pointer (null
    /// when MuJoCo allocated nothing) and its length.
    fn state_fields(&self) -> [(*mut f64, usize); ARRAYS] {
        let m = &self.model;
        // SAFETY: `data` is valid for the lifetime of `self`.
        let d = unsafe { self.data.as_ref() };
        [
            (d.qpos, m.nq()),
            (d.qvel, m.nv()),
            (d.act, m.na()),
            (d.ctrl, m.nu()),
            (d.qacc_warmstart, m.nv()),
            (d.mocap_pos, m.nmocap() * 3),
            (d.mocap_quat, m.nmocap() * 4),
            (d.userdata, m.nuserdata()),
            (d.qfrc_applied, m.nv()),
            (d.xfrc_applied, m.nbody() * 6),
        ]
    }

    fn state_arrays(&self) -> [&[f64]; ARRAYS] {
        self.state_fields().map(|(ptr, len)| {
            // SAFETY: mj_makeData allocates each of these arrays with this
            // many values for the model the data was made from, and the
            // data lives as long as `self`.
            unsafe { raw_slice(ptr.cast_const(), len) }
        })
    }

    /// A snapshot of the state (it allocates; [`save_state`](Self::save_state)
    /// reuses one).
    pub fn state(&self) -> State {
        let [qpos, qvel, act, ctrl, qacc_warmstart, mocap_pos, mocap_quat, userdata, qfrc_applied, xfrc_applied] =
            self.state_arrays().map(<[f64]>::to_vec);
        State {
            model_id: self.model.id(),
            model: self.model.digest(),
            time: self.time(),
            qpos,
            qvel,
            act,
            ctrl,
            qacc_warmstart,
            mocap_pos,
            mocap_quat,
            userdata,
            qfrc_applied,
            xfrc_applied,
        }
    }

    /// Saves the state into `into`, a snapshot of this sim's model, without
    /// allocating. A snapshot of another model is an
    /// [`Error::SnapshotModel`] and is left
    /// as it was.
    pub fn save_state(&self, into: &mut State) -> Result<()> {
        self.check_state(into)?;
        into.model_id = self.model.id();
        into.time = self.time();
        for (dst, src) in into.arrays_mut().into_iter().zip(self.state_arrays()) {
            dst.copy_from_slice(src);
        }
        Ok(())
    }

    /// Restores a snapshot: the next step continues from it exactly as it
    /// did from the state it was saved from. Derived quantities (poses,
    /// contacts, sensors) stay as they were until the next step or
    /// [`forward`](Self::forward).
    ///
    /// Like [`reset`](Self::reset) it makes a [poisoned](Self::poisoned)
    /// sim usable again: a poisoned sim's data is first reset
    /// (`mj_resetData`, which also clears what the failed call left half
    /// done), then the snapshot written. A snapshot of another model is an
    /// [`Error::SnapshotModel`], one whose
    /// arrays do not have this model's lengths (read from a damaged file)
    /// an [`Error::Snapshot`]; either way nothing
    /// is written.
    pub fn restore_state(&mut self, state: &State) -> Result<()> {
        self.check_state(state)?;
        if self.poisoned.is_some() {
            self.reset()?;
        }
        // SAFETY: `data` is valid and `&mut self` makes the write exclusive.
        unsafe { self.data.as_mut().time = state.time };
        for ((dst, len), src) in self.state_fields().into_iter().zip(state.arrays()) {
            if len == 0 || dst.is_null() {
                continue;
            }
            // SAFETY: `dst` is one of the data's arrays, `len` values long,
            // and so is `src` (checked by `check_state`); the arrays are
            // distinct, the snapshot is not part of the data, and
            // `&mut self` makes the write exclusive.
            unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst, len) };
        }
        Ok(())
    }

    /// Fails unless `state` is a snapshot of this sim's model (the same
    /// load, or the same content) with arrays of this model's lengths.
    pub(crate) fn check_state(&self, state: &State) -> Result<()> {
        if state.model_id != self.model.id() {
            self.model.check_digest(&state.model, "the state")?;
        }
        let fields = self.state_fields();
        for ((name, (_, len)), values) in NAMES.iter().zip(fields).zip(state.arrays()) {
            if values.len() != len {
                return Err(Error::Snapshot {
                    reason: format!(
                        "the state's {name} has {} values, the model's {len}",
                        values.len()
                    ),
                });
            }
        }
        Ok(())
    }
}
