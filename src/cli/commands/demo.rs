//! `mjcontrol demo` (and `mjcontrol` alone): the shipped mobile
//! manipulator through a built-in scenario, its trace, plot and animation.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::config::ControllerConfig;
use crate::controllers::yaw_of;
use crate::files::{check_output, Existing};
use crate::plot::{render_svg, trace_panels, PlotContext};
use crate::render::files::RenderOptions;
use crate::render::{Camera, Orbit};
use crate::replay::{run_traced, TraceOptions};
use crate::sim::{MjModel, MjSim};
use crate::trace::Trace;
use anyhow::{bail, Context, Result};

use super::mujoco_version_text;
use crate::cli::output::shown;
use crate::cli::signals::Signals;

const DEMO_MODEL: &str = include_str!("../../../assets/mobile_manipulator.xml");
const DEMO_CONFIG: &str = include_str!("../../../assets/configs/mobile_manipulator.json");
const DEMO_SECONDS: f64 = 8.0;
/// Where `mjcontrol` alone writes the demo's files.
const DEFAULT_OUT_DIR: &str = ".";

/// Run the shipped mobile manipulator through a built-in scenario; write
/// mjcontrol-demo.csv (trace), mjcontrol-demo.svg (plot) and, where the
/// machine can render, mjcontrol-demo.gif (animation). The default.
#[derive(clap::Args)]
pub struct Args {
    /// Directory for the trace, the plot and the animation.
    #[arg(long, default_value = DEFAULT_OUT_DIR)]
    out_dir: PathBuf,
}

/// The demo of `mjcontrol` alone.
impl Default for Args {
    fn default() -> Args {
        Args {
            out_dir: PathBuf::from(DEFAULT_OUT_DIR),
        }
    }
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

pub fn run(out: &mut impl Write, args: &Args) -> Result<()> {
    let out_dir = &args.out_dir;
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
    let stop = || signals.caught().is_some();
    let options = TraceOptions {
        existing: Existing::ReplaceFile,
        stop: Some(&stop),
    };
    let run = signals.traced(run_traced(
        &mut sim,
        &mut control,
        actions,
        &trace_path,
        options,
    ))?;
    signals.interrupted(|| {
        format!(
            "the trace {} is complete; the plot was not drawn",
            trace_path.display()
        )
    })?;

    say!(
        out,
        "mjcontrol demo: arm7 on a holonomic base (MuJoCo {}), {} policy steps at {freq} Hz x {} substeps = {:.1} s",
        mujoco_version_text(),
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
    render_svg(
        &svg_path,
        "mjcontrol demo: mobile manipulator",
        &panels,
        Existing::ReplaceFile,
    )?;
    say!(
        out,
        "\nwrote {} (trace, {} rows) and {} (plot)",
        shown(&run.path),
        trace.rows.len(),
        shown(&svg_path)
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
    let result = super::render::render_with_bar(model, trace, gif, &options, signals);
    let result = match result {
        Err(crate::Error::Stopped { what }) => {
            return signals.interrupted(|| format!("the trace and the plot are complete; {what}"));
        }
        other => other,
    };
    match result {
        Ok(summary) => say!(
            out,
            "wrote {} (animation, {} frames of {}x{}, rendered in {:.1} s)",
            shown(&summary.path),
            summary.frames,
            options.width,
            options.height,
            start.elapsed().as_secs_f64()
        ),
        Err(e @ (crate::Error::RenderUnavailable { .. } | crate::Error::Mujoco { .. })) => {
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
