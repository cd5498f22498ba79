//! `mjcontrol gather`: the check after a rollout run in shards, from the
//! manifests and the files they name alone (the library's
//! `gather::gather`).

use std::io::Write;
use std::path::PathBuf;

use crate::gather::gather;
use anyhow::{Context, Result};

use super::rollout::list_jobs;
use crate::cli::output::one_line;
use crate::cli::Reported;

/// Check a rollout's manifests (every shard's, in one or more
/// directories): every shard's manifest in place, every episode there
/// exactly once, its status ok and its trace of the recorded sha256.
/// Lists what is missing or wrong on stderr and exits with 1, or says
/// that all is whole.
#[derive(clap::Args)]
pub struct Args {
    /// The rollouts' --out directories (shards may share one).
    #[arg(required = true, num_args = 1.., value_name = "DIR")]
    dirs: Vec<PathBuf>,
    /// The rollout's actions files (or directories of them), as given to
    /// rollout: then an episode that no manifest lists (a shard stopped
    /// before it started it) is found too.
    #[arg(long, num_args = 1.., value_name = "ACTIONS")]
    actions: Vec<PathBuf>,
}

pub fn run(out: &mut impl Write, args: &Args) -> Result<()> {
    let expected = match args.actions.is_empty() {
        true => None,
        false => Some(list_jobs(&args.actions, &args.dirs[0])?),
    };
    let gathered = gather(&args.dirs, expected.as_deref())?;
    let shards = match gathered.shards {
        Some(n) => format!("{n} shards"),
        None => "1 manifest".to_owned(),
    };
    if gathered.is_complete() {
        say!(
            out,
            "gather: all {} episodes of {shards} are there once, ok, and of their recorded sha256{}",
            gathered.whole,
            if expected.is_some() { " (every actions file among them)" } else { "" }
        );
        return Ok(());
    }
    let mut stderr = std::io::stderr().lock();
    for problem in &gathered.problems {
        let _ = writeln!(stderr, "error: {}", one_line(&with_flags(problem)));
    }
    say!(
        out,
        "gather: {} problem{} ({} episodes of {shards} whole)",
        gathered.problems.len(),
        if gathered.problems.len() == 1 {
            ""
        } else {
            "s"
        },
        gathered.whole
    );
    out.flush().context("cannot write to standard output")?;
    Err(Reported.into())
}

/// A problem of [`gather`](crate::gather::gather), which names the
/// library's ways, with the command line's flags instead.
fn with_flags(problem: &str) -> String {
    problem
        .replace(
            "; resume it: rollout::finished_episodes)",
            "; rerun it with --resume)",
        )
        .replace(
            "gather checks rollouts into traces (rollout::run_rollout)",
            "gather checks rollouts into traces (--out)",
        )
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_command_line_names_its_flags_in_gather_s_problems() {
        assert_eq!(
            super::with_flags(
                "manifest-2-of-3.jsonl: missing, only d/manifest-2-of-3.jsonl.partial (the shard \
                 was killed or is still running; resume it: rollout::finished_episodes)"
            ),
            "manifest-2-of-3.jsonl: missing, only d/manifest-2-of-3.jsonl.partial (the shard was \
             killed or is still running; rerun it with --resume)"
        );
        assert_eq!(
            super::with_flags(
                "ep_1: a demo in the dataset d.hdf5, not a trace: gather checks rollouts into \
                 traces (rollout::run_rollout) (d/manifest.jsonl line 1)"
            ),
            "ep_1: a demo in the dataset d.hdf5, not a trace: gather checks rollouts into traces \
             (--out) (d/manifest.jsonl line 1)"
        );
    }
}
