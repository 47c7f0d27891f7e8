//! Polygon filling: the per-pixel edge-crossing test (correct, slow) and the scanline
//! algorithm with an edge table and an active edge list (correct, fast), which produce
//! exactly the same pixels.
//!
//! # Sample points and the fill rule
//!
//! Vertices have integer coordinates. Pixel `(x, y)` is filled when its centre
//! `(x + 0.5, y + 0.5)` is inside the polygon (even-odd rule), where a centre lying
//! exactly on an edge counts as inside when that edge is a *left* boundary (the interior
//! is to its right, towards `+x`) and outside when it is a *right* boundary. In
//! half-open form: on each sample row the filled centres are those with
//! `x_left <= x + 0.5 < x_right`.
//!
//! The *top*/*bottom* half of the usual "top-left" rule never comes into play, and this
//! is deliberate: sample rows are at half-integer `y` and vertices at integer `y`, so a
//! sample row never passes through a vertex or along a horizontal edge. Hence:
//! - an edge with lower end `y_in` and upper end `y_out` crosses sample row `y + 0.5`
//!   exactly when `y_in <= y < y_out` (half-open in integer `y`);
//! - adjacent polygons that share an edge tile with no gaps and no overlaps: a centre on
//!   a shared sloped edge is on the left boundary of exactly one of them, and a centre is
//!   never on a shared vertical edge (centres have half-integer `x`) or horizontal edge.
//!
//! ("Lower" and "upper" refer to smaller and larger `y`; in an image, with `y` growing
//! downwards, "lower y" is nearer the top.)
//!
//! # Exact arithmetic
//!
//! The crossing of an edge from `(xa, ya)` (lower) to `(xb, yb)` with sample row
//! `y + 0.5` is `x = xa + dx (2 (y - ya) + 1) / (2 dy)`, with `dx = xb - xa`,
//! `dy = yb - ya > 0`. Every edge keeps its `x` as an integer numerator over the fixed
//! denominator `2 dy`; advancing one scanline adds `2 dx` to the numerator (the inverse
//! slope `dx / dy` written over `2 dy`). No rounding ever happens, so the scanline fill
//! and the crossing test agree exactly. The traces print these rationals as decimals
//! with at most 3 decimals, trimmed (see [`crate::format_decimal`]).
//!
//! Coordinates must lie within `±MAX_COORD` (2^20, checked by [`parse_polygon`]); the
//! numerators then stay below 2^44, far inside `i64`, and comparisons use `i128`.
//!
//! # The scanline loop (remove, advance, add)
//!
//! For each scanline `y` from the lowest `y_in` up to (not including) the highest
//! `y_out`: remove active edges whose `y_out == y`; advance every remaining edge's `x` by
//! its increment (from row `y - 1 + 0.5` to row `y + 0.5`); add the edge-table edges with
//! `y_in == y`, each starting at its lower vertex's `x` plus *half* an increment (the
//! sample row is half a row above the vertex); keep the list sorted by `x` (then
//! increment); fill each run between successive pairs of crossings.

use crate::image::{overlay_segment, zoomed_grid};
use crate::{format_decimal, Pixel, RgbaImage};
use std::cmp::Ordering;

/// The largest coordinate magnitude [`parse_polygon`] accepts, which keeps every
/// intermediate product comfortably inside `i64`/`i128`.
pub const MAX_COORD: i32 = 1 << 20;

/// An exact fraction `num / den` with `den > 0`, compared by cross-multiplication.
#[derive(Debug, Clone, Copy)]
pub struct Fraction {
    /// Numerator.
    pub num: i64,
    /// Denominator, always positive.
    pub den: i64,
}

impl Fraction {
    /// The value as a float, for printing and pictures only.
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    fn cmp_exact(self, other: Fraction) -> Ordering {
        (i128::from(self.num) * i128::from(other.den))
            .cmp(&(i128::from(other.num) * i128::from(self.den)))
    }
}

impl PartialEq for Fraction {
    fn eq(&self, other: &Self) -> bool {
        self.cmp_exact(*other) == Ordering::Equal
    }
}

impl Eq for Fraction {}

impl PartialOrd for Fraction {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Fraction {
    fn cmp(&self, other: &Self) -> Ordering {
        self.cmp_exact(*other)
    }
}

/// One row of the edge table: a non-horizontal edge, stored from its lower end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EdgeRow {
    /// The smaller `y` of the edge's two vertices (first scanline it crosses).
    pub y_in: i64,
    /// The `x` of the vertex at `y_in`.
    pub x: i64,
    /// `x_upper - x` (numerator of the inverse slope).
    pub dx: i64,
    /// `y_out - y_in`, always positive (denominator of the inverse slope).
    pub dy: i64,
    /// The larger `y`; the edge is removed when the scanline reaches it.
    pub y_out: i64,
}

impl EdgeRow {
    /// The inverse slope `dx / dy`: how far `x` moves per scanline.
    pub fn inc(&self) -> Fraction {
        Fraction {
            num: self.dx,
            den: self.dy,
        }
    }
}

/// An edge in the active edge list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ActiveEdge {
    /// Crossing with the current sample row `y + 0.5`, as `x_num / (2 dy)`.
    pub x_num: i64,
    /// `dx` of the edge (the increment is `dx / dy`, i.e. `2 dx` on the numerator).
    pub dx: i64,
    /// `dy` of the edge.
    pub dy: i64,
    /// Scanline at which the edge leaves the list.
    pub y_out: i64,
}

impl ActiveEdge {
    /// Enters at its first sample row `y_in + 0.5`: the vertex `x` plus half an
    /// increment, i.e. `(2 x dy + dx) / (2 dy)`.
    fn entering(e: &EdgeRow) -> Self {
        ActiveEdge {
            x_num: 2 * e.x * e.dy + e.dx,
            dx: e.dx,
            dy: e.dy,
            y_out: e.y_out,
        }
    }

    /// The exact crossing `x`.
    pub fn x(&self) -> Fraction {
        Fraction {
            num: self.x_num,
            den: 2 * self.dy,
        }
    }

    /// The inverse slope `dx / dy`.
    pub fn inc(&self) -> Fraction {
        Fraction {
            num: self.dx,
            den: self.dy,
        }
    }

    /// The edge's `x` at the integer scanline `y` itself, the textbook's convention: half
    /// an increment before the crossing with the sample row `y + 0.5` ([`Self::x`]),
    /// `(x_num - dx) / (2 dy)`. An edge enters the list at its lower vertex's own `x`.
    pub fn x_at_scanline(&self) -> Fraction {
        Fraction {
            num: self.x_num - self.dx,
            den: 2 * self.dy,
        }
    }

    /// Moves to the next scanline: `x += dx / dy`, which on the numerator over `2 dy` is
    /// an integer addition of `2 dx`.
    fn advance(&mut self) {
        self.x_num += 2 * self.dx;
    }
}

/// A run of filled pixels on one row: pixels `x_start..x_end` (end excluded).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// Row.
    pub y: i64,
    /// First filled pixel.
    pub x_start: i64,
    /// One past the last filled pixel.
    pub x_end: i64,
}

/// The state after one scanline's update, as printed by the trace.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanlineStep {
    /// The scanline (pixel row; samples at `y + 0.5`).
    pub y: i64,
    /// The active edge list after remove/advance/add, sorted by `x` then increment.
    pub active: Vec<ActiveEdge>,
    /// Non-empty spans filled on this row, left to right.
    pub spans: Vec<Span>,
}

/// Everything the scanline algorithm did, for `polygon_fill --trace`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanlineTrace {
    /// The edge table, sorted by `y_in`, then `x`, then increment.
    pub edge_table: Vec<EdgeRow>,
    /// One entry per scanline from the lowest `y_in` to the highest `y_out - 1`.
    pub scanlines: Vec<ScanlineStep>,
}

/// Builds the edge table: every non-horizontal edge from its lower vertex, sorted by
/// `y_in`, then `x`, then increment. Horizontal edges are left out: no sample row ever
/// lies on one, so they never produce a crossing.
pub fn edge_table(poly: &[Pixel]) -> Vec<EdgeRow> {
    let n = poly.len();
    let mut rows = Vec::new();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if a.1 == b.1 {
            continue;
        }
        let (lo, hi) = if a.1 < b.1 { (a, b) } else { (b, a) };
        rows.push(EdgeRow {
            y_in: i64::from(lo.1),
            x: i64::from(lo.0),
            dx: i64::from(hi.0) - i64::from(lo.0),
            dy: i64::from(hi.1) - i64::from(lo.1),
            y_out: i64::from(hi.1),
        });
    }
    rows.sort_by(|a, b| {
        (a.y_in, a.x)
            .cmp(&(b.y_in, b.x))
            .then(a.inc().cmp(&b.inc()))
    });
    rows
}

/// `ceil(a / b)` for `b > 0`, correct for negative `a` (Rust's `/` truncates).
fn ceil_div(a: i64, b: i64) -> i64 {
    -((-a).div_euclid(b))
}

/// The first pixel whose centre is at or right of `x`: the smallest `px` with
/// `px + 0.5 >= x`, i.e. `ceil(x - 0.5)`. With `x = n / d`: `ceil((2n - d) / 2d)`.
fn first_centre_at_or_after(x: Fraction) -> i64 {
    ceil_div(2 * x.num - x.den, 2 * x.den)
}

/// Runs the scanline algorithm and records every step (see the module docs).
pub fn scanline_fill_trace(poly: &[Pixel]) -> ScanlineTrace {
    let et = edge_table(poly);
    let mut scanlines = Vec::new();
    let (Some(first), Some(y_end)) = (et.first(), et.iter().map(|e| e.y_out).max()) else {
        return ScanlineTrace {
            edge_table: et,
            scanlines,
        };
    };
    let mut ael: Vec<ActiveEdge> = Vec::new();
    let mut next = 0; // next edge-table row to add (rows are sorted by y_in)
    for y in first.y_in..y_end {
        // 1. Remove: these edges' last sample row was y - 1 + 0.5.
        ael.retain(|e| e.y_out != y);
        // 2. Advance the survivors to sample row y + 0.5.
        for e in &mut ael {
            e.advance();
        }
        // 3. Add the edges that start here, half an increment above their vertex.
        while next < et.len() && et[next].y_in == y {
            ael.push(ActiveEdge::entering(&et[next]));
            next += 1;
        }
        // 4. Keep sorted by x (then increment). Edges of a simple polygon never cross
        //    between rows, so only the new edges are out of place; the stable sort is
        //    linear on such nearly sorted input.
        ael.sort_by(|a, b| a.x().cmp(&b.x()).then(a.inc().cmp(&b.inc())));
        // 5. Fill between pairs: centres with x_left <= px + 0.5 < x_right.
        let spans = ael
            .chunks_exact(2)
            .map(|pair| Span {
                y,
                x_start: first_centre_at_or_after(pair[0].x()),
                x_end: first_centre_at_or_after(pair[1].x()),
            })
            .filter(|s| s.x_start < s.x_end)
            .collect();
        scanlines.push(ScanlineStep {
            y,
            active: ael.clone(),
            spans,
        });
    }
    ScanlineTrace {
        edge_table: et,
        scanlines,
    }
}

/// The spans the scanline algorithm fills, row by row, left to right.
pub fn scanline_fill(poly: &[Pixel]) -> Vec<Span> {
    scanline_fill_trace(poly)
        .scanlines
        .into_iter()
        .flat_map(|s| s.spans)
        .collect()
}

/// The pixels the scanline algorithm fills, row by row, left to right.
pub fn scanline_pixels(poly: &[Pixel]) -> Vec<Pixel> {
    spans_to_pixels(&scanline_fill(poly))
}

/// Expands spans into pixels.
pub fn spans_to_pixels(spans: &[Span]) -> Vec<Pixel> {
    spans
        .iter()
        .flat_map(|s| (s.x_start..s.x_end).map(move |x| (x as i32, s.y as i32)))
        .collect()
}

/// The per-pixel edge-crossing test: is the centre of pixel `(x, y)` inside `poly`?
///
/// Casts a ray from the centre towards `+x` and counts the edges crossing sample row
/// `y + 0.5` strictly to the right of the centre; odd means inside. "Strictly right"
/// is what makes a centre on a left boundary inside and one on a right boundary
/// outside, the same half-open rule as the scanline fill. Exact integer arithmetic.
pub fn crossing_test(poly: &[Pixel], x: i32, y: i32) -> bool {
    let n = poly.len();
    let (x, y) = (i64::from(x), i64::from(y));
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (lo, hi) = if a.1 < b.1 { (a, b) } else { (b, a) };
        let (xl, yl, yh) = (i64::from(lo.0), i64::from(lo.1), i64::from(hi.1));
        // Horizontal edges fail this test too (yl == yh).
        if !(yl <= y && y < yh) {
            continue;
        }
        let (dx, dy) = (i64::from(hi.0) - xl, yh - yl);
        // Crossing x = num / (2 dy) with num = 2 xl dy + dx (2 (y - yl) + 1).
        let num = 2 * xl * dy + dx * (2 * (y - yl) + 1);
        // num / (2 dy) > x + 1/2  <=>  2 num > (2x + 1)(2 dy)
        if i128::from(num) * 2 > i128::from(2 * x + 1) * i128::from(2 * dy) {
            inside = !inside;
        }
    }
    inside
}

/// Fills by running [`crossing_test`] on every pixel of the bounding box: the slow,
/// obviously correct reference. Row by row, left to right.
pub fn crossing_fill(poly: &[Pixel]) -> Vec<Pixel> {
    let Some((x0, y0, x1, y1)) = bounds(poly) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for y in y0..y1 {
        for x in x0..x1 {
            if crossing_test(poly, x, y) {
                out.push((x, y));
            }
        }
    }
    out
}

/// `(min x, min y, max x, max y)` of the vertices, or `None` for an empty polygon.
fn bounds(poly: &[Pixel]) -> Option<(i32, i32, i32, i32)> {
    let x0 = poly.iter().map(|p| p.0).min()?;
    let y0 = poly.iter().map(|p| p.1).min()?;
    let x1 = poly.iter().map(|p| p.0).max()?;
    let y1 = poly.iter().map(|p| p.1).max()?;
    Some((x0, y0, x1, y1))
}

/// Which `x` the trace prints for an active edge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceX {
    /// The textbook's: `x` at the integer scanline `y` (an edge enters at its lower
    /// vertex's `x` and moves by `inc` per scanline), [`ActiveEdge::x_at_scanline`].
    #[default]
    Scanline,
    /// The hardware's: the crossing with the pixel centres' row `y + 0.5`, which the fill
    /// uses, [`ActiveEdge::x`]; half an increment further than [`TraceX::Scanline`].
    Centres,
}

/// Formats a trace exactly as `polygon_fill --trace` prints it (every line ends `\n`):
///
/// ```text
/// y_in x inc y_out        edge table header
/// 0 0 0.5 4               one row per edge
/// y=0                     one block per scanline, lowest first
/// x inc y_out             active edge list after the update
/// 0 0.5 4                 one row per active edge
/// span x=0..4             non-empty spans: pixels 0..=3 on this row
/// ```
///
/// The active edges' `x` is taken `at` the scanline (the textbook's loop, the default)
/// or at the pixel centres' row. Numbers that are not integers print with at most 3
/// decimals, trailing zeros trimmed ([`crate::format_decimal`]); `span x=A..B` is
/// half-open like a Rust range.
pub fn format_trace(trace: &ScanlineTrace, at: TraceX) -> String {
    let mut s = String::from("y_in x inc y_out\n");
    for e in &trace.edge_table {
        s.push_str(&format!(
            "{} {} {} {}\n",
            e.y_in,
            e.x,
            format_decimal(e.inc().to_f64()),
            e.y_out
        ));
    }
    for step in &trace.scanlines {
        s.push_str(&format!("y={}\nx inc y_out\n", step.y));
        for e in &step.active {
            let x = match at {
                TraceX::Scanline => e.x_at_scanline(),
                TraceX::Centres => e.x(),
            };
            s.push_str(&format!(
                "{} {} {}\n",
                format_decimal(x.to_f64()),
                format_decimal(e.inc().to_f64()),
                e.y_out
            ));
        }
        for sp in &step.spans {
            s.push_str(&format!("span x={}..{}\n", sp.x_start, sp.x_end));
        }
    }
    s
}

/// Parses `"x0,y0 x1,y1 ..."` (whitespace-separated integer pairs) into a polygon of at
/// least three vertices with coordinates within `±MAX_COORD`.
pub fn parse_polygon(text: &str) -> Result<Vec<Pixel>, String> {
    let mut poly = Vec::new();
    for pair in text.split_whitespace() {
        let (xs, ys) = pair
            .split_once(',')
            .ok_or_else(|| format!("vertex '{pair}' is not of the form x,y"))?;
        let parse = |s: &str| -> Result<i32, String> {
            let v: i32 = s
                .trim()
                .parse()
                .map_err(|_| format!("'{s}' in vertex '{pair}' is not an integer"))?;
            if v.abs() > MAX_COORD {
                return Err(format!("coordinate {v} is outside ±{MAX_COORD}"));
            }
            Ok(v)
        };
        poly.push((parse(xs)?, parse(ys)?));
    }
    if poly.len() < 3 {
        return Err(format!(
            "a polygon needs at least 3 vertices, got {}",
            poly.len()
        ));
    }
    Ok(poly)
}

/// Parses one `"x,y"` point (used by the `lines` sample for `--from` and `--to`).
pub fn parse_point(text: &str) -> Result<Pixel, String> {
    let (xs, ys) = text
        .split_once(',')
        .ok_or_else(|| format!("point '{text}' is not of the form x,y"))?;
    let parse = |s: &str| -> Result<i32, String> {
        let v: i32 = s
            .trim()
            .parse()
            .map_err(|_| format!("'{s}' in point '{text}' is not an integer"))?;
        if v.abs() > MAX_COORD {
            return Err(format!("coordinate {v} is outside ±{MAX_COORD}"));
        }
        Ok(v)
    };
    Ok((parse(xs)?, parse(ys)?))
}

/// `(columns, rows)` of the grid [`render_zoomed`] draws: the vertices' bounding box
/// plus one pixel of margin on every side.
pub fn grid_dims(poly: &[Pixel]) -> (u32, u32) {
    let (x0, y0, x1, y1) = bounds(poly).unwrap_or((0, 0, 0, 0));
    ((x1 - x0 + 2) as u32, (y1 - y0 + 2) as u32)
}

/// Draws a zoomed picture of the fill: each pixel a `zoom` x `zoom` square, filled pixels
/// green, a dot at every pixel centre (the sample points), and the polygon outline in
/// red. Grid column 0 is `min x - 1`, row 0 is `min y - 1`.
pub fn render_zoomed(poly: &[Pixel], pixels: &[Pixel], zoom: u32) -> RgbaImage {
    let (x0, y0, _, _) = bounds(poly).unwrap_or((0, 0, 0, 0));
    let (minx, miny) = (x0 - 1, y0 - 1);
    let (cols, rows) = grid_dims(poly);
    let set: std::collections::HashSet<Pixel> = pixels.iter().copied().collect();
    let mut img = zoomed_grid(cols, rows, zoom, [120, 200, 120, 255], |c, r| {
        set.contains(&(c + minx, r + miny))
    });
    let z = i64::from(zoom.max(1));
    if z >= 6 {
        for r in 0..i64::from(rows) {
            for c in 0..i64::from(cols) {
                // Sample points: a dot at each pixel centre, bigger when zoomed further.
                let d = (z / 12).max(2);
                img.fill_rect(
                    c * z + z / 2 - d / 2,
                    r * z + z / 2 - d / 2,
                    d,
                    d,
                    [60, 60, 60, 255],
                );
            }
        }
    }
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let g = |p: Pixel| (f64::from(p.0 - minx), f64::from(p.1 - miny));
        overlay_segment(&mut img, zoom, g(a), g(b), [220, 30, 30]);
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;
    use proptest::prelude::*;

    #[test]
    fn hand_trace_triangle() {
        // Triangle (0,0) (4,0) (2,4). The bottom edge is horizontal: left out.
        // Left edge  (0,0)-(2,4): inc 2/4 = 0.5; enters row 0.5 at 0 + 0.25 = 0.25.
        // Right edge (4,0)-(2,4): inc -0.5;      enters at 4 - 0.25 = 3.75.
        // Row y: centres px + 0.5 in [x_left, x_right):
        //   y=0 [0.25, 3.75) -> px 0..4     y=1 [0.75, 3.25) -> px 1..3
        //   y=2 [1.25, 2.75) -> px 1..3     y=3 [1.75, 2.25) -> no centre (2.5 > 2.25)
        // 8 pixels, the triangle's area.
        let poly = parse_polygon("0,0 4,0 2,4").unwrap();
        let expected = "\
y_in x inc y_out
0 0 0.5 4
0 4 -0.5 4
y=0
x inc y_out
0.25 0.5 4
3.75 -0.5 4
span x=0..4
y=1
x inc y_out
0.75 0.5 4
3.25 -0.5 4
span x=1..3
y=2
x inc y_out
1.25 0.5 4
2.75 -0.5 4
span x=1..3
y=3
x inc y_out
1.75 0.5 4
2.25 -0.5 4
";
        assert_eq!(
            format_trace(&scanline_fill_trace(&poly), TraceX::Centres),
            expected
        );
        // The textbook's x at the scanline itself: half an increment earlier, so the
        // edges enter at their vertices' x (0 and 4) and, at y = 1, stand at 0.5 and 3.5.
        let textbook = expected
            .replace("0.25 0.5 4\n3.75", "0 0.5 4\n4")
            .replace("0.75 0.5 4\n3.25", "0.5 0.5 4\n3.5")
            .replace("1.25 0.5 4\n2.75", "1 0.5 4\n3")
            .replace("1.75 0.5 4\n2.25", "1.5 0.5 4\n2.5");
        assert!(textbook.contains("y=1\nx inc y_out\n0.5 0.5 4\n3.5 -0.5 4\n"));
        assert_eq!(
            format_trace(&scanline_fill_trace(&poly), TraceX::Scanline),
            textbook
        );
        assert_eq!(scanline_pixels(&poly).len(), 8);
        assert_eq!(scanline_pixels(&poly), crossing_fill(&poly));
    }

    #[test]
    fn hand_trace_concave_notch() {
        // A square with a V notch cut from the top: (0,0) (2,2) (4,0) (4,4) (0,4).
        // Edges (lower vertex first):
        //   (0,0)-(2,2) inc 1,  (4,0)-(2,2) inc -1,  (4,0)-(4,4) inc 0,  (0,0)-(0,4) inc 0
        //   (0,4)-(4,4) is horizontal: left out.
        // Sorted by y_in, x, inc: x=0 inc 0, x=0 inc 1, x=4 inc -1, x=4 inc 0.
        // Row 0 (samples y = 0.5): crossings 0, 0.5, 3.5, 4: four active edges. The
        //   notch edges pass through centres: 0.5 is a right boundary of [0, 0.5), so
        //   pixel 0 is out (empty span, not printed); 3.5 is a left boundary of
        //   [3.5, 4), so pixel 3 is in.
        // Row 1: 0, 1.5, 2.5, 4 -> px 0..1 (0.5 < 1.5; 1.5 is not < 1.5) and 2..4.
        // Row 2: the notch edges leave (y_out 2): 0, 4 -> px 0..4. Row 3 likewise.
        let poly = parse_polygon("0,0 2,2 4,0 4,4 0,4").unwrap();
        let expected = "\
y_in x inc y_out
0 0 0 4
0 0 1 2
0 4 -1 2
0 4 0 4
y=0
x inc y_out
0 0 4
0.5 1 2
3.5 -1 2
4 0 4
span x=3..4
y=1
x inc y_out
0 0 4
1.5 1 2
2.5 -1 2
4 0 4
span x=0..1
span x=2..4
y=2
x inc y_out
0 0 4
4 0 4
span x=0..4
y=3
x inc y_out
0 0 4
4 0 4
span x=0..4
";
        assert_eq!(
            format_trace(&scanline_fill_trace(&poly), TraceX::Centres),
            expected
        );
        assert_eq!(scanline_pixels(&poly), crossing_fill(&poly));
        // Area is 16 - 4 (notch) = 12; 12 pixels filled.
        assert_eq!(scanline_pixels(&poly).len(), 12);
    }

    #[test]
    fn textbook_trace_of_a_concave_polygon_with_a_vertex_between_two_edges() {
        // (0,0) (4,0) (3,2) (4,4) (0,4): a square with a notch on the right. At (3,2) the
        // edge from (4,0) ends (y_out 2) and the edge to (4,4) begins (y_in 2).
        // Edges (lower vertex first): (0,0)-(0,4) inc 0; (4,0)-(3,2) inc -0.5;
        // (3,2)-(4,4) inc 0.5; the two horizontal edges are left out.
        // Textbook x at scanline y: y=0: 0, 4; y=1: 0, 3.5; y=2: the first notch edge
        // leaves and the second enters at its vertex, 3; y=3: 0, 3.5.
        // Fill (centres at y + 0.5, x + half an increment): y=0 [0, 3.75) -> 0..4;
        // y=1 [0, 3.25) -> 0..3; y=2 [0, 3.25) -> 0..3; y=3 [0, 3.75) -> 0..4.
        // 14 pixels: 16 minus the notch's area of 2.
        let poly = parse_polygon("0,0 4,0 3,2 4,4 0,4").unwrap();
        let expected = "\
y_in x inc y_out
0 0 0 4
0 4 -0.5 2
2 3 0.5 4
y=0
x inc y_out
0 0 4
4 -0.5 2
span x=0..4
y=1
x inc y_out
0 0 4
3.5 -0.5 2
span x=0..3
y=2
x inc y_out
0 0 4
3 0.5 4
span x=0..3
y=3
x inc y_out
0 0 4
3.5 0.5 4
span x=0..4
";
        assert_eq!(
            format_trace(&scanline_fill_trace(&poly), TraceX::Scanline),
            expected
        );
        let centres = format_trace(&scanline_fill_trace(&poly), TraceX::Centres);
        assert!(
            centres.contains("y=2\nx inc y_out\n0 0 4\n3.25 0.5 4\n"),
            "{centres}"
        );
        assert_eq!(scanline_pixels(&poly), crossing_fill(&poly));
        assert_eq!(scanline_pixels(&poly).len(), 14);
    }

    #[test]
    fn centre_on_edge_left_in_right_out() {
        // A parallelogram whose slanted edges pass through pixel centres. Row 0 samples
        // at y = 0.5: the left edge (0,0)-(1,1) crosses
        // at x = 0.5 (the centre of pixel 0: on a left edge, inside); right edge
        // (2,0)-(3,1) crosses at 2.5 (centre of pixel 2: on a right edge, outside).
        let poly = parse_polygon("0,0 2,0 3,1 1,1").unwrap();
        assert!(crossing_test(&poly, 0, 0));
        assert!(crossing_test(&poly, 1, 0));
        assert!(!crossing_test(&poly, 2, 0));
        assert_eq!(scanline_pixels(&poly), vec![(0, 0), (1, 0)]);
    }

    #[test]
    fn picture_size() {
        let poly = parse_polygon("0,0 4,0 2,4").unwrap();
        assert_eq!(grid_dims(&poly), (6, 6));
        let img = render_zoomed(&poly, &scanline_pixels(&poly), 10);
        assert_eq!((img.width, img.height), (61, 61));
    }

    #[test]
    fn shared_diagonal_through_centres_is_filled_once() {
        // The diagonal x + y = 6 passes through the centres of pixels with x + y = 5.
        let a = parse_polygon("0,0 6,0 0,6").unwrap();
        let b = parse_polygon("6,0 6,6 0,6").unwrap();
        let (pa, pb) = (scanline_pixels(&a), scanline_pixels(&b));
        assert_eq!(pa.len() + pb.len(), 36);
        let mut all: Vec<Pixel> = pa.iter().chain(&pb).copied().collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 36);
        // The centres on the diagonal belong to b, for which the diagonal is a left edge.
        assert!(pb.contains(&(0, 5)) && pb.contains(&(5, 0)) && !pa.contains(&(2, 3)));
    }

    #[test]
    fn orientation_does_not_matter() {
        let cw = parse_polygon("0,0 7,2 5,9 1,6").unwrap();
        let ccw: Vec<Pixel> = cw.iter().rev().copied().collect();
        assert_eq!(scanline_pixels(&cw), scanline_pixels(&ccw));
    }

    #[test]
    fn parse_errors() {
        assert!(parse_polygon("0,0 1,1").is_err());
        assert!(parse_polygon("0,0 1;1 2,2").is_err());
        assert!(parse_polygon("0,0 1,x 2,2").is_err());
        assert!(parse_polygon("0,0 1,1 2,9999999").is_err());
        assert_eq!(parse_point(" 3,-4"), Ok((3, -4)));
        assert!(parse_point("3").is_err());
    }

    #[test]
    fn ceil_div_negative() {
        assert_eq!(ceil_div(-1, 4), 0);
        assert_eq!(ceil_div(-4, 4), -1);
        assert_eq!(ceil_div(-5, 4), -1);
        assert_eq!(ceil_div(5, 4), 2);
        assert_eq!(ceil_div(4, 4), 1);
    }

    /// A star-shaped polygon: one vertex per angular sector, random angle within the
    /// sector and random radius, rounded to integers. Usually concave.
    fn star(cx: i32, cy: i32, params: &[(f64, f64)]) -> Vec<Pixel> {
        let n = params.len() as f64;
        params
            .iter()
            .enumerate()
            .map(|(i, &(u, r))| {
                let a = (i as f64 + u) / n * std::f64::consts::TAU;
                (
                    cx + (r * a.cos()).round() as i32,
                    cy + (r * a.sin()).round() as i32,
                )
            })
            .collect()
    }

    /// Jittered grid of `g x g` cells of size 10 over [0, 10g]^2, each cell split into
    /// two triangles (alternating diagonals). Boundary vertices only slide along the
    /// boundary so the union stays the square; every vertex moves by at most ±2 in x and
    /// y, less than half the smallest altitude (7.07), so no triangle folds over.
    fn jittered_triangles(g: i32, seed: u64) -> Vec<Vec<Pixel>> {
        let s = 10;
        let mut rng = Pcg32::new(seed);
        let mut pts = vec![vec![(0, 0); (g + 1) as usize]; (g + 1) as usize];
        for j in 0..=g {
            for i in 0..=g {
                let mut p = (i * s, j * s);
                if i > 0 && i < g {
                    p.0 += (rng.next_u32() % 5) as i32 - 2;
                }
                if j > 0 && j < g {
                    p.1 += (rng.next_u32() % 5) as i32 - 2;
                }
                pts[j as usize][i as usize] = p;
            }
        }
        let mut tris = Vec::new();
        for j in 0..g as usize {
            for i in 0..g as usize {
                let (a, b, c, d) = (pts[j][i], pts[j][i + 1], pts[j + 1][i + 1], pts[j + 1][i]);
                if (i + j) % 2 == 0 {
                    tris.push(vec![a, b, c]);
                    tris.push(vec![a, c, d]);
                } else {
                    tris.push(vec![a, b, d]);
                    tris.push(vec![b, c, d]);
                }
            }
        }
        tris
    }

    /// Every turn has the same sign (zero turns, from collinear or repeated vertices,
    /// allowed).
    fn is_convex(p: &[Pixel]) -> bool {
        let n = p.len();
        let turns: Vec<i64> = (0..n)
            .map(|i| {
                let (a, b, c) = (p[i], p[(i + 1) % n], p[(i + 2) % n]);
                i64::from(b.0 - a.0) * i64::from(c.1 - b.1)
                    - i64::from(b.1 - a.1) * i64::from(c.0 - b.0)
            })
            .collect();
        turns.iter().all(|&t| t >= 0) || turns.iter().all(|&t| t <= 0)
    }

    fn signed_area2(p: &[Pixel]) -> i64 {
        let n = p.len();
        (0..n)
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % n]);
                i64::from(a.0) * i64::from(b.1) - i64::from(b.0) * i64::from(a.1)
            })
            .sum()
    }

    proptest! {
        // A fixed seed: a failure on one run reproduces on every run (proptest also records
        // the failing case under proptest-regressions/, which is committed).
        #![proptest_config(ProptestConfig {
            cases: 400,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x706f6c79),
            ..ProptestConfig::default()
        })]

        #[test]
        fn scanline_equals_crossing_test(
            cx in -20i32..20, cy in -20i32..20,
            params in proptest::collection::vec((0.05f64..0.95, 1.0f64..25.0), 3..14),
        ) {
            let poly = star(cx, cy, &params);
            let scan = scanline_pixels(&poly);
            let cross = crossing_fill(&poly);
            prop_assert!(crate::diff_pixels(&scan, &cross).is_empty(), "{:?}", poly);
            // Same order too (both row by row, left to right), and no pixel twice.
            prop_assert_eq!(&scan, &cross);
        }

        #[test]
        fn convex_polygons_have_two_active_edges(
            cx in -10i32..10, cy in -10i32..10, r in 3.0f64..30.0,
            us in proptest::collection::vec(0.05f64..0.95, 3..10),
        ) {
            // Points on one circle, in angular order: convex before rounding; rounding to
            // integers can dent it, so only convex results are kept.
            let params: Vec<(f64, f64)> = us.iter().map(|&u| (u, r)).collect();
            let poly = star(cx, cy, &params);
            prop_assume!(is_convex(&poly));
            for step in scanline_fill_trace(&poly).scanlines {
                prop_assert!(step.active.len() <= 2, "{:?}", poly);
            }
        }

        #[test]
        fn jittered_triangulated_grid_tiles_exactly(seed in 0u64..u64::MAX) {
            let g = 6;
            let tris = jittered_triangles(g, seed);
            let size = (10 * g) as usize;
            let mut count = vec![0u32; size * size];
            for t in &tris {
                prop_assert!(signed_area2(t) > 0, "fold-over {:?}", t);
                for (x, y) in scanline_pixels(t) {
                    prop_assert!(x >= 0 && y >= 0 && (x as usize) < size && (y as usize) < size);
                    count[y as usize * size + x as usize] += 1;
                }
            }
            // Every pixel of the square exactly once: no gaps, no double fills.
            prop_assert!(count.iter().all(|&c| c == 1),
                "counts not all 1: {} zero, {} >1",
                count.iter().filter(|&&c| c == 0).count(),
                count.iter().filter(|&&c| c > 1).count());
        }
    }
}
