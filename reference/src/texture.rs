//! Simple, correct texture sampling for shading passes (float texels, Vulkan
//! conventions). [`Texture2D::sample`] and friends follow the Vulkan specification, not
//! llvmpipe's 8-bit filtering path, so filtered results can differ from lavapipe in the
//! last bit or two. The `*_lavapipe` methods reproduce lavapipe bit for bit (measured by
//! `tests/tests/shader_math.rs`): nearest texel selection for every wrap mode and size
//! ([`nearest_index_lavapipe`]) and bilinear filtering of 8-bit unorm textures
//! ([`Texture2D::sample_bilinear_unorm8_lavapipe`]).

use crate::Error;

/// Address mode for coordinates outside [0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Tile the texture.
    #[default]
    Repeat,
    /// Tile with every other copy mirrored.
    MirroredRepeat,
    /// Clamp to the edge texel.
    ClampToEdge,
}

/// Texel filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filter {
    /// Nearest texel.
    #[default]
    Nearest,
    /// Bilinear (within a level) or linear between levels (for the mipmap filter).
    Linear,
}

/// Sampler state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sampler {
    /// Filter when magnifying (lod <= 0).
    pub mag: Filter,
    /// Filter when minifying (lod > 0).
    pub min: Filter,
    /// Filter between mip levels.
    pub mipmap: Filter,
    /// Address mode along u.
    pub wrap_u: Wrap,
    /// Address mode along v.
    pub wrap_v: Wrap,
}

#[derive(Debug, Clone)]
struct Level {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
}

/// A 2D RGBA float texture with optional mip levels.
#[derive(Debug, Clone)]
pub struct Texture2D {
    levels: Vec<Level>,
}

#[inline(always)]
fn wrap_coord(i: i64, size: u32, wrap: Wrap) -> u32 {
    let n = size as i64;
    let r = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
        Wrap::ClampToEdge => i.clamp(0, n - 1),
    };
    r as u32
}

#[inline]
fn lerp4(a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
        a[3] + (b[3] - a[3]) * t,
    ]
}

impl Texture2D {
    /// Creates a single-level texture from row-major texels.
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 4]>) -> Result<Texture2D, Error> {
        if width == 0 || height == 0 {
            return Err(Error::BadTexture("zero size"));
        }
        if texels.len() != width as usize * height as usize {
            return Err(Error::BadTexture("texel count does not match size"));
        }
        Ok(Texture2D {
            levels: vec![Level {
                width,
                height,
                texels,
            }],
        })
    }

    /// Creates a single-level texture from RGBA8 unorm texels.
    pub fn from_rgba8(width: u32, height: u32, texels: &[[u8; 4]]) -> Result<Texture2D, Error> {
        let t = texels
            .iter()
            .map(|p| p.map(crate::color::unorm8_to_float))
            .collect();
        Texture2D::new(width, height, t)
    }

    /// Replaces any mip chain with one built by 2x2 box filtering down to 1x1
    /// (odd sizes clamp the second texel to the edge).
    pub fn generate_mipmaps(&mut self) {
        self.levels.truncate(1);
        loop {
            let prev = &self.levels[self.levels.len() - 1];
            if prev.width == 1 && prev.height == 1 {
                break;
            }
            let (w, h) = ((prev.width / 2).max(1), (prev.height / 2).max(1));
            let mut texels = Vec::with_capacity(w as usize * h as usize);
            for y in 0..h {
                for x in 0..w {
                    let xs = [(2 * x).min(prev.width - 1), (2 * x + 1).min(prev.width - 1)];
                    let ys = [
                        (2 * y).min(prev.height - 1),
                        (2 * y + 1).min(prev.height - 1),
                    ];
                    let mut acc = [0.0f32; 4];
                    for &yy in &ys {
                        for &xx in &xs {
                            let t = prev.texels[(yy * prev.width + xx) as usize];
                            for c in 0..4 {
                                acc[c] += t[c] * 0.25;
                            }
                        }
                    }
                    texels.push(acc);
                }
            }
            self.levels.push(Level {
                width: w,
                height: h,
                texels,
            });
        }
    }

    /// Number of mip levels.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Size of a level, or `None` when it does not exist.
    pub fn level_size(&self, level: usize) -> Option<(u32, u32)> {
        self.levels.get(level).map(|l| (l.width, l.height))
    }

    /// Texel `(x, y)` of `level` after applying the wrap modes (level clamped to range).
    #[inline]
    pub fn fetch(&self, level: usize, x: i64, y: i64, wu: Wrap, wv: Wrap) -> [f32; 4] {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let xi = wrap_coord(x, l.width, wu);
        let yi = wrap_coord(y, l.height, wv);
        l.texels[(yi * l.width + xi) as usize]
    }

    #[inline]
    fn sample_level(&self, level: usize, uv: [f32; 2], filter: Filter, s: &Sampler) -> [f32; 4] {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let u = uv[0] * l.width as f32;
        let v = uv[1] * l.height as f32;
        match filter {
            Filter::Nearest => self.fetch(
                level,
                u.floor() as i64,
                v.floor() as i64,
                s.wrap_u,
                s.wrap_v,
            ),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (x0, y0) = (u.floor(), v.floor());
                let (a, b) = (u - x0, v - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let t00 = self.fetch(level, x0, y0, s.wrap_u, s.wrap_v);
                let t10 = self.fetch(level, x0 + 1, y0, s.wrap_u, s.wrap_v);
                let t01 = self.fetch(level, x0, y0 + 1, s.wrap_u, s.wrap_v);
                let t11 = self.fetch(level, x0 + 1, y0 + 1, s.wrap_u, s.wrap_v);
                lerp4(lerp4(t00, t10, a), lerp4(t01, t11, a), b)
            }
        }
    }

    /// Samples at normalised `uv` with an explicit level of detail.
    pub fn sample_lod(&self, uv: [f32; 2], lod: f32, s: &Sampler) -> [f32; 4] {
        if !uv[0].is_finite() || !uv[1].is_finite() {
            return [0.0; 4];
        }
        let lod = if lod.is_nan() { 0.0 } else { lod };
        if lod <= 0.0 {
            return self.sample_level(0, uv, s.mag, s);
        }
        let max = (self.levels.len() - 1) as f32;
        let lod = lod.min(max);
        match s.mipmap {
            Filter::Nearest => {
                // Vulkan: level = ceil(lod + 0.5) - 1 for nearest mipmapping.
                let level = ((lod + 0.5).ceil() - 1.0).max(0.0) as usize;
                self.sample_level(level, uv, s.min, s)
            }
            Filter::Linear => {
                let l0 = lod.floor();
                let a = self.sample_level(l0 as usize, uv, s.min, s);
                let b = self.sample_level((l0 as usize + 1).min(max as usize), uv, s.min, s);
                lerp4(a, b, lod - l0)
            }
        }
    }

    /// Samples level 0 (magnification filter).
    pub fn sample(&self, uv: [f32; 2], s: &Sampler) -> [f32; 4] {
        self.sample_lod(uv, 0.0, s)
    }

    /// Samples with the level of detail derived from uv derivatives per pixel:
    /// `lod = log2(max(|d(uv)/dx|, |d(uv)/dy|) * size)`.
    pub fn sample_grad(&self, uv: [f32; 2], ddx: [f32; 2], ddy: [f32; 2], s: &Sampler) -> [f32; 4] {
        let l = &self.levels[0];
        let (w, h) = (l.width as f32, l.height as f32);
        let rx = ((ddx[0] * w).powi(2) + (ddx[1] * h).powi(2)).sqrt();
        let ry = ((ddy[0] * w).powi(2) + (ddy[1] * h).powi(2)).sqrt();
        let rho = rx.max(ry);
        let lod = if rho > 0.0 {
            rho.log2()
        } else {
            f32::NEG_INFINITY
        };
        self.sample_lod(uv, lod, s)
    }
}

/// Cube map faces in Vulkan order: +X, -X, +Y, -Y, +Z, -Z.
#[derive(Debug, Clone)]
pub struct CubeMap {
    faces: [Texture2D; 6],
}

/// Face index and face uv for a direction, per the Vulkan cube map selection table.
/// Returns `None` for the zero or a non-finite vector.
pub fn cube_face_uv(d: [f32; 3]) -> Option<(usize, [f32; 2])> {
    let [x, y, z] = d;
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if x >= 0.0 {
            (0, -z, -y, ax)
        } else {
            (1, z, -y, ax)
        }
    } else if ay >= az {
        if y >= 0.0 {
            (2, x, z, ay)
        } else {
            (3, x, -z, ay)
        }
    } else if z >= 0.0 {
        (4, x, -y, az)
    } else {
        (5, -x, -y, az)
    };
    if ma == 0.0 {
        return None;
    }
    Some((face, [0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)]))
}

impl CubeMap {
    /// Creates a cube map from six square faces of equal size.
    pub fn new(faces: [Texture2D; 6]) -> Result<CubeMap, Error> {
        let s = faces[0].level_size(0);
        if faces.iter().any(|f| f.level_size(0) != s) {
            return Err(Error::BadTexture("cube faces differ in size"));
        }
        if s.is_some_and(|(w, h)| w != h) {
            return Err(Error::BadTexture("cube faces are not square"));
        }
        Ok(CubeMap { faces })
    }

    /// Samples in direction `d` at `lod` (edges clamp within the face, no seamless
    /// filtering across faces).
    pub fn sample_lod(&self, d: [f32; 3], lod: f32, s: &Sampler) -> [f32; 4] {
        match cube_face_uv(d) {
            Some((face, uv)) => {
                let s = Sampler {
                    wrap_u: Wrap::ClampToEdge,
                    wrap_v: Wrap::ClampToEdge,
                    ..*s
                };
                self.faces[face].sample_lod(uv, lod, &s)
            }
            None => [0.0; 4],
        }
    }

    /// Samples level 0 in direction `d`.
    pub fn sample(&self, d: [f32; 3], s: &Sampler) -> [f32; 4] {
        self.sample_lod(d, 0.0, s)
    }
}

/// Face index and face coordinates (s, t) of direction `d` as llvmpipe computes them
/// (`lp_bld_sample.c`, `lp_build_cube_lookup`, implicit-LOD path), which differs from
/// [`cube_face_uv`] on ties and in rounding:
/// - the major axis: z when `|z| >= max(|x|, |y|)`, else x when `|x| > |y|`, else y
///   (ties go to z over y over x);
/// - the face is the axis's positive face plus the sign *bit* of the major coordinate
///   (so -0.0 picks the negative face);
/// - (sc, tc) per the specification's table, sign flips done exactly on the bits;
/// - `ima = 0.5 / |ma|` (a true f32 division; 0 when `|ma|` is 0), then
///   `s = sc * ima + 0.5` and `t = tc * ima + 0.5`, each a separate rounded f32 operation.
///
/// Measured against lavapipe by `tests/tests/cube_sampling.rs`.
pub fn cube_face_lavapipe(d: [f32; 3]) -> (usize, [f32; 2]) {
    let [x, y, z] = d;
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    // llvmpipe's max(as, at): the larger, with as on a tie or NaN (x86 maxps order
    // does not matter for non-NaN equal values).
    let max_xy = if ax > ay { ax } else { ay };
    let (base, ma, sc, tc) = if az >= max_xy {
        (4, z, if z.is_sign_negative() { -x } else { x }, -y)
    } else if ax > ay {
        (0, x, if x.is_sign_negative() { z } else { -z }, -y)
    } else {
        (2, y, x, if y.is_sign_negative() { -z } else { z })
    };
    let face = base + ma.is_sign_negative() as usize;
    let am = ma.abs();
    let ima = if am > 0.0 { 0.5 / am } else { 0.0 };
    (face, [sc * ima + 0.5, tc * ima + 0.5])
}

/// The texel lavapipe's NEAREST cube sampling reads for direction `d` on faces of
/// `size` x `size` texels: (face, column, row), from [`cube_face_lavapipe`] and
/// [`nearest_index_lavapipe`] with CLAMP_TO_EDGE (row 0 is t = 0, the face image's
/// first row).
pub fn cube_texel_nearest_lavapipe(d: [f32; 3], size: u32) -> (usize, u32, u32) {
    let (face, [s, t]) = cube_face_lavapipe(d);
    (
        face,
        nearest_index_lavapipe(s, size, Wrap::ClampToEdge),
        nearest_index_lavapipe(t, size, Wrap::ClampToEdge),
    )
}

impl CubeMap {
    /// Level 0 sampled with a NEAREST filter in direction `d` exactly as lavapipe does
    /// ([`cube_texel_nearest_lavapipe`]).
    pub fn sample_nearest_lavapipe(&self, d: [f32; 3]) -> [f32; 4] {
        let size = self.faces[0].level_size(0).map_or(1, |s| s.0);
        let (face, x, y) = cube_texel_nearest_lavapipe(d, size);
        self.faces[face].fetch(0, x as i64, y as i64, Wrap::ClampToEdge, Wrap::ClampToEdge)
    }
}

/// Whether `n` is a power of two (llvmpipe's `pot_width` / `pot_height` sampler keys).
#[inline(always)]
fn is_pot(n: u32) -> bool {
    n.is_power_of_two()
}

/// llvmpipe's nearest-texel index along one axis of a normalised coordinate, for
/// `size` texels (`lp_bld_sample_soa.c`, `lp_build_sample_wrap_nearest`):
/// - REPEAT, power-of-two size: `floor(u * size) & (size - 1)`;
/// - REPEAT, other sizes: `trunc(min(u - floor(u), 1 - 2^-24) * size)` (the fraction is
///   `lp_build_fract_safe`), clamped to `size - 1`;
/// - CLAMP_TO_EDGE: `floor(u * size)` clamped to `[0, size - 1]`;
/// - MIRRORED_REPEAT: `m = |2 * (u/2 - round_even(u/2))|` (`lp_build_coord_mirror`), then
///   `trunc(m * size)` clamped to `size - 1`.
///
/// Every product is a rounded f32 operation; NaN coordinates give texel 0.
#[inline(always)]
pub fn nearest_index_lavapipe(u: f32, size: u32, wrap: Wrap) -> u32 {
    let n = size as f32;
    let last = size as i64 - 1;
    let i = match wrap {
        Wrap::Repeat if is_pot(size) => ((u * n).floor() as i64) & last,
        Wrap::Repeat => {
            let f = (u - u.floor()).min(1.0 - f32::EPSILON / 2.0);
            ((f * n) as i64).min(last)
        }
        Wrap::ClampToEdge => ((u * n).floor() as i64).clamp(0, last),
        Wrap::MirroredRepeat => {
            let h = u * 0.5;
            let f = h - h.round_ties_even();
            let m = (f + f).abs();
            ((m * n) as i64).min(last)
        }
    };
    i.max(0) as u32
}

/// llvmpipe's bilinear position along one axis in 8-bit fixed point
/// (`lp_bld_sample_aos.c`, `lp_build_sample_image_linear`): `s = round_even(u * size *
/// 256) - 128`; texels `s >> 8` and `(s >> 8) + 1` (then wrapped), weight `s & 255`.
#[inline(always)]
fn linear_axis_lavapipe(u: f32, size: u32, wrap: Wrap) -> (u32, u32, i32) {
    let s = ((u * size as f32) * 256.0).round_ties_even() as i64 - 128;
    let i0 = s >> 8;
    let w = (s & 255) as i32;
    (
        wrap_coord(i0, size, wrap),
        wrap_coord(i0 + 1, size, wrap),
        w,
    )
}

/// llvmpipe's 8-bit lerp with pre-scaled weights (`lp_build_lerp`,
/// `LP_BLD_LERP_PRESCALED_WEIGHTS`, rounding `pmulhrsw` on SSSE3 hosts):
/// `v0 + ((w * (v1 - v0) + 128) >> 8)` with an arithmetic shift.
#[inline(always)]
fn lerp_u8_prescaled(w: i32, v0: u8, v1: u8) -> u8 {
    (v0 as i32 + ((w * (v1 as i32 - v0 as i32) + 128) >> 8)) as u8
}

impl Texture2D {
    /// The texel `(x, y)` of level 0 that lavapipe's NEAREST filter picks at `uv`
    /// (single level, normalised coordinates); see [`nearest_index_lavapipe`].
    #[inline]
    pub fn nearest_texel_lavapipe(&self, uv: [f32; 2], wrap_u: Wrap, wrap_v: Wrap) -> (u32, u32) {
        let l = &self.levels[0];
        (
            nearest_index_lavapipe(uv[0], l.width, wrap_u),
            nearest_index_lavapipe(uv[1], l.height, wrap_v),
        )
    }

    /// `texture(sampler2D, uv)` with NEAREST filters on level 0, picking the same texel
    /// as lavapipe bit for bit ([`Texture2D::nearest_texel_lavapipe`]).
    #[inline]
    pub fn sample_nearest_lavapipe(&self, uv: [f32; 2], wrap_u: Wrap, wrap_v: Wrap) -> [f32; 4] {
        let (x, y) = self.nearest_texel_lavapipe(uv, wrap_u, wrap_v);
        let l = &self.levels[0];
        l.texels[(y * l.width + x) as usize]
    }

    /// `texture(sampler2D, uv)` with LINEAR filters on level 0 of an 8-bit unorm texture
    /// (texels made with [`Texture2D::from_rgba8`]), as llvmpipe filters it: 8-bit
    /// fixed-point weights (`linear_axis_lavapipe`) and two levels of
    /// `lerp_u8_prescaled` (first along u, then v). Returns the filtered unorm8 value
    /// (lavapipe returns it to the shader as `k * (1/255)`).
    #[inline]
    pub fn sample_bilinear_unorm8_lavapipe(
        &self,
        uv: [f32; 2],
        wrap_u: Wrap,
        wrap_v: Wrap,
    ) -> [u8; 4] {
        let l = &self.levels[0];
        let (x0, x1, wx) = linear_axis_lavapipe(uv[0], l.width, wrap_u);
        let (y0, y1, wy) = linear_axis_lavapipe(uv[1], l.height, wrap_v);
        let t = |x: u32, y: u32| {
            l.texels[(y * l.width + x) as usize].map(crate::color::float_to_unorm8)
        };
        let (t00, t10, t01, t11) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
        [0, 1, 2, 3].map(|c| {
            let top = lerp_u8_prescaled(wx, t00[c], t10[c]);
            let bottom = lerp_u8_prescaled(wx, t01[c], t11[c]);
            lerp_u8_prescaled(wy, top, bottom)
        })
    }
}

/// One level of an RGBA8 mip chain: width, height and row-major texels.
pub type Rgba8Level = (u32, u32, Vec<[u8; 4]>);

/// Round-half-to-even of the rational `num / den` (`den > 0`, `num >= 0`).
fn div_round_even(num: i64, den: i64) -> i64 {
    let (q, r) = (num / den, num % den);
    match (2 * r).cmp(&den) {
        std::cmp::Ordering::Less => q,
        std::cmp::Ordering::Greater => q + 1,
        std::cmp::Ordering::Equal => q + (q & 1),
    }
}

/// The 8-bit fixed-point source position of destination texel `x` when lavapipe's blit
/// scales `src` texels onto `dst` with a LINEAR filter: the blitter samples at the
/// destination pixel centre mapped to normalised source coordinates,
/// `u = (x + 0.5) / dst`, and llvmpipe's 8-bit filter takes
/// `s = round_even(u * src * 256) - 128` (`linear_axis_lavapipe`), here evaluated
/// exactly. Returns the two texels (clamped to the edge) and the weight.
fn blit_axis_unorm8(x: u32, src: u32, dst: u32) -> (u32, u32, i32) {
    let s = div_round_even((2 * x as i64 + 1) * src as i64 * 128, dst as i64) - 128;
    let i0 = s >> 8;
    let w = (s & 255) as i32;
    (
        wrap_coord(i0, src, Wrap::ClampToEdge),
        wrap_coord(i0 + 1, src, Wrap::ClampToEdge),
        w,
    )
}

/// The float source position of destination texel `x` for the blit of an sRGB image
/// (llvmpipe's float filter: `u * src - 0.5`, its floor and fraction).
fn blit_axis_float(x: u32, src: u32, dst: u32) -> (u32, u32, f32) {
    let u = (2 * x + 1) as f32 / (2 * dst) as f32;
    let c = (u * src as f32).min(src as f32) - 0.5;
    let f = c.floor();
    let i0 = f as i64;
    (
        wrap_coord(i0, src, Wrap::ClampToEdge),
        wrap_coord(i0 + 1, src, Wrap::ClampToEdge),
        c - f,
    )
}

/// llvmpipe's float lerp (`lp_build_lerp` on floats): `fma(w, b - a, a)`
/// (`lp_build_mad`, `llvm.fmuladd`, fused on FMA hosts).
#[inline(always)]
fn lerp_f32(w: f32, a: f32, b: f32) -> f32 {
    w.mul_add(b - a, a)
}

/// One `vkCmdBlitImage` LINEAR downsample of an RGBA8 level to `(dw, dh)` as lavapipe
/// computes it. `R8G8B8A8_UNORM` filters in 8-bit fixed point (llvmpipe's AoS path,
/// `lerp_u8_prescaled` along x then y); `R8G8B8A8_SRGB` decodes the four texels to
/// float (`gpu_math::srgb8_to_linear`), filters in float and stores through the sRGB
/// encode of a colour attachment (`gpu_math::linear_to_srgb8_x4`, with the host's `rsqrtps`;
/// alpha `round(x * 255)`).
pub fn blit_level_lavapipe(
    sw: u32,
    sh: u32,
    src: &[[u8; 4]],
    dw: u32,
    dh: u32,
    srgb: bool,
) -> Vec<[u8; 4]> {
    let t = |x: u32, y: u32| src[(y * sw + x) as usize];
    let mut out = Vec::with_capacity(dw as usize * dh as usize);
    for y in 0..dh {
        for x in 0..dw {
            if srgb {
                let (x0, x1, fx) = blit_axis_float(x, sw, dw);
                let (y0, y1, fy) = blit_axis_float(y, sh, dh);
                let dec = |p: [u8; 4]| {
                    [
                        crate::gpu_math::srgb8_to_linear(p[0]),
                        crate::gpu_math::srgb8_to_linear(p[1]),
                        crate::gpu_math::srgb8_to_linear(p[2]),
                        crate::color::unorm8_to_float(p[3]),
                    ]
                };
                let (t00, t10, t01, t11) = (
                    dec(t(x0, y0)),
                    dec(t(x1, y0)),
                    dec(t(x0, y1)),
                    dec(t(x1, y1)),
                );
                let v = [0, 1, 2, 3].map(|c| {
                    let top = lerp_f32(fx, t00[c], t10[c]);
                    let bottom = lerp_f32(fx, t01[c], t11[c]);
                    lerp_f32(fy, top, bottom)
                });
                let mut p = crate::gpu_math::linear_to_srgb8_x4([v[0], v[1], v[2], 0.0]);
                p[3] = crate::color::float_to_unorm8(v[3]);
                out.push(p);
            } else {
                let (x0, x1, wx) = blit_axis_unorm8(x, sw, dw);
                let (y0, y1, wy) = blit_axis_unorm8(y, sh, dh);
                let (t00, t10, t01, t11) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
                out.push([0, 1, 2, 3].map(|c| {
                    let top = lerp_u8_prescaled(wx, t00[c], t10[c]);
                    let bottom = lerp_u8_prescaled(wx, t01[c], t11[c]);
                    lerp_u8_prescaled(wy, top, bottom)
                }));
            }
        }
    }
    out
}

/// The full mip chain (level 0 first, down to 1x1) that `engine::scene::gpu::upload_texture`
/// makes on lavapipe: each level blitted with a LINEAR filter from the one above
/// ([`blit_level_lavapipe`]).
pub fn mip_chain_blit_lavapipe(
    width: u32,
    height: u32,
    texels: &[[u8; 4]],
    srgb: bool,
) -> Vec<Rgba8Level> {
    let mut levels = vec![(width, height, texels.to_vec())];
    loop {
        let (w, h, t) = &levels[levels.len() - 1];
        if *w == 1 && *h == 1 {
            break;
        }
        let (dw, dh) = ((w / 2).max(1), (h / 2).max(1));
        let next = blit_level_lavapipe(*w, *h, t, dw, dh, srgb);
        levels.push((dw, dh, next));
    }
    levels
}

/// The level of detail llvmpipe selects for one 2x2 quad from its implicit derivatives
/// (`lp_bld_sample.c`: `lp_build_rho`, `lp_build_lod_selector`,
/// `lp_build_linear_mip_levels` / `lp_build_nearest_mip_level`), with Mesa's default
/// `GALLIVM_PERF` (no brilinear, no rho approximation), no LOD bias and
/// `minLod = 0`, `maxLod >= levels - 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LodLavapipe {
    /// First (finer) level sampled.
    pub level0: usize,
    /// Second level (LINEAR mipmap filter; equal to `level0` otherwise).
    pub level1: usize,
    /// Fraction between the levels (0 when clamped or for NEAREST mipmapping).
    pub fpart: f32,
    /// Whether the texture is minified (`lod > 0`): the min filter applies, else mag.
    pub minified: bool,
}

/// `rho^2` of a quad: the derivatives scaled by the level-0 size,
/// `max((dsdx*w)^2 + (dtdx*h)^2, (dsdy*w)^2 + (dtdy*h)^2)`, every operation rounded.
#[inline(always)]
fn rho2_lavapipe(ddx: [f32; 2], ddy: [f32; 2], w: f32, h: f32) -> f32 {
    let (sx, sy, tx, ty) = (ddx[0] * w, ddy[0] * w, ddx[1] * h, ddy[1] * h);
    let rx = sx * sx + tx * tx;
    let ry = sy * sy + ty * ty;
    crate::gpu_math::max(rx, ry)
}

/// gallivm's `lp_build_fast_log2`: `(exponent - 1) + mantissa` with the mantissa in
/// `[1, 2)`, a piecewise linear log2 that is exact at powers of two.
#[inline(always)]
pub fn fast_log2_lavapipe(x: f32) -> f32 {
    let b = x.to_bits();
    let e = ((b >> 23) & 0xff) as i32 - 127;
    let m = f32::from_bits((b & 0x007f_ffff) | 0x3f80_0000);
    (e - 1) as f32 + m
}

/// llvmpipe's LOD for a quad with implicit derivatives `ddx`, `ddy` (of the normalised
/// coordinates) on a texture whose level 0 is `w` x `h` with `levels` levels.
/// - LINEAR mipmap filter: `lod = 0.5 * fast_log2(rho^2)` ([`fast_log2_lavapipe`]),
///   `level0 = floor(lod)`, fraction `lod - floor(lod)`; below level 0 or at/after the
///   last level both levels clamp and the fraction becomes 0.
/// - NEAREST mipmap filter: `level = (exponent(rho^2) + 1) >> 1`
///   (`lp_build_ilog2_sqrt`, round-to-nearest of log2(rho)), clamped.
///
/// `minified` is `lod > 0` (equivalently `rho^2 > 1`).
#[inline(always)]
pub fn lod_lavapipe(
    ddx: [f32; 2],
    ddy: [f32; 2],
    w: u32,
    h: u32,
    levels: usize,
    mipmap: Filter,
) -> LodLavapipe {
    let rho2 = rho2_lavapipe(ddx, ddy, w as f32, h as f32);
    let last = levels as i32 - 1;
    match mipmap {
        Filter::Nearest => {
            let e = ((rho2.to_bits() >> 23) & 0xff) as i32 - 127;
            let level = ((e + 1) >> 1).clamp(0, last) as usize;
            LodLavapipe {
                level0: level,
                level1: level,
                fpart: 0.0,
                minified: rho2 > 1.0,
            }
        }
        Filter::Linear => {
            let lod = fast_log2_lavapipe(rho2) * 0.5;
            let ip = lod.floor();
            let (mut l0, mut fpart) = (ip as i32, lod - ip);
            let mut l1 = l0 + 1;
            if l0 < 0 {
                (l0, l1, fpart) = (0, 0, 0.0);
            }
            if l0 >= last {
                (l0, l1, fpart) = (last, last, 0.0);
            }
            LodLavapipe {
                level0: l0 as usize,
                level1: l1 as usize,
                fpart,
                minified: lod > 0.0,
            }
        }
    }
}

/// llvmpipe's float bilinear position along one axis (`lp_bld_sample_soa.c`,
/// `lp_build_sample_wrap_linear`), used for formats that do not fit 8-bit unorm
/// filtering (sRGB): REPEAT `u * size - 0.5` (floor, fraction, wrapped texels);
/// CLAMP_TO_EDGE `max(min(u * size, size) - 0.5, 0)` and the second texel clamped.
/// Non-power-of-two REPEAT and MIRRORED_REPEAT are approximated with the same rule.
#[inline(always)]
fn linear_axis_float_lavapipe(u: f32, size: u32, wrap: Wrap) -> (u32, u32, f32) {
    let n = size as f32;
    let c = match wrap {
        Wrap::ClampToEdge => crate::gpu_math::max(u * n, 0.0).min(n) - 0.5,
        _ => u * n - 0.5,
    };
    let c = if wrap == Wrap::ClampToEdge {
        c.max(0.0)
    } else {
        c
    };
    let f = c.floor();
    let i0 = f as i64;
    (
        wrap_coord(i0, size, wrap),
        wrap_coord(i0 + 1, size, wrap),
        c - f,
    )
}

impl Texture2D {
    /// Replaces the mip chain with the one lavapipe's `vkCmdBlitImage` LINEAR
    /// downsampling makes from level 0 ([`mip_chain_blit_lavapipe`]); the texels must be
    /// RGBA8 values as [`Texture2D::from_rgba8`] stores them (`srgb`: the image format is
    /// `R8G8B8A8_SRGB`, its texels still stored encoded).
    pub fn generate_mipmaps_blit_lavapipe(&mut self, srgb: bool) {
        let l = &self.levels[0];
        let texels: Vec<[u8; 4]> = l
            .texels
            .iter()
            .map(|t| t.map(crate::color::float_to_unorm8))
            .collect();
        let chain = mip_chain_blit_lavapipe(l.width, l.height, &texels, srgb);
        self.levels = chain
            .into_iter()
            .map(|(width, height, t)| Level {
                width,
                height,
                texels: t
                    .iter()
                    .map(|p| p.map(crate::color::unorm8_to_float))
                    .collect(),
            })
            .collect();
    }

    #[inline(always)]
    fn texel_u8(&self, level: usize, x: u32, y: u32) -> [u8; 4] {
        let l = &self.levels[level];
        l.texels[(y * l.width + x) as usize].map(crate::color::float_to_unorm8)
    }

    /// One level filtered in llvmpipe's 8-bit AoS path.
    #[inline(always)]
    fn filter_level_u8(&self, level: usize, uv: [f32; 2], filter: Filter, s: &Sampler) -> [u8; 4] {
        let l = &self.levels[level];
        match filter {
            Filter::Nearest => self.texel_u8(
                level,
                nearest_index_lavapipe(uv[0], l.width, s.wrap_u),
                nearest_index_lavapipe(uv[1], l.height, s.wrap_v),
            ),
            Filter::Linear => {
                let (x0, x1, wx) = linear_axis_lavapipe(uv[0], l.width, s.wrap_u);
                let (y0, y1, wy) = linear_axis_lavapipe(uv[1], l.height, s.wrap_v);
                let t = |x, y| self.texel_u8(level, x, y);
                let (t00, t10, t01, t11) = (t(x0, y0), t(x1, y0), t(x0, y1), t(x1, y1));
                [0, 1, 2, 3].map(|c| {
                    let top = lerp_u8_prescaled(wx, t00[c], t10[c]);
                    let bottom = lerp_u8_prescaled(wx, t01[c], t11[c]);
                    lerp_u8_prescaled(wy, top, bottom)
                })
            }
        }
    }

    /// One level filtered in llvmpipe's float SoA path (sRGB textures, and unorm ones
    /// with MIRRORED_REPEAT, which the 8-bit path does not handle): texels
    /// decoded first (`gpu_math::srgb8_to_linear`, alpha `k / 255`), then lerped
    /// (fused, `lp_build_lerp`).
    #[inline(always)]
    fn filter_level_float(
        &self,
        level: usize,
        uv: [f32; 2],
        filter: Filter,
        s: &Sampler,
        srgb: bool,
    ) -> [f32; 4] {
        let l = &self.levels[level];
        let dec = |x: u32, y: u32| {
            let p = self.texel_u8(level, x, y);
            if !srgb {
                return p.map(crate::color::unorm8_to_float);
            }
            let t = crate::gpu_math::srgb8_to_linear_table();
            [
                t[p[0] as usize],
                t[p[1] as usize],
                t[p[2] as usize],
                crate::color::unorm8_to_float(p[3]),
            ]
        };
        match filter {
            Filter::Nearest => dec(
                nearest_index_lavapipe(uv[0], l.width, s.wrap_u),
                nearest_index_lavapipe(uv[1], l.height, s.wrap_v),
            ),
            Filter::Linear => {
                let (x0, x1, wx) = linear_axis_float_lavapipe(uv[0], l.width, s.wrap_u);
                let (y0, y1, wy) = linear_axis_float_lavapipe(uv[1], l.height, s.wrap_v);
                let (t00, t10, t01, t11) = (dec(x0, y0), dec(x1, y0), dec(x0, y1), dec(x1, y1));
                [0, 1, 2, 3].map(|c| {
                    let top = lerp_f32(wx, t00[c], t10[c]);
                    let bottom = lerp_f32(wx, t01[c], t11[c]);
                    lerp_f32(wy, top, bottom)
                })
            }
        }
    }

    /// `texture(sampler2D, uv)` in a fragment shader as lavapipe evaluates it, with the
    /// quad's implicit derivatives `ddx` (top-left to top-right pixel) and `ddy` (top-left
    /// to bottom-left): LOD per quad ([`lod_lavapipe`]), min or mag filter by
    /// `lod > 0`, then
    /// - unorm8 (`srgb == false`): each level filtered in 8-bit fixed point (as
    ///   [`Texture2D::sample_bilinear_unorm8_lavapipe`]) and the levels lerped with the
    ///   weight `trunc(fraction * 256)` (`lerp_u8_prescaled`), returned as `k / 255`;
    /// - sRGB8: texels decoded to float before filtering, float lerps (fused), float
    ///   level weight (likewise unorm8 with MIRRORED_REPEAT, llvmpipe's float path, whose
    ///   texel positions are approximated here).
    ///
    /// `mipmapped == false` is a sampler whose LOD is clamped to 0 (the engine's samplers
    /// without a mipmap filter): level 0 with the mag filter. Texels must be RGBA8 values
    /// ([`Texture2D::from_rgba8`], levels from
    /// [`Texture2D::generate_mipmaps_blit_lavapipe`] or uploaded alike).
    #[inline(always)]
    pub fn sample_implicit_lavapipe(
        &self,
        uv: [f32; 2],
        ddx: [f32; 2],
        ddy: [f32; 2],
        s: &Sampler,
        srgb: bool,
        mipmapped: bool,
    ) -> [f32; 4] {
        let l0 = &self.levels[0];
        let (filter, lod) = if mipmapped {
            let lod = lod_lavapipe(ddx, ddy, l0.width, l0.height, self.levels.len(), s.mipmap);
            if s.min == s.mag || lod.minified {
                (s.min, lod)
            } else {
                let level0 = lod.level0;
                (
                    s.mag,
                    LodLavapipe {
                        level0,
                        level1: level0,
                        fpart: 0.0,
                        minified: false,
                    },
                )
            }
        } else {
            let lod = LodLavapipe {
                level0: 0,
                level1: 0,
                fpart: 0.0,
                minified: false,
            };
            (s.mag, lod)
        };
        let mirrored = s.wrap_u == Wrap::MirroredRepeat || s.wrap_v == Wrap::MirroredRepeat;
        if srgb || mirrored {
            let c0 = self.filter_level_float(lod.level0, uv, filter, s, srgb);
            if lod.fpart > 0.0 {
                let c1 = self.filter_level_float(lod.level1, uv, filter, s, srgb);
                [0, 1, 2, 3].map(|c| lerp_f32(lod.fpart, c0[c], c1[c]))
            } else {
                c0
            }
        } else {
            let mut k = self.filter_level_u8(lod.level0, uv, filter, s);
            let w = (lod.fpart * 256.0) as i32;
            if w > 0 {
                let k1 = self.filter_level_u8(lod.level1, uv, filter, s);
                k = [0, 1, 2, 3].map(|c| lerp_u8_prescaled(w, k[c], k1[c]));
            }
            k.map(crate::color::unorm8_to_float)
        }
    }
}

impl Texture2D {
    /// Replaces the mip chain with explicit RGBA8 levels (level 0 first, each
    /// `max(1, size >> level)`; `levels[0]` replaces level 0 too).
    pub fn set_levels_rgba8(&mut self, levels: &[Rgba8Level]) -> Result<(), Error> {
        let (w, h) = (levels[0].0, levels[0].1);
        let mut out = Vec::with_capacity(levels.len());
        for (m, (lw, lh, t)) in levels.iter().enumerate() {
            if (*lw, *lh) != ((w >> m).max(1), (h >> m).max(1)) || t.len() != (*lw * *lh) as usize {
                return Err(Error::BadTexture("mip level size does not match"));
            }
            out.push(Level {
                width: *lw,
                height: *lh,
                texels: t
                    .iter()
                    .map(|p| p.map(crate::color::unorm8_to_float))
                    .collect(),
            });
        }
        self.levels = out;
        Ok(())
    }
}
