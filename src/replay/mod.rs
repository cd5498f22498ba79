//! Replaying actions through a [`ControlLoop`], one [`SubstepRecord`] per
//! physics substep, streamed to a consumer.
//!
//! robosuite's counterpart is `playback_demonstrations_from_hdf5.py
//! --use-actions`: `env.step(action)` for each recorded action. Here an
//! observer also sees every physics substep inside the step (robosuite's
//! `sim.step()` calls inside `MujocoEnv.step`), with the goals and the
//! targets of the controllers ([`Controller::targets`]).
//!
//! [`Controller::targets`]: crate::controllers::Controller::targets
//!
//! Nothing is collected: each record borrows the simulator's state and the
//! loop's parts for the length of one call to the consumer, a
//! [`Sink`], so a run of any length takes the same
//! memory, and no substep allocates. The CSV trace
//! ([`TraceFile`](crate::sink::TraceFile)) is one such sink; [`run_traced`]
//! runs a replay into a trace file, [`run_into`] into any
//! [`Output`](crate::sink::Output).
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::replay::replay;
//! use mjcontrol::MjSim;
//!
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! let mut control = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?.build_loop(&sim, None)?;
//! let actions = vec![vec![0.2, 0.0, 0.0, -0.4, 0.0, 0.0, 0.0]; 4];
//! let mut squared_error = 0.0;
//! let summary = replay(&mut sim, &mut control, &actions, |r| {
//!     for (column, &cmd) in r.cmd_columns.iter().zip(r.cmd) {
//!         if let Some(dof) = column.qvel_dof() {
//!             squared_error += (cmd - r.qvel[dof]).powi(2);
//!         }
//!     }
//!     Ok(())
//! })
//! .map_err(|failure| failure.error)?;
//! assert_eq!(summary.substeps, 4 * control.substeps());
//! let rms = (squared_error / (7 * summary.substeps) as f64).sqrt();
//! println!("RMS velocity tracking error: {rms:.4} rad/s");
//! # Ok::<(), mjcontrol::Error>(())
//! ```
#![forbid(unsafe_code)]

use std::ops::Range;

use crate::control_loop::{ControlLoop, Part};
use crate::controllers::Targets;
use crate::error::{Error, Result};
use crate::sim::MjSim;
use crate::sink::{EpisodeEnd, EpisodeStartRecord, OnSubstep, PolicyStepRecord, Sink};

// A replay run into a trace file, kept or put in place as it ends.
mod actions;
mod traced;

pub(crate) use actions::Stopping;
pub use actions::{Actions, IntoActions, Rows};

pub use traced::{run_into, run_traced, TraceOptions, TraceRunError, TracedRun};

/// What a target column holds ([`Targets`]), as its trace column's name.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TargetColumn {
    /// The trace column: `cmd_qvel_<dof>`, `cmd_qpos_<dof>`,
    /// `cmd_qfrc_<dof>` or `cmd_<part>_eef_<x|y|z|qw|qx|qy|qz>`.
    pub name: String,
}

impl AsRef<str> for TargetColumn {
    fn as_ref(&self) -> &str {
        &self.name
    }
}

impl TargetColumn {
    /// The dof of a commanded joint velocity (`cmd_qvel_<dof>`).
    pub fn qvel_dof(&self) -> Option<usize> {
        self.name.strip_prefix("cmd_qvel_")?.parse().ok()
    }
}

/// The trace column prefix of a per-joint target kind; `None` for a pose.
fn joint_kind(targets: &Targets) -> Option<&'static str> {
    match targets {
        Targets::JointVelocity(_) => Some("qvel"),
        Targets::JointPosition(_) => Some("qpos"),
        Targets::JointTorque(_) => Some("qfrc"),
        Targets::EndEffectorPose(_) => None,
    }
}

/// The end-effector pose's columns, after `cmd_<part>_eef_`.
const POSE_FIELDS: [&str; 7] = ["x", "y", "z", "qw", "qx", "qy", "qz"];

/// What a replay consumer sees on every physics substep: the state the
/// controllers read, the controls they wrote (after `data.ctrl` is written,
/// before `mj_step2`), and each part's goal and targets.
///
/// Everything is borrowed for the length of one call; copy what you keep.
#[derive(Clone, Copy)]
pub struct SubstepRecord<'a> {
    /// Index of the policy step, counted by the loop since it was built or
    /// reset (the action row's index when the loop is fresh).
    pub policy_step: usize,
    /// Index of the physics substep within the policy step.
    pub substep: usize,
    /// Simulation time (`data.time`).
    pub time: f64,
    /// `data.qpos` (`nq` values).
    pub qpos: &'a [f64],
    /// `data.qvel` (`nv` values).
    pub qvel: &'a [f64],
    /// `data.ctrl` as the controllers just wrote it (`nu` values).
    pub ctrl: &'a [f64],
    /// The whole action of this policy step.
    pub action: &'a [f64],
    /// The targets of all parts, in part order, one per entry of
    /// [`cmd_columns`](Self::cmd_columns).
    pub cmd: &'a [f64],
    /// What each entry of [`cmd`](Self::cmd) is.
    pub cmd_columns: &'a [TargetColumn],
    /// The simulator, for anything else (site poses, forces).
    pub sim: &'a MjSim,
    parts: &'a [Part],
    layout: &'a [PartLayout],
}

impl<'a> SubstepRecord<'a> {
    /// The loop's parts, in action order, each with its goal and targets.
    pub fn parts(&self) -> impl ExactSizeIterator<Item = PartRecord<'a>> + 'a {
        let (cmd, cmd_columns) = (self.cmd, self.cmd_columns);
        self.parts
            .iter()
            .zip(self.layout)
            .map(move |(part, layout)| PartRecord {
                part,
                // What its set_goal got (its slice of the action, or what
                // the composite computed for it).
                goal: part.goal(),
                cmd: &cmd[layout.cmd.clone()],
                cmd_columns: &cmd_columns[layout.cmd.clone()],
            })
    }
}

impl std::fmt::Debug for SubstepRecord<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SubstepRecord")
            .field("policy_step", &self.policy_step)
            .field("substep", &self.substep)
            .field("time", &self.time)
            .field("qpos", &self.qpos)
            .field("qvel", &self.qvel)
            .field("ctrl", &self.ctrl)
            .field("action", &self.action)
            .field("cmd", &self.cmd)
            .field("cmd_columns", &self.cmd_columns)
            .finish_non_exhaustive()
    }
}

/// One part of the loop on one substep.
#[derive(Debug, Clone, Copy)]
pub struct PartRecord<'a> {
    /// The part: its name, its controller (for telemetry such as a
    /// [`JointVelocityController`](crate::controllers::JointVelocityController)'s
    /// PIDs) and the controls it wrote.
    pub part: &'a Part,
    /// The action slice given to the part's `set_goal` this policy step.
    pub goal: &'a [f64],
    /// The part's targets
    /// ([`Controller::targets`](crate::controllers::Controller::targets)),
    /// one per entry of [`cmd_columns`](Self::cmd_columns); empty when the
    /// controller gives none.
    pub cmd: &'a [f64],
    /// What each target is.
    pub cmd_columns: &'a [TargetColumn],
}

impl PartRecord<'_> {
    /// The part's name, e.g. `right` or `base`.
    pub fn name(&self) -> &str {
        self.part.name()
    }
}

/// How a replay went: what ran.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplaySummary {
    /// Policy steps run (action rows consumed).
    pub policy_steps: usize,
    /// Substeps recorded (`policy_steps` x the loop's substeps).
    pub substeps: usize,
    /// Simulation time at the end.
    pub time: f64,
}

/// A replay that stopped: where, and why (the [`source`](std::error::Error::source)).
///
/// The steps before `policy_step` ran and were recorded. When the sink
/// failed on a substep, the physics stopped there (before that substep's
/// `mj_step2`, the loop's step count not advanced); when it failed at a
/// policy step's end, that step ran whole. No later record was passed on.
#[derive(Debug, thiserror::Error)]
#[error("replay failed at policy step {policy_step} (time {time:.4} s)")]
pub struct ReplayFailure {
    /// The policy step that failed, counted as in
    /// [`SubstepRecord::policy_step`].
    pub policy_step: usize,
    /// Simulation time at the start of that policy step.
    pub time: f64,
    /// What went wrong: the loop's error, or the sink's.
    #[source]
    pub error: Error,
}

/// Where one part's pieces sit in the target buffers.
#[derive(Debug, Clone)]
struct PartLayout {
    /// The part's entries in `cmd` / `cmd_columns`.
    cmd: Range<usize>,
    /// For each of those entries, its index in the controller's
    /// `targets()` values.
    from: Vec<usize>,
    /// The kind of the targets (its column prefix; `None` for a pose) and
    /// how many values they hold, as when the replay was prepared.
    kind: Option<&'static str>,
    len: usize,
}

/// A loop prepared for replay: which targets go where, resolved once
/// (actuator -> joint -> dof). See [`replay`] for the one-call form.
///
/// The target columns are known before the first step
/// ([`cmd_columns`](Replay::cmd_columns), and a sink's
/// [`episode_start`](Sink::episode_start)), so a sink can write its header
/// first, as the trace does:
///
/// ```no_run
/// # use mjcontrol::{config::ControllerConfig, replay::Replay, MjSim};
/// use mjcontrol::files::Existing;
/// use mjcontrol::sink::{Output, TraceFile};
/// # let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
/// # let mut control = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?.build_loop(&sim, None)?;
/// # let actions = vec![vec![0.0; 7]; 10];
/// let mut replay = Replay::new(&sim, &mut control)?;
/// let mut trace = TraceFile::new("trace.csv", Existing::ReplaceFile);
/// match replay.run(&mut sim, &actions, &mut trace) {
///     Ok(_) => {
///         trace.finish().map_err(|(error, _kept)| error)?;
///     }
///     Err(failure) => {
///         trace.abandon();
///         return Err(failure.error);
///     }
/// }
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub struct Replay<'c> {
    control: &'c mut ControlLoop,
    layout: Vec<PartLayout>,
    cmd_columns: Vec<TargetColumn>,
    cmd: Vec<f64>,
}

impl std::fmt::Debug for Replay<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Replay")
            .field("control", &self.control)
            .field("cmd_columns", &self.cmd_columns)
            .finish_non_exhaustive()
    }
}

impl<'c> Replay<'c> {
    /// Prepares `control` (built for `sim`'s model) for replay.
    ///
    /// A part has targets when its controller's
    /// [`targets`](crate::controllers::Controller::targets) is `Some` now;
    /// they must then keep their kind and length every substep. A joint's
    /// target (velocity, position, torque: one per actuator) belongs to
    /// the dof of its actuator's joint: a value whose actuator drives no
    /// hinge or slide joint has no dof and is left out, and a column two
    /// parts give (one dof, one kind) keeps the first one's (in part
    /// order). An end-effector pose has seven columns named after its part.
    ///
    /// Errors: a part whose joint targets are not one per actuator, an
    /// actuator the model does not have. (A sim of another model than the
    /// loop's fails the first policy step.)
    pub fn new(sim: &MjSim, control: &'c mut ControlLoop) -> Result<Replay<'c>> {
        let mut layout = Vec::with_capacity(control.parts().len());
        let mut cmd_columns: Vec<TargetColumn> = Vec::new();
        for part in control.parts() {
            let controller = part.controller();
            let start = cmd_columns.len();
            let mut from = Vec::new();
            let targets = controller.targets();
            let (kind, len) = match &targets {
                Some(t) => (joint_kind(t), t.values().len()),
                None => (None, 0),
            };
            match (&targets, kind) {
                (None, _) => {}
                (Some(_), Some(kind)) => {
                    let actuators = controller.actuators();
                    check_targets(part, actuators.len(), len)?;
                    for (i, &actuator) in actuators.iter().enumerate() {
                        let dof =
                            actuator_dof(sim, actuator).map_err(|e| e.in_part(part.name()))?;
                        let Some(dof) = dof else { continue };
                        let name = format!("cmd_{kind}_{dof}");
                        if !cmd_columns.iter().any(|c| c.name == name) {
                            cmd_columns.push(TargetColumn { name });
                            from.push(i);
                        }
                    }
                }
                (Some(_), None) => {
                    for (i, field) in POSE_FIELDS.iter().enumerate() {
                        let name = format!("cmd_{}_eef_{field}", part.name());
                        cmd_columns.push(TargetColumn { name });
                        from.push(i);
                    }
                }
            }
            layout.push(PartLayout {
                cmd: start..cmd_columns.len(),
                from,
                kind,
                len,
            });
        }
        Ok(Replay {
            cmd: vec![0.0; cmd_columns.len()],
            control,
            layout,
            cmd_columns,
        })
    }

    /// What each target is, in part order (the order of
    /// [`SubstepRecord::cmd`]).
    pub fn cmd_columns(&self) -> &[TargetColumn] {
        &self.cmd_columns
    }

    /// The loop being replayed.
    pub fn control(&self) -> &ControlLoop {
        self.control
    }

    /// Runs one episode: one policy step per action row, feeding `sink`
    /// (see [`Sink`]): its episode start, every physics substep (a
    /// [`SubstepRecord`]), every policy step's end, and the episode's end.
    ///
    /// Stops at the first error, of the loop (a bad action row, a MuJoCo
    /// error, a divergence) or of the sink, returning where it stopped. A
    /// sink's error in a substep stops the physics there, before that
    /// substep's `mj_step2`; the records before it were passed on. An
    /// error of the actions (a row an [`ActionStream`] cannot read) stops
    /// it at the policy step that would have taken the row.
    ///
    /// [`ActionStream`]: crate::files::ActionStream
    pub fn run(
        &mut self,
        sim: &mut MjSim,
        actions: impl IntoActions,
        sink: impl Sink,
    ) -> Result<ReplaySummary, ReplayFailure> {
        self.run_actions(sim, &mut actions.into_actions(), sink)
    }

    /// [`run`](Self::run) on `actions` as they are (whatever is left of
    /// them).
    pub fn run_actions(
        &mut self,
        sim: &mut MjSim,
        actions: &mut impl Actions,
        mut sink: impl Sink,
    ) -> Result<ReplaySummary, ReplayFailure> {
        let mut summary = ReplaySummary {
            policy_steps: 0,
            substeps: 0,
            time: sim.time(),
        };
        let (policy_step, time) = (self.control.policy_steps(), sim.time());
        let start = EpisodeStartRecord {
            sim: &*sim,
            control: &*self.control,
            cmd_columns: &self.cmd_columns,
        };
        if let Err(error) = sink.episode_start(&start) {
            return Err(ReplayFailure {
                policy_step,
                time,
                error,
            });
        }
        let result = self.run_steps(sim, actions, &mut sink, &mut summary);
        summary.time = sim.time();
        let end = match &result {
            Ok(()) => EpisodeEnd::Completed(&summary),
            Err(failure) => EpisodeEnd::Failed {
                summary: &summary,
                error: &failure.error,
            },
        };
        let ended = sink.episode_end(&end);
        match (result, ended) {
            (Err(failure), _) => Err(failure),
            (Ok(()), Err(error)) => Err(ReplayFailure {
                policy_step: self.control.policy_steps(),
                time: sim.time(),
                error,
            }),
            (Ok(()), Ok(())) => Ok(summary),
        }
    }

    /// The policy steps of [`run`](Self::run).
    fn run_steps(
        &mut self,
        sim: &mut MjSim,
        actions: &mut impl Actions,
        sink: &mut impl Sink,
        summary: &mut ReplaySummary,
    ) -> Result<(), ReplayFailure> {
        let Replay {
            control,
            layout,
            cmd_columns,
            cmd,
        } = self;
        while let Some(action) = actions.next_action() {
            let (policy_step, time) = (control.policy_steps(), sim.time());
            let fail = |error| ReplayFailure {
                policy_step,
                time,
                error,
            };
            let action = action.map_err(fail)?;
            control
                .policy_step_or_stop(sim, action, |at, sim, parts| {
                    copy_targets(parts, layout, cmd)?;
                    let record = SubstepRecord {
                        policy_step: at.policy_step,
                        substep: at.substep,
                        time: sim.time(),
                        qpos: sim.qpos(),
                        qvel: sim.qvel(),
                        ctrl: sim.ctrl(),
                        action,
                        cmd: cmd.as_slice(),
                        cmd_columns: cmd_columns.as_slice(),
                        sim,
                        parts,
                        layout: layout.as_slice(),
                    };
                    sink.substep(&record)?;
                    summary.substeps += 1;
                    Ok(())
                })
                .map_err(fail)?;
            summary.policy_steps += 1;
            let step = PolicyStepRecord {
                policy_step,
                action,
                sim: &*sim,
                control,
            };
            sink.policy_step(&step).map_err(fail)?;
        }
        Ok(())
    }
}

/// [`Replay::new`] and [`Replay::run`] in one call: runs one policy step
/// per action row through `control`, calling `on_substep` on every physics
/// substep. A `Replay::new` error is reported as a failure of the first
/// policy step.
pub fn replay(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoActions,
    on_substep: impl FnMut(&SubstepRecord) -> Result<()>,
) -> Result<ReplaySummary, ReplayFailure> {
    let (policy_step, time) = (control.policy_steps(), sim.time());
    let mut replay = Replay::new(sim, control).map_err(|error| ReplayFailure {
        policy_step,
        time,
        error,
    })?;
    replay.run(sim, actions, OnSubstep(on_substep))
}

/// Copies each part's targets into `cmd`, by `layout`.
fn copy_targets(parts: &[Part], layout: &[PartLayout], cmd: &mut [f64]) -> Result<()> {
    for (part, layout) in parts.iter().zip(layout) {
        if layout.from.is_empty() {
            continue;
        }
        let targets = part.controller().targets();
        let values = targets.as_ref().map_or(&[][..], Targets::values);
        let kind = targets.as_ref().and_then(joint_kind);
        if kind != layout.kind {
            let error = Error::Inconsistent {
                what: format!("the {} controller's targets", part.controller().name()),
                reason: "they changed kind during the replay".to_owned(),
            };
            return Err(error.in_part(part.name()));
        }
        check_targets(part, layout.len, values.len())?;
        for (slot, &i) in cmd[layout.cmd.clone()].iter_mut().zip(&layout.from) {
            *slot = values[i];
        }
    }
    Ok(())
}

/// Fails unless a part's controller gives as many targets as `expected`
/// (one per actuator for a joint's, as when the replay was prepared).
fn check_targets(part: &Part, expected: usize, got: usize) -> Result<()> {
    if got == expected {
        return Ok(());
    }
    let error = Error::WrongLength {
        what: format!(
            "{} controller's targets (one per actuator)",
            part.controller().name()
        ),
        expected,
        got,
    };
    Err(error.in_part(part.name()))
}

/// The dof of the hinge or slide joint that `actuator` drives, if it
/// drives one.
fn actuator_dof(sim: &MjSim, actuator: usize) -> Result<Option<usize>> {
    let Some(joint) = sim.model().actuator_joint(actuator)? else {
        return Ok(None);
    };
    if sim.model().joint_type(joint)?.nv() != 1 {
        return Ok(None);
    }
    Ok(Some(sim.model().joint_dof_addr(joint)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ControllerConfig;

    use crate::ASSETS;

    fn mobile_manipulator() -> (MjSim, ControlLoop) {
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/mobile_manipulator.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        sim.forward().unwrap();
        let config =
            ControllerConfig::from_path(format!("{ASSETS}/configs/mobile_manipulator.json"))
                .unwrap();
        let control = config.build_loop(&sim, None).unwrap();
        (sim, control)
    }

    #[test]
    fn records_every_substep_with_goals_and_commands() {
        let (mut sim, mut control) = mobile_manipulator();
        let substeps = control.substeps();
        let actions: Vec<Vec<f64>> = (0..3)
            .map(|k| {
                let mut a: Vec<f64> = (0..7).map(|i| 0.1 * (k + i) as f64 - 0.3).collect();
                a.extend([0.4, -0.2, 0.3]);
                a
            })
            .collect();
        let mut seen = Vec::new();
        let summary = replay(&mut sim, &mut control, &actions, |r| {
            seen.push((r.policy_step, r.substep));
            let dofs: Vec<usize> = r.cmd_columns.iter().filter_map(|c| c.qvel_dof()).collect();
            assert_eq!(dofs, [3, 4, 5, 6, 7, 8, 9, 0, 1, 2]);
            let parts: Vec<PartRecord> = r.parts().collect();
            assert_eq!(parts.len(), 2);
            let (arm, base) = (parts[0], parts[1]);
            assert_eq!((arm.name(), base.name()), ("right", "base"));
            assert_eq!(arm.goal, &actions[r.policy_step][..7]);
            assert_eq!(base.goal, &actions[r.policy_step][7..]);
            // No interpolator: the arm's command is the scaled goal.
            let scaled: Vec<f64> = arm.goal.iter().map(|a| a * 0.5).collect();
            assert_eq!(arm.cmd, &scaled[..]);
            // The base commands the ctrl of its velocity actuators.
            for (i, &a) in base.part.controller().actuators().iter().enumerate() {
                assert_eq!(base.cmd[i], r.ctrl[a]);
            }
            assert_eq!(r.time, r.sim.time());
            Ok(())
        })
        .unwrap();
        assert_eq!(summary.policy_steps, 3);
        assert_eq!(summary.substeps, 3 * substeps);
        let expected: Vec<(usize, usize)> = (0..3)
            .flat_map(|k| (0..substeps).map(move |s| (k, s)))
            .collect();
        assert_eq!(seen, expected);
    }

    #[test]
    fn a_consumer_error_stops_the_replay_at_its_policy_step() {
        let (mut sim, mut control) = mobile_manipulator();
        let actions = vec![vec![0.0; 10]; 5];
        let mut calls = 0;
        let failure = replay(&mut sim, &mut control, &actions, |r| {
            calls += 1;
            if r.policy_step == 2 && r.substep == 3 {
                return Err(Error::InvalidLoop {
                    reason: "stop here".into(),
                });
            }
            Ok(())
        })
        .unwrap_err();
        assert_eq!(failure.policy_step, 2);
        assert_eq!(
            calls,
            2 * control.substeps() + 4,
            "no record after the error"
        );
        let source = std::error::Error::source(&failure).unwrap().to_string();
        assert!(source.contains("stop here"), "{source}");
        assert!(!failure.to_string().contains("stop here"), "said once");
    }

    #[test]
    fn a_bad_action_row_fails_with_its_step_and_time() {
        let (mut sim, mut control) = mobile_manipulator();
        let mut actions = vec![vec![0.0; 10]; 3];
        actions[1][4] = f64::NAN;
        let failure = replay(&mut sim, &mut control, &actions, |_| Ok(())).unwrap_err();
        assert_eq!(failure.policy_step, 1);
        assert_eq!(failure.time, sim.time(), "a bad action changes nothing");
        assert!(matches!(failure.error, Error::NonFinite { index: 4, .. }));
    }
}
