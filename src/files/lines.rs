//! The line reader every text input shares, and the actions CSV reader.

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The longest line either reader takes.
const MAX_LINE: usize = 16 << 20;

/// Lines of a text input: numbered, without their `\n` or `\r\n`, the
/// byte-order mark of the first one stripped, checked to be UTF-8 and not
/// longer than [`MAX_LINE`].
pub(crate) struct Lines<R> {
    reader: R,
    pub(crate) origin: String,
    buf: Vec<u8>,
    line_no: usize,
    /// Whether the last line read ended with a newline.
    ended: bool,
}

impl<R: BufRead> Lines<R> {
    pub(crate) fn new(reader: R, origin: String) -> Self {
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
    pub(crate) fn next_line(&mut self, action: &'static str) -> Result<Option<Line<'_>>> {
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
pub(crate) struct Line<'a> {
    pub(crate) text: &'a str,
    origin: &'a str,
    /// Its number, from 1.
    no: usize,
    /// Whether it ended with a newline (every line but a last one cut
    /// short does).
    pub(crate) ended: bool,
}

impl Line<'_> {
    pub(crate) fn bad(&self, column: usize, reason: String) -> Error {
        bad_input(self.origin, self.no, column, reason)
    }
}

pub(crate) fn bad_input(origin: &str, line: usize, column: usize, reason: String) -> Error {
    Error::BadInput {
        path: origin.to_owned(),
        line,
        column,
        reason,
    }
}

pub(crate) fn open_input(path: &Path, action: &'static str) -> Result<BufReader<File>> {
    let file = crate::files::open_regular(path).map_err(|source| Error::Io {
        action,
        path: path.to_owned(),
        source,
    })?;
    Ok(BufReader::new(file))
}

/// Reads an actions CSV: one row of `width` comma-separated numbers per
/// policy step (see the [module docs](crate::files) for what every reader takes).
///
/// The first line that is not blank is a header, and skipped, when it is
/// one: `width` fields, each a column name (letters, digits, `_`, `.`,
/// `-` and spaces, with a letter or `_`; optionally in double quotes) and
/// none a number. Any other line is a row: a field that is not a number
/// (a quoted number included), a NaN or an infinity, or a row of another
/// width is an error naming line and column, and so is a file without
/// rows, and a last row without a newline at its end (it may have been
/// cut short).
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
    let mut rows = ActionRows::new(reader, origin.to_owned(), width);
    let mut read = Vec::new();
    loop {
        let mut row = Vec::with_capacity(width);
        if !rows.next_row(&mut row)? {
            break;
        }
        read.push(row);
    }
    if read.is_empty() {
        return Err(rows.no_rows());
    }
    Ok(read)
}

/// The rows of an actions CSV read one at a time, as [`read_actions`]
/// describes; a row read into a buffer allocates nothing.
struct ActionRows<R> {
    lines: Lines<R>,
    width: usize,
    /// Whether no line that is not blank has been read (the header's
    /// place).
    first: bool,
    /// The number of the last line read.
    last_line: usize,
}

impl<R: BufRead> ActionRows<R> {
    fn new(reader: R, origin: String, width: usize) -> Self {
        ActionRows {
            lines: Lines::new(reader, origin),
            width,
            first: true,
            last_line: 1,
        }
    }

    /// Reads the next row into `row` (cleared first): `false` at the end.
    fn next_row(&mut self, row: &mut Vec<f64>) -> Result<bool> {
        const ACTION: &str = "read the actions";
        let width = self.width;
        row.clear();
        while let Some(line) = self.lines.next_line(ACTION)? {
            self.last_line = line.no;
            if line.text.trim().is_empty() {
                continue;
            }
            let bad = |column, reason| line.bad(column, reason);
            if std::mem::take(&mut self.first) {
                let fields: Vec<&str> = line.text.split(',').map(str::trim).collect();
                if is_header(&fields) {
                    if fields.len() != width {
                        return Err(bad(
                            fields.len().min(width) + 1,
                            format!(
                                "the header names {} columns, expected {width} (the parts' \
                                 action dims)",
                                fields.len()
                            ),
                        ));
                    }
                    continue;
                }
            }
            let count = line.text.split(',').count();
            if count != width {
                return Err(bad(
                    count.min(width) + 1,
                    format!(
                        "expected {width} values per row (the parts' action dims), got {count}"
                    ),
                ));
            }
            for (c, field) in line.text.split(',').map(str::trim).enumerate() {
                row.push(action_value(field).map_err(|reason| bad(c + 1, reason))?);
            }
            if !line.ended {
                // `...,0.` may be `...,0.25` cut short by a copy still being
                // written: every CSV writer ends its last row with a newline.
                return Err(bad(
                    width,
                    "the last row has no newline at its end, so the file may be cut short \
                     (still being written?); end the row with a newline"
                        .to_owned(),
                ));
            }
            return Ok(true);
        }
        Ok(false)
    }

    /// The error of an input without rows.
    fn no_rows(&self) -> Error {
        bad_input(
            &self.lines.origin,
            self.last_line,
            1,
            format!(
                "no action rows: expected one row of {} numbers per policy step",
                self.width
            ),
        )
    }
}

/// An actions CSV checked whole, to be read again a row at a time as a
/// replay runs ([`stream`](Self::stream)): memory for one row, however
/// long the file (robosuite reads its actions into memory; a file of
/// millions of rows need not be).
#[derive(Debug, Clone)]
pub struct ActionsFile {
    path: PathBuf,
    width: usize,
    rows: usize,
    /// The file as checked: its length and modification time.
    seen: (u64, Option<std::time::SystemTime>),
}

impl ActionsFile {
    /// Reads `path` through once, as [`read_actions`] does (with the same
    /// errors), keeping only how many rows it has.
    pub fn open(path: &Path, width: usize) -> Result<ActionsFile> {
        let reader = open_input(path, "read the actions")?;
        let seen = seen(path, reader.get_ref())?;
        let mut rows = ActionRows::new(reader, path.display().to_string(), width);
        let (mut row, mut count) = (Vec::with_capacity(width), 0);
        while rows.next_row(&mut row)? {
            count += 1;
        }
        if count == 0 {
            return Err(rows.no_rows());
        }
        Ok(ActionsFile {
            path: path.to_owned(),
            width,
            rows: count,
            seen,
        })
    }

    /// Its path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Its rows: the policy steps a replay of it runs.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Opens it again to be read a row at a time. A file changed since
    /// [`open`](Self::open) (another length or modification time, or
    /// other rows) is an error, at the start or at the row where it shows.
    pub fn stream(&self) -> Result<ActionStream> {
        let reader = open_input(&self.path, "read the actions")?;
        if seen(&self.path, reader.get_ref())? != self.seen {
            return Err(self.changed(1));
        }
        Ok(ActionStream {
            rows: ActionRows::new(reader, self.path.display().to_string(), self.width),
            row: Vec::with_capacity(self.width),
            file: self.clone(),
            read: 0,
        })
    }

    /// The error of a file changed since it was checked, shown at `line`.
    fn changed(&self, line: usize) -> Error {
        bad_input(
            &self.path.display().to_string(),
            line,
            1,
            format!(
                "the file changed while it was replayed (it had {} rows when checked); \
                 replay a copy that is not being written",
                self.rows
            ),
        )
    }
}

/// A file's length and modification time, as [`ActionsFile`] checks them.
fn seen(path: &Path, file: &File) -> Result<(u64, Option<std::time::SystemTime>)> {
    let meta = file.metadata().map_err(|source| Error::Io {
        action: "read the actions",
        path: path.to_owned(),
        source,
    })?;
    Ok((meta.len(), meta.modified().ok()))
}

/// An [`ActionsFile`]'s rows read as a replay takes them
/// ([`Actions`](crate::replay::Actions)): one row in memory at a time.
#[derive(Debug)]
pub struct ActionStream {
    rows: ActionRows<BufReader<File>>,
    row: Vec<f64>,
    file: ActionsFile,
    /// Rows handed out.
    read: usize,
}

impl crate::replay::Actions for ActionStream {
    fn next_action(&mut self) -> Option<Result<&[f64]>> {
        match self.rows.next_row(&mut self.row) {
            Ok(true) if self.read < self.file.rows => {
                self.read += 1;
                Some(Ok(&self.row))
            }
            Ok(false) if self.read == self.file.rows => None,
            Ok(_) => Some(Err(self.file.changed(self.rows.last_line))),
            Err(e) => Some(Err(e)),
        }
    }
}

impl crate::replay::IntoActions for ActionStream {
    type Actions = ActionStream;
    fn into_actions(self) -> ActionStream {
        self
    }
}

impl<R> std::fmt::Debug for ActionRows<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ActionRows")
            .field("origin", &self.lines.origin)
            .field("width", &self.width)
            .finish_non_exhaustive()
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::bad_at;

    fn actions(text: &[u8], width: usize) -> Result<Vec<Vec<f64>>> {
        read_actions_from(text, "a.csv", width)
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
    fn a_last_row_without_its_newline_may_be_cut_short_and_is_refused() {
        let (line, column, reason) = bad_at(actions(b"0.1,0.2\n0.3,0.", 2));
        assert_eq!((line, column), (2, 2));
        assert!(reason.contains("may be cut short"), "{reason}");
        assert_eq!(actions(b"0.1,0.2\n0.3,0.4\r\n", 2).unwrap().len(), 2);
        // Blank lines after the last row change nothing.
        assert_eq!(actions(b"0.1,0.2\n\n", 2).unwrap().len(), 1);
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
}
