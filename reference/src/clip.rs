//! Vertex post-processing and clipping, reproducing Mesa's draw module
//! (`draw_llvm.c` clip mask and viewport, `draw_pipe_clip.c`: `do_clip_tri`, `interp`,
//! `emit_poly`).
//!
//! lavapipe has no guard band, so every triangle that leaves the view volume is really
//! clipped, and the f32 rounding of the clipper changes which samples get covered.
//! Each operation below is a separate f32 operation unless it says `mul_add`.
//!
//! Which `draw_pipe_clip.c`: Mesa 18.0 interpolated every new vertex from the outside end
//! and used the `DIFFERENT_SIGNS` macro and an `is_tri_null` fan filter; the 23.2-devel
//! and current trees interpolate from the end nearer the plane, test crossings by sign
//! alone and have no null filter. lavapipe 22.3.6 on this machine behaves like the newer
//! code in the two observable points (`plane_crossing` and `crosses` below); the
//! third is taken from the same source, as it cannot be told apart here.

use crate::Viewport;

/// A vertex as the vertex stage outputs it: clip-space position plus `N` varyings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipVertex<const N: usize> {
    /// Clip-space position (x, y, z, w).
    pub position: [f32; 4],
    /// Varyings, interpolated with perspective correction.
    pub varyings: [f32; N],
}

impl<const N: usize> ClipVertex<N> {
    /// Creates a vertex from its clip position and varyings.
    pub const fn new(position: [f32; 4], varyings: [f32; N]) -> Self {
        ClipVertex { position, varyings }
    }
}

/// A vertex after the viewport transform, as the clipper and triangle setup see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowVertex<const N: usize> {
    /// Clip-space position.
    pub clip: [f32; 4],
    /// Window position: x, y in pixels, z in depth range, and 1/w.
    pub window: [f32; 4],
    /// Varyings (not divided by w).
    pub varyings: [f32; N],
    /// Bit i set when the vertex is outside clip plane i (see [`CLIP_PLANES`]).
    pub clipmask: u8,
    /// True for vertices that came from the vertex stage, false for clipper output.
    pub original: bool,
}

/// Clip planes in Mesa's order: w-x, w+x, w-y, w+y, z (near, Vulkan's z >= 0), w-z (far).
pub const CLIP_PLANES: [[f32; 4]; 6] = [
    [-1.0, 0.0, 0.0, 1.0],
    [1.0, 0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0, 1.0],
    [0.0, 1.0, 0.0, 1.0],
    [0.0, 0.0, 1.0, 0.0],
    [0.0, 0.0, -1.0, 1.0],
];

/// Mask of the x/y planes (0-3).
pub const CLIP_XY_MASK: u8 = 0b1111;
/// Mask of the near and far planes (4, 5); disabled by depth clamp.
pub const CLIP_Z_MASK: u8 = 0b11_0000;

/// Viewport scale and translate as lavapipe computes them (`clip_halfz`).
#[inline]
pub fn viewport_scale_translate(vp: &Viewport) -> ([f32; 3], [f32; 3]) {
    let sx = vp.width * 0.5;
    let sy = vp.height * 0.5;
    (
        [sx, sy, vp.max_depth - vp.min_depth],
        [vp.x + sx, vp.y + sy, vp.min_depth],
    )
}

/// The vertex stage's clip mask, computed with comparisons like `draw_llvm`'s
/// `generate_clipmask` (x > w, x + w < 0, y > w, y + w < 0, z < 0, z > w).
#[inline]
pub fn clipmask(p: &[f32; 4]) -> u8 {
    let [x, y, z, w] = *p;
    (x > w) as u8
        | (((x + w) < 0.0) as u8) << 1
        | ((y > w) as u8) << 2
        | (((y + w) < 0.0) as u8) << 3
        | ((z < 0.0) as u8) << 4
        | ((z > w) as u8) << 5
}

/// Viewport transform of the vertex stage: `w' = 1/w`, `x = fma(x * w', scale, translate)`.
#[inline]
pub fn window_from_vs(p: &[f32; 4], scale: &[f32; 3], translate: &[f32; 3]) -> [f32; 4] {
    let oow = 1.0 / p[3];
    [
        (p[0] * oow).mul_add(scale[0], translate[0]),
        (p[1] * oow).mul_add(scale[1], translate[1]),
        (p[2] * oow).mul_add(scale[2], translate[2]),
        oow,
    ]
}

/// Viewport transform of the clipper for new vertices: `x * (1/w) * scale + translate`,
/// three separate f32 operations (no FMA).
#[inline]
pub fn window_from_clipper(p: &[f32; 4], scale: &[f32; 3], translate: &[f32; 3]) -> [f32; 4] {
    let oow = 1.0 / p[3];
    [
        p[0] * oow * scale[0] + translate[0],
        p[1] * oow * scale[1] + translate[1],
        p[2] * oow * scale[2] + translate[2],
        oow,
    ]
}

/// Runs the vertex-stage part of post-processing: clip mask and window position.
pub fn to_window<const N: usize>(
    v: &ClipVertex<N>,
    scale: &[f32; 3],
    translate: &[f32; 3],
) -> WindowVertex<N> {
    WindowVertex {
        clip: v.position,
        window: window_from_vs(&v.position, scale, translate),
        varyings: v.varyings,
        clipmask: clipmask(&v.position),
        original: true,
    }
}

/// Dot product of a position with a plane, summed left to right in f32 (Mesa's `dot4`).
#[inline]
pub fn plane_distance(p: &[f32; 4], plane: &[f32; 4]) -> f32 {
    p[0] * plane[0] + p[1] * plane[1] + p[2] * plane[2] + p[3] * plane[3]
}

/// Capacity of a clipped polygon: Mesa's `MAX_CLIPPED_VERTICES`,
/// `2 * (6 + PIPE_MAX_CLIP_PLANES) + 1` with 8 user planes (`draw_pipe_clip.c`). A convex
/// polygon needs at most 3 + 6 + 1 (wrap-around slot), but float rounding can make a
/// nearly degenerate polygon cross a plane more often, and Mesa discards the triangle only
/// past this limit.
pub const MAX_POLY: usize = 29;

/// A convex polygon produced by the clipper, stored inline (no allocation).
#[derive(Debug, Clone, Copy)]
pub struct ClippedPolygon<const N: usize> {
    verts: [WindowVertex<N>; MAX_POLY],
    len: usize,
}

impl<const N: usize> ClippedPolygon<N> {
    /// The polygon's vertices in order; empty when the triangle was clipped away.
    pub fn vertices(&self) -> &[WindowVertex<N>] {
        &self.verts[..self.len]
    }

    /// Fan triangles around vertex 0 as Mesa's `emit_poly` emits them with
    /// flat-shade-first (Vulkan's provoking vertex): `(0, i-1, i)` for `i = 2..n`.
    ///
    /// Every fan triangle is emitted, null (zero-area) ones included, as in the newer
    /// `emit_poly` (`draw_pipe_clip.c`, by reading): older Mesa's `is_tri_null` filter,
    /// which skipped all but a leading null triangle, is gone there. No agreement run
    /// can tell the two apart (a float-null triangle almost never has a non-zero snapped
    /// area); triangle setup drops the ones whose snapped area is zero.
    ///
    /// Writes up to `MAX_POLY - 2` index triples into `out` and returns how many.
    pub fn fan(&self, out: &mut [[usize; 3]; MAX_POLY]) -> usize {
        let mut count = 0;
        for i in 2..self.len {
            out[count] = [0, i - 1, i];
            count += 1;
        }
        count
    }
}

/// Mesa's `interp`: `dst = out + t * (in - out)` for the clip position and varyings,
/// then window coordinates without FMA.
#[inline]
fn interp<const N: usize>(
    t: f32,
    out: &WindowVertex<N>,
    inp: &WindowVertex<N>,
    scale: &[f32; 3],
    translate: &[f32; 3],
) -> WindowVertex<N> {
    let clip: [f32; 4] = std::array::from_fn(|k| out.clip[k] + t * (inp.clip[k] - out.clip[k]));
    let varyings: [f32; N] =
        std::array::from_fn(|k| out.varyings[k] + t * (inp.varyings[k] - out.varyings[k]));
    WindowVertex {
        clip,
        window: window_from_clipper(&clip, scale, translate),
        varyings,
        clipmask: 0,
        original: false,
    }
}

/// Whether the edge from a vertex at plane distance `dp_prev` to one at `dp` crosses
/// the plane, as Mesa 22.3's `do_clip_tri` decides it: by the sign tests `dp_prev >= 0`
/// and `dp < 0` alone.
///
/// A vertex exactly on the plane (`dp == 0`) counts as inside, so an edge from an inside
/// vertex that ends on the plane makes no new vertex. (Older Mesa used the
/// `DIFFERENT_SIGNS(dp, dp_prev)` macro, `x * y <= 0 && x - y != 0`, which made a
/// near-duplicate of such a vertex.) Confirmed on lavapipe 22.3.6 with 10,000 random
/// triangles with vertices exactly on clip planes (1x and 4x): the macro changed the fan
/// split and so the depth of 2,117 of 82,500 samples (1x) by up to 3e-6; this rule gives
/// bit-identical depth.
#[inline]
fn crosses(dp_prev: f32, dp: f32) -> bool {
    // Mesa writes `!(dp < 0.0f)`; the callers have rejected NaN, so this is the same.
    if dp_prev >= 0.0 {
        dp < 0.0
    } else {
        dp >= 0.0
    }
}

/// The new vertex where the edge `prev -> cur` crosses the plane, as Mesa 22.3's
/// `do_clip_tri` makes it (`draw_pipe_clip.c`).
///
/// Mesa interpolates from whichever end is nearer the plane (`interp(clip, dst, t, out,
/// in)` computes `out + t * (in - out)` with `out` the start), with
/// `denom = dp - dp_prev` and, like the source, `t` as a single f32 division:
/// - going out (`dp < 0`): if `-dp < dp_prev` (the outside `cur` is nearer) then
///   `t = dp / denom` from `cur`, else `t = -dp_prev / denom` from `prev`;
/// - coming in: if `-dp_prev < dp` (the outside `prev` is nearer) then
///   `t = -dp_prev / denom` from `prev`, else `t = dp / denom` from `cur`.
///
/// Ties therefore start from the inside vertex. Confirmed against lavapipe 22.3.6 (agreement
/// harness, 150x110, seeds 1-5 x 2,000 triangles, 1x and 4x): always starting from the
/// outside vertex (older Mesa, and the first version of this model) left 136 mismatched
/// pixels in the `clip` and `huge` families and depth differences up to ~1e-5; always
/// from the inside vertex left 23; this rule leaves none, and depth is bit-identical.
#[inline]
fn plane_crossing<const N: usize>(
    dp_prev: f32,
    dp: f32,
    prev: &WindowVertex<N>,
    cur: &WindowVertex<N>,
    scale: &[f32; 3],
    translate: &[f32; 3],
) -> WindowVertex<N> {
    let denom = dp - dp_prev;
    // Distances are finite here (the caller discards the triangle otherwise).
    let from_cur = if dp < 0.0 {
        -dp < dp_prev
    } else {
        -dp_prev >= dp
    };
    if from_cur {
        interp(dp / denom, cur, prev, scale, translate)
    } else {
        interp(-dp_prev / denom, prev, cur, scale, translate)
    }
}

/// Clips a triangle against the planes in `planes` (bits of [`CLIP_PLANES`]), lowest
/// index first, Sutherland-Hodgman style from the first vertex, like `do_clip_tri`.
///
/// The caller has already rejected triangles with all vertices outside one plane.
/// A non-finite plane distance discards the whole triangle, as Mesa does.
pub fn clip_triangle<const N: usize>(
    tri: [WindowVertex<N>; 3],
    planes: u8,
    viewport: &Viewport,
) -> ClippedPolygon<N> {
    let (scale, translate) = viewport_scale_translate(viewport);
    let mut a = ClippedPolygon {
        verts: [tri[0]; MAX_POLY],
        len: 3,
    };
    a.verts[1] = tri[1];
    a.verts[2] = tri[2];
    let mut b = a;
    let (mut inp, mut outp) = (&mut a, &mut b);
    let mut mask = planes & 0x3f;
    while mask != 0 && inp.len >= 3 {
        let plane_idx = mask.trailing_zeros() as usize;
        mask &= !(1 << plane_idx);
        let plane = &CLIP_PLANES[plane_idx];
        let n = inp.len;
        if n + 1 > MAX_POLY {
            inp.len = 0;
            break;
        }
        let mut prev = inp.verts[0];
        let mut dp_prev = plane_distance(&prev.clip, plane);
        if !dp_prev.is_finite() {
            inp.len = 0;
            break;
        }
        inp.verts[n] = inp.verts[0];
        let mut count = 0;
        let mut bad = false;
        for i in 1..=n {
            let cur = inp.verts[i];
            let dp = plane_distance(&cur.clip, plane);
            if !dp.is_finite() {
                bad = true;
                break;
            }
            if dp_prev >= 0.0 {
                if count >= MAX_POLY {
                    bad = true;
                    break;
                }
                outp.verts[count] = prev;
                count += 1;
            }
            if crosses(dp_prev, dp) {
                if count >= MAX_POLY {
                    bad = true;
                    break;
                }
                let v = plane_crossing(dp_prev, dp, &prev, &cur, &scale, &translate);
                outp.verts[count] = v;
                count += 1;
            }
            prev = cur;
            dp_prev = dp;
        }
        if bad {
            inp.len = 0;
            break;
        }
        outp.len = count;
        std::mem::swap(&mut inp, &mut outp);
    }
    if inp.len < 3 {
        inp.len = 0;
    }
    *inp
}
