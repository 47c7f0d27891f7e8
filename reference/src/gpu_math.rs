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

/// `lp_build_linear_to_srgb`'s constants, as Mesa writes them: `a` and `b` are folded
/// in double precision (`1.0622` is a double) and rounded to f32 by
/// `lp_build_const_vec`; `c` and the linear slope are folded in f32.
const SRGB_A: f32 = (0.675f32 as f64 * 1.0622 * 255.0) as f32;
const SRGB_B: f32 = (0.325f32 as f64 * 1.0622 * 255.0) as f32;
const SRGB_C: f32 = -0.0620f32 * 255.0f32;
const SRGB_LIN: f32 = 12.92f32 * 255.0f32;
const SRGB_LIN_THRESH: f32 = 0.0031308;

/// `lp_build_clamp(x, 0, 1)`: `minps(maxps(x, 0), 1)`, which return the second operand
/// when either is NaN, so NaN becomes 0.
#[inline(always)]
fn clamp01_ps(x: f32) -> f32 {
    let m = if x > 0.0 { x } else { 0.0 };
    if m < 1.0 {
        m
    } else {
        1.0
    }
}

/// Encodes four linear values to 8-bit sRGB codes as llvmpipe stores them to an sRGB
/// colour attachment, following `lp_build_linear_to_srgb` (Mesa 22.3.6,
/// `lp_bld_format_srgb.c`) operation by operation, with `rsqrt` standing for the
/// `rsqrtps` of the CPU lavapipe runs on:
///
/// 1. `x = clamp(x, 0, 1)` (NaN to 0);
/// 2. `x05 = x * rsqrt(x)`; `x0375 = rsqrt(rsqrt(x05 * x))`;
/// 3. `pow = a * x0375 + fma(b, x05, c)` (`lp_build_mad`, fused on FMA hosts);
/// 4. `lin = x * (12.92 * 255)`, chosen when `x <= 0.0031308`;
/// 5. rounded to nearest even (`cvtps2dq`, `lp_build_iround`).
///
/// Up to about 0.17 of a step from the exact curve, so codes can differ by one from a
/// correctly rounded sRGB encode; and not monotonic where rsqrtps steps.
#[inline]
pub fn linear_to_srgb8_x4_with(x: [f32; 4], rsqrt: &dyn crate::cpu::Rsqrt) -> [u8; 4] {
    let x = x.map(clamp01_ps);
    let r = rsqrt.rsqrt4(x);
    let x05: [f32; 4] = std::array::from_fn(|i| x[i] * r[i]);
    let x0375 = rsqrt.rsqrt4(rsqrt.rsqrt4(std::array::from_fn(|i| x05[i] * x[i])));
    std::array::from_fn(|i| {
        let v = if x[i] <= SRGB_LIN_THRESH {
            x[i] * SRGB_LIN
        } else {
            SRGB_A * x0375[i] + SRGB_B.mul_add(x05[i], SRGB_C)
        };
        v.round_ties_even() as u8
    })
}

/// [`linear_to_srgb8_x4_with`] for one value.
#[inline]
pub fn linear_to_srgb8_with(x: f32, rsqrt: &dyn crate::cpu::Rsqrt) -> u8 {
    linear_to_srgb8_x4_with([x; 4], rsqrt)[0]
}

/// lavapipe's sRGB store on a host without `rsqrtps` (not x86-64, e.g. aarch64), by
/// reading Mesa: `lp_build_linear_to_srgb` takes its square-root branch, `x05 = sqrt(x)`,
/// `x0375 = sqrt(sqrt(x05 * x))`, the same fused `b * x05 + c`, and `lp_build_iround`
/// rounds to nearest even (NEON `nearbyint`). Not confirmed against a running lavapipe:
/// no such host is available here, so checks that compare with lavapipe count as
/// skipped there.
pub fn linear_to_srgb8_sqrt(x: [f32; 4]) -> [u8; 4] {
    x.map(|x| {
        let x = clamp01_ps(x);
        let x05 = x.sqrt();
        let x0375 = (x05 * x).sqrt().sqrt();
        let v = if x <= SRGB_LIN_THRESH {
            x * SRGB_LIN
        } else {
            SRGB_A * x0375 + SRGB_B.mul_add(x05, SRGB_C)
        };
        v.round_ties_even() as u8
    })
}

/// Encodes four linear values as lavapipe on this host stores them to an sRGB colour
/// attachment (rgb channels; alpha is stored linearly as `round(x * 255)`): with the
/// host's own `rsqrtps` ([`crate::cpu::HostRsqrt`]), or Mesa's square-root branch where
/// the host has none ([`linear_to_srgb8_sqrt`]).
#[inline]
pub fn linear_to_srgb8_x4(x: [f32; 4]) -> [u8; 4] {
    match crate::cpu::HostRsqrt::detect() {
        Some(host) => linear_to_srgb8_x4_with(x, &host),
        None => linear_to_srgb8_sqrt(x),
    }
}

/// [`linear_to_srgb8_x4`] for one value.
#[inline]
pub fn linear_to_srgb8(x: f32) -> u8 {
    linear_to_srgb8_x4([x; 4])[0]
}
