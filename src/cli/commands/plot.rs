//! `mjcontrol plot`: a trace as SVG.

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use crate::config::{ControllerConfig, Registry};
use crate::plot::{render_svg, trace_file_panels_until, PlotContext};
use anyhow::{Context, Result};

use crate::cli::args::ForceArgs;
use crate::cli::output::shown;
use crate::cli::output::{check_cli_output, check_input};
use crate::cli::signals::Signals;

/// Plot a trace as SVG: measured and commanded joint velocities, the
/// controls, the base's path. Draws only what the trace holds.
#[derive(clap::Args)]
pub struct Args {
    /// Trace written by `replay` or `demo`.
    #[arg(long)]
    trace: PathBuf,
    /// SVG output (a regular file: written as OUT.partial and renamed).
    #[arg(long = "out", value_name = "OUT")]
    svg: PathBuf,
    #[command(flatten)]
    force: ForceArgs,
    /// The model of the run: names the joints and actuators.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The controller config of the run (with --model): a controls chart
    /// per part and the base's path.
    #[arg(long, requires = "model")]
    config: Option<PathBuf>,
}

pub fn run(out: &mut impl Write, args: &Args, registry: &Registry) -> Result<()> {
    let (trace, svg) = (args.trace.as_path(), args.svg.as_path());
    let (model, config) = (args.model.as_deref(), args.config.as_deref());
    check_input(trace, "trace")?;
    if let Some(model) = model {
        check_input(model, "model file")?;
    }
    if let Some(config) = config {
        check_input(config, "config")?;
    }
    let existing = args.force.existing();
    let inputs = [Some(trace), model, config].into_iter().flatten();
    check_cli_output(svg, existing, inputs)?;
    let config = config
        .map(|path| ControllerConfig::from_path_with(path, registry))
        .transpose()?;
    let context = match model {
        Some(model) => Some(PlotContext {
            model: Arc::new(crate::cli::args::load_model(model)?),
            config: config.as_ref(),
        }),
        None => None,
    };
    let signals = Signals::catch()?;
    let plot = signals.stopped(trace_file_panels_until(trace, context, || {
        signals.caught().is_some()
    }))?;
    render_svg(
        svg,
        &format!("mjcontrol trace {}", trace.display()),
        &plot.panels,
        existing,
    )?;
    say!(out, "plot of {} rows: {}", plot.rows, shown(svg));
    Ok(())
}
