//! Frames to files: a PNG of one frame, an animated GIF of many, an MP4
//! video of many (through an installed `ffmpeg`), and a trace rendered to
//! any of them ([`render_trace`], what `mjcontrol render` runs).
//!
//! Outputs are written to `PATH.partial` and renamed to `PATH` when
//! complete, as the trace writer does (see [`Existing`]); a failed or
//! abandoned output leaves nothing at `PATH`.

use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{Camera, Frame, Renderer, Visibility};
use crate::error::{short_number, Error, RenderOption, Result, TraceProblem};
use crate::files::{create_partial, Existing, Partial};
use crate::sim::{MjModel, MjSim};
use crate::trace::{TraceReader, TraceRow};

// One file a format: `gif_writer` (with its `palette`) and `mp4_writer`;
// PNGs, the options and rendering a trace are here.
mod gif_writer;
mod mp4_writer;
mod palette;

pub use gif_writer::{GifWriter, GIF_FPS};
pub use mp4_writer::{Mp4Writer, MP4_FPS};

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

/// Fails unless `fps` is within `rates`, the rates `what` plays.
fn check_rate(fps: f64, rates: &std::ops::RangeInclusive<f64>, what: &str) -> Result<()> {
    if rates.contains(&fps) {
        Ok(())
    } else {
        Err(Error::RenderOption {
            option: RenderOption::FrameRate(fps),
            reason: format!(
                "{what} plays {} to {} frames a second",
                rates.start(),
                rates.end()
            ),
        })
    }
}

/// Fails unless `frame` is `size` (width, height), the size of `whose`
/// frames.
fn check_same_size(frame: &Frame, size: (u32, u32), whose: &str) -> Result<()> {
    if (frame.width(), frame.height()) == size {
        Ok(())
    } else {
        Err(Error::FrameSize {
            width: frame.width(),
            height: frame.height(),
            reason: format!("{whose} frames are {}x{}", size.0, size.1),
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
    /// Which geom and site groups are drawn; `None` (the default):
    /// [`Visibility::for_model`], robosuite's for a robosuite model.
    pub visibility: Option<Visibility>,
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
    /// 480 x 360 at 10 frames a second from the free camera, the model's
    /// groups drawn: the command line's defaults.
    fn default() -> RenderOptions {
        RenderOptions {
            width: 480,
            height: 360,
            camera: Camera::default(),
            visibility: None,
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
            _ => Err(Error::OutputFormat {
                path: path.to_owned(),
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
                return Err(Error::BadTrace {
                    path: trace.display().to_string(),
                    problem: Box::new(TraceProblem::TimeGoesBack {
                        row: n,
                        time: row.time,
                        after: s.last,
                    }),
                })
            }
            Some(s) => s.last = row.time,
        }
    }
    span.ok_or_else(|| no_rows(trace))
}

fn no_rows(trace: &Path) -> Error {
    Error::BadTrace {
        path: trace.display().to_string(),
        problem: Box::new(TraceProblem::NoRows),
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
fn animation_frame_count(trace: &Path, span: TraceSpan, fps: f64) -> Result<usize> {
    let frames = ((span.last - span.first) * fps + FRAME_SLACK).floor() + 1.0;
    if frames > MAX_ANIMATION_FRAMES as f64 {
        return Err(Error::RenderOption {
            option: RenderOption::Animation {
                trace: trace.to_owned(),
                fps,
            },
            reason: format!(
                "the trace spans {} s, which would be {} frames; an animation (.gif or .mp4) \
                 here has at most {MAX_ANIMATION_FRAMES}: lower the frame rate or render a shorter \
                 trace",
                short_number(span.last - span.first),
                short_number(frames)
            ),
        });
    }
    Ok(frames as usize)
}

/// MuJoCo's bound on a state's values (`mjMAXVAL`): `mj_step` takes a
/// `qpos` entry beyond it for a diverged simulation and resets it.
const MAX_STATE_VALUE: f64 = 1e10;

/// The most frames a GIF or MP4 is given (an hour at 25 frames a second).
pub const MAX_ANIMATION_FRAMES: usize = 90_000;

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
/// `progress(done, total)` is called after each frame, and for an MP4
/// again every 50 ms while ffmpeg takes no frame or has not finished;
/// returning [`ControlFlow::Break`] stops a GIF or MP4 there with
/// [`Error::Stopped`] (ffmpeg is killed), and no file is written.
///
/// Errors: those of [`Renderer::new`] and [`Renderer::render`], the
/// trace reader's, [`Error::TraceShape`] for a trace of another model,
/// [`Error::OutputFormat`] for an output that is not `.gif`, `.mp4` or
/// `.png` and for no ffmpeg for an MP4, [`Error::BadTrace`] for a trace
/// with no rows, whose time goes back or with a row's `qpos` entry beyond
/// 1e10 (MuJoCo's bound on a state: nothing drawn would be in view),
/// [`Error::RenderOption`] for a frame rate outside [`GIF_FPS`] (or
/// [`MP4_FPS`]), too many frames, a time outside the trace or a time given
/// for an animation, and [`Error::Io`] for the output (with ffmpeg's
/// message when it fails). Nothing is left at `out` on error.
pub fn render_trace(
    model: &Arc<MjModel>,
    trace: &Path,
    out: &Path,
    options: &RenderOptions,
    mut progress: impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<RenderSummary> {
    let kind = OutputKind::of(out)?;
    match kind {
        OutputKind::Png => {}
        OutputKind::Gif => check_rate(options.fps, &GIF_FPS, "a GIF")?,
        OutputKind::Mp4 => {
            check_rate(options.fps, &MP4_FPS, "an MP4 here")?;
            // Before anything is rendered.
            mp4_writer::find_ffmpeg(out, &options.ffmpeg)?;
        }
    }
    if kind != OutputKind::Png {
        if let Some(t) = options.time {
            return Err(Error::RenderOption {
                option: RenderOption::AnimationTime(t),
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
                return Err(Error::RenderOption {
                    option: RenderOption::Time(t),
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
    if let Some(visibility) = options.visibility {
        renderer.set_visibility(visibility);
    }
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
        if let Some((index, &value)) = row
            .qpos
            .iter()
            .enumerate()
            .find(|(_, v)| v.abs() > MAX_STATE_VALUE)
        {
            return Err(Error::BadTrace {
                path: trace.display().to_string(),
                problem: Box::new(TraceProblem::QposBeyondBound {
                    time: row.time,
                    index,
                    value,
                    bound: MAX_STATE_VALUE,
                }),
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
            let total = animation_frame_count(trace, span, options.fps)?;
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
                let done = animation.frames();
                animation.add(frame, &mut || progress(done, total).is_break())?;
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
            let path = animation.finish(&mut || progress(frames, total).is_break())?;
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
    /// Adds `frame`; an MP4 asks `stop` while ffmpeg takes nothing.
    fn add(&mut self, frame: &Frame, stop: &mut dyn FnMut() -> bool) -> Result<()> {
        match self {
            Animation::Gif(gif) => gif.add(frame),
            Animation::Mp4(mp4) => mp4.add_until(frame, stop),
        }
    }

    fn frames(&self) -> usize {
        match self {
            Animation::Gif(gif) => gif.frames(),
            Animation::Mp4(mp4) => mp4.frames(),
        }
    }

    /// Finishes the file; an MP4 asks `stop` until ffmpeg has exited.
    fn finish(self, stop: &mut dyn FnMut() -> bool) -> Result<PathBuf> {
        match self {
            Animation::Gif(gif) => gif.finish(),
            Animation::Mp4(mp4) => mp4.finish_until(stop),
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
        let count =
            |first, last, fps| animation_frame_count(Path::new("t.csv"), span(first, last), fps);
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
