//! `mjcontrol`: robosuite's joint velocity controllers on MuJoCo, from the
//! command line. `mjcontrol` alone runs the demo.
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
//! of threads; a failed episode is one `error:` line naming its actions
//! file, the others finish, and the exit status is 1. It writes
//! `DIR/manifest.jsonl` (a shard `DIR/manifest-I-of-N.jsonl`): a line per
//! episode (docs/scale-out.md).

#![deny(unsafe_code)]

use std::ffi::OsString;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use mjcontrol::config::ControllerConfig;
use mjcontrol::control_loop::MODE_LABEL;
use mjcontrol::controllers::yaw_of;
use mjcontrol::episodes::{
    run_pool, EpisodeSetup, EpisodeStart, Job, PoolError, PoolOptions, PoolProgress, StartState,
};
use mjcontrol::files::{check_output, partial_path, read_actions, Existing};
use mjcontrol::plot::{render_svg_with, trace_file_panels_until, trace_panels, PlotContext};
use mjcontrol::render::files::{render_trace, RenderOptions};
use mjcontrol::render::{Camera, Orbit};
use mjcontrol::replay::{run_traced_with, TraceOptions, TraceRunError, TracedRun};
use mjcontrol::sim::{mujoco_version, Integrator, MjModel, MjSim};
use mjcontrol::trace::Trace;
use mjcontrol::ControlLoop;
use mjcontrol::ElementKind;

const DEMO_MODEL: &str = include_str!("../../assets/mobile_manipulator.xml");
const DEMO_CONFIG: &str = include_str!("../../assets/configs/mobile_manipulator.json");
const DEMO_SECONDS: f64 = 8.0;

/// `writeln!` to the output, a failed write being an error of the command.
macro_rules! say {
    ($out:expr) => {
        writeln!($out).context("cannot write to standard output")?
    };
    ($out:expr, $($arg:tt)*) => {
        writeln!($out, $($arg)*).context("cannot write to standard output")?
    };
}

#[derive(Parser)]
#[command(
    name = "mjcontrol",
    version,
    about = "robosuite's joint velocity controllers on the MuJoCo physics engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// How the episodes of `replay` and `rollout` start and run.
#[derive(Args, Clone)]
struct StartArgs {
    /// Policy steps per second [default: the parts' policy_freq].
    #[arg(long)]
    control_freq: Option<f64>,
    /// Start (every episode) from this keyframe instead of the model's
    /// defaults.
    #[arg(long)]
    keyframe: Option<String>,
    /// Go on when MuJoCo drops contacts or constraints because the model's
    /// <size nconmax njmax> buffers are full (they are counted, not
    /// errors); without it such a step stops the run.
    #[arg(long)]
    allow_dropped_contacts: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Run the shipped mobile manipulator through a built-in scenario; write
    /// mjcontrol-demo.csv (trace), mjcontrol-demo.svg (plot) and, where the
    /// machine can render, mjcontrol-demo.gif (animation). The default.
    Demo {
        /// Directory for the trace, the plot and the animation.
        #[arg(long, default_value = ".")]
        out_dir: PathBuf,
    },
    /// Replay an actions CSV through the configured controllers, writing a
    /// trace of every physics substep (state, controls, commanded velocities).
    Replay {
        /// MJCF model.
        #[arg(long)]
        model: PathBuf,
        /// Controller config (robosuite part or composite JSON).
        #[arg(long)]
        config: PathBuf,
        /// One row per policy step: the parts' actions concatenated in
        /// body_part_ordering, unquoted numbers; an optional first row of
        /// column names is skipped.
        #[arg(long)]
        actions: PathBuf,
        /// Trace output (written as TRACE.partial until the run succeeds;
        /// a regular TRACE.partial left by an earlier run is replaced).
        #[arg(long)]
        trace: PathBuf,
        /// Replace an existing trace file (never a directory, link or
        /// special file).
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        start: StartArgs,
    },
    /// Replay many actions CSVs, one episode each, on a pool of threads:
    /// each trace is what `replay` writes for that file alone.
    Rollout {
        /// MJCF model (loaded once, shared by all episodes).
        #[arg(long)]
        model: PathBuf,
        /// Controller config (robosuite part or composite JSON).
        #[arg(long)]
        config: PathBuf,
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
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Worker threads [default: the machine's cores; never more than
        /// the episodes].
        #[arg(long, value_name = "N")]
        threads: Option<usize>,
        /// Run only shard I of N (0 <= I < N): the episodes at positions
        /// I, I+N, I+2N, ... of the sorted list, e.g. one shard per task of
        /// a job array.
        #[arg(long, value_name = "I/N", allow_hyphen_values = true)]
        shard: Option<String>,
        /// Replace existing traces in DIR (never a directory, link or
        /// special file).
        #[arg(long)]
        force: bool,
        #[command(flatten)]
        start: StartArgs,
    },
    /// Render a trace's states offscreen (no display needed): an animated
    /// GIF of the whole run, or a PNG of one moment. No controller runs:
    /// each frame is a row's qpos, positioned by mj_forward.
    Render {
        /// MJCF model the trace was recorded on.
        #[arg(long)]
        model: PathBuf,
        /// Trace written by `replay`, `rollout` or `demo`.
        #[arg(long)]
        trace: PathBuf,
        /// Output: OUT.gif (an animation, looping) or OUT.png (one frame);
        /// written as OUT.partial and renamed.
        #[arg(long)]
        out: PathBuf,
        /// GIF frames per simulated second (1 to 50), sampled from the
        /// trace's time.
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// Frame width in pixels.
        #[arg(long, default_value_t = 480)]
        width: u32,
        /// Frame height in pixels.
        #[arg(long, default_value_t = 360)]
        height: u32,
        /// A camera of the model, by name [default: a free camera framed
        /// on the model, from its front right].
        #[arg(long, conflicts_with_all = ["track", "distance", "azimuth", "elevation"])]
        camera: Option<String>,
        /// Follow this body with the free camera (a mobile base stays in
        /// view), looking at its subtree's centre of mass.
        #[arg(long, value_name = "BODY")]
        track: Option<String>,
        /// Free camera: metres from the point looked at [default: 1.2 x
        /// the model's extent].
        #[arg(long, allow_hyphen_values = true)]
        distance: Option<f64>,
        /// Free camera: degrees about the vertical (0 looks along +x).
        #[arg(long, default_value_t = mjcontrol::render::DEFAULT_AZIMUTH, allow_hyphen_values = true)]
        azimuth: f64,
        /// Free camera: degrees above (+) or below (-) the horizontal.
        #[arg(long, default_value_t = mjcontrol::render::DEFAULT_ELEVATION, allow_hyphen_values = true)]
        elevation: f64,
        /// PNG only: the moment shown, in trace time (the last row at or
        /// before it) [default: the trace's last row].
        #[arg(long, value_name = "T")]
        time: Option<f64>,
        /// Replace an existing output file (never a directory, link or
        /// special file).
        #[arg(long)]
        force: bool,
    },
    /// List a model's joints, actuators, sites and bodies: the names a
    /// config needs.
    Inspect {
        /// MJCF model.
        #[arg(long)]
        model: PathBuf,
        /// Also resolve this controller config on the model: each part's
        /// actuators, the parts skipped, and what each action entry means.
        #[arg(long)]
        config: Option<PathBuf>,
    },
    /// Rewrite an MJCF model of newer MuJoCo (3.x: robosuite 1.5's robots)
    /// for MuJoCo 2.2.2, where 2.2.2 has an equivalent, and check that 2.2.2
    /// loads it. Prints a line per change: what it did, exact or
    /// approximate, and why. Included files are inlined into OUT.
    Adapt {
        /// The MJCF model to adapt.
        #[arg(value_name = "IN.xml")]
        input: PathBuf,
        /// The adapted model (written as OUT.partial and renamed). Write it
        /// beside IN: relative mesh and texture paths resolve against its
        /// directory.
        #[arg(value_name = "OUT.xml")]
        output: PathBuf,
        /// Replace an existing output file (never a directory, link or
        /// special file).
        #[arg(long)]
        force: bool,
    },
    /// Plot a trace as SVG: measured and commanded joint velocities, the
    /// controls, the base's path. Draws only what the trace holds.
    Plot {
        /// Trace written by `replay` or `demo`.
        #[arg(long)]
        trace: PathBuf,
        /// SVG output (a regular file: written as OUT.partial and renamed).
        #[arg(long)]
        out: PathBuf,
        /// Replace an existing output file (never a directory, link or
        /// special file).
        #[arg(long)]
        force: bool,
        /// The model of the run: names the joints and actuators.
        #[arg(long)]
        model: Option<PathBuf>,
        /// The controller config of the run (with --model): a controls chart
        /// per part and the base's path.
        #[arg(long, requires = "model")]
        config: Option<PathBuf>,
    },
}

fn main() {
    let cli = Cli::parse();
    let command = cli.command.unwrap_or(Command::Demo {
        out_dir: PathBuf::from("."),
    });
    let mut out = std::io::stdout().lock();
    let result = match command {
        Command::Demo { out_dir } => demo(&mut out, &out_dir),
        Command::Replay {
            model,
            config,
            actions,
            trace,
            force,
            start,
        } => replay(&mut out, &model, &config, &actions, (&trace, force), &start),
        Command::Rollout {
            model,
            config,
            actions,
            out: dir,
            threads,
            shard,
            force,
            start,
        } => rollout(
            &mut out,
            &RolloutArgs {
                model,
                config,
                actions,
                dir,
                threads,
                shard,
                force,
                start,
            },
        ),
        Command::Render {
            model,
            trace,
            out: file,
            fps,
            width,
            height,
            camera,
            track,
            distance,
            azimuth,
            elevation,
            time,
            force,
        } => {
            let orbit = Orbit {
                distance,
                azimuth,
                elevation,
            };
            let camera = match (camera, track) {
                (Some(name), _) => Camera::Model(name),
                (None, Some(body)) => Camera::Tracking { body, orbit },
                (None, None) => Camera::Free {
                    lookat: None,
                    orbit,
                },
            };
            let options = RenderOptions {
                width,
                height,
                camera,
                fps,
                time,
                existing: existing(force),
            };
            render(&mut out, &model, &trace, &file, &options)
        }
        Command::Inspect { model, config } => inspect(&mut out, &model, config.as_deref()),
        Command::Adapt {
            input,
            output,
            force,
        } => adapt(&mut out, &input, &output, force),
        Command::Plot {
            trace,
            out: svg,
            force,
            model,
            config,
        } => plot(
            &mut out,
            &trace,
            (&svg, force),
            model.as_deref(),
            config.as_deref(),
        ),
    };
    let result = result.and_then(|()| out.flush().context("cannot write to standard output"));
    if let Err(e) = result {
        if e.downcast_ref::<Reported>().is_none() {
            // `{:#}`: the error and its causes, each once, on one line.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
        }
        let code = e.downcast_ref::<Interrupted>().map_or(1, |i| i.code);
        std::process::exit(code);
    }
}

/// A run stopped by a signal: the message and the exit status (128 + the
/// signal's number, as a shell reports it).
#[derive(Debug)]
struct Interrupted {
    signal: &'static str,
    code: i32,
    what: String,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "interrupted by {}: {}", self.signal, self.what)
    }
}

impl std::error::Error for Interrupted {}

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

/// SIGINT, SIGTERM and SIGHUP, caught for a run: the first sets a flag
/// that the run checks at each boundary (a policy step, a frame); a second
/// one ends the process at once with the same status. A signal the process
/// was started with ignored (a background job's SIGINT, `nohup`'s SIGHUP)
/// stays ignored. SIGXFSZ (a file-size limit) is caught too, so that a
/// write past the limit fails as an ordinary write error instead of
/// killing the process.
struct Signals {
    caught: Vec<(&'static str, i32, Arc<AtomicBool>)>,
}

impl Signals {
    fn catch() -> Result<Signals> {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM, SIGXFSZ};
        let ignored = inherited_ignored_signals();
        let mut signals = Signals { caught: Vec::new() };
        for (signal, name, code) in [
            (SIGINT, "SIGINT", 130),
            (SIGTERM, "SIGTERM", 143),
            (SIGHUP, "SIGHUP", 129),
        ] {
            if ignored & (1 << (signal - 1)) != 0 {
                continue;
            }
            let flag = Arc::new(AtomicBool::new(false));
            // The shutdown first: it fires only once the flag is set.
            signal_hook::flag::register_conditional_shutdown(signal, code, flag.clone())
                .and_then(|_| signal_hook::flag::register(signal, flag.clone()))
                .with_context(|| format!("cannot catch {name}"))?;
            signals.caught.push((name, code, flag));
        }
        signal_hook::flag::register(SIGXFSZ, Arc::new(AtomicBool::new(false)))
            .context("cannot catch SIGXFSZ")?;
        Ok(signals)
    }

    /// The signal caught, if any: its name and exit status.
    fn caught(&self) -> Option<(&'static str, i32)> {
        self.caught
            .iter()
            .find(|(_, _, flag)| flag.load(Ordering::SeqCst))
            .map(|&(name, code, _)| (name, code))
    }

    /// Whether a long library call goes on past this boundary.
    fn at_boundary(&self) -> std::ops::ControlFlow<()> {
        match self.caught() {
            Some(_) => std::ops::ControlFlow::Break(()),
            None => std::ops::ControlFlow::Continue(()),
        }
    }

    /// `result`, with a stop that [`at_boundary`](Self::at_boundary) asked
    /// for as the [`Interrupted`] error of the signal.
    fn stopped<T>(&self, result: mjcontrol::Result<T>) -> Result<T> {
        if let Err(mjcontrol::Error::Stopped { what }) = &result {
            self.interrupted(|| what.clone())?;
        }
        Ok(result?)
    }

    /// An [`Interrupted`] error saying `what`, if a signal was caught.
    fn interrupted(&self, what: impl FnOnce() -> String) -> Result<()> {
        match self.caught() {
            Some((signal, code)) => Err(Interrupted {
                signal,
                code,
                what: what(),
            }
            .into()),
            None => Ok(()),
        }
    }
}

/// The signals this process was started with ignored, as a mask (bit
/// `n - 1` for signal `n`), from Linux's `/proc/self/status`; none where
/// it cannot be read.
fn inherited_ignored_signals() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|line| line.strip_prefix("SigIgn:"))
        .and_then(|mask| u64::from_str_radix(mask.trim(), 16).ok())
        .unwrap_or(0)
}

/// Runs `actions` through `control` into the trace at `path`, stopping at
/// a policy-step boundary on SIGINT or SIGTERM.
fn run<A: AsRef<[f64]>>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoIterator<Item = A>,
    path: &Path,
    existing: Existing,
    signals: &Signals,
) -> Result<TracedRun> {
    let stop = || signals.caught().is_some();
    let options = TraceOptions {
        existing,
        stop: Some(&stop),
    };
    traced(
        run_traced_with(sim, control, actions, path, options),
        signals,
    )
}

/// A traced run's result, a stop by a signal as the [`Interrupted`] error
/// of the signal.
#[allow(clippy::result_large_err)]
fn traced(
    result: std::result::Result<TracedRun, TraceRunError>,
    signals: &Signals,
) -> Result<TracedRun> {
    match result {
        Ok(run) => Ok(run),
        Err(e @ TraceRunError::Interrupted { .. }) => {
            signals.interrupted(|| e.to_string())?;
            Err(e.into())
        }
        Err(e) => Err(e.into()),
    }
}

/// Fails unless `path` names a regular file that can be opened: an input.
fn check_input(path: &Path, what: &str) -> Result<()> {
    let fail = |reason: String| -> Result<()> {
        bail!("cannot read the {what} {}: {reason}", path.display())
    };
    let meta = match std::fs::metadata(path) {
        Ok(meta) => meta,
        Err(e) => return fail(e.to_string()),
    };
    if meta.is_dir() {
        return fail("it is a directory".into());
    }
    if !meta.is_file() {
        return fail("it is not a regular file (a FIFO, socket or device)".into());
    }
    match std::fs::File::open(path) {
        Ok(_) => Ok(()),
        Err(e) => fail(e.to_string()),
    }
}

/// Checks an output before anything runs: not one of `inputs` (nor is its
/// `.partial`), not a directory, link or special file, and an existing
/// file only with `--force` (or with `existing` already
/// [`Existing::ReplaceFile`]).
fn check_cli_output<'a>(
    output: &Path,
    existing: Existing,
    inputs: impl IntoIterator<Item = &'a Path> + Clone,
) -> Result<()> {
    not_an_input(output, inputs.clone())?;
    not_an_input(&partial_path(output), inputs)?;
    match check_output(output, existing) {
        Err(mjcontrol::Error::Io { path, source, .. })
            if source.kind() == std::io::ErrorKind::AlreadyExists =>
        {
            bail!(
                "the output {} exists; pass --force to replace it",
                path.display()
            )
        }
        result => Ok(result?),
    }
}

fn existing(force: bool) -> Existing {
    if force {
        Existing::ReplaceFile
    } else {
        Existing::Refuse
    }
}

fn replay(
    out: &mut impl Write,
    model: &Path,
    config: &Path,
    actions: &Path,
    (trace, force): (&Path, bool),
    start: &StartArgs,
) -> Result<()> {
    check_input(model, "model file")?;
    check_input(config, "config")?;
    check_input(actions, "actions")?;
    check_cli_output(trace, existing(force), [model, config, actions])?;
    let setup = load_setup(model, config, start)?;
    say_skipped(out, &setup)?;
    let actions = read_actions(actions, setup.action_dim())?;
    let mut sim = setup.sim()?;
    let signals = Signals::catch()?;
    let stop = || signals.caught().is_some();
    let options = TraceOptions {
        existing: existing(force),
        stop: Some(&stop),
    };
    let run = traced(setup.run(&mut sim, &actions, trace, options), &signals)?;
    say!(
        out,
        "replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
        run.summary.policy_steps,
        setup.substeps(),
        run.summary.time,
        run.path.display()
    );
    Ok(())
}

/// What every episode of `replay` or `rollout` starts from, loaded and
/// checked once: an error that every episode would meet (a bad model,
/// config, keyframe, start state or rate) is found here, before any trace
/// is created.
fn load_setup(model: &Path, config: &Path, start: &StartArgs) -> Result<EpisodeSetup> {
    let model = MjModel::from_xml_path(model)?;
    let config = ControllerConfig::from_path(config)?;
    let start = EpisodeStart {
        state: start
            .keyframe
            .clone()
            .map_or(StartState::ModelDefaults, StartState::Keyframe),
        control_freq: start.control_freq,
        allow_dropped_contacts: start.allow_dropped_contacts,
    };
    Ok(EpisodeSetup::new(model, config, start)?)
}

/// One line per skipped part, as robosuite warns of them.
fn say_skipped(out: &mut impl Write, setup: &EpisodeSetup) -> Result<()> {
    for part in setup.skipped_parts() {
        say!(
            out,
            "skipped part {part:?}: the config names no joints or actuators for it and \
             robosuite's naming finds none in this model"
        );
    }
    Ok(())
}

/// `1 episode`, `2 episodes`.
fn episodes(n: usize) -> String {
    format!("{n} episode{}", if n == 1 { "" } else { "s" })
}

/// The options of `rollout`.
struct RolloutArgs {
    model: PathBuf,
    config: PathBuf,
    actions: Vec<PathBuf>,
    dir: PathBuf,
    threads: Option<usize>,
    shard: Option<String>,
    force: bool,
    start: StartArgs,
}

/// Plain progress lines (stderr not a terminal): one every this often.
const PLAIN_EVERY: Duration = Duration::from_secs(2);
/// How often the progress bar is redrawn.
const BAR_EVERY: Duration = Duration::from_millis(200);

fn rollout(out: &mut impl Write, args: &RolloutArgs) -> Result<()> {
    let started = Instant::now();
    check_input(&args.model, "model file")?;
    check_input(&args.config, "config")?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    if args.threads == Some(0) {
        bail!("--threads 0: a rollout needs at least 1 worker thread");
    }
    let all = list_actions(&args.actions)?;
    check_out_dir(&args.dir)?;
    let selected: Vec<&PathBuf> = match shard {
        Some((i, n)) => all.iter().skip(i).step_by(n).collect(),
        None => all.iter().collect(),
    };
    let jobs: Vec<Job> = selected
        .into_iter()
        .map(|actions| Job {
            actions: actions.clone(),
            trace: trace_in(&args.dir, actions),
        })
        .collect();
    let mut inputs: Vec<&Path> = vec![&args.model, &args.config];
    inputs.extend(all.iter().map(PathBuf::as_path));
    let inputs = InputIds::new(&inputs);
    let manifest = manifest_in(&args.dir, shard);
    for output in jobs.iter().map(|job| &job.trace).chain([&manifest]) {
        let suspects = inputs.suspects(output);
        check_cli_output(output, existing(args.force), suspects.iter().copied())?;
    }
    let setup = load_setup(&args.model, &args.config, &args.start)?;
    say_skipped(out, &setup)?;
    std::fs::create_dir_all(&args.dir)
        .with_context(|| format!("cannot create the directory {}", args.dir.display()))?;
    let signals = Signals::catch()?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut report = Report::new(jobs.len());
    let stop = || signals.caught().is_some();
    let options = PoolOptions {
        threads,
        existing: existing(args.force),
        stop: Some(&stop),
        manifest: Some(manifest),
        report_every: report.every,
    };
    let run = match run_pool(&setup, &jobs, &options, |p| report.update(p)) {
        Ok(run) => run,
        Err(e @ PoolError::Thread { .. }) => {
            bail!("{e}: try fewer --threads, or raise the process or memory limit")
        }
        Err(e) => return Err(e.into()),
    };
    report.finish();
    let threads = run.threads;

    // Report: the failures in episode order, then the stop or the total.
    let mut stderr = std::io::stderr().lock();
    let (mut failed, mut stopped, mut done, mut substeps) = (0, Vec::new(), 0, 0);
    for (job, result) in jobs.iter().zip(run.results) {
        match result {
            None => {}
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
                let cause = format!("{:#}", anyhow::Error::new(e));
                let file = job.actions.display().to_string();
                let line = match cause.strip_prefix(&file) {
                    Some(rest) if rest.starts_with(':') => cause,
                    _ => format!("{file}: {cause}"),
                };
                let _ = writeln!(stderr, "error: {line}");
            }
        }
    }
    let shard = shard.map_or(String::new(), |(i, n)| {
        format!(" (shard {i}/{n} of {})", all.len())
    });
    if let Some((signal, code)) = signals.caught() {
        let kept: Vec<String> = stopped
            .iter()
            .flatten()
            .map(|p| p.display().to_string())
            .collect();
        let kept = match (stopped.len(), kept.len()) {
            (0, _) => "no episode was running".to_owned(),
            (_, 0) => "the episodes that were running had written no rows".to_owned(),
            _ => format!(
                "the rows so far of the episodes that were running are in {}",
                kept.join(", ")
            ),
        };
        let not_started = jobs.len() - done - failed - stopped.len();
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
    let manifest = match run.manifest {
        Some(Ok(path)) => format!(", manifest {}", path.display()),
        Some(Err(e)) => {
            failed += 1;
            let _ = writeln!(stderr, "error: {:#}", anyhow::Error::new(e));
            ", no manifest".to_owned()
        }
        None => String::new(),
    };
    say!(
        out,
        "rollout: {}{shard}, {failed} failed, {substeps} substeps in {:.2} s ({threads} thread{}); traces in {}{manifest}",
        episodes(jobs.len()),
        started.elapsed().as_secs_f64(),
        if threads == 1 { "" } else { "s" },
        args.dir.display()
    );
    if failed > 0 {
        out.flush().context("cannot write to standard output")?;
        return Err(Reported.into());
    }
    Ok(())
}

/// Progress on stderr: a bar when it is a terminal, otherwise a plain line
/// every [`PLAIN_EVERY`].
struct Report {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    start: Instant,
    last: Instant,
    /// How often to update.
    every: Duration,
    /// The substeps seen at the last update, and when they last grew.
    seen: u64,
    moved_at: Instant,
}

/// After this long without a substep run, the time-left estimate (whose
/// rate would only fall) gives way to how long nothing moved.
const STALLED: Duration = Duration::from_secs(10);

/// `, about 5 s left`, or `, no progress for 12 s` once `stalled` (seconds
/// since the substeps last grew) reaches [`STALLED`].
fn time_left(left: f64, stalled: f64) -> String {
    if stalled >= STALLED.as_secs_f64() {
        return format!(", no progress for {stalled:.0} s");
    }
    match left {
        s if s < 120.0 => format!(", about {s:.0} s left"),
        s if s < 7200.0 => format!(", about {:.0} min left", s / 60.0),
        s => format!(", about {:.1} h left", s / 3600.0),
    }
}

impl Report {
    fn new(total: usize) -> Report {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            let style = indicatif::ProgressStyle::with_template(
                "rollout {bar:30} {pos}/{len} episodes, {msg}",
            )
            .expect("a valid template")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        let now = Instant::now();
        Report {
            every: if bar.is_some() {
                BAR_EVERY
            } else {
                PLAIN_EVERY
            },
            bar,
            total,
            start: now,
            last: now,
            seen: 0,
            moved_at: now,
        }
    }

    /// The pool's counts now: `done` succeeded, the others failed or were
    /// stopped.
    fn update(&mut self, progress: &PoolProgress) {
        let (done, not_done) = (progress.done, progress.failed + progress.stopped);
        let now = Instant::now();
        let failed = match not_done {
            0 => String::new(),
            n => format!(", {n} failed or stopped"),
        };
        let rates = self.rates(progress);
        match &self.bar {
            Some(bar) => {
                bar.set_position(done as u64);
                bar.set_message(format!("{rates}{failed}"));
            }
            None if now.duration_since(self.last) >= PLAIN_EVERY
                && done + not_done < self.total =>
            {
                self.last = now;
                eprintln!(
                    "rollout: {done}/{} episodes done{failed}, {rates}",
                    self.total
                );
            }
            None => {}
        }
    }

    /// Substeps per second so far, and the time left: the substeps still
    /// to run (the episodes not yet read taken as long as the mean of
    /// those read) at that rate.
    fn rates(&mut self, progress: &PoolProgress) -> String {
        let seconds = self.start.elapsed().as_secs_f64();
        let now_substeps = progress.substeps;
        if now_substeps > self.seen {
            (self.seen, self.moved_at) = (now_substeps, Instant::now());
        }
        let substeps = now_substeps as f64;
        let rate = substeps / seconds.max(1e-9);
        let read = progress.read;
        let planned = progress.planned_substeps as f64;
        let mut said = format!("{rate:.1e} substeps/s");
        if read > 0 && rate > 0.0 {
            let total = planned / read as f64 * self.total as f64;
            let left = ((total - substeps) / rate).max(0.0);
            said += &time_left(left, self.moved_at.elapsed().as_secs_f64());
        }
        said
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// `I/N` with integers 0 <= I < N.
fn parse_shard(text: &str) -> Result<(usize, usize)> {
    let parsed = text
        .split_once('/')
        .and_then(|(i, n)| Some((i.trim().parse().ok()?, n.trim().parse().ok()?)));
    match parsed {
        Some((i, n)) if i < n => Ok((i, n)),
        _ => bail!("--shard {text:?}: give I/N with integers 0 <= I < N, e.g. --shard 0/4"),
    }
}

/// The actions files that `--actions` names, a directory standing for its
/// `*.csv` files: each checked to be a regular file, in sorted order, no
/// two with the same stem (their traces would have one name).
fn list_actions(given: &[PathBuf]) -> Result<Vec<PathBuf>> {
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
    let mut stems: std::collections::HashMap<OsString, &PathBuf> = Default::default();
    for file in &files {
        check_input(file, "actions")?;
        let stem = file.file_stem().unwrap_or(file.as_os_str()).to_owned();
        if let Some(other) = stems.insert(stem, file) {
            if other == file {
                bail!("the actions file {} is given twice", file.display());
            }
            bail!(
                "the actions files {} and {} have the same stem: their traces would both be {}.csv; rename one",
                other.display(),
                file.display(),
                Path::new(file.file_stem().unwrap_or_default()).display()
            );
        }
    }
    Ok(files)
}

/// Inputs by file identity, so that each of many outputs is checked
/// against the inputs it may be, not against all of them.
struct InputIds<'a> {
    #[cfg(unix)]
    ids: std::collections::HashMap<(u64, u64), Vec<&'a Path>>,
    #[cfg(not(unix))]
    all: Vec<&'a Path>,
}

impl<'a> InputIds<'a> {
    #[cfg(unix)]
    fn new(inputs: &[&'a Path]) -> Self {
        let mut ids: std::collections::HashMap<_, Vec<_>> = Default::default();
        for &input in inputs {
            if let Some(id) = file_id(input) {
                ids.entry(id).or_default().push(input);
            }
        }
        InputIds { ids }
    }

    /// The inputs that `output` or its `.partial` is.
    #[cfg(unix)]
    fn suspects(&self, output: &Path) -> Vec<&'a Path> {
        [output.to_owned(), partial_path(output)]
            .iter()
            .filter_map(|path| file_id(path))
            .filter_map(|id| self.ids.get(&id))
            .flatten()
            .copied()
            .collect()
    }

    #[cfg(not(unix))]
    fn new(inputs: &[&'a Path]) -> Self {
        InputIds {
            all: inputs.to_vec(),
        }
    }

    /// Without inode numbers: all of them.
    #[cfg(not(unix))]
    fn suspects(&self, _: &Path) -> Vec<&'a Path> {
        self.all.clone()
    }
}

#[cfg(unix)]
fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// The manifest of a rollout into `dir`: `dir/manifest.jsonl`, or for
/// shard I of N `dir/manifest-I-of-N.jsonl` (shards may share `dir`).
fn manifest_in(dir: &Path, shard: Option<(usize, usize)>) -> PathBuf {
    match shard {
        None => dir.join("manifest.jsonl"),
        Some((i, n)) => dir.join(format!("manifest-{i}-of-{n}.jsonl")),
    }
}

/// The trace of an actions file STEM.csv in `dir`: `dir/STEM.csv`.
fn trace_in(dir: &Path, actions: &Path) -> PathBuf {
    let mut name = actions.file_stem().unwrap_or_default().to_owned();
    name.push(".csv");
    dir.join(name)
}

/// Fails unless `dir` is a directory or does not exist yet.
fn check_out_dir(dir: &Path) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => bail!(
            "the output directory {} is {}, not a directory",
            dir.display(),
            if meta.is_file() {
                "a file"
            } else {
                "a special file"
            }
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => bail!("cannot use the output directory {}: {e}", dir.display()),
    }
}

/// `mjcontrol adapt`: the library's adapter, its changes, then MuJoCo's
/// verdict on the written file (an error when 2.2.2 still refuses it).
fn adapt(out: &mut impl Write, input: &Path, output: &Path, force: bool) -> Result<()> {
    let existing = existing(force);
    check_cli_output(output, existing, [input])?;
    let adapted = mjcontrol::adapt::adapt_file(input)?;
    check_cli_output(
        output,
        existing,
        adapted.included.iter().map(PathBuf::as_path),
    )?;
    adapted.write(output, existing)?;
    for change in &adapted.changes {
        say!(out, "{change}");
    }
    let approximate = adapted.changes.iter().filter(|c| !c.exact).count();
    say!(
        out,
        "wrote {} ({} changes, {})",
        output.display(),
        adapted.changes.len(),
        if approximate == 0 {
            "all exact".to_owned()
        } else {
            format!("{approximate} approximate")
        }
    );
    let dir = |p: &Path| {
        std::fs::canonicalize(
            p.parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new(".")),
        )
    };
    if adapted.relative_paths && dir(input).ok() != dir(output).ok() {
        say!(
            out,
            "note: {} is not in {}'s directory: its relative mesh and texture paths now resolve against its own",
            output.display(),
            input.display()
        );
    }
    let model = MjModel::from_xml_path(output)
        .map_err(anyhow::Error::from)
        .with_context(|| {
            format!(
                "MuJoCo {} refuses the adapted model {} (kept: not something adapt rewrites)",
                version_text(),
                output.display()
            )
        })?;
    say!(
        out,
        "MuJoCo {} loads it: nq {}, nv {}, nu {}",
        version_text(),
        model.nq(),
        model.nv(),
        model.nu()
    );
    Ok(())
}

/// `mj_version()` as `2.2.2`.
fn version_text() -> String {
    let v = mujoco_version();
    format!("{}.{}.{}", v / 100, v / 10 % 10, v % 10)
}

fn inspect(out: &mut impl Write, model: &Path, config: Option<&Path>) -> Result<()> {
    let mut sim = MjSim::from_xml_path(model)?;
    // A config that does not resolve fails before anything is printed.
    let resolved = match config {
        Some(path) => {
            sim.forward()?;
            let config = ControllerConfig::from_path(path)?;
            let control = config.build_loop(&sim, None)?;
            Some((path, config, control))
        }
        None => None,
    };
    let integrator = match sim.model().integrator() {
        Integrator::Euler => "Euler",
        Integrator::Rk4 => "RK4",
        Integrator::Implicit => "implicit",
    };
    say!(
        out,
        "{}: timestep {} s, integrator {integrator}, nq {}, nv {}, nu {}",
        model.display(),
        sim.model().timestep(),
        sim.model().nq(),
        sim.model().nv(),
        sim.model().nu()
    );
    let range =
        |r: Option<(f64, f64)>| r.map_or("-".to_owned(), |(lo, hi)| format!("[{lo}, {hi}]"));
    say!(out, "\njoints");
    say!(
        out,
        "  {:<4} {:<36} {:<6} {:>5} {:>5} {:<22} axis",
        "id",
        "name",
        "type",
        "qpos",
        "dof",
        "range"
    );
    for j in 0..sim.model().njnt() {
        let a = sim.model().joint_axis(j)?;
        say!(
            out,
            "  {j:<4} {:<36} {:<6} {:>5} {:>5} {:<22} ({}, {}, {})",
            sim.model().joint_name(j)?,
            sim.model().joint_type(j)?.as_str(),
            sim.model().joint_qpos_addr(j)?,
            sim.model().joint_dof_addr(j)?,
            range(sim.model().joint_range(j)?),
            a[0],
            a[1],
            a[2]
        );
    }
    say!(out, "\nactuators");
    say!(
        out,
        "  {:<4} {:<40} {:<9} {:<36} {:<16} gear",
        "id",
        "name",
        "type",
        "joint",
        "ctrlrange"
    );
    for a in 0..sim.model().nu() {
        let joint = match sim.model().actuator_joint(a)? {
            Some(j) => sim.model().joint_name(j)?,
            None => "-".to_owned(),
        };
        say!(
            out,
            "  {a:<4} {:<40} {:<9} {joint:<36} {:<16} {}",
            sim.model().actuator_name(a)?,
            sim.model().actuator_kind(a)?,
            range(sim.model().actuator_ctrlrange(a)?),
            sim.model().actuator_gear(a)?
        );
    }
    let kinds = [
        ("sites", ElementKind::Site),
        ("bodies", ElementKind::Body),
        ("sensors", ElementKind::Sensor),
        ("keyframes (--keyframe NAME)", ElementKind::Keyframe),
        ("cameras (--camera NAME)", ElementKind::Camera),
    ];
    for (title, kind) in kinds {
        let names = sim.model().names(kind);
        let list = if names.is_empty() {
            "(none)".to_owned()
        } else {
            names.join(", ")
        };
        say!(out, "\n{title}\n  {list}");
    }
    if let Some((path, config, control)) = resolved {
        inspect_config(out, &sim, path, &config, &control)?;
    }
    Ok(())
}

/// The config resolved on the model: the parts, their actuators, the
/// action entries.
fn inspect_config(
    out: &mut impl Write,
    sim: &MjSim,
    path: &Path,
    config: &ControllerConfig,
    control: &ControlLoop,
) -> Result<()> {
    let types: std::collections::HashMap<&str, &str> = config
        .parts
        .iter()
        .map(|p| (p.name.as_str(), p.type_name.as_str()))
        .collect();
    say!(
        out,
        "\ncontrollers ({}: {}, {} action entries, {} Hz, {} substeps a policy step)",
        path.display(),
        config.composite.type_name(),
        control.action_dim(),
        control.control_freq(),
        control.substeps()
    );
    for part in control.parts() {
        let names: Vec<String> = part
            .controller()
            .actuators()
            .iter()
            .map(|&a| sim.model().actuator_name(a).map(|n| n.to_string()))
            .collect::<mjcontrol::Result<_>>()?;
        say!(
            out,
            "  {:<14} {:<22} {}",
            part.name(),
            types.get(part.name()).copied().unwrap_or("?"),
            names.join(", ")
        );
    }
    for name in config.absent_parts(sim) {
        say!(
            out,
            "  {name:<14} skipped: the config names no joints or actuators for it and \
             robosuite's naming finds none in this model"
        );
    }
    say!(out, "\naction");
    let (low, high) = control.action_bounds();
    let parts = control.parts().iter().flat_map(|p| {
        let dim = p.controller().control_dim();
        (0..dim).map(move |i| (p.name(), p.controller().action_label(i)))
    });
    let mode = control
        .has_mode_entry()
        .then(|| ("mode", MODE_LABEL.to_owned()));
    for (entry, (part, label)) in parts.chain(mode).enumerate() {
        let range = match (low[entry], high[entry]) {
            (lo, hi) if lo.is_finite() || hi.is_finite() => format!("[{lo}, {hi}]"),
            _ => String::new(),
        };
        say!(out, "  {entry:<4} {part:<14} {label:<40} {range}");
    }
    Ok(())
}

fn plot(
    out: &mut impl Write,
    trace: &Path,
    (svg, force): (&Path, bool),
    model: Option<&Path>,
    config: Option<&Path>,
) -> Result<()> {
    check_input(trace, "trace")?;
    if let Some(model) = model {
        check_input(model, "model file")?;
    }
    if let Some(config) = config {
        check_input(config, "config")?;
    }
    let inputs = [Some(trace), model, config].into_iter().flatten();
    check_cli_output(svg, existing(force), inputs)?;
    let config = config.map(ControllerConfig::from_path).transpose()?;
    let context = match model {
        Some(model) => Some(PlotContext {
            model: Arc::new(MjModel::from_xml_path(model)?),
            config: config.as_ref(),
        }),
        None => None,
    };
    let signals = Signals::catch()?;
    let plot = signals.stopped(trace_file_panels_until(trace, context, || {
        signals.caught().is_some()
    }))?;
    render_svg_with(
        svg,
        &format!("mjcontrol trace {}", trace.display()),
        &plot.panels,
        existing(force),
    )?;
    say!(out, "plot of {} rows: {}", plot.rows, svg.display());
    Ok(())
}

fn render(
    out: &mut impl Write,
    model: &Path,
    trace: &Path,
    file: &Path,
    options: &RenderOptions,
) -> Result<()> {
    check_input(model, "model file")?;
    check_input(trace, "trace")?;
    check_cli_output(file, options.existing, [model, trace])?;
    let model = Arc::new(MjModel::from_xml_path(model)?);
    let signals = Signals::catch()?;
    let bar = FrameBar::new();
    let start = Instant::now();
    let result = render_trace(&model, trace, file, options, |done, total| {
        bar.update(done, total);
        signals.at_boundary()
    });
    bar.finish();
    let summary = signals.stopped(result)?;
    if let Some(warning) = &summary.warning {
        say!(out, "note: MuJoCo warned while rendering: {warning}");
    }
    let seconds = start.elapsed().as_secs_f64();
    say!(
        out,
        "rendered {} frame{} of {} ({}x{}, t = {:.3} to {:.3} s) in {seconds:.1} s: {}",
        summary.frames,
        if summary.frames == 1 { "" } else { "s" },
        trace.display(),
        options.width,
        options.height,
        summary.times.0,
        summary.times.1,
        summary.path.display()
    );
    Ok(())
}

/// The progress bar of `render` on a terminal (nothing otherwise: a
/// render is short beside a rollout).
struct FrameBar(Option<indicatif::ProgressBar>);

impl FrameBar {
    fn new() -> FrameBar {
        FrameBar(std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::new(0);
            let style = indicatif::ProgressStyle::with_template(
                "render {bar:30} {pos}/{len} frames, {per_sec}, {eta} left",
            )
            .expect("a valid template")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        }))
    }

    fn update(&self, done: usize, total: usize) {
        if let Some(bar) = &self.0 {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.0 {
            bar.finish_and_clear();
        }
    }
}

/// Fails if `output` is one of `inputs` (the same file, however named or
/// linked), so that an output never overwrites an input.
fn not_an_input<'a>(output: &Path, inputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(()); // does not exist yet
    };
    for input in inputs {
        if std::fs::metadata(input).is_ok_and(|i| same_file(&i, &out)) {
            bail!(
                "the output {} is the input {}; choose another output",
                output.display(),
                input.display()
            );
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    // Without inode numbers: the same size and times, the best guess.
    a.len() == b.len() && a.modified().ok() == b.modified().ok()
}

/// The demo's action for policy step `k` at `freq` Hz: the arm waves
/// joints 1, 2, 4 and 6 while the base drives a loop (forward while
/// turning, then sideways).
fn demo_action(k: usize, freq: f64) -> [f64; 10] {
    let t = k as f64 / freq;
    let wave = |period: f64, phase: f64| (2.0 * std::f64::consts::PI * t / period + phase).sin();
    let mut a = [0.0; 10];
    a[0] = 0.6 * wave(4.0, 0.0);
    a[1] = 0.4 * wave(3.0, 1.0);
    a[3] = -0.5 * wave(4.0, 0.5);
    a[5] = 0.6 * wave(2.5, 0.0);
    if t < DEMO_SECONDS / 2.0 {
        a[7] = 0.4; // forward 0.4 m/s
        a[9] = 0.25; // yaw 0.375 rad/s
    } else {
        a[8] = 0.3; // sideways 0.3 m/s
    }
    a
}

fn demo(out: &mut impl Write, out_dir: &Path) -> Result<()> {
    let model = Arc::new(MjModel::from_xml_str(DEMO_MODEL).context("the embedded demo model")?);
    let config = ControllerConfig::from_json_str(DEMO_CONFIG, "the embedded demo config")?;
    let mut sim = MjSim::new(model.clone())?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let mut control = config.build_loop(&sim, None)?;
    let freq = control.control_freq();
    let steps = (DEMO_SECONDS * freq) as usize;
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("cannot create the directory {}", out_dir.display()))?;
    let trace_path = out_dir.join("mjcontrol-demo.csv");
    let svg_path = out_dir.join("mjcontrol-demo.svg");
    let gif_path = out_dir.join("mjcontrol-demo.gif");
    // The demo replaces its own files, never a special file.
    for path in [&trace_path, &svg_path, &gif_path] {
        check_output(path, Existing::ReplaceFile)?;
    }
    let actions = (0..steps).map(|k| demo_action(k, freq));
    let signals = Signals::catch()?;
    let run = run(
        &mut sim,
        &mut control,
        actions,
        &trace_path,
        Existing::ReplaceFile,
        &signals,
    )?;
    signals.interrupted(|| {
        format!(
            "the trace {} is complete; the plot was not drawn",
            trace_path.display()
        )
    })?;

    let v = mujoco_version();
    say!(
        out,
        "mjcontrol demo: arm7 on a holonomic base (MuJoCo {}.{}.{}), {} policy steps at {freq} Hz x {} substeps = {:.1} s",
        v / 100,
        v / 10 % 10,
        v % 10,
        run.summary.policy_steps,
        control.substeps(),
        run.summary.time
    );
    let trace = Trace::read(&run.path)?;
    print_tracking(out, &trace, &model.dof_names()?)?;
    let site = sim.model().site_id("mobilebase0_center")?;
    let p = sim.site_xpos(site)?;
    say!(
        out,
        "\nbase pose: x {:.3} m, y {:.3} m, yaw {:.1} deg",
        p[0],
        p[1],
        yaw_of(&sim.site_xmat(site)?).to_degrees()
    );
    let context = PlotContext {
        model: model.clone(),
        config: Some(&config),
    };
    let panels = trace_panels(&trace, Some(context))?;
    render_svg_with(
        &svg_path,
        "mjcontrol demo: mobile manipulator",
        &panels,
        Existing::ReplaceFile,
    )?;
    say!(
        out,
        "\nwrote {} (trace, {} rows) and {} (plot)",
        run.path.display(),
        trace.rows.len(),
        svg_path.display()
    );
    demo_animation(out, &model, &run.path, &gif_path, &signals)?;
    if sim.warnings().iter().any(|w| w.kind.is_divergence()) {
        bail!("MuJoCo reported a divergence: {:?}", sim.warnings());
    }
    Ok(())
}

/// The demo's animation: the trace rendered from a camera that follows
/// the base, at `render`'s defaults (480x360, 10 frames a second: 80
/// frames, a few seconds on two cores without a GPU). A machine that
/// cannot render gets one line saying why instead.
fn demo_animation(
    out: &mut impl Write,
    model: &Arc<MjModel>,
    trace: &Path,
    gif: &Path,
    signals: &Signals,
) -> Result<()> {
    let options = RenderOptions {
        camera: Camera::Tracking {
            body: "mobilebase0_base".into(),
            orbit: Orbit::default(),
        },
        existing: Existing::ReplaceFile,
        ..RenderOptions::default()
    };
    let start = Instant::now();
    let bar = FrameBar::new();
    let result = render_trace(model, trace, gif, &options, |done, total| {
        bar.update(done, total);
        signals.at_boundary()
    });
    bar.finish();
    let result = match result {
        Err(mjcontrol::Error::Stopped { what }) => {
            return signals.interrupted(|| format!("the trace and the plot are complete; {what}"));
        }
        other => other,
    };
    match result {
        Ok(summary) => say!(
            out,
            "wrote {} (animation, {} frames of {}x{}, rendered in {:.1} s)",
            summary.path.display(),
            summary.frames,
            options.width,
            options.height,
            start.elapsed().as_secs_f64()
        ),
        Err(e @ (mjcontrol::Error::RenderUnavailable { .. } | mjcontrol::Error::Mujoco { .. })) => {
            say!(out, "no animation: {e}")
        }
        Err(e) => return Err(e.into()),
    }
    Ok(())
}

/// The per-joint tracking table, from the trace's columns: for each
/// commanded dof, the RMS of commanded minus measured velocity over all
/// substeps, and the peak measured speed.
fn print_tracking(out: &mut impl Write, trace: &Trace, dofs: &[String]) -> Result<()> {
    say!(
        out,
        "\n{:<44} {:>14} {:>14}",
        "joint",
        "RMS error",
        "peak |qvel|"
    );
    let n = trace.rows.len().max(1) as f64;
    for dof in trace.cmd_dofs() {
        let Some(k) = trace.cmd_column(dof) else {
            continue;
        };
        let (mut squared, mut peak) = (0.0, 0.0_f64);
        for row in &trace.rows {
            squared += (row.cmd[k] - row.qvel[dof]).powi(2);
            peak = peak.max(row.qvel[dof].abs());
        }
        let name = dofs.get(dof).map_or("?", String::as_str);
        say!(
            out,
            "{name:<44} {:>14.5} {:>14.4}",
            (squared / n).sqrt(),
            peak
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stalled_rollout_says_so_instead_of_a_growing_estimate() {
        assert_eq!(time_left(42.0, 0.0), ", about 42 s left");
        assert_eq!(time_left(600.0, 3.0), ", about 10 min left");
        assert_eq!(time_left(9000.0, 9.9), ", about 2.5 h left");
        assert_eq!(time_left(9000.0, 12.0), ", no progress for 12 s");
    }
}
