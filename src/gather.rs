//! The gather check of a rollout run in shards (`mjcontrol gather`):
//! from the manifests ([`ManifestEntry`]) and the files they name alone,
//! that every shard's manifest is in place, every episode is there exactly
//! once, with status `ok`, and its trace has the SHA-256 its line gives.
//!
//! The episodes a shard never started (a run stopped by a signal lists
//! those that were running as failed and leaves out the rest) appear in
//! no manifest: give the actions files ([`gather`]'s `expected`) to have
//! them found too.
#![forbid(unsafe_code)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use crate::episodes::Job;
use crate::error::{Error, Result};
use crate::files::partial_path;
use crate::rollout::{sha256_file, ManifestEntry, ManifestStatus};

/// What [`gather`] found: the episodes that are whole, and every problem,
/// one line each.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct Gathered {
    /// The manifests read.
    pub manifests: Vec<PathBuf>,
    /// The shard count (`None` for an unsharded `manifest.jsonl`).
    pub shards: Option<usize>,
    /// Episodes present once, `ok`, their trace of the recorded SHA-256.
    pub whole: usize,
    /// What is missing or wrong, one line each, in a stable order.
    pub problems: Vec<String>,
}

impl Gathered {
    /// Whether every episode is there once, ok and whole.
    pub fn is_complete(&self) -> bool {
        self.problems.is_empty()
    }
}

/// A manifest's name: `manifest.jsonl`, or `manifest-I-of-N.jsonl`.
fn shard_of(name: &str) -> Option<Option<(usize, usize)>> {
    if name == "manifest.jsonl" {
        return Some(None);
    }
    let rest = name.strip_prefix("manifest-")?.strip_suffix(".jsonl")?;
    let (i, n) = rest.split_once("-of-")?;
    let (i, n) = (i.parse().ok()?, n.parse().ok()?);
    (i < n).then_some(Some((i, n)))
}

/// Checks the manifests in `dirs` (each a rollout's `--out`, shards
/// sharing one or not), and, given `expected` (the rollout's jobs, as its
/// actions files list them), that each of them is among the episodes.
///
/// Errors: a directory that cannot be read. Everything else is a problem
/// in [`Gathered::problems`].
pub fn gather(dirs: &[PathBuf], expected: Option<&[Job]>) -> Result<Gathered> {
    let mut gathered = Gathered::default();
    let mut problems = Vec::new();
    // (N or None) -> shard index -> manifest; and the .partial ones.
    let mut sets: BTreeMap<Option<usize>, BTreeMap<usize, Vec<PathBuf>>> = BTreeMap::new();
    let mut partials: BTreeMap<(Option<usize>, usize), PathBuf> = BTreeMap::new();
    let mut read = BTreeSet::new();
    for dir in dirs {
        // A directory named twice is read once.
        if !read.insert(std::fs::canonicalize(dir).unwrap_or_else(|_| dir.clone())) {
            continue;
        }
        let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
            action: "read the rollout directory",
            path: dir.clone(),
            source,
        })?;
        let mut names: Vec<String> = entries
            .flatten()
            .filter_map(|e| e.file_name().into_string().ok())
            .collect();
        names.sort();
        let mut found = false;
        for name in names {
            let (name, partial) = match name.strip_suffix(".partial") {
                Some(stem) => (stem.to_owned(), true),
                None => (name, false),
            };
            let Some(shard) = shard_of(&name) else {
                continue;
            };
            found = true;
            let (n, i) = (shard.map(|(_, n)| n), shard.map_or(0, |(i, _)| i));
            if partial {
                partials.insert((n, i), dir.join(format!("{name}.partial")));
            } else {
                sets.entry(n)
                    .or_default()
                    .entry(i)
                    .or_default()
                    .push(dir.join(name));
            }
        }
        if !found {
            problems.push(format!("{}: no manifest in it", dir.display()));
        }
    }
    if sets.len() > 1 {
        let kinds: Vec<String> = sets
            .keys()
            .map(|n| n.map_or("manifest.jsonl".to_owned(), |n| format!("shards of {n}")))
            .collect();
        problems.push(format!(
            "manifests of more than one run: {} (gather one run's)",
            kinds.join(", ")
        ));
    }
    for (&n, shards) in &sets {
        gathered.shards = n;
        for i in 0..n.unwrap_or(1) {
            match shards.get(&i).map(Vec::as_slice) {
                Some([_]) => {}
                Some(many) => problems.push(format!(
                    "shard {i}: {} manifests: {}",
                    many.len(),
                    shown(many)
                )),
                None => {
                    let name = n.map_or("manifest.jsonl".to_owned(), |n| {
                        format!("manifest-{i}-of-{n}.jsonl")
                    });
                    problems.push(match partials.get(&(n, i)) {
                        Some(p) => format!(
                            "{name}: missing, only {} (the shard was killed or is still running; \
                             resume it: rollout::finished_episodes)",
                            p.display()
                        ),
                        None => format!("{name}: missing (shard {i} has not run)"),
                    });
                }
            }
        }
    }
    // Every line of every manifest: each episode once, ok and whole.
    let mut seen: BTreeMap<String, String> = BTreeMap::new();
    for manifest in sets.values().flat_map(|s| s.values().flatten()) {
        gathered.manifests.push(manifest.clone());
        let dir = manifest.parent().unwrap_or(Path::new(""));
        let text = match std::fs::read_to_string(manifest) {
            Ok(text) => text,
            Err(e) => {
                problems.push(format!("{}: cannot read it: {e}", manifest.display()));
                continue;
            }
        };
        let file = manifest
            .file_name()
            .map_or(String::new(), |f| f.to_string_lossy().into_owned());
        for (k, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let at = format!("{file} line {}", k + 1);
            let entry: ManifestEntry = match serde_json::from_str(line) {
                Ok(entry) => entry,
                Err(e) => {
                    problems.push(format!("{at}: not a manifest line: {e}"));
                    continue;
                }
            };
            let name = entry.episode.clone();
            if let Some(first) = seen.insert(name.clone(), at.clone()) {
                problems.push(format!("{name}: twice, in {first} and {at}"));
                continue;
            }
            match check_entry(&entry, dir) {
                Ok(()) => gathered.whole += 1,
                Err(why) => problems.push(format!("{name}: {why} ({at})")),
            }
        }
    }
    if let Some(jobs) = expected {
        let asked: BTreeSet<String> = jobs.iter().map(episode_name).collect();
        for name in asked.iter().filter(|n| !seen.contains_key(*n)) {
            problems.push(format!("{name}: in no manifest"));
        }
        for (name, at) in seen.iter().filter(|(n, _)| !asked.contains(*n)) {
            problems.push(format!("{name}: not among the actions files ({at})"));
        }
    }
    gathered.problems = problems;
    Ok(gathered)
}

/// The episode name a job's manifest line has: its trace's stem.
fn episode_name(job: &Job) -> String {
    job.trace
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned())
}

/// Why a line's episode is not whole, if it is not.
fn check_entry(entry: &ManifestEntry, dir: &Path) -> std::result::Result<(), String> {
    if entry.status != ManifestStatus::Ok {
        let error = entry.error.as_deref().unwrap_or("no error recorded");
        return Err(format!("failed: {error}"));
    }
    if let Some(dataset) = &entry.dataset {
        return Err(format!(
            "a demo in the dataset {dataset}, not a trace: gather checks rollouts into traces (rollout::run_rollout)"
        ));
    }
    let (Some(trace), Some(sha256)) = (&entry.trace, &entry.sha256) else {
        return Err("ok, but its line names no trace or sha256".to_owned());
    };
    let path = dir.join(trace);
    if !path.is_file() {
        let partial = partial_path(&path);
        return Err(match partial.is_file() {
            true => format!("{trace} is missing (only its .partial is there)"),
            false => format!("{trace} is missing"),
        });
    }
    match sha256_file(&path) {
        Ok(sum) if &sum == sha256 => Ok(()),
        Ok(_) => Err(format!(
            "{trace} does not have the recorded sha256 (changed since it was written)"
        )),
        Err(e) => Err(e.to_string()),
    }
}

fn shown(paths: &[PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(", ")
}
