//! The draw pipeline: vertex post-processing, clipping, triangle setup, binning into
//! 64x64 tiles and per-tile rasterisation in parallel with rayon.
//!
//! Coverage is exact integer arithmetic (see [`crate::fixed`]); each row of a triangle
//! is scanned by solving the three edge inequalities for the covered pixel span (per
//! sample under MSAA), which gives the same answer as testing every sample. The span
//! bounds are stepped from row to row with an integer DDA, so there is no division per
//! row, and depth/coverage for a span are computed in loops the compiler vectorises.
//! On x86-64 hosts with AVX2+FMA the tile rasteriser runs in a build with those
//! features (results are identical; set `REFERENCE_NO_FMA=1` to force the portable
//! build, e.g. to check that).
//!
//! MSAA scissor quirk (`lp_setup_add_scissor_planes`, by reading): under 4x, the left
//! and top scissor planes are offset by 127/256 pixel, so samples whose offset is > 127
//! (x: samples 1, 3; y: samples 2, 3) in the pixel column just left of (row just above)
//! the scissor pass. The plane is only added when the triangle's bounding box crosses
//! that edge, and llvmpipe only bins tiles inside the scissor, so the leak happens only
//! when the scissor edge is not on a 64-pixel tile boundary. We reproduce that.
//!
//! The "scissor" here is llvmpipe's draw region: target ∩ scissor ∩ the viewport rounded
//! to whole pixels ([`crate::Viewport::pixel_rect`], `lp_setup.c`: `vpwh`), so a
//! rounded viewport edge has the same MSAA leak as a scissor edge.

use rayon::prelude::*;

use crate::clip::{clip_triangle, to_window, viewport_scale_translate, WindowVertex, MAX_POLY};
use crate::clip::{ClipVertex, CLIP_XY_MASK, CLIP_Z_MASK};
use crate::color::{color_to_unorm8, BlendMode};
use crate::fixed::{setup_fixed, snap_with, Edge, SAMPLE_POSITIONS_4X};
use crate::interp::{Plane, PlaneSetup};
use crate::pipeline::{CullMode, FrontFace, Pipeline};
use crate::target::{DepthFormat, Samples, Target, Tile, TILE};
use crate::Error;

/// What a fragment shader sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragment<const N: usize> {
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// `gl_FragCoord`: pixel centre x, y, depth at the centre (biased, clamped) and the
    /// interpolated 1/w.
    pub frag_coord: [f32; 4],
    /// Perspective-corrected varyings at the pixel centre.
    pub varyings: [f32; N],
    /// Coarse screen-space derivatives of the varyings along x and y, as llvmpipe takes
    /// them for implicit texture LOD: per 2x2 quad, from its top-left pixel to its
    /// top-right (x) and bottom-left (y) neighbours, each evaluated like `varyings`
    /// (whether or not those pixels are covered). Zero unless the shader sets
    /// [`FragmentShader::USES_DERIVATIVES`].
    pub ddx: [f32; N],
    /// See [`Fragment::ddx`].
    pub ddy: [f32; N],
    /// Whether the triangle is front-facing.
    pub front_facing: bool,
    /// Index of the input triangle (`gl_PrimitiveID`); clipped pieces share it.
    pub primitive_id: u32,
    /// Samples covered and passing the depth test (bit per sample).
    pub coverage: u8,
}

/// A fragment shader: varyings in, colour out, `None` to discard.
///
/// Closures `Fn(&Fragment<N>) -> Option<[f32; 4]> + Sync` implement it.
pub trait FragmentShader<const N: usize>: Sync {
    /// False for depth-only passes: the shader is never called and colour is untouched.
    const WRITES_COLOR: bool = true;
    /// False when the shader ignores varyings, which skips their setup and interpolation.
    const USES_VARYINGS: bool = true;
    /// False when the shader ignores `frag_coord` (then its z and w are left at 0).
    const USES_FRAG_COORD: bool = true;
    /// True when the shader reads [`Fragment::ddx`] / [`Fragment::ddy`] (texture LOD).
    const USES_DERIVATIVES: bool = false;
    /// The varyings whose derivatives are computed (the others stay 0): texture
    /// coordinates, typically, so a shader with many varyings pays only for those.
    const DERIVATIVE_VARYINGS: std::ops::Range<usize> = 0..N;
    /// True when the result depends only on `primitive_id` and `front_facing` (not on
    /// the position, coverage, varyings or `frag_coord`). The shader is then called once
    /// per triangle and tile, and its colour stored to every covered sample directly.
    const PER_PRIMITIVE: bool = false;
    /// Shades one pixel (once per pixel, also under MSAA).
    fn shade(&self, frag: &Fragment<N>) -> Option<[f32; 4]>;
}

impl<const N: usize, F> FragmentShader<N> for F
where
    F: Fn(&Fragment<N>) -> Option<[f32; 4]> + Sync,
{
    #[inline(always)]
    fn shade(&self, frag: &Fragment<N>) -> Option<[f32; 4]> {
        self(frag)
    }
}

/// Depth-only fast path: no colour, no shader.
#[derive(Debug, Clone, Copy, Default)]
pub struct DepthOnly;

impl<const N: usize> FragmentShader<N> for DepthOnly {
    const WRITES_COLOR: bool = false;
    const USES_VARYINGS: bool = false;
    #[inline(always)]
    fn shade(&self, _: &Fragment<N>) -> Option<[f32; 4]> {
        None
    }
}

/// Flat-colour fast path: every fragment gets the same colour.
#[derive(Debug, Clone, Copy, Default)]
pub struct FlatColor(pub [f32; 4]);

impl<const N: usize> FragmentShader<N> for FlatColor {
    const USES_VARYINGS: bool = false;
    const USES_FRAG_COORD: bool = false;
    const PER_PRIMITIVE: bool = true;
    #[inline(always)]
    fn shade(&self, _: &Fragment<N>) -> Option<[f32; 4]> {
        Some(self.0)
    }
}

/// Writes the primitive id as a colour, for agreement checks: `id + 1` in the red,
/// green and blue bytes (little-endian), alpha 255; decode with [`IdColor::decode`].
/// Draw the same list on lavapipe with `gl_PrimitiveID` packed the same way (or a
/// per-triangle flat colour) and compare samples.
#[derive(Debug, Clone, Copy, Default)]
pub struct IdColor;

impl IdColor {
    /// The colour written for primitive `id` (ids above 2^24 - 2 wrap).
    pub fn encode(id: u32) -> [u8; 4] {
        let v = id.wrapping_add(1) & 0xff_ffff;
        [v as u8, (v >> 8) as u8, (v >> 16) as u8, 255]
    }

    /// The primitive id stored in a sample, or `None` for a sample never written
    /// (black, i.e. a cleared target).
    pub fn decode(c: [u8; 4]) -> Option<u32> {
        let v = c[0] as u32 | (c[1] as u32) << 8 | (c[2] as u32) << 16;
        v.checked_sub(1)
    }
}

impl<const N: usize> FragmentShader<N> for IdColor {
    const USES_VARYINGS: bool = false;
    const USES_FRAG_COORD: bool = false;
    const PER_PRIMITIVE: bool = true;
    #[inline(always)]
    fn shade(&self, f: &Fragment<N>) -> Option<[f32; 4]> {
        // Bytes b map to b / 255, which float_to_unorm8 turns back into b exactly.
        Some(IdColor::encode(f.primitive_id).map(|b| b as f32 / 255.0))
    }
}

/// Interpolated-colour fast path: the four varyings are the RGBA output.
#[derive(Debug, Clone, Copy, Default)]
pub struct InterpolatedColor;

impl FragmentShader<4> for InterpolatedColor {
    #[inline(always)]
    fn shade(&self, f: &Fragment<4>) -> Option<[f32; 4]> {
        Some(f.varyings)
    }
}

/// Counters returned by a draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DrawStats {
    /// Input triangles.
    pub triangles: usize,
    /// Input triangles that went through the clipper (needed clipping).
    pub clipped: usize,
    /// Triangles that reached the rasteriser (after clipping, culling, zero-area and
    /// scissor rejection).
    pub rasterized: usize,
}

/// Scissor ∩ target, plus the MSAA leak flags.
#[derive(Debug, Clone, Copy)]
struct Region {
    x0: i32,
    y0: i32,
    /// Inclusive.
    x1: i32,
    /// Inclusive.
    y1: i32,
    leak_x: bool,
    leak_y: bool,
}

/// A triangle ready for rasterisation.
#[derive(Debug, Clone, Copy)]
struct Tri<const N: usize> {
    edges: [Edge; 3],
    /// Pixel rectangle to scan (inclusive), already clipped to the scissor (+ leak).
    rect: [i32; 4],
    z: Plane,
    w: Plane,
    vary: [Plane; N],
    bias: f32,
    front: bool,
    prim: u32,
}

struct Ctx<'a> {
    p: &'a Pipeline,
    region: Region,
    planes: u8,
    ms: bool,
    front_ccw: bool,
    /// Mesa's draw cull stage runs (float determinant) when the draw went through the
    /// draw pipeline, i.e. some vertex needed clipping, and culling is on.
    draw_cull: bool,
    depth_format: DepthFormat,
    depth_lo: f32,
    depth_hi: f32,
}

/// Draws a triangle list.
///
/// `vertices` are vertex-stage outputs; `indices`, when given, select them three at a
/// time. Errors (out-of-range index, incomplete triangle, sample-count mismatch, bad
/// viewport) are reported before anything is drawn.
pub fn draw<const N: usize, S: FragmentShader<N>>(
    target: &mut Target,
    pipeline: &Pipeline,
    vertices: &[ClipVertex<N>],
    indices: Option<&[u32]>,
    shader: &S,
) -> Result<DrawStats, Error> {
    if pipeline.samples != target.samples() {
        return Err(Error::SampleCountMismatch {
            pipeline: pipeline.samples.count(),
            target: target.samples().count(),
        });
    }
    if !pipeline.viewport.is_valid() {
        return Err(Error::BadViewport);
    }
    if !pipeline.rules.is_valid() {
        return Err(Error::BadRules {
            subpixel_bits: pipeline.rules.subpixel_bits,
            sample_offset: pipeline.rules.sample_offset,
        });
    }
    let count = indices.map_or(vertices.len(), |i| i.len());
    if count % 3 != 0 {
        return Err(Error::IncompleteTriangle { count });
    }
    if let Some(idx) = indices {
        if let Some((position, &index)) = idx
            .iter()
            .enumerate()
            .find(|(_, &i)| i as usize >= vertices.len())
        {
            return Err(Error::IndexOutOfRange {
                position,
                index,
                vertex_count: vertices.len(),
            });
        }
    }
    let mut stats = DrawStats {
        triangles: count / 3,
        ..DrawStats::default()
    };
    let Some(region) = region(target, pipeline) else {
        return Ok(stats);
    };

    let (scale, translate) = viewport_scale_translate(&pipeline.viewport);
    let wv: Vec<WindowVertex<N>> = vertices
        .par_iter()
        .with_min_len(4096)
        .map(|v| to_window(v, &scale, &translate))
        .collect();
    let planes = if pipeline.depth_clamp {
        CLIP_XY_MASK
    } else {
        CLIP_XY_MASK | CLIP_Z_MASK
    };
    let any_clipped = wv.iter().any(|v| v.clipmask & planes != 0);
    let (dlo, dhi) = {
        let (a, b) = (pipeline.viewport.min_depth, pipeline.viewport.max_depth);
        (a.min(b), a.max(b))
    };
    let ctx = Ctx {
        p: pipeline,
        region,
        planes,
        ms: pipeline.samples == Samples::X4,
        front_ccw: pipeline.front_face == FrontFace::CounterClockwise,
        draw_cull: any_clipped && pipeline.cull != CullMode::None,
        depth_format: target.depth_format(),
        depth_lo: dlo,
        depth_hi: dhi,
    };

    // Triangle setup in parallel chunks; chunk results are concatenated in submission
    // order so per-tile processing order equals API order.
    const CHUNK: usize = 2048;
    let ntri = count / 3;
    let vertex_of = |t: usize, k: usize| -> usize {
        match indices {
            Some(idx) => idx[t * 3 + k] as usize,
            None => t * 3 + k,
        }
    };
    let chunks: Vec<(Vec<Tri<N>>, usize)> = (0..ntri.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut out = Vec::new();
            let mut clipped = 0;
            for t in c * CHUNK..((c + 1) * CHUNK).min(ntri) {
                let v = [
                    &wv[vertex_of(t, 0)],
                    &wv[vertex_of(t, 1)],
                    &wv[vertex_of(t, 2)],
                ];
                clipped += setup_triangle::<N, S>(&ctx, v, t as u32, &mut out) as usize;
            }
            (out, clipped)
        })
        .collect();
    let total: usize = chunks.iter().map(|c| c.0.len()).sum();
    let mut tris = Vec::with_capacity(total);
    for (c, clipped) in chunks {
        tris.extend_from_slice(&c);
        stats.clipped += clipped;
    }
    stats.rasterized = tris.len();

    // Binning.
    let tiles_x = target.tiles_x();
    let tiles_y = target.tiles_y();
    let mut bins = std::mem::take(&mut target.bins);
    bins.resize_with(tiles_x * tiles_y, Vec::new);
    for b in &mut bins {
        b.clear();
    }
    for (i, t) in tris.iter().enumerate() {
        let tx0 = (t.rect[0] as usize) / TILE;
        let ty0 = (t.rect[1] as usize) / TILE;
        let tx1 = ((t.rect[2] as usize) / TILE).min(tiles_x - 1);
        let ty1 = ((t.rect[3] as usize) / TILE).min(tiles_y - 1);
        for ty in ty0..=ty1 {
            for tx in tx0..=tx1 {
                bins[ty * tiles_x + tx].push(i as u32);
            }
        }
    }

    let fast = fma_available() && std::env::var_os("REFERENCE_NO_FMA").is_none();
    target
        .tiles
        .par_iter_mut()
        .zip(bins.par_iter())
        .enumerate()
        .with_max_len(1)
        .for_each(|(ti, (tile, bin))| {
            if bin.is_empty() {
                return;
            }
            let ox = ((ti % tiles_x) * TILE) as i32;
            let oy = ((ti / tiles_x) * TILE) as i32;
            raster_bin(tile, ox, oy, bin, &tris, &ctx, shader, fast);
        });
    target.bins = bins;
    Ok(stats)
}

/// Runs a vertex function over `inputs` (in parallel), then [`draw`]s the result.
pub fn draw_with_vertex_shader<I, const N: usize, V, S>(
    target: &mut Target,
    pipeline: &Pipeline,
    inputs: &[I],
    indices: Option<&[u32]>,
    vertex_shader: &V,
    shader: &S,
) -> Result<DrawStats, Error>
where
    I: Sync,
    V: Fn(&I) -> ClipVertex<N> + Sync,
    S: FragmentShader<N>,
{
    let verts: Vec<ClipVertex<N>> = inputs
        .par_iter()
        .with_min_len(4096)
        .map(vertex_shader)
        .collect();
    draw(target, pipeline, &verts, indices, shader)
}

/// The pixels a draw may touch: target ∩ scissor ∩ the viewport rounded to whole pixels
/// (see [`Viewport::pixel_rect`](crate::Viewport::pixel_rect)), plus the MSAA scissor-leak flags.
fn region(target: &Target, p: &Pipeline) -> Option<Region> {
    let (w, h) = (target.width() as i64, target.height() as i64);
    let (x0, y0, x1, y1) = match p.scissor {
        Some(s) => (
            (s.x as i64).max(0),
            (s.y as i64).max(0),
            (s.x as i64 + s.width as i64).min(w),
            (s.y as i64 + s.height as i64).min(h),
        ),
        None => (0, 0, w, h),
    };
    let [vx0, vy0, vx1, vy1] = p.viewport.pixel_rect();
    let (x0, y0) = (x0.max(vx0 as i64), y0.max(vy0 as i64));
    let (x1, y1) = (x1.min(vx1 as i64 + 1), y1.min(vy1 as i64 + 1));
    if x0 >= x1 || y0 >= y1 {
        return None;
    }
    let ms = p.samples == Samples::X4;
    Some(Region {
        x0: x0 as i32,
        y0: y0 as i32,
        x1: (x1 - 1) as i32,
        y1: (y1 - 1) as i32,
        leak_x: ms && x0 > 0 && x0 % TILE as i64 != 0,
        leak_y: ms && y0 > 0 && y0 % TILE as i64 != 0,
    })
}

/// Clips (if needed) and sets up one input triangle. Returns whether it was clipped.
fn setup_triangle<const N: usize, S: FragmentShader<N>>(
    ctx: &Ctx,
    v: [&WindowVertex<N>; 3],
    prim: u32,
    out: &mut Vec<Tri<N>>,
) -> bool {
    let m = [
        v[0].clipmask & ctx.planes,
        v[1].clipmask & ctx.planes,
        v[2].clipmask & ctx.planes,
    ];
    if m[0] & m[1] & m[2] != 0 {
        return false;
    }
    let any = m[0] | m[1] | m[2];
    if any == 0 {
        emit::<N, S>(ctx, [v[0], v[1], v[2]], prim, out);
        return false;
    }
    let poly = clip_triangle([*v[0], *v[1], *v[2]], any, &ctx.p.viewport);
    let mut fan = [[0usize; 3]; MAX_POLY];
    let n = poly.fan(&mut fan);
    let pv = poly.vertices();
    for f in &fan[..n] {
        emit::<N, S>(ctx, [&pv[f[0]], &pv[f[1]], &pv[f[2]]], prim, out);
    }
    true
}

/// Sets up one post-clip triangle and appends it to `out` unless it is dropped.
fn emit<const N: usize, S: FragmentShader<N>>(
    ctx: &Ctx,
    v: [&WindowVertex<N>; 3],
    prim: u32,
    out: &mut Vec<Tri<N>>,
) {
    let p = ctx.p;
    if ctx.draw_cull {
        // draw_pipe_cull.c: det of (v0 - v2) x (v1 - v2); det < 0 is CCW; zero is culled.
        let ex = v[0].window[0] - v[2].window[0];
        let ey = v[0].window[1] - v[2].window[1];
        let fx = v[1].window[0] - v[2].window[0];
        let fy = v[1].window[1] - v[2].window[1];
        let det = ex * fy - ey * fx;
        if det == 0.0 || !det.is_finite() {
            return;
        }
        let front = (det < 0.0) == ctx.front_ccw;
        if culled(p.cull, front) {
            return;
        }
    }
    let mut fx = [(0i32, 0i32); 3];
    for k in 0..3 {
        let rules = &p.rules;
        let (Some(x), Some(y)) = (
            snap_with(v[k].window[0], ctx.ms, rules),
            snap_with(v[k].window[1], ctx.ms, rules),
        ) else {
            return;
        };
        fx[k] = (x, y);
    }
    let Some(ft) = setup_fixed(fx) else {
        return;
    };
    let front = ft.ccw == ctx.front_ccw;
    if culled(p.cull, front) {
        return;
    }
    let v = if ft.ccw { v } else { [v[0], v[2], v[1]] };
    let bb = ft.bbox();
    let r = &ctx.region;
    if bb[0] > r.x1 || bb[2] < r.x0 || bb[1] > r.y1 || bb[3] < r.y0 {
        return;
    }
    let rect = [
        bb[0].max(r.x0 - r.leak_x as i32),
        bb[1].max(r.y0 - r.leak_y as i32),
        bb[2].min(r.x1),
        bb[3].min(r.y1),
    ];
    if rect[0] > rect[2] || rect[1] > rect[3] {
        return;
    }
    let ps = PlaneSetup::new(
        [v[0].window[0], v[0].window[1]],
        [v[1].window[0], v[1].window[1]],
        [v[2].window[0], v[2].window[1]],
        ctx.ms,
    );
    let z = ps.plane(v[0].window[2], v[1].window[2], v[2].window[2]);
    let w = ps.plane(v[0].window[3], v[1].window[3], v[2].window[3]);
    let mut vary = [Plane::default(); N];
    if S::WRITES_COLOR && S::USES_VARYINGS {
        for (k, pl) in vary.iter_mut().enumerate() {
            *pl = ps.plane(
                v[0].varyings[k] * v[0].window[3],
                v[1].varyings[k] * v[1].window[3],
                v[2].varyings[k] * v[2].window[3],
            );
        }
    }
    let bias = match p.depth_bias {
        Some(b) => depth_bias(&b, [v[0].window, v[1].window, v[2].window], ctx),
        None => 0.0,
    };
    out.push(Tri {
        edges: ft.edges,
        rect,
        z,
        w,
        vary,
        bias,
        front,
        prim,
    });
}

#[inline]
fn culled(mode: CullMode, front: bool) -> bool {
    match mode {
        CullMode::None => false,
        CullMode::Front => front,
        CullMode::Back => !front,
        CullMode::FrontAndBack => true,
    }
}

/// Depth bias as llvmpipe's setup shader computes it (`lp_state_setup.c`:
/// `lp_do_offset_tri`, `lp_make_setup_variant_key`), from the window positions `p` of the
/// triangle in setup order (after the clockwise reordering):
/// - nothing at all when both the constant and the slope factor are 0;
/// - slope: `ooa = 1 / (dx01 * dy20 - dy01 * dx20)`,
///   `dzdx = |(dz20 * dy01 - dy20 * dz01) * ooa|`, `dzdy = |(dx20 * dz01 - dz20 * dx01) * ooa|`
///   (`d01 = p0 - p1`, `d20 = p2 - p0`, every operation a rounded f32 operation; this is
///   the cross product, not the attribute plane's `dadx`/`dady`, and can differ from
///   them in the last bits), `m = dzdx > dzdy (or unordered) ? dzdx : dzdy`,
///   `mult = m * slope`;
/// - `D32_SFLOAT`: `constant * 2^(exponent(max |z|) - 23) + mult`, the power of two
///   built from the exponent bits of `max(|z2|, max(|z0|, |z1|))` (x86 `maxps` order),
///   0 when `max |z| < 2^-103`; unorm formats: `f32(constant * (1 / (2^n - 1)) * 2)`
///   evaluated in double (llvmpipe's `mrd` is a double), `+ mult` in f32;
/// - clamp `> 0`: `min(clamp, bias)`, `< 0`: `max(clamp, bias)`, as `minps`/`maxps`
///   (a NaN bias stays NaN).
///
/// The bias is then added to the interpolated depth (`lp_bld_interp.c`) before the
/// depth clamp.
///
/// Confirmed on lavapipe 22.3.6 (AVX2+FMA host, no CPU pinning) by
/// `tests/tests/depth_bias.rs`: 512 triangles per format (flat, mild, steep slivers,
/// perspective w, depths near 0, near 1, tiny and zero, both windings) with positive,
/// negative and zero constant and slope factors and positive, negative and zero clamps,
/// set per draw with `vkCmdSetDepthBias` (dynamic state), rendered into `D32_SFLOAT` and
/// `D16_UNORM` and read back: every stored depth bit-identical (0 of 524,288 pixels per
/// format). The earlier reading (slope from the plane's `dadx`/`dady`) differed on 4,107
/// D32 and 17 D16 pixels. The double-precision unorm constant and the NaN orders are
/// by reading: at 16 bits they cannot be told apart from f32 arithmetic, and D24 is not
/// measured.
fn depth_bias(b: &crate::pipeline::DepthBias, p: [[f32; 4]; 3], ctx: &Ctx) -> f32 {
    if b.constant == 0.0 && b.slope == 0.0 {
        return 0.0;
    }
    let [p0, p1, p2] = p;
    let (dx01, dy01, dz01) = (p0[0] - p1[0], p0[1] - p1[1], p0[2] - p1[2]);
    let (dx20, dy20, dz20) = (p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]);
    let ooa = 1.0 / (dx01 * dy20 - dy01 * dx20);
    let dzdx = ((dz20 * dy01 - dy20 * dz01) * ooa).abs();
    let dzdy = ((dx20 * dz01 - dz20 * dx01) * ooa).abs();
    // LLVMRealUGT: true when greater or unordered.
    let m = if dzdx <= dzdy { dzdy } else { dzdx };
    let mult = m * b.slope;
    // x86 maxps(a, b): a > b ? a : b.
    let maxps = |a: f32, b: f32| if a > b { a } else { b };
    let bias = match ctx.depth_format {
        DepthFormat::D32Float => {
            let maxz = maxps(p2[2].abs(), maxps(p0[2].abs(), p1[2].abs()));
            let e = (maxz.to_bits() & 0x7f80_0000) as i32 - (23 << 23);
            f32::from_bits(e.max(0) as u32) * b.constant + mult
        }
        DepthFormat::D24Unorm => (b.constant as f64 * (1.0 / 16_777_215.0) * 2.0) as f32 + mult,
        DepthFormat::D16Unorm => (b.constant as f64 * (1.0 / 65_535.0) * 2.0) as f32 + mult,
    };
    if b.clamp > 0.0 {
        if b.clamp < bias {
            b.clamp
        } else {
            bias
        }
    } else if b.clamp < 0.0 {
        if b.clamp > bias {
            b.clamp
        } else {
            bias
        }
    } else {
        bias
    }
}

/// Whether the host has hardware FMA (and AVX2), so the rasteriser can be compiled with
/// them: `f32::mul_add` is always fused, but without the feature it becomes a libm call.
fn fma_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma") && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Clamps a sample's depth to `[lo, hi]` the way llvmpipe's `lp_build_clamp` does in
/// `lp_build_depth_clamp` (`lp_state_fs.c`, `lp_bld_arit.c`): `max(min(z, hi), lo)` with
/// the x86 `minps`/`maxps` semantics (`GALLIVM_NAN_BEHAVIOR_UNDEFINED`), which return
/// the second operand when either is NaN.
///
/// So a NaN depth becomes `hi`, not `lo`. NaN depths come from triangles whose float
/// area is zero but whose snapped area is not (the plane setup divides by the zero float
/// area); confirmed on lavapipe 22.3.6 with the `degenerate` family: with depth LESS and
/// a depth buffer cleared to 1.0 such samples are never written, where clamping NaN to
/// 0 (Rust's `f32::max` ignores NaN) wrote 0.
#[inline(always)]
fn clamp_depth(z: f32, lo: f32, hi: f32) -> f32 {
    // `minps(z, hi)` is `z < hi ? z : hi`; `maxps(m, lo)` is `m > lo ? m : lo`.
    let m = if z < hi { z } else { hi };
    if m > lo {
        m
    } else {
        lo
    }
}

/// Stores `z[i]` into `dst[i]` where `live[i]` (a plain loop the compiler vectorises).
#[inline(always)]
fn store_live(dst: &mut [f32], z: &[f32], live: &[bool]) {
    for ((d, z), l) in dst.iter_mut().zip(z).zip(live) {
        if *l {
            *d = *z;
        }
    }
}

/// Adds one hit to every live sample's counter.
#[inline(always)]
fn count_live(hits: &mut [u16], live: &[bool]) {
    for (h, l) in hits.iter_mut().zip(live) {
        *h = h.saturating_add(*l as u16);
    }
}

/// Rasterises a tile's triangle list, in order.
#[allow(clippy::too_many_arguments)]
fn raster_bin<const N: usize, S: FragmentShader<N>>(
    tile: &mut Tile,
    ox: i32,
    oy: i32,
    bin: &[u32],
    tris: &[Tri<N>],
    ctx: &Ctx,
    shader: &S,
    fast: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if fast {
        // SAFETY: `fast` is only true when `fma_available` detected AVX2 and FMA at run time.
        #[allow(unsafe_code)]
        unsafe {
            raster_bin_fma(tile, ox, oy, bin, tris, ctx, shader)
        };
        return;
    }
    let _ = fast;
    raster_bin_impl(tile, ox, oy, bin, tris, ctx, shader);
}

/// [`raster_bin_impl`] compiled with AVX2 and FMA (results are identical: `mul_add` is
/// fused either way; only speed differs).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn raster_bin_fma<const N: usize, S: FragmentShader<N>>(
    tile: &mut Tile,
    ox: i32,
    oy: i32,
    bin: &[u32],
    tris: &[Tri<N>],
    ctx: &Ctx,
    shader: &S,
) {
    raster_bin_impl(tile, ox, oy, bin, tris, ctx, shader);
}

#[inline(always)]
fn raster_bin_impl<const N: usize, S: FragmentShader<N>>(
    tile: &mut Tile,
    ox: i32,
    oy: i32,
    bin: &[u32],
    tris: &[Tri<N>],
    ctx: &Ctx,
    shader: &S,
) {
    // Row scratch buffers, reused for every triangle of the tile.
    let mut scratch = Scratch {
        live: [false; TILE * 4],
        zq: [0.0; TILE * 4],
        xs: [0.0; TILE * 4],
        ys: [0.0; TILE * 4],
    };
    // Sample x coordinates of the tile's pixels (`px as f32 + offset`, exact) and the
    // per-sample y offsets, sample-interleaved like the tile's storage.
    let spp = if ctx.ms { 4 } else { 1 };
    for (m, (x, y)) in scratch.xs.iter_mut().zip(scratch.ys.iter_mut()).enumerate() {
        let (sx, sy) = if ctx.ms {
            SAMPLE_OFFSETS_4X[m % 4]
        } else {
            (0.0, 0.0)
        };
        // The rules' offset is k/256 with k < 32: exact in f32, zero for lavapipe.
        let (rx, ry) = ctx.p.rules.sample_offset;
        *x = (ox + (m / spp) as i32) as f32 + sx + rx as f32 / 256.0;
        *y = sy + ry as f32 / 256.0;
    }
    for &i in bin {
        if let Some(t) = tris.get(i as usize) {
            raster_tri(tile, ox, oy, t, ctx, shader, &mut scratch);
        }
    }
}

/// Per-row working storage: sample liveness and quantised depth for up to a tile row,
/// and per tile the samples' x coordinates and y offsets (see [`raster_bin_impl`]).
struct Scratch {
    live: [bool; TILE * 4],
    zq: [f32; TILE * 4],
    xs: [f32; TILE * 4],
    ys: [f32; TILE * 4],
}

/// Rasterises one triangle into one tile.
#[inline(always)]
fn raster_tri<const N: usize, S: FragmentShader<N>>(
    tile: &mut Tile,
    ox: i32,
    oy: i32,
    t: &Tri<N>,
    ctx: &Ctx,
    shader: &S,
    scratch: &mut Scratch,
) {
    if ctx.ms {
        raster_rows::<N, S, 4>(tile, ox, oy, t, ctx, shader, scratch);
    } else {
        raster_rows::<N, S, 1>(tile, ox, oy, t, ctx, shader, scratch);
    }
}

/// Exact row-to-row stepping of one edge's span bound, for every sample position at once.
///
/// Tracks, per sample, `n` (edge value minus one at pixel 0 of the current row) through
/// `q = floor(n / |d|)` and `r = n - q * |d|`, so that `d * px <= n` can be solved each row
/// without dividing. `d` is the per-pixel step (`dcdx * 256`), `k` the per-row change of
/// `n` (`dcdy * 256`); both are the same for every sample, so the sign test is per edge
/// and the per-sample lanes are plain adds the compiler can vectorise. `d == 0` is kept as
/// `|d| = 1`, so `q` is `n` itself (and `r` stays 0).
#[derive(Debug, Clone, Copy)]
struct EdgeStepper<const SAMPLES: usize> {
    /// Sign of `d`: 1 bounds the span on the right, -1 on the left, 0 all or nothing.
    sign: i64,
    absd: i64,
    kq: i64,
    kr: i64,
    q: [i64; SAMPLES],
    r: [i64; SAMPLES],
}

impl<const SAMPLES: usize> EdgeStepper<SAMPLES> {
    /// `n[s]` is the edge value minus one at pixel 0 of the first row, per sample.
    #[inline(always)]
    fn new(n: [i64; SAMPLES], d: i64, k: i64) -> Self {
        let absd = d.abs().max(1);
        // Plain loops rather than `array::map`, which was not inlined here.
        let mut q = [0; SAMPLES];
        let mut r = [0; SAMPLES];
        for s in 0..SAMPLES {
            q[s] = n[s].div_euclid(absd);
            r[s] = n[s].rem_euclid(absd);
        }
        EdgeStepper {
            sign: d.signum(),
            absd,
            kq: k.div_euclid(absd),
            kr: k.rem_euclid(absd),
            q,
            r,
        }
    }

    /// Intersects each sample's `[lo, hi]` with the pixels inside this edge on the
    /// current row (an empty result has `lo > hi`).
    #[inline(always)]
    fn clip(&self, lo: &mut [i64; SAMPLES], hi: &mut [i64; SAMPLES]) {
        if self.sign > 0 {
            for (h, &q) in hi.iter_mut().zip(&self.q) {
                *h = (*h).min(q);
            }
        } else if self.sign < 0 {
            for (l, &q) in lo.iter_mut().zip(&self.q) {
                *l = (*l).max(-q);
            }
        } else {
            for (h, &q) in hi.iter_mut().zip(&self.q) {
                if q < 0 {
                    *h = i64::MIN;
                }
            }
        }
    }

    /// Moves to the next row.
    #[inline(always)]
    fn step(&mut self) {
        for s in 0..SAMPLES {
            let r = self.r[s] + self.kr;
            let carry = (r >= self.absd) as i64;
            self.r[s] = r - carry * self.absd;
            self.q[s] += self.kq + carry;
        }
    }
}

/// Sample offsets in pixels (exact binary fractions), indexed by sample.
const SAMPLE_OFFSETS_4X: [(f32, f32); 4] = [
    (96.0 / 256.0, 32.0 / 256.0),
    (224.0 / 256.0, 96.0 / 256.0),
    (32.0 / 256.0, 160.0 / 256.0),
    (160.0 / 256.0, 224.0 / 256.0),
];

/// Row-by-row rasterisation of one triangle in one tile with `SAMPLES` samples.
///
/// Each row is done in passes over small stack buffers (coverage, depth, test) that the
/// compiler can vectorise, then a per-pixel pass for shading and stores.
#[inline(always)]
fn raster_rows<const N: usize, S: FragmentShader<N>, const SAMPLES: usize>(
    tile: &mut Tile,
    ox: i32,
    oy: i32,
    t: &Tri<N>,
    ctx: &Ctx,
    shader: &S,
    scratch: &mut Scratch,
) {
    let x0 = t.rect[0].max(ox);
    let y0 = t.rect[1].max(oy);
    let x1 = t.rect[2].min(ox + TILE as i32 - 1);
    let y1 = t.rect[3].min(oy + TILE as i32 - 1);
    if x0 > x1 || y0 > y1 {
        return;
    }
    let r = &ctx.region;
    let p = ctx.p;
    // Sample offsets in 1/256 (for edges; depth uses the tile's table in `scratch`).
    let (rx, ry) = p.rules.sample_offset;
    let sfix: [(i32, i32); SAMPLES] = std::array::from_fn(|s| {
        let (sx, sy) = if SAMPLES == 1 {
            (0, 0)
        } else {
            SAMPLE_POSITIONS_4X[s]
        };
        (sx + rx, sy + ry)
    });
    let write_depth = p.depth.is_some_and(|d| d.write);
    let write_color = S::WRITES_COLOR && p.color_write;
    let counting = !tile.hits.is_empty();
    // Per-primitive shaders: shade once; a discard drops the whole triangle.
    let const_color = if S::WRITES_COLOR && S::PER_PRIMITIVE {
        let frag = Fragment {
            x: x0 as u32,
            y: y0 as u32,
            frag_coord: [x0 as f32 + 0.5, y0 as f32 + 0.5, 0.0, 0.0],
            varyings: [0.0; N],
            ddx: [0.0; N],
            ddy: [0.0; N],
            front_facing: t.front,
            primitive_id: t.prim,
            coverage: 0,
        };
        match shader.shade(&frag) {
            Some(c) => Some(color_to_unorm8(c)),
            None => return,
        }
    } else {
        None
    };
    // Per sample and edge, the exact span bound floor(n / |D|) is stepped from row to
    // row with an integer DDA (quotient + remainder), so no division happens per row.
    // For edge value E(px) = A - D * px, inside means D * px <= n with n = A - 1.
    let stepper = |e: &Edge| {
        let mut n = [0; SAMPLES];
        for (n, &(sx, sy)) in n.iter_mut().zip(sfix.iter()) {
            let yf = ((y0 as i64) << 8) + sy as i64;
            *n = e.c + e.dcdy * yf - e.dcdx * sx as i64 - 1;
        }
        EdgeStepper::new(n, e.dcdx << 8, e.dcdy << 8)
    };
    let mut steppers: [EdgeStepper<SAMPLES>; 3] = [
        stepper(&t.edges[0]),
        stepper(&t.edges[1]),
        stepper(&t.edges[2]),
    ];
    for py in y0..=y1 {
        // Exact per-sample spans from the edge inequalities.
        let mut spans = [(0i64, -1i64); SAMPLES];
        let (mut ulo, mut uhi) = (i64::MAX, i64::MIN);
        let mut los = [x0 as i64; SAMPLES];
        let mut his = [x1 as i64; SAMPLES];
        for e in steppers.iter_mut() {
            e.clip(&mut los, &mut his);
            e.step();
        }
        for (s, span) in spans.iter_mut().enumerate() {
            let (sx, sy) = sfix[s];
            let (mut lo, hi) = (los[s], his[s]);
            // MSAA scissor leak: only samples with offset > 127/256 pass in the column /
            // row just outside the scissor (single-sample never has x0 < r.x0).
            if py < r.y0 && sy <= 127 {
                continue;
            }
            if x0 < r.x0 && sx <= 127 {
                lo = lo.max(r.x0 as i64);
            }
            // Empty spans are normalised to (0, -1): their bounds can be far outside the
            // tile (steep edges) and must not wrap when made relative below.
            if lo <= hi {
                *span = (lo, hi);
                ulo = ulo.min(lo);
                uhi = uhi.max(hi);
            }
        }
        if ulo > uhi {
            continue;
        }
        let len = (uhi - ulo + 1) as usize;
        let n = len * SAMPLES;
        let base = (((py - oy) as usize) * TILE + (ulo as i32 - ox) as usize) * SAMPLES;
        let live = &mut scratch.live[..n];
        let zq = &mut scratch.zq[..n];
        // Span ends relative to `ulo`, as i32 so the loops below vectorise.
        let rel: [(i32, i32); SAMPLES] =
            std::array::from_fn(|s| ((spans[s].0 - ulo) as i32, (spans[s].1 - ulo) as i32));
        if SAMPLES == 1 {
            live.fill(true);
        } else {
            // Pixels inside every sample's span are filled; only the ends are tested
            // sample by sample.
            let inner_lo = rel.iter().map(|r| r.0).max().unwrap_or(0).max(0);
            let inner_hi = rel.iter().map(|r| r.1).min().unwrap_or(-1);
            let (a, b) = if inner_lo <= inner_hi {
                (inner_lo as usize, inner_hi as usize + 1)
            } else {
                (len, len)
            };
            for (j, l) in live.chunks_exact_mut(SAMPLES).enumerate() {
                if j == a {
                    break;
                }
                let j = j as i32;
                for s in 0..SAMPLES {
                    l[s] = j >= rel[s].0 && j <= rel[s].1;
                }
            }
            live[a * SAMPLES..b * SAMPLES].fill(true);
            for (j, l) in live[b * SAMPLES..].chunks_exact_mut(SAMPLES).enumerate() {
                let j = (b + j) as i32;
                for s in 0..SAMPLES {
                    l[s] = j >= rel[s].0 && j <= rel[s].1;
                }
            }
        }
        let fy = py as f32;
        if p.depth.is_some() {
            // Depth per sample (single-sample: at the integer pixel, a0 holds the -0.5),
            // at x = `px as f32 + offset` (exact, from the tile's table) and
            // y = `py as f32 + offset`.
            let (lo, hi, bias) = (ctx.depth_lo, ctx.depth_hi, t.bias);
            let off = (ulo as i32 - ox) as usize * SAMPLES;
            let xs = &scratch.xs[off..off + n];
            let ys = &scratch.ys[..n];
            for ((z, x), y) in zq.iter_mut().zip(xs).zip(ys) {
                // `clamp_depth` is two compare-selects, as llvmpipe's minps/maxps: it
                // vectorises, and NaN and signed zeros resolve as on the driver.
                *z = clamp_depth(t.z.eval(*x, fy + *y) + bias, lo, hi);
            }
        }
        // Depth-only draws store depth in the test loop itself.
        let mut depth_stored = false;
        if let Some(ds) = p.depth {
            match ctx.depth_format {
                DepthFormat::D32Float => {}
                f => zq.iter_mut().for_each(|z| *z = f.quantize(*z)),
            }
            let fused = (!S::WRITES_COLOR || const_color.is_some()) && write_depth;
            let stored = &mut tile.depth[base..base + n];
            macro_rules! test {
                ($op:tt) => {
                    if fused {
                        for ((l, z), d) in live.iter_mut().zip(zq.iter()).zip(stored) {
                            let pass = *l & (*z $op *d);
                            *d = if pass { *z } else { *d };
                            *l = pass;
                        }
                        depth_stored = true;
                    } else {
                        for ((l, z), d) in live.iter_mut().zip(zq.iter()).zip(stored) {
                            *l &= *z $op *d;
                        }
                    }
                };
            }
            match ds.compare {
                crate::CompareOp::Never => live.fill(false),
                crate::CompareOp::Less => test!(<),
                crate::CompareOp::Equal => test!(==),
                crate::CompareOp::LessOrEqual => test!(<=),
                crate::CompareOp::Greater => test!(>),
                crate::CompareOp::NotEqual => test!(!=),
                crate::CompareOp::GreaterOrEqual => test!(>=),
                crate::CompareOp::Always => {}
            }
        }
        if let Some(color) = const_color {
            // Per-primitive colour: store colour to every live sample directly (depth was
            // stored by the test loop, or there is no depth write).
            if write_depth && !depth_stored {
                store_live(&mut tile.depth[base..base + n], zq, live);
            }
            if write_color {
                let dst = &mut tile.color[base..base + n];
                match p.blend {
                    BlendMode::Off => {
                        for (c, l) in dst.iter_mut().zip(live.iter()) {
                            *c = if *l { color } else { *c };
                        }
                    }
                    b => {
                        for (c, l) in dst.iter_mut().zip(live.iter()) {
                            if *l {
                                *c = b.apply(color, *c);
                            }
                        }
                    }
                }
            }
            if counting {
                count_live(&mut tile.hits[base..base + n], live);
            }
            continue;
        }
        if !S::WRITES_COLOR {
            // Depth-only: no shader, no discard; store depth and counts directly.
            if write_depth && !depth_stored {
                store_live(&mut tile.depth[base..base + n], zq, live);
            }
            if counting {
                count_live(&mut tile.hits[base..base + n], live);
            }
            continue;
        }
        for i in 0..len {
            let mut mask = 0u8;
            for s in 0..SAMPLES {
                mask |= (live[i * SAMPLES + s] as u8) << s;
            }
            if mask == 0 {
                continue;
            }
            let px = ulo + i as i64;
            let fx = px as f32;
            // Single-sample planes are evaluated at the integer pixel; MSAA at the centre.
            let (cx, cy) = if SAMPLES == 1 {
                (fx, fy)
            } else {
                (fx + 0.5, fy + 0.5)
            };
            let w = if S::USES_VARYINGS || S::USES_FRAG_COORD {
                t.w.eval(cx, cy)
            } else {
                0.0
            };
            let mut varyings = [0.0f32; N];
            if S::USES_VARYINGS {
                // Perspective correction: multiply by 1 / interpolated(1/w), a true division.
                let rcp = 1.0 / w;
                for (k, v) in varyings.iter_mut().enumerate() {
                    *v = t.vary[k].eval(cx, cy) * rcp;
                }
            }
            let (mut ddx, mut ddy) = ([0.0f32; N], [0.0f32; N]);
            if S::USES_VARYINGS && S::USES_DERIVATIVES {
                // The quad's top-left pixel and its right and lower neighbours.
                let (qx, qy) = ((px & !1) as f32, (py & !1) as f32);
                let off = if SAMPLES == 1 { 0.0 } else { 0.5 };
                let range = S::DERIVATIVE_VARYINGS;
                let range = range.start.min(N)..range.end.min(N);
                let at =
                    |x: f32, y: f32, k: usize, rcp: f32| t.vary[k].eval(x + off, y + off) * rcp;
                let rcp = |x: f32, y: f32| 1.0 / t.w.eval(x + off, y + off);
                let (r0, rx, ry) = (rcp(qx, qy), rcp(qx + 1.0, qy), rcp(qx, qy + 1.0));
                for k in range {
                    let v0 = at(qx, qy, k, r0);
                    ddx[k] = at(qx + 1.0, qy, k, rx) - v0;
                    ddy[k] = at(qx, qy + 1.0, k, ry) - v0;
                }
            }
            let zc = if S::USES_FRAG_COORD {
                (t.z.eval(cx, cy) + t.bias)
                    .max(ctx.depth_lo)
                    .min(ctx.depth_hi)
            } else {
                0.0
            };
            let frag = Fragment {
                x: px as u32,
                y: py as u32,
                frag_coord: [fx + 0.5, fy + 0.5, zc, w],
                varyings,
                ddx,
                ddy,
                front_facing: t.front,
                primitive_id: t.prim,
                coverage: mask,
            };
            let Some(c) = shader.shade(&frag) else {
                continue;
            };
            let color = color_to_unorm8(c);
            let pb = base + i * SAMPLES;
            for s in 0..SAMPLES {
                if mask & (1 << s) == 0 {
                    continue;
                }
                let j = pb + s;
                if write_depth {
                    tile.depth[j] = zq[i * SAMPLES + s];
                }
                if write_color {
                    tile.color[j] = match p.blend {
                        BlendMode::Off => color,
                        b => b.apply(color, tile.color[j]),
                    };
                }
                if counting {
                    tile.hits[j] = tile.hits[j].saturating_add(1);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::clamp_depth;
    use std::hint::black_box;

    /// llvmpipe's `max(min(z, hi), lo)` with x86 minps/maxps semantics.
    #[test]
    fn clamp_depth_follows_minps_maxps() {
        let c = |z: f32, lo: f32, hi: f32| clamp_depth(black_box(z), black_box(lo), black_box(hi));
        assert_eq!(c(0.25, 0.0, 1.0), 0.25);
        assert_eq!(c(-3.0, 0.0, 1.0), 0.0);
        assert_eq!(c(7.0, 0.0, 1.0), 1.0);
        assert_eq!(c(f32::INFINITY, 0.0, 1.0), 1.0);
        assert_eq!(c(f32::NEG_INFINITY, 0.0, 1.0), 0.0);
        // minps(NaN, hi) gives hi (the second operand); maxps(hi, lo) keeps it.
        assert_eq!(c(f32::NAN, 0.0, 1.0), 1.0);
        // -0.0 > 0.0 is false, so maxps returns lo's +0.0 (f32::max may keep -0.0).
        assert_eq!(c(-0.0, 0.0, 1.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(c(1.0, 0.0, 1.0), 1.0);
    }
}
