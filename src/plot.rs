//! SVG plots of a trace: per commanded joint, its measured and commanded
//! velocity; the controls; for a base, its path in the x-y plane. SVG text
//! needs no system fonts.
//!
//! Plotting only draws what the trace holds: it never builds or runs a
//! controller. A model (and a controller config) only names the columns
//! and places the base (robosuite has no counterpart; its users plot
//! `env.sim.data` by hand).

use std::path::Path;
use std::sync::Arc;

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

use crate::config::{ControllerConfig, ControllerKind, Drives};
use crate::controllers::JointSet;
use crate::error::{Error, Result};
use crate::sim::{MjModel, MjSim};
use crate::trace::{partial_path, Trace, TraceRow};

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

/// What names a trace's columns: the model it was recorded on and,
/// optionally, the controller config of the run (for the parts' controls
/// and the base's centre site).
#[derive(Debug, Clone)]
pub struct PlotContext<'a> {
    /// The model the trace was recorded on.
    pub model: Arc<MjModel>,
    /// The controller config of the run.
    pub config: Option<&'a ControllerConfig>,
}

fn panel(title: String, y_label: &str, series: Vec<Series>) -> Panel {
    Panel {
        title,
        x_label: "time [s]".to_owned(),
        y_label: y_label.to_owned(),
        series,
    }
}

/// A name for every dof of `model`: its joint's name, with `[k]` for the
/// k-th dof of a ball or free joint (`joint <id>` for an unnamed joint).
pub fn dof_names(model: &MjModel) -> Result<Vec<String>> {
    let mut names = vec![String::new(); model.nv()];
    for j in 0..model.njnt() {
        let name = match model.joint_name(j)? {
            n if n.is_empty() => format!("joint {j}"),
            n => n,
        };
        let (addr, n) = (model.joint_dof_addr(j)?, model.joint_type(j)?.nv());
        for k in 0..n {
            if let Some(slot) = names.get_mut(addr + k) {
                *slot = if n == 1 {
                    name.clone()
                } else {
                    format!("{name}[{k}]")
                };
            }
        }
    }
    Ok(names)
}

/// The charts for `trace`, from its columns alone:
///
/// - for each commanded dof, `"<joint> velocity"`: `measured` (its
///   `qvel_` column) and `commanded` (its `cmd_qvel_` column);
/// - `"joint velocities"`: the dofs without a command (all of them in a
///   trace without `cmd_qvel_` columns);
/// - the controls: with a config, `"<part>: controls"` per part (and
///   `"other controls"` for actuators of no part), else one `"controls"`;
/// - with a config that has a mobile base, `"base path"`: the x-y position
///   of its centre site, from the trace's qpos (`mj_forward`, no
///   controllers).
///
/// Without a context, joints are named `dof <i>` and actuators `ctrl_<i>`;
/// with one, by the model. Series are thinned to at most 1500 points.
///
/// Errors: a model of another shape than the trace's (nq, nv, nu), a
/// config naming what the model does not have.
pub fn trace_panels(trace: &Trace, context: Option<PlotContext>) -> Result<Vec<Panel>> {
    let step = trace.rows.len().div_ceil(MAX_POINTS).max(1);
    let rows: Vec<&TraceRow> = trace.rows.iter().step_by(step).collect();
    let column = |f: &dyn Fn(&TraceRow) -> f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.time, f(r))).collect()
    };
    let mut sim = match &context {
        Some(context) => {
            let sim = MjSim::new(context.model.clone())?;
            let model_shape = (sim.nq(), sim.nv(), sim.nu());
            if model_shape != (trace.nq, trace.nv, trace.nu) {
                return Err(Error::TraceShape {
                    path: trace.path.display().to_string(),
                    trace: (trace.nq, trace.nv, trace.nu),
                    model: model_shape,
                });
            }
            Some(sim)
        }
        None => None,
    };
    let dofs = match &sim {
        Some(sim) => dof_names(sim)?,
        None => (0..trace.nv).map(|d| format!("dof {d}")).collect(),
    };
    let actuator = |a: usize| match &sim {
        Some(sim) => sim
            .actuator_name(a)
            .ok()
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("ctrl_{a}")),
        None => format!("ctrl_{a}"),
    };
    let controls = |actuators: &[usize]| -> Vec<Series> {
        actuators
            .iter()
            .map(|&a| Series {
                label: actuator(a),
                points: column(&|r| r.ctrl[a]),
            })
            .collect()
    };

    let mut panels = Vec::new();
    for (k, &dof) in trace.cmd_dofs.iter().enumerate() {
        let series = vec![
            Series {
                label: "measured".into(),
                points: column(&|r| r.qvel[dof]),
            },
            Series {
                label: "commanded".into(),
                points: column(&|r| r.cmd_qvel[k]),
            },
        ];
        panels.push(panel(format!("{} velocity", dofs[dof]), "qvel", series));
    }
    let uncommanded: Vec<Series> = (0..trace.nv)
        .filter(|d| !trace.cmd_dofs.contains(d))
        .map(|d| Series {
            label: dofs[d].clone(),
            points: column(&|r| r.qvel[d]),
        })
        .collect();
    if !uncommanded.is_empty() {
        panels.push(panel("joint velocities".into(), "qvel", uncommanded));
    }

    let config = context.as_ref().and_then(|c| c.config);
    match (config, &sim) {
        (Some(config), Some(sim)) => {
            let mut rest: Vec<usize> = (0..trace.nu).collect();
            for part in &config.parts {
                let actuators =
                    part_actuators(sim, part.drives.as_ref()).map_err(|e| e.in_part(&part.name))?;
                rest.retain(|a| !actuators.contains(a));
                panels.push(panel(
                    format!("{}: controls", part.name),
                    "ctrl",
                    controls(&actuators),
                ));
            }
            if !rest.is_empty() {
                panels.push(panel("other controls".into(), "ctrl", controls(&rest)));
            }
        }
        _ => {
            let all: Vec<usize> = (0..trace.nu).collect();
            panels.push(panel("controls".into(), "ctrl", controls(&all)));
        }
    }

    let base_site = config.and_then(|config| {
        config.parts.iter().find_map(|p| match &p.controller {
            ControllerKind::MobileBase(c) => Some(c.center_site_name()),
            _ => None,
        })
    });
    if let (Some(site), Some(sim)) = (base_site, sim.as_mut()) {
        let site = sim.site_id(&site)?;
        let mut path = Vec::with_capacity(rows.len());
        for row in &rows {
            sim.qpos_mut().copy_from_slice(&row.qpos);
            sim.qvel_mut().copy_from_slice(&row.qvel);
            sim.forward()?;
            let p = sim.site_xpos(site)?;
            path.push((p[0], p[1]));
        }
        panels.push(Panel {
            title: "base path".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![Series {
                label: "centre site".into(),
                points: path,
            }],
        });
    }
    Ok(panels)
}

/// The actuators a part's config drives, resolved by name.
fn part_actuators(sim: &MjSim, drives: Option<&Drives>) -> Result<Vec<usize>> {
    let joints = match drives {
        None => return Ok(Vec::new()),
        Some(Drives::Joints(names)) => JointSet::from_joint_names(sim, names)?,
        Some(Drives::Actuators(names)) => JointSet::from_actuator_names(sim, names)?,
    };
    Ok(joints.actuators().to_vec())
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

/// Draws `panels` in a two-column grid into an SVG file, written to
/// `path.partial` and renamed (a special file such as `/dev/stdout` is
/// written directly).
pub fn render_svg(path: &Path, title: &str, panels: &[Panel]) -> Result<()> {
    let io = |action, path: &Path| {
        let path = path.to_owned();
        move |source| Error::Io {
            action,
            path,
            source,
        }
    };
    let svg = draw_svg(title, panels).map_err(io("draw the plot", path))?;
    let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
    if special {
        return std::fs::write(path, svg).map_err(io("write the plot", path));
    }
    let partial = partial_path(path);
    std::fs::write(&partial, svg).map_err(io("write the plot", &partial))?;
    std::fs::rename(&partial, path).map_err(io("rename the finished plot to", path))
}

/// The SVG text of `panels` under `title`.
fn draw_svg(title: &str, panels: &[Panel]) -> std::io::Result<String> {
    let rows = panels.len().div_ceil(2).max(1) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1400, 60 + 320 * rows)).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(drawing)?;
        let cells = root.split_evenly((rows as usize, 2));
        for (panel, area) in panels.iter().zip(cells.iter()) {
            draw_panel(panel, area)?;
        }
        root.present().map_err(drawing)?;
    }
    Ok(svg)
}

/// One chart into its cell.
fn draw_panel(panel: &Panel, area: &DrawingArea<SVGBackend, Shift>) -> std::io::Result<()> {
    let all = || panel.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = bounds(all().map(|p| p.0));
    let (y0, y1) = bounds(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .draw()
        .map_err(drawing)?;
    for (i, series) in panel.series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(
                thin(&series.points),
                colour.stroke_width(2),
            ))
            .map_err(drawing)?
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
        .map_err(drawing)
}

/// A plotters error, kept whole as the cause of an I/O error.
fn drawing(e: DrawingAreaErrorKind<std::io::Error>) -> std::io::Error {
    std::io::Error::other(e)
}
