//! MP4 videos, encoded by an installed `ffmpeg` fed raw frames.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use super::{check_rate, check_same_size, finish_or_remove, write_error};
use crate::error::{Error, Result};
use crate::files::{create_partial, Existing, Partial};
use crate::render::{check_frame_size, Frame};

/// The MP4 frame rates accepted.
pub const MP4_FPS: std::ops::RangeInclusive<f64> = 1.0..=240.0;

/// The most of ffmpeg's standard error kept for an error message (its
/// end: ffmpeg says what failed last); the rest is read and dropped.
const FFMPEG_STDERR_KEPT: usize = 4096;

/// How often a stop check is asked while ffmpeg takes no input or has not
/// exited yet.
const STOP_CHECK_EVERY: Duration = Duration::from_millis(50);

/// How long, once ffmpeg has exited, its standard error may stay open (held
/// by a process it started) before the error message goes without the rest.
const FFMPEG_STDERR_GRACE: Duration = Duration::from_secs(1);

/// An MP4 video being written by an `ffmpeg` child process: frames are
/// piped to it one at a time and the file appears at its path on
/// [`finish`](Mp4Writer::finish), once ffmpeg has exited successfully.
/// ffmpeg writes `PATH.partial`; dropped unfinished, the writer stops
/// ffmpeg and removes it.
///
/// H.264 in `yuv420p` (what players expect) halves the colour resolution,
/// so a frame of an odd width or height is padded to even sides with one
/// black column or row.
pub struct Mp4Writer {
    /// ffmpeg and its standard input, until finished.
    child: Option<(Child, ChildStdin)>,
    /// The end of ffmpeg's standard error, read by a thread of its own
    /// (so that ffmpeg never blocks on a full pipe).
    stderr: Option<StderrTail>,
    program: PathBuf,
    path: PathBuf,
    partial: Partial,
    existing: Existing,
    size: (u32, u32),
    frames: usize,
    /// Whether the partial file was dealt with (put in place or removed).
    finished: bool,
}

impl Mp4Writer {
    /// Starts an MP4 of `width` x `height` frames shown at `fps` frames a
    /// second (within [`MP4_FPS`]), encoded by the program `ffmpeg` (a
    /// name looked up on `PATH`, or a path with a `/`).
    ///
    /// Errors: [`Error::OutputFormat`] when the program is not found
    /// (before any file is created), [`Error::RenderOption`] when `fps`
    /// is outside [`MP4_FPS`],
    /// [`Error::FrameSize`] for a side of 0 or over [`MAX_SIDE`](crate::render::MAX_SIDE), and
    /// [`Error::Io`] for the output or a program that cannot be started.
    pub fn create(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
        existing: Existing,
        ffmpeg: &Path,
    ) -> Result<Mp4Writer> {
        check_rate(fps, &MP4_FPS, "an MP4 here")?;
        check_frame_size(width, height)?;
        let program = find_ffmpeg(path, ffmpeg)?;
        let (file, partial) = create_partial(path, existing)?;
        // ffmpeg opens the partial by its name; the lock stays with
        // `partial`.
        drop(file);
        let mut command = Command::new(&program);
        command
            .args(["-hide_banner", "-loglevel", "error", "-nostdin"])
            .args(["-f", "rawvideo", "-pix_fmt", "rgb24"])
            .arg("-s")
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args(["-i", "-"]);
        if width % 2 == 1 || height % 2 == 1 {
            command.args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]);
        }
        command
            .args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
            .args(["-movflags", "+faststart", "-f", "mp4", "-y"])
            .arg(partial.path())
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = match command.spawn() {
            Ok(child) => child,
            Err(e) => {
                let error = Error::Io {
                    action: "start ffmpeg to write",
                    path: path.to_owned(),
                    source: std::io::Error::new(e.kind(), format!("{}: {e}", program.display())),
                };
                partial.remove();
                return Err(error);
            }
        };
        let stderr = child.stderr.take().map(StderrTail::read);
        let child = match child.stdin.take() {
            Some(stdin) => {
                // Frames are written without blocking, so that a stop can
                // be asked for while ffmpeg takes nothing (`add_until`).
                set_nonblocking(&stdin);
                Some((child, stdin))
            }
            None => {
                // Not reached: stdin was asked piped.
                let _ = child.kill();
                let _ = child.wait();
                partial.remove();
                return Err(Error::Io {
                    action: "start ffmpeg to write",
                    path: path.to_owned(),
                    source: std::io::Error::other("ffmpeg has no standard input"),
                });
            }
        };
        Ok(Mp4Writer {
            child,
            stderr,
            program,
            path: path.to_owned(),
            partial,
            existing,
            size: (width, height),
            frames: 0,
            finished: false,
        })
    }

    /// Pipes one frame (of the size the video was created with) to ffmpeg,
    /// waiting as long as ffmpeg takes to read it.
    ///
    /// Errors: [`Error::FrameSize`] for a frame of another size;
    /// [`Error::Io`] with ffmpeg's own message when it stopped early (the
    /// writer is then finished and nothing is left at its path).
    pub fn add(&mut self, frame: &Frame) -> Result<()> {
        self.add_until(frame, || false)
    }

    /// [`add`](Mp4Writer::add), asking `stop` every 50 ms while ffmpeg
    /// takes none of the frame: when it returns `true`, ffmpeg is killed
    /// and waited for, nothing is left at the path, and the error is
    /// [`Error::Stopped`]; so a hung ffmpeg stops with the run.
    pub fn add_until(&mut self, frame: &Frame, mut stop: impl FnMut() -> bool) -> Result<()> {
        check_same_size(frame, self.size, "this video's")?;
        let Some((_, stdin)) = self.child.as_mut() else {
            return Err(write_error(
                self.partial.path(),
                "the video was already finished",
            ));
        };
        match write_until(stdin, frame.rgb(), &mut stop) {
            Ok(true) => {}
            Ok(false) => {
                self.abandon();
                return Err(self.stopped("while ffmpeg took no input"));
            }
            Err(e) => {
                // ffmpeg stopped reading: its exit says why.
                let error = match self.end(&mut stop) {
                    Err(error) => error,
                    Ok(()) => write_error(self.partial.path(), e),
                };
                self.abandon();
                return Err(error);
            }
        }
        self.frames += 1;
        Ok(())
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Ends the input, waits for ffmpeg, and puts the video at its path.
    ///
    /// Errors: [`Error::Io`] with ffmpeg's exit status and standard error
    /// when it fails, or when it exits successfully without writing an MP4
    /// (a file that does not start with an `ftyp` box); nothing is left at
    /// the path then.
    pub fn finish(self) -> Result<PathBuf> {
        self.finish_until(|| false)
    }

    /// [`finish`](Mp4Writer::finish), asking `stop` every 50 ms until
    /// ffmpeg has exited: when it returns `true`, ffmpeg is killed and
    /// waited for, nothing is left at the path, and the error is
    /// [`Error::Stopped`].
    pub fn finish_until(mut self, mut stop: impl FnMut() -> bool) -> Result<PathBuf> {
        let result = self.end(&mut stop).and_then(|()| self.check_is_mp4());
        self.finished = true;
        finish_or_remove(result, &self.partial, &self.path, self.existing)?;
        Ok(self.path.clone())
    }

    /// The error of a video stopped on request.
    fn stopped(&self, when: &str) -> Error {
        Error::Stopped {
            what: format!(
                "writing {} after {} frames, {when}; ffmpeg was stopped and no file was written",
                self.path.display(),
                self.frames
            ),
        }
    }

    /// Closes ffmpeg's input and waits for it, asking `stop` meanwhile:
    /// `Ok` if it succeeded.
    fn end(&mut self, stop: &mut dyn FnMut() -> bool) -> Result<()> {
        let Some((mut child, stdin)) = self.child.take() else {
            return Err(write_error(
                self.partial.path(),
                "the video was already finished",
            ));
        };
        // EOF: ffmpeg writes the rest and exits.
        drop(stdin);
        let status = match wait_until(&mut child, stop) {
            Ok(None) => {
                let _ = child.kill();
                let _ = child.wait();
                return Err(self.stopped("while ffmpeg finished"));
            }
            Ok(Some(status)) => Ok(status),
            Err(e) => Err(e),
        };
        let stderr = self.stderr.take().map(StderrTail::end).unwrap_or_default();
        let status = status.map_err(|e| write_error(self.partial.path(), e))?;
        if status.success() {
            return Ok(());
        }
        let text = String::from_utf8_lossy(&stderr);
        let text = text.trim();
        // The end of a long message: ffmpeg says what failed last.
        let start = text
            .char_indices()
            .map(|(i, _)| i)
            .find(|&i| text.len() - i <= FFMPEG_STDERR_KEPT)
            .unwrap_or(text.len());
        let said = if text.is_empty() {
            "and said nothing".to_owned()
        } else {
            format!("saying: {}", &text[start..])
        };
        Err(write_error(
            self.partial.path(),
            format!("{} exited with {status}, {said}", self.program.display()),
        ))
    }

    /// Fails unless what ffmpeg wrote starts as an MP4 does, with an
    /// `ftyp` box (a size, then `ftyp`): an ffmpeg that exits 0 having
    /// written nothing or a few bytes made no video.
    fn check_is_mp4(&self) -> Result<()> {
        let path = self.partial.path();
        let file = std::fs::File::open(path).map_err(|e| write_error(path, e))?;
        let size = file.metadata().map_err(|e| write_error(path, e))?.len();
        let mut start = Vec::with_capacity(8);
        file.take(8)
            .read_to_end(&mut start)
            .map_err(|e| write_error(path, e))?;
        if start.get(4..8) == Some(&b"ftyp"[..]) {
            return Ok(());
        }
        Err(write_error(
            path,
            format!(
                "{} exited successfully but wrote {size} bytes that are not an MP4 (one starts \
                 with an ftyp box)",
                self.program.display()
            ),
        ))
    }

    /// Stops ffmpeg if it runs and removes the partial file.
    fn abandon(&mut self) {
        if let Some((mut child, stdin)) = self.child.take() {
            drop(stdin);
            let _ = child.kill();
            let _ = child.wait();
        }
        self.stderr = None;
        if !self.finished {
            let _ = std::fs::remove_file(self.partial.path());
            self.finished = true;
        }
    }
}

/// Makes writes to `stdin` return at once when the pipe is full.
fn set_nonblocking(stdin: &ChildStdin) {
    let fd = stdin.as_raw_fd();
    // SAFETY: fcntl on a descriptor this process owns (the pipe to the
    // child), reading and setting its status flags only. Should it fail
    // the pipe stays blocking: writes then wait, as they did before.
    unsafe {
        let flags = libc::fcntl(fd, libc::F_GETFL);
        if flags >= 0 {
            libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK);
        }
    }
}

/// Writes all of `bytes` to `stdin`, asking `stop` every
/// [`STOP_CHECK_EVERY`] while the pipe takes nothing: `Ok(true)` when all
/// is written, `Ok(false)` when `stop` said to stop.
fn write_until(
    mut stdin: &ChildStdin,
    mut bytes: &[u8],
    stop: &mut dyn FnMut() -> bool,
) -> std::io::Result<bool> {
    use std::io::ErrorKind;
    while !bytes.is_empty() {
        match stdin.write(bytes) {
            Ok(0) => return Err(ErrorKind::WriteZero.into()),
            Ok(n) => bytes = &bytes[n..],
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                let mut ready = libc::pollfd {
                    fd: stdin.as_raw_fd(),
                    events: libc::POLLOUT,
                    revents: 0,
                };
                let timeout = STOP_CHECK_EVERY.as_millis() as libc::c_int;
                // SAFETY: one valid pollfd, on the stack for the call.
                let n = unsafe { libc::poll(&mut ready, 1, timeout) };
                if n == 0 && stop() {
                    return Ok(false);
                }
            }
            Err(e) => return Err(e),
        }
    }
    Ok(true)
}

/// Waits for `child` to exit, asking `stop` every [`STOP_CHECK_EVERY`]:
/// `None` when `stop` said to stop first.
fn wait_until(
    child: &mut Child,
    stop: &mut dyn FnMut() -> bool,
) -> std::io::Result<Option<ExitStatus>> {
    let mut next_check = Instant::now() + STOP_CHECK_EVERY;
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(Some(status));
        }
        if Instant::now() >= next_check {
            if stop() {
                return Ok(None);
            }
            next_check = Instant::now() + STOP_CHECK_EVERY;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

impl Drop for Mp4Writer {
    fn drop(&mut self) {
        self.abandon();
    }
}

/// The last [`FFMPEG_STDERR_KEPT`] bytes of a child's standard error, read
/// to its end by a thread, so that a child writing without end costs no
/// more memory than that.
struct StderrTail {
    tail: Arc<Mutex<VecDeque<u8>>>,
    /// Disconnected when the reading thread has seen the end.
    done: mpsc::Receiver<()>,
}

impl StderrTail {
    fn read(mut pipe: impl Read + Send + 'static) -> StderrTail {
        let tail = Arc::new(Mutex::new(VecDeque::with_capacity(FFMPEG_STDERR_KEPT)));
        let (sender, done) = mpsc::channel::<()>();
        let kept = Arc::clone(&tail);
        std::thread::spawn(move || {
            let _sender = sender;
            let mut chunk = [0u8; 8192];
            loop {
                let n = match pipe.read(&mut chunk) {
                    Ok(0) => break,
                    Ok(n) => n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                    Err(_) => break,
                };
                let mut tail = kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
                tail.extend(&chunk[..n]);
                let over = tail.len().saturating_sub(FFMPEG_STDERR_KEPT);
                tail.drain(..over);
            }
        });
        StderrTail { tail, done }
    }

    /// What was read once the child's standard error closed, or once
    /// [`FFMPEG_STDERR_GRACE`] has passed (a process the child started may
    /// hold it open; the thread then reads on, detached, until it closes).
    fn end(self) -> Vec<u8> {
        let _ = self.done.recv_timeout(FFMPEG_STDERR_GRACE);
        let tail = self
            .tail
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        tail.iter().copied().collect()
    }
}

/// The ffmpeg `program` to run for `out`: a path as given, or a name found
/// on `PATH`.
pub(super) fn find_ffmpeg(out: &Path, program: &Path) -> Result<PathBuf> {
    use std::os::unix::ffi::OsStrExt;
    use std::os::unix::fs::PermissionsExt;
    let runnable = |p: &Path| {
        p.metadata()
            .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
    };
    let is_path = program.as_os_str().as_bytes().contains(&b'/');
    let found = if is_path {
        runnable(program).then(|| program.to_owned())
    } else if program.as_os_str().is_empty() {
        None
    } else {
        std::env::var_os("PATH").and_then(|dirs| {
            std::env::split_paths(&dirs)
                .map(|dir| dir.join(program))
                .find(|p| runnable(p))
        })
    };
    found.ok_or_else(|| Error::OutputFormat {
        path: out.to_owned(),
        reason: format!(
            "an .mp4 is encoded by ffmpeg, and {} {}: install ffmpeg (Debian: \
             apt-get install ffmpeg), or write a .gif (an animation) or a .png (one frame)",
            program.display(),
            if is_path {
                "is not an executable file"
            } else {
                "was not found on PATH"
            }
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `len` bytes counting up from 0 (mod 251), a chunk at a time.
    struct Flood {
        len: usize,
        at: usize,
    }

    impl Read for Flood {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            let n = buf.len().min(self.len - self.at);
            for (i, b) in buf[..n].iter_mut().enumerate() {
                *b = ((self.at + i) % 251) as u8;
            }
            self.at += n;
            Ok(n)
        }
    }

    #[test]
    fn a_flood_of_stderr_keeps_only_its_end() {
        let len = 16 << 20;
        let tail = StderrTail::read(Flood { len, at: 0 });
        // Read to the end (the sender is dropped then) ...
        assert!(tail.done.recv().is_err());
        // ... in a buffer that never grew past a few chunks.
        let capacity = tail.tail.lock().unwrap().capacity();
        assert!(capacity < 64 << 10, "{capacity} bytes");
        let got = tail.end();
        let want: Vec<u8> = (len - FFMPEG_STDERR_KEPT..len)
            .map(|i| (i % 251) as u8)
            .collect();
        assert_eq!(got, want);
        let short = StderrTail::read(Flood { len: 10, at: 0 }).end();
        assert_eq!(short, (0..10).collect::<Vec<u8>>());
    }
}
