//! Files in and out, the same way for every module that reads or writes
//! them (traces, plots, GIFs and PNGs, adapted models, rollouts).
//!
//! # Reading
//!
//! Inputs are opened without hanging on special files: `open()` of a FIFO
//! waits for a writer, for ever if none comes, and a path checked to be a
//! regular file can be swapped for one before it is opened. So they are
//! opened without blocking (`O_NONBLOCK`, which changes nothing for a
//! regular file) and refused unless what was opened is a regular file.
//!
//! Text inputs (the actions CSV, [`read_actions`], and the trace,
//! [`Trace`](crate::trace::Trace)) are UTF-8, one row a line (`\n` or
//! `\r\n`); a UTF-8 byte-order mark and blank lines are skipped. Fields
//! are separated by commas, with no quoting (the actions reader says so of
//! a quoted number). Anything they cannot read is an [`Error::BadInput`]
//! naming the line and the column (the field's number, from 1). A line
//! longer than 16 MiB is refused rather than buffered, so a stream such as
//! `/dev/zero` fails fast.
//!
//! # Writing
//!
//! Outputs are written to `PATH.partial` and renamed to `PATH` when
//! complete. What may sit at `PATH` is the caller's choice ([`Existing`],
//! checked before a run by [`check_output`]); a directory, symbolic link,
//! FIFO, socket or device there is never replaced, nor written through. A
//! regular `PATH.partial` ([`partial_path`]) is the writer's own (left by
//! an earlier run that failed) and is replaced; anything else there is an
//! error.
//!
//! [`Error::BadInput`]: crate::Error::BadInput
#![forbid(unsafe_code)]

// The jobs, one a file: `lines` reads text a line at a time and the
// actions file, `output` says what an output may replace and puts it in
// place; opening inputs is here.
mod lines;
mod output;

pub(crate) use lines::{bad_input, open_input, Line, Lines};
pub use lines::{read_actions, read_actions_from, ActionStream, ActionsFile};
pub use output::{check_output, partial_path, Existing};
pub(crate) use output::{create_partial, Partial};

use std::fs::File;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;

/// Opens `path` for reading if it is a regular file (after following
/// links); a directory, FIFO, socket or device is an error saying what it
/// is, and opening it never blocks.
pub(crate) fn open_regular(path: &Path) -> std::io::Result<File> {
    let file = File::options()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)?;
    let kind = file.metadata()?.file_type();
    if kind.is_file() {
        return Ok(file);
    }
    use std::os::unix::fs::FileTypeExt;
    let what = if kind.is_dir() {
        "a directory"
    } else if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_char_device() || kind.is_block_device() {
        "a device"
    } else {
        "a special file"
    };
    Err(std::io::Error::other(format!(
        "it is {what}, not a regular file"
    )))
}
