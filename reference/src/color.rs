//! Colour conversion and blending on RGBA unorm8 with lavapipe's integer arithmetic.

/// Converts a float to unorm8 as `round(clamp(x, 0, 1) * 255)` (ties to even, as the
/// SSE conversion rounds). NaN becomes 0.
#[inline(always)]
pub fn float_to_unorm8(x: f32) -> u8 {
    // NaN fails every comparison and lands in the first branch.
    if x.is_nan() || x <= 0.0 {
        0
    } else if x >= 1.0 {
        255
    } else {
        (x * 255.0).round_ties_even() as u8
    }
}

/// Converts an RGBA float colour to unorm8.
#[inline(always)]
pub fn color_to_unorm8(c: [f32; 4]) -> [u8; 4] {
    [
        float_to_unorm8(c[0]),
        float_to_unorm8(c[1]),
        float_to_unorm8(c[2]),
        float_to_unorm8(c[3]),
    ]
}

/// Decodes unorm8 to float as Mesa does (`lp_build_unsigned_norm_to_float`, and
/// `ubyte_to_float` in C): a multiply by the f32 constant 1/255, which can differ from a
/// true division in the last bit.
#[inline]
pub fn unorm8_to_float(u: u8) -> f32 {
    u as f32 * (1.0 / 255.0)
}

/// llvmpipe's normalised 8-bit multiply (`lp_build_mul_norm`):
/// `(a*b + ((a*b) >> 8) + 0x80) >> 8`, an exact `a*b/255` rounded to nearest.
#[inline(always)]
pub fn mul_norm8(a: u8, b: u8) -> u8 {
    let ab = a as u32 * b as u32;
    ((ab + (ab >> 8) + 0x80) >> 8) as u8
}

/// llvmpipe's normalised 8-bit lerp (`lp_build_lerp`, `LP_BLD_LERP_WIDE_NORMALIZED`) on
/// SSSE3/AVX2 hosts (every x86 host that runs lavapipe here, and still with
/// `GALLIUM_OVERRIDE_CPU_CAPS=sse4.1`): the weight is rescaled to [0, 256] with
/// `x + (x >> 7)`, the product is taken with `pmulhrsw` (rounding), then added to `v0`:
/// `v0 + ((x' * (v1 - v0) + 128) >> 8)` with an arithmetic shift.
#[inline(always)]
pub fn lerp_norm8(x: u8, v0: u8, v1: u8) -> u8 {
    let w = x as i32 + (x as i32 >> 7);
    let delta = v1 as i32 - v0 as i32;
    (v0 as i32 + ((w * delta + 128) >> 8)) as u8
}

/// The same lerp on hosts without SSSE3, where llvmpipe truncates the product:
/// `v0 + ((x' * (v1 - v0)) >> 8)` (provided for comparisons under such CPU caps).
#[inline]
pub fn lerp_norm8_truncating(x: u8, v0: u8, v1: u8) -> u8 {
    let w = x as i32 + (x as i32 >> 7);
    let delta = v1 as i32 - v0 as i32;
    (v0 as i32 + ((w * delta) >> 8)) as u8
}

/// Blend state for the colour attachment (blend op is always ADD).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlendMode {
    /// No blending: the source replaces the destination.
    #[default]
    Off,
    /// `SRC_ALPHA, ONE_MINUS_SRC_ALPHA` for colour and alpha alike. llvmpipe turns these
    /// complementary factors into a lerp (`lp_build_blend`), see [`lerp_norm8`].
    Alpha,
    /// `ONE, ONE`: saturating add per channel (used for counting overlaps).
    Additive,
    /// Colour `SRC_ALPHA, ONE_MINUS_SRC_ALPHA`, alpha `ONE, ONE_MINUS_SRC_ALPHA`. The
    /// factors differ between colour and alpha, so llvmpipe cannot use its lerp and
    /// computes `sat_add(mul_norm8(s, f_s), mul_norm8(d, f_d))` (see [`mul_norm8`]).
    AlphaSeparate,
}

impl BlendMode {
    /// Blends unorm8 source `s` over destination `d`.
    #[inline(always)]
    pub fn apply(self, s: [u8; 4], d: [u8; 4]) -> [u8; 4] {
        match self {
            BlendMode::Off => s,
            BlendMode::Alpha => {
                let a = s[3];
                [
                    lerp_norm8(a, d[0], s[0]),
                    lerp_norm8(a, d[1], s[1]),
                    lerp_norm8(a, d[2], s[2]),
                    lerp_norm8(a, d[3], s[3]),
                ]
            }
            BlendMode::AlphaSeparate => {
                let a = s[3];
                let inv = 255 - a;
                let c = |k: usize| mul_norm8(s[k], a).saturating_add(mul_norm8(d[k], inv));
                [
                    c(0),
                    c(1),
                    c(2),
                    mul_norm8(s[3], 255).saturating_add(mul_norm8(d[3], inv)),
                ]
            }
            BlendMode::Additive => [
                s[0].saturating_add(d[0]),
                s[1].saturating_add(d[1]),
                s[2].saturating_add(d[2]),
                s[3].saturating_add(d[3]),
            ],
        }
    }
}

/// MSAA resolve of one pixel as lavapipe does it: the unorm samples are decoded to
/// float, summed left to right, multiplied by 0.25 and converted with `round(x * 255)`.
pub fn resolve4(s: [[u8; 4]; 4]) -> [u8; 4] {
    let mut out = [0u8; 4];
    for (c, o) in out.iter_mut().enumerate() {
        let sum = unorm8_to_float(s[0][c])
            + unorm8_to_float(s[1][c])
            + unorm8_to_float(s[2][c])
            + unorm8_to_float(s[3][c]);
        *o = float_to_unorm8(sum * 0.25);
    }
    out
}
