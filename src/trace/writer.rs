//! The trace writer.

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use super::trace_header;
use crate::error::{Error, Result, TraceProblem};
use crate::files::{create_partial, Existing, Partial};
use crate::replay::{SubstepRecord, TargetColumn};
use crate::sim::MjSim;
use crate::sink::PartialOutput;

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
    partial: Partial,
    existing: Existing,
    /// (nq, nv, nu) of the model.
    shape: (usize, usize, usize),
    cmd_columns: Vec<TargetColumn>,
    rows: usize,
    /// Bytes of whole rows (and the header) handed to `out`.
    complete: u64,
    /// A write failed: no more rows.
    failed: bool,
}

impl TraceWriter {
    /// Starts a trace for `sim`'s model at `path` (written as
    /// `path.partial` until finished), with a target column for each of
    /// `cmd_columns` ([`Replay::cmd_columns`]); `existing` says what may be
    /// replaced at `path` when the trace is finished
    /// ([`Existing::ReplaceFile`]: a regular file).
    ///
    /// Errors: what [`check_output`] refuses, and the `.partial` file's
    /// I/O errors.
    ///
    /// [`Replay::cmd_columns`]: crate::replay::Replay::cmd_columns
    /// [`check_output`]: crate::files::check_output
    pub fn create(
        path: &Path,
        sim: &MjSim,
        cmd_columns: &[TargetColumn],
        existing: Existing,
    ) -> Result<Self> {
        let (file, partial) = create_partial(path, existing)?;
        let shape = (sim.model().nq(), sim.model().nv(), sim.model().nu());
        let mut writer = TraceWriter {
            out: BufWriter::new(file),
            row: Vec::with_capacity(32 * (3 + shape.0 + shape.1 + shape.2 + cmd_columns.len())),
            path: path.to_owned(),
            partial,
            existing,
            shape,
            cmd_columns: cmd_columns.to_vec(),
            rows: 0,
            complete: 0,
            failed: false,
        };
        let header = trace_header(shape.0, shape.1, shape.2, cmd_columns);
        writer.row.extend_from_slice(header.as_bytes());
        writer.row.push(b'\n');
        if let Err(e) = writer.write_row() {
            // Nothing ran: leave nothing behind.
            let _ = std::fs::remove_file(writer.partial.path());
            return Err(e);
        }
        Ok(writer)
    }

    /// Appends the row of one substep.
    ///
    /// Errors: a write error (the trace then takes no more rows), a record
    /// of another model or other commanded dofs than the trace's header.
    pub fn record(&mut self, r: &SubstepRecord) -> Result<()> {
        let shape = (r.qpos.len(), r.qvel.len(), r.ctrl.len());
        if shape != self.shape || r.cmd_columns != self.cmd_columns.as_slice() {
            return Err(self.mismatch(r));
        }
        self.row.clear();
        // Writing into a Vec cannot fail.
        let _ = write!(self.row, "{},{},{}", r.policy_step, r.substep, r.time);
        for v in r.qpos.iter().chain(r.qvel).chain(r.ctrl).chain(r.cmd) {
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
            path: self.partial.path().to_owned(),
            source,
        }
    }

    #[cold]
    fn mismatch(&self, r: &SubstepRecord) -> Error {
        let names = |columns: &[TargetColumn]| columns.iter().map(|c| c.name.clone()).collect();
        Error::BadTrace {
            path: self.partial.path().display().to_string(),
            problem: Box::new(TraceProblem::RecordShape {
                header: self.shape,
                header_columns: names(&self.cmd_columns),
                record: (r.qpos.len(), r.qvel.len(), r.ctrl.len()),
                record_columns: names(r.cmd_columns),
            }),
        }
    }

    /// Rows written so far (not counting the header).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flushes and renames the trace to its final name. On error the rows
    /// so far stay in the `.partial` file, as after
    /// [`abandon`](Self::abandon).
    pub fn finish(self) -> Result<PathBuf> {
        self.finish_or_keep().map_err(|(error, _)| error)
    }

    /// [`finish`](Self::finish), saying on error what was kept.
    pub(crate) fn finish_or_keep(mut self) -> std::result::Result<PathBuf, (Error, PartialOutput)> {
        if let Err(e) = self.out.flush() {
            self.failed = true;
            let error = self.io_error(e);
            return Err((error, self.abandon()));
        }
        match self.partial.put_in_place(&self.path, self.existing) {
            Ok(()) => Ok(self.path),
            Err(error) => Err((error, self.abandon())),
        }
    }

    /// Flushes what was written and leaves it in the `.partial` file, cut
    /// back to the last whole row if a write failed in the middle of one.
    /// Returns what is kept.
    pub fn abandon(mut self) -> PartialOutput {
        let flushed = self.out.flush();
        // Drop what could not be written rather than flush it again later.
        let (file, _unwritten) = self.out.into_parts();
        let mut rows = self.rows;
        if self.failed || flushed.is_err() {
            let _ = cut_to_row_boundary(&file, self.partial.path(), self.complete);
            rows = count_lines(self.partial.path()).map_or(0, |n| n.saturating_sub(1));
        }
        let path = self.partial.path().to_owned();
        let exists = std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_file());
        PartialOutput {
            path,
            rows: if exists { rows } else { 0 },
            exists,
        }
    }
}

/// Each substep is a row ([`TraceWriter::record`]).
impl crate::sink::Sink for TraceWriter {
    fn substep(&mut self, record: &SubstepRecord<'_>) -> Result<()> {
        self.record(record)
    }
}

/// Truncates a trace that a failed write may have left ending inside a row
/// (the file then holds a prefix of what was written, at most `complete`
/// bytes) after its last newline.
fn cut_to_row_boundary(file: &File, path: &Path, complete: u64) -> std::io::Result<()> {
    use std::io::{Seek, SeekFrom};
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

/// The number of `\n` in a file.
fn count_lines(path: &Path) -> std::io::Result<usize> {
    let mut reader = File::open(path)?;
    let mut buf = vec![0u8; 1 << 16];
    let mut lines = 0;
    loop {
        match reader.read(&mut buf)? {
            0 => return Ok(lines),
            n => lines += buf[..n].iter().filter(|&&b| b == b'\n').count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::files::partial_path;
    use crate::replay::Replay;
    use crate::testing::{arm, scratch};

    #[test]
    fn what_a_partial_trace_holds_is_said_truly() {
        let shown = |exists, rows| {
            PartialOutput {
                path: "t.csv.partial".into(),
                rows,
                exists,
            }
            .to_string()
        };
        assert_eq!(shown(true, 2), "the 2 rows so far are in t.csv.partial");
        assert_eq!(shown(true, 0), "t.csv.partial holds no rows");
        assert_eq!(shown(false, 0), "no rows were kept (t.csv.partial is gone)");
        // A .partial removed during the run is not claimed to hold rows.
        let dir = scratch("gone");
        let (sim, mut control) = arm();
        let path = dir.join("t.csv");
        let replay = Replay::new(&sim, &mut control).unwrap();
        let writer =
            TraceWriter::create(&path, &sim, replay.cmd_columns(), Existing::ReplaceFile).unwrap();
        std::fs::remove_file(partial_path(&path)).unwrap();
        let kept = writer.abandon();
        assert!(!kept.exists && kept.rows == 0, "{kept:?}");
    }
}
