//! The paths of a command: inputs must be regular files; an output is
//! never an input (nor is its `.partial`), never a directory, link or
//! special file, and an existing file only with `--force`
//! ([`ForceArgs`](crate::cli::args::ForceArgs)). And what the terminal is
//! shown of them: control characters escaped.

use std::path::Path;

use crate::files::{check_output, partial_path, Existing};
use anyhow::{bail, Result};

/// `text` with every control character escaped (`\n`, `\u{1b}`), so that
/// a file name cannot move the cursor, colour the terminal or forge a
/// line of its own: for the one-line errors on stderr.
pub fn one_line(text: &str) -> String {
    let mut shown = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            shown.extend(c.escape_debug());
        } else {
            shown.push(c);
        }
    }
    shown
}

/// A path as the terminal is shown it: [`Path::display`] with control
/// characters escaped ([`one_line`]).
pub fn shown(path: &Path) -> String {
    one_line(&path.display().to_string())
}

/// Fails unless `path` names a regular file that can be opened: an input.
pub fn check_input(path: &Path, what: &str) -> Result<()> {
    let fail = |reason: String| -> Result<()> {
        bail!("cannot read the {what} {}: {reason}", path.display())
    };
    let meta = match std::fs::metadata(path) {
        Ok(meta) => meta,
        Err(e) => return fail(e.to_string()),
    };
    if meta.is_dir() {
        return fail("it is a directory".into());
    }
    if !meta.is_file() {
        return fail("it is not a regular file (a FIFO, socket or device)".into());
    }
    match std::fs::File::open(path) {
        Ok(_) => Ok(()),
        Err(e) => fail(e.to_string()),
    }
}

/// Checks an output before anything runs: not one of `inputs` (nor is its
/// `.partial`), not a directory, link or special file, and an existing
/// file only with `--force` (or with `existing` already
/// [`Existing::ReplaceFile`]).
pub fn check_cli_output<'a>(
    output: &Path,
    existing: Existing,
    inputs: impl IntoIterator<Item = &'a Path> + Clone,
) -> Result<()> {
    not_an_input(output, inputs.clone())?;
    not_an_input(&partial_path(output), inputs)?;
    match check_output(output, existing) {
        Err(crate::Error::Io { path, source, .. })
            if source.kind() == std::io::ErrorKind::AlreadyExists =>
        {
            bail!(
                "the output {} exists; pass --force to replace it",
                path.display()
            )
        }
        result => Ok(result?),
    }
}

/// Fails unless `dir` is a directory or does not exist yet.
pub fn check_out_dir(dir: &Path) -> Result<()> {
    match std::fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(meta) => bail!(
            "the output directory {} is {}, not a directory",
            dir.display(),
            if meta.is_file() {
                "a file"
            } else {
                "a special file"
            }
        ),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => bail!("cannot use the output directory {}: {e}", dir.display()),
    }
}

/// Fails if `output` is one of `inputs` (the same file, however named or
/// linked), so that an output never overwrites an input.
fn not_an_input<'a>(output: &Path, inputs: impl IntoIterator<Item = &'a Path>) -> Result<()> {
    let Ok(out) = std::fs::metadata(output) else {
        return Ok(()); // does not exist yet
    };
    for input in inputs {
        if std::fs::metadata(input).is_ok_and(|i| same_file(&i, &out)) {
            bail!(
                "the output {} is the input {}; choose another output",
                output.display(),
                input.display()
            );
        }
    }
    Ok(())
}

#[cfg(unix)]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    (a.dev(), a.ino()) == (b.dev(), b.ino())
}

#[cfg(not(unix))]
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    // Without inode numbers: the same size and times, the best guess.
    a.len() == b.len() && a.modified().ok() == b.modified().ok()
}

/// Inputs by file identity, so that each of many outputs is checked
/// against the inputs it may be, not against all of them.
pub struct InputIds<'a> {
    #[cfg(unix)]
    ids: std::collections::HashMap<(u64, u64), Vec<&'a Path>>,
    #[cfg(not(unix))]
    all: Vec<&'a Path>,
}

impl<'a> InputIds<'a> {
    #[cfg(unix)]
    pub fn new(inputs: &[&'a Path]) -> Self {
        let mut ids: std::collections::HashMap<_, Vec<_>> = Default::default();
        for &input in inputs {
            if let Some(id) = file_id(input) {
                ids.entry(id).or_default().push(input);
            }
        }
        InputIds { ids }
    }

    /// The inputs that `output` or its `.partial` is.
    #[cfg(unix)]
    pub fn suspects(&self, output: &Path) -> Vec<&'a Path> {
        [output.to_owned(), partial_path(output)]
            .iter()
            .filter_map(|path| file_id(path))
            .filter_map(|id| self.ids.get(&id))
            .flatten()
            .copied()
            .collect()
    }

    #[cfg(not(unix))]
    pub fn new(inputs: &[&'a Path]) -> Self {
        InputIds {
            all: inputs.to_vec(),
        }
    }

    /// Without inode numbers: all of them.
    #[cfg(not(unix))]
    pub fn suspects(&self, _: &Path) -> Vec<&'a Path> {
        self.all.clone()
    }
}

#[cfg(unix)]
fn file_id(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(
            one_line("a\nerror: b\x1b[31mc\r\td é"),
            "a\\nerror: b\\u{1b}[31mc\\r\\td é"
        );
        assert_eq!(shown(Path::new("ep\n1.csv")), "ep\\n1.csv");
    }
}
