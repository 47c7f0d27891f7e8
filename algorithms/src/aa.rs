//! Antialiasing on one test pattern: exact area coverage (prefiltering, the ground truth)
//! against point-sampling methods (postfiltering): regular N x N supersampling with a
//! box filter, a weighted 3 x 3 filter, stochastic jittered sampling and adaptive
//! sampling. Each method returns a coverage image and how many samples it took, so the
//! error and the cost can be measured side by side.
//!
//! Coverage is a number in `[0, 1]` per pixel: the fraction of the pixel square covered
//! by the shapes (1 = fully covered). The scene is a list of *disjoint* polygons with
//! real coordinates, so the exact coverage is the sum of each polygon's area inside the
//! pixel square.

use crate::rng::Pcg32;
use crate::RgbaImage;
use std::time::{Duration, Instant};

/// A point with real coordinates, in pixel units (pixel `(x, y)` is `[x, x+1] x [y, y+1]`).
pub type Point = (f64, f64);

/// A polygon as its vertices in order (either orientation).
pub type Polygon = Vec<Point>;

/// A set of disjoint polygons drawn in an image of `width` x `height` pixels.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// The shapes; they must not overlap (so coverages add up).
    pub polygons: Vec<Polygon>,
    /// Bounding box of each polygon, `(min x, min y, max x, max y)`, for quick rejects.
    bounds: Vec<(f64, f64, f64, f64)>,
}

impl Scene {
    /// A scene from disjoint polygons.
    pub fn new(width: u32, height: u32, polygons: Vec<Polygon>) -> Self {
        let bounds = polygons
            .iter()
            .map(|p| {
                p.iter().fold(
                    (
                        f64::INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::NEG_INFINITY,
                    ),
                    |b, &(x, y)| (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y)),
                )
            })
            .collect();
        Scene {
            width,
            height,
            polygons,
            bounds,
        }
    }

    /// One point sample: is `(x, y)` inside any polygon? (Even-odd crossing test.)
    pub fn inside(&self, x: f64, y: f64) -> bool {
        self.polygons.iter().zip(&self.bounds).any(|(poly, b)| {
            x >= b.0 && x <= b.2 && y >= b.1 && y <= b.3 && point_in_polygon(poly, x, y)
        })
    }

    /// One point sample as a value: 1.0 inside, 0.0 outside.
    fn sample(&self, x: f64, y: f64) -> f64 {
        if self.inside(x, y) {
            1.0
        } else {
            0.0
        }
    }
}

/// Even-odd point-in-polygon test for real coordinates.
pub fn point_in_polygon(poly: &[Point], x: f64, y: f64) -> bool {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        // Half-open in y so a vertex exactly on the ray is counted once.
        if (a.1 > y) != (b.1 > y) {
            let xc = a.0 + (y - a.1) * (b.0 - a.0) / (b.1 - a.1);
            if x < xc {
                inside = !inside;
            }
        }
    }
    inside
}

/// The shared test pattern: on the left a star of 12 thin triangles (spokes) meeting at
/// a centre, where the spokes get arbitrarily thin; on the right a 4 x 3 grid of cells,
/// each holding one thin line (a 0.7 pixel wide rectangle) at a different angle, 0 to
/// 165 degrees in steps of 15. The shapes only touch at the star's centre, so their
/// coverages add up exactly.
pub fn test_pattern(width: u32, height: u32) -> Scene {
    let (w, h) = (f64::from(width), f64::from(height));
    let side = h.min(w / 2.0);
    let mut polys = Vec::new();
    // Star: spoke k spans angles [k * 30deg, k * 30deg + 10deg].
    let (cx, cy, r) = (side / 2.0, h / 2.0, side * 0.46);
    for k in 0..12 {
        let a0 = f64::from(k) * std::f64::consts::TAU / 12.0 + 0.05;
        let a1 = a0 + std::f64::consts::TAU / 36.0;
        polys.push(vec![
            (cx, cy),
            (cx + r * a0.cos(), cy + r * a0.sin()),
            (cx + r * a1.cos(), cy + r * a1.sin()),
        ]);
    }
    // Thin lines in cells.
    let (x0, cw, ch) = (side, (w - side) / 4.0, h / 3.0);
    let len = 0.8 * cw.min(ch) - 1.0;
    let half_t = 0.35;
    for row in 0..3 {
        for col in 0..4 {
            let k = f64::from(row * 4 + col);
            let ang = (k * 15.0 + 2.0).to_radians();
            let (mx, my) = (
                x0 + (f64::from(col) + 0.5) * cw,
                (f64::from(row) + 0.5) * ch,
            );
            let (ux, uy) = (ang.cos() * len / 2.0, ang.sin() * len / 2.0);
            polys.push(thick_line(
                (mx - ux, my - uy),
                (mx + ux, my + uy),
                2.0 * half_t,
            ));
        }
    }
    Scene::new(width, height, polys)
}

/// The rectangle of width `width` centred on the segment `a`-`b` (no end caps): a thin
/// line as a polygon, so its exact coverage is computable. Also the shape a driver's
/// "rectangular" or "smooth" line should approximate.
pub fn thick_line(a: Point, b: Point, width: f64) -> Polygon {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len = (dx * dx + dy * dy).sqrt().max(f64::MIN_POSITIVE);
    // Unit normal times half the width.
    let (nx, ny) = (-dy / len * width / 2.0, dx / len * width / 2.0);
    vec![
        (a.0 - nx, a.1 - ny),
        (b.0 - nx, b.1 - ny),
        (b.0 + nx, b.1 + ny),
        (a.0 + nx, a.1 + ny),
    ]
}

/// A single long, nearly horizontal edge: everything below the line
/// `y = y0 + slope * x` is covered. Regular sampling turns such an edge into a periodic
/// staircase error, which is what [`jitter_structure`] measures.
pub fn near_horizontal_edge(width: u32, height: u32, y0: f64, slope: f64) -> Scene {
    let (w, h) = (f64::from(width), f64::from(height));
    let poly = vec![
        (-1.0, y0 - slope),
        (w + 1.0, y0 + slope * (w + 1.0)),
        (w + 1.0, h + 1.0),
        (-1.0, h + 1.0),
    ];
    Scene::new(width, height, vec![poly])
}

/// Per-pixel coverage values, row by row, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverageImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` coverages in `[0, 1]`.
    pub data: Vec<f64>,
}

impl CoverageImage {
    /// An all-zero image.
    pub fn new(width: u32, height: u32) -> Self {
        CoverageImage {
            width,
            height,
            data: vec![0.0; width as usize * height as usize],
        }
    }

    /// Coverage read from one channel (0 = R .. 3 = A) of an RGBA8 image, as
    /// `byte / 255`: how a driver's resolved MSAA or smooth-line image, read back, is
    /// compared with [`exact_coverage`] through [`error_stats`]. (Use a UNORM target, or
    /// undo the sRGB encoding first.) Missing bytes read as 0.
    pub fn from_rgba_channel(width: u32, height: u32, rgba: &[u8], channel: usize) -> Self {
        let n = width as usize * height as usize;
        let data = (0..n)
            .map(|i| f64::from(rgba.get(i * 4 + channel.min(3)).copied().unwrap_or(0)) / 255.0)
            .collect();
        CoverageImage {
            width,
            height,
            data,
        }
    }

    /// Coverage of pixel `(x, y)`.
    pub fn get(&self, x: u32, y: u32) -> f64 {
        self.data[y as usize * self.width as usize + x as usize]
    }

    fn set(&mut self, x: u32, y: u32, v: f64) {
        let w = self.width as usize;
        self.data[y as usize * w + x as usize] = v;
    }
}

/// A method's output: the image and the total number of point samples it evaluated.
#[derive(Debug, Clone)]
pub struct AaResult {
    /// The coverage estimate.
    pub image: CoverageImage,
    /// Point samples taken (inside/outside tests), over the whole image.
    pub samples: u64,
}

impl AaResult {
    /// Average samples per pixel.
    pub fn samples_per_pixel(&self) -> f64 {
        self.samples as f64 / (f64::from(self.image.width) * f64::from(self.image.height))
    }
}

/// Clips a polygon to the axis-aligned square of pixel `(x, y)` (Sutherland-Hodgman:
/// clip against each of the four edges in turn, keeping the inside part).
pub fn clip_to_pixel(poly: &[Point], x: f64, y: f64) -> Polygon {
    // Each clip plane: keep points where `coord(p) * sign >= limit * sign`.
    let planes: [(usize, f64, f64); 4] = [
        (0, x, 1.0),
        (0, x + 1.0, -1.0),
        (1, y, 1.0),
        (1, y + 1.0, -1.0),
    ];
    let mut out: Polygon = poly.to_vec();
    for (axis, limit, sign) in planes {
        if out.is_empty() {
            break;
        }
        let coord = |p: Point| if axis == 0 { p.0 } else { p.1 };
        let inside = |p: Point| (coord(p) - limit) * sign >= 0.0;
        let input = std::mem::take(&mut out);
        for i in 0..input.len() {
            let (cur, prev) = (input[i], input[(i + input.len() - 1) % input.len()]);
            // Where the edge prev->cur crosses the plane.
            let cross = || {
                let t = (limit - coord(prev)) / (coord(cur) - coord(prev));
                (prev.0 + t * (cur.0 - prev.0), prev.1 + t * (cur.1 - prev.1))
            };
            match (inside(prev), inside(cur)) {
                (true, true) => out.push(cur),
                (true, false) => out.push(cross()),
                (false, true) => {
                    out.push(cross());
                    out.push(cur);
                }
                (false, false) => {}
            }
        }
    }
    out
}

/// Area of a polygon by the shoelace formula (absolute value, so either orientation).
pub fn shoelace_area(poly: &[Point]) -> f64 {
    let n = poly.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum();
    twice.abs() / 2.0
}

/// Ground truth: the exact covered fraction of every pixel, by clipping each polygon to
/// each pixel square of its bounding box and adding the areas.
pub fn exact_coverage(scene: &Scene) -> CoverageImage {
    let mut img = CoverageImage::new(scene.width, scene.height);
    for (poly, b) in scene.polygons.iter().zip(&scene.bounds) {
        let x0 = b.0.floor().max(0.0) as u32;
        let y0 = b.1.floor().max(0.0) as u32;
        let x1 = (b.2.ceil().max(0.0) as u32).min(scene.width);
        let y1 = (b.3.ceil().max(0.0) as u32).min(scene.height);
        for y in y0..y1 {
            for x in x0..x1 {
                let a = shoelace_area(&clip_to_pixel(poly, f64::from(x), f64::from(y)));
                let v = img.get(x, y) + a;
                img.set(x, y, v);
            }
        }
    }
    // Guard against rounding noise pushing a full pixel to 1.0000000001.
    for v in &mut img.data {
        *v = v.clamp(0.0, 1.0);
    }
    img
}

/// Regular supersampling: an `n` x `n` grid of samples at the centres of the `n` x `n`
/// sub-squares of each pixel, averaged with equal weights (a box filter). `n = 1` is
/// plain one-sample-per-pixel rasterisation.
pub fn supersample(scene: &Scene, n: u32) -> AaResult {
    let n = n.max(1);
    let mut img = CoverageImage::new(scene.width, scene.height);
    let step = 1.0 / f64::from(n);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let mut hits = 0u32;
            for j in 0..n {
                for i in 0..n {
                    let sx = f64::from(x) + (f64::from(i) + 0.5) * step;
                    let sy = f64::from(y) + (f64::from(j) + 0.5) * step;
                    hits += u32::from(scene.inside(sx, sy));
                }
            }
            img.set(x, y, f64::from(hits) / f64::from(n * n));
        }
    }
    let samples = u64::from(scene.width) * u64::from(scene.height) * u64::from(n * n);
    AaResult {
        image: img,
        samples,
    }
}

/// The standard sample positions of 4x multisampling in Vulkan (the
/// `standardSampleLocations` table), within the pixel square: a rotated grid, so no two
/// samples share a row or a column.
pub const VULKAN_STANDARD_4X: [Point; 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.125, 0.625),
    (0.625, 0.875),
];

/// Point sampling at the same `positions` (offsets inside the pixel square, each in
/// `[0, 1)`) in every pixel, box-averaged: the resolve of multisample antialiasing. With
/// [`VULKAN_STANDARD_4X`] this is what a 4x MSAA resolve of pure coverage should give,
/// so a driver's result can be compared against it.
pub fn sample_pattern(scene: &Scene, positions: &[Point]) -> AaResult {
    let mut img = CoverageImage::new(scene.width, scene.height);
    let count = positions.len().max(1) as f64;
    for y in 0..scene.height {
        for x in 0..scene.width {
            let hits = positions
                .iter()
                .filter(|&&(ox, oy)| scene.inside(f64::from(x) + ox, f64::from(y) + oy))
                .count();
            img.set(x, y, hits as f64 / count);
        }
    }
    let samples = u64::from(scene.width) * u64::from(scene.height) * positions.len() as u64;
    AaResult {
        image: img,
        samples,
    }
}

/// The weighted 3 x 3 filter: 1/2 on the centre, 1/16 on each of the 8 neighbours
/// (sum 1/2 + 8/16 = 1).
pub const WEIGHTED_KERNEL: [[f64; 3]; 3] = [
    [1.0 / 16.0, 1.0 / 16.0, 1.0 / 16.0],
    [1.0 / 16.0, 1.0 / 2.0, 1.0 / 16.0],
    [1.0 / 16.0, 1.0 / 16.0, 1.0 / 16.0],
];

/// Weighted postfiltering: the pixel is supersampled on a regular 3 x 3 grid (9 samples,
/// the middle one at the pixel centre) and the samples are combined with
/// [`WEIGHTED_KERNEL`] instead of equal weights, so the pixel centre counts most. The
/// kernel is applied to the *supersampled* image, one 3 x 3 block per output pixel.
pub fn weighted_3x3(scene: &Scene) -> AaResult {
    let mut img = CoverageImage::new(scene.width, scene.height);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let mut v = 0.0;
            for (j, row) in WEIGHTED_KERNEL.iter().enumerate() {
                for (i, &wgt) in row.iter().enumerate() {
                    let sx = f64::from(x) + (i as f64 + 0.5) / 3.0;
                    let sy = f64::from(y) + (j as f64 + 0.5) / 3.0;
                    v += wgt * scene.sample(sx, sy);
                }
            }
            img.set(x, y, v);
        }
    }
    let samples = u64::from(scene.width) * u64::from(scene.height) * 9;
    AaResult {
        image: img,
        samples,
    }
}

/// Stochastic (jittered) sampling: the pixel is split into `n` x `n` strata as in
/// [`supersample`], but each sample is placed at a uniformly random point of its stratum
/// (seeded [`Pcg32`], pixels visited row by row). Same cost as regular `n` x `n`; the
/// regular pattern's aliasing becomes noise.
pub fn jittered(scene: &Scene, n: u32, seed: u64) -> AaResult {
    let n = n.max(1);
    let mut rng = Pcg32::new(seed);
    let mut img = CoverageImage::new(scene.width, scene.height);
    let step = 1.0 / f64::from(n);
    for y in 0..scene.height {
        for x in 0..scene.width {
            let mut hits = 0u32;
            for j in 0..n {
                for i in 0..n {
                    let sx = f64::from(x) + (f64::from(i) + rng.next_f64()) * step;
                    let sy = f64::from(y) + (f64::from(j) + rng.next_f64()) * step;
                    hits += u32::from(scene.inside(sx, sy));
                }
            }
            img.set(x, y, f64::from(hits) / f64::from(n * n));
        }
    }
    let samples = u64::from(scene.width) * u64::from(scene.height) * u64::from(n * n);
    AaResult {
        image: img,
        samples,
    }
}

/// Adaptive sampling (quadtree subdivision, samples at cell corners).
///
/// Each pixel starts as a 2 x 2 block of cells of side 1/2 (so a 3 x 3 lattice of corner
/// samples, shared with the neighbouring pixels). A cell whose four corner samples differ
/// by more than `threshold` is split into four, which adds at most five new samples (its
/// centre and edge midpoints); this repeats down to cells of side `1 / 2^max_level`.
/// A cell's value is the mean of its corners, a pixel's the mean of its cells weighted
/// by area. Samples are cached on the finest lattice, so each point is counted once.
///
/// Coverage samples are 0 or 1, so any `threshold` in `[0, 1)` means "split when the
/// corners disagree". `max_level = 3` refines edges to the resolution of 8 x 8
/// supersampling while flat regions cost about 4 samples per pixel. Weakness: a feature
/// that falls between the first-level corners (narrower than half a pixel) is missed.
pub fn adaptive(scene: &Scene, max_level: u32, threshold: f64) -> AaResult {
    let max_level = max_level.clamp(1, 10);
    let lat = 1i64 << max_level; // lattice points per pixel side
    let (lw, lh) = (
        i64::from(scene.width) * lat + 1,
        i64::from(scene.height) * lat + 1,
    );
    // 0 = not sampled yet, 1 = outside, 2 = inside: one byte per lattice point keeps
    // even a 1024 x 1024 image at level 3 under 70 MB.
    let mut cache: Vec<u8> = vec![0; (lw * lh) as usize];
    let mut samples = 0u64;
    let mut img = CoverageImage::new(scene.width, scene.height);
    let scale = 1.0 / lat as f64;
    // Sample at lattice point (i, j), evaluating it only the first time.
    let mut at = |i: i64, j: i64, samples: &mut u64| -> f64 {
        let k = (j * lw + i) as usize;
        if cache[k] == 0 {
            *samples += 1;
            cache[k] = 1 + u8::from(scene.inside(i as f64 * scale, j as f64 * scale));
        }
        f64::from(cache[k] - 1)
    };
    for y in 0..scene.height {
        for x in 0..scene.width {
            let (px, py) = (i64::from(x) * lat, i64::from(y) * lat);
            let half = lat / 2;
            let mut total = 0.0;
            for (ci, cj) in [(0, 0), (half, 0), (0, half), (half, half)] {
                total += refine(&mut at, &mut samples, px + ci, py + cj, half, threshold) * 0.25;
            }
            img.set(x, y, total);
        }
    }
    AaResult {
        image: img,
        samples,
    }
}

/// Value of the square cell with lattice corner `(i, j)` and side `size` lattice steps:
/// mean of its corners if they agree (or it cannot be split), else the mean of its four
/// refined quarters.
fn refine(
    at: &mut impl FnMut(i64, i64, &mut u64) -> f64,
    samples: &mut u64,
    i: i64,
    j: i64,
    size: i64,
    threshold: f64,
) -> f64 {
    let c = [
        at(i, j, samples),
        at(i + size, j, samples),
        at(i, j + size, samples),
        at(i + size, j + size, samples),
    ];
    let (lo, hi) = c
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if hi - lo <= threshold || size == 1 {
        return (c[0] + c[1] + c[2] + c[3]) / 4.0;
    }
    let h = size / 2;
    (refine(at, samples, i, j, h, threshold)
        + refine(at, samples, i + h, j, h, threshold)
        + refine(at, samples, i, j + h, h, threshold)
        + refine(at, samples, i + h, j + h, h, threshold))
        / 4.0
}

/// Error of an estimate against the exact coverage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Root mean square of the per-pixel error.
    pub rms: f64,
    /// Largest absolute per-pixel error.
    pub max: f64,
}

/// RMS and maximum absolute error of `approx` against `exact` (same size).
pub fn error_stats(approx: &CoverageImage, exact: &CoverageImage) -> ErrorStats {
    assert_eq!(
        (approx.width, approx.height),
        (exact.width, exact.height),
        "images must have the same size"
    );
    let (mut sum2, mut max) = (0.0f64, 0.0f64);
    for (a, e) in approx.data.iter().zip(&exact.data) {
        let d = a - e;
        sum2 += d * d;
        max = max.max(d.abs());
    }
    ErrorStats {
        rms: (sum2 / approx.data.len().max(1) as f64).sqrt(),
        max,
    }
}

/// One antialiasing method with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AaMethod {
    /// Regular `n` x `n` supersampling, box filter ([`supersample`]).
    Supersample(u32),
    /// 3 x 3 supersampling with the 1/2, 1/16 kernel ([`weighted_3x3`]).
    Weighted3x3,
    /// The 4 standard Vulkan MSAA positions ([`sample_pattern`] with
    /// [`VULKAN_STANDARD_4X`]).
    Msaa4,
    /// Jittered `n` x `n` with a seed ([`jittered`]).
    Jittered {
        /// Strata per side.
        n: u32,
        /// RNG seed.
        seed: u64,
    },
    /// Adaptive corner sampling ([`adaptive`]).
    Adaptive {
        /// Finest cell is `1 / 2^max_level` of a pixel.
        max_level: u32,
        /// Split when corner samples differ by more than this.
        threshold: f64,
    },
}

impl AaMethod {
    /// A short name for tables.
    pub fn name(&self) -> String {
        match *self {
            AaMethod::Supersample(1) => "1 sample".to_string(),
            AaMethod::Supersample(n) => format!("box {n}x{n}"),
            AaMethod::Weighted3x3 => "weighted 3x3".to_string(),
            AaMethod::Msaa4 => "msaa 4x pattern".to_string(),
            AaMethod::Jittered { n, .. } => format!("jitter {n}x{n}"),
            AaMethod::Adaptive { max_level, .. } => {
                let n = 1u32 << max_level;
                format!("adaptive ..{n}x{n}")
            }
        }
    }

    /// Runs the method on `scene`.
    pub fn run(&self, scene: &Scene) -> AaResult {
        match *self {
            AaMethod::Supersample(n) => supersample(scene, n),
            AaMethod::Weighted3x3 => weighted_3x3(scene),
            AaMethod::Msaa4 => sample_pattern(scene, &VULKAN_STANDARD_4X),
            AaMethod::Jittered { n, seed } => jittered(scene, n, seed),
            AaMethod::Adaptive {
                max_level,
                threshold,
            } => adaptive(scene, max_level, threshold),
        }
    }
}

/// The methods the `antialiasing` sample compares, in table order.
pub fn standard_methods(seed: u64) -> Vec<AaMethod> {
    vec![
        AaMethod::Supersample(1),
        AaMethod::Supersample(2),
        AaMethod::Supersample(3),
        AaMethod::Supersample(4),
        AaMethod::Supersample(8),
        AaMethod::Msaa4,
        AaMethod::Weighted3x3,
        AaMethod::Jittered { n: 4, seed },
        AaMethod::Adaptive {
            max_level: 3,
            threshold: 0.0,
        },
    ]
}

/// One row of the comparison table.
#[derive(Debug, Clone)]
pub struct MethodReport {
    /// Method name ([`AaMethod::name`], or `exact (area)` for the ground truth).
    pub name: String,
    /// Average samples per pixel (`None` for the exact method, which takes none).
    pub samples_per_pixel: Option<f64>,
    /// Error against the exact coverage.
    pub error: ErrorStats,
    /// Wall-clock time to compute the image.
    pub time: Duration,
    /// The image.
    pub image: CoverageImage,
}

/// Computes the exact coverage, then every method in `methods`, timing each and
/// measuring its error. The first report is the exact one.
pub fn compare_methods(scene: &Scene, methods: &[AaMethod]) -> Vec<MethodReport> {
    let t = Instant::now();
    let exact = exact_coverage(scene);
    let mut reports = vec![MethodReport {
        name: "exact (area)".to_string(),
        samples_per_pixel: None,
        error: ErrorStats { rms: 0.0, max: 0.0 },
        time: t.elapsed(),
        image: exact.clone(),
    }];
    for m in methods {
        let t = Instant::now();
        let r = m.run(scene);
        let time = t.elapsed();
        reports.push(MethodReport {
            name: m.name(),
            samples_per_pixel: Some(r.samples_per_pixel()),
            error: error_stats(&r.image, &exact),
            time,
            image: r.image,
        });
    }
    reports
}

/// Formats the comparison table as the sample prints it: a header line
/// `method samples/px rms_error max_error time_ms`, then one row per method with
/// columns padded for reading (samples/px with 2 decimals or `-`, errors with 4
/// decimals, time in milliseconds with 2 decimals). The method column is 18 wide, or
/// as wide as the longest name (such as the samples' `lavapipe smooth lines`), so the
/// columns stay aligned.
pub fn format_table(reports: &[MethodReport]) -> String {
    let nw = reports
        .iter()
        .map(|r| r.name.chars().count())
        .max()
        .unwrap_or(0)
        .max(18);
    let mut s = format!(
        "{:<nw$} {:>10} {:>9} {:>9} {:>9}\n",
        "method", "samples/px", "rms_error", "max_error", "time_ms"
    );
    for r in reports {
        let spp = r
            .samples_per_pixel
            .map_or_else(|| "-".to_string(), |v| format!("{v:.2}"));
        s.push_str(&format!(
            "{:<nw$} {:>10} {:>9.4} {:>9.4} {:>9.2}\n",
            r.name,
            spp,
            r.error.rms,
            r.error.max,
            r.time.as_secs_f64() * 1000.0
        ));
    }
    s
}

/// The error of each column summed over the rows: for a single near-horizontal edge this
/// is the error in the covered height of that column, a 1-D signal along the edge.
pub fn column_error_profile(approx: &CoverageImage, exact: &CoverageImage) -> Vec<f64> {
    (0..approx.width)
        .map(|x| {
            (0..approx.height)
                .map(|y| approx.get(x, y) - exact.get(x, y))
                .sum()
        })
        .collect()
}

/// Power spectrum of a real signal by the plain DFT (O(n^2), fine for a few hundred
/// samples): `|X_k|^2` for `k = 1..=n/2` (the mean, `k = 0`, is left out).
pub fn power_spectrum(signal: &[f64]) -> Vec<f64> {
    let n = signal.len();
    (1..=n / 2)
        .map(|k| {
            let (mut re, mut im) = (0.0, 0.0);
            for (t, &v) in signal.iter().enumerate() {
                let a = std::f64::consts::TAU * (k * t) as f64 / n as f64;
                re += v * a.cos();
                im -= v * a.sin();
            }
            re * re + im * im
        })
        .collect()
}

/// How structured a signal is: the power of its strongest non-zero frequency divided by
/// the mean power over all non-zero frequencies. White noise gives a few (about
/// `ln(n/2)`); a periodic pattern gives tens or more.
pub fn structure_ratio(signal: &[f64]) -> f64 {
    let p = power_spectrum(signal);
    let mean = p.iter().sum::<f64>() / p.len().max(1) as f64;
    let peak = p.iter().copied().fold(0.0, f64::max);
    if mean > 0.0 {
        peak / mean
    } else {
        0.0
    }
}

/// Regular versus jittered sampling at the same cost, on a near-horizontal edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JitterStructure {
    /// Samples per pixel used by both (`n * n`).
    pub samples_per_pixel: u32,
    /// [`structure_ratio`] of the regular grid's column error profile.
    pub regular: f64,
    /// [`structure_ratio`] of the jittered grid's column error profile.
    pub jittered: f64,
    /// RMS per-pixel error of the regular grid.
    pub regular_rms: f64,
    /// RMS per-pixel error of the jittered grid.
    pub jittered_rms: f64,
}

/// Measures how jitter turns aliasing into noise: a 256 x 16 image with one edge of slope
/// 1/23 is sampled with a regular `n` x `n` grid and with a jittered one (`seed`); the
/// error along the edge (per column, [`column_error_profile`]) is a periodic staircase
/// for the regular grid (a high [`structure_ratio`]) and noise for the jittered one.
pub fn jitter_structure(n: u32, seed: u64) -> JitterStructure {
    let scene = near_horizontal_edge(256, 16, 2.3, 1.0 / 23.0);
    let exact = exact_coverage(&scene);
    let reg = supersample(&scene, n);
    let jit = jittered(&scene, n, seed);
    JitterStructure {
        samples_per_pixel: n * n,
        regular: structure_ratio(&column_error_profile(&reg.image, &exact)),
        jittered: structure_ratio(&column_error_profile(&jit.image, &exact)),
        regular_rms: error_stats(&reg.image, &exact).rms,
        jittered_rms: error_stats(&jit.image, &exact).rms,
    }
}

/// Picks `(zoom, columns)` for [`render_comparison`] so that `tiles` method tiles of a
/// `pattern_w` x `pattern_h` pattern fit in `max_w` x `max_h`: the largest zoom (up to 8)
/// for which some number of columns fits, preferring fewer rows. Falls back to zoom 1 in
/// one row when nothing fits (the picture is then larger than asked).
pub fn comparison_layout(
    pattern_w: u32,
    pattern_h: u32,
    tiles: u32,
    max_w: u32,
    max_h: u32,
) -> (u32, u32) {
    let tiles = tiles.max(1);
    for zoom in (1..=8).rev() {
        for columns in (1..=tiles).rev() {
            let (w, h) = comparison_size(pattern_w, pattern_h, tiles, zoom, columns);
            if w <= max_w && h <= max_h {
                return (zoom, columns);
            }
        }
    }
    (1, tiles)
}

/// Gap between tiles, in image pixels.
const TILE_GAP: u32 = 4;
/// Height of the label band above each cell: text at scale 2 plus 2 pixels around.
const LABEL_H: u32 = crate::image::FONT_HEIGHT * 2 + 4;

/// Size of the picture [`render_comparison`] draws.
pub fn comparison_size(
    pattern_w: u32,
    pattern_h: u32,
    tiles: u32,
    zoom: u32,
    columns: u32,
) -> (u32, u32) {
    let columns = columns.clamp(1, tiles.max(1));
    let rows = tiles.max(1).div_ceil(columns);
    let (tw, th) = (pattern_w * zoom.max(1), pattern_h * zoom.max(1));
    (
        columns * (tw + TILE_GAP) + TILE_GAP,
        rows * (LABEL_H + 2 * th + 2 * TILE_GAP) + TILE_GAP,
    )
}

/// Draws the comparison grid: one cell per report, in order, left to right then top to
/// bottom in `columns` columns. Each cell is the method's name, a coverage tile (black ink on white, `zoom`
/// times enlarged) above an error tile (estimate minus exact, amplified 4 times: red where
/// the estimate is too dark, blue where too light, white where exact). Tiles are separated
/// by 4 grey pixels. The first report is expected to be the exact one (its error tile is
/// white).
pub fn render_comparison(reports: &[MethodReport], zoom: u32, columns: u32) -> RgbaImage {
    let Some(first) = reports.first() else {
        return RgbaImage::new(1, 1, [255, 255, 255, 255]);
    };
    let z = zoom.max(1);
    let (pw, ph) = (first.image.width, first.image.height);
    let tiles = reports.len() as u32;
    let columns = columns.clamp(1, tiles);
    let (w, h) = comparison_size(pw, ph, tiles, z, columns);
    let mut img = RgbaImage::new(w, h, [128, 128, 128, 255]);
    let (tw, th) = (pw * z, ph * z);
    let exact = &first.image;
    for (k, r) in reports.iter().enumerate() {
        let (col, row) = (k as u32 % columns, k as u32 / columns);
        let ox = i64::from(TILE_GAP + col * (tw + TILE_GAP));
        let oy = i64::from(TILE_GAP + row * (LABEL_H + 2 * th + 2 * TILE_GAP));
        crate::image::draw_text(&mut img, ox, oy + 2, &r.name, 2, [255, 255, 255, 255]);
        let oy = oy + i64::from(LABEL_H);
        for y in 0..r.image.height {
            for x in 0..r.image.width {
                let v = r.image.get(x, y);
                let g = ((1.0 - v) * 255.0).round() as u8;
                let e = ((v - exact.get(x, y)) * 4.0).clamp(-1.0, 1.0);
                let fade = (255.0 * (1.0 - e.abs())).round() as u8;
                let err = if e >= 0.0 {
                    [255, fade, fade, 255]
                } else {
                    [fade, fade, 255, 255]
                };
                let (px, py) = (ox + i64::from(x * z), oy + i64::from(y * z));
                let zz = i64::from(z);
                img.fill_rect(px, py, zz, zz, [g, g, g, 255]);
                img.fill_rect(px, py + i64::from(th + TILE_GAP), zz, zz, err);
            }
        }
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn clipping_and_area() {
        let big = vec![(-5.0, -5.0), (5.0, -5.0), (5.0, 5.0), (-5.0, 5.0)];
        assert!(close(shoelace_area(&clip_to_pixel(&big, 0.0, 0.0)), 1.0));
        // Triangle cutting the pixel along its diagonal: half covered.
        let tri = vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)];
        assert!(close(shoelace_area(&clip_to_pixel(&tri, 0.0, 0.0)), 0.5));
        // Nowhere near: nothing.
        assert!(clip_to_pixel(&tri, 3.0, 3.0).is_empty());
        // A square over four pixels, a quarter in each.
        let sq = vec![(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)];
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            assert!(close(shoelace_area(&clip_to_pixel(&sq, x, y)), 0.25));
        }
        // Orientation does not matter.
        let rev: Vec<Point> = sq.iter().rev().copied().collect();
        assert!(close(shoelace_area(&rev), 1.0));
    }

    #[test]
    fn exact_coverage_sums_to_area() {
        let scene = test_pattern(96, 48);
        let exact = exact_coverage(&scene);
        let total: f64 = scene.polygons.iter().map(|p| shoelace_area(p)).sum();
        let covered: f64 = exact.data.iter().sum();
        assert!((total - covered).abs() < 1e-6, "{total} vs {covered}");
        assert!(exact.data.iter().all(|&v| (0.0..=1.0).contains(&v)));
    }

    #[test]
    fn error_decreases_with_n() {
        let scene = test_pattern(96, 48);
        let exact = exact_coverage(&scene);
        let rms: Vec<f64> = [1, 2, 3, 4, 8]
            .iter()
            .map(|&n| error_stats(&supersample(&scene, n).image, &exact).rms)
            .collect();
        for w in rms.windows(2) {
            assert!(w[1] < w[0], "{rms:?}");
        }
        let max8 = error_stats(&supersample(&scene, 8).image, &exact).max;
        let max1 = error_stats(&supersample(&scene, 1).image, &exact).max;
        assert!(max8 < max1);
    }

    #[test]
    fn adaptive_matches_4x4_with_fewer_samples() {
        let scene = test_pattern(96, 48);
        let exact = exact_coverage(&scene);
        let uni = supersample(&scene, 4);
        let ada = adaptive(&scene, 3, 0.0);
        let (eu, ea) = (
            error_stats(&uni.image, &exact),
            error_stats(&ada.image, &exact),
        );
        assert!(ea.rms <= eu.rms, "adaptive {ea:?} vs 4x4 {eu:?}");
        assert!(
            ada.samples_per_pixel() < 0.75 * uni.samples_per_pixel(),
            "{} spp",
            ada.samples_per_pixel()
        );
    }

    #[test]
    fn adaptive_flat_region_costs_about_four_samples() {
        let scene = Scene::new(10, 10, vec![]);
        let r = adaptive(&scene, 3, 0.0);
        // (2*10 + 1)^2 shared corner samples for 100 pixels.
        assert_eq!(r.samples, 21 * 21);
        assert!(r.image.data.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn weighted_kernel_sums_to_one_and_is_exact_on_flat() {
        let s: f64 = WEIGHTED_KERNEL.iter().flatten().sum();
        assert!(close(s, 1.0));
        let full = Scene::new(
            4,
            4,
            vec![vec![(-1.0, -1.0), (5.0, -1.0), (5.0, 5.0), (-1.0, 5.0)]],
        );
        let r = weighted_3x3(&full);
        assert!(r.image.data.iter().all(|&v| close(v, 1.0)));
        assert_eq!(r.samples, 16 * 9);
    }

    #[test]
    fn msaa_pattern_and_thick_line() {
        // A 1-wide horizontal band over y in [0.5, 1.5): covers half of pixel rows 0 and 1;
        // the rotated grid puts 2 of its 4 samples in each half.
        let band = thick_line((-1.0, 1.0), (9.0, 1.0), 1.0);
        assert!(close(shoelace_area(&band), 10.0));
        let scene = Scene::new(8, 2, vec![band]);
        let r = sample_pattern(&scene, &VULKAN_STANDARD_4X);
        assert_eq!(r.samples, 64);
        assert!(r.image.data.iter().all(|&v| close(v, 0.5)));
        assert!(exact_coverage(&scene).data.iter().all(|&v| close(v, 0.5)));
    }

    #[test]
    fn coverage_from_rgba() {
        let img = CoverageImage::from_rgba_channel(2, 1, &[255, 0, 0, 255, 51, 0, 0, 255], 0);
        assert_eq!(img.data, vec![1.0, 0.2]);
    }

    #[test]
    fn jittered_is_reproducible() {
        let scene = test_pattern(48, 24);
        assert_eq!(jittered(&scene, 4, 9).image, jittered(&scene, 4, 9).image);
        assert_ne!(jittered(&scene, 4, 9).image, jittered(&scene, 4, 10).image);
    }

    #[test]
    fn jitter_turns_structure_into_noise() {
        let m = jitter_structure(4, 1);
        assert!(
            m.regular > 3.0 * m.jittered,
            "regular {:.1} vs jittered {:.1}",
            m.regular,
            m.jittered
        );
    }

    #[test]
    fn structure_ratio_of_pure_tone_and_noise() {
        let tone: Vec<f64> = (0..128)
            .map(|t| (std::f64::consts::TAU * 8.0 * t as f64 / 128.0).sin())
            .collect();
        // All power in one of 64 bins: ratio 64.
        assert!((structure_ratio(&tone) - 64.0).abs() < 1e-6);
        let mut rng = Pcg32::new(3);
        let noise: Vec<f64> = (0..128).map(|_| rng.next_f64() - 0.5).collect();
        assert!(structure_ratio(&noise) < 12.0);
    }

    #[test]
    fn table_and_picture() {
        let scene = test_pattern(32, 16);
        let reports = compare_methods(&scene, &standard_methods(1));
        assert_eq!(reports.len(), 10);
        let t = format_table(&reports);
        assert!(t.starts_with("method "));
        assert_eq!(t.lines().count(), 11);
        // A longer name widens the first column for every row.
        let mut long = reports[..2].to_vec();
        long[1].name = "lavapipe smooth lines".to_string();
        let t = format_table(&long);
        let header_len = t.lines().next().unwrap().len();
        assert!(t.lines().all(|l| l.len() == header_len), "{t}");
        assert!(
            t.lines()
                .nth(2)
                .unwrap()
                .starts_with("lavapipe smooth lines "),
            "{t}"
        );
        let img = render_comparison(&reports[..9], 2, 9);
        assert_eq!(img.width, 9 * (64 + 4) + 4);
        assert_eq!(img.height, LABEL_H + 2 * (32 + 4) + 4);
        let img = render_comparison(&reports[..9], 1, 4);
        assert_eq!((img.width, img.height), comparison_size(32, 16, 9, 1, 4));
        assert_eq!(img.height, 3 * (LABEL_H + 2 * 16 + 8) + 4);
        // 128x64 pattern, 9 tiles, 1280x720: zoom 2 in 4 columns does not fit (3 rows of
        // 264 = 796 > 720), zoom 1 does.
        let (zoom, cols) = comparison_layout(128, 64, 9, 1280, 720);
        let (w, h) = comparison_size(128, 64, 9, zoom, cols);
        assert!(w <= 1280 && h <= 720, "{zoom} {cols}");
    }
}
