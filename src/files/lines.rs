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
