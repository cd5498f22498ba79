//! Frames to files: a PNG of one frame, an animated GIF of many, and a
//! trace rendered to either ([`render_trace`], what `mjcontrol render`
//! runs). Feature `cli`.
//!
//! Outputs are written to `PATH.partial` and renamed to `PATH` when
//! complete, as the trace writer does (see [`Existing`]); a failed or
//! abandoned output leaves nothing at `PATH`.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::palette::Palette;
use super::{Camera, Frame, Renderer};
use crate::error::{short_number, Error, Result};
use crate::sim::{MjModel, MjSim};
use crate::trace::{create_partial, Existing, Partial, TraceReader, TraceRow};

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
/// (its colours exactly when it has at most 23, NeuQuant's 23 otherwise)
/// with the 8 corners of the RGB cube added for colours first seen later;
/// each pixel is its nearest entry, without dithering. Each later frame
/// holds only the rectangle that changed from the picture shown so far,
/// its unchanged pixels transparent, and a pixel keeps its shown colour
/// while that is within an RGB distance of 8 of its own (so slow shading
/// does not flicker between neighbouring entries): a still scene costs a
/// few bytes a frame, and the demo's 80 frames of a moving floor about
/// 1 MB where 256 colours a frame made 3.5 MB.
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

/// What [`render_trace`] draws and writes.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Frame width in pixels.
    pub width: u32,
    /// Frame height in pixels.
    pub height: u32,
    /// Where the frames are seen from.
    pub camera: Camera,
    /// GIF frames per simulated second.
    pub fps: f64,
    /// The time of a PNG's frame (default: the trace's last row).
    pub time: Option<f64>,
    /// What the output may replace.
    pub existing: Existing,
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
        }
    }
}

/// The kinds of file [`render_trace`] writes, from the output's extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// `.gif`: an animation of the whole trace.
    Gif,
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
            Some("png") => Ok(OutputKind::Png),
            _ => Err(Error::Incompatible {
                element: format!("output {}", path.display()),
                reason: "the output must end in .gif (an animation) or .png (one frame)".into(),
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

/// The number of GIF frames for a trace spanning `span` at `fps`: one at
/// the first row's time and one every `1/fps` seconds after it, up to the
/// last row's.
fn gif_frame_count(trace: &Path, span: TraceSpan, fps: f64) -> Result<usize> {
    let frames = ((span.last - span.first) * fps + FRAME_SLACK).floor() + 1.0;
    if frames > MAX_GIF_FRAMES as f64 {
        return Err(Error::Incompatible {
            element: format!("a GIF of {} at {fps} frames a second", trace.display()),
            reason: format!(
                "the trace spans {} s, which would be {} frames; a GIF here has at most \
                 {MAX_GIF_FRAMES}: lower the frame rate or render a shorter trace",
                short_number(span.last - span.first),
                short_number(frames)
            ),
        });
    }
    Ok(frames as usize)
}

/// The most frames a GIF is given (an hour at 25 frames a second).
pub const MAX_GIF_FRAMES: usize = 90_000;

/// How early, in frames, a row may come and still be a frame's: keeps a
/// frame whose time is a row's despite rounding in the sum of timesteps.
const FRAME_SLACK: f64 = 1e-6;

/// Renders the states of a trace recorded on `model` to `out`: a GIF of
/// the whole trace at `options.fps` frames per simulated second (each
/// frame is the first row at or after its time), or a PNG of the row at
/// `options.time` (the last row at or before it; default the last row).
/// No controller runs: each chosen row's `qpos` is set and `mj_forward`
/// computes the positions drawn.
///
/// `progress(done, total)` is called after each frame; returning
/// [`ControlFlow::Break`] stops a GIF there with [`Error::Stopped`], and
/// no file is written.
///
/// Errors: those of [`Renderer::new`] and [`Renderer::render`], the
/// trace reader's, [`Error::TraceShape`] for a trace of another model,
/// [`Error::Incompatible`] for an output that is neither `.gif` nor
/// `.png`, a frame rate outside [`GIF_FPS`], a time outside the trace or
/// a time given for a GIF,
/// and [`Error::Io`] for the output. Nothing is left at `out` on error.
pub fn render_trace(
    model: &Arc<MjModel>,
    trace: &Path,
    out: &Path,
    options: &RenderOptions,
    mut progress: impl FnMut(usize, usize) -> ControlFlow<()>,
) -> Result<RenderSummary> {
    let kind = OutputKind::of(out)?;
    if kind == OutputKind::Gif {
        check_fps(options.fps)?;
        if let Some(t) = options.time {
            return Err(Error::Incompatible {
                element: format!("time {t} (--time)"),
                reason: "a time picks the frame of a .png; a .gif shows the whole trace".into(),
            });
        }
    }
    crate::trace::check_output(out, options.existing)?;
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
        OutputKind::Gif => {
            let total = gif_frame_count(trace, span, options.fps)?;
            let mut gif = GifWriter::create(
                out,
                options.width,
                options.height,
                options.fps,
                options.existing,
            )?;
            let mut times = (f64::NAN, f64::NAN);
            while gif.frames() < total && reader.read_row(&mut row)? {
                let due = span.first + gif.frames() as f64 / options.fps;
                if row.time + FRAME_SLACK / options.fps < due {
                    continue;
                }
                pose(&mut sim, &row)?;
                let frame = renderer.render(&sim, &options.camera)?;
                gif.add(frame)?;
                if gif.frames() == 1 {
                    times.0 = row.time;
                }
                times.1 = row.time;
                if progress(gif.frames(), total).is_break() {
                    // Dropped unfinished, the GIF removes its partial file.
                    return Err(Error::Stopped {
                        what: format!(
                            "rendering {} after {} of {total} frames; no file was written",
                            out.display(),
                            gif.frames()
                        ),
                    });
                }
            }
            let frames = gif.frames();
            let path = gif.finish()?;
            Ok(RenderSummary {
                path,
                frames,
                times,
                warning: renderer.warning().map(str::to_owned),
            })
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
        let err = OutputKind::of(Path::new("b.jpg")).unwrap_err().to_string();
        assert!(err.contains(".gif") && err.contains(".png"), "{err}");
    }
}
