//! Sample-by-sample comparison of a reference [`Frame`] with a lavapipe [`Frame`].
//!
//! Three kinds of figures, each accumulated over any number of draws of one target size:
//! - coverage, from counting draws (red channel = number of covering triangles): which
//!   pixels have any sample whose count differs;
//! - colour, per sample and on the resolved image: exact-equal fraction, max difference
//!   per channel, pixels differing by more than 0 and more than one unorm8 step;
//! - depth: max difference in ULPs where both wrote the sample.

use crate::scene::Frame;
use std::fmt;
use std::path::Path;

/// Where one sample's coverage count differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleMismatch {
    /// Which draw (batch) of the accumulation.
    pub draw: usize,
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// Sample index.
    pub sample: u32,
    /// The reference's count.
    pub expected: u8,
    /// lavapipe's count.
    pub got: u8,
}

/// How many individual mismatches are kept for reporting.
pub const KEEP_MISMATCHES: usize = 16;

/// Coverage agreement over counting draws.
#[derive(Debug, Clone, Default)]
pub struct CoverageStats {
    width: u32,
    height: u32,
    /// Per pixel: whether any sample's count differed in any draw.
    mismatched: Vec<bool>,
    /// Samples (over all draws) whose count differed.
    pub differing_samples: u64,
    /// Samples compared (over all draws).
    pub samples: u64,
    /// Draws compared.
    pub draws: usize,
    /// The first few mismatching samples.
    pub first: Vec<SampleMismatch>,
}

/// Why two frames cannot be compared.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShapeMismatch(pub String);

impl fmt::Display for ShapeMismatch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "frames differ in shape: {}", self.0)
    }
}

impl std::error::Error for ShapeMismatch {}

fn check_shape(a: &Frame, b: &Frame) -> Result<(), ShapeMismatch> {
    if (a.width, a.height, a.samples) != (b.width, b.height, b.samples) {
        return Err(ShapeMismatch(format!(
            "{}x{}x{} vs {}x{}x{}",
            a.width, a.height, a.samples, b.width, b.height, b.samples
        )));
    }
    if a.color.len() != b.color.len() || a.resolved.len() != b.resolved.len() {
        return Err(ShapeMismatch("one frame has colour, the other not".into()));
    }
    if a.depth.as_ref().map(Vec::len) != b.depth.as_ref().map(Vec::len) {
        return Err(ShapeMismatch("one frame has depth, the other not".into()));
    }
    Ok(())
}

impl CoverageStats {
    /// Empty statistics for a `width` x `height` target.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            mismatched: vec![false; width as usize * height as usize],
            ..Self::default()
        }
    }

    /// Adds one counting draw: the red channel of every sample is the coverage count.
    pub fn add(&mut self, expected: &Frame, got: &Frame) -> Result<(), ShapeMismatch> {
        check_shape(expected, got)?;
        if (expected.width, expected.height) != (self.width, self.height) {
            return Err(ShapeMismatch(format!(
                "frame {}x{} added to {}x{} statistics",
                expected.width, expected.height, self.width, self.height
            )));
        }
        let n = expected.samples as usize;
        for (i, (e, g)) in expected.color.iter().zip(&got.color).enumerate() {
            self.samples += 1;
            if e[0] != g[0] {
                self.differing_samples += 1;
                let pixel = i / n;
                self.mismatched[pixel] = true;
                if self.first.len() < KEEP_MISMATCHES {
                    self.first.push(SampleMismatch {
                        draw: self.draws,
                        x: (pixel % self.width as usize) as u32,
                        y: (pixel / self.width as usize) as u32,
                        sample: (i % n) as u32,
                        expected: e[0],
                        got: g[0],
                    });
                }
            }
        }
        self.draws += 1;
        Ok(())
    }

    /// Adds the figures of `other` (same target size) to these.
    pub fn merge(&mut self, other: &CoverageStats) {
        if self.mismatched.len() == other.mismatched.len() {
            for (a, b) in self.mismatched.iter_mut().zip(&other.mismatched) {
                *a |= *b;
            }
        }
        self.differing_samples += other.differing_samples;
        self.samples += other.samples;
        for m in &other.first {
            if self.first.len() < KEEP_MISMATCHES {
                self.first.push(SampleMismatch {
                    draw: m.draw + self.draws,
                    ..*m
                });
            }
        }
        self.draws += other.draws;
    }

    /// Pixels with any differing sample in any draw.
    pub fn mismatched_pixels(&self) -> u64 {
        self.mismatched.iter().filter(|&&m| m).count() as u64
    }

    /// Pixels of the target.
    pub fn pixels(&self) -> u64 {
        self.mismatched.len() as u64
    }

    /// Whether pixel `(x, y)` mismatched.
    pub fn is_mismatched(&self, x: u32, y: u32) -> bool {
        self.mismatched
            .get((y * self.width + x) as usize)
            .copied()
            .unwrap_or(false)
    }
}

/// Colour agreement of per-sample or resolved images.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ColorStats {
    /// Values (samples or resolved pixels) compared.
    pub values: u64,
    /// Values equal in all four channels.
    pub exact: u64,
    /// Largest |difference| per channel, in unorm8 steps.
    pub max_diff: [u8; 4],
    /// Pixels where some value differs by more than 0.
    pub pixels_over_0: u64,
    /// Pixels where some value differs by more than one step (1/255).
    pub pixels_over_1: u64,
    /// Pixels compared.
    pub pixels: u64,
}

impl ColorStats {
    /// Adds `expected` vs `got`, `per_pixel` values to a pixel.
    pub fn add(&mut self, expected: &[[u8; 4]], got: &[[u8; 4]], per_pixel: usize) {
        let per_pixel = per_pixel.max(1);
        for (pe, pg) in expected.chunks(per_pixel).zip(got.chunks(per_pixel)) {
            let mut worst = 0u8;
            for (e, g) in pe.iter().zip(pg) {
                self.values += 1;
                if e == g {
                    self.exact += 1;
                }
                for c in 0..4 {
                    let d = e[c].abs_diff(g[c]);
                    self.max_diff[c] = self.max_diff[c].max(d);
                    worst = worst.max(d);
                }
            }
            self.pixels += 1;
            self.pixels_over_0 += (worst > 0) as u64;
            self.pixels_over_1 += (worst > 1) as u64;
        }
    }

    /// Adds the figures of `other` to these.
    pub fn merge(&mut self, other: &ColorStats) {
        self.values += other.values;
        self.exact += other.exact;
        for c in 0..4 {
            self.max_diff[c] = self.max_diff[c].max(other.max_diff[c]);
        }
        self.pixels_over_0 += other.pixels_over_0;
        self.pixels_over_1 += other.pixels_over_1;
        self.pixels += other.pixels;
    }

    /// Fraction of values exactly equal (1.0 when nothing was compared).
    pub fn exact_fraction(&self) -> f64 {
        if self.values == 0 {
            1.0
        } else {
            self.exact as f64 / self.values as f64
        }
    }

    /// The largest channel difference.
    pub fn max(&self) -> u8 {
        self.max_diff.iter().copied().max().unwrap_or(0)
    }
}

impl fmt::Display for ColorStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [r, g, b, a] = self.max_diff;
        write!(
            f,
            "exact {:.6} ({} of {}), max diff r{} g{} b{} a{} (/255), pixels differing >0: {}, >1/255: {} of {}",
            self.exact_fraction(),
            self.exact,
            self.values,
            r,
            g,
            b,
            a,
            self.pixels_over_0,
            self.pixels_over_1,
            self.pixels
        )
    }
}

/// Depth agreement.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DepthStats {
    /// Samples compared.
    pub samples: u64,
    /// Samples written by both (neither is the clear value 1.0).
    pub both_written: u64,
    /// Samples written by exactly one of the two.
    pub one_written: u64,
    /// Samples whose depth differs (both written).
    pub differing: u64,
    /// Largest difference in units in the last place, over samples both wrote. ULPs
    /// shrink towards 0, so near the near plane this is large for tiny differences; see
    /// also [`DepthStats::max_abs`].
    pub max_ulps: u64,
    /// Largest absolute difference over samples both wrote.
    pub max_abs: f32,
}

/// Distance in ULPs between two finite f32 values (ordered by their bit patterns).
pub fn ulps(a: f32, b: f32) -> u64 {
    fn key(v: f32) -> i64 {
        let bits = v.to_bits() as i64;
        if bits & 0x8000_0000 != 0 {
            -(bits & 0x7fff_ffff)
        } else {
            bits
        }
    }
    key(a).abs_diff(key(b))
}

impl DepthStats {
    /// Adds per-sample depth values; 1.0 is the clear value (never written by LESS).
    pub fn add(&mut self, expected: &[f32], got: &[f32]) {
        for (&e, &g) in expected.iter().zip(got) {
            self.samples += 1;
            match (e != 1.0, g != 1.0) {
                (true, true) => {
                    self.both_written += 1;
                    let d = ulps(e, g);
                    self.differing += (d > 0) as u64;
                    self.max_ulps = self.max_ulps.max(d);
                    self.max_abs = self.max_abs.max((e - g).abs());
                }
                (false, false) => {}
                _ => self.one_written += 1,
            }
        }
    }
}

impl DepthStats {
    /// Adds the figures of `other` to these.
    pub fn merge(&mut self, other: &DepthStats) {
        self.samples += other.samples;
        self.both_written += other.both_written;
        self.one_written += other.one_written;
        self.differing += other.differing;
        self.max_ulps = self.max_ulps.max(other.max_ulps);
        self.max_abs = self.max_abs.max(other.max_abs);
    }
}

impl fmt::Display for DepthStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "max {} ULPs (max |difference| {:e}), {} of {} samples differ, {} written by one side only",
            self.max_ulps, self.max_abs, self.differing, self.both_written, self.one_written
        )
    }
}

/// A difference image: red where coverage differs, green scaled by the largest colour
/// difference (x32, saturating), blue where depth differs, on a dark grey copy of the
/// reference's resolved image so the geometry stays recognisable.
pub fn diff_image(coverage: &CoverageStats, expected: &Frame, got: &Frame) -> image::RgbaImage {
    let (w, h) = (expected.width, expected.height);
    let n = expected.samples as usize;
    image::RgbaImage::from_fn(w, h, |x, y| {
        let p = (y * w + x) as usize;
        let base = expected
            .resolved
            .get(p)
            .map_or(0, |c| (c[0] as u32 + c[1] as u32 + c[2] as u32) / 12) as u8;
        let mut px = [base, base, base, 255];
        if coverage.is_mismatched(x, y) {
            px[0] = 255;
        }
        let mut worst = 0u8;
        for s in 0..n {
            if let (Some(e), Some(g)) = (expected.color.get(p * n + s), got.color.get(p * n + s)) {
                for c in 0..4 {
                    worst = worst.max(e[c].abs_diff(g[c]));
                }
            }
            if let (Some(e), Some(g)) = (
                expected.depth.as_ref().and_then(|d| d.get(p * n + s)),
                got.depth.as_ref().and_then(|d| d.get(p * n + s)),
            ) {
                if e != g {
                    px[2] = 255;
                }
            }
        }
        if worst > 0 {
            px[1] = worst.saturating_mul(32).max(64);
        }
        image::Rgba(px)
    })
}

/// Writes `img` as a PNG at `path`.
pub fn write_png(img: &image::RgbaImage, path: &Path) -> Result<(), image::ImageError> {
    img.save_with_format(path, image::ImageFormat::Png)
}
