//! Animated GIFs: one palette learned from the first frame, and frame
//! differencing.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::palette::Palette;
use super::{check_rate, check_same_size, finish_or_remove, write_error};
use crate::error::{Error, Result};
use crate::files::{create_partial, Existing, Partial};
use crate::render::Frame;

/// The GIF frame rates accepted: GIF delays are whole hundredths of a
/// second, and viewers slow down delays under 2 of them.
pub const GIF_FPS: std::ops::RangeInclusive<f64> = 1.0..=50.0;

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
        check_rate(fps, &GIF_FPS, "a GIF")?;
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
        let size = (u32::from(self.size.0), u32::from(self.size.1));
        check_same_size(frame, size, "this GIF's")?;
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
