//! Episodes: one run of actions from a start state into an output, and a
//! pool of threads running many (what `mjcontrol rollout` runs, through
//! [`rollout`](crate::rollout)).
//!
//! robosuite resets its environment between episodes (`env.reset()`, which
//! ends in `sim.reset()` and `sim.forward()`) and steps one environment at
//! a time; here an [`EpisodeSetup`] holds what every episode shares (the
//! compiled model, the config, the start state, the rate), checked once,
//! and [`run_pool`] runs [`Job`]s (an actions file and an output each) on
//! worker threads that each keep one [`MjSim`] for all their episodes.
//! Each job's output is a [`Sink`](crate::sink::Sink) and an [`Output`]
//! that [`EpisodeOutputs`] makes (a trace file, say); the rollout's
//! policy (traces named after their actions files, shards, the manifest)
//! is [`rollout`](crate::rollout)'s.
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::episodes::{run_pool, EpisodeSetup, EpisodeStart, Job, PoolOptions, StartState};
//! use mjcontrol::files::Existing;
//! use mjcontrol::sink::TraceFile;
//! use mjcontrol::MjModel;
//!
//! let dir = std::env::temp_dir().join(format!("mjcontrol-episodes-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let model = MjModel::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! let config = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?;
//! let start = EpisodeStart {
//!     state: StartState::Keyframe("home".into()),
//!     ..EpisodeStart::default()
//! };
//! let setup = EpisodeSetup::new(model, config, start)?;
//! let jobs: Vec<Job> = (0..3)
//!     .map(|k| {
//!         let actions = dir.join(format!("ep{k}.csv"));
//!         std::fs::write(&actions, format!("{k},0,0,0,0,0,0.1\n").repeat(4)).unwrap();
//!         Job { trace: dir.join(format!("trace{k}.csv")), actions }
//!     })
//!     .collect();
//! let options = PoolOptions { threads: 2, ..PoolOptions::default() };
//! // Each job's output: its trace file.
//! let traces = |job: &Job| Ok(TraceFile::new(&job.trace, Existing::ReplaceFile));
//! let run = run_pool(&setup, &jobs, &options, &traces, |_, ()| {}, |_progress| {})?;
//! assert_eq!(run.progress.done, 3);
//! assert!(dir.join("trace2.csv").is_file());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Sims reused
//!
//! `mj_makeData` on a robosuite scene is expensive: its MJCF asks
//! `njmax = nconmax = 5000`, which MuJoCo 2.2.2 turns into a 291 MB buffer
//! (robosuite's PandaOmron Lift scene) and a 1 GB stack per `mjData`,
//! allocated and paged in afresh by every new one, and `mj_resetData`
//! clears that whole buffer. A worker therefore makes its sim once, and
//! before each episode restores the snapshot ([`State`]) of the start
//! state that was made when the setup was checked (`time`, `qpos`,
//! `qvel`, `act`, `ctrl`, warm start, mocap poses, `userdata`, applied
//! forces; a poisoned sim is `mj_resetData`-ed first), clears the sim's
//! warning log, runs `mj_forward` and builds a fresh [`ControlLoop`] (for
//! a [`StartState::Snapshot`], with the snapshot's controller states).
//! Everything else in `mjData` is what every step computes before it
//! reads it. A trace is byte for byte the trace of the same episode on a
//! fresh sim, whichever episodes ran on that sim before (failed ones
//! included), in whatever order and on however many threads (tested).
//!
//! # Failures
//!
//! A failed episode is its own result and the others run on: its actions
//! file unreadable, a MuJoCo error, an output that cannot be written, a
//! panic in a controller, a sink or the output's factory
//! ([`Error::Panicked`]). A panic elsewhere (in a report, or in the
//! progress callback) is resumed on the calling thread once every worker
//! is back.
//!
//! [`State`]: crate::sim::State
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex, PoisonError};
use std::time::Duration;

use crate::config::ControllerConfig;
use crate::control_loop::ControlLoop;
use crate::engine::catch_panic;
use crate::engine::pool::Pool;
use crate::engine::start::{Keep, Start};
use crate::error::{Error, Result, Runner};
use crate::files::ActionsFile;
use crate::replay::{run_into, IntoActions, TraceOptions, TraceRunError, TracedRun};
use crate::sim::{Arena, ArenaSize, MjModel, MjSim};
use crate::sink::{Output, TraceFile};

pub use crate::engine::start::{check_start_state, StartState};

/// How every episode starts and runs.
#[derive(Debug, Clone, Default)]
pub struct EpisodeStart {
    /// The start state.
    pub state: StartState,
    /// Policy steps per second (`None`: the parts' `policy_freq`), as
    /// [`ControllerConfig::build_loop`]'s `control_freq`.
    pub control_freq: Option<f64>,
    /// Accept steps in which MuJoCo dropped contacts or constraints
    /// ([`MjSim::set_allow_dropped_contacts`]).
    pub allow_dropped_contacts: bool,
}

/// What every episode of a run shares: the compiled model (shared by the
/// episodes' sims), the config and the start, checked once.
///
/// `Sync`: the workers of [`run_pool`] share it.
pub struct EpisodeSetup {
    model: Arc<MjModel>,
    config: ControllerConfig,
    start: EpisodeStart,
    substeps: usize,
    action_dim: usize,
    skipped: Vec<String>,
    /// The sim [`new`](Self::new) checked the setup on, for the first
    /// [`sim`](Self::sim) to take (one `mj_makeData` saved).
    spare: Mutex<Option<MjSim>>,
    /// The start state and the reset by snapshot that returns to it.
    reset: Start,
}

impl std::fmt::Debug for EpisodeSetup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EpisodeSetup")
            .field("start", &self.start)
            .field("substeps", &self.substeps)
            .field("action_dim", &self.action_dim)
            .field("skipped", &self.skipped)
            .finish_non_exhaustive()
    }
}

impl EpisodeSetup {
    /// Makes a sim of `model`, puts it at the start state and builds the
    /// loop once: an error every episode would meet (a bad config,
    /// keyframe, start state or rate) is found here, before any trace is
    /// created.
    pub fn new(
        model: impl Into<Arc<MjModel>>,
        config: ControllerConfig,
        start: EpisodeStart,
    ) -> Result<EpisodeSetup> {
        let mut setup = EpisodeSetup {
            model: model.into(),
            config,
            substeps: 0,
            action_dim: 0,
            skipped: Vec::new(),
            spare: Mutex::new(None),
            reset: Start::new(start.state.clone(), Keep::AfterForward),
            start,
        };
        let mut sim = setup.new_sim()?;
        let control = setup.prepare(&mut sim)?;
        setup.substeps = control.substeps();
        setup.action_dim = control.action_dim();
        setup.skipped = (setup.config.absent_parts(&sim).into_iter())
            .map(str::to_owned)
            .collect();
        setup.spare = Mutex::new(Some(sim));
        Ok(setup)
    }

    /// This setup with its sims' arena sized as `arena` says (see
    /// [`sim::arena`](crate::sim::arena)): the model's own, a size, or
    /// [`Arena::Fit`]: fitted ([`ArenaSize::fitted`]) to what `warm_up`
    /// used, an episode of those actions run once on the model's own
    /// arena with nothing written (use the first episode's). The setup is
    /// then checked again on the new arena. The model is resized in place
    /// when this setup holds it alone, copied otherwise.
    ///
    /// Errors: as [`new`](Self::new), and the warm-up's own (an episode
    /// that fails on the model's own arena fails here).
    pub fn with_arena<A: AsRef<[f64]>>(
        self,
        arena: Arena,
        warm_up: impl IntoIterator<Item = A>,
    ) -> Result<EpisodeSetup> {
        let own = self.model.arena();
        let size = match arena.size(own) {
            Some(size) => size,
            None => ArenaSize::fitted(self.warm_up(warm_up)?, own),
        };
        if size == own {
            return Ok(self);
        }
        let EpisodeSetup {
            model,
            config,
            start,
            spare,
            ..
        } = self;
        drop(spare);
        let model = match Arc::try_unwrap(model) {
            Ok(mut model) => {
                model.set_arena(size)?;
                model
            }
            Err(shared) => shared.with_arena(size)?,
        };
        EpisodeSetup::new(model, config, start)
    }

    /// Runs `actions` as an episode on a sim of this setup, writing
    /// nothing, and says how much of the arena it used
    /// ([`MjSim::arena_used`]).
    pub fn warm_up<A: AsRef<[f64]>>(
        &self,
        actions: impl IntoIterator<Item = A>,
    ) -> Result<ArenaSize> {
        let mut sim = self.sim()?;
        let mut control = self.prepare(&mut sim)?;
        for action in actions {
            control.policy_step(&mut sim, action.as_ref())?;
        }
        Ok(sim.arena_used())
    }

    /// The shared compiled model.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }
    /// The config every episode's loop is built from.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }
    /// How every episode starts.
    pub fn start(&self) -> &EpisodeStart {
        &self.start
    }
    /// Physics substeps per policy step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// Values per action row.
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// The parts of the config the model does not have (skipped, as
    /// robosuite skips them).
    pub fn skipped_parts(&self) -> &[String] {
        &self.skipped
    }

    /// A sim for episodes: the one [`new`](Self::new) checked the setup on
    /// the first time, a new one (`mj_makeData`) after that. Keep it for
    /// all your episodes: [`run`](Self::run) resets it.
    pub fn sim(&self) -> Result<MjSim> {
        let spare = self
            .spare
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        match spare {
            Some(sim) => Ok(sim),
            None => self.new_sim(),
        }
    }

    fn new_sim(&self) -> Result<MjSim> {
        let mut sim = MjSim::new(Arc::clone(&self.model))?;
        sim.set_allow_dropped_contacts(self.start.allow_dropped_contacts);
        Ok(sim)
    }

    /// Puts `sim` at the start state and builds a fresh loop on it: an
    /// episode's beginning. The state is the snapshot ([`State`]) of what
    /// the start state made when the setup was checked, restored (then
    /// the sim's warning log cleared and `mj_forward`): the same state,
    /// bit for bit, without clearing all of `mjData`'s buffer as
    /// `mj_resetData` does (most of a robosuite scene's 291 MB go to
    /// constraint and contact space that every step writes before it
    /// reads). A [`StartState::Snapshot`] gives the loop its controllers'
    /// states too.
    ///
    /// [`State`]: crate::sim::State
    pub fn prepare(&self, sim: &mut MjSim) -> Result<ControlLoop> {
        sim.model().check_id(self.model.id())?;
        self.reset.reset(sim, |_| Ok(()))?;
        let mut control = self.config.build_loop(sim, self.start.control_freq)?;
        self.reset.reset_loop(sim, &mut control, true)?;
        Ok(control)
    }

    /// One episode into the trace at `trace`: [`run_into`](Self::run_into)
    /// a [`TraceFile`], with `options`' [`Existing`](crate::files::Existing)
    /// and stop.
    // A run fails once, at its end: the error's size costs nothing.
    #[allow(clippy::result_large_err)]
    pub fn run(
        &self,
        sim: &mut MjSim,
        actions: impl IntoActions,
        trace: &Path,
        options: TraceOptions,
    ) -> EpisodeResult {
        let output = TraceFile::new(trace, options.existing);
        self.run_into(sim, actions, output, options.stop)
    }

    /// One episode: `sim` prepared ([`prepare`](Self::prepare)), then
    /// `actions` run through the loop into `output` (as
    /// [`replay::run_into`](crate::replay::run_into): put in place, or kept as its
    /// `.partial`), `stop` asked before every policy step. A failed
    /// preparation is a [`TraceRunError::Trace`]: nothing ran and no file
    /// was made.
    // A run fails once, at its end: the error's size costs nothing.
    #[allow(clippy::result_large_err)]
    pub fn run_into<O: Output>(
        &self,
        sim: &mut MjSim,
        actions: impl IntoActions,
        output: O,
        stop: Option<&dyn Fn() -> bool>,
    ) -> EpisodeResult {
        // A panic in a user's controller fails this episode only, here or
        // in the run (see the engine's panic policy).
        let mut control = catch_panic("building the controllers", || self.prepare(sim))
            .map_err(TraceRunError::Trace)?;
        run_into(sim, &mut control, actions, output, stop)
    }
}

/// What an episode came to: the output in place, or how it failed or
/// stopped (with what its `.partial` keeps).
pub type EpisodeResult = std::result::Result<TracedRun, TraceRunError>;

/// One episode of a pool: its actions file and its trace (or the path of
/// whatever output [`EpisodeOutputs`] makes of it). [`rollout`] names a
/// rollout's traces after their actions files (`Job::in_dir`).
///
/// [`rollout`]: crate::rollout
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The actions CSV (see [`read_actions`](crate::files::read_actions)).
    pub actions: PathBuf,
    /// The trace to write (as `TRACE.partial` until it succeeds).
    pub trace: PathBuf,
}

/// Where a pool's episodes go, on the worker thread that runs each: the
/// job's output (a [`Sink`](crate::sink::Sink) and an [`Output`]: a
/// [`TraceFile`], a dataset writer's episode, a buffer), and the report of
/// how it ended that the calling thread is handed (a manifest line, say;
/// `()` for none). Made on the worker, so that the work it takes (a
/// trace's sha256, say) runs in parallel.
///
/// A closure `Fn(&Job) -> Result<O>` is the outputs that report nothing:
///
/// ```
/// use mjcontrol::episodes::{EpisodeOutputs, Job};
/// use mjcontrol::files::Existing;
/// use mjcontrol::sink::TraceFile;
///
/// fn check(_: &impl EpisodeOutputs) {}
/// check(&|job: &Job| Ok(TraceFile::new(&job.trace, Existing::Refuse)));
/// ```
pub trait EpisodeOutputs: Sync {
    /// Each episode's output.
    type Output: Output;
    /// What the calling thread is handed as each episode ends.
    type Report: Send;

    /// The output of `job`, made as its episode starts (it creates nothing
    /// before [`episode_start`](crate::sink::Sink::episode_start)). An
    /// error fails the episode before it runs.
    fn output(&self, job: &Job) -> Result<Self::Output>;

    /// The report of `job`'s `result`, made right after its episode.
    fn report(&self, job: &Job, result: &EpisodeResult) -> Self::Report;
}

impl<O: Output, F: Fn(&Job) -> Result<O> + Sync> EpisodeOutputs for F {
    type Output = O;
    type Report = ();
    fn output(&self, job: &Job) -> Result<O> {
        self(job)
    }
    fn report(&self, _: &Job, _: &EpisodeResult) {}
}

/// How [`run_pool`] runs.
pub struct PoolOptions<'a> {
    /// Worker threads (at least 1; never more are started than there are
    /// jobs).
    pub threads: usize,
    /// Asked before every policy step and before each episode: once it
    /// returns `true`, running episodes stop at a policy step (keeping
    /// their rows; [`TraceRunError::Interrupted`]) and no other starts
    /// (e.g. a flag a signal handler sets).
    pub stop: Option<&'a (dyn Fn() -> bool + Sync)>,
    /// How often the progress callback is called while nothing ends
    /// (it is also called each time an episode ends).
    pub report_every: Duration,
}

impl Default for PoolOptions<'_> {
    fn default() -> Self {
        PoolOptions {
            threads: 1,
            stop: None,
            report_every: Duration::from_secs(1),
        }
    }
}

impl PoolOptions<'_> {
    /// Fails unless the options can work (at least 1 thread).
    pub(crate) fn check(&self) -> std::result::Result<(), PoolError> {
        if self.threads == 0 {
            return Err(PoolError::Options(Error::RunOptions {
                runner: Runner::EpisodePool,
                reason: "0 threads cannot run it; ask for at least one".to_owned(),
            }));
        }
        Ok(())
    }
}

impl std::fmt::Debug for PoolOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PoolOptions")
            .field("threads", &self.threads)
            .field("stop", &self.stop.map(|_| "Fn() -> bool"))
            .field("report_every", &self.report_every)
            .finish()
    }
}

/// How far a pool is: what its progress callback sees.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PoolProgress {
    /// Episodes in the pool.
    pub total: usize,
    /// Episodes that finished, their traces in place.
    pub done: usize,
    /// Episodes that failed.
    pub failed: usize,
    /// Episodes that the stop request stopped at a policy step.
    pub stopped: usize,
    /// Episodes whose actions were read.
    pub read: usize,
    /// Substeps of the policy steps begun (counted a policy step at a
    /// time, never per substep).
    pub substeps: u64,
    /// Substeps the episodes whose actions were read run in all.
    pub planned_substeps: u64,
}

/// What a pool ran.
#[derive(Debug)]
pub struct PoolRun {
    /// Each job's result, in job order; `None` for those not started (after
    /// a stop).
    pub results: Vec<Option<EpisodeResult>>,
    /// The counts at the end.
    pub progress: PoolProgress,
    /// The worker threads that ran.
    pub threads: usize,
}

/// How a pool ([`run_pool`], or a [rollout](crate::rollout::run_rollout))
/// failed before any episode ran.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PoolError {
    /// The options cannot work (0 threads).
    #[error(transparent)]
    Options(Error),
    /// The rollout's manifest could not be created.
    #[error(transparent)]
    Manifest(Error),
    /// A manifest was asked for and a job's actions file or trace has a
    /// name that is not UTF-8: the manifest (JSON, which is UTF-8) could
    /// not name it exactly.
    #[error(
        "the file name {} is not UTF-8, so the manifest cannot name it exactly; rename it \
         (no episode ran)",
        path.display()
    )]
    NotUtf8 {
        /// The actions file or trace.
        path: PathBuf,
    },
    /// A worker thread could not be started (a process or memory limit).
    #[error("cannot start worker thread {worker} of {threads} ({source}); no episode ran")]
    Thread {
        /// Which, from 1.
        worker: usize,
        /// How many were asked for.
        threads: usize,
        /// The operating system's error.
        source: std::io::Error,
    },
}

/// What the workers count, read by the progress reports.
#[derive(Default)]
struct Counters {
    substeps: AtomicU64,
    planned: AtomicU64,
    read: AtomicUsize,
}

/// What a worker sends back for job `i`: its result and its report.
type Ended<R> = (usize, EpisodeResult, R);

/// One worker of the pool: its sim (made on its first episode, kept for
/// the others), and where it sends what ended (dropped when it stops, so
/// that the channel closes when every worker has).
struct EpisodeWorker<R> {
    sim: Option<MjSim>,
    ended: Option<mpsc::Sender<Ended<R>>>,
}

impl<R> Default for EpisodeWorker<R> {
    fn default() -> Self {
        EpisodeWorker {
            sim: None,
            ended: None,
        }
    }
}

/// Runs `jobs` on `options.threads` worker threads (the engine's pool),
/// each taking the next job in turn and keeping one sim for all its
/// episodes (reset per episode; see the [module docs](self)). Each
/// episode reads its actions file and runs it as
/// [`EpisodeSetup::run_into`] on the worker's sim, into the output
/// `outputs` makes of its job; the report `outputs` makes of its result is
/// handed to `ended(job index, report)` on the calling thread, in the
/// order the episodes end. `progress` is called on the calling thread each
/// time an episode ends and every [`PoolOptions::report_every`].
///
/// A failed episode is its result; the others go on (see
/// [Failures](self#failures)). A worker that cannot make its sim (out of
/// memory, say) fails the episode it took with that error and takes no
/// more; if none can, the episodes no worker took have no result (`None`,
/// as after a stop).
///
/// Errors, before any episode runs: 0 threads, a worker thread that
/// cannot be started.
pub fn run_pool<E: EpisodeOutputs>(
    setup: &EpisodeSetup,
    jobs: &[Job],
    options: &PoolOptions,
    outputs: &E,
    mut ended: impl FnMut(usize, E::Report),
    mut progress: impl FnMut(&PoolProgress),
) -> std::result::Result<PoolRun, PoolError> {
    options.check()?;
    let threads = options.threads.min(jobs.len()).max(1);
    let stop = || options.stop.is_some_and(|stop| stop());
    let counters = Counters::default();
    let mut results: Vec<Option<EpisodeResult>> = jobs.iter().map(|_| None).collect();
    let mut state = PoolProgress {
        total: jobs.len(),
        ..PoolProgress::default()
    };
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<Ended<E::Report>>();
    let mut workers: Vec<EpisodeWorker<E::Report>> = (0..threads)
        .map(|_| EpisodeWorker {
            sim: None,
            ended: Some(sender.clone()),
        })
        .collect();
    drop(sender);
    let (next, counters, stop) = (&next, &counters, &stop);
    std::thread::scope(|scope| {
        let work = move |_: usize, worker: &mut EpisodeWorker<E::Report>| {
            let Some(sender) = worker.ended.take() else {
                return;
            };
            while !stop() {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                // A worker that cannot make its sim (memory, say) fails
                // the episode it took and takes no more: the others run
                // the rest.
                let (result, lost) = match worker_sim(setup, &mut worker.sim) {
                    // A panic the run did not catch (reading the actions,
                    // making the output) fails this episode only.
                    Ok(sim) => match catch_panic("the episode", || {
                        Ok(episode(setup, sim, job, outputs, stop, counters))
                    }) {
                        Ok(result) => (result, false),
                        Err(error) => (Err(TraceRunError::Trace(error)), false),
                    },
                    Err(error) => (Err(TraceRunError::Trace(error)), true),
                };
                let report = outputs.report(job, &result);
                if sender.send((i, result, report)).is_err() || lost {
                    break;
                }
            }
        };
        let pool = Pool::start_scoped(scope, threads, "mjcontrol-episodes", work).map_err(
            |(k, source)| PoolError::Thread {
                worker: k + 1,
                threads,
                source,
            },
        )?;
        pool.run(&mut workers, || loop {
            match receiver.recv_timeout(options.report_every) {
                Ok((i, result, report)) => {
                    match &result {
                        Ok(_) => state.done += 1,
                        Err(TraceRunError::Interrupted { .. }) => state.stopped += 1,
                        Err(_) => state.failed += 1,
                    }
                    ended(i, report);
                    results[i] = Some(result);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            state.read = counters.read.load(Ordering::Relaxed);
            state.substeps = counters.substeps.load(Ordering::Relaxed);
            state.planned_substeps = counters.planned.load(Ordering::Relaxed);
            progress(&state);
        });
        Ok(())
    })?;
    Ok(PoolRun {
        results,
        progress: state,
        threads,
    })
}

/// The worker's sim, made on its first episode.
fn worker_sim<'s>(setup: &EpisodeSetup, sim: &'s mut Option<MjSim>) -> Result<&'s mut MjSim> {
    match sim {
        Some(sim) => Ok(sim),
        None => Ok(sim.insert(setup.sim()?)),
    }
}

/// One job on a worker's sim: its actions read, its output made, then
/// run.
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
fn episode<E: EpisodeOutputs>(
    setup: &EpisodeSetup,
    sim: &mut MjSim,
    job: &Job,
    outputs: &E,
    stop: &(dyn Fn() -> bool + Sync),
    counters: &Counters,
) -> EpisodeResult {
    let actions =
        ActionsFile::open(&job.actions, setup.action_dim).map_err(TraceRunError::Trace)?;
    let substeps = setup.substeps as u64;
    counters
        .planned
        .fetch_add(actions.rows() as u64 * substeps, Ordering::Relaxed);
    counters.read.fetch_add(1, Ordering::Relaxed);
    let stop_or_count = || {
        if stop() {
            return true;
        }
        counters.substeps.fetch_add(substeps, Ordering::Relaxed);
        false
    };
    let output = outputs.output(job).map_err(TraceRunError::Trace)?;
    let actions = actions.stream().map_err(TraceRunError::Trace)?;
    setup.run_into(sim, actions, output, Some(&stop_or_count))
}
