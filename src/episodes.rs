//! Episodes: one run of actions from a start state into a trace, and a
//! pool of threads running many (what `mjcontrol rollout` runs).
//!
//! robosuite resets its environment between episodes (`env.reset()`, which
//! ends in `sim.reset()` and `sim.forward()`) and steps one environment at
//! a time; here an [`EpisodeSetup`] holds what every episode shares (the
//! compiled model, the config, the start state, the rate), checked once,
//! and [`run_pool`] runs [`Job`]s (an actions file and a trace each) on
//! worker threads that each keep one [`MjSim`] for all their episodes.
//! As `mjcontrol rollout` does, [`RolloutJobs`] names each job's trace
//! after its actions file (refusing two with one trace), [`Shard`] picks
//! a shard's episodes and [`manifest_path`] names its manifest.
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::episodes::{run_pool, EpisodeSetup, EpisodeStart, Job, PoolOptions, StartState};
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
//! let options = PoolOptions {
//!     threads: 2,
//!     manifest: Some(dir.join("manifest.jsonl")),
//!     existing: mjcontrol::files::Existing::ReplaceFile,
//!     ..PoolOptions::default()
//! };
//! let run = run_pool(&setup, &jobs, &options, |_progress| {})?;
//! assert_eq!(run.progress.done, 3);
//! let manifest = std::fs::read_to_string(dir.join("manifest.jsonl"))?;
//! assert_eq!(manifest.lines().count(), 3);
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
//! state that [`StartState::apply`] made when the setup was checked
//! (`time`, `qpos`, `qvel`, `act`, `ctrl`, warm start, mocap poses,
//! `userdata`, applied forces; a poisoned sim is `mj_resetData`-ed first),
//! clears the sim's warning log, runs `mj_forward` and builds a fresh
//! [`ControlLoop`]. Everything else in `mjData` is what every step
//! computes before it reads it. A trace is byte for byte the trace of the
//! same episode on a fresh sim, whichever episodes ran on that sim before
//! (failed ones included), in whatever order and on however many threads
//! (tested).
//!
//! # The manifest
//!
//! With [`PoolOptions::manifest`], the pool writes one JSON object a line
//! per episode ([`ManifestEntry`]), appended as each episode ends (in the
//! order they end), each line with one write, to `MANIFEST.partial`,
//! renamed to `MANIFEST` when the pool ends. A process killed meanwhile
//! leaves the `.partial` with whole lines, one per episode that ended.
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::ffi::OsString;
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex, PoisonError, RwLock};
use std::time::Duration;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::config::ControllerConfig;
use crate::control_loop::ControlLoop;
use crate::engine::catch_panic;
use crate::error::{Error, Result};
use crate::files::{create_partial, read_actions, Existing, Partial};
use crate::replay::{run_traced_with, TraceOptions, TraceRunError, TracedRun};
use crate::sim::{MjModel, MjSim, State};

/// The state every episode starts from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum StartState {
    /// The model's defaults (`mj_resetData`: `qpos0`, zero velocities,
    /// controls and activations).
    #[default]
    ModelDefaults,
    /// A keyframe of the model, by name (`mj_resetDataKeyframe`).
    Keyframe(String),
}

impl StartState {
    /// Puts `sim` at this state: `mj_resetData` or `mj_resetDataKeyframe`
    /// (which clear all of `mjData`'s buffer, the poisoned mark and
    /// MuJoCo's warning counters), the sim's warning log cleared, the
    /// state checked ([`check_start_state`]) and `mj_forward`. A sim that
    /// ran an episode before is then indistinguishable from a fresh one.
    ///
    /// Errors: an unknown keyframe ([`Error::NotFound`], listing the
    /// model's), a non-finite number in the state
    /// ([`Error::NonFiniteStart`]), a MuJoCo error.
    pub fn apply(&self, sim: &mut MjSim) -> Result<()> {
        match self {
            StartState::ModelDefaults => sim.reset()?,
            StartState::Keyframe(key) => sim.reset_to_keyframe(key.as_str())?,
        }
        sim.clear_warnings();
        check_start_state(sim, self)?;
        sim.forward()
    }

    /// What the state is, as errors name it: `keyframe "home"` or `the
    /// model's initial state`.
    pub fn describe(&self) -> String {
        match self {
            StartState::ModelDefaults => "the model's initial state".to_owned(),
            StartState::Keyframe(key) => format!("keyframe {key:?}"),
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
    /// The start state as [`StartState::apply`] left it, which
    /// [`prepare`](Self::prepare) restores.
    start_state: Option<State>,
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
            start,
            substeps: 0,
            action_dim: 0,
            skipped: Vec::new(),
            spare: Mutex::new(None),
            start_state: None,
        };
        let mut sim = setup.new_sim()?;
        let control = setup.prepare(&mut sim)?;
        setup.start_state = Some(sim.state());
        setup.substeps = control.substeps();
        setup.action_dim = control.action_dim();
        setup.skipped = (setup.config.absent_parts(&sim).into_iter())
            .map(str::to_owned)
            .collect();
        setup.spare = Mutex::new(Some(sim));
        Ok(setup)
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
    /// [`StartState::apply`] made when the setup was checked, restored
    /// (then the sim's warning log cleared and `mj_forward`): the same
    /// state, bit for bit, without clearing all of `mjData`'s buffer as
    /// `mj_resetData` does (most of a robosuite scene's 291 MB go to
    /// constraint and contact space that every step writes before it
    /// reads).
    pub fn prepare(&self, sim: &mut MjSim) -> Result<ControlLoop> {
        sim.model().check_id(self.model.id())?;
        match &self.start_state {
            Some(state) => {
                sim.restore_state(state)?;
                sim.clear_warnings();
                sim.forward()?;
            }
            None => self.start.state.apply(sim)?,
        }
        self.config.build_loop(sim, self.start.control_freq)
    }

    /// One episode: `sim` prepared ([`prepare`](Self::prepare)), then
    /// `actions` run through the loop into the trace at `trace` (as
    /// [`run_traced_with`], with its options). A failed preparation is a
    /// [`TraceRunError::Trace`]: nothing ran and no file was made.
    // A run fails once, at its end: the error's size costs nothing.
    #[allow(clippy::result_large_err)]
    pub fn run<A: AsRef<[f64]>>(
        &self,
        sim: &mut MjSim,
        actions: impl IntoIterator<Item = A>,
        trace: &Path,
        options: TraceOptions,
    ) -> std::result::Result<TracedRun, TraceRunError> {
        // A panic in a user's controller fails this episode only, here or
        // in the run (see the engine's panic policy).
        let mut control = catch_panic("building the controllers", || self.prepare(sim))
            .map_err(TraceRunError::Trace)?;
        run_traced_with(sim, &mut control, actions, trace, options)
    }
}

/// One episode of a pool: its actions file and its trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The actions CSV (see [`read_actions`]).
    pub actions: PathBuf,
    /// The trace to write (as `TRACE.partial` until it succeeds).
    pub trace: PathBuf,
}

impl Job {
    /// The job of the actions file `actions` (`STEM.csv`) with its trace in
    /// `dir`: `dir/STEM.csv`, as `mjcontrol rollout --out DIR` names it.
    /// robosuite has no counterpart (it writes no traces).
    pub fn in_dir(actions: &Path, dir: &Path) -> Job {
        let mut name = actions.file_stem().unwrap_or_default().to_owned();
        name.push(".csv");
        Job {
            actions: actions.to_owned(),
            trace: dir.join(name),
        }
    }
}

/// The jobs of a rollout into one directory, added an actions file at a
/// time: each trace named by [`Job::in_dir`], and no two of them the same
/// file (`mjcontrol rollout --actions ... --out DIR`).
#[derive(Debug, Clone)]
pub struct RolloutJobs {
    dir: PathBuf,
    jobs: Vec<Job>,
    /// Each actions file's stem, and its job's index: the stem names the
    /// trace.
    by_stem: HashMap<OsString, usize>,
}

impl RolloutJobs {
    /// No jobs yet; their traces will be in `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> RolloutJobs {
        RolloutJobs {
            dir: dir.into(),
            jobs: Vec::new(),
            by_stem: HashMap::new(),
        }
    }

    /// Adds the job of `actions`, unless its trace would be the trace of
    /// an actions file added before (the same path again, or another with
    /// the same stem): then nothing is added.
    pub fn push(&mut self, actions: PathBuf) -> std::result::Result<(), TraceClash> {
        let stem = actions
            .file_stem()
            .unwrap_or(actions.as_os_str())
            .to_owned();
        match self.by_stem.get(&stem) {
            Some(&k) if self.jobs[k].actions == actions => Err(TraceClash::GivenTwice(actions)),
            Some(&k) => Err(TraceClash::SameStem {
                first: self.jobs[k].actions.clone(),
                second: actions,
            }),
            None => {
                self.by_stem.insert(stem, self.jobs.len());
                self.jobs.push(Job::in_dir(&actions, &self.dir));
                Ok(())
            }
        }
    }

    /// The jobs, in the order they were added.
    pub fn jobs(&self) -> &[Job] {
        &self.jobs
    }

    /// The jobs, in the order they were added.
    pub fn into_jobs(self) -> Vec<Job> {
        self.jobs
    }
}

/// Why [`RolloutJobs::push`] refused an actions file: its trace would be
/// another's.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum TraceClash {
    /// The same actions file given twice.
    GivenTwice(PathBuf),
    /// Two actions files with one stem (`a/ep.csv`, `b/ep.csv`): both
    /// traces would be `DIR/STEM.csv`.
    SameStem {
        /// The one added first.
        first: PathBuf,
        /// The one refused.
        second: PathBuf,
    },
}

impl std::fmt::Display for TraceClash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TraceClash::GivenTwice(actions) => {
                write!(f, "the actions file {} is given twice", actions.display())
            }
            TraceClash::SameStem { first, second } => write!(
                f,
                "the actions files {} and {} have the same stem: their traces would both be \
                 {}.csv; rename one",
                first.display(),
                second.display(),
                Path::new(second.file_stem().unwrap_or_default()).display()
            ),
        }
    }
}

impl std::error::Error for TraceClash {}

/// One shard of a rollout split `count` ways: the episodes at positions
/// `index`, `index + count`, `index + 2 count`, ... of the sorted list, so
/// that the tasks of a job array, each running the same command with its
/// own index, run every episode once (`mjcontrol rollout --shard I/N`;
/// robosuite has no counterpart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count`; `None` unless `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        (index < count).then_some(Shard { index, count })
    }

    /// Which shard, from 0.
    pub fn index(self) -> usize {
        self.index
    }

    /// How many shards there are.
    pub fn count(self) -> usize {
        self.count
    }

    /// This shard's items of `all` (every episode, in the sorted order all
    /// shards share).
    pub fn select<T>(self, all: &[T]) -> impl Iterator<Item = &T> {
        all.iter().skip(self.index).step_by(self.count)
    }
}

/// `I/N`, as `--shard` takes it.
impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The manifest of a rollout into `dir`: `dir/manifest.jsonl`, or for
/// shard I of N `dir/manifest-I-of-N.jsonl`, so that shards may share
/// `dir` (`mjcontrol rollout`'s [`PoolOptions::manifest`]).
pub fn manifest_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        None => dir.join("manifest.jsonl"),
        Some(Shard { index, count }) => dir.join(format!("manifest-{index}-of-{count}.jsonl")),
    }
}

/// How [`run_pool`] runs.
pub struct PoolOptions<'a> {
    /// Worker threads (at least 1; never more are started than there are
    /// jobs).
    pub threads: usize,
    /// What a finished trace (and the manifest) may replace.
    pub existing: Existing,
    /// Asked before every policy step and before each episode: once it
    /// returns `true`, running episodes stop at a policy step (keeping
    /// their rows; [`TraceRunError::Interrupted`]) and no other starts
    /// (e.g. a flag a signal handler sets).
    pub stop: Option<&'a (dyn Fn() -> bool + Sync)>,
    /// Where to write the manifest (see the [module docs](self)), `None`
    /// for none. Its `trace` paths are relative to its directory.
    pub manifest: Option<PathBuf>,
    /// How often the progress callback is called while nothing ends
    /// (it is also called each time an episode ends).
    pub report_every: Duration,
}

impl Default for PoolOptions<'_> {
    fn default() -> Self {
        PoolOptions {
            threads: 1,
            existing: Existing::Refuse,
            stop: None,
            manifest: None,
            report_every: Duration::from_secs(1),
        }
    }
}

impl std::fmt::Debug for PoolOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PoolOptions")
            .field("threads", &self.threads)
            .field("existing", &self.existing)
            .field("stop", &self.stop.map(|_| "Fn() -> bool"))
            .field("manifest", &self.manifest)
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
    pub results: Vec<Option<std::result::Result<TracedRun, TraceRunError>>>,
    /// The counts at the end.
    pub progress: PoolProgress,
    /// The worker threads that ran.
    pub threads: usize,
    /// The manifest, if one was asked for: its path, or why it could not
    /// be written (the episodes ran all the same).
    pub manifest: Option<Result<PathBuf>>,
}

/// How [`run_pool`] failed before any episode ran.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PoolError {
    /// The options cannot work (0 threads).
    #[error(transparent)]
    Options(Error),
    /// The manifest could not be created.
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

/// One line of the manifest: an episode and what became of it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// The actions file's stem (`ep7` for `episodes/ep7.csv`).
    pub episode: String,
    /// The actions file, as given.
    pub actions: String,
    /// `ok`, or `failed` (a stopped episode included).
    pub status: ManifestStatus,
    /// The trace, relative to the manifest's directory: the finished
    /// trace, or for a failed episode its `.partial` with the rows so far
    /// (`null` if it left none).
    pub trace: Option<String>,
    /// The SHA-256 of that file, 64 lowercase hex digits (`null` with no
    /// file).
    pub sha256: Option<String>,
    /// Policy steps that ran (and are in the trace).
    pub policy_steps: usize,
    /// Substeps in the trace: its rows after the header.
    pub substeps: usize,
    /// Why it failed: the error and its causes on one line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// An episode's status in the manifest.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ManifestStatus {
    /// The trace is complete and in place.
    Ok,
    /// The episode failed or was stopped; `error` says why.
    Failed,
}

/// The SHA-256 of the file at `path`, as 64 lowercase hex digits.
pub fn sha256_file(path: &Path) -> Result<String> {
    let io = |source| Error::Io {
        action: "read for its sha256",
        path: path.to_owned(),
        source,
    };
    let mut file = File::open(path).map_err(io)?;
    let mut hasher = Sha256::new();
    let mut buffer = vec![0; 1 << 16];
    loop {
        match file.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) => hasher.update(&buffer[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io(e)),
        }
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

/// What the workers count, read by the progress reports.
#[derive(Default)]
struct Counters {
    substeps: AtomicU64,
    planned: AtomicU64,
    read: AtomicUsize,
}

/// The manifest being written: its `.partial`, one line per episode.
struct Manifest {
    path: PathBuf,
    dir: PathBuf,
    file: File,
    partial: Partial,
    existing: Existing,
    /// The first write that failed: no line is written after it.
    failed: Option<Error>,
}

impl Manifest {
    fn create(path: &Path, existing: Existing) -> Result<Manifest> {
        let (file, partial) = create_partial(path, existing)?;
        Ok(Manifest {
            path: path.to_owned(),
            dir: path.parent().map(Path::to_owned).unwrap_or_default(),
            file,
            partial,
            existing,
            failed: None,
        })
    }

    /// Appends `entry` as one line, in one write.
    fn append(&mut self, entry: &ManifestEntry) {
        if self.failed.is_some() {
            return;
        }
        let mut line = serde_json::to_string(entry).expect("a manifest entry serialises");
        line.push('\n');
        if let Err(source) = self.file.write_all(line.as_bytes()) {
            self.failed = Some(Error::Io {
                action: "write",
                path: self.partial.path().to_owned(),
                source,
            });
        }
    }

    /// Puts the manifest in place, unless a write failed.
    fn finish(self) -> Result<PathBuf> {
        if let Some(error) = self.failed {
            return Err(error);
        }
        drop(self.file);
        self.partial.put_in_place(&self.path, self.existing)?;
        Ok(self.path)
    }
}

/// The manifest line of `job`'s `result` (`trace` paths relative to `dir`).
fn manifest_entry(
    job: &Job,
    result: &std::result::Result<TracedRun, TraceRunError>,
    dir: &Path,
    substeps_per_step: usize,
) -> ManifestEntry {
    let (file, policy_steps, substeps) = match result {
        Ok(run) => (
            Some(run.path.clone()),
            run.summary.policy_steps,
            run.summary.substeps,
        ),
        Err(e) => {
            let kept = e.kept().filter(|k| k.exists);
            let rows = kept.map_or(0, |k| k.rows);
            let steps = match e {
                TraceRunError::Interrupted { policy_steps, .. } => *policy_steps,
                TraceRunError::Replay { policy_step, .. } => *policy_step,
                _ => rows / substeps_per_step.max(1),
            };
            (kept.map(|k| k.path.clone()), steps, rows)
        }
    };
    let (trace, sha256, hash_error) = match &file {
        Some(path) => match sha256_file(path) {
            Ok(sum) => (Some(relative(path, dir)), Some(sum), None::<String>),
            Err(e) => (Some(relative(path, dir)), None, Some(e.chain())),
        },
        None => (None, None, None),
    };
    let error = match result {
        Ok(_) => hash_error,
        Err(e) => Some(chain(e)),
    };
    ManifestEntry {
        episode: job
            .actions
            .file_stem()
            .unwrap_or(job.actions.as_os_str())
            .to_string_lossy()
            .into_owned(),
        actions: job.actions.display().to_string(),
        status: match (result, &error) {
            (Ok(_), None) => ManifestStatus::Ok,
            _ => ManifestStatus::Failed,
        },
        trace,
        sha256,
        policy_steps,
        substeps,
        error,
    }
}

/// `path` relative to `dir` when it is under it, else as it is.
fn relative(path: &Path, dir: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .to_string_lossy()
        .into_owned()
}

/// An error and its causes on one line, `outer: inner: ...`.
fn chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut cause = error.source();
    while let Some(e) = cause {
        text.push_str(": ");
        text.push_str(&e.to_string());
        cause = e.source();
    }
    text
}

/// What a worker sends back for job `i`.
type Ended = (
    usize,
    std::result::Result<TracedRun, TraceRunError>,
    Option<ManifestEntry>,
);

/// Runs `jobs` on `options.threads` worker threads, each taking the next
/// job in turn and keeping one sim for all its episodes (reset per
/// episode; see the [module docs](self)). Each episode reads its actions
/// file and runs it as [`EpisodeSetup::run`] on the worker's sim;
/// `progress` is called on the calling thread each time an episode ends
/// and every [`PoolOptions::report_every`].
///
/// A failed episode (its actions file unreadable, a MuJoCo error, a trace
/// that cannot be written, a panic in a controller: [`Error::Panicked`])
/// is its result; the others go on.
/// A worker that cannot make its sim (out of memory, say) fails the
/// episode it took with that error and takes no more; if none can, the
/// episodes no worker took have no result (`None`, as after a stop).
///
/// Errors, before any episode runs: 0 threads, a manifest that cannot be
/// created or asked with a file name that is not UTF-8 (it names every
/// file exactly, so such names are refused), a worker thread that cannot
/// be started.
pub fn run_pool(
    setup: &EpisodeSetup,
    jobs: &[Job],
    options: &PoolOptions,
    mut progress: impl FnMut(&PoolProgress),
) -> std::result::Result<PoolRun, PoolError> {
    if options.threads == 0 {
        return Err(PoolError::Options(Error::Incompatible {
            element: "the episode pool".to_owned(),
            reason: "0 threads cannot run it; ask for at least one".to_owned(),
        }));
    }
    if options.manifest.is_some() {
        let paths = jobs.iter().flat_map(|job| [&job.actions, &job.trace]);
        if let Some(path) = paths.into_iter().find(|p| p.to_str().is_none()) {
            return Err(PoolError::NotUtf8 { path: path.clone() });
        }
    }
    let threads = options.threads.min(jobs.len()).max(1);
    let mut manifest = match &options.manifest {
        Some(path) => Some(Manifest::create(path, options.existing).map_err(PoolError::Manifest)?),
        None => None,
    };
    let manifest_dir = manifest.as_ref().map(|m| m.dir.clone());
    let stop = || options.stop.is_some_and(|stop| stop());
    let counters = Counters::default();
    let mut results: Vec<Option<std::result::Result<TracedRun, TraceRunError>>> =
        jobs.iter().map(|_| None).collect();
    let mut state = PoolProgress {
        total: jobs.len(),
        ..PoolProgress::default()
    };
    let next = AtomicUsize::new(0);
    let (sender, receiver) = mpsc::channel::<Ended>();
    // Workers wait at the gate until all of them are started; if one
    // cannot be, the others end there without running an episode.
    let gate = RwLock::new(());
    let all_started = AtomicBool::new(false);
    let started = std::thread::scope(|scope| {
        let held = gate.write();
        for k in 0..threads {
            let sender = sender.clone();
            let (next, gate, all_started) = (&next, &gate, &all_started);
            let (counters, stop, dir) = (&counters, &stop, manifest_dir.as_deref());
            let worker = std::thread::Builder::new().spawn_scoped(scope, move || {
                drop(gate.read());
                if !all_started.load(Ordering::Acquire) {
                    return;
                }
                let mut sim = None;
                while !stop() {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    // A worker that cannot make its sim (memory, say) fails
                    // the episode it took and takes no more: the others
                    // run the rest.
                    let (result, lost) = match worker_sim(setup, &mut sim) {
                        Ok(sim) => {
                            let run = episode(setup, sim, job, options.existing, stop, counters);
                            (run, false)
                        }
                        Err(error) => (Err(TraceRunError::Trace(error)), true),
                    };
                    let entry = dir.map(|dir| manifest_entry(job, &result, dir, setup.substeps));
                    if sender.send((i, result, entry)).is_err() || lost {
                        break;
                    }
                }
            });
            if let Err(source) = worker {
                drop(held);
                return Err(PoolError::Thread {
                    worker: k + 1,
                    threads,
                    source,
                });
            }
        }
        all_started.store(true, Ordering::Release);
        drop(held);
        drop(sender);
        loop {
            match receiver.recv_timeout(options.report_every) {
                Ok((i, result, entry)) => {
                    match &result {
                        Ok(_) => state.done += 1,
                        Err(TraceRunError::Interrupted { .. }) => state.stopped += 1,
                        Err(_) => state.failed += 1,
                    }
                    if let (Some(manifest), Some(entry)) = (manifest.as_mut(), &entry) {
                        manifest.append(entry);
                    }
                    results[i] = Some(result);
                }
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => break,
            }
            state.read = counters.read.load(Ordering::Relaxed);
            state.substeps = counters.substeps.load(Ordering::Relaxed);
            state.planned_substeps = counters.planned.load(Ordering::Relaxed);
            progress(&state);
        }
        Ok(())
    });
    if let Err(e) = started {
        if let Some(manifest) = manifest {
            manifest.partial.remove();
        }
        return Err(e);
    }
    Ok(PoolRun {
        results,
        progress: state,
        threads,
        manifest: manifest.map(Manifest::finish),
    })
}

/// The worker's sim, made on its first episode.
fn worker_sim<'s>(setup: &EpisodeSetup, sim: &'s mut Option<MjSim>) -> Result<&'s mut MjSim> {
    match sim {
        Some(sim) => Ok(sim),
        None => Ok(sim.insert(setup.sim()?)),
    }
}

/// One job on a worker's sim: its actions read, then run.
#[allow(clippy::result_large_err)]
fn episode(
    setup: &EpisodeSetup,
    sim: &mut MjSim,
    job: &Job,
    existing: Existing,
    stop: &(dyn Fn() -> bool + Sync),
    counters: &Counters,
) -> std::result::Result<TracedRun, TraceRunError> {
    let actions = read_actions(&job.actions, setup.action_dim).map_err(TraceRunError::Trace)?;
    let substeps = setup.substeps as u64;
    counters
        .planned
        .fetch_add(actions.len() as u64 * substeps, Ordering::Relaxed);
    counters.read.fetch_add(1, Ordering::Relaxed);
    let stop_or_count = || {
        if stop() {
            return true;
        }
        counters.substeps.fetch_add(substeps, Ordering::Relaxed);
        false
    };
    let options = TraceOptions {
        existing,
        stop: Some(&stop_or_count),
    };
    setup.run(sim, &actions, &job.trace, options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_takes_every_nth_episode_from_its_index() {
        let all: Vec<usize> = (0..10).collect();
        let shard = Shard::new(1, 4).unwrap();
        assert_eq!(shard.select(&all).copied().collect::<Vec<_>>(), [1, 5, 9]);
        assert_eq!(shard.to_string(), "1/4");
        assert_eq!((shard.index(), shard.count()), (1, 4));
        // More shards than episodes: the last ones are empty.
        let empty = Shard::new(7, 8).unwrap();
        assert_eq!(empty.select(&all[..3]).count(), 0);
    }

    #[test]
    fn a_shard_index_is_below_the_count() {
        assert_eq!(Shard::new(4, 4), None);
        assert_eq!(Shard::new(0, 0), None);
        assert!(Shard::new(0, 1).is_some());
    }

    #[test]
    fn the_shards_of_a_list_cover_it_once() {
        let all: Vec<usize> = (0..23).collect();
        let mut seen: Vec<usize> = (0..5)
            .flat_map(|i| {
                Shard::new(i, 5)
                    .unwrap()
                    .select(&all)
                    .copied()
                    .collect::<Vec<_>>()
            })
            .collect();
        seen.sort();
        assert_eq!(seen, all);
    }

    #[test]
    fn a_manifest_is_named_by_its_shard() {
        let dir = Path::new("out");
        assert_eq!(manifest_path(dir, None), dir.join("manifest.jsonl"));
        let shard = Shard::new(2, 16);
        assert_eq!(
            manifest_path(dir, shard),
            dir.join("manifest-2-of-16.jsonl")
        );
    }

    #[test]
    fn a_trace_is_named_by_its_actions_file_stem() {
        let job = Job::in_dir(Path::new("episodes/ep7.csv"), Path::new("traces"));
        assert_eq!(job.actions, Path::new("episodes/ep7.csv"));
        assert_eq!(job.trace, Path::new("traces/ep7.csv"));
        let job = Job::in_dir(Path::new("ep.actions.txt"), Path::new("t"));
        assert_eq!(job.trace, Path::new("t/ep.actions.csv"));
    }

    #[test]
    fn rollout_jobs_refuse_two_actions_files_with_one_trace() {
        let mut jobs = RolloutJobs::new("traces");
        jobs.push("a/ep1.csv".into()).unwrap();
        jobs.push("a/ep2.csv".into()).unwrap();
        let twice = jobs.push("a/ep1.csv".into()).unwrap_err();
        assert_eq!(twice, TraceClash::GivenTwice("a/ep1.csv".into()));
        assert_eq!(
            twice.to_string(),
            "the actions file a/ep1.csv is given twice"
        );
        let same_stem = jobs.push("b/ep2.csv".into()).unwrap_err();
        assert_eq!(
            same_stem.to_string(),
            "the actions files a/ep2.csv and b/ep2.csv have the same stem: their traces \
             would both be ep2.csv; rename one"
        );
        // A refused file is not added.
        let traces: Vec<&Path> = jobs.jobs().iter().map(|j| j.trace.as_path()).collect();
        assert_eq!(
            traces,
            [Path::new("traces/ep1.csv"), Path::new("traces/ep2.csv")]
        );
        assert_eq!(jobs.into_jobs().len(), 2);
    }
}
