//! CSV in and out: the actions file `replay` reads and the trace it writes.
//!
//! Trace format: a header `policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..`
//! and one row per physics substep, recorded after the controllers wrote
//! `data.ctrl` and before `mj_step2` (the state they read, the controls they
//! sent). Floats are written in Rust's shortest round-trip form, so the file
//! holds the numbers exactly.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::control_loop::Substep;
use crate::error::{Error, Result};
use crate::sim::MjSim;

/// Reads an actions CSV: one row of `width` comma-separated numbers per
/// policy step. A first row whose first field is not a number is a header
/// and skipped; blank lines are skipped. A row of another width, a
/// non-number or a NaN/infinity is an error naming line and column.
pub fn read_actions(path: &Path, width: usize) -> Result<Vec<Vec<f64>>> {
    let (text, bad) = read_input(path, "actions")?;
    let mut rows = Vec::new();
    let mut first = true;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let is_header = first && fields[0].parse::<f64>().is_err();
        first = false;
        if is_header {
            continue;
        }
        if fields.len() != width {
            return Err(bad(
                line_no,
                fields.len().min(width) + 1,
                format!(
                    "expected {width} values per row (the parts' action dims), got {}",
                    fields.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(width);
        for (c, field) in fields.iter().enumerate() {
            let v: f64 = field
                .parse()
                .map_err(|_| bad(line_no, c + 1, format!("{field:?} is not a number")))?;
            if !v.is_finite() {
                return Err(bad(
                    line_no,
                    c + 1,
                    format!("{field} is not a finite number"),
                ));
            }
            row.push(v);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Reads an input CSV whole; returns its text and a maker of errors that
/// point into it (line, column, reason).
fn read_input(path: &Path, what: &str) -> Result<(String, impl Fn(usize, usize, String) -> Error)> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        action: if what == "trace" { "read the trace" } else { "read the actions" },
        path: path.to_owned(),
        source,
    })?;
    let bad = move |line, column, reason| Error::BadInput {
        path: shown.clone(),
        line,
        column,
        reason,
    };
    Ok((text, bad))
}

/// The trace header for a model with these sizes.
pub fn trace_header(nq: usize, nv: usize, nu: usize) -> String {
    let mut h = String::from("policy_step,substep,time");
    for (name, n) in [("qpos", nq), ("qvel", nv), ("ctrl", nu)] {
        for i in 0..n {
            h.push_str(&format!(",{name}_{i}"));
        }
    }
    h
}

/// Writes a trace to `T.csv.partial` and renames it to `T.csv` when
/// [`finish`](Self::finish)ed; an abandoned trace keeps its rows in the
/// `.partial` file.
pub struct TraceWriter {
    out: BufWriter<File>,
    path: PathBuf,
    partial: PathBuf,
    rows: usize,
    error: Option<std::io::Error>,
}

impl TraceWriter {
    /// Starts a trace for `sim`'s model at `path` (written as
    /// `path.partial` until finished).
    pub fn create(path: &Path, sim: &MjSim) -> Result<Self> {
        let partial = partial_path(path);
        let file = File::create(&partial).map_err(|source| Error::Io {
            action: "create the trace",
            path: partial.clone(),
            source,
        })?;
        let mut writer = TraceWriter {
            out: BufWriter::new(file),
            path: path.to_owned(),
            partial,
            rows: 0,
            error: None,
        };
        let header = trace_header(sim.nq(), sim.nv(), sim.nu());
        if let Err(e) = writeln!(writer.out, "{header}") {
            writer.error = Some(e);
        }
        Ok(writer)
    }

    /// Appends one row (no allocation: formats straight into the buffer).
    /// A write error is kept and reported by [`finish`](Self::finish).
    pub fn record(&mut self, at: Substep, sim: &MjSim) {
        if self.error.is_some() {
            return;
        }
        let result = (|| {
            write!(self.out, "{},{},{}", at.policy_step, at.substep, sim.time())?;
            for v in sim.qpos().iter().chain(sim.qvel()).chain(sim.ctrl()) {
                write!(self.out, ",{v}")?;
            }
            writeln!(self.out)
        })();
        match result {
            Ok(()) => self.rows += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flushes and renames the trace to its final name.
    pub fn finish(mut self) -> Result<PathBuf> {
        let io = |source: std::io::Error, path: &Path| Error::Io {
            action: "write the trace",
            path: path.to_owned(),
            source,
        };
        if let Some(e) = self.error.take() {
            return Err(io(e, &self.partial));
        }
        self.out.flush().map_err(|e| io(e, &self.partial))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| io(e, &self.path))?;
        Ok(self.path)
    }

    /// Flushes what was written and leaves it in the `.partial` file.
    pub fn abandon(mut self) -> PathBuf {
        let _ = self.out.flush();
        self.partial
    }
}

/// `T.csv` -> `T.csv.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// One row of a trace file.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceRow {
    /// Policy step index.
    pub policy_step: usize,
    /// Substep index within the policy step.
    pub substep: usize,
    /// Simulation time.
    pub time: f64,
    /// `qpos` (length `nq`).
    pub qpos: Vec<f64>,
    /// `qvel` (length `nv`).
    pub qvel: Vec<f64>,
    /// `ctrl` (length `nu`).
    pub ctrl: Vec<f64>,
}

/// A trace read back from its CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Number of qpos columns.
    pub nq: usize,
    /// Number of qvel columns.
    pub nv: usize,
    /// Number of ctrl columns.
    pub nu: usize,
    /// The rows, in file order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// Reads a trace written by [`TraceWriter`]; the header must be exactly
    /// the trace format's.
    pub fn read(path: &Path) -> Result<Trace> {
        let (text, bad) = read_input(path, "trace")?;
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| bad(1, 1, "the file is empty".into()))?;
        let count = |prefix: &str| header.split(',').filter(|c| c.starts_with(prefix)).count();
        let (nq, nv, nu) = (count("qpos_"), count("qvel_"), count("ctrl_"));
        if header != trace_header(nq, nv, nu) {
            return Err(bad(
                1,
                1,
                "not a trace header (policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..)".into(),
            ));
        }
        let width = 3 + nq + nv + nu;
        let mut rows = Vec::new();
        for (i, line) in lines.enumerate() {
            let line_no = i + 2;
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != width {
                return Err(bad(
                    line_no,
                    1,
                    format!("expected {width} columns, got {}", fields.len()),
                ));
            }
            let mut v = Vec::with_capacity(width);
            for (c, f) in fields.iter().enumerate() {
                v.push(
                    f.parse::<f64>()
                        .map_err(|_| bad(line_no, c + 1, format!("{f:?} is not a number")))?,
                );
            }
            rows.push(TraceRow {
                policy_step: v[0] as usize,
                substep: v[1] as usize,
                time: v[2],
                qpos: v[3..3 + nq].to_vec(),
                qvel: v[3 + nq..3 + nq + nv].to_vec(),
                ctrl: v[3 + nq + nv..].to_vec(),
            });
        }
        Ok(Trace { nq, nv, nu, rows })
    }
}

/// How a traced run ended badly: the error, where, and the rows kept.
#[derive(Debug)]
pub struct RunFailure {
    /// What went wrong.
    pub error: Error,
    /// The policy step (0-based) that failed.
    pub policy_step: usize,
    /// Simulation time when it failed.
    pub time: f64,
    /// The `.partial` file holding the rows written before the failure.
    pub partial: PathBuf,
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "policy step {} (time {}): {}; the rows so far are in {}",
            self.policy_step,
            self.time,
            self.error,
            self.partial.display()
        )
    }
}

impl std::error::Error for RunFailure {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.error)
    }
}

/// Runs one policy step per action row through `control`, tracing every
/// substep into `trace_path` (see the module docs). On success the trace is
/// renamed into place and its path returned; on failure the rows so far
/// stay in `trace_path.partial`.
pub fn run_traced(
    sim: &mut MjSim,
    control: &mut crate::ControlLoop,
    actions: &[Vec<f64>],
    trace_path: &Path,
) -> std::result::Result<PathBuf, Box<RunFailure>> {
    let fail = |error: Error, policy_step: usize, time: f64, partial: PathBuf| {
        Box::new(RunFailure {
            error,
            policy_step,
            time,
            partial,
        })
    };
    let mut writer = TraceWriter::create(trace_path, sim)
        .map_err(|e| fail(e, 0, sim.time(), partial_path(trace_path)))?;
    for (k, action) in actions.iter().enumerate() {
        let time = sim.time();
        if let Err(e) = control.policy_step_observed(sim, action, |at, sim| writer.record(at, sim))
        {
            return Err(fail(e, k, time, writer.abandon()));
        }
    }
    let time = sim.time();
    writer
        .finish()
        .map_err(|e| fail(e, actions.len(), time, partial_path(trace_path)))
}
