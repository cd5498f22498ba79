//! The `mjcontrol` command line, as a library function: the binary is
//! [`main`], and a binary of your own that calls [`main_with`] is the same
//! command line with your controller types ([`Registry::register`]) in
//! the configs it reads (`examples/my_mjcontrol.rs`). Behind the `cli`
//! feature (a default one).
//!
//! Errors are one line on stderr, `error: ` and the error with its causes,
//! and exit status 1; a failed write to stdout (a closed pipe, a full disk)
//! is such an error too. Inputs must be regular files; an output is
//! written as `OUT.partial` and renamed, never replaces a special file or
//! an input, and replaces an existing file only with `--force`. SIGINT or
//! SIGTERM during a run stops it at the next policy step, keeps the trace
//! so far in its `.partial` file, says so, and exits with 130 or 143 (a
//! second signal ends the process at once).
//!
//! `rollout` runs many actions files, each one episode exactly as `replay`
//! runs it (the same library function, `mjcontrol::episodes`), on a pool
//! of threads (`mjcontrol::rollout`); a failed episode is one `error:` line naming its actions
//! file, the others finish, and the exit status is 1. It writes
//! `DIR/manifest.jsonl` (a shard `DIR/manifest-I-of-N.jsonl`): a line per
//! episode (docs/scale-out.md); `gather` checks those of every shard.
//!
//! One module per subcommand in `commands/`, each parsing its arguments
//! and calling the library; the argument groups several share in `args`;
//! signals, progress and the output-path policy in their own modules.

#![forbid(unsafe_code)]

use std::io::Write;

use anyhow::Context;
use clap::{Parser, Subcommand};

use crate::config::Registry;

/// `writeln!` to the output, a failed write being an error of the command.
macro_rules! say {
    ($out:expr) => {
        writeln!($out).context("cannot write to standard output")?
    };
    ($out:expr, $($arg:tt)*) => {
        writeln!($out, $($arg)*).context("cannot write to standard output")?
    };
}

mod args;
mod commands;
mod output;
mod progress;
mod signals;

use commands::{adapt, demo, gather, inspect, plot, render, replay, rollout};
use signals::Interrupted;

#[derive(Parser)]
#[command(
    name = "mjcontrol",
    version,
    about = "robosuite's control stack (joint, operational space, gripper and mobile base controllers) on the MuJoCo physics engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// The subcommands, each with its own arguments (its module's `Args`,
/// whose doc comment is its help).
#[derive(Subcommand)]
enum Command {
    Demo(demo::Args),
    Replay(replay::Args),
    Rollout(rollout::Args),
    Gather(gather::Args),
    Render(render::Args),
    Inspect(inspect::Args),
    Adapt(adapt::Args),
    Plot(plot::Args),
}

/// The `mjcontrol` binary: parses the process's arguments, runs the
/// command with robosuite's controller types, and exits as the command
/// line does (status 0, or 1 after one `error:` line on stderr, or 130 or
/// 143 after a signal).
pub fn main() {
    main_with(Registry::robosuite())
}

/// [`main`] with the controller and composite types of `registry`: what
/// `--config` files (and `inspect --config`) may name. Start from
/// [`Registry::robosuite`] and [`register`](Registry::register) your
/// own; `examples/my_mjcontrol.rs` is such a binary.
pub fn main_with(registry: Registry) {
    let cli = Cli::parse();
    let mut out = std::io::stdout().lock();
    let registry = &registry;
    let result = match &cli.command {
        None => demo::run(&mut out, &demo::Args::default()),
        Some(Command::Demo(args)) => demo::run(&mut out, args),
        Some(Command::Replay(args)) => replay::run(&mut out, args, registry),
        Some(Command::Rollout(args)) => rollout::run(&mut out, args, registry),
        Some(Command::Gather(args)) => gather::run(&mut out, args),
        Some(Command::Render(args)) => render::run(&mut out, args),
        Some(Command::Inspect(args)) => inspect::run(&mut out, args, registry),
        Some(Command::Adapt(args)) => adapt::run(&mut out, args),
        Some(Command::Plot(args)) => plot::run(&mut out, args, registry),
    };
    let result = result.and_then(|()| out.flush().context("cannot write to standard output"));
    if let Err(e) = result {
        if e.downcast_ref::<Reported>().is_none() {
            // `{:#}`: the error and its causes, each once, on one line.
            // Control characters (of a file name, say) escaped.
            let _ = writeln!(std::io::stderr(), "error: {}", output::error_line(&e));
        }
        let code = e.downcast_ref::<Interrupted>().map_or(1, |i| i.code);
        std::process::exit(code);
    }
}

/// A command that failed and has said why on stderr already: exit status
/// 1, nothing more printed.
#[derive(Debug)]
struct Reported;

impl std::fmt::Display for Reported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the errors are reported above")
    }
}

impl std::error::Error for Reported {}
