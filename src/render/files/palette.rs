//! The one palette of a GIF, and the frames mapped to it.
//!
//! The palette is learned from the first frame (the renderer streams, and
//! a GIF's global palette comes before its first frame): its colours
//! exactly when it has few, NeuQuant's otherwise, plus the corners of the
//! RGB cube so that a colour first seen later still has an entry near
//! enough. After the opaque entries comes the transparent one, which marks
//! the pixels a frame leaves as they were.
//!
//! Few colours, because a GIF's size is its LZW codes: measured on the
//! demo (80 frames of 480x360 from a camera that follows the base, so the
//! floor moves in every frame), 228 colours and exact frame differencing
//! made 3.4 MB, 31 colours 1.2 MB, and 31 colours with pixels kept while
//! within [`KEEP_WITHIN`] of the picture 0.95 MB (40 dB PSNR against the
//! rendered frames; 15 colours and exact differencing made 0.87 MB at
//! 36.7 dB, with heavier banding). Ordered dithering made it larger.

use std::collections::HashSet;

/// The entries learned from the first frame. With the 8 corners and the
/// transparent entry, 32: LZW codes start at 6 bits.
const LEARNED: usize = 23;
/// The levels of each channel in the fixed colours (the cube's corners).
const CUBE_LEVELS: [u8; 2] = [0, 255];
/// How hard NeuQuant works on the first frame (1 is best, 30 fastest):
/// it runs once a GIF, so it can afford care.
const NEUQUANT_SPEED: i32 = 3;
/// A pixel keeps the colour shown from earlier frames while that is
/// within this RGB distance of its own: the shading of a moving floor
/// changes a level or two a frame, and would otherwise flip between
/// neighbouring entries everywhere.
pub(crate) const KEEP_WITHIN: u32 = 8;
/// Lloyd's steps after NeuQuant: on the demo's first frame, 3 take the
/// mean error from 39.5 to 40.0 dB PSNR (more change nothing), at about
/// 1 ms each.
const KMEANS_STEPS: usize = 3;
/// log2 of the colour cache's slots (4 bytes each).
const CACHE_BITS: u32 = 16;
/// A cache slot that holds no colour: its index part is never an opaque
/// entry's.
const EMPTY: u32 = u32::MAX;

/// A GIF's palette and the map of RGB to its indices.
pub(crate) struct Palette {
    /// The opaque entries; the transparent index is the one after them.
    colours: Vec<[u8; 3]>,
    /// Colours mapped so far: `rgb << 8 | index`, at a slot by a hash of
    /// the rgb; a frame's few thousand colours are each searched for once.
    cache: Vec<u32>,
}

impl Palette {
    /// The palette of a GIF whose first frame is `rgb` (RGB triples).
    pub(crate) fn learn(rgb: &[u8]) -> Palette {
        let mut colours = exact_colours(rgb).unwrap_or_else(|| {
            // NeuQuant reads RGBA.
            let rgba: Vec<u8> = rgb
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect();
            let quant = color_quant::NeuQuant::new(NEUQUANT_SPEED, LEARNED, &rgba);
            let learned = quant
                .color_map_rgb()
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect();
            refine(learned, rgb)
        });
        for r in CUBE_LEVELS {
            for g in CUBE_LEVELS {
                for b in CUBE_LEVELS {
                    colours.push([r, g, b]);
                }
            }
        }
        Palette::of(colours)
    }

    /// The palette of the fixed colours alone (a GIF with no frame).
    pub(crate) fn fixed() -> Palette {
        Palette::learn(&[])
    }

    fn of(colours: Vec<[u8; 3]>) -> Palette {
        Palette {
            colours,
            cache: vec![EMPTY; 1 << CACHE_BITS],
        }
    }

    /// The GIF's global colour table: the opaque entries, then the
    /// transparent one (black), padded with black to a power of two.
    pub(crate) fn table(&self) -> Vec<u8> {
        let mut table: Vec<u8> = self.colours.iter().flatten().copied().collect();
        table.resize(3 * (self.colours.len() + 1).next_power_of_two(), 0);
        table
    }

    /// The transparent index: the one after the opaque entries.
    pub(crate) fn transparent(&self) -> u8 {
        self.colours.len() as u8
    }

    /// Maps `rgb` (RGB triples) to `indices`, one a pixel: the nearest
    /// opaque entry (RGB distance; of equals, the lowest index).
    pub(crate) fn map(&mut self, rgb: &[u8], indices: &mut [u8]) {
        for (pixel, index) in rgb.chunks_exact(3).zip(indices.iter_mut()) {
            let key = u32::from(pixel[0]) << 16 | u32::from(pixel[1]) << 8 | u32::from(pixel[2]);
            let slot = (key.wrapping_mul(0x9E37_79B1) >> (32 - CACHE_BITS)) as usize;
            let cached = self.cache[slot];
            *index = if cached >> 8 == key && cached != EMPTY {
                cached as u8
            } else {
                let nearest = nearest(&self.colours, [pixel[0], pixel[1], pixel[2]]);
                self.cache[slot] = key << 8 | u32::from(nearest);
                nearest
            };
        }
    }

    /// Where `next` (the indices [`map`](Palette::map) gave `rgb`)
    /// differs from `shown`, keeps the shown entry if it is within
    /// [`KEEP_WITHIN`] of the pixel.
    pub(crate) fn keep_near(&self, rgb: &[u8], shown: &[u8], next: &mut [u8]) {
        for ((pixel, &old), new) in rgb.chunks_exact(3).zip(shown).zip(next.iter_mut()) {
            if old != *new
                && distance2(
                    self.colours[usize::from(old)],
                    [pixel[0], pixel[1], pixel[2]],
                ) <= KEEP_WITHIN * KEEP_WITHIN
            {
                *new = old;
            }
        }
    }
}

/// Moves each colour to the mean of the pixels of `rgb` nearest it (Lloyd's
/// k-means steps from NeuQuant's start), which lowers the error of few
/// colours.
fn refine(mut colours: Vec<[u8; 3]>, rgb: &[u8]) -> Vec<[u8; 3]> {
    let mut indices = vec![0; rgb.len() / 3];
    for _ in 0..KMEANS_STEPS {
        let mut palette = Palette::of(colours.clone());
        palette.map(rgb, &mut indices);
        let mut sums = vec![[0u64; 4]; colours.len()];
        for (p, &i) in rgb.chunks_exact(3).zip(&indices) {
            let sum = &mut sums[usize::from(i)];
            for k in 0..3 {
                sum[k] += u64::from(p[k]);
            }
            sum[3] += 1;
        }
        for (colour, sum) in colours.iter_mut().zip(&sums) {
            if sum[3] > 0 {
                // A mean of u8 values fits in u8.
                *colour = [0, 1, 2].map(|k| ((sum[k] + sum[3] / 2) / sum[3]) as u8);
            }
        }
    }
    colours
}

/// The distinct colours of `rgb`, sorted, if they fit in the learned
/// entries: a picture of few colours keeps them exactly.
fn exact_colours(rgb: &[u8]) -> Option<Vec<[u8; 3]>> {
    let mut seen = HashSet::new();
    for p in rgb.chunks_exact(3) {
        if seen.insert([p[0], p[1], p[2]]) && seen.len() > LEARNED {
            return None;
        }
    }
    let mut colours: Vec<[u8; 3]> = seen.into_iter().collect();
    colours.sort_unstable();
    Some(colours)
}

/// The index of the colour of `colours` nearest `rgb`, the lowest of
/// equals.
fn nearest(colours: &[[u8; 3]], rgb: [u8; 3]) -> u8 {
    let mut best = (u32::MAX, 0);
    for (i, &c) in colours.iter().enumerate() {
        let d = distance2(c, rgb);
        if d < best.0 {
            best = (d, i);
        }
    }
    // At most 31 opaque entries.
    best.1 as u8
}

/// The squared RGB distance of two colours.
fn distance2(a: [u8; 3], b: [u8; 3]) -> u32 {
    (0..3)
        .map(|k| {
            let e = u32::from(a[k].abs_diff(b[k]));
            e * e
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_colours_are_kept_exactly_and_others_go_to_the_nearest() {
        let rgb = [10, 20, 30, 10, 20, 30, 200, 0, 7, 11, 20, 30];
        let mut palette = Palette::learn(&rgb);
        // 3 colours, 8 corners, the transparent entry: a table of 16.
        assert_eq!(palette.transparent(), 11);
        let table = palette.table();
        assert_eq!(table.len(), 16 * 3);
        let mut indices = [0; 4];
        palette.map(&rgb, &mut indices);
        for (p, &i) in rgb.chunks_exact(3).zip(&indices) {
            assert!(i < palette.transparent());
            assert_eq!(&table[3 * usize::from(i)..3 * usize::from(i) + 3], p);
        }
        // Again, from the cache: the same.
        let mut again = [0; 4];
        palette.map(&rgb, &mut again);
        assert_eq!(again, indices);
        // A colour first seen later: the corner's white is nearest.
        let mut later = [0];
        palette.map(&[250, 250, 250], &mut later);
        assert_eq!(palette.colours[usize::from(later[0])], [255, 255, 255]);
    }

    #[test]
    fn a_many_coloured_frame_is_learned_into_the_learned_entries() {
        let rgb: Vec<u8> = (0..64 * 64)
            .flat_map(|i: u32| [(i % 64 * 4) as u8, (i / 64 * 4) as u8, 90])
            .collect();
        let mut palette = Palette::learn(&rgb);
        assert_eq!(palette.colours.len(), LEARNED + 8);
        assert_eq!(palette.table().len(), 32 * 3);
        let mut indices = vec![0; 64 * 64];
        palette.map(&rgb, &mut indices);
        // 23 colours for a gradient over a 256 x 256 square of red and
        // green: about 50 apart, so each pixel is within 80 of one.
        let worst = rgb
            .chunks_exact(3)
            .zip(&indices)
            .map(|(p, &i)| distance2(palette.colours[usize::from(i)], [p[0], p[1], p[2]]))
            .max()
            .unwrap_or(0);
        assert!(worst <= 80 * 80, "{worst}");
        assert!(indices.iter().all(|&i| i < palette.transparent()));
    }

    #[test]
    fn a_pixel_keeps_its_shown_entry_only_while_it_is_near() {
        let palette = Palette::learn(&[100, 100, 100, 110, 110, 110]);
        // Entry 0 is (100, 100, 100), 1 is (110, 110, 110).
        let shown = [0, 0];
        // Both pixels now map to entry 1; the first is within 8 of entry
        // 0 (4.2 away), the second is not (17.3).
        let rgb = [102, 102, 102, 110, 110, 110];
        let mut next = [1, 1];
        palette.keep_near(&rgb, &shown, &mut next);
        assert_eq!(next, [0, 1]);
    }
}
