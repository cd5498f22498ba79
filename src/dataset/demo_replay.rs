//! A demo replayed from its first recorded state, and how far it drifts
//! from the states robosuite recorded.

use std::sync::Arc;

use super::robosuite_demo::Demo;
use crate::adapt::{adapt_str, Change};
use crate::config::ControllerConfig;
use crate::error::{Error, Result};
use crate::replay::{run_into, TraceRunError, TracedRun};
use crate::sim::arena::with_last_size;
use crate::sim::{Arena, ArenaSize, MjModel, MjSim, ModelCache};
use crate::sink::{Output, PolicyStepRecord, Sink};

/// The default [`DemoReplayOptions::tolerance`]: 1e-3 (metres or radians
/// of a joint position: a millimetre or a milliradian). Measured on the
/// demo file of the tests (robosuite 1.5.2 on MuJoCo 3.3.7, a
/// contact-free scene with joint limits and friction loss), MuJoCo
/// 2.2.2's replay differs from the recorded states by about 1e-6 in the
/// first steps, growing to 1e-4 over 30 steps: another build's physics.
/// A replay past 1e-3 is going somewhere else (another control rate,
/// another controller), or drifting as long replays through contacts do.
pub const DEFAULT_TOLERANCE: f64 = 1e-3;

/// How [`replay_demo`] runs a demo.
#[derive(Clone, Copy)]
pub struct DemoReplayOptions<'a> {
    /// The joint-position difference (largest over `qpos`, in the model's
    /// units: metres, radians, quaternion components) that
    /// [`Drift::first_over`] reports the first recorded state beyond.
    pub tolerance: f64,
    /// Policy steps per second (`None`: the config parts' `policy_freq`,
    /// robosuite's default 20, which its collection script uses).
    pub control_freq: Option<f64>,
    /// Accept steps in which MuJoCo dropped contacts or constraints
    /// ([`MjSim::set_allow_dropped_contacts`]).
    pub allow_dropped_contacts: bool,
    /// Where the controllers are reset before the first recorded state is
    /// set (see [`ControllerReset`]).
    pub reset: ControllerReset<'a>,
    /// Asked before every policy step, as
    /// [`TraceOptions::stop`](crate::replay::TraceOptions::stop).
    pub stop: Option<&'a dyn Fn() -> bool>,
    /// The sim's arena ([`Demo::load_model`]): the model file's own
    /// (robosuite's scenes ask for `njmax = nconmax = 5000`, a 291 MB
    /// buffer each sim of MuJoCo 2.2.2 clears when it is made), or sizes. [`Arena::Fit`] needs a demo replayed first on
    /// the model's own: give the others `Arena::Size` of
    /// [`ArenaSize::fitted`]`(run.arena_used, run.arena)` of that
    /// [`DemoRun`].
    pub arena: Arena,
    /// The compiled-model cache the demos' models are loaded through
    /// ([`ModelCache::load_str`]: each `model_file` compiled once, however
    /// often replayed), or none.
    pub cache: Option<&'a ModelCache>,
}

/// Where [`replay_demo`] builds the controllers, before it sets the first
/// recorded state.
///
/// robosuite's playback (and `DataCollectionWrapper` when it recorded)
/// resets the env from the model (`reset_from_xml_string`, a
/// deterministic reset: the robot's arm at its `init_qpos`, the
/// controllers reset there) and then sets the first recorded state, which
/// is the state of a reset with initialization noise. What a controller
/// keeps from its reset (the OSC's nullspace posture, `initial_joint`) is
/// the `init_qpos`, not the first state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum ControllerReset<'a> {
    /// At the arm's joint positions robosuite resets the robot to
    /// ([`robosuite_init_qpos`](super::robosuite_init_qpos) of
    /// `env_info["robots"][0]`): set on the joints named `robot0_*`, in the
    /// model's order, the rest of the first state kept. A robot the table
    /// does not have, or a model whose `robot0_` joints do not match,
    /// falls back to [`FirstState`](Self::FirstState), and
    /// [`DemoRun::reset`] says so.
    #[default]
    RobotInitQpos,
    /// These joint positions (the `robot0_` joints, as above).
    Qpos(&'a [f64]),
    /// At the first recorded state (right for a recording whose reset
    /// state is its first state).
    FirstState,
}

impl Default for DemoReplayOptions<'_> {
    fn default() -> Self {
        DemoReplayOptions {
            tolerance: DEFAULT_TOLERANCE,
            control_freq: None,
            allow_dropped_contacts: false,
            reset: ControllerReset::RobotInitQpos,
            stop: None,
            arena: Arena::Model,
            cache: None,
        }
    }
}

impl std::fmt::Debug for DemoReplayOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DemoReplayOptions")
            .field("tolerance", &self.tolerance)
            .field("control_freq", &self.control_freq)
            .field("allow_dropped_contacts", &self.allow_dropped_contacts)
            .field("reset", &self.reset)
            .field("stop", &self.stop.map(|_| "Fn() -> bool"))
            .field("arena", &self.arena)
            .field("cache", &self.cache)
            .finish()
    }
}

/// A demo's scene compiled for MuJoCo 2.2.2 ([`Demo::load_model`]).
#[derive(Debug)]
pub struct DemoModel {
    /// The compiled model.
    pub model: Arc<MjModel>,
    /// What [`adapt_str`] changed in `model_file` for MuJoCo 2.2.2
    /// (empty: none was needed).
    pub changes: Vec<Change>,
}

impl Demo {
    /// Compiles `model_file`, adapted in memory for MuJoCo 2.2.2 by
    /// [`adapt_str`] (a MuJoCo 3 `mj_saveLastXML` carries attributes 2.2.2
    /// does not read; [`DemoModel::changes`] says what changed). Its file
    /// references (meshes, textures) are the recording machine's paths.
    ///
    /// `arena`: the model's own ([`Arena::Model`]), or sizes, written
    /// into the text before it compiles (a last `<size>`, which overrides
    /// the file's), so that the compiler's own data is that small too;
    /// sizes not given stay the file's (where the file gives no `nstack`,
    /// MuJoCo sizes the stack from the others, as it does the file's).
    /// Through `cache` when given ([`ModelCache::load_str`]).
    ///
    /// Errors ([`Error::InDemo`]): what the adapter cannot rewrite, what
    /// MuJoCo refuses (a mesh not at its recorded path), [`Arena::Fit`]
    /// (it needs a warm-up: see [`DemoReplayOptions::arena`]).
    pub fn load_model(&self, arena: Arena, cache: Option<&ModelCache>) -> Result<DemoModel> {
        let in_demo = |e: Error| Error::InDemo {
            demo: self.name().to_owned(),
            source: Box::new(e),
        };
        let adapted = adapt_str(self.model_file()).map_err(in_demo)?;
        let xml = with_arena(&adapted.xml, arena).map_err(in_demo)?;
        let model = match cache {
            Some(cache) => cache.load_str(&xml).map(|(model, _)| model),
            None => MjModel::from_xml_str(&xml),
        }
        .map_err(in_demo)?;
        Ok(DemoModel {
            model: Arc::new(model),
            changes: adapted.changes,
        })
    }

    /// A sim of `model` at recorded state `step` (robosuite's
    /// `sim.set_state_from_flattened(states[step])`, then `sim.forward()`).
    ///
    /// Errors: states that do not fit the model, a step past the end.
    pub fn sim_at(&self, model: &Arc<MjModel>, step: usize) -> Result<MjSim> {
        let state = self.state(step, model)?;
        let mut sim = MjSim::new(Arc::clone(model))?;
        sim.set_time(state.time)?;
        sim.qpos_mut().copy_from_slice(state.qpos);
        sim.qvel_mut().copy_from_slice(state.qvel);
        if !state.act.is_empty() {
            sim.act_mut().copy_from_slice(state.act);
        }
        sim.forward()?;
        Ok(sim)
    }
}

/// How far a replay drifted from the recorded states: each recorded state
/// after the first (state `k`, recorded before action `k`, is compared
/// with the replay after its first `k` actions).
#[derive(Debug, Clone, PartialEq)]
pub struct Drift {
    /// The tolerance [`first_over`](Self::first_over) is judged by.
    pub tolerance: f64,
    /// `max |qpos - recorded qpos|` at each recorded state, from state 0
    /// (the start, 0 by construction) to the last compared.
    pub qpos_by_state: Vec<f64>,
    /// The largest of `qpos_by_state`.
    pub max_qpos: f64,
    /// Where it was: the state and the `qpos` entry.
    pub max_qpos_at: (usize, usize),
    /// The largest `|qvel - recorded qvel|`.
    pub max_qvel: f64,
    /// The largest `|time - recorded time|`: more than rounding when the
    /// control rate is not the recording's.
    pub max_time: f64,
    /// The first state whose `qpos` differs by more than
    /// [`tolerance`](Self::tolerance), if one does.
    pub first_over: Option<usize>,
}

impl Drift {
    /// The recorded states compared (the start included).
    pub fn states(&self) -> usize {
        self.qpos_by_state.len()
    }
}

/// The [`Sink`] that measures [`Drift`]: after each policy step, the
/// sim's time, `qpos` and `qvel` against the state the demo recorded
/// there. robosuite's counterpart is the check in
/// `playback_demonstrations_from_hdf5.py --use-actions`, which warns at
/// every step whose flattened state is not equal to the recorded one,
/// with the norm of the difference; here the largest `qpos` difference is
/// kept, with where it was, and the first state past a tolerance.
#[derive(Debug)]
pub struct DriftCheck<'d> {
    demo: &'d Demo,
    nq: usize,
    drift: Drift,
}

impl<'d> DriftCheck<'d> {
    /// A check of a replay of `demo` on `model` (the demo's, which fixes
    /// how a state row splits), judged by `tolerance`.
    ///
    /// Errors: states that do not fit the model.
    pub fn new(demo: &'d Demo, model: &MjModel, tolerance: f64) -> Result<DriftCheck<'d>> {
        demo.state(0, model)?;
        Ok(DriftCheck {
            demo,
            nq: model.nq(),
            drift: Drift {
                tolerance,
                qpos_by_state: vec![0.0],
                max_qpos: 0.0,
                max_qpos_at: (0, 0),
                max_qvel: 0.0,
                max_time: 0.0,
                first_over: None,
            },
        })
    }

    /// What was measured so far.
    pub fn drift(&self) -> &Drift {
        &self.drift
    }

    /// The measurement.
    pub fn into_drift(self) -> Drift {
        self.drift
    }
}

impl Sink for DriftCheck<'_> {
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        let state = step.policy_step + 1;
        // The state after the last action is not recorded (robosuite drops it).
        let Some(row) = self.demo.state_row(state) else {
            return Ok(());
        };
        let nq = self.nq;
        let sim = step.sim;
        let largest = |now: &[f64], recorded: &[f64]| {
            now.iter()
                .zip(recorded)
                .map(|(a, b)| (a - b).abs())
                .enumerate()
                .fold(
                    (0, 0.0),
                    |best, (i, d)| if d > best.1 { (i, d) } else { best },
                )
        };
        let (index, qpos) = largest(sim.qpos(), &row[1..1 + nq]);
        let (_, qvel) = largest(sim.qvel(), &row[1 + nq..]);
        let d = &mut self.drift;
        d.qpos_by_state.push(qpos);
        if qpos > d.max_qpos {
            d.max_qpos = qpos;
            d.max_qpos_at = (state, index);
        }
        d.max_qvel = d.max_qvel.max(qvel);
        d.max_time = d.max_time.max((sim.time() - row[0]).abs());
        if d.first_over.is_none() && qpos > d.tolerance {
            d.first_over = Some(state);
        }
        Ok(())
    }
}

/// A demo that [`replay_demo`] ran to its end.
#[derive(Debug)]
pub struct DemoRun {
    /// The output put in place, and what ran.
    pub run: TracedRun,
    /// How far the replay drifted from the recorded states.
    pub drift: Drift,
    /// What adapting `model_file` for MuJoCo 2.2.2 changed (empty: none).
    pub changes: Vec<Change>,
    /// Physics substeps per policy step.
    pub substeps: usize,
    /// The config's parts the model does not have (skipped, as robosuite
    /// skips them).
    pub skipped_parts: Vec<String>,
    /// Where the controllers were reset, in words: `at Panda's init_qpos
    /// on robot0_joint1..robot0_joint7`, or why at the first state.
    pub reset: String,
    /// The arena the replay had ([`DemoReplayOptions::arena`]; with
    /// [`Arena::Model`], the model file's own).
    pub arena: ArenaSize,
    /// The most of the arena the replay used ([`MjSim::arena_used`]),
    /// what [`ArenaSize::fitted`] fits the next demos' arena to.
    pub arena_used: ArenaSize,
}

/// Replays `demo` as robosuite's `playback_demonstrations_from_hdf5.py
/// --use-actions` does: its own `model_file` (adapted in memory,
/// [`Demo::load_model`]), from its first recorded state (time, `qpos`,
/// `qvel`), through the loop `config` builds (the file's
/// [`controller_config`](super::DemoFile::controller_config)) reset where
/// robosuite resets it (`robot`'s init_qpos by default, the file's
/// [`robots`](super::DemoFile::robots)`[0]`; see [`ControllerReset`]), one policy
/// step per recorded action, every substep into `output` (a
/// [`TraceFile`](crate::sink::TraceFile), say), measuring the [`Drift`]
/// from the recorded states beside it.
///
/// The recorded states come from the recording's MuJoCo (robosuite 1.5:
/// MuJoCo 3.x), the replay's from 2.2.2: the same controls give states
/// that differ in the last digits and grow apart step by step, faster
/// through contacts. The drift says how far; it is not an error.
///
/// Errors: the model, start state or loop could not be made
/// ([`TraceRunError::Trace`], nothing written); a failed or stopped run
/// keeps its rows in the output's `.partial`, as [`run_into`].
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
pub fn replay_demo<O: Output>(
    demo: &Demo,
    robot: Option<&str>,
    config: &ControllerConfig,
    output: O,
    options: DemoReplayOptions,
) -> std::result::Result<DemoRun, TraceRunError> {
    let setup = || -> Result<_> {
        let model = demo.load_model(options.arena, options.cache)?;
        let mut sim = demo.sim_at(&model.model, 0)?;
        sim.set_allow_dropped_contacts(options.allow_dropped_contacts);
        let (pose, reset) = reset_pose(&sim, robot, options.reset)?;
        let start = sim.state();
        for &(addr, value) in &pose {
            sim.qpos_mut()[addr] = value;
        }
        sim.forward()?;
        let control = config.build_loop(&sim, options.control_freq)?;
        sim.restore_state(&start)?;
        sim.forward()?;
        let skipped = config.absent_parts(&sim).into_iter().map(str::to_owned);
        let skipped = skipped.collect();
        let check = DriftCheck::new(demo, sim.model(), options.tolerance)?;
        Ok((model.changes, sim, control, skipped, check, reset))
    };
    let (changes, mut sim, mut control, skipped_parts, mut check, reset) =
        setup().map_err(TraceRunError::Trace)?;
    let substeps = control.substeps();
    let run = run_into(
        &mut sim,
        &mut control,
        demo.actions(),
        (output, &mut check),
        options.stop,
    )?;
    Ok(DemoRun {
        run,
        drift: check.into_drift(),
        changes,
        substeps,
        skipped_parts,
        reset,
        arena: sim.model().arena(),
        arena_used: sim.arena_used(),
    })
}

/// `xml` with the sizes `arena` gives in a last `<size>` element (MuJoCo
/// reads every `<size>`, the later overriding the earlier), before its
/// compiler makes data of the file's sizes; unchanged for
/// [`Arena::Model`]. Demos (robosuite's `mj_saveLastXML` output) end with
/// `</mujoco>`.
fn with_arena(xml: &str, arena: Arena) -> Result<std::borrow::Cow<'_, str>> {
    let (njmax, nconmax, nstack) = match arena {
        Arena::Model => return Ok(xml.into()),
        Arena::Size {
            njmax,
            nconmax,
            nstack,
        } => (njmax, nconmax, nstack),
        Arena::Fit => {
            return Err(Error::Arena {
                reason: "fit needs a demo replayed first with the model's own arena: give the \
                         others the sizes ArenaSize::fitted gives from its DemoRun"
                    .to_owned(),
            })
        }
    };
    match with_last_size(xml, njmax, nconmax, nstack) {
        Some(sized) => Ok(sized.into()),
        None => Err(Error::Arena {
            reason: "the model_file does not end with </mujoco>, so the sizes cannot be added"
                .to_owned(),
        }),
    }
}

/// The `(qpos address, value)`s of the controllers' reset pose, and what
/// it is in words.
fn reset_pose(
    sim: &MjSim,
    robot: Option<&str>,
    reset: ControllerReset,
) -> Result<(Vec<(usize, f64)>, String)> {
    let (qpos, what) = match (reset, robot) {
        (ControllerReset::FirstState, _) => {
            return Ok((Vec::new(), "at the first recorded state".to_owned()))
        }
        (ControllerReset::Qpos(qpos), _) => (qpos, "the given joint positions".to_owned()),
        (ControllerReset::RobotInitQpos, Some(robot)) => match super::robosuite_init_qpos(robot) {
            Some(qpos) => (qpos, format!("{robot}'s init_qpos")),
            None => {
                let why = format!(
                    "at the first recorded state (robosuite's init_qpos of {robot:?} is not \
                     known here; known: Panda, Sawyer, IIWA, Jaco, Kinova3, UR5e)"
                );
                return Ok((Vec::new(), why));
            }
        },
        (ControllerReset::RobotInitQpos, None) => {
            let why = "at the first recorded state (env_info names no robot)".to_owned();
            return Ok((Vec::new(), why));
        }
    };
    let model = sim.model();
    let mut joints = Vec::new();
    for id in 0..model.njnt() {
        let name = model.joint_name(id)?;
        if name.starts_with("robot0_") && model.joint_type(id)?.nv() == 1 {
            joints.push((name, model.joint_qpos_addr(id)?));
        }
    }
    if joints.len() != qpos.len() {
        let why = format!(
            "at the first recorded state ({what} has {} values; the model has {} robot0_ \
             hinge or slide joints)",
            qpos.len(),
            joints.len()
        );
        return Ok((Vec::new(), why));
    }
    let said = match (joints.first(), joints.last()) {
        (Some(first), Some(last)) => format!("at {what} on {}..{}", first.0, last.0),
        _ => format!("at {what}"),
    };
    let pose = joints.iter().zip(qpos).map(|(j, &v)| (j.1, v)).collect();
    Ok((pose, said))
}
