//! The trace reader: a whole trace ([`Trace`]) or one row at a time
//! ([`TraceReader`]).

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use super::trace_header;
use crate::error::Result;
use crate::files::{bad_input, open_input, Line, Lines};

/// One row of a trace file.
#[derive(Debug, Clone, Default, PartialEq)]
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
    /// The targets, one per entry of [`Trace::cmd_columns`] (empty for a
    /// trace without them).
    pub cmd: Vec<f64>,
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
    /// The target columns' names (`cmd_qvel_3`, `cmd_right_eef_x`, ...),
    /// in file order.
    pub cmd_columns: Vec<String>,
    /// The rows, in file order.
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// Reads a whole trace written by [`TraceWriter`] (see
    /// [`TraceReader`], which reads one row at a time).
    ///
    /// [`TraceWriter`]: crate::trace::TraceWriter
    pub fn read(path: &Path) -> Result<Trace> {
        let mut reader = TraceReader::open(path)?;
        let mut rows = Vec::new();
        let mut row = TraceRow::default();
        while reader.read_row(&mut row)? {
            rows.push(row.clone());
        }
        Ok(Trace {
            path: path.to_owned(),
            nq: reader.nq,
            nv: reader.nv,
            nu: reader.nu,
            cmd_columns: reader.cmd_columns,
            rows,
        })
    }

    /// The index into [`TraceRow::cmd`] of the commanded velocity of
    /// `dof` (column `cmd_qvel_<dof>`), if the trace has one.
    pub fn cmd_column(&self, dof: usize) -> Option<usize> {
        qvel_column(&self.cmd_columns, dof)
    }

    /// The dofs whose velocities the trace has commanded (`cmd_qvel_<dof>`
    /// columns), in file order.
    pub fn cmd_dofs(&self) -> Vec<usize> {
        qvel_dofs(&self.cmd_columns)
    }
}

/// The dof of a `cmd_qvel_<dof>` column.
fn qvel_dof(column: &str) -> Option<usize> {
    column.strip_prefix("cmd_qvel_")?.parse().ok()
}

fn qvel_column(columns: &[String], dof: usize) -> Option<usize> {
    columns.iter().position(|c| qvel_dof(c) == Some(dof))
}

fn qvel_dofs(columns: &[String]) -> Vec<usize> {
    columns.iter().filter_map(|c| qvel_dof(c)).collect()
}

/// Whether `column` is a target column name: `cmd_` and lower-case
/// letters, digits and underscores.
fn is_target_column(column: &str) -> bool {
    column.strip_prefix("cmd_").is_some_and(|rest| {
        !rest.is_empty()
            && rest
                .bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
    })
}

/// Reads a trace one row at a time, in constant memory.
///
/// The header must be the trace format's (see the module docs), with or
/// without `cmd_qvel_<dof>` columns; every row has its width, whole
/// numbers in `policy_step` and `substep` and numbers (NaN and infinities
/// included) elsewhere; blank lines are skipped. A last row cut short (a
/// trace whose writer was killed) is an error that says so.
///
/// ```no_run
/// # use mjcontrol::trace::{TraceReader, TraceRow};
/// let mut reader = TraceReader::open("trace.csv".as_ref())?;
/// let (mut row, mut peak) = (TraceRow::default(), 0.0_f64);
/// while reader.read_row(&mut row)? {
///     peak = peak.max(row.qvel[0].abs());
/// }
/// # Ok::<(), mjcontrol::Error>(())
/// ```
pub struct TraceReader<R = BufReader<File>> {
    lines: Lines<R>,
    nq: usize,
    nv: usize,
    nu: usize,
    cmd_columns: Vec<String>,
    width: usize,
    rows: usize,
    values: Vec<f64>,
    /// An error ended the reading (the iterator then yields nothing more).
    failed: bool,
}

impl<R> std::fmt::Debug for TraceReader<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceReader")
            .field("origin", &self.lines.origin)
            .field("nq", &self.nq)
            .field("nv", &self.nv)
            .field("nu", &self.nu)
            .field("cmd_columns", &self.cmd_columns)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl TraceReader {
    /// Opens a trace file and reads its header.
    pub fn open(path: &Path) -> Result<Self> {
        let reader = open_input(path, "read the trace")?;
        Self::from_reader(reader, &path.display().to_string())
    }
}

impl<R: BufRead> TraceReader<R> {
    /// Reads a trace's header from `reader`; `origin` names it in errors.
    pub fn from_reader(reader: R, origin: &str) -> Result<Self> {
        let mut lines = Lines::new(reader, origin.to_owned());
        // The header is the first line that is not blank.
        let header = loop {
            match lines.next_line("read the trace")? {
                None => return Err(bad_input(origin, 1, 1, "the file is empty".into())),
                Some(Line { text, .. }) if text.trim().is_empty() => continue,
                Some(Line { text, .. }) => break text.to_owned(),
            }
        };
        let header = header.as_str();
        let columns: Vec<&str> = header.split(',').collect();
        let count = |prefix: &str| columns.iter().filter(|c| c.starts_with(prefix)).count();
        let (nq, nv, nu) = (count("qpos_"), count("qvel_"), count("ctrl_"));
        let first_cmd = (3 + nq + nv + nu).min(columns.len());
        // A renamed or misplaced column is named where it is, before the
        // target columns are read.
        let expected = trace_header(nq, nv, nu, &[] as &[&str]);
        for (c, (want, got)) in expected.split(',').zip(&columns).enumerate() {
            if want != *got {
                let reason = format!(
                    "{got:?} where a trace has {want:?} (policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_..)"
                );
                return Err(bad_input(origin, 1, c + 1, reason));
            }
        }
        let mut cmd_columns: Vec<String> = Vec::new();
        for (c, column) in columns.iter().enumerate().skip(first_cmd) {
            let bad_dof = column
                .strip_prefix("cmd_qvel_")
                .is_some_and(|dof| !dof.parse::<usize>().is_ok_and(|dof| dof < nv));
            if !is_target_column(column) || bad_dof || cmd_columns.iter().any(|k| k == column) {
                let reason = format!(
                    "{column:?} is not a target column (cmd_qvel_<dof> with a dof below nv = \
                     {nv}, cmd_qpos_<dof>, cmd_qfrc_<dof>, cmd_<part>_eef_<field>), or repeats one"
                );
                return Err(bad_input(origin, 1, c + 1, reason));
            }
            cmd_columns.push((*column).to_owned());
        }
        let width = columns.len();
        if header != trace_header(nq, nv, nu, &cmd_columns) {
            return Err(bad_input(
                origin,
                1,
                1,
                "not a trace header (policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_..)"
                    .into(),
            ));
        }
        Ok(TraceReader {
            lines,
            nq,
            nv,
            nu,
            cmd_columns,
            width,
            rows: 0,
            values: Vec::with_capacity(width),
            failed: false,
        })
    }

    /// Number of qpos columns.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of qvel columns.
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of ctrl columns.
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// The target columns' names, in file order.
    pub fn cmd_columns(&self) -> &[String] {
        &self.cmd_columns
    }

    /// The index into [`TraceRow::cmd`] of the commanded velocity of
    /// `dof`, if the trace has one.
    pub fn cmd_column(&self, dof: usize) -> Option<usize> {
        qvel_column(&self.cmd_columns, dof)
    }

    /// The dofs whose velocities the trace has commanded, in file order.
    pub fn cmd_dofs(&self) -> Vec<usize> {
        qvel_dofs(&self.cmd_columns)
    }

    /// What the trace is called in errors (its path).
    pub fn origin(&self) -> &str {
        &self.lines.origin
    }

    /// Rows read so far.
    pub fn rows_read(&self) -> usize {
        self.rows
    }

    /// Reads the next row into `row` (reusing its buffers); `false` at the
    /// end of the trace.
    pub fn read_row(&mut self, row: &mut TraceRow) -> Result<bool> {
        let result = self.parse_next(row);
        self.failed |= result.is_err();
        result
    }

    fn parse_next(&mut self, row: &mut TraceRow) -> Result<bool> {
        let width = self.width;
        let line = loop {
            match self.lines.next_line("read the trace")? {
                None => return Ok(false),
                Some(line) if line.text.trim().is_empty() => continue,
                Some(line) => break line,
            }
        };
        let bad = |column, reason| line.bad(column, reason);
        let wrong_width = |got: usize| {
            let cut = if line.ended {
                ""
            } else {
                ": the file ends inside this row (was its writer stopped?)"
            };
            bad(
                got.min(width) + 1,
                format!("expected {width} columns, got {got}{cut}"),
            )
        };
        let values = &mut self.values;
        values.clear();
        let (mut policy_step, mut substep) = (0, 0);
        for (c, field) in line.text.split(',').enumerate() {
            if c == width {
                return Err(wrong_width(line.text.split(',').count()));
            }
            let field = field.trim();
            if c < 2 {
                let n = field.parse::<usize>().map_err(|_| {
                    let name = ["policy_step", "substep"][c];
                    bad(c + 1, format!("{field:?} is not a {name} (a whole number)"))
                })?;
                if c == 0 {
                    policy_step = n;
                } else {
                    substep = n;
                }
                values.push(0.0);
                continue;
            }
            values.push(
                field
                    .parse::<f64>()
                    .map_err(|_| bad(c + 1, format!("{field:?} is not a number")))?,
            );
        }
        if values.len() != width {
            return Err(wrong_width(values.len()));
        }
        let (q, d, u) = (
            3 + self.nq,
            3 + self.nq + self.nv,
            3 + self.nq + self.nv + self.nu,
        );
        row.policy_step = policy_step;
        row.substep = substep;
        row.time = values[2];
        for (dst, src) in [
            (&mut row.qpos, &values[3..q]),
            (&mut row.qvel, &values[q..d]),
            (&mut row.ctrl, &values[d..u]),
            (&mut row.cmd, &values[u..]),
        ] {
            dst.clear();
            dst.extend_from_slice(src);
        }
        self.rows += 1;
        Ok(true)
    }
}

impl<R: BufRead> Iterator for TraceReader<R> {
    type Item = Result<TraceRow>;

    fn next(&mut self) -> Option<Result<TraceRow>> {
        if self.failed {
            return None;
        }
        let mut row = TraceRow::default();
        match self.read_row(&mut row) {
            Ok(true) => Some(Ok(row)),
            Ok(false) => None,
            Err(e) => Some(Err(e)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use crate::testing::{bad_at, scratch};

    #[test]
    fn blank_lines_before_the_header_are_skipped_and_a_blank_file_is_empty() {
        let text = "\n\r\npolicy_step,substep,time,qpos_0,qvel_0,ctrl_0\n0,0,0,1,2,3\n";
        let mut reader = TraceReader::from_reader(text.as_bytes(), "t.csv").unwrap();
        let mut row = TraceRow::default();
        assert!(reader.read_row(&mut row).unwrap());
        assert_eq!(
            (row.qpos.as_slice(), row.ctrl.as_slice()),
            (&[1.0][..], &[3.0][..])
        );
        let err = TraceReader::from_reader("\n\n".as_bytes(), "t.csv").unwrap_err();
        assert!(err.to_string().contains("the file is empty"), "{err}");
    }

    #[test]
    fn a_renamed_column_is_named_where_it_is() {
        let header = "policy_step,substep,time,qpos_0,qpos_1,qvel_0,qvel_1,ctrl_0,ctrl_1";
        for (renamed, column, want) in [
            ("ctrl_0", "cntl_0", 8),
            ("qvel_1", "qvel_x", 7),
            ("qpos_0", "qpos_00", 4),
            ("time", "t", 3),
        ] {
            let text = header.replace(renamed, column) + "\n";
            let err = TraceReader::from_reader(text.as_bytes(), "t.csv").unwrap_err();
            match &err {
                Error::BadInput {
                    column: at, reason, ..
                } => {
                    assert_eq!(*at, want, "{err}");
                    assert!(
                        reason.starts_with(&format!("{column:?} where a trace has {renamed:?}")),
                        "{err}"
                    );
                }
                other => panic!("{other:?}"),
            }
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

    const SMALL_HEADER: &str = "policy_step,substep,time,qpos_0,qvel_0,ctrl_0,cmd_qvel_0";

    fn trace_from(text: &str) -> Result<Vec<TraceRow>> {
        TraceReader::from_reader(text.as_bytes(), "t.csv")?.collect()
    }

    #[test]
    fn the_trace_reader_takes_blank_lines_crlf_and_non_finite_numbers() {
        // Before: the trailing blank line was "expected 7 columns, got 1".
        let text = format!("{SMALL_HEADER}\n0,0,0,1,2,3,4\n\n0,1,0.002,inf,NaN,-inf,5\n\n");
        let rows = trace_from(&text).unwrap();
        assert_eq!(rows.len(), 2);
        assert!(rows[1].qpos[0].is_infinite() && rows[1].qvel[0].is_nan());
        let crlf = format!("\u{feff}{SMALL_HEADER}\r\n0,0,0,1,2,3,4\r\n");
        assert_eq!(trace_from(&crlf).unwrap()[0].cmd, [4.0]);
    }

    #[test]
    fn a_bad_trace_row_names_line_and_column() {
        let at = |text: String| bad_at(trace_from(&text));
        let (line, column, reason) = at(format!("{SMALL_HEADER}\n0,0,0,1,2,3,4\n0,1,0.002,1,2"));
        assert_eq!((line, column), (3, 6));
        assert!(reason.contains("ends inside this row"), "{reason}");
        let (_, column, reason) = at(format!("{SMALL_HEADER}\n0,0.5,0,1,2,3,4\n"));
        assert_eq!(column, 2);
        assert!(reason.contains("substep"), "{reason}");
        let (_, column, reason) = at(format!("{SMALL_HEADER}\n0,0,0,1,2,3,4,5\n"));
        assert_eq!(column, 8);
        assert!(reason.contains("expected 7 columns, got 8"), "{reason}");
        let (line, _, _) = at(String::new());
        assert_eq!(line, 1);
    }
}
