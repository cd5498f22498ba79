//! `mjcontrol`: robosuite's joint velocity controllers on MuJoCo, from the
//! command line. `mjcontrol` alone runs the demo.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use mjcontrol::config::ControllerConfig;
use mjcontrol::controllers::yaw_of;
use mjcontrol::plot::{render_svg, trace_panels, Panel, PlotContext};
use mjcontrol::sim::{mujoco_version, Integrator, MjModel, MjSim};
use mjcontrol::trace::{read_actions, run_traced, Trace};
use mjcontrol::ElementKind;

const DEMO_MODEL: &str = include_str!("../../assets/mobile_manipulator.xml");
const DEMO_CONFIG: &str = include_str!("../../assets/configs/mobile_manipulator.json");
const DEMO_SECONDS: f64 = 8.0;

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
    /// trace of every physics substep.
    Replay {
        /// MJCF model.
        #[arg(long)]
        model: PathBuf,
        /// Controller config (robosuite part or composite JSON).
        #[arg(long)]
        config: PathBuf,
        /// One row per policy step: the parts' actions concatenated in
        /// body_part_ordering; an optional header row is skipped.
        #[arg(long)]
        actions: PathBuf,
        /// Trace output (written as TRACE.partial until the run succeeds).
        #[arg(long)]
        trace: PathBuf,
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
    /// Plot a trace as SVG: joint velocities, controls, the base's path.
    Plot {
        /// Trace written by `replay` or `demo`.
        #[arg(long)]
        trace: PathBuf,
        /// SVG output.
        #[arg(long)]
        out: PathBuf,
        /// The model of the run (with --config: per-joint charts and the base path).
        #[arg(long, requires = "config")]
        model: Option<PathBuf>,
        /// The controller config of the run.
        #[arg(long, requires = "model")]
        config: Option<PathBuf>,
        /// The actions of the run (with --model and --config: commanded velocities).
        #[arg(long, requires = "config")]
        actions: Option<PathBuf>,
    },
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command.unwrap_or(Command::Demo {
        out_dir: PathBuf::from("."),
    }) {
        Command::Demo { out_dir } => demo(&out_dir),
        Command::Replay {
            model,
            config,
            actions,
            trace,
            control_freq,
            keyframe,
        } => replay(
            &model,
            &config,
            &actions,
            &trace,
            control_freq,
            keyframe.as_deref(),
        ),
        Command::Inspect { model } => inspect(&model),
        Command::Plot {
            trace,
            out,
            model,
            config,
            actions,
        } => plot(
            &trace,
            &out,
            model.as_deref(),
            config.as_deref(),
            actions.as_deref(),
        ),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn replay(
    model: &Path,
    config: &Path,
    actions: &Path,
    trace: &Path,
    control_freq: Option<f64>,
    keyframe: Option<&str>,
) -> Result<()> {
    let mut sim = MjSim::from_xml_path(model)?;
    let config = ControllerConfig::from_path(config)?;
    match keyframe {
        Some(key) => sim.reset_to_keyframe(key)?,
        None => sim.reset()?,
    }
    sim.forward()?;
    let mut control = config.build_loop(&sim, control_freq)?;
    let actions = read_actions(actions, control.action_dim())?;
    let written = run_traced(&mut sim, &mut control, &actions, trace)?;
    println!(
        "replayed {} policy steps of {} substeps ({:.3} s of physics); trace: {}",
        actions.len(),
        control.substeps(),
        sim.time(),
        written.display()
    );
    Ok(())
}

fn inspect(model: &Path) -> Result<()> {
    let sim = MjSim::from_xml_path(model)?;
    let integrator = match sim.integrator() {
        Integrator::Euler => "Euler",
        Integrator::Rk4 => "RK4",
        Integrator::Implicit => "implicit",
    };
    println!(
        "{}: timestep {} s, integrator {integrator}, nq {}, nv {}, nu {}",
        model.display(),
        sim.timestep(),
        sim.nq(),
        sim.nv(),
        sim.nu()
    );
    let range =
        |r: Option<(f64, f64)>| r.map_or("-".to_owned(), |(lo, hi)| format!("[{lo}, {hi}]"));
    println!("\njoints");
    println!(
        "  {:<4} {:<36} {:<6} {:>5} {:>5} {:<22} axis",
        "id", "name", "type", "qpos", "dof", "range"
    );
    for j in 0..sim.njnt() {
        let a = sim.joint_axis(j)?;
        println!(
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
    println!("\nactuators");
    println!(
        "  {:<4} {:<40} {:<9} {:<36} {:<16} gear",
        "id", "name", "type", "joint", "ctrlrange"
    );
    for a in 0..sim.nu() {
        let joint = match sim.actuator_joint(a)? {
            Some(j) => sim.joint_name(j)?,
            None => "-".to_owned(),
        };
        println!(
            "  {a:<4} {:<40} {:<9} {joint:<36} {:<16} {}",
            sim.actuator_name(a)?,
            sim.actuator_kind(a)?,
            range(sim.actuator_ctrlrange(a)?),
            sim.actuator_gear(a)?
        );
    }
    for (title, kind) in [("sites", ElementKind::Site), ("bodies", ElementKind::Body)] {
        println!("\n{title}\n  {}", sim.names(kind).join(", "));
    }
    Ok(())
}

fn plot(
    trace: &Path,
    out: &Path,
    model: Option<&Path>,
    config: Option<&Path>,
    actions: Option<&Path>,
) -> Result<()> {
    let data = Trace::read(trace)?;
    let panels = match (model, config) {
        (Some(model), Some(config)) => {
            let model = Arc::new(MjModel::from_xml_path(model)?);
            let config = ControllerConfig::from_path(config)?;
            let width: usize = config
                .build(&MjSim::new(model.clone())?)?
                .iter()
                .map(|(_, c)| c.control_dim())
                .sum();
            let actions = actions.map(|a| read_actions(a, width)).transpose()?;
            trace_panels(
                &data,
                Some(PlotContext {
                    model,
                    config: &config,
                    actions: actions.as_deref(),
                }),
            )?
        }
        _ => trace_panels(&data, None)?,
    };
    render_svg(
        out,
        &format!("mjcontrol trace {}", trace.display()),
        &panels,
    )?;
    println!("plot of {} rows: {}", data.rows.len(), out.display());
    Ok(())
}

/// The demo's action for policy step `k` at `freq` Hz: the arm waves
/// joints 1, 2, 4 and 6 while the base drives a loop (forward while
/// turning, then sideways).
fn demo_action(k: usize, freq: f64) -> Vec<f64> {
    let t = k as f64 / freq;
    let wave = |period: f64, phase: f64| (2.0 * std::f64::consts::PI * t / period + phase).sin();
    let mut a = vec![0.0; 10];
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

fn demo(out_dir: &Path) -> Result<()> {
    let model = Arc::new(MjModel::from_xml_str(DEMO_MODEL).context("the embedded demo model")?);
    let config = ControllerConfig::from_json_str(DEMO_CONFIG, "the embedded demo config")?;
    let mut sim = MjSim::new(model.clone())?;
    sim.reset_to_keyframe("home")?;
    sim.forward()?;
    let mut control = config.build_loop(&sim, None)?;
    let freq = control.control_freq();
    let actions: Vec<Vec<f64>> = (0..(DEMO_SECONDS * freq) as usize)
        .map(|k| demo_action(k, freq))
        .collect();
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let trace_path = out_dir.join("mjcontrol-demo.csv");
    let svg_path = out_dir.join("mjcontrol-demo.svg");
    let written = run_traced(&mut sim, &mut control, &actions, &trace_path)?;

    let v = mujoco_version();
    println!(
        "mjcontrol demo: arm7 on a holonomic base (MuJoCo {}.{}.{}), {} policy steps at {freq} Hz x {} substeps = {:.1} s",
        v / 100,
        v / 10 % 10,
        v % 10,
        actions.len(),
        control.substeps(),
        sim.time()
    );
    let trace = Trace::read(&written)?;
    let panels = trace_panels(
        &trace,
        Some(PlotContext {
            model,
            config: &config,
            actions: Some(&actions),
        }),
    )?;
    print_tracking(&panels);
    let site = sim.site_id("mobilebase0_center")?;
    let p = sim.site_xpos(site)?;
    println!(
        "\nbase pose: x {:.3} m, y {:.3} m, yaw {:.1} deg",
        p[0],
        p[1],
        yaw_of(&sim.site_xmat(site)?).to_degrees()
    );
    render_svg(&svg_path, "mjcontrol demo: mobile manipulator", &panels)?;
    println!(
        "\nwrote {} (trace, {} rows) and {} (plot)",
        written.display(),
        trace.rows.len(),
        svg_path.display()
    );
    if sim.warnings().iter().any(|w| w.kind.is_divergence()) {
        bail!("MuJoCo reported a divergence: {:?}", sim.warnings());
    }
    Ok(())
}

/// The per-joint tracking table: RMS of commanded minus measured velocity
/// and the peak velocity, from the velocity charts.
fn print_tracking(panels: &[Panel]) {
    println!(
        "\n{:<44} {:>14} {:>14}",
        "joint", "RMS error", "peak |qvel|"
    );
    for panel in panels.iter().filter(|p| p.title.ends_with(" velocity")) {
        let [measured, commanded] = &panel.series[..] else {
            continue;
        };
        let n = measured.points.len().min(commanded.points.len()).max(1);
        let sq: f64 = measured
            .points
            .iter()
            .zip(&commanded.points)
            .map(|(m, c)| (c.1 - m.1).powi(2))
            .sum();
        let peak = measured
            .points
            .iter()
            .map(|p| p.1.abs())
            .fold(0.0, f64::max);
        let name = panel.title.trim_end_matches(" velocity");
        println!("{name:<44} {:>14.5} {:>14.4}", (sq / n as f64).sqrt(), peak);
    }
}
