//! `mjcontrol rollout`: many actions files, one episode each, on a pool
//! of threads (the library's `rollout::run_rollout`, on
//! `episodes::run_pool`), and the report of what each became.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::config::Registry;
use crate::episodes::{Job, PoolError, PoolOptions};
use crate::files::partial_path;
use crate::files::Existing;
use crate::replay::TraceRunError;
use crate::rollout::{
    dataset_manifest_path, finished_episodes, manifest_path, run_rollout, Finished, RolloutJobs,
    RolloutOptions, Shard,
};
use anyhow::{bail, Context, Result};

use super::say_skipped;
use crate::cli::args::{reword, ForceArgs, SetupArgs, StartArgs};
use crate::cli::output::{
    check_cli_output, check_input, check_out_dir, error_line, error_text, one_line, shown, InputIds,
};
use crate::cli::progress::RolloutReport;
use crate::cli::signals::{Interrupted, Signals};
use crate::cli::Reported;

/// Replay many actions CSVs, one episode each, on a pool of threads:
/// each trace is what `replay` writes for that file alone.
#[derive(clap::Args)]
#[command(
    mut_args(reword("model", "MJCF model (loaded once, shared by all episodes)")),
    mut_args(reword(
        "force",
        "Replace existing traces in DIR (never a directory, link or special file)"
    ))
)]
pub struct Args {
    #[command(flatten)]
    setup: SetupArgs,
    /// Actions CSVs, one episode each, in the format of `replay
    /// --actions`; a directory stands for every *.csv file in it.
    /// Episodes are taken in the sorted order of their paths.
    #[arg(long, required = true, num_args = 1.., value_name = "ACTIONS")]
    actions: Vec<PathBuf>,
    /// Directory for the traces (created if missing): DIR/STEM.csv for
    /// each actions file STEM.csv, written as DIR/STEM.csv.partial
    /// until its episode succeeds; and DIR/manifest.jsonl (with
    /// --shard I/N: DIR/manifest-I-of-N.jsonl), a JSON line per
    /// episode: its status, trace, sha256, policy steps, error.
    #[arg(
        long = "out",
        value_name = "DIR",
        required_unless_present = "dataset",
        conflicts_with = "dataset"
    )]
    dir: Option<PathBuf>,
    /// Instead of traces, one robomimic dataset (HDF5): each episode
    /// that succeeds is a demo, demo_K for the K-th actions file of the
    /// sorted list (from 0), with its actions, states, obs/next_obs
    /// (--obs), rewards (zeros: no reward is given here) and dones. Written
    /// as FILE.partial until every episode succeeded; its manifest is
    /// FILE's stem .manifest.jsonl beside it.
    #[arg(long, value_name = "FILE.hdf5")]
    dataset: Option<PathBuf>,
    /// The dataset's observations, each an obs/KEY dataset: a term
    /// (qpos, qvel, ctrl, joint_pos:NAME, joint_vel:NAME, site_pos:NAME,
    /// site_quat:NAME, body_pos:NAME, body_quat:NAME, sensor:NAME,
    /// contact_force:BODY_A:BODY_B), its key the term itself, or
    /// KEY=TERM (robot0_eef_pos=site_pos:gripper0_grip_site)
    /// [default: qpos qvel].
    #[arg(long, num_args = 1.., value_name = "TERM", requires = "dataset")]
    obs: Vec<String>,
    /// Worker threads [default: the machine's cores; never more than
    /// the episodes].
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Run only shard I of N (0 <= I < N): the episodes at positions
    /// I, I+N, I+2N, ... of the sorted list, e.g. one shard per task of
    /// a job array.
    #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
    shard: Option<String>,
    #[command(flatten)]
    force: ForceArgs,
    /// Keep the episodes an earlier run of this rollout finished (its
    /// manifest, or the .partial a killed run left, says ok and the
    /// trace still has the sha256 it gives) and run the others,
    /// replacing what they left; the manifest then lists them all.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    start: StartArgs,
}

pub fn run(out: &mut impl Write, args: &Args, registry: &Registry) -> Result<()> {
    let started = Instant::now();
    args.setup.check_inputs()?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    if args.threads == Some(0) {
        bail!("--threads 0: a rollout needs at least 1 worker thread");
    }
    if args.resume && args.dataset.is_some() {
        bail!(
            "--resume works on traces, not yet on --dataset: run the rollout again \
             (--force replaces what it left)"
        );
    }
    // The traces' directory, or the dataset's (its manifest's).
    let (dir, manifest) = match (&args.dir, &args.dataset) {
        (Some(dir), _) => (dir.clone(), manifest_path(dir, shard)),
        (None, Some(dataset)) => {
            let dir = dataset.parent().unwrap_or(Path::new("")).to_owned();
            (dir, dataset_manifest_path(dataset))
        }
        (None, None) => bail!("give --out DIR for traces, or --dataset FILE.hdf5"),
    };
    let all = list_jobs(&args.actions, &dir)?;
    check_out_dir(&dir)?;
    let jobs: Vec<Job> = match shard {
        Some(shard) => shard.select(&all).cloned().collect(),
        None => all.clone(),
    };
    let finished = match args.resume {
        true => finished_episodes(&manifest, &jobs)?,
        false => Finished::default(),
    };
    let jobs: Vec<Job> = jobs.into_iter().filter(|job| !finished.has(job)).collect();
    // Resuming replaces what the episodes it runs left, and the manifest.
    let existing = match args.resume {
        true => Existing::ReplaceFile,
        false => args.force.existing(),
    };
    let mut inputs: Vec<&Path> = vec![&args.setup.model, &args.setup.config];
    inputs.extend(all.iter().map(|job| job.actions.as_path()));
    let inputs = InputIds::new(&inputs);
    let outputs: Vec<&PathBuf> = match &args.dataset {
        Some(dataset) => vec![dataset],
        None => jobs.iter().map(|job| &job.trace).collect(),
    };
    for output in outputs.into_iter().chain([&manifest]) {
        let suspects = inputs.suspects(output);
        check_cli_output(output, existing, suspects.iter().copied())?;
    }
    // `--arena fit` warms up on this shard's first episode (any, when
    // every one of them is kept).
    let Some(warm_up) = jobs.first().or(all.first()) else {
        bail!("no actions file to run");
    };
    let setup = args.setup.load(&args.start, &warm_up.actions, registry)?;
    say_skipped(out, setup.skipped_parts())?;
    if args.resume {
        match &finished.from {
            Some(from) => say!(
                out,
                "resuming: {} kept from {} ({} of its lines not), {} to run",
                episodes(finished.kept.len()),
                shown(from),
                finished.dropped,
                episodes(jobs.len())
            ),
            None => say!(
                out,
                "resuming: no manifest in {} to resume from; running all {}",
                shown(&dir),
                episodes(jobs.len())
            ),
        }
    }
    if !dir.as_os_str().is_empty() {
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create the directory {}", dir.display()))?;
    }
    let dataset = match &args.dataset {
        Some(path) => Some(dataset::create(path, args, &setup, existing)?),
        None => None,
    };
    let signals = Signals::catch()?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut report = RolloutReport::new(jobs.len());
    let stop = || signals.caught().is_some();
    let options = RolloutOptions {
        pool: PoolOptions {
            threads,
            stop: Some(&stop),
            report_every: report.every,
        },
        existing,
        manifest: Some(manifest),
        keep: finished.kept,
    };
    let progress = |p: &_| report.update(p);
    let run = match &dataset {
        Some(dataset) => dataset::run(dataset, &setup, &all, &jobs, &options, progress),
        None => run_rollout(&setup, &jobs, &options, progress),
    };
    let run = match run {
        Ok(run) => run,
        Err(e @ PoolError::Thread { .. }) => {
            bail!("{e}: try fewer --threads, or raise the process or memory limit")
        }
        Err(e) => return Err(e.into()),
    };
    report.finish();
    let threads = run.pool.threads;

    // Report: the failures in episode order, then the stop or the total.
    let mut stderr = std::io::stderr().lock();
    let (mut failed, mut stopped, mut done, mut substeps) = (0, Vec::new(), 0, 0);
    let mut not_started = 0;
    for (job, result) in jobs.iter().zip(run.pool.results) {
        match result {
            None => not_started += 1,
            Some(Ok(run)) => {
                done += 1;
                substeps += run.summary.substeps;
            }
            Some(Err(TraceRunError::Interrupted { .. })) => {
                // Only a .partial that is there is named as kept.
                let partial = partial_path(&job.trace);
                stopped.push(partial.is_file().then_some(partial));
            }
            Some(Err(e)) => {
                failed += 1;
                substeps += e.kept().map_or(0, |kept| kept.rows);
                // An error of the actions reader names the file already.
                let cause = error_text(&anyhow::Error::new(e));
                let file = job.actions.display().to_string();
                let line = match cause.strip_prefix(&file) {
                    Some(rest) if rest.starts_with(':') => cause,
                    _ => format!("{file}: {cause}"),
                };
                let _ = writeln!(stderr, "error: {}", one_line(&line));
            }
        }
    }
    let shard = shard.map_or(String::new(), |shard| {
        format!(" (shard {shard} of {})", all.len())
    });
    // The dataset is put in place when every episode is in it.
    let all_done = failed == 0 && stopped.is_empty() && not_started == 0;
    let dataset = dataset.map(|d| dataset::end(d, all_done));
    let mut dataset_failed = false;
    let dataset = dataset.map(|end| {
        end.unwrap_or_else(|error| {
            let _ = writeln!(stderr, "error: {error}");
            dataset_failed = true;
            "no dataset".to_owned()
        })
    });
    if let Some((signal, code)) = signals.caught() {
        let kept: Vec<String> = stopped.iter().flatten().map(|p| shown(p)).collect();
        let kept = match (&dataset, stopped.len(), kept.len()) {
            (Some(dataset), ..) => dataset.clone(),
            (None, 0, _) => "no episode was running".to_owned(),
            (None, _, 0) => "the episodes that were running had written no rows".to_owned(),
            _ => format!(
                "the rows so far of the episodes that were running are in {}",
                kept.join(", ")
            ),
        };
        return Err(Interrupted {
            signal,
            code,
            what: format!(
                "{done} of {}{shard} complete, {failed} failed, {} stopped at a policy step, {not_started} not started; {kept}",
                episodes(jobs.len()),
                stopped.len(),
            ),
        }
        .into());
    }
    if not_started > 0 {
        // No signal: every worker stopped, for want of a sim.
        failed += not_started;
        let _ = writeln!(
            stderr,
            "error: {} not started: no worker could make a sim for them (the error above)",
            episodes(not_started)
        );
    }
    // A manifest that could not be written fails the run, but it is not
    // an episode: it is not counted among the failed ones.
    let mut manifest_failed = false;
    let manifest = match run.manifest {
        Some(Ok(path)) => format!(", manifest {}", shown(&path)),
        Some(Err(e)) => {
            manifest_failed = true;
            let _ = writeln!(stderr, "error: {}", error_line(&anyhow::Error::new(e)));
            ", no manifest".to_owned()
        }
        None => String::new(),
    };
    let written = match dataset {
        Some(dataset) => dataset,
        None => format!("traces in {}", shown(&dir)),
    };
    say!(
        out,
        "rollout: {}{shard}, {failed} failed, {substeps} substeps in {:.2} s ({threads} thread{}); {written}{manifest}",
        episodes(jobs.len()),
        started.elapsed().as_secs_f64(),
        if threads == 1 { "" } else { "s" },
    );
    if failed > 0 || manifest_failed || dataset_failed {
        out.flush().context("cannot write to standard output")?;
        return Err(Reported.into());
    }
    Ok(())
}

/// `--dataset`: the robomimic dataset the episodes go into.
#[cfg(feature = "hdf5")]
mod dataset {
    use std::path::Path;

    use crate::dataset::{env_args, DatasetContent, DatasetWriter};
    use crate::episodes::{EpisodeSetup, Job, PoolError, PoolProgress};
    use crate::files::Existing;
    use crate::observation::ObservationSpec;
    use crate::rollout::{run_rollout_to_dataset, RolloutOptions, RolloutRun};
    use anyhow::{Context, Result};

    use super::Args;
    use crate::cli::output::shown;

    /// The writer, its `.partial` created: what `--obs` names, on the
    /// model, with the run's `env_args`.
    pub fn create(
        path: &Path,
        args: &Args,
        setup: &EpisodeSetup,
        existing: Existing,
    ) -> Result<DatasetWriter> {
        let given: Vec<&str> = match args.obs.is_empty() {
            true => vec!["qpos", "qvel"],
            false => args.obs.iter().map(String::as_str).collect(),
        };
        // KEY=TERM, or TERM as its own key.
        let (keys, terms): (Vec<&str>, Vec<&str>) = (given.iter())
            .map(|g| g.split_once('=').unwrap_or((g, g)))
            .unzip();
        let model = setup.model();
        let observations = ObservationSpec::new(model, &terms).context("--obs")?;
        let control_freq = 1.0 / (setup.substeps() as f64 * model.timestep());
        let model_file = std::fs::read_to_string(&args.setup.model).with_context(|| {
            format!("cannot read the model file {}", args.setup.model.display())
        })?;
        let content = DatasetContent {
            env_args: env_args(
                &args.setup.model,
                setup.config().to_json(),
                control_freq,
                &observations,
                &setup.start().state.describe(),
                false,
            ),
            keys: Some(keys.into_iter().map(str::to_owned).collect()),
            observations,
            reward: None,
            model_file,
        };
        Ok(DatasetWriter::create(
            path,
            existing,
            model,
            setup.action_dim(),
            content,
        )?)
    }

    /// The rollout into it: `jobs[k]`'s demo named by its place in `all`.
    pub fn run(
        dataset: &DatasetWriter,
        setup: &EpisodeSetup,
        all: &[Job],
        jobs: &[Job],
        options: &RolloutOptions,
        progress: impl FnMut(&PoolProgress),
    ) -> std::result::Result<RolloutRun, PoolError> {
        // A shard's demos keep their numbers in the whole rollout, so that
        // the shards' datasets can be merged.
        let place: std::collections::HashMap<&Path, usize> = (all.iter().enumerate())
            .map(|(k, job)| (job.actions.as_path(), k))
            .collect();
        let names: Vec<String> = (jobs.iter())
            .map(|job| format!("demo_{}", place[job.actions.as_path()]))
            .collect();
        run_rollout_to_dataset(setup, jobs, &names, dataset, options, progress)
    }

    /// Puts the dataset in place if every episode is in it, else leaves
    /// its `.partial`: what became of it, in words (an error when it
    /// could not be put in place).
    pub fn end(dataset: DatasetWriter, complete: bool) -> std::result::Result<String, String> {
        let (demos, are) = match dataset.demos().len() {
            0 => ("no demo".to_owned(), "is"),
            1 => ("1 demo".to_owned(), "is"),
            n => (format!("{n} demos"), "are"),
        };
        if complete {
            let path = dataset.path().to_owned();
            return match dataset.finish() {
                Ok(path) => Ok(format!("dataset {} ({demos})", shown(&path))),
                Err(e) => Err(format!(
                    "the dataset could not be put at {}: {}",
                    shown(&path),
                    crate::cli::output::error_line(&anyhow::Error::new(e))
                )),
            };
        }
        let partial = dataset.abandon();
        Ok(format!(
            "{demos} {are} in {}, not put in place: not every episode is in it",
            shown(&partial)
        ))
    }
}

#[cfg(not(feature = "hdf5"))]
mod dataset {
    use std::path::Path;

    use crate::episodes::{EpisodeSetup, Job, PoolError, PoolProgress};
    use crate::files::Existing;
    use crate::rollout::{RolloutOptions, RolloutRun};
    use anyhow::{bail, Result};

    use super::Args;

    /// Never made: no HDF5 in this build.
    pub enum Never {}

    pub fn create(path: &Path, _: &Args, _: &EpisodeSetup, _: Existing) -> Result<Never> {
        bail!(
            "cannot write {}: this mjcontrol was built without the `hdf5` feature \
             (cargo build --features hdf5, with libhdf5-dev installed)",
            path.display()
        )
    }

    pub fn run(
        dataset: &Never,
        _: &EpisodeSetup,
        _: &[Job],
        _: &[Job],
        _: &RolloutOptions,
        _: impl FnMut(&PoolProgress),
    ) -> std::result::Result<RolloutRun, PoolError> {
        match *dataset {}
    }

    pub fn end(dataset: Never, _: bool) -> std::result::Result<String, String> {
        match dataset {}
    }
}

/// `1 episode`, `2 episodes`.
fn episodes(n: usize) -> String {
    format!("{n} episode{}", if n == 1 { "" } else { "s" })
}

/// `--shard I/N` with integers 0 <= I < N.
fn parse_shard(text: &str) -> Result<Shard> {
    let parsed = text
        .split_once('/')
        .and_then(|(i, n)| Shard::new(i.trim().parse().ok()?, n.trim().parse().ok()?));
    match parsed {
        Some(shard) => Ok(shard),
        None => bail!("--shard {text:?}: give I/N with integers 0 <= I < N, e.g. --shard 0/4"),
    }
}

/// The jobs of the actions files that `--actions` names, a directory
/// standing for its `*.csv` files: in sorted order, each checked to be a
/// regular file, its trace in `dir`, no two traces the same file.
pub(super) fn list_jobs(given: &[PathBuf], dir: &Path) -> Result<Vec<Job>> {
    let mut files = Vec::new();
    for path in given {
        if !std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
            files.push(path.clone());
            continue;
        }
        let entries = std::fs::read_dir(path)
            .with_context(|| format!("cannot read the actions directory {}", path.display()))?;
        let before = files.len();
        for entry in entries {
            let entry = entry
                .with_context(|| format!("cannot read the actions directory {}", path.display()))?;
            let name = entry.file_name();
            if Path::new(&name).extension().is_some_and(|e| e == "csv") {
                files.push(path.join(name));
            }
        }
        if files.len() == before {
            bail!(
                "the actions directory {} holds no *.csv file",
                path.display()
            );
        }
    }
    files.sort();
    let mut jobs = RolloutJobs::new(dir);
    for file in files {
        check_input(&file, "actions")?;
        jobs.push(file)?;
    }
    Ok(jobs.into_jobs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_is_i_of_n_with_i_below_n() {
        assert_eq!(parse_shard("1/4").unwrap(), Shard::new(1, 4).unwrap());
        assert_eq!(parse_shard(" 0 / 2 ").unwrap(), Shard::new(0, 2).unwrap());
        for bad in ["4/4", "0/0", "-1/4", "1", "a/b", "1/4/2"] {
            let error = parse_shard(bad).unwrap_err().to_string();
            assert!(error.starts_with(&format!("--shard {bad:?}: ")), "{error}");
        }
    }
}
