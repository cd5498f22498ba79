//! SVG plots of a trace: per commanded joint, its measured and commanded
//! velocity; the controls; for a base, its path in the x-y plane. SVG text
//! needs no system fonts.
//!
//! Plotting only draws what the trace holds: it never builds or runs a
//! controller. A model (and a controller config) only names the columns
//! and places the base (robosuite has no counterpart; its users plot
//! `env.sim.data` by hand).
//!
//! # Any length, any numbers
//!
//! A trace file is read one row at a time ([`trace_file_panels`]) and each
//! series is decimated as it streams, to the resolution of the plot: the
//! rows fall into at most 1024 buckets of consecutive rows (their size
//! doubles as the trace grows), and each bucket keeps its first, lowest,
//! highest and last point. Peaks survive, a trace of up to 2048 rows keeps
//! every point, and memory does not grow with the trace.
//!
//! Only numbers that can be drawn reach the plotting library: a NaN, an
//! infinity or a value beyond ±1e300 is left out of its series and counted
//! in the series' legend (`"measured (3 not drawn: NaN, inf or beyond
//! ±1e300)"`), and axis ranges come from the drawn values alone, with a
//! fallback for an empty or zero-width range.
#![forbid(unsafe_code)]

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;

use crate::config::ControllerConfig;
use crate::controllers::{MobileBaseConfig, MobileBaseJointVelocityController};
use crate::error::{Error, Result, TraceProblem};
use crate::files::{create_partial, Existing};
use crate::sim::{MjModel, MjSim};
use crate::trace::{Trace, TraceReader, TraceRow};

/// Buckets per series once a trace has more rows; at most twice as many.
const BUCKETS: usize = 512;

/// The largest magnitude drawn: beyond it, a plot's arithmetic (ranges,
/// tick steps) could overflow.
const LIMIT: f64 = 1e300;

/// A named line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Points left out before `points` was made because they could not be
    /// drawn (NaN, infinite, or beyond ±1e300); the legend counts them,
    /// with any such point still in `points`.
    pub omitted: usize,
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

/// The panels of a trace file and how many rows it had.
#[derive(Debug, Clone, PartialEq)]
pub struct TracePanels {
    /// The charts (see [`trace_panels`]).
    pub panels: Vec<Panel>,
    /// Rows read.
    pub rows: usize,
}

/// The charts for `trace`, from its columns alone:
///
/// - for each commanded dof, `"<joint> velocity"`: `measured` (its
///   `qvel_` column) and `commanded` (its `cmd_qvel_` column);
/// - `"joint velocities"`: the dofs without a command (all of them in a
///   trace without `cmd_qvel_` columns);
/// - for each position target, `"<joint> position"`: `target` (its
///   `cmd_qpos_` column) and, with a model, `measured` (the joint's
///   `qpos_` column); for each torque target, `"<joint> torque target"`;
///   for each end-effector goal, `"<part>: end-effector goal"` (its x, y,
///   z);
/// - the controls: with a config, `"<part>: controls"` per part (and
///   `"other controls"` for actuators of no part), else one `"controls"`;
/// - with a config that has a mobile base, `"base path"`: the x-y position
///   of its centre site, from the trace's qpos (`mj_forward`, no
///   controllers), at one row per bucket.
///
/// Without a context, joints are named `dof <i>` and actuators `ctrl_<i>`;
/// with one, by the model. Series are decimated and checked as the module
/// docs say.
///
/// Errors: a model of another shape than the trace's (nq, nv, nu), a
/// config naming what the model does not have.
pub fn trace_panels(trace: &Trace, context: Option<PlotContext>) -> Result<Vec<Panel>> {
    let origin = trace.path.display().to_string();
    let shape = (trace.nq, trace.nv, trace.nu);
    let mut plotter = TracePlotter::new(&origin, shape, &trace.cmd_columns, context)?;
    for row in &trace.rows {
        plotter.push(row);
    }
    plotter.finish()
}

/// [`trace_panels`] of the trace file at `path`, read one row at a time:
/// the memory it takes does not depend on the trace's length.
///
/// Errors: those of [`TraceReader`] and of [`trace_panels`]; a model of
/// the wrong shape is refused before any row is read.
pub fn trace_file_panels(path: &Path, context: Option<PlotContext>) -> Result<TracePanels> {
    trace_file_panels_until(path, context, || false)
}

/// How many rows [`trace_file_panels_until`] reads between two calls of
/// its `stop`.
const ROWS_PER_STOP_CHECK: usize = 4096;

/// [`trace_file_panels`], asking `stop` every few thousand rows whether to
/// give up ([`Error::Stopped`]; e.g. on a signal).
pub fn trace_file_panels_until(
    path: &Path,
    context: Option<PlotContext>,
    stop: impl Fn() -> bool,
) -> Result<TracePanels> {
    let mut reader = TraceReader::open(path)?;
    let shape = (reader.nq(), reader.nv(), reader.nu());
    let cmd_columns = reader.cmd_columns().to_vec();
    let mut plotter = TracePlotter::new(reader.origin(), shape, &cmd_columns, context)?;
    let mut row = TraceRow::default();
    while reader.read_row(&mut row)? {
        plotter.push(&row);
        if reader.rows_read() % ROWS_PER_STOP_CHECK == 0 && stop() {
            return Err(Error::Stopped {
                what: format!(
                    "plotting {} after {} rows; no plot was written",
                    path.display(),
                    reader.rows_read()
                ),
            });
        }
    }
    Ok(TracePanels {
        panels: plotter.finish()?,
        rows: reader.rows_read(),
    })
}

/// A panel to be: its title, y label and series (legend text, column in
/// [`TracePlotter::columns`]).
struct Layout {
    title: String,
    y_label: &'static str,
    series: Vec<(String, usize)>,
}

/// The centre site of the config's base on `sim`'s model, as the built
/// controller resolves it (robosuite's naming prefix included), if the
/// config has a base.
fn base_center_site(config: &ControllerConfig, sim: &MjSim) -> Result<Option<usize>> {
    let Some(part) = config
        .parts
        .iter()
        .find(|p| p.settings::<MobileBaseConfig>().is_some())
    else {
        return Ok(None);
    };
    let built = part.build(sim)?;
    let controller: &dyn std::any::Any = built.as_ref();
    Ok(controller
        .downcast_ref::<MobileBaseJointVelocityController>()
        .map(|base| base.center_site().0))
}

/// Streams trace rows into decimated series.
struct TracePlotter {
    nq: usize,
    nv: usize,
    nu: usize,
    /// One decimated series per plotted column: qvel, then ctrl, then the
    /// targets, then qpos, each against time.
    columns: Vec<Decimated>,
    layout: Vec<Layout>,
    /// The sim, the base's centre site and one qpos per bucket, for the
    /// base path.
    base: Option<(MjSim, usize, Buckets<Sample>)>,
    /// Rows whose qpos could not place the base.
    base_omitted: usize,
}

impl TracePlotter {
    fn new(
        origin: &str,
        shape: (usize, usize, usize),
        cmd_columns: &[String],
        context: Option<PlotContext>,
    ) -> Result<Self> {
        let (nq, nv, nu) = shape;
        let dof_of =
            |column: &str, kind: &str| -> Option<usize> { column.strip_prefix(kind)?.parse().ok() };
        let cmd_dofs: Vec<usize> = cmd_columns
            .iter()
            .filter_map(|c| dof_of(c, "cmd_qvel_"))
            .collect();
        let joint_dofs = cmd_columns
            .iter()
            .filter_map(|c| dof_of(c, "cmd_qpos_").or_else(|| dof_of(c, "cmd_qfrc_")));
        if let Some(dof) = cmd_dofs
            .iter()
            .copied()
            .chain(joint_dofs)
            .find(|&d| d >= nv)
        {
            return Err(Error::BadTrace {
                path: origin.to_string(),
                problem: Box::new(TraceProblem::TargetDof { dof, nv }),
            });
        }
        let sim = match &context {
            Some(context) => {
                let sim = MjSim::new(context.model.clone())?;
                let model_shape = (sim.model().nq(), sim.model().nv(), sim.model().nu());
                if model_shape != shape {
                    return Err(Error::TraceShape {
                        path: origin.to_owned(),
                        trace: shape,
                        model: model_shape,
                    });
                }
                Some(sim)
            }
            None => None,
        };
        let dofs = match &sim {
            Some(sim) => sim.model().dof_names()?,
            None => (0..nv).map(|d| format!("dof {d}")).collect(),
        };
        let actuator = |a: usize| match &sim {
            Some(sim) => sim
                .model()
                .actuator_name(a)
                .ok()
                .filter(|n| !n.is_empty())
                .unwrap_or_else(|| format!("ctrl_{a}")),
            None => format!("ctrl_{a}"),
        };
        let controls = |title: String, actuators: &[usize]| Layout {
            title,
            y_label: "ctrl",
            series: actuators.iter().map(|&a| (actuator(a), nv + a)).collect(),
        };

        // Columns of the targets, then of qpos.
        let (cmd_at, qpos_at) = (nv + nu, nv + nu + cmd_columns.len());
        let mut layout: Vec<Layout> = Vec::new();
        for (k, column) in cmd_columns.iter().enumerate() {
            if let Some(dof) = dof_of(column, "cmd_qvel_") {
                layout.push(Layout {
                    title: format!("{} velocity", dofs[dof]),
                    y_label: "qvel",
                    series: vec![("measured".into(), dof), ("commanded".into(), cmd_at + k)],
                });
            } else if let Some(dof) = dof_of(column, "cmd_qpos_") {
                let mut series = vec![("target".to_owned(), cmd_at + k)];
                if let Some(q) = sim.as_ref().and_then(|sim| qpos_of_dof(sim, dof)) {
                    series.push(("measured".to_owned(), qpos_at + q));
                }
                layout.push(Layout {
                    title: format!("{} position", dofs[dof]),
                    y_label: "qpos",
                    series,
                });
            } else if let Some(dof) = dof_of(column, "cmd_qfrc_") {
                layout.push(Layout {
                    title: format!("{} torque target", dofs[dof]),
                    y_label: "torque",
                    series: vec![("target".to_owned(), cmd_at + k)],
                });
            } else if let Some(part) = column.strip_suffix("_eef_x") {
                // The goal's x, y, z: the three columns from here.
                let part = part.strip_prefix("cmd_").unwrap_or(part);
                let series = ["x", "y", "z"]
                    .iter()
                    .enumerate()
                    .map(|(i, axis)| (axis.to_string(), cmd_at + k + i))
                    .filter(|(_, c)| *c < qpos_at)
                    .collect();
                layout.push(Layout {
                    title: format!("{part}: end-effector goal"),
                    y_label: "position [m]",
                    series,
                });
            }
        }
        let uncommanded: Vec<(String, usize)> = (0..nv)
            .filter(|d| !cmd_dofs.contains(d))
            .map(|d| (dofs[d].clone(), d))
            .collect();
        if !uncommanded.is_empty() {
            layout.push(Layout {
                title: "joint velocities".into(),
                y_label: "qvel",
                series: uncommanded,
            });
        }
        let config = context.as_ref().and_then(|c| c.config);
        match (config, &sim) {
            (Some(config), Some(sim)) => {
                let mut rest: Vec<usize> = (0..nu).collect();
                for part in &config.parts {
                    let actuators = part.build(sim)?.actuators().to_vec();
                    rest.retain(|a| !actuators.contains(a));
                    layout.push(controls(format!("{}: controls", part.name), &actuators));
                }
                if !rest.is_empty() {
                    layout.push(controls("other controls".into(), &rest));
                }
            }
            _ => {
                let all: Vec<usize> = (0..nu).collect();
                layout.push(controls("controls".into(), &all));
            }
        }

        let base = match (config, sim) {
            (Some(config), Some(sim)) => {
                base_center_site(config, &sim)?.map(|site| (sim, site, Buckets::default()))
            }
            _ => None,
        };
        let columns = (0..qpos_at + nq).map(|_| Decimated::default()).collect();
        Ok(TracePlotter {
            nq,
            nv,
            nu,
            columns,
            layout,
            base,
            base_omitted: 0,
        })
    }

    /// Takes one row (a value a row of the wrong length lacks is not
    /// drawn).
    fn push(&mut self, row: &TraceRow) {
        let (nv, nu) = (self.nv, self.nu);
        let qpos_at = self.columns.len() - self.nq;
        for (i, column) in self.columns.iter_mut().enumerate() {
            let y = match i {
                i if i < nv => row.qvel.get(i),
                i if i < nv + nu => row.ctrl.get(i - nv),
                i if i < qpos_at => row.cmd.get(i - nv - nu),
                i => row.qpos.get(i - qpos_at),
            };
            column.push(row.time, y.copied().unwrap_or(f64::NAN));
        }
        if let Some((_, _, samples)) = &mut self.base {
            let finite = row.qpos.len() == self.nq && row.qpos.iter().all(|v| v.is_finite());
            let sample = samples.next();
            if !finite {
                self.base_omitted += 1;
            } else if sample.0.is_none() {
                sample.0 = Some(row.qpos.clone());
            }
        }
    }

    fn finish(self) -> Result<Vec<Panel>> {
        let columns = self.columns;
        let mut panels: Vec<Panel> = self
            .layout
            .into_iter()
            .map(|layout| Panel {
                title: layout.title,
                x_label: "time [s]".into(),
                y_label: layout.y_label.into(),
                series: layout
                    .series
                    .into_iter()
                    .map(|(label, c)| columns[c].series(label))
                    .collect(),
            })
            .collect();
        if let Some((mut sim, site, samples)) = self.base {
            let mut path = Vec::with_capacity(samples.aggs.len());
            let mut omitted = self.base_omitted;
            for qpos in samples.aggs.into_iter().filter_map(|s| s.0) {
                sim.qpos_mut().copy_from_slice(&qpos);
                let p = match sim.forward() {
                    Ok(()) => sim.site_xpos(site)?,
                    Err(_) => {
                        // A state MuJoCo refuses: leave it out, start afresh.
                        sim.reset()?;
                        omitted += 1;
                        continue;
                    }
                };
                if drawable(p[0]) && drawable(p[1]) {
                    path.push((p[0], p[1]));
                } else {
                    omitted += 1;
                }
            }
            panels.push(Panel {
                title: "base path".into(),
                x_label: "x [m]".into(),
                y_label: "y [m]".into(),
                series: vec![Series {
                    label: "centre site".into(),
                    points: path,
                    omitted,
                }],
            });
        }
        Ok(panels)
    }
}

/// The qpos index of the one-dof joint whose dof is `dof`.
fn qpos_of_dof(sim: &MjSim, dof: usize) -> Option<usize> {
    (0..sim.model().njnt()).find_map(|j| {
        let one_dof = sim.model().joint_type(j).ok()?.nv() == 1;
        (one_dof && sim.model().joint_dof_addr(j).ok()? == dof)
            .then(|| sim.model().joint_qpos_addr(j).ok())?
    })
}

/// Whether a value can reach the plotting library.
fn drawable(v: f64) -> bool {
    v.is_finite() && v.abs() <= LIMIT
}

/// What a bucket keeps of the values that fall into it.
trait Agg: Default {
    /// `self` followed by `later`.
    fn merge(self, later: Self) -> Self;
}

/// Consecutive values in at most `2 * BUCKETS` buckets of `per` values
/// each (the last one filling); when all are full, neighbours merge and
/// `per` doubles.
struct Buckets<A> {
    aggs: Vec<A>,
    per: u64,
    in_last: u64,
}

impl<A> Default for Buckets<A> {
    fn default() -> Self {
        Buckets {
            aggs: Vec::new(),
            per: 1,
            in_last: 0,
        }
    }
}

impl<A: Agg> Buckets<A> {
    /// The bucket of the next value.
    fn next(&mut self) -> &mut A {
        if self.aggs.is_empty() || self.in_last == self.per {
            if self.aggs.len() == 2 * BUCKETS {
                let mut old = std::mem::take(&mut self.aggs).into_iter();
                while let Some(a) = old.next() {
                    let merged = match old.next() {
                        Some(b) => a.merge(b),
                        None => a,
                    };
                    self.aggs.push(merged);
                }
                self.per *= 2;
            }
            self.aggs.push(A::default());
            self.in_last = 0;
        }
        self.in_last += 1;
        let last = self.aggs.len() - 1;
        &mut self.aggs[last]
    }
}

/// A point and its position in its series.
#[derive(Debug, Clone, Copy)]
struct Pt {
    i: u64,
    x: f64,
    y: f64,
}

/// A bucket's first, lowest, highest and last drawable point.
#[derive(Debug, Clone, Copy, Default)]
struct M4(Option<[Pt; 4]>);

impl M4 {
    fn add(&mut self, p: Pt) {
        match &mut self.0 {
            None => self.0 = Some([p; 4]),
            Some([_, min, max, last]) => {
                if p.y < min.y {
                    *min = p;
                }
                if p.y > max.y {
                    *max = p;
                }
                *last = p;
            }
        }
    }
}

impl Agg for M4 {
    fn merge(self, later: Self) -> Self {
        match (self.0, later.0) {
            (Some([first, min_a, max_a, _]), Some([_, min_b, max_b, last])) => M4(Some([
                first,
                if min_b.y < min_a.y { min_b } else { min_a },
                if max_b.y > max_a.y { max_b } else { max_a },
                last,
            ])),
            (a, b) => M4(a.or(b)),
        }
    }
}

/// The first drawable qpos of a bucket.
#[derive(Debug, Default)]
struct Sample(Option<Vec<f64>>);

impl Agg for Sample {
    fn merge(self, later: Self) -> Self {
        Sample(self.0.or(later.0))
    }
}

/// One series, decimated as it streams.
#[derive(Default)]
struct Decimated {
    buckets: Buckets<M4>,
    count: u64,
    omitted: usize,
}

impl Decimated {
    fn push(&mut self, x: f64, y: f64) {
        let bucket = self.buckets.next();
        if drawable(x) && drawable(y) {
            bucket.add(Pt {
                i: self.count,
                x,
                y,
            });
        } else {
            self.omitted += 1;
        }
        self.count += 1;
    }

    fn points(&self) -> Vec<(f64, f64)> {
        let mut points = Vec::with_capacity(4 * self.buckets.aggs.len());
        for bucket in &self.buckets.aggs {
            let Some(mut pts) = bucket.0 else { continue };
            pts.sort_by_key(|p| p.i);
            let mut last = None;
            for p in pts {
                if last != Some(p.i) {
                    points.push((p.x, p.y));
                    last = Some(p.i);
                }
            }
        }
        points
    }

    fn series(&self, label: String) -> Series {
        Series {
            label,
            points: self.points(),
            omitted: self.omitted,
        }
    }
}

/// The drawable points of `series` (decimated if there are more than the
/// plot can show) and how many were left out, in all.
fn drawable_points(series: &Series) -> (Vec<(f64, f64)>, usize) {
    let ok = |p: &&(f64, f64)| drawable(p.0) && drawable(p.1);
    let n = series.points.iter().filter(ok).count();
    let omitted = series.omitted + (series.points.len() - n);
    if n <= 8 * BUCKETS {
        return (series.points.iter().filter(ok).copied().collect(), omitted);
    }
    let mut decimated = Decimated::default();
    for &(x, y) in series.points.iter().filter(ok) {
        decimated.push(x, y);
    }
    (decimated.points(), omitted)
}

/// An axis range over `values` (all drawable): padded by 5 %, and for a
/// set without width, around it; (-1, 1) for none.
fn axis_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return (-1.0, 1.0);
    }
    let (width, size) = (hi - lo, lo.abs().max(hi.abs()));
    if width > size * 1e-9 && width > 1e-90 {
        let pad = width * 0.05;
        return (lo - pad, hi + pad);
    }
    if size < 1e-90 {
        return (-1.0, 1.0);
    }
    let mid = lo / 2.0 + hi / 2.0;
    (mid - size * 0.05, mid + size * 0.05)
}

/// A tick label formatter for an axis over `range` where plotters' own
/// (fixed notation, 5 decimals) would not do: huge or tiny numbers, or a
/// narrow range far from zero.
fn tick_format(range: (f64, f64)) -> Option<impl Fn(&f64) -> String> {
    let (size, width) = (range.0.abs().max(range.1.abs()), range.1 - range.0);
    if size < 1e6 && width >= 1e-3 {
        return None;
    }
    let digits = ((size / width).log10().ceil() + 1.0).clamp(1.0, 15.0) as usize;
    Some(move |v: &f64| scientific(*v, digits))
}

/// `v` as `1.25e-7`: `digits` decimals at most, no trailing zeros.
fn scientific(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let text = format!("{v:.digits$e}");
    match text.split_once('e') {
        Some((mantissa, exponent)) if mantissa.contains('.') => {
            let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{mantissa}e{exponent}")
        }
        _ => text,
    }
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
/// `path.partial` and renamed; `existing` says what may be replaced at
/// `path` ([`Existing::ReplaceFile`]: a regular file). A directory,
/// symbolic link, FIFO or device there is never replaced nor written
/// through.
pub fn render_svg(path: &Path, title: &str, panels: &[Panel], existing: Existing) -> Result<()> {
    crate::files::check_output(path, existing)?;
    let svg = draw_svg(title, panels).map_err(|source| Error::Io {
        action: "draw the plot",
        path: path.to_owned(),
        source,
    })?;
    let (mut file, partial) = create_partial(path, existing)?;
    let written = file.write_all(svg.as_bytes()).and_then(|()| file.flush());
    drop(file);
    if let Err(source) = written {
        let error = Error::Io {
            action: "write the plot",
            path: partial.path().to_owned(),
            source,
        };
        partial.remove();
        return Err(error);
    }
    partial.put_in_place(path, existing)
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
    let series: Vec<(String, Vec<(f64, f64)>)> = panel
        .series
        .iter()
        .map(|s| {
            let (points, omitted) = drawable_points(s);
            let label = match omitted {
                0 => s.label.clone(),
                n => format!("{} ({n} not drawn: NaN, inf or beyond ±1e300)", s.label),
            };
            (label, points)
        })
        .collect();
    let all = || series.iter().flat_map(|(_, points)| points.iter());
    let x = axis_range(all().map(|p| p.0));
    let y = axis_range(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(12)
        .x_label_area_size(32)
        .y_label_area_size(56)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(drawing)?;
    let (x_format, y_format) = (tick_format(x), tick_format(y));
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str());
    if let Some(format) = &x_format {
        mesh.x_label_formatter(format);
    }
    if let Some(format) = &y_format {
        mesh.y_label_formatter(format);
    }
    mesh.draw().map_err(drawing)?;
    for (i, (label, points)) in series.into_iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(points, colour.stroke_width(2)))
            .map_err(drawing)?
            .label(label)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn panel_of(points: Vec<(f64, f64)>) -> Panel {
        Panel {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                label: "s".into(),
                points,
                omitted: 0,
            }],
        }
    }

    /// Any number a trace may hold, the awkward ones often: NaN, the
    /// infinities, the extremes, subnormals, signed zeros, numbers too
    /// close for a tick step, any bit pattern.
    fn any_value() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![
            prop::sample::select(vec![
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::MAX,
                -f64::MAX,
                f64::MIN_POSITIVE,
                5e-324,
                0.0,
                -0.0,
                1e300,
                -1e300,
                1e15,
            ]),
            any::<u64>().prop_map(f64::from_bits),
            (0..7u8).prop_map(|k| 1e15 + f64::from(k) * 0.125),
            -1.0..=1.0,
        ]
    }

    #[test]
    fn axis_ranges_are_finite_and_wide_enough_for_any_values() {
        let cases: [&[f64]; 9] = [
            &[],
            &[0.0],
            &[3.0, 3.0],
            &[1e300, -1e300],
            &[1e-310, 2e-310],
            &[1e15, 1e15 + 0.125],
            &[-1e300, -1e300],
            &[0.25, 0.75],
            &[5e-324],
        ];
        for values in cases {
            let (lo, hi) = axis_range(values.iter().copied());
            assert!(lo.is_finite() && hi.is_finite() && lo < hi, "{values:?}");
            assert!((hi - lo).is_finite() && hi - lo > 1e-92, "{values:?}");
            assert!(values.iter().all(|&v| lo <= v && v <= hi), "{values:?}");
        }
        // An ordinary range: 5 % either side, as before.
        assert_eq!(axis_range([0.0, 1.0].into_iter()), (-0.05, 1.05));
    }

    #[test]
    fn values_that_cannot_be_drawn_are_left_out_and_counted() {
        // Before: these hung in plotters' tick computation.
        let points = vec![
            (0.0, 1.0),
            (0.1, f64::INFINITY),
            (0.2, f64::NAN),
            (0.3, f64::MAX),
            (f64::NAN, 0.5),
            (0.5, -2.0),
        ];
        let (drawn, omitted) = drawable_points(&panel_of(points.clone()).series[0]);
        assert_eq!(drawn, [(0.0, 1.0), (0.5, -2.0)]);
        assert_eq!(omitted, 4);
        let svg = draw_svg("t", &[panel_of(points)]).unwrap();
        assert!(svg.contains("s (4 not drawn: NaN, inf or beyond ±1e300)"));
        for values in [[f64::MAX, -f64::MAX], [1e300, -1e300], [f64::INFINITY; 2]] {
            let panel = panel_of(vec![(0.0, values[0]), (1.0, values[1])]);
            draw_svg("t", &[panel]).unwrap();
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]
        #[test]
        fn any_numbers_draw_without_hanging(
            points in proptest::collection::vec((any_value(), any_value()), 0..6)
        ) {
            let svg = draw_svg("t", &[panel_of(points)]).unwrap();
            proptest::prop_assert!(svg.starts_with("<svg"));
        }
    }

    #[test]
    fn decimation_keeps_every_point_of_a_short_series_and_the_peaks_of_a_long_one() {
        let short: Vec<(f64, f64)> = (0..4 * BUCKETS)
            .map(|i| (i as f64, (i as f64).sin()))
            .collect();
        let mut d = Decimated::default();
        for &(x, y) in &short {
            d.push(x, y);
        }
        assert_eq!(d.points(), short);

        let mut d = Decimated::default();
        let n = 1_000_003;
        for i in 0..n {
            let y = match i {
                123_457 => 50.0,
                777_777 => -40.0,
                _ => (i as f64 * 1e-3).sin(),
            };
            d.push(i as f64, if i == 5 { f64::NAN } else { y });
        }
        let points = d.points();
        assert!(d.buckets.aggs.len() <= 2 * BUCKETS);
        assert!(points.len() <= 8 * BUCKETS, "{}", points.len());
        assert!(points.contains(&(123_457.0, 50.0)) && points.contains(&(777_777.0, -40.0)));
        assert_eq!(points.first(), Some(&(0.0, 0.0)));
        assert_eq!(points.last().map(|p| p.0), Some((n - 1) as f64));
        assert!(points.windows(2).all(|w| w[0].0 < w[1].0), "in order");
        assert_eq!(d.omitted, 1);
    }
}
