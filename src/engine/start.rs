//! Start states: where an episode or an environment begins, and the
//! reset by snapshot that puts a sim back there.

use std::sync::OnceLock;

use crate::control_loop::{ControlLoop, LoopSnapshot};
use crate::error::{Error, Result};
use crate::sim::{Keyframe, MjSim, State};

/// The state an episode (of [`episodes`](crate::episodes)) or an
/// environment (of a [`Batch`](crate::batch::Batch)) starts from.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum StartState {
    /// The model's defaults (`mj_resetData`: `qpos0`, zero velocities,
    /// controls and activations).
    #[default]
    ModelDefaults,
    /// A keyframe of the model, by name (`mj_resetDataKeyframe`).
    Keyframe(String),
    /// A keyframe of the model, by index (`mj_resetDataKeyframe`).
    KeyframeIndex(usize),
    /// A saved state of the sim ([`MjSim::state`]), of this model.
    State(State),
    /// A saved sim and loop ([`ControlLoop::snapshot`]): the sim starts at
    /// its state and the loop with its controllers' states and step count.
    Snapshot(LoopSnapshot),
}

impl StartState {
    /// The keyframe `key`, by name or index.
    pub fn keyframe<'k>(key: impl Into<Keyframe<'k>>) -> StartState {
        match key.into() {
            Keyframe::Name(name) => StartState::Keyframe(name.to_owned()),
            Keyframe::Index(index) => StartState::KeyframeIndex(index),
        }
    }

    /// Puts `sim` at this state, and `control` (a loop built on `sim`'s
    /// model) too when given: `mj_resetData`, `mj_resetDataKeyframe`
    /// (which clear all of `mjData`'s buffer, the poisoned mark and
    /// MuJoCo's warning counters) or the saved state restored; the sim's
    /// warning log cleared, the state checked ([`check_start_state`]) and
    /// `mj_forward`; then the loop reset ([`ControlLoop::reset`]), or for
    /// a snapshot given its controllers' states and step count. A sim that
    /// ran an episode before is then indistinguishable from a fresh one.
    ///
    /// Errors: an unknown keyframe ([`Error::NotFound`], listing the
    /// model's, or [`Error::IndexOutOfRange`]), a state or snapshot of
    /// another model or loop, a non-finite number in the state
    /// ([`Error::NonFiniteStart`]), a MuJoCo error.
    pub fn apply(&self, sim: &mut MjSim, control: Option<&mut ControlLoop>) -> Result<()> {
        self.put(sim)?;
        sim.clear_warnings();
        check_start_state(sim, self)?;
        sim.forward()?;
        match control {
            Some(control) => self.start_loop(sim, control, false),
            None => Ok(()),
        }
    }

    /// What the state is, as errors name it: `keyframe "home"`, `keyframe
    /// 0`, `the model's initial state`, `the saved state` or `the
    /// snapshot`.
    pub fn describe(&self) -> String {
        match self {
            StartState::ModelDefaults => "the model's initial state".to_owned(),
            StartState::Keyframe(key) => format!("keyframe {key:?}"),
            StartState::KeyframeIndex(index) => format!("keyframe {index}"),
            StartState::State(_) => "the saved state".to_owned(),
            StartState::Snapshot(_) => "the snapshot".to_owned(),
        }
    }

    /// The sim's part: the reset, the keyframe or the restore.
    fn put(&self, sim: &mut MjSim) -> Result<()> {
        match self {
            StartState::ModelDefaults => sim.reset(),
            StartState::Keyframe(key) => sim.reset_to_keyframe(key.as_str()),
            StartState::KeyframeIndex(index) => sim.reset_to_keyframe(*index),
            StartState::State(state) => sim.restore_state(state),
            StartState::Snapshot(snapshot) => sim.restore_state(snapshot.state()),
        }
    }

    /// The loop's part, on a sim at this state: a reset (none for a loop
    /// just built, `fresh`), then a snapshot's controllers.
    fn start_loop(&self, sim: &MjSim, control: &mut ControlLoop, fresh: bool) -> Result<()> {
        if !fresh {
            control.reset(sim)?;
        }
        match self {
            StartState::Snapshot(snapshot) => control.restore_controllers(snapshot),
            _ => Ok(()),
        }
    }
}

/// Fails if `sim`'s `qpos`, `qvel`, `act` or `ctrl` holds a number that is
/// not finite, naming the first ([`Error::NonFiniteStart`]; for `ctrl`
/// also the actuator and its `ctrlrange`). A keyframe may say `inf`, and
/// MuJoCo takes it; a controller never overwrites the ctrl of an actuator
/// it does not drive, so the run would carry it.
pub fn check_start_state(sim: &MjSim, start: &StartState) -> Result<()> {
    for (field, values) in [
        ("qpos", sim.qpos()),
        ("qvel", sim.qvel()),
        ("act", sim.act()),
        ("ctrl", sim.ctrl()),
    ] {
        let Some(index) = values.iter().position(|v| !v.is_finite()) else {
            continue;
        };
        let mut detail = String::new();
        if field == "ctrl" {
            detail = format!(" (actuator {:?}", sim.model().actuator_name(index)?);
            if let Some((lo, hi)) = sim.model().actuator_ctrlrange(index)? {
                detail.push_str(&format!(", ctrlrange [{lo}, {hi}]"));
            }
            detail.push(')');
        }
        return Err(Error::NonFiniteStart {
            from: start.describe(),
            field,
            index,
            detail,
            value: values[index],
        });
    }
    Ok(())
}

/// A start state and the reset by snapshot that returns to it, shared by
/// the threads of a pool: the first [`reset`](Self::reset) puts the sim
/// there as [`StartState::apply`] does and keeps the [`State`] it made
/// (when: [`Keep`]); every later one restores that state (`time`, `qpos`,
/// `qvel`, `act`, `ctrl`, warm start, mocap poses, `userdata`, applied
/// forces; a poisoned sim is `mj_resetData`-ed first): the same state, bit
/// for bit, without clearing all of `mjData`'s buffer as `mj_resetData`
/// does (most of a robosuite scene's 291 MB go to constraint and contact
/// space that every step writes before it reads). It allocates nothing
/// after the first.
#[derive(Debug)]
pub(crate) struct Start {
    state: StartState,
    keep: Keep,
    made: OnceLock<State>,
}

/// When the first reset keeps the state the later ones restore. They
/// differ in the warm start (`qacc_warmstart`), which `mj_forward` sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Keep {
    /// As the start state is put, before the caller's `init` and
    /// `mj_forward`: every reset is then the first one again, bit for bit
    /// (a batch's resets, whose `init` may change the state each time).
    BeforeInit,
    /// After `mj_forward`, its warm start included (the episode pool's,
    /// whose traces have always started so).
    AfterForward,
}

impl Start {
    pub(crate) fn new(state: StartState, keep: Keep) -> Start {
        Start {
            state,
            keep,
            made: OnceLock::new(),
        }
    }

    /// Puts `sim` at the start state: the reset or the restore of the
    /// first one's state, the warning log cleared, `init(sim)` (the
    /// caller's own setup), then `mj_forward`.
    pub(crate) fn reset(
        &self,
        sim: &mut MjSim,
        init: impl FnOnce(&mut MjSim) -> Result<()>,
    ) -> Result<()> {
        let first = match self.made.get() {
            Some(state) => {
                sim.restore_state(state)?;
                false
            }
            None => {
                self.state.put(sim)?;
                check_start_state(sim, &self.state)?;
                true
            }
        };
        // Another thread may keep it meanwhile: the same state.
        if first && self.keep == Keep::BeforeInit {
            let _ = self.made.set(sim.state());
        }
        sim.clear_warnings();
        init(sim)?;
        sim.forward()?;
        if first && self.keep == Keep::AfterForward {
            let _ = self.made.set(sim.state());
        }
        Ok(())
    }

    /// Puts `control`, on a sim just [`reset`](Self::reset), at the start:
    /// a loop just built (`fresh`) as it is, another reset; a snapshot's
    /// controllers then restored.
    pub(crate) fn reset_loop(
        &self,
        sim: &MjSim,
        control: &mut ControlLoop,
        fresh: bool,
    ) -> Result<()> {
        self.state.start_loop(sim, control, fresh)
    }
}
