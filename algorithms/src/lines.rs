//! Line rasterisation: the naive and incremental floating-point versions (kept to show
//! why they fail) and Bresenham's midpoint algorithm (integers only, all octants,
//! symmetric, with fast paths and a trace).
//!
//! # The decision variable `F`
//!
//! In the first octant (`0 <= h <= w` with `w = x1 - x0`, `h = y1 - y0`) the ideal line
//! is `f(x, y) = h (x - x0) - w (y - y0) = 0`. After setting pixel `(x, y)` the next pixel
//! is either `(x+1, y)` or `(x+1, y+1)`; the midpoint between them is `(x+1, y+1/2)`.
//! `F = 2 f(x+1, y+1/2)` is an integer (that is why it is doubled) and starts at
//! `F = 2h - w`. If `F < 0` the line passes below the midpoint: keep `y`, `F += 2h`.
//! Otherwise step `y += 1` and `F += 2(h - w)`. Only additions and comparisons happen
//! inside the loop; `2h` and `2(h - w)` are computed once before it.
//!
//! Other octants swap the roles of `x` and `y` (when `|dy| > |dx|`) and step by `-1`
//! where the direction is negative, with `w = |major delta|`, `h = |minor delta|`.
//!
//! # The tie rule, and why P to Q equals Q to P
//!
//! `F == 0` means the ideal line passes exactly through the midpoint: both candidate
//! pixels are equally near. The textbook first octant steps on a tie (`F >= 0`), which
//! picks the pixel with the **larger minor coordinate**. This module applies that rule in
//! absolute terms in every octant: on a tie choose the larger `y` (x-major lines) or the
//! larger `x` (y-major lines). So when the minor direction is positive a tie steps
//! (`F >= 0`), and when it is negative a tie does not step (`F > 0`). Because the chosen
//! pixel in every column is then "the nearest pixel, ties to the larger minor
//! coordinate", which depends only on the ideal line and not on the direction of
//! travel, drawing P to Q and Q to P sets exactly the same pixels while each trace keeps
//! its true drawing order (from the first endpoint given).
//!
//! # Fast paths
//!
//! Horizontal, vertical and diagonal lines need no decisions. Their traces still report
//! the value the general loop would hold, which for these lines is constant: `F = -w` for
//! horizontal and vertical lines (`h = 0`, so `F += 2h` adds nothing) and `F = w` for
//! diagonals (`h = w`, so every step adds `2(h - w) = 0`). Traces are therefore uniform:
//! a fast-path trace is identical to the general algorithm's.

use crate::image::{overlay_segment, zoomed_grid};
use crate::{Pixel, RgbaImage};

/// Which line algorithm to run (the sample's `--method`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// `y = m x + b` evaluated per column in floating point: [`naive_line`].
    Naive,
    /// `y += m` per column in floating point: [`incremental_line`].
    Incremental,
    /// Integer midpoint algorithm: [`bresenham`].
    Bresenham,
}

impl std::str::FromStr for Method {
    type Err = String;

    /// Parses `naive`, `incremental` or `bresenham`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "naive" => Ok(Method::Naive),
            "incremental" => Ok(Method::Incremental),
            "bresenham" => Ok(Method::Bresenham),
            other => Err(format!(
                "unknown method '{other}' (expected naive, incremental or bresenham)"
            )),
        }
    }
}

/// Why a floating-point line could not be drawn at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FloatLineFailure {
    /// `m = dy / dx` is not finite: `dx == 0` gives `+inf`/`-inf` for a vertical line and
    /// `NaN` when both endpoints coincide. The value is kept so a learner can see it.
    /// (Carrying on would be worse than stopping: `NaN as i32` is `0` in Rust, so the
    /// "drawn" pixels would be garbage.)
    NonFiniteSlope(f64),
}

impl std::fmt::Display for FloatLineFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FloatLineFailure::NonFiniteSlope(m) => {
                write!(f, "slope m = dy/dx = {m} is not finite (dx == 0)")
            }
        }
    }
}

impl std::error::Error for FloatLineFailure {}

/// Rounds to the nearest integer with ties going up (`floor(v + 0.5)`), the same tie
/// rule Bresenham uses in the first octant, so the methods agree where they work.
fn round_half_up(v: f64) -> i32 {
    (v + 0.5).floor() as i32
}

fn slope(p0: Pixel, p1: Pixel) -> Result<f64, FloatLineFailure> {
    let m = f64::from(p1.1 - p0.1) / f64::from(p1.0 - p0.0);
    if m.is_finite() {
        Ok(m)
    } else {
        Err(FloatLineFailure::NonFiniteSlope(m))
    }
}

/// The naive line: `m = dy/dx`, `b = y0 - m x0`, and for `x` in `x0..=x1` set
/// `(x, round(m x + b))`. Kept to show its failures, which the tests pin:
///
/// - gaps when `|m| > 1` (one pixel per column, but the line climbs more than one row
///   per column);
/// - a vertical line (`dx == 0`) has a non-finite slope: returns
///   [`FloatLineFailure::NonFiniteSlope`];
/// - `x0 > x1` draws nothing (the loop `x0..=x1` is empty);
/// - a multiply and a float round per pixel (slow).
pub fn naive_line(p0: Pixel, p1: Pixel) -> Result<Vec<Pixel>, FloatLineFailure> {
    let m = slope(p0, p1)?;
    let b = f64::from(p0.1) - m * f64::from(p0.0);
    Ok((p0.0..=p1.0)
        .map(|x| (x, round_half_up(m * f64::from(x) + b)))
        .collect())
}

/// The incremental line: start at `y = y0` and add `m` per column. Removes the multiply
/// but is still floating point, so it shares every failure of [`naive_line`] and adds
/// one: rounding error accumulates with each addition, so long lines can drift away
/// from the nearest pixel.
pub fn incremental_line(p0: Pixel, p1: Pixel) -> Result<Vec<Pixel>, FloatLineFailure> {
    let m = slope(p0, p1)?;
    let mut y = f64::from(p0.1);
    let mut out = Vec::new();
    for x in p0.0..=p1.0 {
        out.push((x, round_half_up(y)));
        y += m;
    }
    Ok(out)
}

/// One pixel set by Bresenham's algorithm, with the decision variable at that moment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceStep {
    /// Pixel column.
    pub x: i32,
    /// Pixel row.
    pub y: i32,
    /// The decision variable `F` when this pixel was set, before it was updated.
    pub f: i64,
}

/// The pixels of the line from `p0` to `p1` by Bresenham's midpoint algorithm, in
/// drawing order (from `p0`). Integers only, all eight octants, fast paths for
/// horizontal, vertical and diagonal lines, and the same pixel set for either direction.
pub fn bresenham(p0: Pixel, p1: Pixel) -> Vec<Pixel> {
    bresenham_trace(p0, p1)
        .into_iter()
        .map(|s| (s.x, s.y))
        .collect()
}

/// [`bresenham`] with the decision variable: `(x, y, F)` for each pixel in drawing
/// order. Horizontal, vertical and diagonal lines take fast paths that report the
/// (constant) `F` the general loop would hold; see the module docs.
pub fn bresenham_trace(p0: Pixel, p1: Pixel) -> Vec<TraceStep> {
    let (x0, y0) = (i64::from(p0.0), i64::from(p0.1));
    let (dx, dy) = (i64::from(p1.0) - x0, i64::from(p1.1) - y0);
    let (sx, sy) = (dx.signum(), dy.signum());
    let (adx, ady) = (dx.abs(), dy.abs());
    let step = |x: i64, y: i64, f: i64| TraceStep {
        x: x as i32,
        y: y as i32,
        f,
    };
    if dy == 0 {
        // Horizontal: w = |dx|, h = 0, so F = -w forever and y never changes.
        return (0..=adx).map(|i| step(x0 + sx * i, y0, -adx)).collect();
    }
    if dx == 0 {
        // Vertical: y is the major axis, w = |dy|, h = 0: F = -w, x never changes.
        return (0..=ady).map(|i| step(x0, y0 + sy * i, -ady)).collect();
    }
    if adx == ady {
        // Diagonal: h = w, F = 2h - w = w and every step adds 2(h - w) = 0.
        return (0..=adx)
            .map(|i| step(x0 + sx * i, y0 + sy * i, adx))
            .collect();
    }
    bresenham_general_trace(p0, p1)
}

/// The general Bresenham loop with no fast paths, exactly as in the module docs. Public
/// so learners (and the tests) can check the fast paths give identical traces.
pub fn bresenham_general_trace(p0: Pixel, p1: Pixel) -> Vec<TraceStep> {
    let (x0, y0) = (i64::from(p0.0), i64::from(p0.1));
    let (dx, dy) = (i64::from(p1.0) - x0, i64::from(p1.1) - y0);
    let (sx, sy) = (dx.signum(), dy.signum());
    let x_major = dx.abs() >= dy.abs();
    // Work in (major, minor) coordinates so one loop serves all eight octants.
    let (w, h) = if x_major {
        (dx.abs(), dy.abs())
    } else {
        (dy.abs(), dx.abs())
    };
    let (s_major, s_minor) = if x_major { (sx, sy) } else { (sy, sx) };
    let (mut major, mut minor) = if x_major { (x0, y0) } else { (y0, x0) };
    // Tie rule: on F == 0 choose the larger minor coordinate, i.e. step only when the
    // minor direction is positive. This is what makes P->Q and Q->P agree.
    let step_on_tie = s_minor > 0;
    // The only "multiplications" are these doublings, done once, outside the loop.
    let two_h = h + h;
    let two_h_minus_w = (h - w) + (h - w);
    let mut f = two_h - w;
    let mut out = Vec::with_capacity(w as usize + 1);
    for _ in 0..=w {
        let (x, y) = if x_major {
            (major, minor)
        } else {
            (minor, major)
        };
        out.push(TraceStep {
            x: x as i32,
            y: y as i32,
            f,
        });
        if f > 0 || (f == 0 && step_on_tie) {
            minor += s_minor;
            f += two_h_minus_w;
        } else {
            f += two_h;
        }
        major += s_major;
    }
    out
}

/// Formats a trace exactly as `lines --trace` prints it: a header line `x y F`, then one
/// line `x y F` per pixel (single spaces, decimal integers), each ending in `\n`.
///
/// For `(0,0)` to `(5,2)`:
/// ```
/// let t = algorithms::lines::bresenham_trace((0, 0), (5, 2));
/// assert_eq!(
///     algorithms::lines::format_trace(&t),
///     "x y F\n0 0 -1\n1 0 3\n2 1 -3\n3 1 1\n4 2 -5\n5 2 -1\n"
/// );
/// ```
pub fn format_trace(steps: &[TraceStep]) -> String {
    let mut s = String::from("x y F\n");
    for t in steps {
        s.push_str(&format!("{} {} {}\n", t.x, t.y, t.f));
    }
    s
}

/// The pixels `method` sets for the line `p0` to `p1`.
pub fn draw(method: Method, p0: Pixel, p1: Pixel) -> Result<Vec<Pixel>, FloatLineFailure> {
    match method {
        Method::Naive => naive_line(p0, p1),
        Method::Incremental => incremental_line(p0, p1),
        Method::Bresenham => Ok(bresenham(p0, p1)),
    }
}

/// True when consecutive pixels are 8-neighbours (differ by at most 1 in x and in y and
/// are not equal): the line has no gaps and no doubled pixels.
pub fn is_8_connected(pixels: &[Pixel]) -> bool {
    pixels.windows(2).all(|w| {
        let (ddx, ddy) = ((w[1].0 - w[0].0).abs(), (w[1].1 - w[0].1).abs());
        ddx.max(ddy) == 1
    })
}

/// `(columns, rows)` of the grid [`render_zoomed`] draws for this line: the endpoints'
/// bounding box plus one pixel of margin on every side.
pub fn grid_dims(p0: Pixel, p1: Pixel) -> (u32, u32) {
    let cols = (i64::from(p0.0.max(p1.0)) - i64::from(p0.0.min(p1.0)) + 3) as u32;
    let rows = (i64::from(p0.1.max(p1.1)) - i64::from(p0.1.min(p1.1)) + 3) as u32;
    (cols, rows)
}

/// Draws a zoomed picture of the pixel grid around the line: each grid pixel becomes a
/// `zoom` x `zoom` square, the set `pixels` are filled dark blue, and the ideal line from
/// centre of `p0` to centre of `p1` is drawn over them in red. The grid covers the
/// endpoints' bounding box plus one pixel of margin; grid column 0 is `min(x0, x1) - 1`.
pub fn render_zoomed(p0: Pixel, p1: Pixel, pixels: &[Pixel], zoom: u32) -> RgbaImage {
    let (minx, miny) = (p0.0.min(p1.0) - 1, p0.1.min(p1.1) - 1);
    let (cols, rows) = grid_dims(p0, p1);
    let set: std::collections::HashSet<Pixel> = pixels.iter().copied().collect();
    let mut img = zoomed_grid(cols, rows, zoom, [40, 70, 160, 255], |c, r| {
        set.contains(&(c + minx, r + miny))
    });
    let centre = |p: Pixel| (f64::from(p.0 - minx) + 0.5, f64::from(p.1 - miny) + 0.5);
    overlay_segment(&mut img, zoom, centre(p0), centre(p1), [220, 30, 30]);
    img
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn hand_trace_first_octant() {
        // w = 5, h = 2: F starts at 2h - w = -1, adds 2h = 4 or 2(h - w) = -6.
        // x=0 F=-1 <0 keep  -> F=3
        // x=1 F=3  >=0 step -> y=1, F=-3
        // x=2 F=-3 keep     -> F=1
        // x=3 F=1  step     -> y=2, F=-5
        // x=4 F=-5 keep     -> F=-1
        // x=5 F=-1 (last pixel)
        let t = bresenham_trace((0, 0), (5, 2));
        assert_eq!(
            format_trace(&t),
            "x y F\n0 0 -1\n1 0 3\n2 1 -3\n3 1 1\n4 2 -5\n5 2 -1\n"
        );
    }

    #[test]
    fn hand_trace_reverse_keeps_drawing_order() {
        // (5,2) -> (0,0): x-major, sx = -1, sy = -1, same w, h and F sequence, but on a
        // tie (none here) it would not step. Same pixels, reversed order.
        let t = bresenham_trace((5, 2), (0, 0));
        assert_eq!(
            format_trace(&t),
            "x y F\n5 2 -1\n4 2 3\n3 1 -3\n2 1 1\n1 0 -5\n0 0 -1\n"
        );
    }

    #[test]
    fn hand_trace_tie() {
        // (0,0) -> (2,1): the line passes through the midpoint (1, 0.5): F = 2h - w = 0.
        // Forward (sy > 0) steps on the tie: pixel (1,1).
        assert_eq!(
            format_trace(&bresenham_trace((0, 0), (2, 1))),
            "x y F\n0 0 0\n1 1 -2\n2 1 0\n"
        );
        // Backward (sy < 0) does not step on the tie, so it also picks (1,1).
        assert_eq!(
            format_trace(&bresenham_trace((2, 1), (0, 0))),
            "x y F\n2 1 0\n1 1 2\n0 0 0\n"
        );
    }

    #[test]
    fn fast_path_traces() {
        assert_eq!(
            format_trace(&bresenham_trace((1, 1), (4, 1))),
            "x y F\n1 1 -3\n2 1 -3\n3 1 -3\n4 1 -3\n"
        );
        assert_eq!(
            format_trace(&bresenham_trace((0, 2), (0, 0))),
            "x y F\n0 2 -2\n0 1 -2\n0 0 -2\n"
        );
        assert_eq!(
            format_trace(&bresenham_trace((0, 0), (-2, 2))),
            "x y F\n0 0 2\n-1 1 2\n-2 2 2\n"
        );
        assert_eq!(
            format_trace(&bresenham_trace((7, 7), (7, 7))),
            "x y F\n7 7 0\n"
        );
    }

    #[test]
    fn naive_has_gaps_when_steep() {
        // m = 3: one pixel per column, but rows 1, 2, 4 and 5 are never visited.
        let px = naive_line((0, 0), (2, 6)).unwrap();
        assert_eq!(px, vec![(0, 0), (1, 3), (2, 6)]);
        assert!(!is_8_connected(&px));
        // The incremental version has the same gap.
        assert_eq!(incremental_line((0, 0), (2, 6)).unwrap(), px);
        // Bresenham fills every row.
        let b = bresenham((0, 0), (2, 6));
        assert_eq!(b.len(), 7);
        assert!(is_8_connected(&b));
    }

    #[test]
    fn naive_vertical_line_has_infinite_slope() {
        match naive_line((3, 0), (3, 5)) {
            Err(FloatLineFailure::NonFiniteSlope(m)) => assert!(m.is_infinite() && m > 0.0),
            other => panic!("expected a non-finite slope, got {other:?}"),
        }
        match incremental_line((3, 5), (3, 0)) {
            Err(FloatLineFailure::NonFiniteSlope(m)) => assert!(m.is_infinite() && m < 0.0),
            other => panic!("expected a non-finite slope, got {other:?}"),
        }
        // A single point: 0 / 0 is NaN.
        match naive_line((3, 3), (3, 3)) {
            Err(FloatLineFailure::NonFiniteSlope(m)) => assert!(m.is_nan()),
            other => panic!("expected NaN, got {other:?}"),
        }
        assert_eq!(bresenham((3, 0), (3, 2)), vec![(3, 0), (3, 1), (3, 2)]);
    }

    #[test]
    fn naive_reversed_draws_nothing() {
        assert_eq!(naive_line((5, 2), (0, 0)).unwrap(), vec![]);
        assert_eq!(incremental_line((5, 2), (0, 0)).unwrap(), vec![]);
        assert_eq!(bresenham((5, 2), (0, 0)).len(), 6);
    }

    #[test]
    fn naive_agrees_with_bresenham_where_it_works() {
        for &(p, q) in &[((0, 0), (5, 2)), ((0, 0), (7, 3)), ((-3, 4), (9, -1))] {
            assert_eq!(naive_line(p, q).unwrap(), bresenham(p, q));
        }
    }

    #[test]
    fn incremental_drift_pinned() {
        // (0,0) -> (12,10): m = 5/6. At x = 9 the ideal y is exactly 7.5, a tie that
        // rounds up to 8. Nine additions of the float 5/6 give 7.4999999999999991, which
        // rounds down to 7: one pixel wrong. The naive formula, one rounding only, gets 8.
        let (p, q) = ((0, 0), (12, 10));
        let d = crate::diff_pixels(&incremental_line(p, q).unwrap(), &bresenham(p, q));
        assert_eq!(d.only_a, vec![(9, 7)]);
        assert_eq!(d.only_b, vec![(9, 8)]);
        assert_eq!(naive_line(p, q).unwrap(), bresenham(p, q));
    }

    #[test]
    fn fast_paths_match_general() {
        for &(p, q) in &[
            ((0, 0), (6, 0)),
            ((6, 3), (-2, 3)),
            ((1, 1), (1, 9)),
            ((1, 9), (1, 1)),
            ((0, 0), (4, 4)),
            ((4, 4), (0, 0)),
            ((0, 4), (4, 0)),
            ((4, 0), (0, 4)),
            ((2, 2), (2, 2)),
        ] {
            assert_eq!(
                bresenham_trace(p, q),
                bresenham_general_trace(p, q),
                "{p:?} {q:?}"
            );
        }
    }

    #[test]
    fn method_parse() {
        assert_eq!("naive".parse::<Method>(), Ok(Method::Naive));
        assert_eq!("bresenham".parse::<Method>(), Ok(Method::Bresenham));
        assert!("dda".parse::<Method>().is_err());
    }

    #[test]
    fn zoomed_picture_size() {
        let img = render_zoomed((0, 0), (5, 2), &bresenham((0, 0), (5, 2)), 8);
        // 8 columns (-1..=6), 5 rows (-1..=3), 8 px each, plus the closing grid line.
        assert_eq!((img.width, img.height), (8 * 8 + 1, 5 * 8 + 1));
        assert_eq!(grid_dims((5, 2), (0, 0)), (8, 5));
    }

    /// `|minor - ideal minor| <= 1/2` in exact integer arithmetic.
    fn within_half(p0: Pixel, p1: Pixel, px: Pixel) -> bool {
        let (dx, dy) = (i64::from(p1.0 - p0.0), i64::from(p1.1 - p0.1));
        let (ex, ey) = (i64::from(px.0 - p0.0), i64::from(px.1 - p0.1));
        if dx.abs() >= dy.abs() {
            // y_ideal = dy * ex / dx; |ey - y_ideal| <= 1/2  <=>  |2 ey dx - 2 dy ex| <= |dx|
            (2 * ey * dx - 2 * dy * ex).abs() <= dx.abs()
        } else {
            (2 * ex * dy - 2 * dx * ey).abs() <= dy.abs()
        }
    }

    proptest! {
        // A fixed seed: a failure on one run reproduces on every run (proptest also records
        // the failing case under proptest-regressions/, which is committed).
        #![proptest_config(ProptestConfig {
            cases: 2000,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x6c696e65),
            ..ProptestConfig::default()
        })]

        #[test]
        fn bresenham_properties(x0 in -300i32..300, y0 in -300i32..300,
                                x1 in -300i32..300, y1 in -300i32..300) {
            let (p, q) = ((x0, y0), (x1, y1));
            let px = bresenham(p, q);
            // Starts and ends at the endpoints, 8-connected.
            prop_assert_eq!(px[0], p);
            prop_assert_eq!(*px.last().unwrap(), q);
            prop_assert!(is_8_connected(&px));
            // Exactly one pixel per step of the major axis.
            let x_major = (x1 - x0).abs() >= (y1 - y0).abs();
            let major: Vec<i32> = px.iter().map(|p| if x_major { p.0 } else { p.1 }).collect();
            let len = (if x_major { x1 - x0 } else { y1 - y0 }).unsigned_abs() as usize + 1;
            prop_assert_eq!(major.len(), len);
            let dir = if x_major { (x1 - x0).signum() } else { (y1 - y0).signum() };
            for w in major.windows(2) {
                prop_assert_eq!(w[1] - w[0], dir);
            }
            // Each pixel within half a pixel of the ideal line along the minor axis.
            for &pix in &px {
                prop_assert!(within_half(p, q, pix), "{:?} too far from {:?}-{:?}", pix, p, q);
            }
            // Same set in both directions (and in fact the exact reverse order).
            let back = bresenham(q, p);
            prop_assert!(crate::diff_pixels(&px, &back).is_empty());
            let mut rev = back.clone();
            rev.reverse();
            prop_assert_eq!(rev, px);
            // Fast paths agree with the general loop.
            prop_assert_eq!(bresenham_trace(p, q), bresenham_general_trace(p, q));
        }

        #[test]
        fn general_loop_is_symmetric_too(x0 in -50i32..50, y0 in -50i32..50,
                                          x1 in -50i32..50, y1 in -50i32..50) {
            let a: Vec<Pixel> = bresenham_general_trace((x0, y0), (x1, y1))
                .iter().map(|s| (s.x, s.y)).collect();
            let b: Vec<Pixel> = bresenham_general_trace((x1, y1), (x0, y0))
                .iter().map(|s| (s.x, s.y)).collect();
            prop_assert!(crate::diff_pixels(&a, &b).is_empty());
        }
    }
}
