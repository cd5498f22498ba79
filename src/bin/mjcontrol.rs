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

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::yaw_of;
use mjcontrol::plot::{dof_names, render_svg_with, trace_file_panels, trace_panels, PlotContext};
use mjcontrol::sim::{mujoco_version, Integrator, MjModel, MjSim};
use mjcontrol::trace::{
    check_output, partial_path, read_actions, run_traced_with, Existing, Trace, TraceOptions,
    TraceRunError, TracedRun,
};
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

#[derive(Subcommand)]
enum Command {
    /// Run the shipped mobile manipulator through a built-in scenario; write
    /// mjcontrol-demo.csv (trace) and mjcontrol-demo.svg (plot). The default.
    Demo {
        /// Directory for the trace and the plot.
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
        /// Policy steps per second [default: the parts' policy_freq].
        #[arg(long)]
        control_freq: Option<f64>,
        /// Start from this keyframe instead of the model's defaults.
        #[arg(long)]
        keyframe: Option<String>,
    },
    /// List a model's joints, actuators, sites and bodies: the names a
    /// config needs.
    Inspect {
        /// MJCF model.
        #[arg(long)]
        model: PathBuf,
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
            control_freq,
            keyframe,
        } => replay(
            &mut out,
            &model,
            &config,
            &actions,
            (&trace, force),
            control_freq,
            keyframe.as_deref(),
        ),
        Command::Inspect { model } => inspect(&mut out, &model),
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
        // `{:#}`: the error and its causes, each once, on one line.
        let _ = writeln!(std::io::stderr(), "error: {e:#}");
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

/// SIGINT and SIGTERM, caught for a run: the first sets a flag that the
/// run checks before each policy step; a second one ends the process at
/// once with the same status.
struct Signals {
    int: Arc<AtomicBool>,
    term: Arc<AtomicBool>,
}

impl Signals {
    fn catch() -> Result<Signals> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let signals = Signals {
            int: Arc::new(AtomicBool::new(false)),
            term: Arc::new(AtomicBool::new(false)),
        };
        for (signal, flag, code) in [(SIGINT, &signals.int, 130), (SIGTERM, &signals.term, 143)] {
            // The shutdown first: it fires only once the flag is set.
            signal_hook::flag::register_conditional_shutdown(signal, code, flag.clone())
                .and_then(|_| signal_hook::flag::register(signal, flag.clone()))
                .with_context(|| format!("cannot catch signal {signal}"))?;
        }
        Ok(signals)
    }

    /// The signal caught, if any: its name and exit status.
    fn caught(&self) -> Option<(&'static str, i32)> {
        if self.int.load(Ordering::SeqCst) {
            Some(("SIGINT", 130))
        } else if self.term.load(Ordering::SeqCst) {
            Some(("SIGTERM", 143))
        } else {
            None
        }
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
    match run_traced_with(sim, control, actions, path, options) {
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

/// Fails if the start state holds a number that is not finite (a keyframe
/// may say `inf`; MuJoCo takes it, and a controller never overwrites the
/// ctrl of an actuator it does not drive).
fn check_start_state(sim: &MjSim, keyframe: Option<&str>) -> Result<()> {
    let from = keyframe.map_or("the model's initial state".to_owned(), |k| {
        format!("keyframe {k:?}")
    });
    for (name, values) in [
        ("qpos", sim.qpos()),
        ("qvel", sim.qvel()),
        ("act", sim.act()),
        ("ctrl", sim.ctrl()),
    ] {
        let Some(i) = values.iter().position(|v| !v.is_finite()) else {
            continue;
        };
        let mut what = String::new();
        if name == "ctrl" {
            what = format!(" (actuator {:?}", sim.actuator_name(i)?);
            if let Some((lo, hi)) = sim.actuator_ctrlrange(i)? {
                what.push_str(&format!(", ctrlrange [{lo}, {hi}]"));
            }
            what.push(')');
        }
        bail!(
            "{from} sets {name}[{i}]{what} to {}, not a finite number; give it a finite value",
            values[i]
        );
    }
    Ok(())
}

fn replay(
    out: &mut impl Write,
    model: &Path,
    config: &Path,
    actions: &Path,
    (trace, force): (&Path, bool),
    control_freq: Option<f64>,
    keyframe: Option<&str>,
) -> Result<()> {
    check_input(model, "model file")?;
    check_input(config, "config")?;
    check_input(actions, "actions")?;
    check_cli_output(trace, existing(force), [model, config, actions])?;
    let mut sim = MjSim::from_xml_path(model)?;
    let config = ControllerConfig::from_path(config)?;
    match keyframe {
        Some(key) => sim.reset_to_keyframe(key)?,
        None => sim.reset()?,
    }
    check_start_state(&sim, keyframe)?;
    sim.forward()?;
    let mut control = config.build_loop(&sim, control_freq)?;
    let actions = read_actions(actions, control.action_dim())?;
    let signals = Signals::catch()?;
    let run = run(
        &mut sim,
        &mut control,
        &actions,
        trace,
        existing(force),
        &signals,
    )?;
    say!(
        out,
        "replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
        run.summary.policy_steps,
        control.substeps(),
        run.summary.time,
        run.path.display()
    );
    Ok(())
}

fn inspect(out: &mut impl Write, model: &Path) -> Result<()> {
    let sim = MjSim::from_xml_path(model)?;
    let integrator = match sim.integrator() {
        Integrator::Euler => "Euler",
        Integrator::Rk4 => "RK4",
        Integrator::Implicit => "implicit",
    };
    say!(
        out,
        "{}: timestep {} s, integrator {integrator}, nq {}, nv {}, nu {}",
        model.display(),
        sim.timestep(),
        sim.nq(),
        sim.nv(),
        sim.nu()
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
    for j in 0..sim.njnt() {
        let a = sim.joint_axis(j)?;
        say!(
            out,
            "  {j:<4} {:<36} {:<6} {:>5} {:>5} {:<22} ({}, {}, {})",
            sim.joint_name(j)?,
            sim.joint_type(j)?.as_str(),
            sim.joint_qpos_addr(j)?,
            sim.joint_dof_addr(j)?,
            range(sim.joint_range(j)?),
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
    for a in 0..sim.nu() {
        let joint = match sim.actuator_joint(a)? {
            Some(j) => sim.joint_name(j)?,
            None => "-".to_owned(),
        };
        say!(
            out,
            "  {a:<4} {:<40} {:<9} {joint:<36} {:<16} {}",
            sim.actuator_name(a)?,
            sim.actuator_kind(a)?,
            range(sim.actuator_ctrlrange(a)?),
            sim.actuator_gear(a)?
        );
    }
    for (title, kind) in [("sites", ElementKind::Site), ("bodies", ElementKind::Body)] {
        say!(out, "\n{title}\n  {}", sim.names(kind).join(", "));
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
    let plot = trace_file_panels(trace, context)?;
    render_svg_with(
        svg,
        &format!("mjcontrol trace {}", trace.display()),
        &plot.panels,
        existing(force),
    )?;
    say!(out, "plot of {} rows: {}", plot.rows, svg.display());
    Ok(())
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
    // The demo replaces its own files, never a special file.
    for path in [&trace_path, &svg_path] {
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
    print_tracking(out, &trace, &dof_names(&model)?)?;
    let site = sim.site_id("mobilebase0_center")?;
    let p = sim.site_xpos(site)?;
    say!(
        out,
        "\nbase pose: x {:.3} m, y {:.3} m, yaw {:.1} deg",
        p[0],
        p[1],
        yaw_of(&sim.site_xmat(site)?).to_degrees()
    );
    let context = PlotContext {
        model,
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
    if sim.warnings().iter().any(|w| w.kind.is_divergence()) {
        bail!("MuJoCo reported a divergence: {:?}", sim.warnings());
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
    for (k, &dof) in trace.cmd_dofs.iter().enumerate() {
        let (mut squared, mut peak) = (0.0, 0.0_f64);
        for row in &trace.rows {
            squared += (row.cmd_qvel[k] - row.qvel[dof]).powi(2);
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
