//! SVG plots of a trace: per joint, measured and commanded velocity; per
//! part, the controls; for a base, its path in the x-y plane. SVG text
//! needs no system fonts.

use std::path::Path;
use std::sync::Arc;

use plotters::prelude::*;

use crate::config::{ControllerConfig, ControllerKind};
use crate::error::{Error, Result};
use crate::sim::{MjModel, MjSim};
use crate::trace::Trace;

/// Points per series at most; longer series are thinned evenly.
const MAX_POINTS: usize = 1500;

/// A named line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
}

/// One chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Chart title.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// What lets a plot name and interpret the trace's columns: the model, the
/// controller config, and optionally the actions that were replayed (to
/// show the commanded velocities of torque-driven joints).
pub struct PlotContext<'a> {
    /// The model the trace was recorded on.
    pub model: Arc<MjModel>,
    /// The controller config of the run.
    pub config: &'a ControllerConfig,
    /// One action row per policy step, as replayed.
    pub actions: Option<&'a [Vec<f64>]>,
}

fn panel(title: String, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title,
        x_label: "time [s]".to_owned(),
        y_label: y_label.to_owned(),
        series,
    }
}

/// The charts for `trace`. Without a context: all joint velocities in one
/// chart and all controls in another. With one: a chart per controlled
/// joint (measured velocity, and the commanded one where known: from the
/// replayed controllers when actions are given, else the ctrl of a base's
/// velocity actuators), a controls chart per part, and the base's path.
pub fn trace_panels(trace: &Trace, context: Option<PlotContext>) -> Result<Vec<Panel>> {
    let time: Vec<f64> = trace.rows.iter().map(|r| r.time).collect();
    let column = |f: &dyn Fn(&crate::trace::TraceRow) -> f64| -> Vec<(f64, f64)> {
        trace
            .rows
            .iter()
            .zip(&time)
            .map(|(r, &t)| (t, f(r)))
            .collect()
    };
    let Some(context) = context else {
        let qvel = (0..trace.nv)
            .map(|i| Series {
                label: format!("qvel_{i}"),
                points: column(&|r| r.qvel[i]),
            })
            .collect();
        let ctrl = (0..trace.nu)
            .map(|i| Series {
                label: format!("ctrl_{i}"),
                points: column(&|r| r.ctrl[i]),
            })
            .collect();
        return Ok(vec![
            panel("joint velocities".into(), "qvel", qvel),
            panel("controls".into(), "ctrl", ctrl),
        ]);
    };

    let _ = context;
    Err(Error::InvalidLoop {
        reason: "plot with context: being rewritten onto replay".to_owned(),
    })
}

fn thin(points: &[(f64, f64)]) -> impl Iterator<Item = (f64, f64)> + '_ {
    let step = points.len().div_ceil(MAX_POINTS).max(1);
    points.iter().copied().step_by(step)
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Draws `panels` in a two-column grid into an SVG file.
pub fn render_svg(path: &Path, title: &str, panels: &[Panel]) -> Result<()> {
    let plot_error = |e: &dyn std::fmt::Display| Error::Io {
        action: "draw the plot",
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    };
    let rows = panels.len().div_ceil(2).max(1) as u32;
    let root = SVGBackend::new(path, (1400, 60 + 320 * rows)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(&e))?;
    let root = root
        .titled(title, ("sans-serif", 24))
        .map_err(|e| plot_error(&e))?;
    let cells = root.split_evenly((rows as usize, 2));
    for (panel, area) in panels.iter().zip(cells.iter()) {
        let all = || panel.series.iter().flat_map(|s| s.points.iter());
        let (x0, x1) = bounds(all().map(|p| p.0));
        let (y0, y1) = bounds(all().map(|p| p.1));
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(12)
            .x_label_area_size(32)
            .y_label_area_size(56)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| plot_error(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .draw()
            .map_err(|e| plot_error(&e))?;
        for (i, series) in panel.series.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    thin(&series.points),
                    colour.stroke_width(2),
                ))
                .map_err(|e| plot_error(&e))?
                .label(series.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_error(&e))?;
    }
    root.present().map_err(|e| plot_error(&e))?;
    Ok(())
}
