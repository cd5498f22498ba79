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

/// An error and its causes on one line, as the command line prints them
/// (anyhow's `{:#}`, control characters escaped), with the command
/// line's own way added where the library's message names only the
/// library's: `--allow-dropped-contacts` next to
/// `MjSim::set_allow_dropped_contacts`, `--arena` next to
/// `MjModel::set_arena`, `--time` after a time given for an animation,
/// `mjcontrol adapt` for `mjcontrol::adapt::adapt_file`.
pub fn error_line(error: &anyhow::Error) -> String {
    one_line(&error_text(error))
}

/// [`error_line`] before its control characters are escaped.
pub fn error_text(error: &anyhow::Error) -> String {
    let causes: Vec<String> = error.chain().map(with_flags).collect();
    causes.join(": ")
}

/// One error's message, with the command line's flags added.
fn with_flags(error: &(dyn std::error::Error + 'static)) -> String {
    use crate::error::RenderOption;
    use crate::Error;
    match crate_error(error) {
        Some(Error::DroppedPhysics { warning, time, .. }) => format!(
            "MuJoCo dropped physics in the step from time {time}: {} (or accept dropped \
             contacts: MjSim::set_allow_dropped_contacts, --allow-dropped-contacts on the \
             command line)",
            arena_flag(warning)
        ),
        Some(Error::RenderOption {
            option: option @ RenderOption::AnimationTime(_),
            reason,
        }) => format!("{option} (--time): {reason}"),
        Some(Error::NewerMjcf {
            origin, construct, ..
        }) => format!(
            "{origin} uses <{} {}>, which MuJoCo {} introduced and MuJoCo 2.2.2 does not read; \
             `mjcontrol adapt IN.xml OUT.xml` rewrites it for 2.2.2",
            construct.element, construct.attribute, construct.since
        ),
        _ => error.to_string(),
    }
}

/// The crate's error that `error` is or shows through `#[error(transparent)]`.
fn crate_error<'a>(error: &'a (dyn std::error::Error + 'static)) -> Option<&'a crate::Error> {
    use crate::episodes::PoolError;
    use crate::replay::TraceRunError;
    if let Some(e) = error.downcast_ref::<crate::Error>() {
        return Some(e);
    }
    match error.downcast_ref::<TraceRunError>() {
        Some(TraceRunError::Trace(e)) => return Some(e),
        Some(_) => return None,
        None => {}
    }
    match error.downcast_ref::<PoolError>() {
        Some(PoolError::Options(e) | PoolError::Manifest(e)) => Some(e),
        _ => None,
    }
}

/// A warning of a full buffer ([`crate::sim::WarningKind`]) with `--arena`
/// beside `MjModel::set_arena`.
fn arena_flag(warning: &str) -> String {
    warning.replace("(MjModel::set_arena)", "(--arena, MjModel::set_arena)")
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
    fn the_command_line_adds_its_flags_to_the_library_s_words() {
        use crate::error::RenderOption;
        let dropped = crate::Error::DroppedPhysics {
            warning: "contact buffer full (3 contacts), contacts were dropped; raise nconmax in \
                      the model's <size> or the arena (MjModel::set_arena)"
                .to_owned(),
            attribute: "nconmax",
            time: 0.25,
        };
        let wrapped = anyhow::Error::new(dropped).context("replay failed at policy step 2");
        assert_eq!(
            error_line(&wrapped),
            "replay failed at policy step 2: MuJoCo dropped physics in the step from time 0.25: \
             contact buffer full (3 contacts), contacts were dropped; raise nconmax in the \
             model's <size> or the arena (--arena, MjModel::set_arena) (or accept dropped \
             contacts: MjSim::set_allow_dropped_contacts, --allow-dropped-contacts on the \
             command line)"
        );
        let timed = crate::Error::RenderOption {
            option: RenderOption::AnimationTime(1.5),
            reason: "a time picks the frame of a .png".to_owned(),
        };
        assert_eq!(
            error_line(&anyhow::Error::new(timed)),
            "time 1.5 (--time): a time picks the frame of a .png"
        );
        let png_time = crate::Error::RenderOption {
            option: RenderOption::Time(9.0),
            reason: "the trace t.csv covers times 0 to 1".to_owned(),
        };
        assert_eq!(
            error_line(&anyhow::Error::new(png_time)),
            "time 9: the trace t.csv covers times 0 to 1"
        );
    }

    #[test]
    fn control_characters_are_escaped_and_the_rest_kept() {
        assert_eq!(
            one_line("a\nerror: b\x1b[31mc\r\td é"),
            "a\\nerror: b\\u{1b}[31mc\\r\\td é"
        );
        assert_eq!(shown(Path::new("ep\n1.csv")), "ep\\n1.csv");
    }
}
