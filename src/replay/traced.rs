//! A replay run into an [`Output`] (a trace file, by [`run_traced`]; any
//! output by [`run_into`]), which is put in place
//! or kept as its `.partial` as the run ends.

use std::path::{Path, PathBuf};

use super::{IntoActions, Replay, ReplayFailure, ReplaySummary, Stopping};
use crate::control_loop::ControlLoop;
use crate::engine::panic_message;
use crate::error::Error;
use crate::files::Existing;
use crate::sim::MjSim;
use crate::sink::{Output, PartialOutput, TraceFile};

/// The trace of a run that finished: where it is and what ran.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedRun {
    /// The finished trace.
    pub path: PathBuf,
    /// What ran.
    pub summary: ReplaySummary,
}

/// How a traced run failed or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceRunError {
    /// The loop could not be prepared or the output started: nothing ran,
    /// and no `.partial` file is left. The cause is the error's own.
    #[error(transparent)]
    Trace(Error),
    /// A policy step failed; the rows before it are kept.
    #[error("replay failed at policy step {policy_step} (time {time:.4} s); {kept}")]
    Replay {
        /// The policy step that failed (see
        /// [`ReplayFailure`](crate::replay::ReplayFailure)).
        policy_step: usize,
        /// Simulation time at its start.
        time: f64,
        /// What the `.partial` file holds.
        kept: PartialOutput,
        /// What went wrong.
        #[source]
        error: Error,
    },
    /// Every step ran, but the output could not be flushed or put in
    /// place; its rows are kept.
    #[error("the replay ran to its end but its trace could not be finished; {kept}")]
    Finish {
        /// What the `.partial` file holds.
        kept: PartialOutput,
        /// What went wrong.
        #[source]
        error: Error,
    },
    /// [`TraceOptions::stop`] asked the run to stop: it did before a policy
    /// step, keeping the rows so far.
    #[error("stopped after {policy_steps} policy steps (time {time:.4} s); {kept}")]
    Interrupted {
        /// Policy steps that ran.
        policy_steps: usize,
        /// Simulation time when it stopped.
        time: f64,
        /// What the `.partial` file holds.
        kept: PartialOutput,
    },
}

impl TraceRunError {
    /// The underlying error, wherever the run failed (`None` for a run
    /// that was stopped).
    pub fn error(&self) -> Option<&Error> {
        match self {
            TraceRunError::Trace(error)
            | TraceRunError::Replay { error, .. }
            | TraceRunError::Finish { error, .. } => Some(error),
            TraceRunError::Interrupted { .. } => None,
        }
    }

    /// What the `.partial` file holds, when the run left one.
    pub fn kept(&self) -> Option<&PartialOutput> {
        match self {
            TraceRunError::Trace(_) => None,
            TraceRunError::Replay { kept, .. }
            | TraceRunError::Finish { kept, .. }
            | TraceRunError::Interrupted { kept, .. } => Some(kept),
        }
    }
}

/// How [`run_traced`] writes its trace and when it stops early; the
/// default replaces nothing ([`Existing::Refuse`]) and never stops early.
#[derive(Clone, Copy, Default)]
pub struct TraceOptions<'a> {
    /// What the finished trace may replace (see [`Existing`]).
    pub existing: Existing,
    /// Asked before every policy step: once it returns `true`, the run
    /// stops there, keeps its rows in the `.partial` file and returns
    /// [`TraceRunError::Interrupted`] (e.g. a flag that a signal handler
    /// sets).
    pub stop: Option<&'a dyn Fn() -> bool>,
}

impl std::fmt::Debug for TraceOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceOptions")
            .field("existing", &self.existing)
            .field("stop", &self.stop.map(|_| "Fn() -> bool"))
            .finish()
    }
}

/// Replays one policy step per action row through `control`, tracing every
/// substep into `trace_path` (see the module docs and [`Replay`]). On
/// success the trace is renamed into place, replacing what `options`
/// allows there (by default nothing: [`Existing::Refuse`]); on failure
/// the rows so far stay in `trace_path.partial`; `options.stop` ends it
/// early. Nothing is created before the loop is ready to run: an error of
/// [`Replay::new`] or of [`check_output`] leaves no file.
///
/// [`check_output`]: crate::files::check_output
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
pub fn run_traced(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoActions,
    trace_path: &Path,
    options: TraceOptions,
) -> std::result::Result<TracedRun, TraceRunError> {
    let output = TraceFile::new(trace_path, options.existing);
    run_into(sim, control, actions, output, options.stop)
}

/// Replays one policy step per action row through `control` into
/// `output` (see [`Replay::run`]): on success the output is put in place,
/// on failure what it holds so far is kept in its `.partial`
/// ([`Output::abandon`]). `stop` is asked before every policy step, as
/// [`TraceOptions::stop`]. An error of [`Replay::new`] or of the output's
/// start leaves no file.
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
pub fn run_into<O: Output>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoActions,
    mut output: O,
    stop: Option<&dyn Fn() -> bool>,
) -> std::result::Result<TracedRun, TraceRunError> {
    let mut replay = Replay::new(sim, control).map_err(TraceRunError::Trace)?;
    let mut actions = Stopping::new(actions.into_actions(), stop);
    let started = std::cell::Cell::new(false);
    // A panic (in a controller, say) fails this run, its rows kept.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        replay.run_actions(&mut *sim, &mut actions, Started(&mut output, &started))
    }))
    .unwrap_or_else(|payload| {
        Err(ReplayFailure {
            policy_step: replay.control().policy_steps(),
            time: sim.time(),
            error: Error::Panicked {
                what: "a controller or sink".to_owned(),
                message: panic_message(payload.as_ref()),
            },
        })
    });
    match result {
        Err(failure) if !started.get() => {
            // Nothing was created.
            drop(output.abandon());
            Err(TraceRunError::Trace(failure.error))
        }
        Ok(summary) if actions.stopped() => Err(TraceRunError::Interrupted {
            policy_steps: summary.policy_steps,
            time: summary.time,
            kept: output.abandon(),
        }),
        Ok(summary) => match output.finish() {
            Ok(path) => Ok(TracedRun { path, summary }),
            Err((error, kept)) => Err(TraceRunError::Finish { kept, error }),
        },
        Err(failure) => Err(TraceRunError::Replay {
            policy_step: failure.policy_step,
            time: failure.time,
            kept: output.abandon(),
            error: failure.error,
        }),
    }
}

/// An output, noting whether its episode started.
struct Started<'a, O>(&'a mut O, &'a std::cell::Cell<bool>);

impl<O: Output> crate::sink::Sink for Started<'_, O> {
    fn episode_start(&mut self, start: &crate::sink::EpisodeStartRecord<'_>) -> crate::Result<()> {
        self.0.episode_start(start)?;
        self.1.set(true);
        Ok(())
    }
    fn substep(&mut self, record: &super::SubstepRecord<'_>) -> crate::Result<()> {
        self.0.substep(record)
    }
    fn policy_step(&mut self, step: &crate::sink::PolicyStepRecord<'_>) -> crate::Result<()> {
        self.0.policy_step(step)
    }
    fn episode_end(&mut self, end: &crate::sink::EpisodeEnd<'_>) -> crate::Result<()> {
        self.0.episode_end(end)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{arm, scratch};
    use crate::trace::Trace;

    #[test]
    fn a_stopped_run_keeps_whole_policy_steps() {
        let dir = scratch("stopped");
        let (mut sim, mut control) = arm();
        let path = dir.join("t.csv");
        let steps = std::cell::Cell::new(0);
        let stop = || {
            steps.set(steps.get() + 1);
            steps.get() > 3
        };
        let options = TraceOptions {
            existing: Existing::Refuse,
            stop: Some(&stop),
        };
        let actions = vec![[0.1; 7]; 100];
        let error = run_traced(&mut sim, &mut control, &actions, &path, options).unwrap_err();
        let TraceRunError::Interrupted {
            policy_steps, kept, ..
        } = &error
        else {
            panic!("{error}");
        };
        assert_eq!(*policy_steps, 3);
        assert_eq!(kept.rows, 3 * control.substeps());
        assert!(error.to_string().contains("rows so far are in"), "{error}");
        assert!(!path.exists());
        let text = std::fs::read_to_string(&kept.path).unwrap();
        assert!(text.ends_with('\n'));
        assert_eq!(Trace::read(&kept.path).unwrap().rows.len(), kept.rows);
    }
}
