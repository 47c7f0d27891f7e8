//! Shader arithmetic as lavapipe (Mesa 22.3.6, llvmpipe on LLVM 15) evaluates it, for Rust
//! twins of GLSL shaders that must agree with the driver bit for bit.
//!
//! Every rule here was measured on lavapipe by `tests/tests/shader_math.rs` (thousands of
//! random and edge inputs, fragment and vertex stages alike) and is traced to the Mesa
//! source that produces it:
//!
//! - No multiply-add is ever fused in shader ALU code. llvmpipe's NIR options
//!   (`lp_screen.c`, `gallivm_nir_options`) set `lower_ffma32`, so GLSL `fma(a, b, c)`
//!   is split into a rounded multiply and a rounded add by `nir_opt_algebraic.py`, and
//!   `a * b + c` is never contracted (LLVM gets plain `fmul`/`fadd` without fast-math
//!   flags). Write `a * b + c`; [`fma_glsl`] documents the equivalence.
//! - `mat * vec` (`OpMatrixTimesVector`): `vtn_alu.c` (`matrix_multiply`) starts from the
//!   last column and accumulates downwards with `ffma`, which is then lowered as above:
//!   `((m3 * v.w + m2 * v.z) + m1 * v.y) + m0 * v.x`, see [`mat4_mul_vec4`].
//! - `dot` (`nir_lower_alu_to_scalar` / `fdot3`): `(a.x * b.x + a.y * b.y) + a.z * b.z`.
//! - Transcendentals use gallivm's polynomial approximations (`lp_bld_arit.c`:
//!   `lp_build_exp2`, `lp_build_log2_approx`, `lp_build_polynomial`, `lp_build_pow`); the
//!   polynomial steps go through `lp_build_mad` → `llvm.fmuladd`, which *is* fused on
//!   FMA hosts, so these use `f32::mul_add`.
//!
//! Denormals: llvmpipe flushes them to zero (MXCSR FTZ/DAZ); these functions do not, so
//! agreement is claimed for inputs and intermediates that stay normal (or zero).

/// GLSL `fma(a, b, c)` on lavapipe: *not* fused (`lower_ffma32`), a rounded multiply then
/// a rounded add — the same bits as writing `a * b + c`.
#[inline]
pub fn fma_glsl(a: f32, b: f32, c: f32) -> f32 {
    a * b + c
}

/// `m * v` for a column-major `mat4` (`m[column][row]`), as lavapipe evaluates
/// `OpMatrixTimesVector`: per row, `((m[3] * v.w + m[2] * v.z) + m[1] * v.y) + m[0] * v.x`
/// with every product and sum rounded separately (`vtn_alu.c` `matrix_multiply`, then
/// `lower_ffma32`). Bit-exact in fragment and vertex shaders.
#[inline]
pub fn mat4_mul_vec4(m: &[[f32; 4]; 4], v: [f32; 4]) -> [f32; 4] {
    [0, 1, 2, 3].map(|r| ((m[3][r] * v[3] + m[2][r] * v[2]) + m[1][r] * v[1]) + m[0][r] * v[0])
}

/// `m * v` for a column-major `mat3`: `(m[2] * v.z + m[1] * v.y) + m[0] * v.x` per row,
/// unfused (same rule as [`mat4_mul_vec4`]).
#[inline]
pub fn mat3_mul_vec3(m: &[[f32; 3]; 3], v: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|r| (m[2][r] * v[2] + m[1][r] * v[1]) + m[0][r] * v[0])
}

/// `mat3(m4)`: the upper-left 3x3 of a column-major `mat4`.
#[inline]
pub fn mat3_from_mat4(m: &[[f32; 4]; 4]) -> [[f32; 3]; 3] {
    [0, 1, 2].map(|c| [m[c][0], m[c][1], m[c][2]])
}

/// GLSL `dot(a, b)` for `vec3`: `(a.x * b.x + a.y * b.y) + a.z * b.z`, unfused.
#[inline]
pub fn dot3(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]
}

/// GLSL `length(v)` for `vec3`: `sqrt(dot(v, v))` with a correctly rounded square root
/// (`lp_build_sqrt` → `llvm.sqrt`).
#[inline]
pub fn length3(v: [f32; 3]) -> f32 {
    dot3(v, v).sqrt()
}

/// GLSL `normalize(v)` for `vec3`: each component divided (a true division) by
/// `sqrt(dot(v, v))`. Measured: not `v * inversesqrt(dot)`.
#[inline]
pub fn normalize3(v: [f32; 3]) -> [f32; 3] {
    let l = length3(v);
    v.map(|c| c / l)
}

/// GLSL `inversesqrt(x)`: `1.0 / sqrt(x)`, a division of a correctly rounded square root
/// (`lp_build_rsqrt` without the fast `rsqrtps` path, `lp_bld_arit.c`).
#[inline]
pub fn inversesqrt(x: f32) -> f32 {
    1.0 / x.sqrt()
}

/// GLSL `max(a, b)`: x86 `maxps(a, b)` semantics with llvmpipe's NaN fix-up
/// (`lp_build_max_simple`, `GALLIVM_NAN_RETURN_OTHER`): `a > b ? a : b`, and `a` when
/// `b` is NaN. (For equal operands, e.g. `-0.0` and `+0.0`, `b` is returned.)
#[inline]
pub fn max(a: f32, b: f32) -> f32 {
    if b.is_nan() || a > b {
        a
    } else {
        b
    }
}

/// GLSL `min(a, b)`: `a < b ? a : b`, and `a` when `b` is NaN (`lp_build_min_simple`).
#[inline]
pub fn min(a: f32, b: f32) -> f32 {
    if b.is_nan() || a < b {
        a
    } else {
        b
    }
}

/// GLSL `clamp(x, lo, hi)`: `min(max(x, lo), hi)` (NIR's `fclamp` lowering).
#[inline]
pub fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    min(max(x, lo), hi)
}

/// GLSL `mix(x, y, a)`: `x * (1 - a) + y * a`, unfused (NIR `lower_flrp32`).
#[inline]
pub fn mix(x: f32, y: f32, a: f32) -> f32 {
    x * (1.0 - a) + y * a
}

/// GLSL `smoothstep(e0, e1, x)`: `t = clamp((x - e0) / (e1 - e0), 0, 1)` (a true
/// division), then `t * (t * (3 - 2 * t))`, every step rounded (`vtn_glsl450.c`
/// `build_smoothstep` / `nir_smoothstep`).
#[inline]
pub fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    t * (t * (3.0 - 2.0 * t))
}

/// Evaluates `c[0] + x * c[1] + x^2 * c[2] ...` as `lp_build_polynomial` does: even and
/// odd terms in `x^2` separately (highest first), with fused multiply-adds, then
/// `odd * x + even` fused.
#[inline]
fn polynomial(x: f32, coeffs: &[f32]) -> f32 {
    let x2 = x * x;
    let (mut even, mut odd): (Option<f32>, Option<f32>) = (None, None);
    for (i, &c) in coeffs.iter().enumerate().rev() {
        let slot = if i % 2 == 0 { &mut even } else { &mut odd };
        *slot = Some(match *slot {
            Some(acc) => x2.mul_add(acc, c),
            None => c,
        });
    }
    match (odd, even) {
        (Some(o), Some(e)) => o.mul_add(x, e),
        (None, Some(e)) => e,
        _ => f32::NAN,
    }
}

/// `lp_build_exp2_polynomial` (`EXP_POLY_DEGREE 5`), doubles as in Mesa; rounded to
/// f32 at use, as `lp_build_const_vec` does.
const EXP2_POLY: [f64; 6] = [
    1.0,
    0.693_153_073_200_169,
    0.240_153_617_044_375_4,
    0.055_826_318_053_295_67,
    0.008_989_340_090_494_664,
    0.001_877_576_675_191_479,
];

/// `lp_build_log2_polynomial` (`LOG_POLY_DEGREE 4`), doubles rounded to f32 at use.
const LOG2_POLY: [f64; 5] = [
    2.885_390_093_433_091_8,
    0.961_791_550_404_184_2,
    0.577_440_339_438_736_4,
    0.403_343_858_251_329_9,
    0.406_718_052_498_846_25,
];

/// GLSL `exp2(x)` as `lp_build_exp2`: clamp x to [-126.99999, 128] (NaN kept), split
/// into `floor` and fraction, `2^ipart` built in the exponent bits times a degree-5
/// polynomial of the fraction.
#[inline]
pub fn exp2(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    let x = x.clamp(-126.99999, 128.0);
    let ip = x.floor();
    let fp = x - ip;
    let expipart = f32::from_bits((((ip as i32) + 127) as u32) << 23);
    expipart * polynomial(fp, &EXP2_POLY.map(|c| c as f32))
}

/// GLSL `log2(x)` as `lp_build_log2_safe`: exponent plus `y * P(y^2)` with
/// `y = (m - 1) / (m + 1)` for the mantissa `m` in [1, 2), fused; `x < 0` or NaN gives
/// NaN, `0` gives `-inf`, `+inf` gives `+inf`.
#[inline]
pub fn log2(x: f32) -> f32 {
    if x.is_nan() || x < 0.0 {
        return f32::NAN;
    }
    if x == 0.0 {
        return f32::NEG_INFINITY;
    }
    if x == f32::INFINITY {
        return x;
    }
    let bits = x.to_bits();
    let logexp = (((bits & 0x7f80_0000) >> 23) as i32 - 127) as f32;
    let mant = f32::from_bits((bits & 0x007f_ffff) | 1.0f32.to_bits());
    let y = (mant - 1.0) / (mant + 1.0);
    let z = y * y;
    y.mul_add(polynomial(z, &LOG2_POLY.map(|c| c as f32)), logexp)
}

/// GLSL `pow(x, y)` as `lp_build_pow`: `exp2(log2(x) * y)` (the product rounded), and
/// exactly `0.0` when `x == 0`.
#[inline]
pub fn pow(x: f32, y: f32) -> f32 {
    if x == 0.0 {
        return 0.0;
    }
    exp2(log2(x) * y)
}

/// GLSL `exp(x)`: `exp2(log2(e) * x)` (`lp_build_exp`).
#[inline]
pub fn exp(x: f32) -> f32 {
    exp2(std::f32::consts::LOG2_E * x)
}

/// GLSL `log(x)`: `ln(2) * log2(x)` (`lp_build_log_safe`).
#[inline]
pub fn log(x: f32) -> f32 {
    std::f32::consts::LN_2 * log2(x)
}

/// Decodes an 8-bit sRGB value to linear as llvmpipe's texture fetch does
/// (`lp_bld_format_srgb.c`, `lp_build_srgb_to_linear`), which is *not* the exact sRGB
/// curve: codes up to 15 use `k * (1 / (12.6 * 255))`, the rest the cubic
/// `0.0023 + k * 0.0030/255 + k^2 * 0.6935/255^2 + k^3 * 0.3012/255^3` evaluated by
/// `lp_build_polynomial` with fused multiply-adds. Errors against the exact curve are
/// up to about 0.35 of an 8-bit step; this reproduces the driver bit for bit.
pub fn srgb8_to_linear(k: u8) -> f32 {
    let x = k as f32;
    if x <= 15.0 {
        return x * (1.0f32 / (12.6f32 * 255.0f32));
    }
    let coeffs = [
        0.0023f32,
        0.0030f32 / 255.0f32,
        0.6935f32 / (255.0f32 * 255.0f32),
        0.3012f32 / (255.0f32 * 255.0f32 * 255.0f32),
    ];
    polynomial(x, &coeffs)
}

/// [`srgb8_to_linear`] for every code, computed once (the same values, looked up).
pub fn srgb8_to_linear_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| srgb8_to_linear(k as u8)))
}

/// Bit patterns of the smallest f32 that llvmpipe stores as each sRGB code 1..=255 in an
/// `R8G8B8A8_SRGB` colour attachment (entry `k - 1` for code `k`), measured on this
/// machine's lavapipe by bisection (`tests/tests/shader_math.rs` re-measures and compares).
///
/// llvmpipe encodes with `lp_build_linear_to_srgb` (`lp_bld_format_srgb.c`): a linear
/// segment below 0.0031308 and above it `a * x^0.375 + b * x^0.5 + c` built from the
/// x86 `rsqrtps` approximation (`lp_build_fast_rsqrt`), whose low bits are CPU-specific,
/// so a closed form cannot be host-independent; the thresholds are (the encode is
/// monotonic). Up to about 0.17 of a step from the exact curve, so codes can differ by
/// one from a correctly rounded sRGB encode.
const SRGB_ENCODE_THRESHOLDS: [u32; 255] = [
    0x391f22b5, 0x39eeb40d, 0x3a46eb61, 0x3a8b3e5d, 0x3ab3070b, 0x3adacfb7, 0x3b014c33, 0x3b153088,
    0x3b2914e0, 0x3b3cf935, 0x3b5428ad, 0x3b68f6ec, 0x3b7f1008, 0x3b8b1767, 0x3b974d03, 0x3ba4108f,
    0x3bb178f1, 0x3bbf8724, 0x3bce17b4, 0x3bdd8dda, 0x3bed9b65, 0x3bfe4d27, 0x3c07b918, 0x3c10d1cb,
    0x3c1a0d47, 0x3c23e7b7, 0x3c2dd48c, 0x3c383b66, 0x3c430eef, 0x3c4e2a55, 0x3c599904, 0x3c6572fa,
    0x3c71b1fa, 0x3c7e6805, 0x3c85afa3, 0x3c8c635a, 0x3c9335db, 0x3c9a5201, 0x3ca1a450, 0x3ca918e3,
    0x3cb0c9de, 0x3cb8b2aa, 0x3cc0ad3b, 0x3cc914e5, 0x3cd18b7b, 0x3cda1e10, 0x3ce315f0, 0x3cec28d3,
    0x3cf57c37, 0x3cff0cbd, 0x3d046e05, 0x3d096e1b, 0x3d0e7bee, 0x3d13b128, 0x3d190a63, 0x3d1e5973,
    0x3d23fbb6, 0x3d29abe9, 0x3d2f55bf, 0x3d353dfc, 0x3d3b4377, 0x3d414ffd, 0x3d47a6a0, 0x3d4de32b,
    0x3d546f83, 0x3d5ae58d, 0x3d619052, 0x3d686f93, 0x3d6f69df, 0x3d766879, 0x3d7d71e8, 0x3d827495,
    0x3d861563, 0x3d89e8a1, 0x3d8db16c, 0x3d91a603, 0x3d958970, 0x3d998a5e, 0x3d9d960d, 0x3da1c89e,
    0x3da5f1bd, 0x3daa3293, 0x3dae91c4, 0x3db2f4f0, 0x3db765d2, 0x3dbbdcd1, 0x3dc08997, 0x3dc50fba,
    0x3dc9e44b, 0x3dce9827, 0x3dd36fbc, 0x3dd8533d, 0x3ddd70f9, 0x3de26671, 0x3de77986, 0x3deca7d4,
    0x3df1e295, 0x3df74e7f, 0x3dfcae07, 0x3e00f8d9, 0x3e03b8f2, 0x3e068f75, 0x3e09632f, 0x3e0c2f57,
    0x3e0f19bc, 0x3e1214de, 0x3e14f404, 0x3e17f0f2, 0x3e1afee1, 0x3e1e02ab, 0x3e212503, 0x3e244c30,
    0x3e2771b8, 0x3e2ab133, 0x3e2df0eb, 0x3e312de6, 0x3e348e06, 0x3e37cef8, 0x3e3b3960, 0x3e3e9f43,
    0x3e422d21, 0x3e4587ba, 0x3e490616, 0x3e4caa74, 0x3e5045b1, 0x3e53dbd0, 0x3e578634, 0x3e5b4f3e,
    0x3e5efca4, 0x3e62ce53, 0x3e66b107, 0x3e6a7548, 0x3e6e5afd, 0x3e725147, 0x3e7638c0, 0x3e7a4fff,
    0x3e7e335b, 0x3e814411, 0x3e834fef, 0x3e85542f, 0x3e877059, 0x3e89925e, 0x3e8bb075, 0x3e8dcd6b,
    0x3e900968, 0x3e923448, 0x3e94737e, 0x3e96a84f, 0x3e98e79d, 0x3e9b1919, 0x3e9d7104, 0x3e9fd0eb,
    0x3ea22735, 0x3ea4854a, 0x3ea6d7a3, 0x3ea92fe8, 0x3eab96cf, 0x3eae1203, 0x3eb08f4d, 0x3eb2f1dc,
    0x3eb56d39, 0x3eb80ce5, 0x3eba7bd5, 0x3ebd0b90, 0x3ebfa8a1, 0x3ec21b7c, 0x3ec4ccdc, 0x3ec7694b,
    0x3eca18d4, 0x3eccb45f, 0x3ecf68b6, 0x3ed21d80, 0x3ed4e330, 0x3ed78f3a, 0x3eda58e3, 0x3edd2e1d,
    0x3edff7bd, 0x3ee2d7b7, 0x3ee5b896, 0x3ee88fd2, 0x3eeb6c05, 0x3eee55d3, 0x3ef13795, 0x3ef44509,
    0x3ef72f42, 0x3efa2ac0, 0x3efd2f0a, 0x3f0021f4, 0x3f019cd5, 0x3f032aa6, 0x3f04b77d, 0x3f065415,
    0x3f07e877, 0x3f097604, 0x3f0b14d2, 0x3f0cb20d, 0x3f0e4712, 0x3f0fed90, 0x3f118dac, 0x3f1332d2,
    0x3f14d7f0, 0x3f168b26, 0x3f182cc8, 0x3f19e6dd, 0x3f1b8f2a, 0x3f1d5322, 0x3f1f100e, 0x3f20c2d4,
    0x3f228993, 0x3f2433ba, 0x3f260ebd, 0x3f27d14c, 0x3f298f9f, 0x3f2b502c, 0x3f2d1b6d, 0x3f2f0e24,
    0x3f30cc28, 0x3f32a8d7, 0x3f34717f, 0x3f366ba5, 0x3f38625c, 0x3f3a3284, 0x3f3c113f, 0x3f3df459,
    0x3f3ff607, 0x3f41d0ce, 0x3f43d179, 0x3f45b515, 0x3f47b043, 0x3f499955, 0x3f4ba6b1, 0x3f4d9692,
    0x3f4fb58b, 0x3f51ac86, 0x3f53b29c, 0x3f55c90a, 0x3f57cd10, 0x3f59c843, 0x3f5bed34, 0x3f5e0d92,
    0x3f60404c, 0x3f6233db, 0x3f6453fe, 0x3f668879, 0x3f68b6b7, 0x3f6aca11, 0x3f6d132d, 0x3f6f1098,
    0x3f7170be, 0x3f7398ff, 0x3f75b8af, 0x3f77f03d, 0x3f7a3063, 0x3f7c6da1, 0x3f7eb80f,
];

/// Encodes a linear value to an 8-bit sRGB code as llvmpipe stores it to an sRGB colour
/// attachment (rgb channels; alpha is stored linearly as `round(x * 255)`): NaN and
/// values `<= 0` give 0, values `>= 1` give 255, otherwise the number of
/// measured thresholds not above `x`.
#[inline]
pub fn linear_to_srgb8(x: f32) -> u8 {
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    if x >= 1.0 {
        return 255;
    }
    SRGB_ENCODE_THRESHOLDS.partition_point(|&t| f32::from_bits(t) <= x) as u8
}

/// The measured threshold table behind [`linear_to_srgb8`] (smallest input for each code
/// 1..=255), for tests that re-measure it.
pub fn srgb_encode_thresholds() -> [f32; 255] {
    SRGB_ENCODE_THRESHOLDS.map(f32::from_bits)
}
