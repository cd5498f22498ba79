//! Many controlled sims stepped in parallel: a [`Batch`] of environments,
//! each an [`MjSim`] with its own [`ControlLoop`], all sharing one compiled
//! [`MjModel`].
//!
//! robosuite has no counterpart (it steps its environments one at a time);
//! the shape is MuJoCo's `rollout` module and EnvPool's: one immutable model,
//! one data per environment, a fixed set of threads that each step their
//! own environments, results read from the sims or copied into arrays the
//! caller owns.
//!
//! ```
//! use mjcontrol::batch::Batch;
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::controllers::JointVelocityConfig;
//! use mjcontrol::MjModel;
//!
//! let model = MjModel::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! let config = ControllerConfig::from_path(mjcontrol::asset("configs/arm.json"))?;
//! // Four arms from the `home` keyframe, the i-th with kp = 1 + i.
//! let mut batch = Batch::builder(model, config)
//!     .envs(4)
//!     .keyframe("home")
//!     .vary_config(|i, config| {
//!         if let Some(arm) = config.parts[0].settings_mut::<JointVelocityConfig>() {
//!             arm.kp = (1.0 + i as f64).into();
//!         }
//!     })
//!     .threads(2)
//!     .build()?;
//! let (n, dim) = (batch.num_envs(), batch.action_dim());
//! let mut actions = vec![0.0; n * dim];
//! for (i, row) in actions.chunks_mut(dim).enumerate() {
//!     row[0] = 0.1 * i as f64; // environment i turns joint1 at 0.1 i
//! }
//! for _ in 0..10 {
//!     batch.step(&actions)?;
//! }
//! let mut qpos = vec![0.0; n * batch.model().nq()];
//! let (mut qvel, mut ctrl) = (vec![0.0; n * 7], vec![0.0; n * 7]);
//! batch.fill_state(&mut qpos, &mut qvel, &mut ctrl)?;
//! assert_eq!(qpos[0], batch.env(0).unwrap().sim().qpos()[0]);
//! assert!(qvel[3 * 7] > qvel[7] && qvel[7] > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Your own loops, observations and episodes
//!
//! [`Batch::with_loops`] builds each environment's [`ControlLoop`] with
//! your factory (any controllers, yours included) instead of a config.
//! [`BatchBuilder::after_step`] runs your hook after every policy step on
//! the thread that stepped the environment: it writes the environment's
//! observation ([`Batch::fill_observations`] copies them out in one array)
//! and ends episodes ([`EnvStep::terminated`], [`EnvStep::truncated`];
//! [`Batch::fill_episode_ends`]); with [`BatchBuilder::auto_reset`] an
//! ended episode restarts at once. [`BatchBuilder::init`] sets each episode
//! up from its [`EnvEpisode`]: index, episode count and a seed derived from
//! the batch's ([`BatchBuilder::seed`]). [`Batch::action_bounds`] and
//! [`Batch::action_names`] describe the action.
//!
//! # Determinism
//!
//! Environment `i` runs exactly what a lone `ControlLoop::policy_step` on
//! its sim would run, with its row of the actions: its trajectory is
//! bit-identical to running it alone, whatever the number of threads.
//!
//! # Failures
//!
//! An environment whose step fails (a MuJoCo error, a divergence, a NaN in
//! its row of actions, a controller error) is reported by index in
//! [`BatchError::Envs`], marked failed ([`Env::failure`]) and skipped by
//! later steps until [`Batch::reset_env`] or [`Batch::reset`]; the others
//! step on.
//!
//! # Threads
//!
//! The environments are split once, in index order, into as many
//! contiguous blocks as there are threads; the calling thread steps the
//! last block and `threads - 1` worker threads of the crate's worker pool
//! (the episode pool's), started when the batch is built, step the others.
//! A step hands each worker its block (and a copy of its rows of actions)
//! through a mutex and condition variable and takes it back; a waiting
//! thread polls for 100 µs before it sleeps. After construction a step
//! allocates nothing (a failure does: its error). rayon was measured and
//! not used: as fast here, but entering its pool from outside allocates
//! about once every 63 calls (a new block of its injector queue). A panic
//! in a controller fails its environment with [`Error::Panicked`] (the
//! environment needs a reset) and the others step on; a panic elsewhere
//! on a worker is resumed on the calling thread once every block is back.
#![forbid(unsafe_code)]

use std::num::NonZeroUsize;
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::config::ControllerConfig;
use crate::control_loop::{ControlLoop, LoopSnapshot};
use crate::engine::catch_panic;
use crate::engine::pool::Pool;
use crate::engine::start::{Keep, Start, StartState};
use crate::error::{ElementKind, Error, Runner};
use crate::sim::{Keyframe, MjModel, MjSim};

/// How an environment is set up after `mj_resetData` or the keyframe:
/// `init(episode, sim)`. Shared by the threads that reset environments.
type Init = Arc<dyn Fn(EnvEpisode, &mut MjSim) -> crate::Result<()> + Send + Sync>;

/// How environment `i`'s copy of the config is changed: `vary(i, config)`.
type Vary<'a> = Box<dyn FnMut(usize, &mut ControllerConfig) + 'a>;

/// How environment `i`'s loop is built: `factory(i, sim)`.
type Factory<'a> = Box<dyn FnMut(usize, &MjSim) -> crate::Result<ControlLoop> + 'a>;

/// What runs after each environment's policy step, on the thread that
/// stepped it: `after_step(&mut step)`.
type AfterStep = Arc<dyn Fn(&mut EnvStep<'_>) -> crate::Result<()> + Send + Sync>;

/// Which episode an environment is starting, for [`BatchBuilder::init`]:
/// its index, how many times it has been reset since the batch was built
/// (0 at construction), and a seed derived from the batch's
/// ([`BatchBuilder::seed`]) by [`episode_seed`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EnvEpisode {
    /// The environment's index in the batch.
    pub index: usize,
    /// Its episode: 0 at construction, one more at every reset.
    pub episode: u64,
    /// `episode_seed(batch seed, index, episode)`.
    pub seed: u64,
}

/// The seed of environment `index`'s episode `episode` in a batch seeded
/// with `batch_seed`: SplitMix64's output function over the three, so that
/// neighbouring environments and episodes get unrelated seeds and a run is
/// reproducible from the batch seed alone.
pub fn episode_seed(batch_seed: u64, index: usize, episode: u64) -> u64 {
    let mix = |mut z: u64| {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    mix(mix(mix(batch_seed) ^ index as u64) ^ episode)
}

/// One environment right after its policy step (or its reset), as the
/// hook of [`BatchBuilder::after_step`] sees it: read the sim, write the
/// environment's observation, say whether its episode has ended.
pub struct EnvStep<'e> {
    /// Which environment and episode.
    pub episode: EnvEpisode,
    /// `true` when the environment has just been reset (built, reset or
    /// auto-reset) rather than stepped: write the episode's first
    /// observation; the flags are then ignored.
    pub after_reset: bool,
    /// Its simulator, after the policy step. Its site and body poses are
    /// those of the last substep's start (as robosuite's `lite_physics`);
    /// call [`MjSim::forward`] first for fresh ones.
    pub sim: &'e mut MjSim,
    /// Its control loop.
    pub control: &'e ControlLoop,
    /// Its row of the observations ([`BatchBuilder::after_step`]'s
    /// `observation_dim` values), as the last call left it.
    pub observation: &'e mut [f64],
    /// Set when the episode ended in a terminal state (cleared before each
    /// step).
    pub terminated: bool,
    /// Set when the episode was cut short, e.g. by a time limit (cleared
    /// before each step).
    pub truncated: bool,
    /// The step's reward (0 before each step; ignored after a reset), read
    /// back with [`Batch::fill_rewards`] or [`Env::reward`].
    pub reward: f64,
}

/// What went wrong in a batch.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    /// The call as a whole was refused and did nothing: actions or buffers
    /// of the wrong length, an unknown keyframe, an index past the last
    /// environment, a builder setting that cannot work.
    #[error(transparent)]
    Batch(#[from] Error),
    /// Some environments failed (the others went on); in index order. The
    /// first is the [`source`](std::error::Error::source).
    #[error("{}", describe_failures(.0))]
    Envs(#[source] EnvFailures),
    /// A worker thread could not be started.
    #[error("cannot start a batch worker thread")]
    Thread(#[source] std::io::Error),
}

/// The environments that failed in one call, in index order (never empty).
#[derive(Debug)]
pub struct EnvFailures(pub Vec<EnvError>);

impl std::ops::Deref for EnvFailures {
    type Target = [EnvError];
    fn deref(&self) -> &[EnvError] {
        &self.0
    }
}

impl std::fmt::Display for EnvFailures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.0.first() {
            Some(first) => first.fmt(f),
            None => f.write_str("no environment"),
        }
    }
}

impl std::error::Error for EnvFailures {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.first().map(|e| &e.error as _)
    }
}

fn describe_failures(failures: &EnvFailures) -> String {
    let indexes: Vec<String> = failures.iter().map(|e| e.index.to_string()).collect();
    match indexes.len() {
        1 => format!("1 environment failed ({})", indexes[0]),
        n => format!("{n} environments failed ({})", indexes.join(", ")),
    }
}

/// The error of environment `index`.
#[derive(Debug, thiserror::Error)]
#[error("environment {index}")]
pub struct EnvError {
    /// The environment's index in the batch.
    pub index: usize,
    /// What went wrong there.
    #[source]
    pub error: Error,
}

/// One environment of a [`Batch`]: a sim, its control loop, and whether it
/// has failed.
pub struct Env {
    index: usize,
    episode: u64,
    sim: MjSim,
    control: ControlLoop,
    failure: Option<String>,
    observation: Vec<f64>,
    final_observation: Vec<f64>,
    terminated: bool,
    truncated: bool,
    reward: f64,
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env")
            .field("index", &self.index)
            .field("time", &self.sim.time())
            .field("failure", &self.failure)
            .finish_non_exhaustive()
    }
}

impl Env {
    /// The environment's index in the batch.
    pub fn index(&self) -> usize {
        self.index
    }
    /// The simulator (state, site poses, warnings).
    pub fn sim(&self) -> &MjSim {
        &self.sim
    }
    /// The simulator, mutable: change the state between steps as with a
    /// lone sim (e.g. push an object).
    pub fn sim_mut(&mut self) -> &mut MjSim {
        &mut self.sim
    }
    /// The control loop (its parts, controllers and step count).
    pub fn control(&self) -> &ControlLoop {
        &self.control
    }
    /// The control loop, mutable.
    pub fn control_mut(&mut self) -> &mut ControlLoop {
        &mut self.control
    }
    /// Why the environment failed (the error and its causes on one line),
    /// if it has: it is then skipped by [`Batch::step`] until it is reset.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
    /// Its episode: 0 at construction, one more at every reset.
    pub fn episode(&self) -> u64 {
        self.episode
    }
    /// Its observation, as the [`after_step`](BatchBuilder::after_step)
    /// hook last wrote it (empty without one).
    pub fn observation(&self) -> &[f64] {
        &self.observation
    }
    /// With [`auto_reset`](BatchBuilder::auto_reset): the last observation
    /// of the episode that ended in the last step (before the reset
    /// overwrote [`observation`](Self::observation)).
    pub fn final_observation(&self) -> &[f64] {
        &self.final_observation
    }
    /// Whether the hook said the episode ended in a terminal state in the
    /// last step.
    pub fn terminated(&self) -> bool {
        self.terminated
    }
    /// Whether the hook said the episode was cut short in the last step.
    pub fn truncated(&self) -> bool {
        self.truncated
    }
    /// The reward the hook gave the last step (0 before the first and
    /// after a failed step).
    pub fn reward(&self) -> f64 {
        self.reward
    }

    /// Calls the hook on this environment; `after_reset` as for
    /// [`EnvStep::after_reset`].
    fn run_hook(&mut self, hook: &AfterStep, seed: u64, after_reset: bool) -> crate::Result<()> {
        let mut step = EnvStep {
            episode: EnvEpisode {
                index: self.index,
                episode: self.episode,
                seed: episode_seed(seed, self.index, self.episode),
            },
            after_reset,
            sim: &mut self.sim,
            control: &self.control,
            observation: &mut self.observation,
            terminated: false,
            truncated: false,
            reward: 0.0,
        };
        catch_panic("the after_step hook", || hook(&mut step))?;
        if !after_reset {
            (self.terminated, self.truncated) = (step.terminated, step.truncated);
            self.reward = step.reward;
        }
        Ok(())
    }

    /// The start state, the loop's reset, and the hook's first observation
    /// (the flags are left as they are).
    fn restart(&mut self, hooks: &Hooks) -> crate::Result<()> {
        hooks.reset(hooks.env_episode(self.index, self.episode), &mut self.sim)?;
        hooks
            .start
            .reset_loop(&self.sim, &mut self.control, false)?;
        match &hooks.after_step {
            Some(hook) => self.run_hook(hook, hooks.seed(), true),
            None => Ok(()),
        }
    }
}

/// A contiguous run of environments stepped by one thread, with its copy
/// of their actions and the errors of its last step.
#[derive(Default)]
struct Block {
    envs: Vec<Env>,
    actions: Vec<f64>,
    action_dim: usize,
    failures: Vec<EnvError>,
}

/// What every environment runs at its starts and after its steps, shared
/// by the threads.
struct Hooks {
    start: Start,
    init: Option<Init>,
    /// The batch's seed: changed only by [`Batch::reset_with_seed`], between
    /// steps, when the workers are waiting for work (the pool's handover
    /// orders the store before their next loads).
    seed: AtomicU64,
    after_step: Option<AfterStep>,
    auto_reset: bool,
}

impl Hooks {
    fn seed(&self) -> u64 {
        self.seed.load(Ordering::Relaxed)
    }

    fn env_episode(&self, index: usize, episode: u64) -> EnvEpisode {
        EnvEpisode {
            index,
            episode,
            seed: episode_seed(self.seed(), index, episode),
        }
    }

    /// Puts `sim` at the start state for `episode`: the reset (or the
    /// restore of the first one's state), the warning log cleared, `init`,
    /// then `mj_forward`.
    fn reset(&self, episode: EnvEpisode, sim: &mut MjSim) -> crate::Result<()> {
        self.start.reset(sim, |sim| match &self.init {
            Some(init) => catch_panic("the init hook", || init(episode, sim)),
            None => Ok(()),
        })
    }
}

impl Block {
    fn range(&self) -> Range<usize> {
        let first = self.envs.first().map_or(0, |e| e.index);
        first..first + self.envs.len()
    }

    /// One policy step of each live environment, environment `k` with row
    /// `k` of `actions` (`envs.len() × action_dim`, checked by the caller),
    /// then its hook, then with auto-reset the reset of an ended episode.
    fn step(
        envs: &mut [Env],
        actions: &[f64],
        dim: usize,
        hooks: &Hooks,
        failures: &mut Vec<EnvError>,
    ) {
        for (k, env) in envs.iter_mut().enumerate() {
            if env.failure.is_some() {
                continue;
            }
            (env.terminated, env.truncated, env.reward) = (false, false, 0.0);
            let action = &actions[k * dim..(k + 1) * dim];
            // A panicking controller fails its own environment (left mid-
            // step, it needs a reset), not the step of the others.
            let mut stepped = catch_panic("a controller", || {
                env.control.policy_step(&mut env.sim, action)
            });
            if let (Ok(()), Some(hook)) = (&stepped, &hooks.after_step) {
                stepped = env.run_hook(hook, hooks.seed(), false);
            }
            if stepped.is_ok() && hooks.auto_reset && (env.terminated || env.truncated) {
                env.final_observation.copy_from_slice(&env.observation);
                env.episode += 1;
                stepped = env.restart(hooks);
            }
            if let Err(error) = stepped {
                env.failure = Some(error.chain());
                failures.push(EnvError {
                    index: env.index,
                    error,
                });
            }
        }
    }

    /// [`step`](Self::step) with the block's own copy of the actions.
    fn step_own(&mut self, hooks: &Hooks) {
        Block::step(
            &mut self.envs,
            &self.actions,
            self.action_dim,
            hooks,
            &mut self.failures,
        );
    }
}

/// A buffer of `n` rows of `width` values has `len` values.
fn check_rows(what: &str, n: usize, width: usize, len: usize) -> crate::Result<()> {
    if len == n * width {
        return Ok(());
    }
    Err(Error::WrongLength {
        what: format!("{what} ({n} environments × {width})"),
        expected: n * width,
        got: len,
    })
}

/// Where the builder gets each environment's loop.
enum Loops<'a> {
    /// From a config, changed per environment by `vary_config`.
    Config {
        config: ControllerConfig,
        vary: Option<Vary<'a>>,
    },
    /// From the user's factory.
    Factory(Factory<'a>),
}

/// The settings of a [`Batch`]; see [`Batch::builder`].
pub struct BatchBuilder<'a> {
    model: Arc<MjModel>,
    loops: Loops<'a>,
    /// `vary_config` given with a factory: refused by `build`.
    vary_without_config: bool,
    envs: usize,
    control_freq: Option<f64>,
    start: StartState,
    init: Option<Init>,
    seed: u64,
    after_step: Option<(usize, AfterStep)>,
    auto_reset: bool,
    threads: Option<usize>,
}

impl<'a> BatchBuilder<'a> {
    /// The number of environments (default 1).
    pub fn envs(mut self, n: usize) -> Self {
        self.envs = n;
        self
    }

    /// Runs every loop at `hz` policy steps per second instead of the
    /// config's `policy_freq` (as
    /// [`ControllerConfig::build_loop`]'s `control_freq`). For a batch
    /// built from a config only; a factory sets its loops' frequency.
    pub fn control_freq(mut self, hz: f64) -> Self {
        self.control_freq = Some(hz);
        self
    }

    /// Every environment starts from this keyframe (`mj_resetDataKeyframe`)
    /// instead of the model's defaults (`mj_resetData`).
    pub fn keyframe<'k>(mut self, key: impl Into<Keyframe<'k>>) -> Self {
        self.start = StartState::keyframe(key);
        self
    }

    /// Every environment starts from `start` (default: the model's
    /// defaults): a keyframe, a saved [`State`](crate::sim::State), or a
    /// [`LoopSnapshot`] (of a loop built as the batch's: its controllers
    /// start in the snapshot's states). Its first reset is checked as
    /// [`StartState::apply`] checks; every later one restores the state
    /// that one made.
    pub fn start(mut self, start: StartState) -> Self {
        self.start = start;
        self
    }

    /// Sets each environment up with `init(episode, sim)` after the reset
    /// (or the keyframe) and before `mj_forward`, at construction and on
    /// every reset: randomise the start state here from `episode.seed`, or
    /// pick a keyframe per environment (`sim.reset_to_keyframe(..)`). It
    /// runs on whichever thread resets the environment (a worker's, for an
    /// [`auto_reset`](Self::auto_reset)). An error or a panic fails that
    /// environment.
    pub fn init(
        mut self,
        init: impl Fn(EnvEpisode, &mut MjSim) -> crate::Result<()> + Send + Sync + 'static,
    ) -> Self {
        self.init = Some(Arc::new(init));
        self
    }

    /// The batch's seed (default 0), from which each episode's
    /// [`EnvEpisode::seed`] is derived ([`episode_seed`]).
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Builds environment `i`'s loop from a copy of the config changed by
    /// `vary(i, &mut copy)`, e.g. a `kp` per environment. Every
    /// environment's action must keep the same length. For a batch built
    /// from a config ([`Batch::builder`]); with a factory, `build` refuses
    /// it (the factory builds each loop as it likes).
    pub fn vary_config(mut self, vary: impl FnMut(usize, &mut ControllerConfig) + 'a) -> Self {
        match &mut self.loops {
            Loops::Config { vary: slot, .. } => *slot = Some(Box::new(vary)),
            Loops::Factory(_) => self.vary_without_config = true,
        }
        self
    }

    /// Runs `hook` after every policy step of every environment, on the
    /// thread that stepped it, and after every reset (construction,
    /// [`Batch::reset_env`], auto-reset) with
    /// [`EnvStep::after_reset`]: write the environment's observation
    /// (`observation_dim` values, read back with
    /// [`Batch::fill_observations`] or [`Env::observation`]) and set
    /// [`EnvStep::terminated`] or [`EnvStep::truncated`] when its episode
    /// ends. An error or a panic fails that environment.
    pub fn after_step(
        mut self,
        observation_dim: usize,
        hook: impl Fn(&mut EnvStep<'_>) -> crate::Result<()> + Send + Sync + 'static,
    ) -> Self {
        self.after_step = Some((observation_dim, Arc::new(hook)));
        self
    }

    /// Resets an environment whose episode the
    /// [`after_step`](Self::after_step) hook ended (terminated or
    /// truncated) right after that step, on its thread: its
    /// [`final_observation`](Env::final_observation) keeps the ended
    /// episode's last observation, its [`observation`](Env::observation)
    /// becomes the next episode's first, and the flags stay set until the
    /// next step (robosuite's and Gymnasium's vector environments' "same
    /// step" auto-reset).
    pub fn auto_reset(mut self, on: bool) -> Self {
        self.auto_reset = on;
        self
    }

    /// The number of threads stepping the batch, the calling thread
    /// included (default: the machine's available cores; never more than
    /// the environments).
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = Some(threads);
        self
    }

    /// Makes the sims, sets them up, builds their loops and starts the
    /// worker threads.
    ///
    /// Errors: no environments or threads, an unknown keyframe
    /// ([`BatchError::Batch`]); an environment whose setup or loop fails,
    /// or whose action length differs from environment 0's
    /// ([`BatchError::Envs`], the first such environment).
    pub fn build(mut self) -> Result<Batch, BatchError> {
        let invalid = |reason: &str| Error::RunOptions {
            runner: Runner::Batch,
            reason: reason.to_owned(),
        };
        if self.envs == 0 {
            return Err(invalid("it has no environments; ask for at least one").into());
        }
        let threads = match self.threads {
            Some(0) => return Err(invalid("0 threads cannot step it; ask for at least one").into()),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, NonZeroUsize::get),
        };
        match &self.start {
            StartState::Keyframe(name) => drop(self.model.keyframe_id(name)?),
            StartState::KeyframeIndex(index) if *index >= self.model.nkey() => {
                return Err(Error::IndexOutOfRange {
                    kind: ElementKind::Keyframe,
                    index: *index,
                    count: self.model.nkey(),
                }
                .into());
            }
            _ => {}
        }
        if self.vary_without_config {
            return Err(invalid(
                "vary_config was given with a loop factory; change the loops in the factory",
            )
            .into());
        }
        if self.control_freq.is_some() && matches!(self.loops, Loops::Factory(_)) {
            return Err(invalid(
                "control_freq was given with a loop factory; set it on the loops the factory \
                 builds (ControlLoopBuilder::control_freq)",
            )
            .into());
        }
        let (observation_dim, after_step) = match self.after_step.take() {
            Some((dim, hook)) => (dim, Some(hook)),
            None => (0, None),
        };
        let hooks = Hooks {
            start: Start::new(std::mem::take(&mut self.start), Keep::BeforeInit),
            init: self.init.take(),
            seed: AtomicU64::new(self.seed),
            after_step,
            auto_reset: self.auto_reset,
        };
        // Sizes that cannot be held are errors, not a "capacity overflow"
        // panic or an abort.
        let mut envs = Vec::new();
        if envs.try_reserve_exact(self.envs).is_err() {
            let n = self.envs;
            return Err(invalid(&format!("{n} environments cannot be held in memory")).into());
        }
        let observations = self
            .envs
            .checked_mul(observation_dim)
            .and_then(|n| n.checked_mul(2));
        if observations.is_none_or(|n| Vec::<f64>::new().try_reserve_exact(n).is_err()) {
            return Err(invalid(&format!(
                "{} environments of {observation_dim} observation values (and as many for \
                 final observations) cannot be held in memory",
                self.envs
            ))
            .into());
        }
        // The sims (mj_makeData) in parallel, each on a thread of its
        // own; the loops then in index order (a factory is FnMut).
        let model = Arc::clone(&self.model);
        let sims = crate::engine::pool::make_in_parallel(self.envs, threads, |_| {
            MjSim::new(Arc::clone(&model))
        });
        for (index, sim) in sims.into_iter().enumerate() {
            let env = sim
                .and_then(|sim| self.make_env(index, sim, &hooks, observation_dim))
                .map_err(|error| BatchError::Envs(EnvFailures(vec![EnvError { index, error }])))?;
            if let Some(first) = envs.first().map(|e: &Env| e.control.action_dim()) {
                let dim = env.control.action_dim();
                if dim != first {
                    let error = invalid(&format!(
                        "environment {index}'s action has {dim} values but environment 0's has {first}; \
                         vary_config must keep the parts' control dims"
                    ));
                    return Err(BatchError::Envs(EnvFailures(vec![EnvError {
                        index,
                        error,
                    }])));
                }
            }
            envs.push(env);
        }
        Batch::new(self.model, envs, threads, hooks, observation_dim)
    }

    fn make_env(
        &mut self,
        index: usize,
        mut sim: MjSim,
        hooks: &Hooks,
        observation_dim: usize,
    ) -> crate::Result<Env> {
        hooks.reset(hooks.env_episode(index, 0), &mut sim)?;
        let mut control = match &mut self.loops {
            Loops::Config { config, vary } => {
                let mut config = config.clone();
                if let Some(vary) = vary {
                    vary(index, &mut config);
                }
                config.build_loop(&sim, self.control_freq)?
            }
            Loops::Factory(factory) => {
                let control = catch_panic("the loop factory", || factory(index, &sim))?;
                sim.model().check_id(control.model_id())?;
                control
            }
        };
        hooks.start.reset_loop(&sim, &mut control, true)?;
        let mut env = Env {
            index,
            episode: 0,
            sim,
            control,
            failure: None,
            observation: vec![0.0; observation_dim],
            final_observation: vec![0.0; observation_dim],
            terminated: false,
            truncated: false,
            reward: 0.0,
        };
        if let Some(hook) = &hooks.after_step {
            env.run_hook(hook, hooks.seed(), true)?;
        }
        Ok(env)
    }
}

/// N controlled environments sharing one model, stepped one policy step at
/// a time in parallel; see the [module docs](self).
///
/// `Send` (it can move to another thread with its workers), not `Sync`.
pub struct Batch {
    model: Arc<MjModel>,
    /// In index order; the last is stepped by the calling thread, block
    /// `k` by the pool's thread `k`.
    blocks: Vec<Block>,
    pool: Pool<Block>,
    num_envs: usize,
    action_dim: usize,
    observation_dim: usize,
    action_bounds: (Vec<f64>, Vec<f64>),
    action_names: Vec<String>,
    hooks: Arc<Hooks>,
}

impl std::fmt::Debug for Batch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Batch")
            .field("num_envs", &self.num_envs)
            .field("action_dim", &self.action_dim)
            .field("threads", &self.blocks.len())
            .finish_non_exhaustive()
    }
}

impl Batch {
    /// Starts a batch of environments of `model` (an [`MjModel`] or an
    /// `Arc` of one), their loops built from `config`; set the count, the
    /// start state, per-environment changes and the threads, then
    /// [`build`](BatchBuilder::build).
    ///
    /// To build each environment's loop yourself (your own controllers),
    /// use [`with_loops`](Self::with_loops).
    pub fn builder<'a>(
        model: impl Into<Arc<MjModel>>,
        config: ControllerConfig,
    ) -> BatchBuilder<'a> {
        Self::with(model.into(), Loops::Config { config, vary: None })
    }

    /// [`builder`](Self::builder) with the config read from `path`
    /// ([`ControllerConfig::from_path`]).
    pub fn from_config_path<'a>(
        model: impl Into<Arc<MjModel>>,
        path: impl AsRef<std::path::Path>,
    ) -> crate::Result<BatchBuilder<'a>> {
        Ok(Self::builder(model, ControllerConfig::from_path(path)?))
    }

    /// Starts a batch whose environment `i` runs the loop
    /// `factory(i, &sim)` builds on its sim (set up as the builder says:
    /// reset or keyframe, `init`, `mj_forward`), any controllers at all:
    ///
    /// ```
    /// use mjcontrol::batch::Batch;
    /// use mjcontrol::controllers::{JointVelocityConfig, JointVelocityController};
    /// use mjcontrol::{ControlLoop, MjModel};
    ///
    /// let model = MjModel::from_xml_path(mjcontrol::asset("arm7.xml"))?;
    /// let joints = ["joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"];
    /// let mut batch = Batch::with_loops(model, |i, sim| {
    ///     let mut config = JointVelocityConfig::robosuite_default_json();
    ///     config.kp = (1.0 + i as f64).into();
    ///     ControlLoop::builder()
    ///         .part("arm", JointVelocityController::new(sim, &joints, config)?)
    ///         .build(sim)
    /// })
    /// .envs(2)
    /// .keyframe("home")
    /// .build()?;
    /// batch.step(&[0.1; 14])?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// Every loop must take actions of environment 0's length; a loop
    /// built for another model is an error.
    pub fn with_loops<'a>(
        model: impl Into<Arc<MjModel>>,
        factory: impl FnMut(usize, &MjSim) -> crate::Result<ControlLoop> + 'a,
    ) -> BatchBuilder<'a> {
        Self::with(model.into(), Loops::Factory(Box::new(factory)))
    }

    fn with(model: Arc<MjModel>, loops: Loops<'_>) -> BatchBuilder<'_> {
        BatchBuilder {
            model,
            loops,
            vary_without_config: false,
            envs: 1,
            control_freq: None,
            start: StartState::ModelDefaults,
            init: None,
            seed: 0,
            after_step: None,
            auto_reset: false,
            threads: None,
        }
    }

    fn new(
        model: Arc<MjModel>,
        envs: Vec<Env>,
        threads: usize,
        hooks: Hooks,
        observation_dim: usize,
    ) -> Result<Batch, BatchError> {
        let (num_envs, action_dim) = (envs.len(), envs[0].control.action_dim());
        let action_bounds = envs[0].control.action_bounds();
        let action_names = envs[0].control.action_names();
        let hooks = Arc::new(hooks);
        let threads = threads.min(num_envs);
        let (base, extra) = (num_envs / threads, num_envs % threads);
        let mut envs = envs.into_iter();
        let blocks: Vec<Block> = (0..threads)
            .map(|k| {
                let len = base + usize::from(k < extra);
                Block {
                    envs: envs.by_ref().take(len).collect(),
                    actions: vec![0.0; len * action_dim],
                    action_dim,
                    failures: Vec::new(),
                }
            })
            .collect();
        let theirs = Arc::clone(&hooks);
        let pool = Pool::start(
            threads - 1,
            "mjcontrol-batch",
            move |_, block: &mut Block| block.step_own(&theirs),
        )
        .map_err(|(_, error)| BatchError::Thread(error))?;
        Ok(Batch {
            model,
            blocks,
            pool,
            num_envs,
            action_dim,
            observation_dim,
            action_bounds,
            action_names,
            hooks,
        })
    }

    /// The shared compiled model.
    pub fn model(&self) -> &Arc<MjModel> {
        &self.model
    }
    /// The number of environments.
    pub fn num_envs(&self) -> usize {
        self.num_envs
    }
    /// The length of one environment's action (a row of
    /// [`step`](Self::step)'s array).
    pub fn action_dim(&self) -> usize {
        self.action_dim
    }
    /// The threads stepping the batch, the calling thread included.
    pub fn threads(&self) -> usize {
        self.blocks.len()
    }
    /// The length of one environment's observation (the
    /// [`after_step`](BatchBuilder::after_step) hook's; 0 without one).
    pub fn observation_dim(&self) -> usize {
        self.observation_dim
    }
    /// Each action entry's bounds `(min, max)`, environment 0's loop's
    /// [`ControlLoop::action_bounds`] (robosuite's `action_spec`).
    pub fn action_bounds(&self) -> (&[f64], &[f64]) {
        (&self.action_bounds.0, &self.action_bounds.1)
    }
    /// What each action entry means ([`ControlLoop::action_names`]).
    pub fn action_names(&self) -> &[String] {
        &self.action_names
    }

    /// Environment `i`, or `None` past the last.
    pub fn env(&self, i: usize) -> Option<&Env> {
        let block = self.blocks.iter().find(|b| b.range().contains(&i))?;
        block.envs.get(i - block.range().start)
    }
    /// Environment `i`, mutable.
    pub fn env_mut(&mut self, i: usize) -> Option<&mut Env> {
        let block = self.blocks.iter_mut().find(|b| b.range().contains(&i))?;
        let first = block.range().start;
        block.envs.get_mut(i - first)
    }
    /// The environments, in index order.
    pub fn envs(&self) -> impl Iterator<Item = &Env> + '_ {
        self.blocks.iter().flat_map(|s| &s.envs)
    }
    /// The indexes of the environments that have failed and wait for a
    /// reset.
    pub fn failed(&self) -> impl Iterator<Item = usize> + '_ {
        self.envs().filter(|e| e.failure.is_some()).map(|e| e.index)
    }

    /// One policy step of every live environment, in parallel: environment
    /// `i` runs [`ControlLoop::policy_step`] with row `i` of `actions`
    /// (`num_envs × action_dim` values, row-major).
    ///
    /// Errors: `actions` of the wrong length ([`BatchError::Batch`];
    /// nothing ran); environments that failed in this step
    /// ([`BatchError::Envs`]; the others stepped). Failed environments are
    /// skipped (they are not reported again).
    pub fn step(&mut self, actions: &[f64]) -> Result<(), BatchError> {
        let dim = self.action_dim;
        if actions.len() != self.num_envs * dim {
            return Err(Error::WrongLength {
                what: format!(
                    "batch actions ({} environments × action_dim {dim})",
                    self.num_envs
                ),
                expected: self.num_envs * dim,
                got: actions.len(),
            }
            .into());
        }
        let (away, home) = self.blocks.split_at_mut(self.pool.len());
        for block in away.iter_mut() {
            let range = block.range();
            (block.actions).copy_from_slice(&actions[range.start * dim..range.end * dim]);
        }
        let hooks = &self.hooks;
        self.pool.run(away, || {
            for block in home.iter_mut() {
                let range = block.range();
                let actions = &actions[range.start * dim..range.end * dim];
                Block::step(&mut block.envs, actions, dim, hooks, &mut block.failures);
            }
        });
        let mut failures = Vec::new();
        for block in &mut self.blocks {
            failures.append(&mut block.failures);
        }
        match failures.is_empty() {
            true => Ok(()),
            false => Err(BatchError::Envs(EnvFailures(failures))),
        }
    }

    /// Resets environment `i` to its start state (the reset or keyframe,
    /// `init`, `mj_forward`; the warning log cleared) and its loop
    /// ([`ControlLoop::reset`]), runs the
    /// [`after_step`](BatchBuilder::after_step) hook for its first
    /// observation, and clears its failure and flags; its episode count
    /// goes up by one.
    ///
    /// Errors: no environment `i` ([`BatchError::Batch`]); a setup that
    /// fails ([`BatchError::Envs`]; the environment stays failed).
    pub fn reset_env(&mut self, i: usize) -> Result<(), BatchError> {
        self.restart_env(i, None)
    }

    /// Resets environment `i` into its episode `episode`, or the next one.
    fn restart_env(&mut self, i: usize, episode: Option<u64>) -> Result<(), BatchError> {
        let num_envs = self.num_envs;
        let Some(block) = self.blocks.iter_mut().find(|b| b.range().contains(&i)) else {
            return Err(Error::NoSuchEnvironment {
                index: i,
                count: num_envs,
            }
            .into());
        };
        let first = block.range().start;
        let env = &mut block.envs[i - first];
        env.episode = episode.unwrap_or(env.episode + 1);
        (env.terminated, env.truncated, env.reward) = (false, false, 0.0);
        match env.restart(&self.hooks) {
            Ok(()) => {
                env.failure = None;
                Ok(())
            }
            Err(error) => {
                env.failure = Some(error.chain());
                Err(BatchError::Envs(EnvFailures(vec![EnvError {
                    index: i,
                    error,
                }])))
            }
        }
    }

    /// A snapshot of environment `i`: its sim and its loop
    /// ([`ControlLoop::snapshot`]: the physics state and every part's
    /// controller state). Its observation, episode count and episode-end
    /// flags are the batch's and are not in it.
    ///
    /// Errors: no environment `i` ([`BatchError::Batch`]).
    pub fn snapshot_env(&self, i: usize) -> Result<LoopSnapshot, BatchError> {
        let env = self.env(i).ok_or(Error::NoSuchEnvironment {
            index: i,
            count: self.num_envs,
        })?;
        Ok(env.control.snapshot(&env.sim)?)
    }

    /// Puts a [`snapshot_env`](Self::snapshot_env) (of this environment,
    /// another of the batch, or any [`LoopSnapshot`] of a loop built the
    /// same way on this model) back into environment `i`
    /// ([`ControlLoop::restore`]): its next step continues from there bit
    /// for bit. A failed environment is whole again and steps on (its
    /// failure is cleared); its observation, episode count and flags stay
    /// as they are.
    ///
    /// Errors ([`BatchError::Batch`]; nothing changed): no environment
    /// `i`, a snapshot of another model or of another loop.
    pub fn restore_env(&mut self, i: usize, snapshot: &LoopSnapshot) -> Result<(), BatchError> {
        let count = self.num_envs;
        let env = self
            .env_mut(i)
            .ok_or(Error::NoSuchEnvironment { index: i, count })?;
        env.control.restore(&mut env.sim, snapshot)?;
        env.failure = None;
        Ok(())
    }

    /// [`reset_env`](Self::reset_env) on every environment.
    pub fn reset(&mut self) -> Result<(), BatchError> {
        self.reset_all(None)
    }

    /// Resets every environment as a batch built with
    /// [`seed(seed)`](BatchBuilder::seed) starts: the batch's seed becomes
    /// `seed` and every episode count goes back to 0, so that the same seed
    /// gives the same episodes whatever ran before (Gymnasium's
    /// `reset(seed=...)`). Errors as [`reset`](Self::reset).
    pub fn reset_with_seed(&mut self, seed: u64) -> Result<(), BatchError> {
        self.hooks.seed.store(seed, Ordering::Relaxed);
        self.reset_all(Some(0))
    }

    fn reset_all(&mut self, episode: Option<u64>) -> Result<(), BatchError> {
        let mut failures = Vec::new();
        for i in 0..self.num_envs {
            match self.restart_env(i, episode) {
                Ok(()) => {}
                Err(BatchError::Envs(mut f)) => failures.append(&mut f.0),
                Err(other) => return Err(other),
            }
        }
        match failures.is_empty() {
            true => Ok(()),
            false => Err(BatchError::Envs(EnvFailures(failures))),
        }
    }

    /// Copies every environment's observation (the
    /// [`after_step`](BatchBuilder::after_step) hook's) into row `i` of
    /// `out`, `num_envs × observation_dim` values. A buffer of the wrong
    /// length is an error that writes nothing.
    pub fn fill_observations(&self, out: &mut [f64]) -> crate::Result<()> {
        let dim = self.observation_dim;
        check_rows("batch observations buffer", self.num_envs, dim, out.len())?;
        for (row, env) in out.chunks_exact_mut(dim.max(1)).zip(self.envs()) {
            row.copy_from_slice(&env.observation);
        }
        Ok(())
    }

    /// Copies every environment's episode-end flags of the last step
    /// ([`Env::terminated`], [`Env::truncated`]), one per environment. A
    /// buffer of the wrong length is an error that writes nothing.
    pub fn fill_episode_ends(
        &self,
        terminated: &mut [bool],
        truncated: &mut [bool],
    ) -> crate::Result<()> {
        check_rows(
            "batch terminated buffer",
            self.num_envs,
            1,
            terminated.len(),
        )?;
        check_rows("batch truncated buffer", self.num_envs, 1, truncated.len())?;
        for ((te, tr), env) in terminated
            .iter_mut()
            .zip(truncated.iter_mut())
            .zip(self.envs())
        {
            (*te, *tr) = (env.terminated, env.truncated);
        }
        Ok(())
    }

    /// Copies every environment's reward of the last step ([`Env::reward`],
    /// as the [`after_step`](BatchBuilder::after_step) hook set
    /// [`EnvStep::reward`]), one per environment. A buffer of the wrong
    /// length is an error that writes nothing.
    pub fn fill_rewards(&self, out: &mut [f64]) -> crate::Result<()> {
        check_rows("batch rewards buffer", self.num_envs, 1, out.len())?;
        for (reward, env) in out.iter_mut().zip(self.envs()) {
            *reward = env.reward;
        }
        Ok(())
    }

    /// Copies every environment's `qpos`, `qvel` and `ctrl` into
    /// contiguous row-major buffers of `num_envs × nq`, `num_envs × nv` and
    /// `num_envs × nu` values (environment `i` in row `i`; a failed
    /// environment's rows hold its sim's state as it is).
    ///
    /// Errors: a buffer of the wrong length ([`Error::WrongLength`], naming
    /// which); nothing is written then.
    pub fn fill_state(
        &self,
        qpos: &mut [f64],
        qvel: &mut [f64],
        ctrl: &mut [f64],
    ) -> crate::Result<()> {
        let n = self.num_envs;
        let m = &self.model;
        for (what, width, len) in [
            ("qpos", m.nq(), qpos.len()),
            ("qvel", m.nv(), qvel.len()),
            ("ctrl", m.nu(), ctrl.len()),
        ] {
            if len != n * width {
                return Err(Error::WrongLength {
                    what: format!("batch {what} buffer ({n} environments × {width})"),
                    expected: n * width,
                    got: len,
                });
            }
        }
        // A sim replaced by one of another model (through `env_mut`) is
        // found before anything is copied.
        if let Some(i) = self
            .envs()
            .position(|env| env.sim.model().check_id(m.id()).is_err())
        {
            return Err(Error::Inconsistent {
                what: format!("environment {i}'s sim"),
                reason: "it is of another model than the batch's (replaced through \
                         env_mut().sim_mut()); its state does not fit the buffers"
                    .to_owned(),
            });
        }
        for (i, env) in self.envs().enumerate() {
            let sim = &env.sim;
            let row = |width: usize| i * width..(i + 1) * width;
            qpos[row(m.nq())].copy_from_slice(sim.qpos());
            qvel[row(m.nv())].copy_from_slice(sim.qvel());
            ctrl[row(m.nu())].copy_from_slice(sim.ctrl());
        }
        Ok(())
    }
}
