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
        let _ = writeln!(stderr, "error: {}", one_line(problem));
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
