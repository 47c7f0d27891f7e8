//! Fixed-point triangle setup exactly as llvmpipe does it (`lp_setup_tri.c`).
//!
//! Positions are snapped to 8 sub-pixel bits, the doubled area is computed in 64-bit
//! integers and each edge becomes an integer half-plane with lavapipe's top-left bias.
//! Everything here is integer arithmetic, so it reproduces lavapipe bit for bit.

/// Number of sub-pixel bits (`FIXED_ORDER` in llvmpipe, `subPixelPrecisionBits`).
pub const FIXED_ORDER: u32 = 8;
/// One pixel in fixed-point units.
pub const FIXED_ONE: i32 = 1 << FIXED_ORDER;

/// The 4x standard sample locations in 1/256 pixel, in sample-index order.
///
/// These are the Vulkan standard locations (0.375,0.125), (0.875,0.375), (0.125,0.625),
/// (0.625,0.875), scaled by 256.
pub const SAMPLE_POSITIONS_4X: [(i32, i32); 4] = [(96, 32), (224, 96), (32, 160), (160, 224)];

/// The rasterisation rules the reference follows, as parameters.
///
/// [`RasterRules::LAVAPIPE`] (the default) is lavapipe's, bit for bit. Other values model
/// another driver's rules well enough to test a hypothesis: the driver report re-runs the
/// reference with a device's *measured* sub-pixel bits and sample offset, and counts the
/// differing pixels that remain. They are a model, not an emulation: with anything but
/// the default the reference no longer promises to match any driver exactly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RasterRules {
    /// Sub-pixel bits vertex positions are snapped to, 1..=8 (`subPixelPrecisionBits`).
    /// Fewer than 8 rounds to the coarser grid in one step, half to even, and keeps
    /// 1/256 pixel units for everything after the snap.
    pub subpixel_bits: u32,
    /// Added to every sample position (the pixel centre at 1x), in 1/256 pixel, each
    /// component in `0..32`: the offset a driver with coarser snapping may use to keep
    /// samples off its grid.
    pub sample_offset: (i32, i32),
}

impl RasterRules {
    /// lavapipe's rules: 8 sub-pixel bits, the standard sample positions.
    pub const LAVAPIPE: RasterRules = RasterRules {
        subpixel_bits: FIXED_ORDER,
        sample_offset: (0, 0),
    };

    /// Whether the values are in range (see the fields).
    pub fn is_valid(&self) -> bool {
        let off = |v: i32| (0..32).contains(&v);
        (1..=FIXED_ORDER).contains(&self.subpixel_bits)
            && off(self.sample_offset.0)
            && off(self.sample_offset.1)
    }
}

impl Default for RasterRules {
    fn default() -> Self {
        RasterRules::LAVAPIPE
    }
}

/// [`snap`] under `rules`: the same with 8 sub-pixel bits, else rounded once, half to
/// even, to a multiple of `2^(8 - bits)`.
#[inline]
pub fn snap_with(v: f32, multisample: bool, rules: &RasterRules) -> Option<i32> {
    if rules.subpixel_bits >= FIXED_ORDER {
        return snap(v, multisample);
    }
    let shifted = if multisample { v } else { v - 0.5 };
    let coarse = (shifted * (1u32 << rules.subpixel_bits) as f32).round_ties_even();
    let step = 1i64 << (FIXED_ORDER - rules.subpixel_bits);
    if coarse.is_finite() && coarse.abs() * (step as f32) < (1u32 << 30) as f32 {
        Some((coarse as i64 * step) as i32)
    } else {
        None
    }
}

/// Snaps one window coordinate to fixed point.
///
/// Single-sample: `round_half_even((v - 0.5) * 256)`; under MSAA the -0.5 is omitted.
/// The subtraction and multiplication are separate f32 operations, as in llvmpipe's SSE
/// path (`_mm_sub_ps`, `_mm_mul_ps`, `_mm_cvtps_epi32` which rounds half to even).
/// Returns `None` for non-finite or out-of-range input instead of wrapping.
#[inline]
pub fn snap(v: f32, multisample: bool) -> Option<i32> {
    let shifted = if multisample { v } else { v - 0.5 };
    let scaled = (shifted * FIXED_ONE as f32).round_ties_even();
    // cvtps2dq would return 0x80000000 here; we reject instead so callers drop the triangle.
    if scaled.is_finite() && scaled.abs() < (1u32 << 30) as f32 {
        Some(scaled as i32)
    } else {
        None
    }
}

/// One edge half-plane: a sample at fixed-point `(x, y)` is inside when
/// `c - dcdx * x + dcdy * y >= 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    /// Constant term, already including the top-left bias.
    pub c: i64,
    /// `y_i - y_(i+1)` in fixed point.
    pub dcdx: i64,
    /// `x_i - x_(i+1)` in fixed point.
    pub dcdy: i64,
}

impl Edge {
    /// Builds the edge from vertex `a` to vertex `b` (fixed point), applying lavapipe's
    /// tie-break: `c` is incremented when `dcdx < 0`, or `dcdx == 0 && dcdy > 0`
    /// (the top-left rule in y-down framebuffer coordinates).
    #[inline]
    pub fn new(a: (i32, i32), b: (i32, i32)) -> Edge {
        let dcdx = a.1 as i64 - b.1 as i64;
        let dcdy = a.0 as i64 - b.0 as i64;
        let mut c = dcdx * a.0 as i64 - dcdy * a.1 as i64;
        if dcdx < 0 || (dcdx == 0 && dcdy > 0) {
            c += 1;
        }
        Edge { c, dcdx, dcdy }
    }

    /// Evaluates the edge function at fixed-point position `(x, y)`.
    #[inline]
    pub fn eval(&self, x: i64, y: i64) -> i64 {
        self.c - self.dcdx * x + self.dcdy * y
    }

    /// Whether fixed-point position `(x, y)` is inside this half-plane.
    #[inline]
    pub fn inside(&self, x: i64, y: i64) -> bool {
        self.eval(x, y) >= 1
    }
}

/// A triangle snapped to fixed point, in counter-clockwise order (positive area).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FixedTriangle {
    /// Fixed-point vertex positions, reordered so the area is positive.
    pub v: [(i32, i32); 3],
    /// The three edges v0->v1, v1->v2, v2->v0.
    pub edges: [Edge; 3],
    /// Whether the input order was counter-clockwise (positive area, Vulkan's CCW in a
    /// y-down framebuffer). When false, v1 and v2 were swapped as llvmpipe does for
    /// flat-shade-first (`rotate_fixed_position_12`).
    pub ccw: bool,
}

/// Doubled signed area in fixed point: `dx01 * dy20 - dx20 * dy01` (64-bit).
///
/// Positive means counter-clockwise in Vulkan's y-down framebuffer.
#[inline]
pub fn fixed_area(v: &[(i32, i32); 3]) -> i64 {
    let dx01 = v[0].0 as i64 - v[1].0 as i64;
    let dy01 = v[0].1 as i64 - v[1].1 as i64;
    let dx20 = v[2].0 as i64 - v[0].0 as i64;
    let dy20 = v[2].1 as i64 - v[0].1 as i64;
    dx01 * dy20 - dx20 * dy01
}

/// Sets up the edges of a snapped triangle; `None` when the area is zero (dropped).
pub fn setup_fixed(v: [(i32, i32); 3]) -> Option<FixedTriangle> {
    let area = fixed_area(&v);
    if area == 0 {
        return None;
    }
    let ccw = area > 0;
    let v = if ccw { v } else { [v[0], v[2], v[1]] };
    Some(FixedTriangle {
        v,
        edges: [
            Edge::new(v[0], v[1]),
            Edge::new(v[1], v[2]),
            Edge::new(v[2], v[0]),
        ],
        ccw,
    })
}

impl FixedTriangle {
    /// Whether the fixed-point sample position `(x, y)` is covered.
    #[inline]
    pub fn covers(&self, x: i64, y: i64) -> bool {
        self.edges.iter().all(|e| e.inside(x, y))
    }

    /// Whether sample `sample` of pixel `(px, py)` is covered (ignoring scissor).
    ///
    /// Single-sample targets test the pixel centre, which is fixed-point `(px*256, py*256)`
    /// because the vertices were snapped with the -0.5 offset.
    pub fn covers_sample(&self, px: i32, py: i32, sample: usize, multisample: bool) -> bool {
        let (sx, sy) = if multisample {
            SAMPLE_POSITIONS_4X[sample & 3]
        } else {
            (0, 0)
        };
        self.covers(
            px as i64 * FIXED_ONE as i64 + sx as i64,
            py as i64 * FIXED_ONE as i64 + sy as i64,
        )
    }

    /// llvmpipe's pixel bounding box: x0/y0 inclusive `min >> 8`, x1/y1 inclusive
    /// `(max - 1) >> 8` (bottom-edge rule off).
    pub fn bbox(&self) -> [i32; 4] {
        let xs = [self.v[0].0, self.v[1].0, self.v[2].0];
        let ys = [self.v[0].1, self.v[1].1, self.v[2].1];
        let (minx, maxx) = (
            *xs.iter().min().unwrap_or(&0),
            *xs.iter().max().unwrap_or(&0),
        );
        let (miny, maxy) = (
            *ys.iter().min().unwrap_or(&0),
            *ys.iter().max().unwrap_or(&0),
        );
        [
            minx >> FIXED_ORDER,
            miny >> FIXED_ORDER,
            (maxx - 1) >> FIXED_ORDER,
            (maxy - 1) >> FIXED_ORDER,
        ]
    }
}

/// Range of integer `p` for which `a - d * p >= 1`, intersected with `[lo, hi]`.
///
/// This is how a row of samples is scanned: `a` is the edge value at pixel 0 of the row
/// (including the sample offset) and `d = dcdx * 256` the step per pixel. Exact integer
/// maths, so it equals testing every pixel. Returns an empty range as `lo > hi`.
#[inline]
pub fn edge_span(a: i64, d: i64, lo: i64, hi: i64) -> (i64, i64) {
    let n = a - 1;
    if d > 0 {
        (lo, hi.min(n.div_euclid(d)))
    } else if d < 0 {
        (lo.max(-(n.div_euclid(-d))), hi)
    } else if n >= 0 {
        (lo, hi)
    } else {
        (hi + 1, hi)
    }
}
