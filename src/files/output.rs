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

/// The `.partial` file of an output this run is writing, and the lock
/// that makes it this run's alone.
///
/// The lock is an advisory `flock` on the file, held by a handle of its
/// own for as long as the `Partial` lives (the writer's handle may be
/// closed first). Another run that tries to write the same output finds
/// the lock taken and stops before it writes anything; a `.partial` whose
/// run was killed holds no lock and is taken over (emptied). The finished
/// file is put in place while the lock is still held, so no other run can
/// take it over in between.
#[derive(Debug)]
pub(crate) struct Partial {
    path: PathBuf,
    /// Held for its lock, released when the `Partial` is dropped.
    _lock: File,
}

impl Partial {
    /// The `.partial` file's path.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Renames the complete partial to `path`, replacing only what
    /// `existing` allows there now.
    pub(crate) fn put_in_place(&self, path: &Path, existing: Existing) -> Result<()> {
        let io = |source| Error::Io {
            action: "put the finished output in place at",
            path: path.to_owned(),
            source,
        };
        check_target(path, existing, "put the finished output in place at")?;
        if existing == Existing::Refuse {
            // A link fails if anything appeared at `path` since the check.
            match std::fs::hard_link(&self.path, path) {
                Ok(()) => {
                    let _ = std::fs::remove_file(&self.path);
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => return Err(io(e)),
                // No hard links on this file system: the check above stands.
                Err(_) => {}
            }
        }
        std::fs::rename(&self.path, path).map_err(io)
    }

    /// Removes the partial (an output that failed before it held anything
    /// worth keeping), then releases its lock.
    pub(crate) fn remove(self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// How often [`create_partial`] tries again when the `.partial` it locked
/// was moved away meanwhile (its run finished).
const TAKE_TRIES: usize = 8;

/// Creates and locks `path.partial` for an output at `path` (after
/// [`check_output`]): a new file, or a regular one left by a run that no
/// longer holds it, emptied. Returns the handle to write through and the
/// [`Partial`] that keeps the lock.
///
/// Errors: [`Error::Io`] naming the `.partial`, with a
/// [`ResourceBusy`](std::io::ErrorKind::ResourceBusy) cause when another
/// run is writing the same output now; nothing is written then.
pub(crate) fn create_partial(path: &Path, existing: Existing) -> Result<(File, Partial)> {
    check_output(path, existing)?;
    let partial = partial_path(path);
    let io = |source| Error::Io {
        action: "create",
        path: partial.clone(),
        source,
    };
    for _ in 0..TAKE_TRIES {
        let file = match File::options().write(true).create_new(true).open(&partial) {
            Ok(file) => file,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                match open_left_partial(&partial).map_err(io)? {
                    Some(file) => file,
                    None => continue,
                }
            }
            Err(e) => return Err(io(e)),
        };
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                return Err(io(std::io::Error::new(
                    std::io::ErrorKind::ResourceBusy,
                    format!(
                        "another run is writing {} now (it holds this file); \
                         wait for it to finish or write elsewhere",
                        path.display()
                    ),
                )))
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(io(e)),
        }
        if !names_file(&partial, &file).map_err(io)? {
            continue;
        }
        file.set_len(0).map_err(io)?;
        let lock = file.try_clone().map_err(io)?;
        return Ok((
            file,
            Partial {
                path: partial,
                _lock: lock,
            },
        ));
    }
    Err(io(std::io::Error::other(
        "other runs kept replacing it; try again",
    )))
}

/// Opens the regular `.partial` an earlier run left, without following a
/// link or waiting on a FIFO that took its place; `None` if it is gone.
fn open_left_partial(partial: &Path) -> std::io::Result<Option<File>> {
    use std::os::unix::fs::OpenOptionsExt;
    let file = match File::options()
        .write(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(partial)
    {
        Ok(file) => file,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    if !file.metadata()?.is_file() {
        return Err(std::io::Error::other(
            "it is not a regular file, and is never replaced",
        ));
    }
    Ok(Some(file))
}

/// Whether `path` still names the file `file` is open on.
fn names_file(path: &Path, file: &File) -> std::io::Result<bool> {
    use std::os::unix::fs::MetadataExt;
    let open = file.metadata()?;
    match std::fs::symlink_metadata(path) {
        Ok(now) => Ok(now.dev() == open.dev() && now.ino() == open.ino()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(e),
    }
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
    use crate::testing::{arm, scratch};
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
        let made = {
            // A child process holds copies of this process's descriptors
            // (locks included) until it execs: not while writers race.
            let _alone = crate::testing::SPAWNING.lock();
            std::process::Command::new("mkfifo").arg(&fifo).status()
        };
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
            TraceWriter::create(&path, &sim, replay.cmd_columns(), Existing::Refuse).unwrap();
        replay.run(&mut sim, [[0.0; 7]], &mut writer).unwrap();
        std::fs::write(&path, "appeared\n").unwrap();
        let error = writer.finish().unwrap_err();
        assert!(error.chain().contains("exists"), "{}", error.chain());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "appeared\n");
        let kept = Trace::read(&partial_path(&path)).unwrap();
        assert_eq!(kept.rows.len(), control.substeps());
        assert_eq!(std::fs::read_to_string(&link).unwrap(), "mine\n");
    }
}

/// The output protocol under two writers of one path, interleaved at
/// random, some killed (dropped unfinished, as a killed process leaves its
/// file): a run never writes through another's `.partial`, and the file at
/// the path is always what the last run that finished wrote, whole.
#[cfg(test)]
mod concurrent_writers {
    use std::io::Write;

    use proptest::prelude::*;

    use super::*;
    use crate::testing::scratch;

    #[derive(Debug, Clone, Copy)]
    enum Op {
        Start(usize),
        Write(usize),
        Finish(usize),
        Kill(usize),
    }

    fn op() -> impl Strategy<Value = Op> {
        (0..4usize, 0..2usize).prop_map(|(kind, w)| match kind {
            0 => Op::Start(w),
            1 => Op::Write(w),
            2 => Op::Finish(w),
            _ => Op::Kill(w),
        })
    }

    /// A writer in the middle of its output: its handle, its partial and
    /// what it wrote.
    struct Running {
        file: File,
        partial: Partial,
        text: String,
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]
        #[test]
        fn two_writers_never_mix(ops in proptest::collection::vec(op(), 1..40), force in any::<bool>()) {
            // No child process may hold a copy of a lock meanwhile.
            let _alone = crate::testing::SPAWNING.lock();
            let existing = if force { Existing::ReplaceFile } else { Existing::Refuse };
            let dir = scratch("concurrent");
            let path = dir.join("out.csv");
            let mut writers: [Option<Running>; 2] = [None, None];
            // What the last run that finished put at the path.
            let mut finished: Option<String> = None;
            let mut rows = 0;
            for op in ops {
                match op {
                    Op::Start(w) if writers[w].is_none() => {
                        let other = writers[1 - w].as_ref().map(|r| r.text.clone());
                        let refused = !force && finished.is_some();
                        match create_partial(&path, existing) {
                            Ok((file, partial)) => {
                                prop_assert!(other.is_none() && !refused, "two runs hold one output");
                                writers[w] = Some(Running { file, partial, text: String::new() });
                            }
                            Err(Error::Io { source, .. }) => {
                                let busy = source.kind() == std::io::ErrorKind::ResourceBusy;
                                let exists = source.kind() == std::io::ErrorKind::AlreadyExists;
                                prop_assert!((busy && other.is_some()) || (exists && refused), "{source}");
                            }
                            Err(e) => prop_assert!(false, "{e}"),
                        }
                        if let Some(text) = other {
                            let on_disk = std::fs::read_to_string(partial_path(&path)).unwrap();
                            prop_assert_eq!(on_disk, text, "the running writer's partial is untouched");
                        }
                    }
                    Op::Write(w) => {
                        if let Some(r) = writers[w].as_mut() {
                            rows += 1;
                            let row = format!("writer {w} row {rows}\n");
                            r.file.write_all(row.as_bytes()).unwrap();
                            r.text.push_str(&row);
                        }
                    }
                    Op::Finish(w) => {
                        if let Some(r) = writers[w].take() {
                            let result = r.partial.put_in_place(&path, existing);
                            match (&result, existing, &finished) {
                                (Ok(()), _, _) => finished = Some(r.text.clone()),
                                (Err(_), Existing::Refuse, Some(_)) => {}
                                (Err(e), _, _) => prop_assert!(false, "{e}"),
                            }
                        }
                    }
                    Op::Kill(w) => writers[w] = None,
                    Op::Start(_) => {}
                }
                let at_path = std::fs::read_to_string(&path).ok();
                prop_assert_eq!(&at_path, &finished);
            }
        }
    }
}
