//! Where a run's records go: the [`Sink`] trait every output implements
//! (the CSV trace, [`TraceFile`]; your own logger), and [`Output`], a sink
//! that leaves a file.
//!
//! A replay calls a sink at four points: when an episode starts
//! ([`Sink::episode_start`], the target columns known), on every physics
//! substep ([`Sink::substep`], a [`SubstepRecord`]), after every policy
//! step ([`Sink::policy_step`]) and when the episode ends
//! ([`Sink::episode_end`]). Each hook may fail: the run then stops there
//! with that error, so a sink that can no longer write stops the run
//! rather than being fed on. Every hook does nothing by default, and `()`
//! is the sink that records nothing. robosuite has no counterpart (its
//! `DataCollectionWrapper` is one fixed recorder); the shape is rapier's
//! `EventHandler`.
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::replay::{Replay, SubstepRecord};
//! use mjcontrol::sink::{PolicyStepRecord, Sink};
//! use mjcontrol::MjSim;
//!
//! /// The largest |ctrl| seen, and the time of each policy step's end.
//! #[derive(Default)]
//! struct Peak {
//!     ctrl: f64,
//!     ends: Vec<f64>,
//! }
//!
//! impl Sink for Peak {
//!     fn substep(&mut self, r: &SubstepRecord) -> mjcontrol::Result<()> {
//!         self.ctrl = r.ctrl.iter().fold(self.ctrl, |m, c| m.max(c.abs()));
//!         Ok(())
//!     }
//!     fn policy_step(&mut self, step: &PolicyStepRecord) -> mjcontrol::Result<()> {
//!         self.ends.push(step.sim.time());
//!         Ok(())
//!     }
//! }
//!
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! let config = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?;
//! let mut control = config.build_loop(&sim, None)?;
//! let mut peak = Peak::default();
//! let actions = vec![vec![0.3; 7]; 5];
//! Replay::new(&sim, &mut control)?
//!     .run(&mut sim, &actions, &mut peak)
//!     .map_err(|failure| failure.error)?;
//! assert_eq!(peak.ends.len(), 5);
//! assert!(peak.ctrl > 0.0);
//! # Ok::<(), mjcontrol::Error>(())
//! ```
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

use crate::control_loop::ControlLoop;
use crate::error::{Error, Result};
use crate::replay::{ReplaySummary, SubstepRecord, TargetColumn};
use crate::sim::MjSim;

// The CSV trace as an output.
mod trace_file;

pub use trace_file::TraceFile;

/// What a sink sees when an episode starts, before its first policy step.
#[derive(Debug, Clone, Copy)]
pub struct EpisodeStartRecord<'a> {
    /// The sim at the episode's start state.
    pub sim: &'a MjSim,
    /// The loop that will run it.
    pub control: &'a ControlLoop,
    /// What each entry of [`SubstepRecord::cmd`] will be.
    pub cmd_columns: &'a [TargetColumn],
}

/// What a sink sees after each policy step.
#[derive(Debug, Clone, Copy)]
pub struct PolicyStepRecord<'a> {
    /// Index of the policy step that ran, counted by the loop (as in
    /// [`SubstepRecord::policy_step`]).
    pub policy_step: usize,
    /// Its action.
    pub action: &'a [f64],
    /// The sim after its last substep (`mj_step2`: time, `qpos`, `qvel`
    /// are the new state; poses and other derived quantities are still the
    /// last substep's until [`MjSim::forward`]).
    pub sim: &'a MjSim,
    /// The loop, with the goals this step set.
    pub control: &'a ControlLoop,
}

/// How an episode ended, for [`Sink::episode_end`].
#[derive(Debug, Clone, Copy)]
pub enum EpisodeEnd<'a> {
    /// Every policy step ran.
    Completed(&'a ReplaySummary),
    /// It stopped at a failed policy step (the loop's error, or a sink's).
    Failed {
        /// What ran before the failure.
        summary: &'a ReplaySummary,
        /// The error.
        error: &'a Error,
    },
}

/// A consumer of a run's records: see the [module docs](self). Every hook
/// does nothing by default; an error from any hook stops the run there.
pub trait Sink {
    /// An episode starts.
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        let _ = start;
        Ok(())
    }

    /// One physics substep, after the controllers wrote `data.ctrl` and
    /// before `mj_step2` (see [`SubstepRecord`]).
    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        let _ = record;
        Ok(())
    }

    /// A policy step ended.
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        let _ = step;
        Ok(())
    }

    /// The episode ended. It is not called when the episode failed in
    /// [`episode_start`](Sink::episode_start).
    fn episode_end(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        let _ = end;
        Ok(())
    }
}

/// Records nothing.
impl Sink for () {}

impl<S: Sink + ?Sized> Sink for &mut S {
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        (**self).episode_start(start)
    }
    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        (**self).substep(record)
    }
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        (**self).policy_step(step)
    }
    fn episode_end(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        (**self).episode_end(end)
    }
}

/// Both sinks, the first first: a trace and your logger, say.
impl<A: Sink, B: Sink> Sink for (A, B) {
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        self.0.episode_start(start)?;
        self.1.episode_start(start)
    }
    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        self.0.substep(record)?;
        self.1.substep(record)
    }
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        self.0.policy_step(step)?;
        self.1.policy_step(step)
    }
    fn episode_end(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
        self.0.episode_end(end)?;
        self.1.episode_end(end)
    }
}

/// A closure called on every substep, as a sink.
pub struct OnSubstep<F>(pub F);

impl<F: FnMut(&SubstepRecord<'_>) -> Result<()>> Sink for OnSubstep<F> {
    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        (self.0)(record)
    }
}

/// A sink that writes a file, under the crate's policy for every output
/// (see [`files`](crate::files)): written as `PATH.partial`, put at `PATH`
/// by [`finish`](Output::finish) when the run ended well, and otherwise
/// left as `PATH.partial` with whole records by
/// [`abandon`](Output::abandon). Nothing is created before
/// [`Sink::episode_start`].
pub trait Output: Sink {
    /// Where the finished file goes.
    fn path(&self) -> &Path;

    /// Puts the file in place. On error what was written stays in the
    /// `.partial`, as after [`abandon`](Output::abandon).
    fn finish(self) -> std::result::Result<PathBuf, (Error, PartialOutput)>;

    /// Leaves what was written in the `.partial` file, ending at a whole
    /// record, and says what it holds.
    fn abandon(self) -> PartialOutput;
}

/// An output and a sink fed beside it (a trace and a
/// `dataset::DriftCheck`, say): the output's file.
impl<O: Output, S: Sink> Output for (O, S) {
    fn path(&self) -> &Path {
        self.0.path()
    }
    fn finish(self) -> std::result::Result<PathBuf, (Error, PartialOutput)> {
        self.0.finish()
    }
    fn abandon(self) -> PartialOutput {
        self.0.abandon()
    }
}

/// What an abandoned output left: its `.partial` file and the whole
/// records in it (a trace's rows). Its `Display` says so in words, e.g.
/// "the 75 rows so far are in t.csv.partial".
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartialOutput {
    /// The `.partial` file.
    pub path: PathBuf,
    /// Whole records in it (a trace's rows, after the header).
    pub rows: usize,
    /// Whether the file is there (it is gone if it was removed during the
    /// run, or never made).
    pub exists: bool,
}

impl std::fmt::Display for PartialOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let path = self.path.display();
        match (self.exists, self.rows) {
            (false, _) => write!(f, "no rows were kept ({path} is gone)"),
            (true, 0) => write!(f, "{path} holds no rows"),
            (true, 1) => write!(f, "the 1 row so far is in {path}"),
            (true, n) => write!(f, "the {n} rows so far are in {path}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::Replay;
    use crate::testing::arm;

    /// Every hook, in the order it was called.
    #[derive(Default)]
    struct Log {
        calls: Vec<String>,
        fail_at_step: Option<usize>,
    }

    impl Sink for Log {
        fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
            self.calls
                .push(format!("start {}", start.control.policy_steps()));
            Ok(())
        }
        fn substep(&mut self, r: &SubstepRecord<'_>) -> Result<()> {
            self.calls
                .push(format!("substep {}.{}", r.policy_step, r.substep));
            Ok(())
        }
        fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
            self.calls.push(format!("step {}", step.policy_step));
            if self.fail_at_step == Some(step.policy_step) {
                return Err(Error::InvalidLoop {
                    reason: "full".into(),
                });
            }
            Ok(())
        }
        fn episode_end(&mut self, end: &EpisodeEnd<'_>) -> Result<()> {
            self.calls.push(match end {
                EpisodeEnd::Completed(s) => format!("completed {}", s.policy_steps),
                EpisodeEnd::Failed { summary, error } => {
                    format!("failed {} {error}", summary.policy_steps)
                }
            });
            Ok(())
        }
    }

    #[test]
    fn a_sink_sees_the_episode_its_steps_and_substeps_in_order() {
        let (mut sim, mut control) = arm();
        let n = control.substeps();
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        let (mut log, mut second) = (Log::default(), Log::default());
        let summary = replay
            .run(&mut sim, vec![[0.1; 7]; 2], (&mut log, &mut second))
            .unwrap();
        assert_eq!(summary.policy_steps, 2);
        let mut expected = vec!["start 0".to_owned()];
        for k in 0..2 {
            expected.extend((0..n).map(|s| format!("substep {k}.{s}")));
            expected.push(format!("step {k}"));
        }
        expected.push("completed 2".to_owned());
        assert_eq!(log.calls, expected);
        assert_eq!(second.calls, expected, "both sinks of a pair");
    }

    #[test]
    fn a_sink_error_stops_the_run_at_its_policy_step() {
        let (mut sim, mut control) = arm();
        let n = control.substeps();
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        let mut log = Log {
            fail_at_step: Some(1),
            ..Log::default()
        };
        let failure = replay
            .run(&mut sim, vec![[0.1; 7]; 5], &mut log)
            .unwrap_err();
        assert_eq!(failure.policy_step, 1);
        assert!(failure.error.to_string().contains("full"));
        // Two whole steps ran; nothing after the error but the end.
        assert_eq!(log.calls.len(), 1 + 2 * (n + 1) + 1, "{:?}", log.calls);
        let end = log.calls.last().unwrap();
        assert!(
            end.starts_with("failed 2 ") && end.contains("full"),
            "{end}"
        );
        assert_eq!(control.policy_steps(), 2);
    }
}
