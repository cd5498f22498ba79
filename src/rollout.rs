//! A rollout's policy, as `mjcontrol rollout` runs it: many actions files
//! through the [episode pool](crate::episodes::run_pool), each trace named
//! after its actions file ([`Job::in_dir`], [`RolloutJobs`], refusing two
//! with one trace), a [`Shard`] of the episodes for each task of a job
//! array, and a manifest of what each episode left ([`run_rollout`],
//! [`manifest_path`], [`ManifestEntry`]) with each file's [`sha256_file`].
//!
//! ```
//! use mjcontrol::config::ControllerConfig;
//! use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, Job, PoolOptions, StartState};
//! use mjcontrol::rollout::{manifest_path, run_rollout, RolloutOptions};
//! use mjcontrol::MjModel;
//!
//! let dir = std::env::temp_dir().join(format!("mjcontrol-rollout-doc-{}", std::process::id()));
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
//!         Job::in_dir(&actions, &dir.join("traces"))
//!     })
//!     .collect();
//! std::fs::create_dir_all(dir.join("traces"))?;
//! let options = RolloutOptions {
//!     pool: PoolOptions { threads: 2, ..PoolOptions::default() },
//!     manifest: Some(manifest_path(&dir.join("traces"), None)),
//!     existing: mjcontrol::files::Existing::ReplaceFile,
//!     ..RolloutOptions::default()
//! };
//! let run = run_rollout(&setup, &jobs, &options, |_progress| {})?;
//! assert_eq!(run.pool.progress.done, 3);
//! let manifest = std::fs::read_to_string(dir.join("traces/manifest.jsonl"))?;
//! assert_eq!(manifest.lines().count(), 3);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # The manifest
//!
//! With [`RolloutOptions::manifest`], a rollout writes one JSON object a
//! line per episode ([`ManifestEntry`]), appended as each episode ends (in
//! the order they end), each line with one write, to `MANIFEST.partial`,
//! renamed to `MANIFEST` when the rollout ends. A process killed meanwhile
//! leaves the `.partial` with whole lines, one per episode that ended.
//! Each line (and its file's sha256) is made on the worker thread that ran
//! the episode.
//!
//! # Resuming
//!
//! [`finished_episodes`] reads the manifest an earlier run of the same
//! rollout left (or the `.partial` of a killed one) and keeps the episodes
//! whose line is `ok` and whose trace is still the file it hashed; a
//! rollout of the other jobs with those lines in
//! [`RolloutOptions::keep`] writes the manifest a whole run would have
//! (`mjcontrol rollout --resume`).
#![forbid(unsafe_code)]

use std::collections::HashMap;
use std::ffi::OsString;
use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::episodes::{
    run_pool, EpisodeOutputs, EpisodeResult, EpisodeSetup, Job, PoolError, PoolOptions,
    PoolProgress, PoolRun,
};
use crate::error::{Error, Result};
use crate::files::{create_partial, Existing, Partial};
use crate::replay::TraceRunError;
use crate::sink::TraceFile;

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
/// `dir` (`mjcontrol rollout`'s [`RolloutOptions::manifest`]).
pub fn manifest_path(dir: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        None => dir.join("manifest.jsonl"),
        Some(Shard { index, count }) => dir.join(format!("manifest-{index}-of-{count}.jsonl")),
    }
}

/// The manifest of a rollout into the dataset `path`
/// ([`run_rollout_to_dataset`]): beside it, its stem and
/// `.manifest.jsonl` (`lift.hdf5`: `lift.manifest.jsonl`).
pub fn dataset_manifest_path(path: &Path) -> PathBuf {
    path.with_extension("manifest.jsonl")
}

/// How [`run_rollout`] runs: the pool's options, what a finished trace
/// (and the manifest) may replace, and the manifest.
#[derive(Debug, Default)]
pub struct RolloutOptions<'a> {
    /// The pool's threads, stop and progress rate.
    pub pool: PoolOptions<'a>,
    /// What a finished trace (and the manifest) may replace.
    pub existing: Existing,
    /// Where to write the manifest (see the [module docs](self)), `None`
    /// for none. Its `trace` paths are relative to its directory.
    pub manifest: Option<PathBuf>,
    /// Manifest lines of episodes an earlier run finished
    /// ([`finished_episodes`]), written first into the new manifest.
    pub keep: Vec<ManifestEntry>,
}

/// What an earlier run of a rollout finished ([`finished_episodes`]).
#[derive(Debug, Default)]
pub struct Finished {
    /// The manifest (or `.partial`) read, if there was one.
    pub from: Option<PathBuf>,
    /// The lines of the episodes kept: `ok`, among the jobs, their trace
    /// where the job puts it and with the sha256 the line gives.
    pub kept: Vec<ManifestEntry>,
    /// The lines not kept: failed episodes, traces since changed or gone,
    /// jobs no longer asked for, and a last line a kill cut short.
    pub dropped: usize,
}

impl Finished {
    /// Whether `job` is one of the episodes kept.
    pub fn has(&self, job: &Job) -> bool {
        let actions = job.actions.display().to_string();
        self.kept.iter().any(|entry| entry.actions == actions)
    }
}

/// The episodes among `jobs` that an earlier run finished, from its
/// manifest at `manifest` or, when a kill left none, its `.partial`: the
/// `ok` lines whose trace is the job's and still has the sha256 the line
/// gives (the trace is hashed again). A rollout's actions files are
/// trusted to be unchanged since.
///
/// Errors: a manifest that cannot be read.
pub fn finished_episodes(manifest: &Path, jobs: &[Job]) -> Result<Finished> {
    let partial = crate::files::partial_path(manifest);
    let from = [manifest.to_owned(), partial]
        .into_iter()
        .find(|p| p.is_file());
    let Some(from) = from else {
        return Ok(Finished::default());
    };
    let text = std::fs::read_to_string(&from).map_err(|source| Error::Io {
        action: "read the manifest",
        path: from.clone(),
        source,
    })?;
    let dir = manifest.parent().unwrap_or(Path::new(""));
    let mut finished = Finished {
        from: Some(from),
        ..Finished::default()
    };
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let keep = serde_json::from_str::<ManifestEntry>(line)
            .ok()
            .filter(|entry| still_finished(entry, jobs, dir) && !finished.kept.contains(entry));
        match keep {
            Some(entry) => finished.kept.push(entry),
            None => finished.dropped += 1,
        }
    }
    Ok(finished)
}

/// Whether `entry` is an `ok` episode of one of `jobs` whose trace is the
/// job's and still hashes as it says.
fn still_finished(entry: &ManifestEntry, jobs: &[Job], dir: &Path) -> bool {
    let (ManifestStatus::Ok, Some(trace), Some(sha256)) =
        (entry.status, &entry.trace, &entry.sha256)
    else {
        return false;
    };
    jobs.iter().any(|job| {
        job.actions.display().to_string() == entry.actions
            && dir.join(trace) == job.trace
            && sha256_file(&job.trace).is_ok_and(|sum| &sum == sha256)
    })
}

/// What a rollout ran.
#[derive(Debug)]
pub struct RolloutRun {
    /// Each episode's result, the counts and the threads.
    pub pool: PoolRun,
    /// The manifest, if one was asked for: its path, or why it could not
    /// be written (the episodes ran all the same).
    pub manifest: Option<Result<PathBuf>>,
}

/// Runs `jobs` on the episode pool ([`run_pool`]), each into its trace
/// ([`TraceFile`], at [`Job::trace`]), writing the manifest as the
/// episodes end; `progress` as for [`run_pool`].
///
/// Errors, before any episode runs: 0 threads, a manifest that cannot be
/// created or asked with a file name that is not UTF-8 (it names every
/// file exactly, so such names are refused), a worker thread that cannot
/// be started.
pub fn run_rollout(
    setup: &EpisodeSetup,
    jobs: &[Job],
    options: &RolloutOptions,
    progress: impl FnMut(&PoolProgress),
) -> std::result::Result<RolloutRun, PoolError> {
    let traces = Traces {
        existing: options.existing,
        manifest_dir: manifest_dir(options),
        substeps: setup.substeps(),
    };
    let names = jobs.iter().flat_map(|job| [&job.actions, &job.trace]);
    run_with(setup, jobs, names, options, &traces, progress)
}

/// Runs `jobs` as [`run_rollout`] does, each episode a demo of `dataset`
/// instead of a trace: the episode of `jobs[k]` is recorded
/// ([`DatasetWriter::demo_output`]) and added as `demo_names[k]` when it
/// succeeds; a failed one is no demo. The manifest's lines name the
/// dataset and the demo (and no trace). The dataset is neither finished
/// nor abandoned here: [`DatasetWriter::finish`] it when every episode
/// succeeded (`mjcontrol rollout --dataset` does), or keep its
/// `.partial`.
///
/// Errors: those of [`run_rollout`], and `demo_names` not one per job
/// ([`Error::NameCount`], as a [`PoolError::Options`]).
///
/// [`DatasetWriter::demo_output`]: crate::dataset::DatasetWriter::demo_output
/// [`DatasetWriter::finish`]: crate::dataset::DatasetWriter::finish
#[cfg(feature = "hdf5")]
pub fn run_rollout_to_dataset(
    setup: &EpisodeSetup,
    jobs: &[Job],
    demo_names: &[String],
    dataset: &crate::dataset::DatasetWriter,
    options: &RolloutOptions,
    progress: impl FnMut(&PoolProgress),
) -> std::result::Result<RolloutRun, PoolError> {
    if demo_names.len() != jobs.len() {
        return Err(PoolError::Options(Error::NameCount {
            what: crate::error::Names::DemoNames,
            given: demo_names.len(),
            expected: jobs.len(),
        }));
    }
    let demos = Demos {
        dataset,
        names: (jobs.iter().map(|job| job.actions.as_path()))
            .zip(demo_names.iter().map(String::as_str))
            .collect(),
        manifest_dir: manifest_dir(options),
        substeps: setup.substeps(),
    };
    let names = jobs.iter().map(|job| &job.actions);
    run_with(setup, jobs, names, options, &demos, progress)
}

/// The manifest's directory, with a manifest.
fn manifest_dir<'o>(options: &'o RolloutOptions) -> Option<&'o Path> {
    let manifest = options.manifest.as_deref()?;
    Some(manifest.parent().unwrap_or(Path::new("")))
}

/// A rollout into `outputs`, whose reports are its manifest lines; `names`
/// the files the manifest will name.
fn run_with<'p, E: EpisodeOutputs<Report = Option<ManifestEntry>>>(
    setup: &EpisodeSetup,
    jobs: &[Job],
    mut names: impl Iterator<Item = &'p PathBuf>,
    options: &RolloutOptions,
    outputs: &E,
    progress: impl FnMut(&PoolProgress),
) -> std::result::Result<RolloutRun, PoolError> {
    options.pool.check()?;
    if options.manifest.is_some() {
        if let Some(path) = names.find(|p| p.to_str().is_none()) {
            return Err(PoolError::NotUtf8 { path: path.clone() });
        }
    }
    let mut manifest = match &options.manifest {
        Some(path) => Some(Manifest::create(path, options.existing).map_err(PoolError::Manifest)?),
        None => None,
    };
    if let Some(manifest) = manifest.as_mut() {
        for entry in &options.keep {
            manifest.append(entry);
        }
    }
    let ended = |_, entry: Option<ManifestEntry>| {
        if let (Some(manifest), Some(entry)) = (manifest.as_mut(), &entry) {
            manifest.append(entry);
        }
    };
    let run = run_pool(setup, jobs, &options.pool, outputs, ended, progress);
    match run {
        Ok(pool) => Ok(RolloutRun {
            pool,
            manifest: manifest.map(Manifest::finish),
        }),
        Err(e) => {
            if let Some(manifest) = manifest {
                manifest.partial.remove();
            }
            Err(e)
        }
    }
}

/// A dataset rollout's outputs: each job's demo, and its manifest line.
#[cfg(feature = "hdf5")]
struct Demos<'a> {
    dataset: &'a crate::dataset::DatasetWriter,
    /// Each job's demo, by its actions file.
    names: HashMap<&'a Path, &'a str>,
    manifest_dir: Option<&'a Path>,
    substeps: usize,
}

#[cfg(feature = "hdf5")]
impl<'a> EpisodeOutputs for Demos<'a> {
    type Output = crate::dataset::DemoOutput<'a>;
    type Report = Option<ManifestEntry>;

    fn output(&self, job: &Job) -> Result<Self::Output> {
        let name = self
            .names
            .get(job.actions.as_path())
            .ok_or_else(|| Error::Inconsistent {
                what: format!("the episode of {}", job.actions.display()),
                reason: "it is not one of the rollout's jobs, which name the demos".to_owned(),
            })?;
        Ok(self.dataset.demo_output(*name))
    }

    fn report(&self, job: &Job, result: &EpisodeResult) -> Option<ManifestEntry> {
        let dir = self.manifest_dir?;
        let ran = Ran::of(result, self.substeps);
        let demo = self.names.get(job.actions.as_path()).map(|n| n.to_string());
        Some(ManifestEntry {
            dataset: Some(relative(self.dataset.path(), dir)),
            demo: demo.filter(|_| result.is_ok()),
            ..ran.entry(job, result, None)
        })
    }
}

/// A rollout's outputs: each job's trace, and its manifest line.
struct Traces<'a> {
    existing: Existing,
    /// The manifest's directory, with a manifest.
    manifest_dir: Option<&'a Path>,
    substeps: usize,
}

impl EpisodeOutputs for Traces<'_> {
    type Output = TraceFile;
    type Report = Option<ManifestEntry>;

    fn output(&self, job: &Job) -> Result<TraceFile> {
        Ok(TraceFile::new(&job.trace, self.existing))
    }

    fn report(&self, job: &Job, result: &EpisodeResult) -> Option<ManifestEntry> {
        let dir = self.manifest_dir?;
        Some(manifest_entry(job, result, dir, self.substeps))
    }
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
    /// In a rollout into a dataset ([`run_rollout_to_dataset`]): the
    /// dataset, relative to the manifest's directory (there is no trace).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dataset: Option<String>,
    /// In a rollout into a dataset: the episode's demo in it (`demo_N`),
    /// `null` for a failed episode, which is no demo.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo: Option<String>,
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

/// The manifest being written: its `.partial`, one line per episode.
struct Manifest {
    path: PathBuf,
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
    result: &EpisodeResult,
    dir: &Path,
    substeps_per_step: usize,
) -> ManifestEntry {
    let ran = Ran::of(result, substeps_per_step);
    let (trace, sha256, hash_error) = match &ran.file {
        Some(path) => match sha256_file(path) {
            Ok(sum) => (Some(relative(path, dir)), Some(sum), None::<String>),
            Err(e) => (Some(relative(path, dir)), None, Some(e.chain())),
        },
        None => (None, None, None),
    };
    ManifestEntry {
        trace,
        sha256,
        ..ran.entry(job, result, hash_error)
    }
}

/// What an episode ran and left, for its manifest line.
struct Ran {
    /// The finished file, or the `.partial` a failed episode left.
    file: Option<PathBuf>,
    policy_steps: usize,
    substeps: usize,
}

impl Ran {
    fn of(result: &EpisodeResult, substeps_per_step: usize) -> Ran {
        match result {
            Ok(run) => Ran {
                file: Some(run.path.clone()),
                policy_steps: run.summary.policy_steps,
                substeps: run.summary.substeps,
            },
            Err(e) => {
                let kept = e.kept().filter(|k| k.exists);
                let rows = kept.map_or(0, |k| k.rows);
                let policy_steps = match e {
                    TraceRunError::Interrupted { policy_steps, .. } => *policy_steps,
                    TraceRunError::Replay { policy_step, .. } => *policy_step,
                    _ => rows / substeps_per_step.max(1),
                };
                Ran {
                    file: kept.map(|k| k.path.clone()),
                    policy_steps,
                    substeps: rows,
                }
            }
        }
    }

    /// The line, with no file named (`output_error`: why a finished
    /// episode's file could not be checked).
    fn entry(
        self,
        job: &Job,
        result: &EpisodeResult,
        output_error: Option<String>,
    ) -> ManifestEntry {
        let error = match result {
            Ok(_) => output_error,
            Err(e) => Some(crate::error::chain(e)),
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
            trace: None,
            sha256: None,
            dataset: None,
            demo: None,
            policy_steps: self.policy_steps,
            substeps: self.substeps,
            error,
        }
    }
}

/// `path` relative to `dir` when it is under it, else as it is.
fn relative(path: &Path, dir: &Path) -> String {
    path.strip_prefix(dir)
        .unwrap_or(path)
        .to_string_lossy()
        .into_owned()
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
