//! The writer of robomimic's datasets: [`DatasetWriter`] (one HDF5 file),
//! [`DemoRecorder`] (one demo, recorded as it runs) and [`DemoOutput`]
//! (a recorder as an episode's [`Output`], written into the file when its
//! episode succeeds).

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use hdf5::types::VarLenUnicode;
use serde_json::{json, Value};

use crate::error::{Error, Names, Result};
use crate::files::{create_partial, Existing, Partial};
use crate::observation::ObservationSpec;
use crate::sim::{MjModel, MjSim};
use crate::sink::{EpisodeStartRecord, Output, PartialOutput, PolicyStepRecord, Sink};

/// The group that holds the demos, as robomimic reads it.
const DATA: &str = "data";

/// robomimic's `EnvType.ROBOSUITE_TYPE`: the controllers are robosuite's.
const ROBOSUITE_TYPE: i64 = 1;

/// A reward of the state a policy step reached, robomimic's `r(s')`
/// (what its `dataset_states_to_obs.py` stores for the step).
pub type Reward = dyn Fn(&MjSim) -> f64 + Send + Sync;

/// What every demo of a dataset records: the observation keys and what
/// fills them, the reward, and the attributes that describe the scene.
pub struct DatasetContent {
    /// The observation row: each term is one `obs/<key>` dataset.
    pub observations: ObservationSpec,
    /// The key of each term (`None`: the terms as declared, e.g.
    /// `site_pos:gripper0_grip_site`). robosuite names its observations
    /// `robot0_eef_pos` and the like; give those to train with robomimic
    /// configs written for robosuite.
    pub keys: Option<Vec<String>>,
    /// The reward of each step (`None`: zeros, and `env_args` says so).
    pub reward: Option<Box<Reward>>,
    /// `data`'s `env_args` attribute (see [`env_args`]).
    pub env_args: Value,
    /// Each demo's `model_file` attribute: the scene's MJCF.
    pub model_file: String,
}

impl std::fmt::Debug for DatasetContent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DatasetContent")
            .field("observations", &self.observations)
            .field("keys", &self.keys)
            .field("reward", &self.reward.as_ref().map(|_| "Fn(&MjSim) -> f64"))
            .finish_non_exhaustive()
    }
}

/// robomimic's `env_args` for a scene run with robosuite's controllers:
/// `env_name` (the model file's stem), `type` 1 (robosuite's), and in
/// `env_kwargs` the `controller_configs` and `control_freq` robosuite
/// would be made with. What robomimic does not read is under `mjcontrol`:
/// the model's path, the observation terms, where episodes start, and what
/// `rewards`, `dones` and `states` hold. robomimic reads `env_args` to
/// describe a dataset and to make the environment its evaluation rollouts
/// run in; a scene that is not a robosuite environment has no such
/// environment, so train with those rollouts off.
pub fn env_args(
    model_path: &Path,
    controller_configs: Value,
    control_freq: f64,
    observations: &ObservationSpec,
    start: &str,
    rewarded: bool,
) -> Value {
    let env_name = model_path
        .file_stem()
        .map_or_else(|| "scene".into(), |s| s.to_string_lossy());
    let terms: Vec<&str> = observations.terms().iter().map(|t| t.text()).collect();
    json!({
        "env_name": env_name,
        "env_version": format!("mjcontrol {}", env!("CARGO_PKG_VERSION")),
        "type": ROBOSUITE_TYPE,
        "env_kwargs": {
            "controller_configs": controller_configs,
            "control_freq": control_freq,
        },
        "mjcontrol": {
            "model": model_path.display().to_string(),
            "mujoco_version": mujoco_version_text(),
            "observations": terms,
            "start": start,
            "states": "time, qpos, qvel before each action (robosuite's sim.get_state().flatten())",
            "rewards": if rewarded { "the given reward of the state each action reached" }
                       else { "none was given: zeros" },
            "dones": "1 at each demo's last step, 0 before (robomimic's done_mode 1)",
        },
    })
}

/// One robomimic dataset being written: an HDF5 file in robomimic's
/// layout, as its `dataset_states_to_obs.py` writes it and its trainers
/// (`SequenceDataset`) read it:
///
/// ```text
/// data                  group; attributes total (samples in all demos),
///                       env_args (JSON: env_name, type, env_kwargs)
///   demo_0              group; attributes num_samples, model_file
///     actions           (T, action dim) float64
///     states            (T, 1 + nq + nv) float64: time, qpos, qvel
///                       before each action
///     rewards           (T,) float64: r(s'), after each action
///     dones             (T,) int64
///     obs/<key>         (T, width) float64: before each action
///     next_obs/<key>    (T, width) float64: after each action
///   demo_1 ...
/// ```
///
/// Written whole, like every output of the crate: as `PATH.partial`
/// (created and locked by [`create`](Self::create), never clobbering a
/// file without [`Existing::ReplaceFile`]), each demo flushed to it as a
/// whole when [`write_demo`](Self::write_demo) adds it (with `total`
/// updated, so a killed run's `.partial` is a dataset of the demos that
/// were added), and put at `PATH` by [`finish`](Self::finish). Its methods
/// take `&self`: the workers of a rollout share one writer, and demos are
/// added one at a time.
///
/// Demos are added by name ([`write_demo`](Self::write_demo)) from a
/// [`DemoRecorder`]; for an episode pool, [`demo_output`](Self::demo_output)
/// is a recorder that adds itself when its episode succeeds.
pub struct DatasetWriter {
    path: PathBuf,
    existing: Existing,
    content: DatasetContent,
    /// Each observation key and its columns of the observation row.
    keys: Vec<(String, Range<usize>)>,
    action_dim: usize,
    state_dim: usize,
    file: Mutex<Open>,
    /// Buffers of recorders whose demos ended, for the next ones.
    spare: Mutex<Vec<Buffers>>,
}

/// The open file, one writer at a time.
struct Open {
    partial: Partial,
    /// `None` once closed.
    file: Option<hdf5::File>,
    demos: Vec<String>,
    total: u64,
    /// The first write that failed: nothing is written after it.
    failed: Option<String>,
}

impl std::fmt::Debug for DatasetWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DatasetWriter")
            .field("path", &self.path)
            .field("keys", &self.keys)
            .finish_non_exhaustive()
    }
}

impl DatasetWriter {
    /// Creates `path.partial` (see [`check_output`](crate::files::check_output)
    /// for what `existing` lets be replaced) with the group `data` and its
    /// `env_args`, for demos of `action_dim` actions on `model`.
    ///
    /// Errors: an output that may not be written there, or another run
    /// writing it ([`Error::Io`]); keys that are not one per term, repeat,
    /// or hold `/` ([`Error::NameCount`], [`Error::ObservationKey`]); HDF5 failing
    /// ([`Error::Dataset`]).
    pub fn create(
        path: impl AsRef<Path>,
        existing: Existing,
        model: &MjModel,
        action_dim: usize,
        content: DatasetContent,
    ) -> Result<DatasetWriter> {
        let path = path.as_ref();
        let keys = obs_keys(&content)?;
        let (handle, partial) = create_partial(path, existing)?;
        // HDF5 writes by path, with its own lock off: the `.partial`'s
        // lock (held by `partial`) already makes the file this run's.
        drop(handle);
        let started = || -> Result<hdf5::File> {
            let fail = |e: hdf5::Error| dataset_error(partial.path(), format!("HDF5: {e}"));
            let file = hdf5::File::with_options()
                .with_fapl(|fapl| fapl.file_locking(false))
                .create(partial.path())
                .map_err(fail)?;
            let data = file.create_group(DATA).map_err(fail)?;
            let env_args = serde_json::to_string_pretty(&content.env_args)
                .map_err(|e| dataset_error(partial.path(), format!("env_args: {e}")))?;
            write_string_attr(&data, "env_args", &env_args).map_err(fail)?;
            write_int_attr(&data, "total", 0).map_err(fail)?;
            file.flush().map_err(fail)?;
            Ok(file)
        };
        let file = match started() {
            Ok(file) => file,
            Err(e) => {
                // Nothing worth keeping was written.
                partial.remove();
                return Err(e);
            }
        };
        Ok(DatasetWriter {
            path: path.to_owned(),
            existing,
            keys,
            action_dim,
            state_dim: 1 + model.nq() + model.nv(),
            content,
            file: Mutex::new(Open {
                partial,
                file: Some(file),
                demos: Vec::new(),
                total: 0,
                failed: None,
            }),
            spare: Mutex::new(Vec::new()),
        })
    }

    /// Where the finished dataset goes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The observation keys, in the row's order.
    pub fn obs_keys(&self) -> impl Iterator<Item = &str> + '_ {
        self.keys.iter().map(|(key, _)| key.as_str())
    }

    /// The names of the demos added so far, in the order they were.
    pub fn demos(&self) -> Vec<String> {
        self.open().demos.clone()
    }

    /// A recorder of one demo for this dataset (its observations and
    /// reward).
    pub fn recorder(&self) -> DemoRecorder<'_> {
        let mut recorder =
            DemoRecorder::new(&self.content.observations, self.content.reward.as_deref());
        let spare = self
            .spare
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .pop();
        if let Some(buffers) = spare {
            recorder.buffers = buffers;
        }
        recorder
    }

    /// A recorder as an episode's output: it adds itself as demo `name`
    /// when the episode succeeds ([`Output::finish`]), and nothing when it
    /// fails. What [`rollout`](crate::rollout) gives each episode of a
    /// dataset rollout.
    pub fn demo_output(&self, name: impl Into<String>) -> DemoOutput<'_> {
        DemoOutput {
            writer: self,
            name: name.into(),
            recorder: self.recorder(),
        }
    }

    /// Adds `demo` as `data/NAME`, whole, and flushes the file: its
    /// datasets and attributes, and `data`'s `total`. A demo that cannot
    /// be written whole is removed again, and no other is written after
    /// it.
    ///
    /// Errors ([`Error::Dataset`]): a name already added or that is not
    /// robomimic's `demo_N`, a recorder not started or of another width,
    /// an empty demo (robomimic's samples are transitions: it needs at
    /// least one), an earlier write that failed, HDF5 failing.
    pub fn write_demo(&self, name: &str, demo: &DemoRecorder<'_>) -> Result<()> {
        let mut open = self.open();
        let partial = open.partial.path().to_owned();
        let refuse = |reason: String| Err(dataset_error(&partial, reason));
        if let Some(first) = &open.failed {
            return refuse(format!(
                "demo {name:?} is not written: an earlier write failed ({first})"
            ));
        }
        if !is_demo_name(name) {
            return refuse(format!(
                "{name:?} is not a demo name robomimic reads: give demo_N, N a whole number"
            ));
        }
        if open.demos.iter().any(|d| d == name) {
            return refuse(format!("it already holds demo {name:?}"));
        }
        let steps = demo.len();
        if !demo.started || steps == 0 {
            return refuse(format!(
                "demo {name:?} holds no step; a robomimic demo is at least one transition"
            ));
        }
        if demo.buffers.actions.len() != steps * self.action_dim
            || demo.buffers.states.len() != (steps + 1) * self.state_dim
        {
            return refuse(format!(
                "demo {name:?} was recorded on another model or loop: {} values an action \
                 (the dataset's: {}), {} a state (the dataset's: {})",
                demo.buffers.actions.len() / steps,
                self.action_dim,
                demo.buffers.states.len() / (steps + 1),
                self.state_dim
            ));
        }
        let Some(file) = open.file.as_ref() else {
            return refuse("it is closed".to_owned());
        };
        let written = self.write_group(file, name, demo).and_then(|()| {
            let data = file.group(DATA)?;
            data.attr("total")?
                .write_scalar(&((open.total + steps as u64) as i64))?;
            file.flush()
        });
        if let Err(e) = written {
            // Not half a demo: the group goes, and nothing follows it.
            let _ = file.group(DATA).and_then(|data| data.unlink(name));
            let message = format!("HDF5: {e}");
            open.failed = Some(message.clone());
            return refuse(format!("demo {name:?} could not be written ({message})"));
        }
        open.total += steps as u64;
        open.demos.push(name.to_owned());
        Ok(())
    }

    /// A demo's group: its datasets, then its attributes.
    fn write_group(
        &self,
        file: &hdf5::File,
        name: &str,
        demo: &DemoRecorder<'_>,
    ) -> hdf5::Result<()> {
        let steps = demo.len();
        let group = file.group(DATA)?.create_group(name)?;
        write_array(
            &group,
            "actions",
            &demo.buffers.actions,
            [steps, self.action_dim],
        )?;
        let states = &demo.buffers.states[..steps * self.state_dim];
        write_array(&group, "states", states, [steps, self.state_dim])?;
        let rewards = &demo.buffers.rewards;
        group
            .new_dataset::<f64>()
            .shape([steps])
            .create("rewards")?
            .write_raw(rewards)?;
        let dones: Vec<i64> = (0..steps).map(|t| i64::from(t + 1 == steps)).collect();
        group
            .new_dataset::<i64>()
            .shape([steps])
            .create("dones")?
            .write_raw(&dones)?;
        let dim = demo.spec.dim();
        for (folder, rows) in [("obs", 0..steps), ("next_obs", 1..steps + 1)] {
            let obs = group.create_group(folder)?;
            for (key, columns) in &self.keys {
                let values: Vec<f64> = rows
                    .clone()
                    .flat_map(|t| demo.buffers.obs[t * dim..(t + 1) * dim][columns.clone()].iter())
                    .copied()
                    .collect();
                write_array(&obs, key, &values, [steps, columns.len()])?;
            }
        }
        write_int_attr(&group, "num_samples", steps as i64)?;
        write_string_attr(&group, "model_file", &self.content.model_file)
    }

    /// Closes the file and puts it at [`path`](Self::path), replacing
    /// only what the `existing` it was created with allows there now.
    ///
    /// Errors: a write that failed (the `.partial` keeps the demos before
    /// it), HDF5 failing to close, the rename.
    pub fn finish(self) -> Result<PathBuf> {
        let mut open = self
            .file
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner);
        let partial = open.partial.path().to_owned();
        if let Some(first) = open.failed.take() {
            return Err(dataset_error(
                &partial,
                format!("a write failed ({first}); the demos before it are kept there"),
            ));
        }
        if let Some(file) = open.file.take() {
            file.close()
                .map_err(|e| dataset_error(&partial, format!("HDF5: {e}")))?;
        }
        open.partial.put_in_place(&self.path, self.existing)?;
        Ok(self.path)
    }

    /// Closes the file and leaves it as `PATH.partial`, a dataset of the
    /// demos added so far (an interrupted or failed rollout's): returns
    /// that path.
    pub fn abandon(self) -> PathBuf {
        let mut open = self
            .file
            .into_inner()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some(file) = open.file.take() {
            let _ = file.close();
        }
        open.partial.path().to_owned()
    }

    /// The `.partial` file being written.
    pub fn partial_path(&self) -> PathBuf {
        self.open().partial.path().to_owned()
    }

    fn open(&self) -> MutexGuard<'_, Open> {
        self.file.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// One demo as it runs: the action of each policy step, and the state and
/// observation before the first and after each (robomimic's `obs` and
/// `next_obs` are the same rows, one apart), and each step's reward. A
/// [`Sink`]: it records from [`Sink::episode_start`] and every
/// [`Sink::policy_step`]. Fed by hand ([`start`](Self::start),
/// [`step`](Self::step)) it records a [`Batch`](crate::batch::Batch)'s
/// environment, say. Its buffers are kept between demos
/// ([`start`](Self::start) clears them), so a recorder reused for demos no
/// longer than the longest before records without allocating.
pub struct DemoRecorder<'d> {
    spec: &'d ObservationSpec,
    reward: Option<&'d Reward>,
    started: bool,
    buffers: Buffers,
}

/// What a recorder holds.
#[derive(Default)]
struct Buffers {
    actions: Vec<f64>,
    /// `steps + 1` states.
    states: Vec<f64>,
    /// `steps + 1` observation rows.
    obs: Vec<f64>,
    rewards: Vec<f64>,
}

impl std::fmt::Debug for DemoRecorder<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DemoRecorder")
            .field("steps", &self.len())
            .finish_non_exhaustive()
    }
}

impl<'d> DemoRecorder<'d> {
    /// A recorder of `spec`'s observations and `reward` (`None`: zeros).
    pub fn new(spec: &'d ObservationSpec, reward: Option<&'d Reward>) -> DemoRecorder<'d> {
        DemoRecorder {
            spec,
            reward,
            started: false,
            buffers: Buffers::default(),
        }
    }

    /// Starts a demo at `sim`'s state (after `mj_forward`, as an episode
    /// starts), forgetting what was recorded before.
    ///
    /// Errors: a sim of another model than the observation spec's.
    pub fn start(&mut self, sim: &MjSim) -> Result<()> {
        let b = &mut self.buffers;
        b.actions.clear();
        b.states.clear();
        b.obs.clear();
        b.rewards.clear();
        self.started = false;
        self.record_state(sim)?;
        self.started = true;
        Ok(())
    }

    /// Records a policy step: its `action`, and `sim` after it (its state,
    /// observation and reward).
    ///
    /// Errors: a recorder not started, a sim of another model.
    pub fn step(&mut self, action: &[f64], sim: &MjSim) -> Result<()> {
        if !self.started {
            return Err(Error::InvalidLoop {
                reason: "the demo recorder was not started: call start at the episode's \
                         first state"
                    .to_owned(),
            });
        }
        self.record_state(sim)?;
        let reward = self.reward.map_or(0.0, |reward| reward(sim));
        self.buffers.actions.extend_from_slice(action);
        self.buffers.rewards.push(reward);
        Ok(())
    }

    /// Policy steps recorded.
    pub fn len(&self) -> usize {
        self.buffers.rewards.len()
    }

    /// Whether no policy step was recorded.
    pub fn is_empty(&self) -> bool {
        self.buffers.rewards.is_empty()
    }

    /// The state and observation of `sim`, appended.
    fn record_state(&mut self, sim: &MjSim) -> Result<()> {
        let b = &mut self.buffers;
        let at = b.obs.len();
        b.obs.resize(at + self.spec.dim(), 0.0);
        if let Err(e) = self.spec.fill(sim, &mut b.obs[at..]) {
            b.obs.truncate(at);
            return Err(e);
        }
        b.states.push(sim.time());
        b.states.extend_from_slice(sim.qpos());
        b.states.extend_from_slice(sim.qvel());
        Ok(())
    }
}

impl Sink for DemoRecorder<'_> {
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        self.start(start.sim)
    }
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        self.step(step.action, step.sim)
    }
}

/// A [`DemoRecorder`] as an episode's [`Output`]
/// ([`DatasetWriter::demo_output`]): [`finish`](Output::finish) adds the
/// demo to the dataset, [`abandon`](Output::abandon) drops it (a failed
/// episode is no demo). Its [`path`](Output::path) is the dataset's.
#[derive(Debug)]
pub struct DemoOutput<'w> {
    writer: &'w DatasetWriter,
    name: String,
    recorder: DemoRecorder<'w>,
}

impl DemoOutput<'_> {
    /// The demo's name in the dataset.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Sink for DemoOutput<'_> {
    fn episode_start(&mut self, start: &EpisodeStartRecord<'_>) -> Result<()> {
        self.recorder.episode_start(start)
    }
    fn policy_step(&mut self, step: &PolicyStepRecord<'_>) -> Result<()> {
        self.recorder.policy_step(step)
    }
}

impl Output for DemoOutput<'_> {
    fn path(&self) -> &Path {
        self.writer.path()
    }

    fn finish(self) -> std::result::Result<PathBuf, (Error, PartialOutput)> {
        let written = self.writer.write_demo(&self.name, &self.recorder);
        let (kept, path) = (self.not_kept(), self.writer.path().to_owned());
        self.give_back();
        match written {
            Ok(()) => Ok(path),
            Err(e) => Err((e, kept)),
        }
    }

    fn abandon(self) -> PartialOutput {
        let kept = self.not_kept();
        self.give_back();
        kept
    }
}

impl DemoOutput<'_> {
    /// The recorder's buffers, to the writer for the next demo.
    fn give_back(self) {
        let mut spare = self
            .writer
            .spare
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        spare.push(self.recorder.buffers);
    }

    /// What a demo that is not added leaves: nothing of it in the
    /// dataset's `.partial`.
    fn not_kept(&self) -> PartialOutput {
        let path = self.writer.partial_path();
        PartialOutput {
            exists: path.is_file(),
            path,
            rows: 0,
        }
    }
}

/// Whether `name` is `demo_N`, as robomimic sorts demos (`int(name[5:])`).
fn is_demo_name(name: &str) -> bool {
    name.strip_prefix("demo_")
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// Each observation key with its columns: the given keys or the terms.
fn obs_keys(content: &DatasetContent) -> Result<Vec<(String, Range<usize>)>> {
    let terms = content.observations.terms();
    let keys: Vec<String> = match &content.keys {
        Some(keys) if keys.len() != terms.len() => {
            return Err(Error::NameCount {
                what: Names::ObservationKeys,
                given: keys.len(),
                expected: terms.len(),
            })
        }
        Some(keys) => keys.clone(),
        None => terms.iter().map(|t| t.text().to_owned()).collect(),
    };
    for (k, key) in keys.iter().enumerate() {
        let bad = if key.is_empty() || key.contains('/') || key == "." {
            Some("an HDF5 dataset name cannot be empty or hold '/'; give the term a key")
        } else if keys[..k].contains(key) {
            Some("it is given twice")
        } else {
            None
        };
        if let Some(reason) = bad {
            return Err(Error::ObservationKey {
                key: key.clone(),
                reason: reason.to_owned(),
            });
        }
    }
    Ok(keys
        .into_iter()
        .zip(terms.iter().map(|t| t.columns()))
        .collect())
}

/// A `(rows, columns)` float64 dataset of `values`, row after row.
fn write_array(
    group: &hdf5::Group,
    name: &str,
    values: &[f64],
    shape: [usize; 2],
) -> hdf5::Result<()> {
    group
        .new_dataset::<f64>()
        .shape(shape)
        .create(name)?
        .write_raw(values)
}

fn write_string_attr(group: &hdf5::Group, name: &str, value: &str) -> hdf5::Result<()> {
    let value: VarLenUnicode = value
        .parse()
        .map_err(|e| hdf5::Error::from(format!("attribute {name}: {e}")))?;
    group
        .new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&value)
}

fn write_int_attr(group: &hdf5::Group, name: &str, value: i64) -> hdf5::Result<()> {
    group.new_attr::<i64>().create(name)?.write_scalar(&value)
}

fn dataset_error(path: &Path, reason: String) -> Error {
    Error::Dataset {
        path: path.to_owned(),
        reason,
    }
}

/// The MuJoCo library's version as robosuite prints it: `2.2.2`.
fn mujoco_version_text() -> String {
    let v = crate::sim::mujoco_version();
    format!("{}.{}.{}", v / 100, v / 10 % 10, v % 10)
}
