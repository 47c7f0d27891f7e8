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
    /// Per pixel: whether the reference covered any sample in any draw.
    covered: Vec<bool>,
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

/// Why a comparison does not show agreement.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CompareError {
    /// Nothing was compared: agreement of nothing proves nothing.
    Empty(&'static str),
    /// The values differ beyond the tolerance.
    Differs(String),
}

impl fmt::Display for CompareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CompareError::Empty(what) => write!(f, "{what}: nothing was compared"),
            CompareError::Differs(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for CompareError {}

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
            covered: vec![false; width as usize * height as usize],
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
            if e[0] != 0 {
                self.covered[i / n] = true;
            }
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

    /// Adds the figures of `other` to these; statistics of another target size are an
    /// error (their pixels cannot be merged).
    pub fn merge(&mut self, other: &CoverageStats) -> Result<(), ShapeMismatch> {
        if (self.width, self.height) != (other.width, other.height) {
            return Err(ShapeMismatch(format!(
                "{}x{} statistics merged into {}x{} statistics",
                other.width, other.height, self.width, self.height
            )));
        }
        for (a, b) in self.mismatched.iter_mut().zip(&other.mismatched) {
            *a |= *b;
        }
        for (a, b) in self.covered.iter_mut().zip(&other.covered) {
            *a |= *b;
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
        Ok(())
    }

    /// `Ok` when samples were compared and none differs.
    pub fn check(&self) -> Result<(), CompareError> {
        if self.samples == 0 {
            return Err(CompareError::Empty("coverage"));
        }
        if self.differing_samples > 0 {
            return Err(CompareError::Differs(format!(
                "coverage: {} of {} samples differ in {} pixels",
                self.differing_samples,
                self.samples,
                self.mismatched_pixels()
            )));
        }
        Ok(())
    }

    /// Pixels with any differing sample in any draw.
    pub fn mismatched_pixels(&self) -> u64 {
        self.mismatched.iter().filter(|&&m| m).count() as u64
    }

    /// Pixels the reference covered (any sample, any draw): agreement on few covered
    /// pixels proves little.
    pub fn covered_pixels(&self) -> u64 {
        self.covered.iter().filter(|&&c| c).count() as u64
    }

    /// The target's size, `(width, height)`.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Whether the reference covered any sample of pixel `(x, y)` in any draw.
    pub fn is_covered(&self, x: u32, y: u32) -> bool {
        self.covered
            .get((y * self.width + x) as usize)
            .copied()
            .unwrap_or(false)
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
    /// Adds `expected` vs `got`, `per_pixel` values to a pixel. Slices of different
    /// lengths, or not whole pixels, are an error and add nothing.
    pub fn add(
        &mut self,
        expected: &[[u8; 4]],
        got: &[[u8; 4]],
        per_pixel: usize,
    ) -> Result<(), ShapeMismatch> {
        if per_pixel == 0 || expected.len() != got.len() || expected.len() % per_pixel != 0 {
            return Err(ShapeMismatch(format!(
                "{} vs {} colour values at {per_pixel} per pixel",
                expected.len(),
                got.len()
            )));
        }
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
        Ok(())
    }

    /// Adds the per-sample colour of two frames of one shape.
    pub fn add_samples(&mut self, expected: &Frame, got: &Frame) -> Result<(), ShapeMismatch> {
        check_shape(expected, got)?;
        self.add(&expected.color, &got.color, expected.samples as usize)
    }

    /// Adds the resolved colour of two frames of one shape.
    pub fn add_resolved(&mut self, expected: &Frame, got: &Frame) -> Result<(), ShapeMismatch> {
        check_shape(expected, got)?;
        self.add(&expected.resolved, &got.resolved, 1)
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

    /// Fraction of values exactly equal; `None` when nothing was compared (an empty
    /// comparison proves nothing, so it is not "all equal").
    pub fn exact_fraction(&self) -> Option<f64> {
        (self.values > 0).then(|| self.exact as f64 / self.values as f64)
    }

    /// `Ok` when values were compared and none differs by more than `steps` unorm8
    /// steps in any channel; `what` names the comparison in the error.
    pub fn check(&self, what: &'static str, steps: u8) -> Result<(), CompareError> {
        if self.values == 0 {
            return Err(CompareError::Empty(what));
        }
        if self.max() > steps {
            return Err(CompareError::Differs(format!(
                "{what}: differs by more than {steps}/255: {self}"
            )));
        }
        Ok(())
    }

    /// The largest channel difference.
    pub fn max(&self) -> u8 {
        self.max_diff.iter().copied().max().unwrap_or(0)
    }
}

impl fmt::Display for ColorStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [r, g, b, a] = self.max_diff;
        if self.values == 0 {
            return write!(f, "nothing compared");
        }
        write!(
            f,
            "exact {:.6} ({} of {}), max diff r{} g{} b{} a{} (/255), pixels differing >0: {}, >1/255: {} of {}",
            self.exact_fraction().unwrap_or(0.0),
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
    /// Slices of different lengths are an error and add nothing.
    pub fn add(&mut self, expected: &[f32], got: &[f32]) -> Result<(), ShapeMismatch> {
        if expected.len() != got.len() {
            return Err(ShapeMismatch(format!(
                "{} vs {} depth samples",
                expected.len(),
                got.len()
            )));
        }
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
        Ok(())
    }

    /// Adds the depth of two frames of one shape; both must have depth.
    pub fn add_frames(&mut self, expected: &Frame, got: &Frame) -> Result<(), ShapeMismatch> {
        check_shape(expected, got)?;
        match (&expected.depth, &got.depth) {
            (Some(e), Some(g)) => self.add(e, g),
            _ => Err(ShapeMismatch("the frames have no depth".into())),
        }
    }

    /// `Ok` when samples were compared, some were written by both, none by one side
    /// only, and none differs by more than `max_ulps`.
    pub fn check(&self, max_ulps: u64) -> Result<(), CompareError> {
        if self.samples == 0 || self.both_written == 0 {
            return Err(CompareError::Empty("depth"));
        }
        if self.one_written > 0 || self.max_ulps > max_ulps {
            return Err(CompareError::Differs(format!(
                "depth: more than {max_ulps} ULPs or one-sided writes: {self}"
            )));
        }
        Ok(())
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

#[cfg(test)]
mod tests {
    //! The comparison can fail: one injected difference of one sample, one unorm8 step
    //! or one ULP is reported exactly, and frames that cannot be compared are errors.
    use super::*;

    /// A 5x3 frame at `samples` per pixel, every sample distinct, with depth.
    fn frame(samples: u32) -> Frame {
        let n = 5 * 3 * samples as usize;
        Frame {
            width: 5,
            height: 3,
            samples,
            color: (0..n).map(|i| [i as u8, 2 * i as u8, 100, 255]).collect(),
            resolved: (0..15).map(|i| [i as u8, 7, 9, 255]).collect(),
            depth: Some((0..n).map(|i| 0.25 + i as f32 / 1000.0).collect()),
        }
    }

    #[test]
    fn identical_frames_agree() {
        let (e, g) = (frame(4), frame(4));
        let mut cov = CoverageStats::new(5, 3);
        cov.add(&e, &g).unwrap();
        assert_eq!(cov.check(), Ok(()));
        let mut c = ColorStats::default();
        c.add_samples(&e, &g).unwrap();
        assert_eq!(c.exact_fraction(), Some(1.0));
        assert_eq!(c.check("colour", 0), Ok(()));
        let mut d = DepthStats::default();
        d.add_frames(&e, &g).unwrap();
        assert_eq!((d.max_ulps, d.differing, d.both_written), (0, 0, 60));
        assert_eq!(d.check(0), Ok(()));
    }

    #[test]
    fn one_sample_of_coverage_is_reported_exactly() {
        let (e, mut g) = (frame(4), frame(4));
        let i = g.index(3, 2, 1);
        g.color[i][0] = g.color[i][0].wrapping_add(1);
        let mut cov = CoverageStats::new(5, 3);
        cov.add(&e, &g).unwrap();
        assert_eq!(cov.differing_samples, 1);
        assert_eq!(cov.mismatched_pixels(), 1);
        assert!(cov.is_mismatched(3, 2));
        assert_eq!(
            cov.first,
            [SampleMismatch {
                draw: 0,
                x: 3,
                y: 2,
                sample: 1,
                expected: e.color[i][0],
                got: g.color[i][0],
            }]
        );
        assert!(matches!(cov.check(), Err(CompareError::Differs(_))));
        // Every pixel of `frame` has a non-zero red channel but pixel 0's sample 0.
        assert_eq!(cov.covered_pixels(), 15);
        let mut empty = frame(1);
        for c in &mut empty.color {
            c[0] = 0;
        }
        let mut none = CoverageStats::new(5, 3);
        none.add(&empty, &empty).unwrap();
        assert_eq!((none.covered_pixels(), none.check()), (0, Ok(())));
    }

    #[test]
    fn one_unit_in_one_channel_is_reported_exactly() {
        let (e, mut g) = (frame(4), frame(4));
        let i = g.index(1, 1, 3);
        g.color[i][2] += 1;
        let mut c = ColorStats::default();
        c.add_samples(&e, &g).unwrap();
        assert_eq!(c.max_diff, [0, 0, 1, 0]);
        assert_eq!((c.exact, c.values), (59, 60));
        assert_eq!((c.pixels_over_0, c.pixels_over_1, c.pixels), (1, 0, 15));
        assert!(matches!(
            c.check("colour", 0),
            Err(CompareError::Differs(_))
        ));
        assert_eq!(c.check("colour", 1), Ok(()));

        let mut r = ColorStats::default();
        let mut g = frame(4);
        g.resolved[14][0] -= 1;
        r.add_resolved(&e, &g).unwrap();
        assert_eq!(r.max_diff, [1, 0, 0, 0]);
        assert_eq!((r.exact, r.values, r.pixels_over_0), (14, 15, 1));
    }

    #[test]
    fn one_ulp_of_depth_is_reported_exactly() {
        let (e, mut g) = (frame(1), frame(1));
        let d = g.depth.as_mut().unwrap();
        d[7] = f32::from_bits(d[7].to_bits() + 1);
        let mut s = DepthStats::default();
        s.add_frames(&e, &g).unwrap();
        assert_eq!((s.max_ulps, s.differing, s.one_written), (1, 1, 0));
        assert!(matches!(s.check(0), Err(CompareError::Differs(_))));
        assert_eq!(s.check(1), Ok(()));
    }

    #[test]
    fn a_sample_written_by_one_side_only_is_a_depth_failure() {
        let (e, mut g) = (frame(1), frame(1));
        g.depth.as_mut().unwrap()[4] = 1.0;
        let mut s = DepthStats::default();
        s.add_frames(&e, &g).unwrap();
        assert_eq!((s.one_written, s.max_ulps), (1, 0));
        assert!(matches!(s.check(u64::MAX), Err(CompareError::Differs(_))));
    }

    #[test]
    fn frames_of_different_shapes_are_errors() {
        let e = frame(4);
        let one = frame(1);
        assert!(CoverageStats::new(5, 3).add(&e, &one).is_err());
        assert!(ColorStats::default().add_samples(&e, &one).is_err());
        assert!(ColorStats::default()
            .add(&e.color, &e.color[1..], 4)
            .is_err());
        assert!(ColorStats::default()
            .add(&e.color[..6], &e.color[..6], 4)
            .is_err());
        assert!(DepthStats::default().add(&[0.5, 0.5], &[0.5]).is_err());
        let mut no_depth = frame(4);
        no_depth.depth = None;
        assert!(DepthStats::default().add_frames(&e, &no_depth).is_err());
        assert!(DepthStats::default()
            .add_frames(&no_depth, &no_depth)
            .is_err());
        // Statistics of one size do not merge into another's.
        let mut a = CoverageStats::new(5, 3);
        assert!(a.merge(&CoverageStats::new(3, 5)).is_err());
        // A frame of another size than the statistics.
        let mut b = CoverageStats::new(6, 3);
        assert!(b.add(&e, &frame(4)).is_err());
        assert_eq!((b.samples, b.draws), (0, 0), "nothing added on error");
    }

    #[test]
    fn an_empty_comparison_is_an_error_not_agreement() {
        assert_eq!(
            CoverageStats::new(5, 3).check(),
            Err(CompareError::Empty("coverage"))
        );
        let c = ColorStats::default();
        assert_eq!(c.exact_fraction(), None);
        assert_eq!(c.check("flat", 0), Err(CompareError::Empty("flat")));
        assert_eq!(c.to_string(), "nothing compared");
        assert_eq!(
            DepthStats::default().check(0),
            Err(CompareError::Empty("depth"))
        );
        // Depth where neither side wrote anything compares samples but proves nothing.
        let mut cleared = frame(1);
        cleared.depth = Some(vec![1.0; 15]);
        let mut s = DepthStats::default();
        s.add_frames(&cleared, &cleared).unwrap();
        assert_eq!(s.check(0), Err(CompareError::Empty("depth")));
    }
}
