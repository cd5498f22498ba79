//! `mjcontrol render`: a trace's states, offscreen, as a GIF or a PNG.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use crate::render::files::{render_trace, RenderOptions, RenderSummary};
use crate::render::{Camera, Groups, Orbit, Visibility};
use crate::sim::MjModel;
use anyhow::{Context, Result};

use crate::cli::args::{ArenaArgs, ForceArgs};
use crate::cli::output::{check_cli_output, check_input, shown};
use crate::cli::progress::FrameBar;
use crate::cli::signals::Signals;

/// Render a trace's states offscreen (no display needed): an animated
/// GIF or an MP4 video of the whole run, or a PNG of one moment. No controller runs:
/// each frame is a row's qpos, positioned by mj_forward.
#[derive(clap::Args)]
pub struct Args {
    /// MJCF model the trace was recorded on.
    #[arg(long)]
    model: PathBuf,
    /// Trace written by `replay`, `rollout` or `demo`.
    #[arg(long)]
    trace: PathBuf,
    /// Output: OUT.gif (an animation, looping), OUT.mp4 (a video, encoded
    /// by an installed ffmpeg) or OUT.png (one frame); written as
    /// OUT.partial and renamed.
    #[arg(long = "out", value_name = "OUT")]
    output: PathBuf,
    /// Frames per simulated second of a GIF (1 to 50) or MP4 (1 to 240),
    /// sampled from the trace's time.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    fps: f64,
    /// Frame width in pixels.
    #[arg(long, default_value_t = 480, allow_hyphen_values = true)]
    width: u32,
    /// Frame height in pixels.
    #[arg(long, default_value_t = 360, allow_hyphen_values = true)]
    height: u32,
    /// The geom groups drawn (MuJoCo's 0 to 5): a comma-separated list,
    /// all or none [default: robosuite's 1,2 (its visual meshes, not its
    /// collision geoms, group 0) for a model with geoms in group 1, else
    /// MuJoCo's 0,1,2].
    #[arg(long, value_name = "GROUPS")]
    geom_groups: Option<String>,
    /// The site groups drawn (0 to 5), as --geom-groups [default: none,
    /// as robosuite (which hides its sites), for a model with geoms in
    /// group 1, else 0,1,2; MuJoCo never draws a site of alpha 0].
    #[arg(long, value_name = "GROUPS")]
    site_groups: Option<String>,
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
    #[arg(long, default_value_t = crate::render::DEFAULT_AZIMUTH, allow_hyphen_values = true)]
    azimuth: f64,
    /// Free camera: degrees above (+) or below (-) the horizontal.
    #[arg(long, default_value_t = crate::render::DEFAULT_ELEVATION, allow_hyphen_values = true)]
    elevation: f64,
    /// PNG only: the moment shown, in trace time (the last row at or
    /// before it) [default: the trace's last row].
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    time: Option<f64>,
    #[command(flatten)]
    force: ForceArgs,
    #[command(flatten)]
    arena: ArenaArgs,
}

impl Args {
    /// The camera the options ask for: a model's, or the free one,
    /// tracking a body or not.
    fn camera(&self) -> Camera {
        let orbit = Orbit {
            distance: self.distance,
            azimuth: self.azimuth,
            elevation: self.elevation,
        };
        match (&self.camera, &self.track) {
            (Some(name), _) => Camera::Model(name.clone()),
            (None, Some(body)) => Camera::Tracking {
                body: body.clone(),
                orbit,
            },
            (None, None) => Camera::Free {
                lookat: None,
                orbit,
            },
        }
    }

    /// The groups --geom-groups and --site-groups ask for (`None` for one
    /// not given).
    fn groups(&self) -> Result<[Option<Groups>; 2]> {
        let parse = |option: &str, given: &Option<String>| -> Result<Option<Groups>> {
            given
                .as_deref()
                .map(|text| text.parse().with_context(|| option.to_owned()))
                .transpose()
        };
        Ok([
            parse("--geom-groups", &self.geom_groups)?,
            parse("--site-groups", &self.site_groups)?,
        ])
    }

    fn options(&self) -> RenderOptions {
        RenderOptions {
            width: self.width,
            height: self.height,
            camera: self.camera(),
            fps: self.fps,
            time: self.time,
            existing: self.force.existing(),
            ..RenderOptions::default()
        }
    }
}

/// The model's groups ([`Visibility::for_model`]) with those given in
/// their place; `None` when none is given.
fn visibility(model: &MjModel, [geoms, sites]: [Option<Groups>; 2]) -> Option<Visibility> {
    if geoms.is_none() && sites.is_none() {
        return None;
    }
    let default = Visibility::for_model(model);
    Some(Visibility {
        geom_groups: geoms.unwrap_or(default.geom_groups),
        site_groups: sites.unwrap_or(default.site_groups),
    })
}

pub fn run(out: &mut impl Write, args: &Args) -> Result<()> {
    let (trace, file) = (args.trace.as_path(), args.output.as_path());
    let mut options = args.options();
    let groups = args.groups()?;
    check_input(&args.model, "model file")?;
    check_input(trace, "trace")?;
    check_cli_output(file, options.existing, [args.model.as_path(), trace])?;
    let mut model = crate::cli::args::load_model(&args.model)?;
    args.arena.apply_sized(&mut model)?;
    let model = Arc::new(model);
    options.visibility = visibility(&model, groups);
    let signals = Signals::catch()?;
    let start = Instant::now();
    let summary = signals.stopped(render_with_bar(&model, trace, file, &options, &signals))?;
    if let Some(warning) = &summary.warning {
        say!(out, "note: MuJoCo warned while rendering: {warning}");
    }
    let seconds = start.elapsed().as_secs_f64();
    say!(
        out,
        "rendered {} frame{} of {} ({}x{}, t = {:.3} to {:.3} s) in {seconds:.1} s: {}",
        summary.frames,
        if summary.frames == 1 { "" } else { "s" },
        shown(trace),
        options.width,
        options.height,
        summary.times.0,
        summary.times.1,
        shown(&summary.path)
    );
    Ok(())
}

/// The library's [`render_trace`] with the frame bar on a terminal,
/// stopping at a frame on a signal (`render`, and the demo's animation).
pub fn render_with_bar(
    model: &Arc<MjModel>,
    trace: &Path,
    file: &Path,
    options: &RenderOptions,
    signals: &Signals,
) -> crate::Result<RenderSummary> {
    let bar = FrameBar::new();
    let result = render_trace(model, trace, file, options, |done, total| {
        bar.update(done, total);
        signals.at_boundary()
    });
    bar.finish();
    result
}
