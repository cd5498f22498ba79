//! CSV in and out: the actions file a replay reads and the trace it writes.
//!
//! Trace format: a header
//! `policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_qvel_<dof>..`
//! and one row per physics substep, recorded after the controllers wrote
//! `data.ctrl` and before `mj_step2` (the state they read, the controls they
//! sent; see [`SubstepRecord`]). The `cmd_qvel_<dof>` columns, one per
//! commanded dof in part order, hold the velocities the controllers asked
//! of those dofs ([`Controller::commanded_velocity`]); traces written before
//! they existed end at the `ctrl_` columns and still read. Floats are
//! written in Rust's shortest round-trip form, so the file holds the
//! numbers exactly.
//!
//! [`Controller::commanded_velocity`]: crate::controllers::Controller::commanded_velocity

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::control_loop::ControlLoop;
use crate::error::{Error, Result};
use crate::replay::{Replay, ReplayFailure, ReplaySummary, SubstepRecord};
use crate::sim::MjSim;

/// Reads an actions CSV: one row of `width` comma-separated numbers per
/// policy step. A first row whose first field is not a number is a header
/// and skipped; blank lines are skipped. A row of another width, a
/// non-number or a NaN/infinity is an error naming line and column.
pub fn read_actions(path: &Path, width: usize) -> Result<Vec<Vec<f64>>> {
    let (text, bad) = read_input(path, "read the actions")?;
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

/// Reads an input CSV whole (`action` names it in an I/O error); returns
/// its text and a maker of errors that point into it (line, column,
/// reason).
fn read_input(
    path: &Path,
    action: &'static str,
) -> Result<(String, impl Fn(usize, usize, String) -> Error)> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        action,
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

/// The trace header for a model with these sizes and commanded dofs.
pub fn trace_header(nq: usize, nv: usize, nu: usize, cmd_dofs: &[usize]) -> String {
    let mut h = String::from("policy_step,substep,time");
    for (name, n) in [("qpos", nq), ("qvel", nv), ("ctrl", nu)] {
        for i in 0..n {
            h.push_str(&format!(",{name}_{i}"));
        }
    }
    for dof in cmd_dofs {
        h.push_str(&format!(",cmd_qvel_{dof}"));
    }
    h
}

/// Writes a trace to `T.csv.partial` and renames it to `T.csv` when
/// [`finish`](Self::finish)ed; an abandoned trace keeps its rows in the
/// `.partial` file, flushed, ending at a row boundary.
///
/// Each row is formatted into a reused buffer and written whole, so
/// recording does not allocate. robosuite's nearest counterpart is
/// `DataCollectionWrapper`, which saves the flattened state and the action
/// once per policy step; a trace has every physics substep, with the
/// controls and commanded velocities.
#[derive(Debug)]
pub struct TraceWriter {
    out: BufWriter<File>,
    /// The row being formatted.
    row: Vec<u8>,
    path: PathBuf,
    partial: PathBuf,
    /// (nq, nv, nu) of the model.
    shape: (usize, usize, usize),
    cmd_dofs: Vec<usize>,
    rows: usize,
    /// Bytes of whole rows (and the header) handed to `out`.
    complete: u64,
    /// A write failed: no more rows.
    failed: bool,
}

impl TraceWriter {
    /// Starts a trace for `sim`'s model at `path` (written as
    /// `path.partial` until finished), with a `cmd_qvel_<dof>` column for
    /// each of `cmd_dofs` ([`Replay::cmd_dofs`]).
    pub fn create(path: &Path, sim: &MjSim, cmd_dofs: &[usize]) -> Result<Self> {
        let partial = partial_path(path);
        let file = File::create(&partial).map_err(|source| Error::Io {
            action: "create the trace",
            path: partial.clone(),
            source,
        })?;
        let shape = (sim.nq(), sim.nv(), sim.nu());
        let mut writer = TraceWriter {
            out: BufWriter::new(file),
            row: Vec::with_capacity(32 * (3 + shape.0 + shape.1 + shape.2 + cmd_dofs.len())),
            path: path.to_owned(),
            partial,
            shape,
            cmd_dofs: cmd_dofs.to_vec(),
            rows: 0,
            complete: 0,
            failed: false,
        };
        let header = trace_header(shape.0, shape.1, shape.2, cmd_dofs);
        writer.row.extend_from_slice(header.as_bytes());
        writer.row.push(b'\n');
        writer.write_row()?;
        Ok(writer)
    }

    /// Appends the row of one substep.
    ///
    /// Errors: a write error (the trace then takes no more rows), a record
    /// of another model or other commanded dofs than the trace's header.
    pub fn record(&mut self, r: &SubstepRecord) -> Result<()> {
        let shape = (r.qpos.len(), r.qvel.len(), r.ctrl.len());
        if shape != self.shape || r.cmd_dofs != self.cmd_dofs.as_slice() {
            return Err(self.mismatch(r));
        }
        self.row.clear();
        // Writing into a Vec cannot fail.
        let _ = write!(self.row, "{},{},{}", r.policy_step, r.substep, r.time);
        for v in r.qpos.iter().chain(r.qvel).chain(r.ctrl).chain(r.cmd_qvel) {
            let _ = write!(self.row, ",{v}");
        }
        self.row.push(b'\n');
        self.write_row()?;
        self.rows += 1;
        Ok(())
    }

    /// Hands `self.row` to the file, whole or (on error) not counted.
    fn write_row(&mut self) -> Result<()> {
        if self.failed {
            return Err(self.io_error(std::io::Error::other(
                "an earlier write to the trace failed",
            )));
        }
        match self.out.write_all(&self.row) {
            Ok(()) => {
                self.complete += self.row.len() as u64;
                Ok(())
            }
            Err(e) => {
                self.failed = true;
                Err(self.io_error(e))
            }
        }
    }

    fn io_error(&self, source: std::io::Error) -> Error {
        Error::Io {
            action: "write the trace",
            path: self.partial.clone(),
            source,
        }
    }

    #[cold]
    fn mismatch(&self, r: &SubstepRecord) -> Error {
        Error::Incompatible {
            element: format!("the trace {}", self.partial.display()),
            reason: format!(
                "its header has nq, nv, nu = {:?} and commanded dofs {:?}, but the record has {:?} and {:?}",
                self.shape,
                self.cmd_dofs,
                (r.qpos.len(), r.qvel.len(), r.ctrl.len()),
                r.cmd_dofs
            ),
        }
    }

    /// Rows written so far (not counting the header).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flushes and renames the trace to its final name. On error the rows
    /// so far stay in the `.partial` file, as after
    /// [`abandon`](Self::abandon).
    pub fn finish(mut self) -> Result<PathBuf> {
        if let Err(e) = self.out.flush() {
            let error = self.io_error(e);
            self.abandon();
            return Err(error);
        }
        std::fs::rename(&self.partial, &self.path).map_err(|source| Error::Io {
            action: "rename the finished trace to",
            path: self.path.clone(),
            source,
        })?;
        Ok(self.path)
    }

    /// Flushes what was written and leaves it in the `.partial` file, cut
    /// back to the last whole row if a write failed in the middle of one.
    /// Returns the `.partial` file's path.
    pub fn abandon(mut self) -> PathBuf {
        let flushed = self.out.flush();
        // Drop what could not be written rather than flush it again later.
        let (file, _unwritten) = self.out.into_parts();
        if self.failed || flushed.is_err() {
            let _ = cut_to_row_boundary(&file, &self.partial, self.complete);
        }
        self.partial
    }
}

/// Truncates a trace that a failed write may have left ending inside a row
/// (the file then holds a prefix of what was written, at most `complete`
/// bytes) after its last newline.
fn cut_to_row_boundary(file: &File, path: &Path, complete: u64) -> std::io::Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    let mut end = file.metadata()?.len().min(complete);
    let mut reader = File::open(path)?;
    let mut buf = [0u8; 4096];
    while end > 0 {
        let start = end.saturating_sub(buf.len() as u64);
        let chunk = &mut buf[..(end - start) as usize];
        reader.seek(SeekFrom::Start(start))?;
        reader.read_exact(chunk)?;
        if let Some(i) = chunk.iter().rposition(|&b| b == b'\n') {
            return file.set_len(start + i as u64 + 1);
        }
        end = start;
    }
    file.set_len(0)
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
    /// The commanded velocities, one per entry of [`Trace::cmd_dofs`]
    /// (empty for a trace without them).
    pub cmd_qvel: Vec<f64>,
}

/// A trace read back from its CSV file.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The file it was read from.
    pub path: PathBuf,
    /// Number of qpos columns.
    pub nq: usize,
    /// Number of qvel columns.
    pub nv: usize,
    /// Number of ctrl columns.
    pub nu: usize,
    /// The dof of each `cmd_qvel_<dof>` column, in file order.
    pub cmd_dofs: Vec<usize>,
    /// The rows, in file order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// Reads a trace written by [`TraceWriter`]: the header must be the
    /// trace format's, with or without `cmd_qvel_<dof>` columns.
    pub fn read(path: &Path) -> Result<Trace> {
        let (text, bad) = read_input(path, "read the trace")?;
        let mut lines = text.lines();
        let header = lines
            .next()
            .ok_or_else(|| bad(1, 1, "the file is empty".into()))?;
        let columns: Vec<&str> = header.split(',').collect();
        let count = |prefix: &str| columns.iter().filter(|c| c.starts_with(prefix)).count();
        let (nq, nv, nu) = (count("qpos_"), count("qvel_"), count("ctrl_"));
        let mut cmd_dofs = Vec::new();
        for (c, column) in columns.iter().enumerate() {
            let Some(dof) = column.strip_prefix("cmd_qvel_") else {
                continue;
            };
            match dof.parse::<usize>() {
                Ok(dof) if dof < nv && !cmd_dofs.contains(&dof) => cmd_dofs.push(dof),
                _ => {
                    let reason = format!("{column:?} is not a dof below nv = {nv}, or repeats one");
                    return Err(bad(1, c + 1, reason));
                }
            }
        }
        if header != trace_header(nq, nv, nu, &cmd_dofs) {
            return Err(bad(
                1,
                1,
                "not a trace header (policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_qvel_<dof>..)"
                    .into(),
            ));
        }
        let width = columns.len();
        let mut rows = Vec::new();
        let mut v = Vec::with_capacity(width);
        for (i, line) in lines.enumerate() {
            let line_no = i + 2;
            v.clear();
            for (c, f) in line.split(',').enumerate() {
                v.push(
                    f.parse::<f64>()
                        .map_err(|_| bad(line_no, c + 1, format!("{f:?} is not a number")))?,
                );
            }
            if v.len() != width {
                return Err(bad(
                    line_no,
                    1,
                    format!("expected {width} columns, got {}", v.len()),
                ));
            }
            let (q, d, u) = (3 + nq, 3 + nq + nv, 3 + nq + nv + nu);
            rows.push(TraceRow {
                policy_step: v[0] as usize,
                substep: v[1] as usize,
                time: v[2],
                qpos: v[3..q].to_vec(),
                qvel: v[q..d].to_vec(),
                ctrl: v[d..u].to_vec(),
                cmd_qvel: v[u..].to_vec(),
            });
        }
        Ok(Trace {
            path: path.to_owned(),
            nq,
            nv,
            nu,
            cmd_dofs,
            rows,
        })
    }

    /// The index into [`TraceRow::cmd_qvel`] of the commanded velocity of
    /// `dof`, if the trace has one.
    pub fn cmd_column(&self, dof: usize) -> Option<usize> {
        self.cmd_dofs.iter().position(|&d| d == dof)
    }
}

/// The trace of a run that finished: where it is and what ran.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedRun {
    /// The finished trace.
    pub path: PathBuf,
    /// What ran.
    pub summary: ReplaySummary,
}

/// How a traced run failed.
#[derive(Debug, thiserror::Error)]
pub enum TraceRunError {
    /// The trace could not be started or finished (nothing ran, or
    /// everything did); the cause is the error's own.
    #[error(transparent)]
    Trace(Error),
    /// A policy step failed; the rows before it are kept.
    #[error(
        "replay failed at policy step {policy_step} (time {time:.4} s); the rows so far are in {}",
        partial.display()
    )]
    Replay {
        /// The policy step that failed (see [`ReplayFailure`]).
        policy_step: usize,
        /// Simulation time at its start.
        time: f64,
        /// The `.partial` file holding the rows written before the failure.
        partial: PathBuf,
        /// What went wrong.
        #[source]
        error: Error,
    },
}

impl TraceRunError {
    /// The underlying error, wherever the run failed.
    pub fn error(&self) -> &Error {
        match self {
            TraceRunError::Trace(error) | TraceRunError::Replay { error, .. } => error,
        }
    }
}

/// Replays one policy step per action row through `control`, tracing every
/// substep into `trace_path` (see the module docs and [`Replay`]). On
/// success the trace is renamed into place; on failure the rows so far stay
/// in `trace_path.partial`.
pub fn run_traced<A: AsRef<[f64]>>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoIterator<Item = A>,
    trace_path: &Path,
) -> std::result::Result<TracedRun, TraceRunError> {
    let mut replay = Replay::new(sim, control).map_err(TraceRunError::Trace)?;
    let mut writer =
        TraceWriter::create(trace_path, sim, replay.cmd_dofs()).map_err(TraceRunError::Trace)?;
    match replay.run(sim, actions, |r| writer.record(r)) {
        Ok(summary) => Ok(TracedRun {
            path: writer.finish().map_err(TraceRunError::Trace)?,
            summary,
        }),
        Err(ReplayFailure {
            policy_step,
            time,
            error,
        }) => Err(TraceRunError::Replay {
            policy_step,
            time,
            partial: writer.abandon(),
            error,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ControllerConfig;

    const ASSETS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("mjcontrol-trace-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn commanded_columns_follow_the_old_header() {
        assert_eq!(
            trace_header(1, 2, 1, &[1, 0]),
            "policy_step,substep,time,qpos_0,qvel_0,qvel_1,ctrl_0,cmd_qvel_1,cmd_qvel_0"
        );
        assert!(trace_header(7, 7, 7, &[3]).starts_with(&trace_header(7, 7, 7, &[])));
    }

    #[test]
    fn a_trace_reads_back_exactly_what_was_recorded() {
        let dir = scratch("roundtrip");
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
        let mut control = config.build_loop(&sim, None).unwrap();
        let path = dir.join("t.csv");
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        let mut writer = TraceWriter::create(&path, &sim, replay.cmd_dofs()).unwrap();
        let mut recorded = Vec::new();
        let actions = [[0.3, -0.1, 0.0, 0.2, 0.0, 0.0, 0.1]; 2];
        replay
            .run(&mut sim, actions, |r| {
                recorded.push((r.qvel.to_vec(), r.cmd_qvel.to_vec()));
                writer.record(r)
            })
            .unwrap();
        assert_eq!(writer.rows(), recorded.len());
        assert_eq!(writer.finish().unwrap(), path);
        assert!(!partial_path(&path).exists());
        let trace = Trace::read(&path).unwrap();
        assert_eq!(trace.cmd_dofs, (0..7).collect::<Vec<_>>());
        assert_eq!(trace.cmd_column(4), Some(4));
        for (row, (qvel, cmd)) in trace.rows.iter().zip(&recorded) {
            assert_eq!((&row.qvel, &row.cmd_qvel), (qvel, cmd));
        }
    }

    #[test]
    fn bad_commanded_columns_are_refused() {
        let dir = scratch("bad-columns");
        for (name, header) in [
            (
                "beyond",
                "policy_step,substep,time,qpos_0,qvel_0,ctrl_0,cmd_qvel_1",
            ),
            (
                "twice",
                "policy_step,substep,time,qpos_0,qvel_0,ctrl_0,cmd_qvel_0,cmd_qvel_0",
            ),
            (
                "before",
                "policy_step,substep,time,qpos_0,qvel_0,cmd_qvel_0,ctrl_0",
            ),
        ] {
            let path = dir.join(format!("{name}.csv"));
            std::fs::write(&path, format!("{header}\n")).unwrap();
            let error = Trace::read(&path).unwrap_err();
            assert!(
                matches!(error, Error::BadInput { line: 1, .. }),
                "{name}: {error}"
            );
        }
    }
}
