//! Classic rasterisation and antialiasing algorithms, written to be traced by hand.
//!
//! Everything here is pure Rust with no dependencies, so a learner can read, run and test
//! it without a GPU. The samples (`lines`, `polygon_fill`, `antialiasing`) are thin
//! command-line wrappers around these functions, and the engine's driver comparisons can
//! diff the driver's pixels against the textbook answers with [`diff_pixels`].
//!
//! Conventions used throughout:
//! - A pixel `(x, y)` is the unit square `[x, x+1] x [y, y+1]`; its centre, the point the
//!   line and polygon algorithms sample, is `(x + 0.5, y + 0.5)`.
//! - `y` grows downwards in images (row 0 is the top row), as in screen space.
//! - Images are plain buffers ([`RgbaImage`] holds RGBA8, [`aa::CoverageImage`] holds
//!   coverage in `[0, 1]`); writing them to PNG is the samples' job.
//!
//! Modules:
//! - [`lines`]: naive, incremental and Bresenham midpoint line drawing, with traces.
//! - [`polygon`]: per-pixel crossing test and the edge-table/active-edge-list scanline fill.
//! - [`aa`]: exact area coverage, supersampling, weighted, jittered and adaptive sampling.
//! - [`rng`]: a tiny seeded PCG32 generator for the stochastic methods.
//! - [`image`]: the RGBA8 buffer and the small drawing helpers behind the pictures.
//! - Here: [`diff_pixels`] and [`lit_pixels`] to compare pixel sets (for example a
//!   driver's read-back rendering against the textbook), and [`format_decimal`].

#![warn(missing_docs)]

pub mod aa;
pub mod image;
pub mod lines;
pub mod polygon;
pub mod rng;

pub use image::RgbaImage;

/// A pixel address: `(x, y)` in integer screen coordinates.
pub type Pixel = (i32, i32);

/// The difference between two pixel sets, as produced by [`diff_pixels`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PixelDiff {
    /// Pixels present in the first set but not the second, sorted by `(y, x)`.
    pub only_a: Vec<Pixel>,
    /// Pixels present in the second set but not the first, sorted by `(y, x)`.
    pub only_b: Vec<Pixel>,
}

impl PixelDiff {
    /// True when both sets hold exactly the same pixels.
    pub fn is_empty(&self) -> bool {
        self.only_a.is_empty() && self.only_b.is_empty()
    }

    /// One line for reports: `N differ`, then `: only A (x,y) ...` and `; only B ...` for
    /// the non-empty sides, each side listing at most `limit` pixels and then `(+K more)`.
    /// For example `1 differ: only textbook (5,2)` for
    /// `diff_pixels(&driver, &textbook).describe("driver", "textbook", 20)`.
    pub fn describe(&self, a_name: &str, b_name: &str, limit: usize) -> String {
        let list = |pixels: &[Pixel]| {
            let mut s: Vec<String> = pixels
                .iter()
                .take(limit)
                .map(|p| format!("({},{})", p.0, p.1))
                .collect();
            if pixels.len() > limit {
                s.push(format!("(+{} more)", pixels.len() - limit));
            }
            s.join(" ")
        };
        let mut parts = Vec::new();
        if !self.only_a.is_empty() {
            parts.push(format!("only {a_name} {}", list(&self.only_a)));
        }
        if !self.only_b.is_empty() {
            parts.push(format!("only {b_name} {}", list(&self.only_b)));
        }
        let n = self.only_a.len() + self.only_b.len();
        if parts.is_empty() {
            format!("{n} differ")
        } else {
            format!("{n} differ: {}", parts.join("; "))
        }
    }
}

/// Compares two pixel lists as sets (order and duplicates ignored).
///
/// This is how a driver's output (for example the pixels lavapipe sets for a
/// `VK_EXT_line_rasterization` Bresenham line, read back from an image) is checked
/// against the textbook answer from [`lines::bresenham`].
pub fn diff_pixels(a: &[Pixel], b: &[Pixel]) -> PixelDiff {
    let a = sorted_set(a);
    let b = sorted_set(b);
    // A merge walk over the two sorted lists: linear time, and easy to follow.
    let (mut i, mut j) = (0, 0);
    let mut diff = PixelDiff::default();
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(pa), Some(pb)) if key(*pa) == key(*pb) => {
                i += 1;
                j += 1;
            }
            (Some(pa), Some(pb)) if key(*pa) < key(*pb) => {
                diff.only_a.push(*pa);
                i += 1;
            }
            (Some(_), Some(pb)) => {
                diff.only_b.push(*pb);
                j += 1;
            }
            (Some(pa), None) => {
                diff.only_a.push(*pa);
                i += 1;
            }
            (None, Some(pb)) => {
                diff.only_b.push(*pb);
                j += 1;
            }
            (None, None) => unreachable!("loop condition guarantees one side has items"),
        }
    }
    diff
}

/// The pixels of an RGBA8 image (rows top to bottom, 4 bytes per pixel) for which
/// `is_lit` holds, row by row: how a driver's rendering, read back, becomes a pixel list
/// for [`diff_pixels`]. For example `lit_pixels(w, h, &rgba, |p| p[0] > 127)`.
pub fn lit_pixels(
    width: u32,
    height: u32,
    rgba: &[u8],
    is_lit: impl Fn([u8; 4]) -> bool,
) -> Vec<Pixel> {
    let mut out = Vec::new();
    for y in 0..height {
        for x in 0..width {
            let i = (y as usize * width as usize + x as usize) * 4;
            let Some(p) = rgba.get(i..i + 4) else {
                return out; // a short buffer: stop rather than panic
            };
            if is_lit([p[0], p[1], p[2], p[3]]) {
                out.push((x as i32, y as i32));
            }
        }
    }
    out
}

/// Row-major order key: sort by `y`, then `x`, as an image is read.
fn key(p: Pixel) -> (i32, i32) {
    (p.1, p.0)
}

fn sorted_set(p: &[Pixel]) -> Vec<Pixel> {
    let mut v = p.to_vec();
    v.sort_by_key(|&p| key(p));
    v.dedup();
    v
}

/// Formats a number with at most three decimals, trailing zeros (and a bare `.`)
/// trimmed, and never `-0`: `0.5`, `-1.25`, `0.333`, `2`. Rounding is Rust's `{:.3}`:
/// to nearest, exact ties to even (`0.0625` prints `0.062`, `0.1875` prints `0.188`).
///
/// Used by the traces so that the printed values are short and stable.
pub fn format_decimal(value: f64) -> String {
    let s = format!("{value:.3}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn diff_reports_both_sides() {
        let d = diff_pixels(&[(0, 0), (1, 0), (2, 1)], &[(2, 1), (1, 1), (0, 0), (0, 0)]);
        assert_eq!(d.only_a, vec![(1, 0)]);
        assert_eq!(d.only_b, vec![(1, 1)]);
        assert!(!d.is_empty());
        assert!(diff_pixels(&[(3, 4)], &[(3, 4), (3, 4)]).is_empty());
    }

    #[test]
    fn describe_lists_both_sides() {
        let d = diff_pixels(&[(0, 0), (1, 0), (2, 0)], &[(0, 0), (5, 2)]);
        assert_eq!(
            d.describe("driver", "textbook", 20),
            "3 differ: only driver (1,0) (2,0); only textbook (5,2)"
        );
        assert_eq!(
            d.describe("a", "b", 1),
            "3 differ: only a (1,0) (+1 more); only b (5,2)"
        );
        assert_eq!(
            diff_pixels(&[(1, 1)], &[(1, 1)]).describe("a", "b", 5),
            "0 differ"
        );
    }

    #[test]
    fn lit_pixels_reads_rgba() {
        let mut img = RgbaImage::new(3, 2, [0, 0, 0, 255]);
        img.put(2, 0, [255, 0, 0, 255]);
        img.put(0, 1, [200, 0, 0, 255]);
        let lit = lit_pixels(3, 2, &img.data, |p| p[0] > 127);
        assert_eq!(lit, vec![(2, 0), (0, 1)]);
        assert!(diff_pixels(&lit, &[(0, 1), (2, 0)]).is_empty());
    }

    #[test]
    fn decimals_are_trimmed() {
        assert_eq!(format_decimal(0.5), "0.5");
        assert_eq!(format_decimal(2.0), "2");
        assert_eq!(format_decimal(-0.25), "-0.25");
        assert_eq!(format_decimal(1.0 / 3.0), "0.333");
        assert_eq!(format_decimal(-0.0001), "0");
        assert_eq!(format_decimal(-1.5), "-1.5");
        assert_eq!(format_decimal(0.0625), "0.062");
        assert_eq!(format_decimal(0.1875), "0.188");
    }
}
