//! `mjcontrol replay`: one actions file, one episode, one trace.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use mjcontrol::files::read_actions;
use mjcontrol::replay::TraceOptions;

use super::say_skipped;
use crate::args::{reword, ForceArgs, SetupArgs, StartArgs};
use crate::output::shown;
use crate::output::{check_cli_output, check_input};
use crate::signals::Signals;

/// Replay an actions CSV through the configured controllers, writing a
/// trace of every physics substep (state, controls, commanded velocities).
#[derive(clap::Args)]
#[command(mut_args(reword(
    "force",
    "Replace an existing trace file (never a directory, link or special file)"
)))]
pub struct Args {
    #[command(flatten)]
    setup: SetupArgs,
    /// One row per policy step: the parts' actions concatenated in
    /// body_part_ordering, unquoted numbers; an optional first row of
    /// column names is skipped.
    #[arg(long)]
    actions: PathBuf,
    /// Trace output (written as TRACE.partial until the run succeeds;
    /// a regular TRACE.partial left by an earlier run is replaced).
    #[arg(long)]
    trace: PathBuf,
    #[command(flatten)]
    force: ForceArgs,
    #[command(flatten)]
    start: StartArgs,
}

pub fn run(out: &mut impl Write, args: &Args) -> Result<()> {
    args.setup.check_inputs()?;
    check_input(&args.actions, "actions")?;
    let existing = args.force.existing();
    let inputs = [&args.setup.model, &args.setup.config, &args.actions].map(PathBuf::as_path);
    check_cli_output(&args.trace, existing, inputs)?;
    let setup = args.setup.load(&args.start)?;
    say_skipped(out, &setup)?;
    let actions = read_actions(&args.actions, setup.action_dim())?;
    let mut sim = setup.sim()?;
    let signals = Signals::catch()?;
    let stop = || signals.caught().is_some();
    let options = TraceOptions {
        existing,
        stop: Some(&stop),
    };
    let run = signals.traced(setup.run(&mut sim, &actions, &args.trace, options))?;
    say!(
        out,
        "replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
        run.summary.policy_steps,
        setup.substeps(),
        run.summary.time,
        shown(&run.path)
    );
    Ok(())
}
