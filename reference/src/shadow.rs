//! Depth-comparison ("shadow") sampling as lavapipe does it: GLSL
//! `texture(sampler2DShadow, vec3(uv, ref))` with a comparison sampler
//! (`compareEnable`), one mip level, `NEAREST` or `LINEAR` filtering and
//! `CLAMP_TO_EDGE` / `CLAMP_TO_BORDER` addressing.
//!
//! Reproduced from llvmpipe's SoA sampler (`gallivm/lp_bld_sample_soa.c`:
//! `lp_build_sample_wrap_nearest`, `lp_build_sample_wrap_linear`,
//! `lp_build_sample_image_nearest`, `lp_build_sample_image_linear`,
//! `lp_build_sample_comparefunc`, `lp_build_masklerp`; `lp_bld_sample.c`:
//! `lp_build_sample_common` for the reference clamp) and measured bit for bit on
//! lavapipe 22.3.6 by `tests/tests/shadow_sampling.rs`:
//!
//! - **Reference value.** Clamped to `[0, 1]` only when the depth format is unorm
//!   (`D16_UNORM`), as `max(min(ref, 1), 0)` with x86 `minps`/`maxps` semantics (a NaN
//!   reference becomes 1). `D32_SFLOAT` compares the raw reference, so references
//!   outside `[0, 1]` behave as floats do.
//! - **Comparison.** `ref OP texel` (`VkCompareOp` order: the reference on the left), ordered
//!   for every operator except `NOT_EQUAL`, which is unordered, exactly Rust's `f32`
//!   operators ([`CompareOp::test`]). llvmpipe runs with denormals-are-zero, so denormal
//!   references and texels compare as zero.
//! - **NEAREST.** `CLAMP_TO_EDGE`: `trunc(u * size)` (x86 `cvttps2dq`: NaN and
//!   `|x| >= 2^31` become `i32::MIN`), clamped to `[0, size - 1]`; so NaN and huge
//!   positive coordinates pick texel 0. `CLAMP_TO_BORDER`: `floor(u * size)` converted
//!   alike; outside `[0, size)` reads the border. Result `1.0` or `0.0`.
//! - **LINEAR (2x2 PCF).** Per axis, `CLAMP_TO_EDGE`: `c = min(u * size, size)` (NaN
//!   becomes `size`), `c = max(c - 0.5, 0)`, `i0 = trunc(c)`, `w = c - i0`,
//!   `i1 = min(i0 + 1, size - 1)`. `CLAMP_TO_BORDER`: `c = u * size - 0.5`,
//!   `i0 = floor(c)`, `w = c - floor(c)`, `i1 = i0 + 1`, taps outside the image read
//!   the border. Each of the four texels is compared first, then the pass masks are
//!   filtered: along u `(m1 ? w_u : 0) + (m0 ? 1 - w_u : 0)` (rounded f32 add and
//!   subtract) for the top and bottom rows, then along v the float lerp
//!   `fma(w_v, bottom - top, top)`, fused (`lp_build_lerp` → `llvm.fmuladd`, an FMA
//!   on this host). The result is therefore not always a multiple of 1/4 and may differ
//!   from the unfused `top + w * (bottom - top)` in the last bit.
//! - **D16 texels** are converted to float as `(k as f32) * f32(1 / 65535)`
//!   (`lp_build_unsigned_norm_to_float`, one rounded multiply), see [`d16_to_float_lavapipe`].
//!
//! ```
//! use reference::shadow::{DepthTexture, ShadowSampler};
//! let tex = DepthTexture::new(2, 1, vec![0.25, 0.75]).unwrap();
//! let s = ShadowSampler::default(); // LINEAR, LESS_OR_EQUAL, CLAMP_TO_EDGE
//! // Halfway between the texel centres: the first texel fails (0.5 > 0.25), the second passes.
//! assert_eq!(tex.sample_compare_lavapipe([0.5, 0.5], 0.5, &s), 0.5);
//! ```

use crate::texture::Filter;
use crate::{CompareOp, Error};

/// Largest accepted width or height (lavapipe's `maxImageDimension2D` is 16384).
pub const MAX_DEPTH_TEXTURE_SIZE: u32 = 16384;

/// `VkBorderColor` for a depth texture: the depth the border reads as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BorderColor {
    /// `FLOAT_TRANSPARENT_BLACK`: depth 0.
    TransparentBlack,
    /// `FLOAT_OPAQUE_BLACK`: depth 0.
    OpaqueBlack,
    /// `FLOAT_OPAQUE_WHITE`: depth 1 (the usual choice for shadow maps: outside is lit
    /// with `LESS_OR_EQUAL`).
    #[default]
    OpaqueWhite,
}

impl BorderColor {
    /// The border's depth value.
    pub fn depth(self) -> f32 {
        match self {
            BorderColor::TransparentBlack | BorderColor::OpaqueBlack => 0.0,
            BorderColor::OpaqueWhite => 1.0,
        }
    }
}

/// Address mode of a shadow sampler along one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ShadowWrap {
    /// `CLAMP_TO_EDGE`.
    #[default]
    ClampToEdge,
    /// `CLAMP_TO_BORDER` with the given border colour.
    ClampToBorder(BorderColor),
}

/// A comparison sampler (`compareEnable = VK_TRUE`, one level, `minFilter == magFilter`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadowSampler {
    /// Filter (min and mag alike).
    pub filter: Filter,
    /// `compareOp`: a texel passes when `ref OP texel`.
    pub compare: CompareOp,
    /// Address mode along u.
    pub wrap_u: ShadowWrap,
    /// Address mode along v.
    pub wrap_v: ShadowWrap,
}

impl Default for ShadowSampler {
    /// `LINEAR`, `LESS_OR_EQUAL`, `CLAMP_TO_EDGE` on both axes.
    fn default() -> Self {
        ShadowSampler {
            filter: Filter::Linear,
            compare: CompareOp::LessOrEqual,
            wrap_u: ShadowWrap::ClampToEdge,
            wrap_v: ShadowWrap::ClampToEdge,
        }
    }
}

/// A single-level depth texture: row-major texels as the shader reads them (the
/// `D32_SFLOAT` bits, or converted `D16_UNORM` codes).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthTexture {
    width: u32,
    height: u32,
    texels: Vec<f32>,
    unorm: bool,
}

/// `D16_UNORM` code `k` as lavapipe's sampler converts it to float
/// (`lp_build_unsigned_norm_to_float`): `(k as f32) * f32(1 / 65535)`, one rounded
/// multiply (not always the correctly rounded `k / 65535`).
#[inline]
pub fn d16_to_float_lavapipe(k: u16) -> f32 {
    const SCALE: f32 = (1.0f64 / 65535.0) as f32;
    k as f32 * SCALE
}

/// x86 `cvttps2dq`: truncation toward zero, `i32::MIN` for NaN and out-of-range values
/// (what LLVM's `fptosi` becomes on this host).
#[inline(always)]
fn cvtt(x: f32) -> i32 {
    // NaN is not contained either.
    if !(-2_147_483_648.0..2_147_483_648.0).contains(&x) {
        i32::MIN
    } else {
        x as i32
    }
}

/// Denormals-are-zero, as llvmpipe's MXCSR makes every float comparison see its inputs.
#[inline(always)]
fn daz(x: f32) -> f32 {
    if x.is_subnormal() {
        0.0f32.copysign(x)
    } else {
        x
    }
}

/// The texel index lavapipe's NEAREST filter reads along one axis of `size` texels, or
/// `None` for the border (`CLAMP_TO_BORDER` only).
#[inline]
pub fn nearest_tap_lavapipe(u: f32, size: u32, wrap: ShadowWrap) -> Option<u32> {
    let n = size as f32;
    let last = size as i32 - 1;
    match wrap {
        ShadowWrap::ClampToEdge => Some(cvtt(u * n).clamp(0, last.max(0)) as u32),
        ShadowWrap::ClampToBorder(_) => {
            let i = cvtt((u * n).floor());
            (i >= 0 && i < size as i32).then_some(i as u32)
        }
    }
}

/// The two taps and the weight of the second along one axis for lavapipe's LINEAR
/// filter: `(i0, i1, w)`, a tap `None` when it reads the border.
#[inline]
pub fn linear_taps_lavapipe(
    u: f32,
    size: u32,
    wrap: ShadowWrap,
) -> (Option<u32>, Option<u32>, f32) {
    let n = size as f32;
    match wrap {
        ShadowWrap::ClampToEdge => {
            let s = u * n;
            // min_ext(s, n, NAN_RETURN_OTHER_SECOND_NONNAN): NaN becomes n.
            let c = if s < n { s } else { n };
            let c = c - 0.5;
            // maxps(c, 0).
            let c = if c > 0.0 { c } else { 0.0 };
            let i0 = c as i32; // c is in [0, size - 0.5]: truncation is floor.
            let w = c - i0 as f32;
            let i1 = (i0 + 1).min(size as i32 - 1);
            (Some(i0 as u32), Some(i1.max(0) as u32), w)
        }
        ShadowWrap::ClampToBorder(_) => {
            let c = u * n - 0.5;
            let f = c.floor();
            let w = c - f;
            let i0 = cvtt(f);
            let i1 = i0.wrapping_add(1);
            let tap = |i: i32| (i >= 0 && i < size as i32).then_some(i as u32);
            (tap(i0), tap(i1), w)
        }
    }
}

/// llvmpipe's `lp_build_masklerp`: the weight of the passing taps,
/// `(m1 ? w : 0) + (m0 ? 1 - w : 0)`.
#[inline(always)]
fn masklerp(w: f32, m0: bool, m1: bool) -> f32 {
    let a = if m1 { w } else { 0.0 };
    let b = if m0 { 1.0 - w } else { 0.0 };
    a + b
}

impl DepthTexture {
    fn check(width: u32, height: u32, len: usize) -> Result<(), Error> {
        if width == 0 || height == 0 {
            return Err(Error::BadTexture("zero size"));
        }
        if width > MAX_DEPTH_TEXTURE_SIZE || height > MAX_DEPTH_TEXTURE_SIZE {
            return Err(Error::BadTexture("depth texture larger than 16384"));
        }
        if len != width as usize * height as usize {
            return Err(Error::BadTexture("texel count does not match size"));
        }
        Ok(())
    }

    /// A `D32_SFLOAT` texture from its stored floats (row-major, row 0 at v = 0). Any
    /// float is accepted, as the image would hold it.
    pub fn new(width: u32, height: u32, texels: Vec<f32>) -> Result<DepthTexture, Error> {
        DepthTexture::check(width, height, texels.len())?;
        Ok(DepthTexture {
            width,
            height,
            texels,
            unorm: false,
        })
    }

    /// A `D16_UNORM` texture from its stored codes, converted with
    /// [`d16_to_float_lavapipe`]; sampling it clamps the reference to `[0, 1]`.
    pub fn from_d16(width: u32, height: u32, codes: &[u16]) -> Result<DepthTexture, Error> {
        DepthTexture::check(width, height, codes.len())?;
        Ok(DepthTexture {
            width,
            height,
            texels: codes.iter().map(|&k| d16_to_float_lavapipe(k)).collect(),
            unorm: true,
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether the texture is unorm (`D16_UNORM`): the reference is clamped to `[0, 1]`.
    pub fn is_unorm(&self) -> bool {
        self.unorm
    }

    /// The texels, row-major, as the sampler reads them.
    pub fn texels(&self) -> &[f32] {
        &self.texels
    }

    /// Texel `(x, y)`, or `None` outside the texture.
    pub fn texel(&self, x: u32, y: u32) -> Option<f32> {
        (x < self.width && y < self.height)
            .then(|| self.texels[y as usize * self.width as usize + x as usize])
    }

    /// The value a tap reads: the texel, or the border colour's depth.
    #[inline(always)]
    fn tap(&self, x: Option<u32>, y: Option<u32>, s: &ShadowSampler) -> f32 {
        match (x, y) {
            (Some(x), Some(y)) => self.texels[y as usize * self.width as usize + x as usize],
            _ => {
                // The axis that fell off decides the border (both axes use theirs; a
                // sampler with two different border colours is not expressible in
                // Vulkan, so either one is the same).
                let wrap = if x.is_none() { s.wrap_u } else { s.wrap_v };
                match wrap {
                    ShadowWrap::ClampToBorder(b) => b.depth(),
                    ShadowWrap::ClampToEdge => 0.0, // unreachable: edge taps are Some
                }
            }
        }
    }

    /// The reference as lavapipe compares it: clamped for unorm textures (`minps` then
    /// `maxps`, so NaN becomes 1), then denormals as zero.
    #[inline(always)]
    fn reference(&self, dref: f32) -> f32 {
        let d = if self.unorm {
            let m = if dref < 1.0 { dref } else { 1.0 };
            if m > 0.0 {
                m
            } else {
                0.0
            }
        } else {
            dref
        };
        daz(d)
    }

    /// `texture(sampler2DShadow, vec3(uv, dref))` on lavapipe, bit for bit (see the
    /// module documentation for the arithmetic). Non-integer and out-of-range
    /// coordinates are fine (manual PCF adds `offset / size` to `uv`); NaN coordinates
    /// give what lavapipe gives (for `CLAMP_TO_EDGE` NEAREST: texel 0; LINEAR: the last
    /// texels; `CLAMP_TO_BORDER`: the border, or NaN where a NaN weight survives).
    pub fn sample_compare_lavapipe(&self, uv: [f32; 2], dref: f32, s: &ShadowSampler) -> f32 {
        let r = self.reference(dref);
        let pass = |t: f32| s.compare.test(r, daz(t));
        match s.filter {
            Filter::Nearest => {
                let x = nearest_tap_lavapipe(uv[0], self.width, s.wrap_u);
                let y = nearest_tap_lavapipe(uv[1], self.height, s.wrap_v);
                if pass(self.tap(x, y, s)) {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Linear => {
                let (x0, x1, wu) = linear_taps_lavapipe(uv[0], self.width, s.wrap_u);
                let (y0, y1, wv) = linear_taps_lavapipe(uv[1], self.height, s.wrap_v);
                let m00 = pass(self.tap(x0, y0, s));
                let m01 = pass(self.tap(x1, y0, s));
                let m10 = pass(self.tap(x0, y1, s));
                let m11 = pass(self.tap(x1, y1, s));
                let top = masklerp(wu, m00, m01);
                let bottom = masklerp(wu, m10, m11);
                wv.mul_add(bottom - top, top)
            }
        }
    }

    /// The same sampling with the common textbook arithmetic (Vulkan specification
    /// formulas, unfused lerps, no clamp quirks): for comparison and to show the checker
    /// can tell them apart. Not lavapipe-exact.
    pub fn sample_compare_spec(&self, uv: [f32; 2], dref: f32, s: &ShadowSampler) -> f32 {
        let r = if self.unorm {
            dref.clamp(0.0, 1.0)
        } else {
            dref
        };
        let fetch = |x: i64, y: i64| -> f32 {
            let inside = |i: i64, n: u32, w: ShadowWrap| match w {
                ShadowWrap::ClampToEdge => Some(i.clamp(0, n as i64 - 1) as u32),
                ShadowWrap::ClampToBorder(_) => (i >= 0 && i < n as i64).then_some(i as u32),
            };
            let xi = inside(x, self.width, s.wrap_u);
            let yi = inside(y, self.height, s.wrap_v);
            let t = self.tap(xi, yi, s);
            if s.compare.test(r, t) {
                1.0
            } else {
                0.0
            }
        };
        let (u, v) = (uv[0] * self.width as f32, uv[1] * self.height as f32);
        match s.filter {
            Filter::Nearest => fetch(u.floor() as i64, v.floor() as i64),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (x0, y0) = (u.floor(), v.floor());
                let (a, b) = (u - x0, v - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let top = fetch(x0, y0) + (fetch(x0 + 1, y0) - fetch(x0, y0)) * a;
                let bottom = fetch(x0, y0 + 1) + (fetch(x0 + 1, y0 + 1) - fetch(x0, y0 + 1)) * a;
                top + (bottom - top) * b
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lin(op: CompareOp) -> ShadowSampler {
        ShadowSampler {
            compare: op,
            ..ShadowSampler::default()
        }
    }

    #[test]
    fn rejects_bad_sizes() {
        assert!(DepthTexture::new(0, 1, vec![]).is_err());
        assert!(DepthTexture::new(2, 2, vec![0.0; 3]).is_err());
        assert!(DepthTexture::from_d16(20000, 1, &vec![0; 20000]).is_err());
        assert!(DepthTexture::from_d16(2, 1, &[0, 65535]).is_ok());
    }

    #[test]
    fn nearest_and_linear_basics() {
        let t = DepthTexture::new(2, 2, vec![0.0, 1.0, 0.5, 0.25]).unwrap();
        let n = ShadowSampler {
            filter: Filter::Nearest,
            ..ShadowSampler::default()
        };
        assert_eq!(t.sample_compare_lavapipe([0.1, 0.1], 0.0, &n), 1.0);
        assert_eq!(t.sample_compare_lavapipe([0.1, 0.1], 0.1, &n), 0.0);
        // Texel centre: only texel (0, 0) counts.
        assert_eq!(
            t.sample_compare_lavapipe([0.25, 0.25], 0.0, &lin(CompareOp::LessOrEqual)),
            1.0
        );
        // Centre of the 2x2: equal weights.
        let c = t.sample_compare_lavapipe([0.5, 0.5], 0.3, &lin(CompareOp::LessOrEqual));
        assert_eq!(c, 0.5);
        assert_eq!(
            t.sample_compare_lavapipe([0.5, 0.5], 0.3, &lin(CompareOp::Always)),
            1.0
        );
        assert_eq!(
            t.sample_compare_lavapipe([0.5, 0.5], 0.3, &lin(CompareOp::Never)),
            0.0
        );
    }

    #[test]
    fn unorm_clamps_reference_float_does_not() {
        let f = DepthTexture::new(1, 1, vec![1.0]).unwrap();
        let u = DepthTexture::from_d16(1, 1, &[65535]).unwrap();
        let s = lin(CompareOp::GreaterOrEqual);
        assert_eq!(f.sample_compare_lavapipe([0.5, 0.5], 2.0, &s), 1.0);
        assert_eq!(u.sample_compare_lavapipe([0.5, 0.5], 2.0, &s), 1.0);
        let s = lin(CompareOp::Greater);
        assert_eq!(f.sample_compare_lavapipe([0.5, 0.5], 2.0, &s), 1.0);
        assert_eq!(u.sample_compare_lavapipe([0.5, 0.5], 2.0, &s), 0.0);
    }

    #[test]
    fn border_and_nan() {
        let t = DepthTexture::new(2, 2, vec![0.0; 4]).unwrap();
        let b = ShadowSampler {
            wrap_u: ShadowWrap::ClampToBorder(BorderColor::OpaqueWhite),
            wrap_v: ShadowWrap::ClampToBorder(BorderColor::OpaqueWhite),
            ..ShadowSampler::default()
        };
        // Far outside: all four taps read 1.0, and 0.5 <= 1.0.
        assert_eq!(t.sample_compare_lavapipe([-3.0, 0.5], 0.5, &b), 1.0);
        // Inside: texels are 0.0 and 0.5 > 0.0.
        assert_eq!(t.sample_compare_lavapipe([0.5, 0.5], 0.5, &b), 0.0);
        let e = ShadowSampler::default();
        assert!(!t.sample_compare_lavapipe([f32::NAN, 0.5], 0.0, &e).is_nan());
        assert_eq!(
            nearest_tap_lavapipe(f32::NAN, 8, ShadowWrap::ClampToEdge),
            Some(0)
        );
        assert_eq!(
            nearest_tap_lavapipe(1e20, 8, ShadowWrap::ClampToEdge),
            Some(0)
        );
        assert_eq!(
            nearest_tap_lavapipe(0.99, 8, ShadowWrap::ClampToEdge),
            Some(7)
        );
        assert_eq!(
            linear_taps_lavapipe(f32::NAN, 8, ShadowWrap::ClampToEdge),
            (Some(7), Some(7), 0.5)
        );
    }

    #[test]
    fn d16_conversion_endpoints() {
        assert_eq!(d16_to_float_lavapipe(0), 0.0);
        assert_eq!(d16_to_float_lavapipe(65535), 1.0);
    }
}
