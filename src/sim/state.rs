//! [`State`]: a snapshot of everything a step depends on, saved and
//! restored bit for bit.

use super::model::raw_slice;
use super::MjSim;
use crate::error::Result;

/// A snapshot of a sim's state: what the next step depends on, so that
/// restoring it and stepping again gives the same numbers, bit for bit.
///
/// It holds `time`, `qpos`, `qvel`, `act`, `ctrl`, `qacc_warmstart` (the
/// constraint solver's warm start), `mocap_pos`, `mocap_quat`, `userdata`,
/// `qfrc_applied` and `xfrc_applied` (MuJoCo's `mjSTATE_INTEGRATION` of
/// later versions, with the applied forces). Derived quantities (poses,
/// contacts, sensors) are not saved: they are recomputed by the next step
/// or [`forward`](MjSim::forward).
///
/// A snapshot belongs to the model it was saved from (by its
/// [`id`](super::MjModel::id)): restoring it into a sim of another model
/// is an [`Error::ModelMismatch`](crate::Error::ModelMismatch).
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
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    model_id: u64,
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

/// How many arrays a [`State`] holds (besides the time).
const ARRAYS: usize = 10;

impl State {
    /// The id of the model it was saved from.
    pub fn model_id(&self) -> u64 {
        self.model_id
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
    /// [`Error::ModelMismatch`](crate::Error::ModelMismatch) and is left
    /// as it was.
    pub fn save_state(&self, into: &mut State) -> Result<()> {
        self.model.check_id(into.model_id)?;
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
    /// [`Error::ModelMismatch`](crate::Error::ModelMismatch) and nothing
    /// is written.
    pub fn restore_state(&mut self, state: &State) -> Result<()> {
        self.model.check_id(state.model_id)?;
        if self.poisoned.is_some() {
            self.reset()?;
        }
        // SAFETY: `data` is valid and `&mut self` makes the write exclusive.
        unsafe { self.data.as_mut().time = state.time };
        for ((dst, len), src) in self.state_fields().into_iter().zip(state.arrays()) {
            if len == 0 || dst.is_null() {
                continue;
            }
            debug_assert_eq!(len, src.len());
            // SAFETY: `dst` is one of the data's arrays, `len` values long,
            // and so is `src` (a snapshot of the same model, checked above,
            // made only by `state`); the arrays are distinct, the snapshot
            // is not part of the data, and `&mut self` makes the write
            // exclusive.
            unsafe { std::ptr::copy_nonoverlapping(src.as_ptr(), dst, len) };
        }
        Ok(())
    }
}
