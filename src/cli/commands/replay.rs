//! `mjcontrol replay`: one actions file, one episode, one trace; or
//! robosuite's demo file (`--demo`), one trace per demo with its drift
//! from the recorded states.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::config::Registry;
use crate::files::ActionsFile;
use crate::replay::TraceOptions;
use anyhow::{Context, Result};

use super::say_skipped;
use crate::cli::args::{reword, ForceArgs, SetupArgs, StartArgs};
use crate::cli::output::shown;
use crate::cli::output::{check_cli_output, check_input};
use crate::cli::signals::Signals;

/// Replay an actions CSV through the configured controllers, writing a
/// trace of every physics substep (state, controls, commanded velocities);
/// or replay the demos of a robosuite demo file (--demo) and report how
/// far each drifts from its recorded states.
#[derive(clap::Args)]
#[command(mut_args(reword(
    "force",
    "Replace an existing trace file (never a directory, link or special file)"
)))]
#[command(mut_arg("keyframe", |a| a.conflicts_with("demo")))]
#[command(
    override_usage = "mjcontrol replay --model <MODEL> --config <CONFIG> --actions <ACTIONS> \
                            --trace <TRACE> [OPTIONS]\n       \
                            mjcontrol replay --demo <DEMO> [--episode <EPISODE>]... --trace <TRACE> \
                            [OPTIONS]"
)]
pub struct Args {
    #[command(flatten)]
    setup: Option<SetupArgs>,
    /// One row per policy step: the parts' actions concatenated in
    /// body_part_ordering, unquoted numbers; an optional first row of
    /// column names is skipped.
    #[arg(long, required_unless_present = "demo")]
    actions: Option<PathBuf>,
    /// A robosuite demo file (HDF5, as robosuite 1.5's
    /// collect_human_demonstrations.py writes it): each demo runs on its
    /// own model_file (adapted for MuJoCo 2.2.2 in memory when needed),
    /// from its first recorded state, with the controllers its env_info
    /// names; in place of --model, --config and --actions.
    #[arg(long, conflicts_with_all = ["model", "config", "actions"])]
    demo: Option<PathBuf>,
    /// A demo of the --demo file to replay, e.g. demo_1 (repeat for
    /// several) [default: all of them].
    #[arg(long, requires = "demo")]
    episode: Vec<String>,
    /// The drift reported for each demo: the first recorded state whose
    /// qpos differs from the replay's by more than this (metres, radians;
    /// another MuJoCo build's physics drifts by 1e-6 to 1e-4 over 30 steps
    /// of a contact-free scene) [default: 1e-3].
    #[arg(long, requires = "demo")]
    tolerance: Option<f64>,
    /// Reset the controllers at the demo's first recorded state, not
    /// where robosuite resets them (the robot's init_qpos, as robosuite's
    /// playback and its DataCollectionWrapper do).
    #[arg(long, requires = "demo")]
    reset_at_first_state: bool,
    /// Trace output (written as TRACE.partial until the run succeeds; a
    /// regular TRACE.partial left by an earlier run is replaced). With
    /// --demo and more than one demo: a directory, one DEMO.csv each.
    #[arg(long)]
    trace: PathBuf,
    #[command(flatten)]
    force: ForceArgs,
    #[command(flatten)]
    start: StartArgs,
}

pub fn run(out: &mut impl Write, args: &Args, registry: &Registry) -> Result<()> {
    if let Some(demo) = &args.demo {
        return run_demo(out, args, demo);
    }
    let (Some(setup), Some(actions)) = (&args.setup, &args.actions) else {
        anyhow::bail!("replay needs --model, --config and --actions, or --demo");
    };
    setup.check_inputs()?;
    check_input(actions, "actions")?;
    let existing = args.force.existing();
    let inputs = [&setup.model, &setup.config, actions].map(PathBuf::as_path);
    check_cli_output(&args.trace, existing, inputs)?;
    let episode = setup.load(&args.start, actions, registry)?;
    say_skipped(out, episode.skipped_parts())?;
    let actions = ActionsFile::open(actions, episode.action_dim())?.stream()?;
    let mut sim = episode.sim()?;
    let signals = Signals::catch()?;
    let stop = || signals.caught().is_some();
    let options = TraceOptions {
        existing,
        stop: Some(&stop),
    };
    let run = signals.traced(episode.run(&mut sim, actions, &args.trace, options))?;
    say!(
        out,
        "replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
        run.summary.policy_steps,
        episode.substeps(),
        run.summary.time,
        shown(&run.path)
    );
    Ok(())
}

#[cfg(not(feature = "hdf5"))]
fn run_demo(_: &mut impl Write, _: &Args, demo: &Path) -> Result<()> {
    anyhow::bail!(
        "cannot read {}: this mjcontrol was built without the `hdf5` feature \
         (cargo build --features hdf5, with libhdf5-dev installed)",
        demo.display()
    )
}

/// `--demo`: each chosen demo replayed into its trace, its drift said.
#[cfg(feature = "hdf5")]
fn run_demo(out: &mut impl Write, args: &Args, demo_path: &Path) -> Result<()> {
    use crate::dataset::{
        replay_demo, ControllerReset, DemoFile, DemoReplayOptions, DEFAULT_TOLERANCE,
    };
    use crate::sim::{Arena, ArenaSize, ModelCache};
    use crate::sink::TraceFile;

    use crate::cli::output::check_out_dir;

    check_input(demo_path, "demo file")?;
    let tolerance = args.tolerance.unwrap_or(DEFAULT_TOLERANCE);
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        anyhow::bail!("--tolerance {tolerance}: give a finite number, 0 or more");
    }
    let file = DemoFile::open(demo_path)?;
    let names = chosen_demos(&file, &args.episode)?;
    let existing = args.force.existing();
    let traces: Vec<PathBuf> = if names.len() == 1 {
        vec![args.trace.clone()]
    } else {
        check_out_dir(&args.trace)?;
        names
            .iter()
            .map(|name| args.trace.join(format!("{name}.csv")))
            .collect()
    };
    for trace in &traces {
        check_cli_output(trace, existing, [demo_path])?;
    }
    let config = file.controller_config()?;
    let robot = file.robots().ok().and_then(|r| r.into_iter().next());
    if names.len() > 1 {
        std::fs::create_dir_all(&args.trace)
            .with_context(|| format!("cannot create the directory {}", args.trace.display()))?;
    }
    say!(
        out,
        "{}: {} demos of {} recorded by robosuite {} on its MuJoCo; replayed on MuJoCo {}: \
         another build's physics, so the states drift from the recorded ones",
        shown(demo_path),
        file.demo_names().len(),
        file.env(),
        file.repository_version()
            .unwrap_or("(version not recorded)"),
        super::mujoco_version_text()
    );
    let signals = Signals::catch()?;
    let stop = || signals.caught().is_some();
    // `fit`: the first demo on the model's own arena, the others on the
    // arena fitted to what it used.
    let cache = ModelCache::from_env();
    let mut arena = match args.start.arena.arena {
        Arena::Fit => Arena::Model,
        given => given,
    };
    for (name, trace) in names.iter().zip(&traces) {
        let demo = file.demo(name)?;
        let options = DemoReplayOptions {
            arena,
            cache: cache.as_ref(),
            tolerance,
            control_freq: args.start.control_freq,
            allow_dropped_contacts: args.start.allow_dropped_contacts,
            reset: if args.reset_at_first_state {
                ControllerReset::FirstState
            } else {
                ControllerReset::RobotInitQpos
            },
            stop: Some(&stop),
        };
        let output = TraceFile::new(trace, existing);
        let run = match replay_demo(&demo, robot.as_deref(), &config, output, options) {
            Ok(run) => run,
            Err(e) => {
                let e = signals.traced(Err(e)).map(drop);
                return e.with_context(|| format!("demo {name:?}"));
            }
        };
        if !run.changes.is_empty() {
            let approximate = run.changes.iter().filter(|c| !c.exact).count();
            say!(
                out,
                "{name}: model_file adapted for MuJoCo 2.2.2 in memory: {} changes ({})",
                run.changes.len(),
                match approximate {
                    0 => "all exact".to_owned(),
                    n => format!("{n} approximate"),
                }
            );
        }
        say_skipped(out, &run.skipped_parts)?;
        say!(out, "{name}: controllers reset {}", run.reset);
        if args.start.arena.arena == Arena::Fit && arena == Arena::Model {
            let fitted = ArenaSize::fitted(run.arena_used, run.arena);
            arena = Arena::Size {
                njmax: Some(fitted.njmax),
                nconmax: Some(fitted.nconmax),
                nstack: Some(fitted.nstack),
            };
            say!(
                out,
                "{name}: arena for the next demos fitted to what it used ({}): {fitted}",
                run.arena_used
            );
        }
        let summary = &run.run.summary;
        say!(
            out,
            "{name}: replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
            summary.policy_steps,
            run.substeps,
            summary.time,
            shown(&run.run.path)
        );
        let d = &run.drift;
        let verdict = match d.first_over {
            None => format!("within {tolerance:e} throughout"),
            Some(state) => format!("past {tolerance:e} from state {state} on"),
        };
        say!(
            out,
            "{name}: drift over {} recorded states: max |qpos - recorded| {:.3e} (qpos[{}] at \
             state {}), max |qvel - recorded| {:.3e}; {verdict}",
            d.states(),
            d.max_qpos,
            d.max_qpos_at.1,
            d.max_qpos_at.0,
            d.max_qvel
        );
        if d.max_time > 1e-9 {
            say!(
                out,
                "{name}: the replay's times differ from the recorded ones by up to {:.3e} s: \
                 the control rate is not the recording's (--control-freq)",
                d.max_time
            );
        }
    }
    Ok(())
}

/// The demos `--episode` names (all the file's when none), each once.
#[cfg(feature = "hdf5")]
fn chosen_demos(file: &crate::dataset::DemoFile, given: &[String]) -> Result<Vec<String>> {
    if given.is_empty() {
        return Ok(file.demo_names().to_vec());
    }
    let mut names: Vec<String> = Vec::with_capacity(given.len());
    for name in given {
        if !file.demo_names().contains(name) {
            return Err(crate::Error::UnknownDemo {
                path: file.path().to_owned(),
                name: name.clone(),
                available: file.demo_names().to_vec(),
            }
            .into());
        }
        if names.contains(name) {
            anyhow::bail!("--episode {name} is given twice");
        }
        names.push(name.clone());
    }
    Ok(names)
}
