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
//! # Reading
//!
//! Both readers take UTF-8 text, one row a line (`\n` or `\r\n`), and skip
//! a UTF-8 byte-order mark and blank lines. Fields are separated by commas,
//! with no quoting: a quoted number is an error that says so. Anything
//! they cannot read is an [`Error::BadInput`] naming the line and the
//! column (the field's number, from 1). A line longer than 16 MiB is
//! refused rather than buffered, so a stream such as `/dev/zero` fails
//! fast. The trace reader streams ([`TraceReader`]), so a trace of any
//! length can be read in constant memory.
//!
//! # Writing
//!
//! Outputs ([`TraceWriter`], and the plots of `plot`) are written to
//! `PATH.partial` and renamed to `PATH` when complete. What may sit at
//! `PATH` is the caller's choice ([`Existing`]); a directory, symbolic
//! link, FIFO, socket or device there is never replaced, nor written
//! through. A regular `PATH.partial` is the writer's own (left by an
//! earlier run that failed) and is replaced; anything else there is an
//! error.
//!
//! [`Controller::commanded_velocity`]: crate::controllers::Controller::commanded_velocity

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::control_loop::ControlLoop;
use crate::error::{Error, Result};
use crate::replay::{Replay, ReplaySummary, SubstepRecord};
use crate::sim::MjSim;

/// The longest line either reader takes.
const MAX_LINE: usize = 16 << 20;

/// Lines of a text input: numbered, without their `\n` or `\r\n`, the
/// byte-order mark of the first one stripped, checked to be UTF-8 and not
/// longer than [`MAX_LINE`].
struct Lines<R> {
    reader: R,
    origin: String,
    buf: Vec<u8>,
    line_no: usize,
    /// Whether the last line read ended with a newline.
    ended: bool,
}

impl<R: BufRead> Lines<R> {
    fn new(reader: R, origin: String) -> Self {
        Lines {
            reader,
            origin,
            buf: Vec::new(),
            line_no: 0,
            ended: true,
        }
    }

    fn bad(&self, column: usize, reason: String) -> Error {
        bad_input(&self.origin, self.line_no, column, reason)
    }

    /// The next line, or `None` at the end of the input.
    fn next_line(&mut self, action: &'static str) -> Result<Option<Line<'_>>> {
        self.buf.clear();
        let limit = MAX_LINE as u64 + 1;
        let n = (&mut self.reader)
            .take(limit)
            .read_until(b'\n', &mut self.buf)
            .map_err(|source| Error::Io {
                action,
                path: PathBuf::from(&self.origin),
                source,
            })?;
        if n == 0 {
            return Ok(None);
        }
        self.line_no += 1;
        self.ended = self.buf.last() == Some(&b'\n');
        if self.ended {
            self.buf.pop();
            if self.buf.last() == Some(&b'\r') {
                self.buf.pop();
            }
        } else if self.buf.len() > MAX_LINE {
            return Err(self.bad(1, "the line is longer than 16 MiB: not a CSV file".into()));
        }
        let start = if self.line_no == 1 && self.buf.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        match std::str::from_utf8(&self.buf[start..]) {
            Ok(text) => Ok(Some(Line {
                text,
                origin: &self.origin,
                no: self.line_no,
                ended: self.ended,
            })),
            Err(e) => {
                let before = &self.buf[start..start + e.valid_up_to()];
                let column = 1 + before.iter().filter(|&&b| b == b',').count();
                let reason = format!(
                    "not UTF-8 text (a bad byte at byte {} of the line)",
                    e.valid_up_to() + 1
                );
                Err(self.bad(column, reason))
            }
        }
    }
}

/// A line of an input, with what errors about it need.
struct Line<'a> {
    text: &'a str,
    origin: &'a str,
    /// Its number, from 1.
    no: usize,
    /// Whether it ended with a newline (every line but a last one cut
    /// short does).
    ended: bool,
}

impl Line<'_> {
    fn bad(&self, column: usize, reason: String) -> Error {
        bad_input(self.origin, self.no, column, reason)
    }
}

fn bad_input(origin: &str, line: usize, column: usize, reason: String) -> Error {
    Error::BadInput {
        path: origin.to_owned(),
        line,
        column,
        reason,
    }
}

fn open_input(path: &Path, action: &'static str) -> Result<BufReader<File>> {
    let file = File::open(path).map_err(|source| Error::Io {
        action,
        path: path.to_owned(),
        source,
    })?;
    Ok(BufReader::new(file))
}

/// Reads an actions CSV: one row of `width` comma-separated numbers per
/// policy step (see the [module docs](self) for what every reader takes).
///
/// The first line that is not blank is a header, and skipped, when it is
/// one: `width` fields, each a column name (letters, digits, `_`, `.`,
/// `-` and spaces, with a letter or `_`; optionally in double quotes) and
/// none a number. Any other line is a row: a field that is not a number
/// (a quoted number included), a NaN or an infinity, or a row of another
/// width is an error naming line and column, and so is a file without
/// rows.
pub fn read_actions(path: &Path, width: usize) -> Result<Vec<Vec<f64>>> {
    let reader = open_input(path, "read the actions")?;
    read_actions_from(reader, &path.display().to_string(), width)
}

/// [`read_actions`] from any reader; `origin` names it in errors.
pub fn read_actions_from(
    reader: impl BufRead,
    origin: &str,
    width: usize,
) -> Result<Vec<Vec<f64>>> {
    const ACTION: &str = "read the actions";
    let mut lines = Lines::new(reader, origin.to_owned());
    let mut rows = Vec::new();
    let mut first = true;
    let mut last_line = 1;
    while let Some(line) = lines.next_line(ACTION)? {
        last_line = line.no;
        if line.text.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.text.split(',').map(str::trim).collect();
        let bad = |column, reason| line.bad(column, reason);
        if std::mem::take(&mut first) && is_header(&fields) {
            if fields.len() != width {
                return Err(bad(
                    fields.len().min(width) + 1,
                    format!(
                        "the header names {} columns, expected {width} (the parts' action dims)",
                        fields.len()
                    ),
                ));
            }
            continue;
        }
        if fields.len() != width {
            return Err(bad(
                fields.len().min(width) + 1,
                format!(
                    "expected {width} values per row (the parts' action dims), got {}",
                    fields.len()
                ),
            ));
        }
        let mut row = Vec::with_capacity(width);
        for (c, field) in fields.iter().enumerate() {
            row.push(action_value(field).map_err(|reason| bad(c + 1, reason))?);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(bad_input(
            origin,
            last_line,
            1,
            format!("no action rows: expected one row of {width} numbers per policy step"),
        ));
    }
    Ok(rows)
}

/// One field of an action row as a finite number, or why not.
fn action_value(field: &str) -> std::result::Result<f64, String> {
    if field.starts_with(['"', '\'']) {
        return Err(format!("{field} is quoted: write numbers without quotes"));
    }
    let v: f64 = field
        .parse()
        .map_err(|_| format!("{field:?} is not a number"))?;
    if !v.is_finite() {
        return Err(format!("{field} is not a finite number"));
    }
    Ok(v)
}

/// Whether `fields` (trimmed) are a header: column names, none a number.
fn is_header(fields: &[&str]) -> bool {
    fields.iter().all(|f| {
        let name = f
            .strip_prefix('"')
            .and_then(|f| f.strip_suffix('"'))
            .unwrap_or(f);
        name.parse::<f64>().is_err()
            && name.chars().any(|c| c.is_alphabetic() || c == '_')
            && name
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | '.' | '-' | ' '))
    })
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

/// What a finished output may replace at its final path.
///
/// Whichever is chosen, a directory, symbolic link, FIFO, socket or device
/// at the path is never replaced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Existing {
    /// Nothing: an existing file at the path is an error, before the run
    /// and again when the output is put in place (what the command line
    /// does without `--force`).
    #[default]
    Refuse,
    /// A regular file, replaced atomically by the rename.
    ReplaceFile,
}

/// Checks, before anything is written, that an output may be put at
/// `path` (see [`Existing`]) and that its `path.partial` is free or a
/// regular file.
///
/// Errors: [`Error::Io`] naming the path, with an
/// [`AlreadyExists`](std::io::ErrorKind::AlreadyExists) cause for an
/// existing file under [`Existing::Refuse`], and a cause saying what the
/// path is for anything else that is not replaced.
pub fn check_output(path: &Path, existing: Existing) -> Result<()> {
    check_target(path, existing, "write to")?;
    check_target(&partial_path(path), Existing::ReplaceFile, "write to")
}

/// Fails unless `path` is free, or a regular file that `existing` lets be
/// replaced.
fn check_target(path: &Path, existing: Existing, action: &'static str) -> Result<()> {
    let error = |source| Error::Io {
        action,
        path: path.to_owned(),
        source,
    };
    let meta = match std::fs::symlink_metadata(path) {
        Ok(meta) => meta,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(error(e)),
    };
    let kind = meta.file_type();
    if kind.is_file() {
        return match existing {
            Existing::ReplaceFile => Ok(()),
            Existing::Refuse => Err(error(std::io::Error::new(
                std::io::ErrorKind::AlreadyExists,
                "the file exists",
            ))),
        };
    }
    let what = if kind.is_dir() {
        "a directory"
    } else if kind.is_symlink() {
        "a symbolic link"
    } else {
        special_kind(&kind)
    };
    Err(error(std::io::Error::other(format!(
        "it is {what}, not a regular file, and is never replaced"
    ))))
}

#[cfg(unix)]
fn special_kind(kind: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: &std::fs::FileType) -> &'static str {
    "a special file"
}

/// Creates `path.partial` afresh for an output at `path` (after
/// [`check_output`]): a regular `.partial` left by an earlier run is
/// removed first, and the new one is created exclusively, so that nothing
/// that appears there meanwhile is written through.
pub(crate) fn create_partial(path: &Path, existing: Existing) -> Result<(File, PathBuf)> {
    check_output(path, existing)?;
    let partial = partial_path(path);
    let io = |source| Error::Io {
        action: "create",
        path: partial.clone(),
        source,
    };
    match std::fs::remove_file(&partial) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(e)),
        _ => {}
    }
    let file = File::options()
        .write(true)
        .create_new(true)
        .open(&partial)
        .map_err(io)?;
    Ok((file, partial))
}

/// Renames a complete `partial` to `path`, replacing only what `existing`
/// allows there now.
pub(crate) fn put_in_place(partial: &Path, path: &Path, existing: Existing) -> Result<()> {
    let io = |source| Error::Io {
        action: "put the finished output in place at",
        path: path.to_owned(),
        source,
    };
    check_target(path, existing, "put the finished output in place at")?;
    if existing == Existing::Refuse {
        // A link fails if anything appeared at `path` since the check.
        match std::fs::hard_link(partial, path) {
            Ok(()) => {
                let _ = std::fs::remove_file(partial);
                return Ok(());
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => return Err(io(e)),
            // No hard links on this file system: the check above stands.
            Err(_) => {}
        }
    }
    std::fs::rename(partial, path).map_err(io)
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
    existing: Existing,
    /// (nq, nv, nu) of the model.
    shape: (usize, usize, usize),
    cmd_dofs: Vec<usize>,
    rows: usize,
    /// Bytes of whole rows (and the header) handed to `out`.
    complete: u64,
    /// A write failed: no more rows.
    failed: bool,
}

/// What an abandoned trace left: its `.partial` file and the whole rows in
/// it. Its `Display` says so in words, e.g. "the 75 rows so far are in
/// t.csv.partial".
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PartialTrace {
    /// The `.partial` file.
    pub path: PathBuf,
    /// Whole rows in it, after the header.
    pub rows: usize,
    /// Whether the file is there (it is gone if it was removed during the
    /// run).
    pub exists: bool,
}

impl std::fmt::Display for PartialTrace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let path = self.path.display();
        match (self.exists, self.rows) {
            (false, _) => write!(f, "no rows were kept ({path} is gone)"),
            (true, 0) => write!(f, "{path} holds no rows"),
            (true, 1) => write!(f, "the 1 row so far is in {path}"),
            (true, n) => write!(f, "the {n} rows so far are in {path}"),
        }
    }
}

impl TraceWriter {
    /// Starts a trace for `sim`'s model at `path` (written as
    /// `path.partial` until finished), with a `cmd_qvel_<dof>` column for
    /// each of `cmd_dofs` ([`Replay::cmd_dofs`]). A regular file at `path`
    /// is replaced when the trace is finished
    /// ([`Existing::ReplaceFile`]); see [`create_with`](Self::create_with).
    pub fn create(path: &Path, sim: &MjSim, cmd_dofs: &[usize]) -> Result<Self> {
        Self::create_with(path, sim, cmd_dofs, Existing::ReplaceFile)
    }

    /// [`create`](Self::create), with what may be replaced at `path`.
    ///
    /// Errors: what [`check_output`] refuses, and the `.partial` file's
    /// I/O errors.
    pub fn create_with(
        path: &Path,
        sim: &MjSim,
        cmd_dofs: &[usize],
        existing: Existing,
    ) -> Result<Self> {
        let (file, partial) = create_partial(path, existing)?;
        let shape = (sim.nq(), sim.nv(), sim.nu());
        let mut writer = TraceWriter {
            out: BufWriter::new(file),
            row: Vec::with_capacity(32 * (3 + shape.0 + shape.1 + shape.2 + cmd_dofs.len())),
            path: path.to_owned(),
            partial,
            existing,
            shape,
            cmd_dofs: cmd_dofs.to_vec(),
            rows: 0,
            complete: 0,
            failed: false,
        };
        let header = trace_header(shape.0, shape.1, shape.2, cmd_dofs);
        writer.row.extend_from_slice(header.as_bytes());
        writer.row.push(b'\n');
        if let Err(e) = writer.write_row() {
            // Nothing ran: leave nothing behind.
            let _ = std::fs::remove_file(&writer.partial);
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
    pub fn finish(self) -> Result<PathBuf> {
        self.finish_or_keep().map_err(|(error, _)| error)
    }

    /// [`finish`](Self::finish), saying on error what was kept.
    fn finish_or_keep(mut self) -> std::result::Result<PathBuf, (Error, PartialTrace)> {
        if let Err(e) = self.out.flush() {
            self.failed = true;
            let error = self.io_error(e);
            return Err((error, self.abandon()));
        }
        match put_in_place(&self.partial, &self.path, self.existing) {
            Ok(()) => Ok(self.path),
            Err(error) => Err((error, self.abandon())),
        }
    }

    /// Flushes what was written and leaves it in the `.partial` file, cut
    /// back to the last whole row if a write failed in the middle of one.
    /// Returns what is kept.
    pub fn abandon(mut self) -> PartialTrace {
        let flushed = self.out.flush();
        // Drop what could not be written rather than flush it again later.
        let (file, _unwritten) = self.out.into_parts();
        let mut rows = self.rows;
        if self.failed || flushed.is_err() {
            let _ = cut_to_row_boundary(&file, &self.partial, self.complete);
            rows = count_lines(&self.partial).map_or(0, |n| n.saturating_sub(1));
        }
        let exists = std::fs::symlink_metadata(&self.partial).is_ok_and(|m| m.is_file());
        PartialTrace {
            path: self.partial,
            rows: if exists { rows } else { 0 },
            exists,
        }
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

/// `T.csv` -> `T.csv.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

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
    /// Reads a whole trace written by [`TraceWriter`] (see
    /// [`TraceReader`], which reads one row at a time).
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
            cmd_dofs: reader.cmd_dofs,
            rows,
        })
    }

    /// The index into [`TraceRow::cmd_qvel`] of the commanded velocity of
    /// `dof`, if the trace has one.
    pub fn cmd_column(&self, dof: usize) -> Option<usize> {
        self.cmd_dofs.iter().position(|&d| d == dof)
    }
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
    cmd_dofs: Vec<usize>,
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
            .field("cmd_dofs", &self.cmd_dofs)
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
        let Some(Line { text: header, .. }) = lines.next_line("read the trace")? else {
            return Err(bad_input(origin, 1, 1, "the file is empty".into()));
        };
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
                    return Err(bad_input(origin, 1, c + 1, reason));
                }
            }
        }
        let width = columns.len();
        if header != trace_header(nq, nv, nu, &cmd_dofs) {
            return Err(bad_input(
                origin,
                1,
                1,
                "not a trace header (policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_qvel_<dof>..)"
                    .into(),
            ));
        }
        Ok(TraceReader {
            lines,
            nq,
            nv,
            nu,
            cmd_dofs,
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

    /// The dof of each `cmd_qvel_<dof>` column, in file order.
    pub fn cmd_dofs(&self) -> &[usize] {
        &self.cmd_dofs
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
            (&mut row.cmd_qvel, &values[u..]),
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

/// The trace of a run that finished: where it is and what ran.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedRun {
    /// The finished trace.
    pub path: PathBuf,
    /// What ran.
    pub summary: ReplaySummary,
}

/// How a traced run failed or stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TraceRunError {
    /// The trace could not be started: nothing ran, and no `.partial` file
    /// is left. The cause is the error's own.
    #[error(transparent)]
    Trace(Error),
    /// A policy step failed; the rows before it are kept.
    #[error("replay failed at policy step {policy_step} (time {time:.4} s); {kept}")]
    Replay {
        /// The policy step that failed (see
        /// [`ReplayFailure`](crate::replay::ReplayFailure)).
        policy_step: usize,
        /// Simulation time at its start.
        time: f64,
        /// What the `.partial` file holds.
        kept: PartialTrace,
        /// What went wrong.
        #[source]
        error: Error,
    },
    /// Every step ran, but the trace could not be flushed or put in place;
    /// its rows are kept.
    #[error("the replay ran to its end but its trace could not be finished; {kept}")]
    Finish {
        /// What the `.partial` file holds.
        kept: PartialTrace,
        /// What went wrong.
        #[source]
        error: Error,
    },
    /// [`TraceOptions::stop`] asked the run to stop: it did before a policy
    /// step, keeping the rows so far.
    #[error("stopped after {policy_steps} policy steps (time {time:.4} s); {kept}")]
    Interrupted {
        /// Policy steps that ran.
        policy_steps: usize,
        /// Simulation time when it stopped.
        time: f64,
        /// What the `.partial` file holds.
        kept: PartialTrace,
    },
}

impl TraceRunError {
    /// The underlying error, wherever the run failed (`None` for a run
    /// that was stopped).
    pub fn error(&self) -> Option<&Error> {
        match self {
            TraceRunError::Trace(error)
            | TraceRunError::Replay { error, .. }
            | TraceRunError::Finish { error, .. } => Some(error),
            TraceRunError::Interrupted { .. } => None,
        }
    }

    /// What the `.partial` file holds, when the run left one.
    pub fn kept(&self) -> Option<&PartialTrace> {
        match self {
            TraceRunError::Trace(_) => None,
            TraceRunError::Replay { kept, .. }
            | TraceRunError::Finish { kept, .. }
            | TraceRunError::Interrupted { kept, .. } => Some(kept),
        }
    }
}

/// How [`run_traced_with`] writes its trace and when it stops early.
#[derive(Clone, Copy, Default)]
pub struct TraceOptions<'a> {
    /// What the finished trace may replace (see [`Existing`]).
    pub existing: Existing,
    /// Asked before every policy step: once it returns `true`, the run
    /// stops there, keeps its rows in the `.partial` file and returns
    /// [`TraceRunError::Interrupted`] (e.g. a flag that a signal handler
    /// sets).
    pub stop: Option<&'a dyn Fn() -> bool>,
}

impl std::fmt::Debug for TraceOptions<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TraceOptions")
            .field("existing", &self.existing)
            .field("stop", &self.stop.map(|_| "Fn() -> bool"))
            .finish()
    }
}

/// Replays one policy step per action row through `control`, tracing every
/// substep into `trace_path` (see the module docs and [`Replay`]). On
/// success the trace is renamed into place, replacing a regular file there
/// ([`Existing::ReplaceFile`]); on failure the rows so far stay in
/// `trace_path.partial`. See [`run_traced_with`] for the options.
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
pub fn run_traced<A: AsRef<[f64]>>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoIterator<Item = A>,
    trace_path: &Path,
) -> std::result::Result<TracedRun, TraceRunError> {
    let options = TraceOptions {
        existing: Existing::ReplaceFile,
        stop: None,
    };
    run_traced_with(sim, control, actions, trace_path, options)
}

/// [`run_traced`] with what the trace may replace and a way to stop it
/// early (see [`TraceOptions`]). Nothing is created before the loop is
/// ready to run: an error of [`Replay::new`] or of [`check_output`] leaves
/// no file.
// A run fails once, at its end: the error's size costs nothing.
#[allow(clippy::result_large_err)]
pub fn run_traced_with<A: AsRef<[f64]>>(
    sim: &mut MjSim,
    control: &mut ControlLoop,
    actions: impl IntoIterator<Item = A>,
    trace_path: &Path,
    options: TraceOptions,
) -> std::result::Result<TracedRun, TraceRunError> {
    let mut replay = Replay::new(sim, control).map_err(TraceRunError::Trace)?;
    let mut writer = TraceWriter::create_with(trace_path, sim, replay.cmd_dofs(), options.existing)
        .map_err(TraceRunError::Trace)?;
    let stopped = std::cell::Cell::new(false);
    let actions = actions.into_iter().take_while(|_| {
        let stop = options.stop.is_some_and(|stop| stop());
        stopped.set(stop);
        !stop
    });
    match replay.run(sim, actions, |r| writer.record(r)) {
        Ok(summary) if stopped.get() => Err(TraceRunError::Interrupted {
            policy_steps: summary.policy_steps,
            time: summary.time,
            kept: writer.abandon(),
        }),
        Ok(summary) => match writer.finish_or_keep() {
            Ok(path) => Ok(TracedRun { path, summary }),
            Err((error, kept)) => Err(TraceRunError::Finish { kept, error }),
        },
        Err(failure) => Err(TraceRunError::Replay {
            policy_step: failure.policy_step,
            time: failure.time,
            kept: writer.abandon(),
            error: failure.error,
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

    fn actions(text: &[u8], width: usize) -> Result<Vec<Vec<f64>>> {
        read_actions_from(text, "a.csv", width)
    }

    /// The (line, column) of a `BadInput`, and its reason.
    fn bad_at(result: Result<impl std::fmt::Debug>) -> (usize, usize, String) {
        match result {
            Err(Error::BadInput {
                line,
                column,
                reason,
                ..
            }) => (line, column, reason),
            other => panic!("expected a BadInput error, got {other:?}"),
        }
    }

    #[test]
    fn an_actions_header_is_a_row_of_column_names() {
        for header in [
            "a0,a1",
            "right.0, base-forward",
            "\"a 0\",\"a_1\"",
            "joint 1,Gelenk_ä",
        ] {
            let text = format!("{header}\n0.5,-1\n");
            assert_eq!(
                actions(text.as_bytes(), 2).unwrap(),
                [[0.5, -1.0]],
                "{header}"
            );
        }
        // A header of another width names the problem.
        let (line, _, reason) = bad_at(actions(b"a0,a1,a2\n0,0\n", 2));
        assert_eq!(line, 1);
        assert!(reason.contains("header names 3 columns"), "{reason}");
    }

    #[test]
    fn a_first_row_that_is_not_a_header_is_read_or_refused_never_dropped() {
        // Before: each of these first rows was taken for a header and
        // skipped, with no error.
        let (line, column, reason) = bad_at(actions(b"0.1,O.2\n0.3,0.4\n", 2));
        assert_eq!((line, column), (1, 2));
        assert!(reason.contains("\"O.2\" is not a number"), "{reason}");
        let (line, column, reason) = bad_at(actions(b"\"0.1\",\"0.2\"\n", 2));
        assert_eq!((line, column), (1, 1));
        assert!(reason.contains("quoted"), "{reason}");
        let (_, column, _) = bad_at(actions(b"0.1,#\n", 2));
        assert_eq!(column, 2);
        // A byte-order mark is not part of the first field.
        assert_eq!(
            actions(b"\xEF\xBB\xBF0.1,0.2\n0.3,0.4\n", 2).unwrap(),
            [[0.1, 0.2], [0.3, 0.4]]
        );
        assert_eq!(
            actions(b"\xEF\xBB\xBFa,b\r\n0.1,0.2\r\n\r\n", 2).unwrap(),
            [[0.1, 0.2]]
        );
        // A header is only ever the first line.
        let (line, column, _) = bad_at(actions(b"a,b\n0,0\na,b\n", 2));
        assert_eq!((line, column), (3, 1));
    }

    #[test]
    fn actions_without_rows_are_an_error() {
        for text in [&b""[..], b"\n\n", b"a0,a1\n", b"a0,a1\n\n"] {
            let (_, _, reason) = bad_at(actions(text, 2));
            assert!(reason.contains("no action rows"), "{text:?}: {reason}");
        }
    }

    #[test]
    fn unreadable_actions_name_line_and_column() {
        let (line, column, reason) = bad_at(actions(b"0,0\n0,\xFF\n", 2));
        assert_eq!((line, column), (2, 2));
        assert!(reason.contains("UTF-8"), "{reason}");
        let (line, column, _) = bad_at(actions(b"0,0\n0,1e999\n", 2));
        assert_eq!((line, column), (2, 2));
        let long = vec![b'0'; MAX_LINE + 10];
        let (line, _, reason) = bad_at(actions(&long, 1));
        assert_eq!(line, 1);
        assert!(reason.contains("longer than"), "{reason}");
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
        assert_eq!(trace_from(&crlf).unwrap()[0].cmd_qvel, [4.0]);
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

    fn arm() -> (MjSim, ControlLoop) {
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
        let control = config.build_loop(&sim, None).unwrap();
        (sim, control)
    }

    #[test]
    fn outputs_replace_only_what_they_may() {
        let dir = scratch("outputs");
        let file = dir.join("file.csv");
        std::fs::write(&file, "mine\n").unwrap();
        let kind = |path: &Path, existing| match check_output(path, existing) {
            Ok(()) => "ok".to_owned(),
            Err(Error::Io { source, .. }) => source.to_string(),
            Err(e) => panic!("{e}"),
        };
        assert_eq!(kind(&dir.join("new.csv"), Existing::Refuse), "ok");
        assert_eq!(kind(&file, Existing::Refuse), "the file exists");
        assert_eq!(kind(&file, Existing::ReplaceFile), "ok");
        let link = dir.join("link.csv");
        std::os::unix::fs::symlink(&file, &link).unwrap();
        let fifo = dir.join("fifo.csv");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        assert!(made.unwrap().success());
        for (path, what) in [
            (&dir, "a directory"),
            (&link, "a symbolic link"),
            (&fifo, "a FIFO"),
            (&PathBuf::from("/dev/null"), "a character device"),
        ] {
            let said = kind(path, Existing::ReplaceFile);
            assert!(
                said.contains(what) && said.contains("never replaced"),
                "{said}"
            );
        }
        // The `.partial` of an output must be free or a regular file.
        std::os::unix::fs::symlink(&file, dir.join("other.csv.partial")).unwrap();
        let said = kind(&dir.join("other.csv"), Existing::ReplaceFile);
        assert!(said.contains("symbolic link"), "{said}");

        // A trace is not put in place over a file that appeared meanwhile.
        let (mut sim, mut control) = arm();
        let path = dir.join("late.csv");
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        let mut writer =
            TraceWriter::create_with(&path, &sim, replay.cmd_dofs(), Existing::Refuse).unwrap();
        replay
            .run(&mut sim, [[0.0; 7]], |r| writer.record(r))
            .unwrap();
        std::fs::write(&path, "appeared\n").unwrap();
        let error = writer.finish().unwrap_err();
        assert!(error.chain().contains("exists"), "{}", error.chain());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "appeared\n");
        let kept = Trace::read(&partial_path(&path)).unwrap();
        assert_eq!(kept.rows.len(), control.substeps());
        assert_eq!(std::fs::read_to_string(&link).unwrap(), "mine\n");
    }

    #[test]
    fn a_stopped_run_keeps_whole_policy_steps() {
        let dir = scratch("stopped");
        let (mut sim, mut control) = arm();
        let path = dir.join("t.csv");
        let steps = std::cell::Cell::new(0);
        let stop = || {
            steps.set(steps.get() + 1);
            steps.get() > 3
        };
        let options = TraceOptions {
            existing: Existing::Refuse,
            stop: Some(&stop),
        };
        let actions = vec![[0.1; 7]; 100];
        let error = run_traced_with(&mut sim, &mut control, &actions, &path, options).unwrap_err();
        let TraceRunError::Interrupted {
            policy_steps, kept, ..
        } = &error
        else {
            panic!("{error}");
        };
        assert_eq!(*policy_steps, 3);
        assert_eq!(kept.rows, 3 * control.substeps());
        assert!(error.to_string().contains("rows so far are in"), "{error}");
        assert!(!path.exists());
        let text = std::fs::read_to_string(&kept.path).unwrap();
        assert!(text.ends_with('\n'));
        assert_eq!(Trace::read(&kept.path).unwrap().rows.len(), kept.rows);
    }

    #[test]
    fn what_a_partial_trace_holds_is_said_truly() {
        let shown = |exists, rows| {
            PartialTrace {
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
        let writer = TraceWriter::create(&path, &sim, replay.cmd_dofs()).unwrap();
        std::fs::remove_file(partial_path(&path)).unwrap();
        let kept = writer.abandon();
        assert!(!kept.exists && kept.rows == 0, "{kept:?}");
    }
}
