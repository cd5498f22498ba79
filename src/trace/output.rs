//! What an output may replace at its path, its `.partial` file, and
//! putting a finished output in place.

use std::fs::File;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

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

/// `T.csv` -> `T.csv.partial`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::Replay;
    use crate::trace::testing::{arm, scratch};
    use crate::trace::{Trace, TraceWriter};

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
}
