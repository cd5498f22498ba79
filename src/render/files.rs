//! Frames to files: a PNG of one frame, an animated GIF of many, an MP4
//! video of many (through an installed `ffmpeg`), and a trace rendered to
//! any of them ([`render_trace`], what `mjcontrol render` runs).
//!
//! Outputs are written to `PATH.partial` and renamed to `PATH` when
//! complete, as the trace writer does (see [`Existing`]); a failed or
//! abandoned output leaves nothing at `PATH`.

use std::fs::File;
use std::io::{BufWriter, Read, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::thread::JoinHandle;

use super::palette::Palette;
use super::{Camera, Frame, Renderer, MAX_SIDE};
use crate::error::{short_number, Error, Result};
use crate::files::{create_partial, Existing, Partial};
use crate::sim::{MjModel, MjSim};
use crate::trace::{TraceReader, TraceRow};

/// The GIF frame rates accepted: GIF delays are whole hundredths of a
/// second, and viewers slow down delays under 2 of them.
pub const GIF_FPS: std::ops::RangeInclusive<f64> = 1.0..=50.0;

/// An [`Error::Io`] writing `path`. An encoder's error that wraps an I/O
/// error (a full disk) becomes that I/O error, so that its cause is said
/// once, not once by the encoder and again as its source.
fn write_error(path: &Path, source: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> Error {
    let boxed = source.into();
    let source = match boxed.downcast::<std::io::Error>() {
        Ok(io) => *io,
        Err(other) => match other
            .source()
            .and_then(|s| s.downcast_ref::<std::io::Error>())
        {
            Some(io) => std::io::Error::new(io.kind(), io.to_string()),
            None => std::io::Error::other(other),
        },
    };
    Error::Io {
        action: "write",
        path: path.to_owned(),
        source,
    }
}

/// Writes `frame` as an 8-bit RGB PNG at `path`.
pub fn write_png(path: &Path, frame: &Frame, existing: Existing) -> Result<()> {
    let (file, partial) = create_partial(path, existing)?;
    let result =
        encode_png(BufWriter::new(file), frame).map_err(|e| write_error(partial.path(), e));
    finish_or_remove(result, &partial, path, existing)
}

fn encode_png(out: impl Write, frame: &Frame) -> std::result::Result<(), png::EncodingError> {
    let mut encoder = png::Encoder::new(out, frame.width(), frame.height());
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(frame.rgb())?;
    writer.finish()
}

/// Puts a complete `partial` in place, or removes it after a failure.
fn finish_or_remove(
    result: Result<()>,
    partial: &Partial,
    path: &Path,
    existing: Existing,
) -> Result<()> {
    let result = result.and_then(|()| partial.put_in_place(path, existing));
    if result.is_err() {
        let _ = std::fs::remove_file(partial.path());
    }
    result
}

/// An animated GIF being written: frames are added one at a time and the
/// file appears at its path on [`finish`](GifWriter::finish). Dropped
/// unfinished, it removes its partial file.
///
/// The GIF has one palette of 32 entries, learned from the first frame
/// (its colours exactly when it has at most 23, otherwise 23 by NeuQuant
/// and a few k-means steps)
/// with the 8 corners of the RGB cube added for colours first seen later;
/// each pixel is its nearest entry, without dithering. Each later frame
/// holds only the rectangle that changed from the picture shown so far,
/// its unchanged pixels transparent, and a pixel keeps its shown colour
/// while that is within an RGB distance of 8 of its own (so slow shading
/// does not flicker between neighbouring entries): a still scene costs a
/// few bytes a frame, and the demo's 80 frames of a moving floor 0.95 MB
/// where 256 colours a frame made 3.5 MB.
pub struct GifWriter {
    stage: Option<GifStage>,
    path: PathBuf,
    partial: Partial,
    existing: Existing,
    size: (u16, u16),
    delay: u16,
    frames: usize,
    /// The palette indices of the picture shown so far, and of the frame
    /// being added (kept to reuse their memory).
    shown: Vec<u8>,
    next: Vec<u8>,
    /// The pixels of the changed rectangle written for a frame.
    patch: Vec<u8>,
    /// Whether `finish` ran (and dealt with the partial file).
    finished: bool,
}

/// Where a [`GifWriter`] is: the header and palette wait for the first
/// frame, which the palette is learned from.
enum GifStage {
    Waiting(BufWriter<File>),
    Encoding(Palette, gif::Encoder<BufWriter<File>>),
}

impl GifWriter {
    /// Starts a looping GIF of `width` x `height` frames shown at `fps`
    /// frames a second (within [`GIF_FPS`]; the delay between frames is
    /// rounded to whole hundredths of a second).
    pub fn create(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
        existing: Existing,
    ) -> Result<GifWriter> {
        check_fps(fps)?;
        let size = match (u16::try_from(width), u16::try_from(height)) {
            (Ok(w), Ok(h)) => (w, h),
            _ => {
                return Err(Error::FrameSize {
                    width,
                    height,
                    reason: format!("a GIF is at most {0}x{0} pixels", u16::MAX),
                })
            }
        };
        let (file, partial) = create_partial(path, existing)?;
        Ok(GifWriter {
            stage: Some(GifStage::Waiting(BufWriter::new(file))),
            path: path.to_owned(),
            partial,
            existing,
            size,
            delay: (100.0 / fps).round() as u16,
            frames: 0,
            shown: Vec::new(),
            next: Vec::new(),
            patch: Vec::new(),
            finished: false,
        })
    }

    /// Appends one frame (of the size the GIF was created with).
    pub fn add(&mut self, frame: &Frame) -> Result<()> {
        let size = (frame.width(), frame.height());
        if size != (u32::from(self.size.0), u32::from(self.size.1)) {
            return Err(Error::FrameSize {
                width: size.0,
                height: size.1,
                reason: format!("this GIF's frames are {}x{}", self.size.0, self.size.1),
            });
        }
        let (mut palette, mut encoder) = match self.stage.take() {
            Some(GifStage::Encoding(palette, encoder)) => (palette, encoder),
            Some(GifStage::Waiting(out)) => {
                let palette = Palette::learn(frame.rgb());
                let encoder = start_gif(out, self.size, &palette)
                    .map_err(|e| write_error(self.partial.path(), e))?;
                (palette, encoder)
            }
            None => {
                return Err(write_error(
                    self.partial.path(),
                    "the GIF was already finished",
                ))
            }
        };
        let pixels = frame.rgb().len() / 3;
        self.next.resize(pixels, 0);
        palette.map(frame.rgb(), &mut self.next);
        if self.frames > 0 {
            palette.keep_near(frame.rgb(), &self.shown, &mut self.next);
        }
        let width = usize::from(self.size.0);
        let mut gif_frame = if self.frames == 0 {
            gif::Frame {
                width: self.size.0,
                height: self.size.1,
                buffer: std::borrow::Cow::Borrowed(&self.next[..]),
                ..gif::Frame::default()
            }
        } else {
            let (left, top, w, h) = changed_rect(&self.shown, &self.next, width)
                // Nothing changed: one transparent pixel keeps the frame's
                // time.
                .unwrap_or((0, 0, 1, 1));
            self.patch.clear();
            let transparent = palette.transparent();
            for y in top..top + h {
                let row = y * width + left..y * width + left + w;
                self.patch.extend(
                    self.shown[row.clone()]
                        .iter()
                        .zip(&self.next[row])
                        .map(|(&old, &new)| if old == new { transparent } else { new }),
                );
            }
            // The rectangle is within a frame of u16 sides.
            gif::Frame {
                left: left as u16,
                top: top as u16,
                width: w as u16,
                height: h as u16,
                transparent: Some(palette.transparent()),
                buffer: std::borrow::Cow::Borrowed(&self.patch[..]),
                ..gif::Frame::default()
            }
        };
        // Each frame is drawn over the picture so far.
        gif_frame.dispose = gif::DisposalMethod::Keep;
        gif_frame.delay = self.delay;
        let written = encoder.write_frame(&gif_frame);
        self.stage = Some(GifStage::Encoding(palette, encoder));
        written.map_err(|e| write_error(self.partial.path(), e))?;
        std::mem::swap(&mut self.shown, &mut self.next);
        self.frames += 1;
        Ok(())
    }

    /// Frames added so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Ends the GIF and puts it at its path.
    pub fn finish(mut self) -> Result<PathBuf> {
        let encoder = match self.stage.take() {
            Some(GifStage::Encoding(_, encoder)) => Ok(encoder),
            // No frame: a GIF of none, with the fixed colours.
            Some(GifStage::Waiting(out)) => start_gif(out, self.size, &Palette::fixed()),
            None => Err(gif::EncodingError::from(std::io::Error::other(
                "the GIF was already finished",
            ))),
        };
        let result = encoder
            .and_then(|encoder| Ok(encoder.into_inner()?))
            .and_then(|mut out| Ok(out.flush()?))
            .map_err(|e| write_error(self.partial.path(), e));
        self.finished = true;
        finish_or_remove(result, &self.partial, &self.path, self.existing)?;
        Ok(self.path.clone())
    }
}

impl Drop for GifWriter {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_file(self.partial.path());
        }
    }
}

/// Writes a looping GIF's header with `palette` as its global one.
fn start_gif(
    out: BufWriter<File>,
    size: (u16, u16),
    palette: &Palette,
) -> std::result::Result<gif::Encoder<BufWriter<File>>, gif::EncodingError> {
    let mut encoder = gif::Encoder::new(out, size.0, size.1, &palette.table())?;
    encoder.set_repeat(gif::Repeat::Infinite)?;
    Ok(encoder)
}

/// The smallest rectangle `(left, top, width, height)` holding every pixel
/// that differs between `old` and `new` (rows of `width`), or `None`.
fn changed_rect(old: &[u8], new: &[u8], width: usize) -> Option<(usize, usize, usize, usize)> {
    let rows = || old.chunks_exact(width).zip(new.chunks_exact(width));
    let top = rows().position(|(a, b)| a != b)?;
    let bottom = rows().rposition(|(a, b)| a != b).unwrap_or(top);
    let (mut left, mut right) = (width, 0);
    for (a, b) in rows().skip(top).take(bottom + 1 - top) {
        if let Some(l) = a.iter().zip(b).position(|(x, y)| x != y) {
            left = left.min(l);
            // A row that differs has a last differing pixel too.
            let r = a.iter().zip(b).rposition(|(x, y)| x != y).unwrap_or(l);
            right = right.max(r);
        }
    }
    Some((left, top, right + 1 - left, bottom + 1 - top))
}

fn check_fps(fps: f64) -> Result<()> {
    if GIF_FPS.contains(&fps) {
        Ok(())
    } else {
        Err(Error::Incompatible {
            element: format!("frame rate {fps}"),
            reason: format!(
                "a GIF plays {} to {} frames a second",
                GIF_FPS.start(),
                GIF_FPS.end()
            ),
        })
    }
}

/// The MP4 frame rates accepted.
pub const MP4_FPS: std::ops::RangeInclusive<f64> = 1.0..=240.0;

/// The most of ffmpeg's standard error kept for an error message.
const FFMPEG_STDERR_KEPT: usize = 4096;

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
    /// The thread that reads ffmpeg's standard error (so that it never
    /// blocks on a full pipe), and returns its end.
    stderr: Option<JoinHandle<Vec<u8>>>,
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
    /// Errors: [`Error::Incompatible`] when the program is not found
    /// (before any file is created) or `fps` is outside [`MP4_FPS`],
    /// [`Error::FrameSize`] for a side of 0 or over [`MAX_SIDE`], and
    /// [`Error::Io`] for the output or a program that cannot be started.
    pub fn create(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
        existing: Existing,
        ffmpeg: &Path,
    ) -> Result<Mp4Writer> {
        check_mp4_fps(fps)?;
        if !(1..=MAX_SIDE).contains(&width) || !(1..=MAX_SIDE).contains(&height) {
            return Err(Error::FrameSize {
                width,
                height,
                reason: format!("width and height must each be 1 to {MAX_SIDE} pixels"),
            });
        }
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
        let stderr = child.stderr.take().map(|mut pipe| {
            std::thread::spawn(move || {
                let mut text = Vec::new();
                let _ = pipe.read_to_end(&mut text);
                text
            })
        });
        let child = match child.stdin.take() {
            Some(stdin) => Some((child, stdin)),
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

    /// Pipes one frame (of the size the video was created with) to ffmpeg.
    ///
    /// Errors: [`Error::FrameSize`] for a frame of another size;
    /// [`Error::Io`] with ffmpeg's own message when it stopped early (the
    /// writer is then finished and nothing is left at its path).
    pub fn add(&mut self, frame: &Frame) -> Result<()> {
        let size = (frame.width(), frame.height());
        if size != self.size {
            return Err(Error::FrameSize {
                width: size.0,
                height: size.1,
                reason: format!("this video's frames are {}x{}", self.size.0, self.size.1),
            });
        }
        let Some((_, stdin)) = self.child.as_mut() else {
            return Err(write_error(
                self.partial.path(),
                "the video was already finished",
            ));
        };
        if let Err(e) = stdin.write_all(frame.rgb()) {
            // ffmpeg stopped reading: its exit says why.
            let error = match self.end() {
                Err(error) => error,
                Ok(()) => write_error(self.partial.path(), e),
            };
            self.abandon();
            return Err(error);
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
    /// when it fails; nothing is left at the path then.
    pub fn finish(mut self) -> Result<PathBuf> {
        let result = self.end();
        self.finished = true;
        finish_or_remove(result, &self.partial, &self.path, self.existing)?;
        Ok(self.path.clone())
    }

    /// Closes ffmpeg's input and waits for it: `Ok` if it succeeded.
    fn end(&mut self) -> Result<()> {
        let Some((mut child, stdin)) = self.child.take() else {
            return Err(write_error(
                self.partial.path(),
                "the video was already finished",
            ));
        };
        // EOF: ffmpeg writes the rest and exits.
        drop(stdin);
        let status = child.wait();
        let stderr = self
            .stderr
            .take()
            .and_then(|thread| thread.join().ok())
            .unwrap_or_default();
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

    /// Stops ffmpeg if it runs and removes the partial file.
    fn abandon(&mut self) {
        if let Some((mut child, stdin)) = self.child.take() {
            drop(stdin);
            let _ = child.kill();
            let _ = child.wait();
        }
        if let Some(thread) = self.stderr.take() {
            let _ = thread.join();
        }
        if !self.finished {
            let _ = std::fs::remove_file(self.partial.path());
            self.finished = true;
        }
    }
}

impl Drop for Mp4Writer {
    fn drop(&mut self) {
        self.abandon();
    }
}

/// The ffmpeg `program` to run for `out`: a path as given, or a name found
/// on `PATH`.
fn find_ffmpeg(out: &Path, program: &Path) -> Result<PathBuf> {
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
    found.ok_or_else(|| Error::Incompatible {
        element: format!("output {}", out.display()),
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

fn check_mp4_fps(fps: f64) -> Result<()> {
    if MP4_FPS.contains(&fps) {
        Ok(())
    } else {
        Err(Error::Incompatible {
            element: format!("frame rate {fps}"),
            reason: format!(
                "an MP4 here plays {} to {} frames a second",
                MP4_FPS.start(),
                MP4_FPS.end()
            ),
        })
    }
}

/// What [`render_trace`] draws and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Where the frames are seen from.
    pub camera: Camera,
    /// GIF or MP4 frames per simulated second.
    pub fps: f64,
    /// The time of a PNG's frame (default: the trace's last row).
    pub time: Option<f64>,
    /// What the output may replace.
    pub existing: Existing,
    /// The program that encodes an `.mp4`: a name looked up on `PATH`
    /// (default `ffmpeg`), or a path (with a `/`). It is given the frames
    /// as raw RGB on its standard input and writes H.264 (`libx264`,
    /// `yuv420p`).
    pub ffmpeg: PathBuf,
}

impl Default for RenderOptions {
    /// 480 x 360 at 10 frames a second from the free camera, the
    /// command line's defaults.
    fn default() -> RenderOptions {
        RenderOptions {
            width: 480,
            height: 360,
            camera: Camera::default(),
            fps: 10.0,
            time: None,
            existing: Existing::Refuse,
            ffmpeg: PathBuf::from("ffmpeg"),
        }
    }
}

/// The kinds of file [`render_trace`] writes, from the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// `.gif`: an animation of the whole trace.
    Gif,
    /// `.mp4`: a video of the whole trace (H.264, through ffmpeg).
    Mp4,
    /// `.png`: one frame.
    Png,
}

impl OutputKind {
    /// The kind of `path`, from its extension (either case).
    pub fn of(path: &Path) -> Result<OutputKind> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("gif") => Ok(OutputKind::Gif),
            Some("mp4") => Ok(OutputKind::Mp4),
            Some("png") => Ok(OutputKind::Png),
            _ => Err(Error::Incompatible {
                element: format!("output {}", path.display()),
                reason: "the output must end in .gif (an animation), .mp4 (a video, \
                         through ffmpeg) or .png (one frame)"
                    .into(),
            }),
        }
    }
}

/// What [`render_trace`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderSummary {
    /// The file written.
    pub path: PathBuf,
    /// Frames rendered.
    pub frames: usize,
    /// The trace times of the first and last frame.
    pub times: (f64, f64),
    /// The last warning MuJoCo gave while rendering ([`Renderer::warning`]),
    /// e.g. that the scene had room for fewer geoms than the model has.
    pub warning: Option<String>,
}

/// The times and count of a trace's rows, read in one pass before
/// rendering (so that the frames to come are known).
#[derive(Debug, Clone, Copy)]
struct TraceSpan {
    first: f64,
    last: f64,
}

fn trace_span(model: &MjModel, trace: &Path) -> Result<TraceSpan> {
    let mut reader = open_for(model, trace)?;
    let mut row = TraceRow::default();
    let mut span: Option<TraceSpan> = None;
    while reader.read_row(&mut row)? {
        let n = reader.rows_read();
        if !row.time.is_finite() {
            return Err(Error::NonFinite {
                what: format!("{}: the time of row {n}", trace.display()),
                index: 0,
                value: row.time,
            });
        }
        match &mut span {
            None => {
                span = Some(TraceSpan {
                    first: row.time,
                    last: row.time,
                })
            }
            Some(s) if row.time < s.last => {
                return Err(Error::Incompatible {
                    element: format!("trace {}", trace.display()),
                    reason: format!(
                        "its time goes back at row {n} ({} after {}); render one run's trace",
                        row.time, s.last
                    ),
                })
            }
            Some(s) => s.last = row.time,
        }
    }
    span.ok_or_else(|| no_rows(trace))
}

fn no_rows(trace: &Path) -> Error {
    Error::Incompatible {
        element: format!("trace {}", trace.display()),
        reason: "it has no rows to render".into(),
    }
}

/// Opens `trace` and checks that its columns fit `model`.
fn open_for(model: &MjModel, trace: &Path) -> Result<TraceReader> {
    let reader = TraceReader::open(trace)?;
    let shape = (reader.nq(), reader.nv(), reader.nu());
    let model_shape = (model.nq(), model.nv(), model.nu());
    if shape != model_shape {
        return Err(Error::TraceShape {
            path: trace.display().to_string(),
            trace: shape,
            model: model_shape,
        });
    }
    Ok(reader)
}

/// The number of animation frames for a trace spanning `span` at `fps`:
/// one at the first row's time and one every `1/fps` seconds after it, up
/// to the last row's.
fn gif_frame_count(trace: &Path, span: TraceSpan, fps: f64) -> Result<usize> {
    let frames = ((span.last - span.first) * fps + FRAME_SLACK).floor() + 1.0;
    if frames > MAX_GIF_FRAMES as f64 {
        return Err(Error::Incompatible {
            element: format!(
                "an animation of {} at {fps} frames a second",
                trace.display()
            ),
            reason: format!(
                "the trace spans {} s, which would be {} frames; an animation (.gif or .mp4) \
                 here has at most {MAX_GIF_FRAMES}: lower the frame rate or render a shorter \
                 trace",
                short_number(span.last - span.first),
                short_number(frames)
            ),
        });
    }
    Ok(frames as usize)
}

/// The most frames a GIF or MP4 is given (an hour at 25 frames a second).
pub const MAX_GIF_FRAMES: usize = 90_000;

/// How early, in frames, a row may come and still be a frame's: keeps a
/// frame whose time is a row's despite rounding in the sum of timesteps.
const FRAME_SLACK: f64 = 1e-6;

/// Renders the states of a trace recorded on `model` to `out`: a GIF or
/// MP4 of the whole trace at `options.fps` frames per simulated second
/// (each frame is the first row at or after its time), or a PNG of the
/// row at `options.time` (the last row at or before it; default the last
/// row). No controller runs: each chosen row's `qpos` is set and
/// `mj_forward` computes the positions drawn. An MP4 is encoded by
/// `options.ffmpeg`.
///
/// `progress(done, total)` is called after each frame; returning
/// [`ControlFlow::Break`] stops a GIF or MP4 there with
/// [`Error::Stopped`], and no file is written.
///
/// Errors: those of [`Renderer::new`] and [`Renderer::render`], the
/// trace reader's, [`Error::TraceShape`] for a trace of another model,
/// [`Error::Incompatible`] for an output that is not `.gif`, `.mp4` or
/// `.png`, a frame rate outside [`GIF_FPS`] (or [`MP4_FPS`]), a time
/// outside the trace or a time given for an animation, no ffmpeg for an
/// MP4, and [`Error::Io`] for the output (with ffmpeg's message when it
/// fails). Nothing is left at `out` on error.
pub fn render_trace(
    model: &Arc<MjModel>,
    trace: &Path,
    out: &Path,
    options: &RenderOptions,
    mut progress: impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<RenderSummary> {
    let kind = OutputKind::of(out)?;
    if kind != OutputKind::Png {
        if kind == OutputKind::Gif {
            check_fps(options.fps)?;
        } else {
            check_mp4_fps(options.fps)?;
            // Before anything is rendered.
            find_ffmpeg(out, &options.ffmpeg)?;
        }
        if let Some(t) = options.time {
            return Err(Error::Incompatible {
                element: format!("time {t} (--time)"),
                reason: "a time picks the frame of a .png; a .gif or .mp4 shows the whole trace"
                    .into(),
            });
        }
    }
    crate::files::check_output(out, options.existing)?;
    let span = trace_span(model, trace)?;
    let frame_time = match (kind, options.time) {
        (OutputKind::Png, Some(t)) => {
            if !(span.first..=span.last).contains(&t) {
                return Err(Error::Incompatible {
                    element: format!("time {t}"),
                    reason: format!(
                        "the trace {} covers times {} to {}",
                        trace.display(),
                        span.first,
                        span.last
                    ),
                });
            }
            t
        }
        _ => span.last,
    };
    let mut sim = MjSim::new(Arc::clone(model))?;
    // Frames are drawn from qpos alone: contacts that mj_forward finds no
    // room for change no picture.
    sim.set_allow_dropped_contacts(true);
    let mut renderer = Renderer::new(model, options.width, options.height)?;
    let mut reader = open_for(model, trace)?;
    let mut row = TraceRow::default();
    let pose = |sim: &mut MjSim, row: &TraceRow| -> Result<()> {
        if let Some((index, &value)) = row.qpos.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: format!(
                    "{}: the qpos of the row at time {}",
                    trace.display(),
                    row.time
                ),
                index,
                value,
            });
        }
        sim.qpos_mut().copy_from_slice(&row.qpos);
        sim.forward()
    };

    match kind {
        OutputKind::Png => {
            // The last row at or before the frame's time.
            let (mut chosen, mut found) = (TraceRow::default(), false);
            while reader.read_row(&mut row)? && row.time <= frame_time {
                std::mem::swap(&mut chosen, &mut row);
                found = true;
            }
            if !found {
                // The file changed since its span was read.
                return Err(no_rows(trace));
            }
            pose(&mut sim, &chosen)?;
            let frame = renderer.render(&sim, &options.camera)?;
            write_png(out, frame, options.existing)?;
            // The one frame is written: nothing is left to stop.
            let _ = progress(1, 1);
            Ok(RenderSummary {
                path: out.to_owned(),
                frames: 1,
                times: (chosen.time, chosen.time),
                warning: renderer.warning().map(str::to_owned),
            })
        }
        OutputKind::Gif | OutputKind::Mp4 => {
            let total = gif_frame_count(trace, span, options.fps)?;
            let (width, height, fps) = (options.width, options.height, options.fps);
            let mut animation = if kind == OutputKind::Gif {
                Animation::Gif(GifWriter::create(
                    out,
                    width,
                    height,
                    fps,
                    options.existing,
                )?)
            } else {
                Animation::Mp4(Mp4Writer::create(
                    out,
                    width,
                    height,
                    fps,
                    options.existing,
                    &options.ffmpeg,
                )?)
            };
            let mut times = (f64::NAN, f64::NAN);
            while animation.frames() < total && reader.read_row(&mut row)? {
                let due = span.first + animation.frames() as f64 / options.fps;
                if row.time + FRAME_SLACK / options.fps < due {
                    continue;
                }
                pose(&mut sim, &row)?;
                let frame = renderer.render(&sim, &options.camera)?;
                animation.add(frame)?;
                if animation.frames() == 1 {
                    times.0 = row.time;
                }
                times.1 = row.time;
                if progress(animation.frames(), total).is_break() {
                    // Dropped unfinished, the writer removes its partial file.
                    return Err(Error::Stopped {
                        what: format!(
                            "rendering {} after {} of {total} frames; no file was written",
                            out.display(),
                            animation.frames()
                        ),
                    });
                }
            }
            let frames = animation.frames();
            let path = animation.finish()?;
            Ok(RenderSummary {
                path,
                frames,
                times,
                warning: renderer.warning().map(str::to_owned),
            })
        }
    }
}

/// The writer of a GIF or an MP4.
enum Animation {
    Gif(GifWriter),
    Mp4(Mp4Writer),
}

impl Animation {
    fn add(&mut self, frame: &Frame) -> Result<()> {
        match self {
            Animation::Gif(gif) => gif.add(frame),
            Animation::Mp4(mp4) => mp4.add(frame),
        }
    }

    fn frames(&self) -> usize {
        match self {
            Animation::Gif(gif) => gif.frames(),
            Animation::Mp4(mp4) => mp4.frames(),
        }
    }

    fn finish(self) -> Result<PathBuf> {
        match self {
            Animation::Gif(gif) => gif.finish(),
            Animation::Mp4(mp4) => mp4.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gif_has_a_frame_every_period_from_the_first_row_to_the_last() {
        let span = |first, last| TraceSpan { first, last };
        // 8 s recorded at 2 ms substeps ends at 7.998 s: frames at 0, 0.1,
        // ... 7.9 s.
        let count = |first, last, fps| gif_frame_count(Path::new("t.csv"), span(first, last), fps);
        assert_eq!(count(0.0, 7.998, 10.0).unwrap(), 80);
        // A last row exactly on a frame time (a sum of timesteps) keeps it.
        assert_eq!(count(0.0, 0.1 + 0.2, 10.0).unwrap(), 4);
        assert_eq!(count(1.0, 1.0, 10.0).unwrap(), 1);
        // A span no GIF can hold (1e300 s: the count once wrapped to 0 and
        // an empty GIF was written) is an error naming the limit.
        assert_eq!(count(0.0, 3599.96, 25.0).unwrap(), 90_000);
        assert!(count(0.0, 3600.0, 25.0).is_err());
        let err = count(0.0, 1e300, 10.0).unwrap_err().to_string();
        assert!(
            err.contains("at most 90000") && err.contains("1e300"),
            "{err}"
        );
    }

    #[test]
    fn an_encoders_io_error_is_said_once() {
        let full = || std::io::Error::from_raw_os_error(28); // ENOSPC
        let error = write_error(Path::new("t.gif"), gif::EncodingError::from(full()));
        let chain = error.chain();
        let told = full().to_string();
        assert_eq!(chain.matches(&told).count(), 1, "{chain}");
        let Error::Io { source, .. } = &error else {
            panic!("{error:?}")
        };
        assert_eq!(source.kind(), full().kind());
    }

    #[test]
    fn the_output_kind_comes_from_the_extension() {
        assert_eq!(
            OutputKind::of(Path::new("a/b.GIF")).unwrap(),
            OutputKind::Gif
        );
        assert_eq!(OutputKind::of(Path::new("b.png")).unwrap(), OutputKind::Png);
        assert_eq!(OutputKind::of(Path::new("b.Mp4")).unwrap(), OutputKind::Mp4);
        let err = OutputKind::of(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(
            err.contains(".gif") && err.contains(".mp4") && err.contains(".png"),
            "{err}"
        );
    }
}
