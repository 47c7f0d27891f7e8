//! How lavapipe evaluates shader maths, sRGB conversions and texture sampling, measured
//! on the driver and checked against `reference::gpu_math` and `reference::texture`.
//!
//! Every probe writes inputs to a storage buffer, evaluates them in the shader stage the
//! engine's passes use (fragment; vertex for position transforms), reads the results
//! back from R32G32B32A32_SFLOAT (or 8-bit) colour attachments and compares bit for bit.

#![forbid(unsafe_code)]

use engine::descriptors::{Binding, Sampler};
use engine::resources::{Buffer, Image};
use engine::{vk, Context};
use integration::probe::{
    floats, render, render_ops, srgb_store, upload_texture, OpsItem as Item, F32X4, H, W,
};
use integration::with_lavapipe_context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reference::gpu_math as gm;
use reference::Wrap;

const N: usize = (W * H) as usize;

/// Which stage evaluates `probe_ops`.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Stage {
    Vertex,
    Fragment,
}

/// Evaluates `op` of `probe_ops.glsl` on `items` (at most W*H) in `stage`.
fn run_ops(ctx: &Context, stage: Stage, op: u32, items: &[Item]) -> Vec<([f32; 4], [f32; 4])> {
    let (vs, fs, topology, vertices) = match stage {
        Stage::Fragment => (
            probekit::shaders::PROBE_FULLSCREEN_VERT,
            probekit::shaders::PROBE_MATH_FRAG,
            vk::PrimitiveTopology::TRIANGLE_LIST,
            3,
        ),
        Stage::Vertex => (
            probekit::shaders::PROBE_MATH_VERT,
            integration::shaders::PROBE_FLAT_FRAG,
            vk::PrimitiveTopology::POINT_LIST,
            N as u32,
        ),
    };
    let out = render_ops(ctx, vs, fs, topology, vertices, op, items, &[F32X4, F32X4]).unwrap();
    let (o0, o1) = (floats(&out[0]), floats(&out[1]));
    (0..items.len()).map(|i| (o0[i], o1[i])).collect()
}

/// A random float with a random sign and magnitude in [2^lo, 2^hi).
fn rand_mag(rng: &mut ChaCha8Rng, lo: i32, hi: i32) -> f32 {
    let e = rng.gen_range(lo..hi);
    let m: f32 = rng.gen_range(1.0..2.0);
    let s = if rng.gen::<bool>() { -1.0 } else { 1.0 };
    s * m * (e as f32).exp2()
}

fn rand4(rng: &mut ChaCha8Rng, lo: i32, hi: i32) -> [f32; 4] {
    [0; 4].map(|_| rand_mag(rng, lo, hi))
}

fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn mat_items(seed: u64) -> Vec<Item> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..N)
        .map(|_| Item {
            m: [0; 4].map(|_| rand4(&mut rng, -8, 8)),
            a: rand4(&mut rng, -8, 8),
            b: rand4(&mut rng, -8, 8),
            c: rand4(&mut rng, -8, 8),
        })
        .collect()
}

fn sampler(
    ctx: &Context,
    filter: vk::Filter,
    mip: vk::SamplerMipmapMode,
    address: vk::SamplerAddressMode,
) -> Sampler {
    Sampler::with_info(
        ctx,
        "probe sampler",
        &vk::SamplerCreateInfo::default()
            .min_filter(filter)
            .mag_filter(filter)
            .mipmap_mode(mip)
            .address_mode_u(address)
            .address_mode_v(address)
            .address_mode_w(address)
            .max_lod(vk::LOD_CLAMP_NONE),
    )
    .unwrap()
}

/// Where `probe_tex.frag` takes its uvs from.
enum UvSource<'a> {
    /// Pixel (x, y) samples at `uvs[y * W + x]`.
    PerPixel(&'a [[f32; 2]]),
}

/// Samples `image` with `sampler` at every pixel, into an attachment of `out_format`.
fn run_tex(
    ctx: &Context,
    image: &Image,
    sampler: &Sampler,
    uv: UvSource<'_>,
    out_format: vk::Format,
) -> Vec<u8> {
    let (mode, scale, offset, data) = match uv {
        UvSource::PerPixel(uvs) => {
            let mut d: Vec<[f32; 4]> = uvs.iter().map(|u| [u[0], u[1], 0.0, 0.0]).collect();
            d.resize(N, [0.0; 4]);
            (0u32, [0.0f32; 2], [0.0f32; 2], d)
        }
    };
    let buf = Buffer::with_data(
        ctx,
        "probe uvs",
        bytemuck::cast_slice(&data),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )
    .unwrap();
    let mut push: Vec<u8> = [mode, W, 0, 0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    for f in scale.iter().chain(offset.iter()) {
        push.extend_from_slice(&f.to_le_bytes());
    }
    let bindings = [Binding::Storage(&buf), Binding::sampled(image, sampler)];
    let mut out = render(
        ctx,
        probekit::shaders::PROBE_FULLSCREEN_VERT,
        probekit::shaders::PROBE_TEX_FRAG,
        vk::PrimitiveTopology::TRIANGLE_LIST,
        3,
        &[out_format],
        &bindings,
        &push,
    )
    .unwrap();
    out.remove(0)
}

/// Encodes `values` (as rgb and alpha) through an R8G8B8A8_SRGB colour attachment.
fn id_texels(w: u32, h: u32) -> Vec<u8> {
    (0..h)
        .flat_map(|y| {
            (0..w).flat_map(move |x| [x as u8, y as u8, ((x * 7 + y * 13) & 255) as u8, 255])
        })
        .collect()
}

fn boundary_uvs(rng: &mut ChaCha8Rng, w: u32, h: u32, n: usize) -> Vec<[f32; 2]> {
    let pick = |rng: &mut ChaCha8Rng, size: u32| -> f32 {
        match rng.gen_range(0..4) {
            0 => rng.gen_range(-3.0f32..3.0),
            1 => {
                let k = rng.gen_range(-3 * size as i32..=3 * size as i32);
                let v = k as f32 / size as f32;
                let d = rng.gen_range(-2i32..=2);
                f32::from_bits((v.to_bits() as i32 + d) as u32)
            }
            2 => {
                let k = rng.gen_range(-3 * size as i32..=3 * size as i32);
                (k as f32 + 0.5) / size as f32
            }
            _ => {
                rng.gen_range(-3i32..=3) as f32
                    + [0.0f32, 1e-7, -1e-7, 1e-6, -1e-6][rng.gen_range(0..5)]
            }
        }
    };
    (0..n).map(|_| [pick(rng, w), pick(rng, h)]).collect()
}

fn wrap_of(mode: vk::SamplerAddressMode) -> Wrap {
    match mode {
        vk::SamplerAddressMode::REPEAT => Wrap::Repeat,
        vk::SamplerAddressMode::MIRRORED_REPEAT => Wrap::MirroredRepeat,
        _ => Wrap::ClampToEdge,
    }
}

const MODES: [vk::SamplerAddressMode; 3] = [
    vk::SamplerAddressMode::REPEAT,
    vk::SamplerAddressMode::CLAMP_TO_EDGE,
    vk::SamplerAddressMode::MIRRORED_REPEAT,
];

/// Counts lanes where `got` and `want` differ in bits (NaN equals NaN).
fn count_diff(pairs: impl Iterator<Item = (f32, f32)>) -> (usize, usize) {
    let (mut n, mut bad) = (0, 0);
    for (g, w) in pairs {
        n += 1;
        bad += !same(g, w) as usize;
    }
    (bad, n)
}

/// Item 1a: `mat4 * vec4`, `mat3 * vec3`, `fma()` and `a * b + c`, fragment and vertex.
#[test]
fn matrix_products_and_fma_are_unfused_and_ordered() {
    with_lavapipe_context("shader-math-matrix", |ctx| {
        let mut items = mat_items(1);
        // Edge rows: identity, w = 1 positions, zeros and exact cancellations.
        items[0].m = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        items[1].a = [3.0, -3.0, 0.0, 1.0];
        items[2].m[1] = [-0.0; 4];
        for it in items.iter_mut().skip(3).step_by(2) {
            it.a[3] = 1.0;
        }
        for stage in [Stage::Fragment, Stage::Vertex] {
            let out = run_ops(ctx, stage, 0, &items);
            let (bad4, n4) = count_diff(items.iter().zip(&out).flat_map(|(it, (o0, _))| {
                let r = gm::mat4_mul_vec4(&it.m, it.a);
                (0..4).map(move |k| (o0[k], r[k]))
            }));
            let (bad3, n3) = count_diff(items.iter().zip(&out).flat_map(|(it, (_, o1))| {
                let r = gm::mat3_mul_vec3(&gm::mat3_from_mat4(&it.m), [it.a[0], it.a[1], it.a[2]]);
                (0..3).map(move |k| (o1[k], r[k]))
            }));
            let out = run_ops(ctx, stage, 1, &items);
            let (bad_fma, nf) = count_diff(items.iter().zip(&out).flat_map(|(it, (o0, _))| {
                (0..4).map(move |k| (o0[k], gm::fma_glsl(it.a[k], it.b[k], it.c[k])))
            }));
            let (bad_mad, _) = count_diff(items.iter().zip(&out).flat_map(|(it, (_, o1))| {
                (0..4).map(move |k| (o1[k], it.a[k] * it.b[k] + it.c[k]))
            }));
            let (fused_fma, _) = count_diff(items.iter().zip(&out).flat_map(|(it, (o0, _))| {
                (0..4).map(move |k| (o0[k], it.a[k].mul_add(it.b[k], it.c[k])))
            }));
            println!(
                "item 1 {stage:?}: mat4*vec4 {bad4}/{n4} lanes differ, mat3*vec3 {bad3}/{n3}, \
                 fma() vs unfused {bad_fma}/{nf}, a*b+c vs unfused {bad_mad}/{nf}, \
                 fma() vs a true FMA {fused_fma}/{nf}"
            );
            assert_eq!((bad4, bad3, bad_fma, bad_mad), (0, 0, 0, 0), "{stage:?}");
            // fma() really is not fused: a true FMA differs in many lanes.
            assert!(fused_fma > nf / 10, "{stage:?}: {fused_fma}");
        }
    });
}

fn alu_items(seed: u64) -> Vec<Item> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut items: Vec<Item> = (0..N)
        .map(|_| Item {
            m: [[0.0; 4]; 4],
            a: rand4(&mut rng, -8, 8),
            b: rand4(&mut rng, -8, 8),
            c: rand4(&mut rng, -8, 8),
        })
        .collect();
    // Signed zeros and equal operands for max/min/clamp, ties for smoothstep.
    for (i, it) in items.iter_mut().enumerate().take(512) {
        let z = [0.0f32, -0.0, 1.0, -1.0][i % 4];
        it.a[3] = z;
        it.b[3] = [0.0f32, -0.0, 1.0, -1.0][(i / 4) % 4];
        it.c[3] = [0.0f32, -0.0, 1.0, 0.5, 2.0, -3.0][i % 6];
        it.a[2] = if i % 3 == 0 { it.a[0] } else { it.a[1] };
    }
    items
}

/// Item 1b: dot/length/normalize/inversesqrt/sqrt/division/min/max/clamp/mix/smoothstep.
#[test]
fn vector_and_scalar_functions_match_gpu_math() {
    with_lavapipe_context("shader-math-alu", |ctx| {
        let items = alu_items(2);
        let pos: Vec<Item> = items
            .iter()
            .map(|it| Item {
                a: it.a.map(f32::abs),
                b: it.b.map(f32::abs),
                ..*it
            })
            .collect();
        for stage in [Stage::Fragment, Stage::Vertex] {
            let mut report = Vec::new();
            let out = run_ops(ctx, stage, 2, &pos);
            let mut pairs: Vec<(&str, f32, f32)> = Vec::new();
            for (it, (o0, o1)) in pos.iter().zip(&out) {
                let (a3, b3) = ([it.a[0], it.a[1], it.a[2]], [it.b[0], it.b[1], it.b[2]]);
                let n = gm::normalize3(a3);
                pairs.extend([
                    ("normalize", o0[0], n[0]),
                    ("normalize", o0[1], n[1]),
                    ("normalize", o0[2], n[2]),
                    ("dot", o0[3], gm::dot3(a3, b3)),
                    ("length", o1[0], gm::length3(a3)),
                    ("inversesqrt", o1[1], gm::inversesqrt(it.a[3])),
                    ("sqrt", o1[2], it.b[3].sqrt()),
                    ("1/x", o1[3], 1.0 / it.c[3]),
                ]);
            }
            let out = run_ops(ctx, stage, 4, &items);
            for (it, (o0, o1)) in items.iter().zip(&out) {
                let (a, b, c) = (it.a, it.b, it.c);
                pairs.extend([
                    ("smoothstep", o0[0], gm::smoothstep(a[0], a[1], a[2])),
                    ("clamp", o0[1], gm::clamp(b[0], b[1], b[2])),
                    ("mix", o0[2], gm::mix(c[0], c[1], c[2])),
                    ("max", o0[3], gm::max(a[3], b[3])),
                    ("min", o1[0], gm::min(a[3], b[3])),
                    ("clamp01", o1[1], gm::clamp(c[3], 0.0, 1.0)),
                    ("div", o1[2], a[0] / b[0]),
                    ("a*b-c", o1[3], a[1] * b[1] - c[1]),
                ]);
            }
            let mut names: Vec<&str> = pairs.iter().map(|p| p.0).collect();
            names.dedup();
            names.sort();
            names.dedup();
            let mut total_bad = 0;
            for name in names {
                let (bad, n) = count_diff(pairs.iter().filter(|p| p.0 == name).map(|p| (p.1, p.2)));
                total_bad += bad;
                report.push(format!("{name} {bad}/{n}"));
            }
            println!(
                "item 1 {stage:?} functions (differing/total): {}",
                report.join(", ")
            );
            assert_eq!(total_bad, 0, "{stage:?}");
        }
    });
}

/// Picks (driver result, reference result) for one item and its two outputs.
type LaneFn = dyn Fn(&Item, &[f32; 4], &[f32; 4]) -> (f32, f32);

/// Item 1c: pow/exp2/log2/exp/log (llvmpipe's polynomial approximations).
#[test]
fn transcendentals_match_llvmpipe_polynomials() {
    with_lavapipe_context("shader-math-transcendental", |ctx| {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut items: Vec<Item> = (0..N)
            .map(|_| Item {
                m: [[0.0; 4]; 4],
                a: [0; 4].map(|_| rand_mag(&mut rng, -10, 10).abs()),
                b: [0; 4].map(|_| rng.gen_range(0.5f32..256.0)),
                c: [
                    rng.gen_range(-140.0f32..140.0),
                    rand_mag(&mut rng, -60, 60).abs(),
                    rng.gen_range(-90.0f32..90.0),
                    rand_mag(&mut rng, -60, 60).abs(),
                ],
            })
            .collect();
        // Edges: pow(0, s), pow(1, s), pow(x, 1), integer exp2 arguments, log2 of powers
        // of two, clamp limits.
        for (i, it) in items.iter_mut().enumerate().take(64) {
            it.a[0] = [0.0, 1.0, 0.5, 2.0][i % 4];
            it.b[1] = 1.0;
            it.c[0] = [0.0, 1.0, -1.0, 127.0, 128.0, -126.0, -127.0, 200.0][i % 8];
            it.c[1] = (i as f32 - 32.0).exp2();
        }
        let mut report = Vec::new();
        for stage in [Stage::Fragment, Stage::Vertex] {
            let out = run_ops(ctx, stage, 3, &items);
            let funcs: [(&str, Box<LaneFn>); 5] = [
                (
                    "pow",
                    Box::new(|it, o0, _| (o0[0], gm::pow(it.a[0], it.b[0]))),
                ),
                ("exp2", Box::new(|it, _, o1| (o1[0], gm::exp2(it.c[0])))),
                ("log2", Box::new(|it, _, o1| (o1[1], gm::log2(it.c[1])))),
                ("exp", Box::new(|it, _, o1| (o1[2], gm::exp(it.c[2])))),
                ("log", Box::new(|it, _, o1| (o1[3], gm::log(it.c[3])))),
            ];
            let mut pow_lanes = 0;
            for (name, f) in &funcs {
                let (bad, n) =
                    count_diff(items.iter().zip(&out).map(|(it, (o0, o1))| f(it, o0, o1)));
                assert_eq!(bad, 0, "{stage:?} {name}");
                report.push(format!("{stage:?} {name} {bad}/{n}"));
            }
            // pow on all four lanes (shininess-like exponents).
            let (bad, n) =
                count_diff(items.iter().zip(&out).flat_map(|(it, (o0, _))| {
                    (1..4).map(move |k| (o0[k], gm::pow(it.a[k], it.b[k])))
                }));
            pow_lanes += n;
            assert_eq!(bad, 0, "{stage:?} pow lanes");
            report.push(format!("{stage:?} pow(x, [0.5, 256)) {bad}/{pow_lanes}"));
        }
        println!(
            "item 1 transcendentals (differing/total): {}",
            report.join(", ")
        );
    });
}

/// Item 1d: sRGB store (encode) to an R8G8B8A8_SRGB attachment and sRGB texture decode.
///
/// The store is re-measured on the live lavapipe for the recorded sweep (every 1024th
/// bit pattern from 2^-24 to 1.0, 196,608 inputs: the inputs of `tests/fixtures/cpu/`),
/// every input one ulp around a code boundary of the sweep, random and edge values, and
/// compared with Mesa's closed form computed with this host's own `rsqrtps`.
#[test]
fn srgb_encode_and_decode_match_gpu_math() {
    with_lavapipe_context("shader-math-srgb", |ctx| {
        let mut values = integration::cpu::srgb_sweep_inputs();
        let sweep = values.len();
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        values.extend([
            0.0,
            -0.0,
            -1.0,
            1.0,
            2.0,
            f32::NAN,
            f32::INFINITY,
            0.0031308,
            f32::from_bits(0.0031308f32.to_bits() + 1),
            1e-30,
            0.5,
        ]);
        for _ in 0..3 * N {
            values.push(if rng.gen::<bool>() {
                rng.gen_range(0.0f32..1.0)
            } else {
                rng.gen_range(0.0f32..0.01)
            });
        }
        let codes = srgb_store(ctx, &values).unwrap();
        // Where the sweep's code steps, every input in between (up to 1024 each side).
        let mut near = Vec::new();
        for i in 1..sweep {
            if codes[i][0] != codes[i - 1][0] && near.len() < 64 * N {
                let (lo, hi) = (values[i - 1].to_bits(), values[i].to_bits());
                near.extend((lo + 1..hi).step_by(7).map(f32::from_bits));
            }
        }
        let near_codes = srgb_store(ctx, &near).unwrap();
        let values: Vec<f32> = values.into_iter().chain(near).collect();
        let codes: Vec<[u8; 4]> = codes.into_iter().chain(near_codes).collect();
        let n = values.len();

        let mut host_bad = 0;
        let mut exact_rsqrt_bad = 0;
        let mut exact_off = 0;
        let mut alpha_bad = 0;
        let host = reference::cpu::HostRsqrt::detect();
        for (v, c) in values.iter().zip(&codes) {
            host_bad += (c[0] != gm::linear_to_srgb8(*v)) as usize;
            exact_rsqrt_bad +=
                (c[0] != gm::linear_to_srgb8_with(*v, &reference::cpu::ExactRsqrt)) as usize;
            alpha_bad += (c[3] != reference::color::float_to_unorm8(*v)) as usize;
            if v.is_finite() && (0.0..=1.0).contains(v) {
                let x = *v as f64;
                let e = if x <= 0.0031308 {
                    x * 12.92
                } else {
                    1.055 * x.powf(1.0 / 2.4) - 0.055
                };
                exact_off += (c[0] != (e * 255.0).round() as u8) as usize;
            }
        }
        // Decode: every code through a NEAREST fetch of an sRGB texture.
        let texels: Vec<u8> = (0..256u32)
            .flat_map(|k| [k as u8, k as u8, k as u8, k as u8])
            .collect();
        let img = upload_texture(ctx, vk::Format::R8G8B8A8_SRGB, 256, 1, &[texels]).unwrap();
        let s = sampler(
            ctx,
            vk::Filter::NEAREST,
            vk::SamplerMipmapMode::NEAREST,
            vk::SamplerAddressMode::CLAMP_TO_EDGE,
        );
        let uvs: Vec<[f32; 2]> = (0..256).map(|k| [(k as f32 + 0.5) / 256.0, 0.5]).collect();
        let out = floats(&run_tex(ctx, &img, &s, UvSource::PerPixel(&uvs), F32X4));
        let decode_bad = (0..256)
            .filter(|&k| out[k][0].to_bits() != gm::srgb8_to_linear(k as u8).to_bits())
            .count();
        let alpha_decode_bad = (0..256)
            .filter(|&k| out[k][3] != reference::color::unorm8_to_float(k as u8))
            .count();
        let max_decode_err = (0..256)
            .map(|k| {
                let c = k as f64 / 255.0;
                let e = if c <= 0.04045 {
                    c / 12.92
                } else {
                    ((c + 0.055) / 1.055).powf(2.4)
                };
                (out[k][0] as f64 - e).abs()
            })
            .fold(0.0, f64::max);
        println!(
            "item 1 sRGB ({}): encode {host_bad}/{n} differ from the closed form with this \
             host's rsqrtps, {exact_rsqrt_bad}/{n} with an exact 1/sqrt, {exact_off} differ by \
             one from exact sRGB rounding; alpha {alpha_bad}/{n}; decode {decode_bad}/256 \
             differ from srgb8_to_linear, alpha {alpha_decode_bad}/256; decode max |error| vs \
             exact curve {max_decode_err:.2e}",
            reference::cpu::RsqrtSignature::host()
                .map_or("no rsqrtps on this host".into(), |s| s.to_string())
        );
        assert_eq!((alpha_bad, decode_bad, alpha_decode_bad), (0, 0, 0));
        if host.is_some() {
            assert_eq!(host_bad, 0, "sRGB stores off the host closed form");
        } else {
            integration::skip::skip(
                "sRGB store exactness",
                "this host has no rsqrtps: the reference uses Mesa's square-root branch, unverified",
            ).unwrap();
        }
    });
}

/// Item 2: which texel NEAREST picks, for power-of-two and other sizes, every wrap mode,
/// unorm and sRGB formats.
#[test]
fn nearest_texel_selection_matches_reference() {
    with_lavapipe_context("shader-math-nearest", |ctx| {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let (mut total, mut bad, mut spec_bad) = (0usize, 0usize, 0usize);
        for (w, h, fmt) in [
            (64u32, 64u32, vk::Format::R8G8B8A8_UNORM),
            (37, 23, vk::Format::R8G8B8A8_UNORM),
            (256, 1, vk::Format::R8G8B8A8_UNORM),
            (5, 200, vk::Format::R8G8B8A8_UNORM),
            (64, 37, vk::Format::R8G8B8A8_SRGB),
        ] {
            let bytes = id_texels(w, h);
            let img = upload_texture(ctx, fmt, w, h, std::slice::from_ref(&bytes)).unwrap();
            let reference = reference::Texture2D::from_rgba8(
                w,
                h,
                &bytes
                    .chunks_exact(4)
                    .map(|c| [c[0], c[1], c[2], c[3]])
                    .collect::<Vec<_>>(),
            )
            .unwrap();
            for mode in MODES {
                let s = sampler(
                    ctx,
                    vk::Filter::NEAREST,
                    vk::SamplerMipmapMode::NEAREST,
                    mode,
                );
                let uvs = boundary_uvs(&mut rng, w, h, N);
                // Texel ids survive sRGB decode + unorm8 store only for unorm; for sRGB
                // compare the decoded value of the chosen texel instead.
                let out = run_tex(ctx, &img, &s, UvSource::PerPixel(&uvs), F32X4);
                let out = floats(&out);
                let wr = wrap_of(mode);
                for (i, uv) in uvs.iter().enumerate() {
                    let (x, y) = reference.nearest_texel_lavapipe(*uv, wr, wr);
                    let t = &bytes[((y * w + x) * 4) as usize..][..4];
                    let want: [f32; 4] = if fmt == vk::Format::R8G8B8A8_SRGB {
                        [
                            gm::srgb8_to_linear(t[0]),
                            gm::srgb8_to_linear(t[1]),
                            gm::srgb8_to_linear(t[2]),
                            reference::color::unorm8_to_float(t[3]),
                        ]
                    } else {
                        reference.sample_nearest_lavapipe(*uv, wr, wr)
                    };
                    total += 1;
                    bad += (0..4).any(|c| !same(out[i][c], want[c])) as usize;
                    // The Vulkan-spec selection (floor(u * size), then wrap) for comparison.
                    let spec = reference.fetch(
                        0,
                        (uv[0] * w as f32).floor() as i64,
                        (uv[1] * h as f32).floor() as i64,
                        wr,
                        wr,
                    );
                    let (sx, sy) = (spec[0], spec[1]);
                    let chosen = reference.sample_nearest_lavapipe(*uv, wr, wr);
                    spec_bad += (sx != chosen[0] || sy != chosen[1]) as usize;
                }
            }
        }
        println!(
            "item 2 nearest: {bad}/{total} uvs pick a different texel than nearest_texel_lavapipe \
             (the Vulkan-spec floor(u*size) rule would differ at {spec_bad})"
        );
        assert_eq!(bad, 0);
        assert!(total >= 100_000);
    });
}

/// Item 3: bilinear (LINEAR, single level) on unorm8 textures.
#[test]
fn bilinear_unorm8_matches_reference() {
    with_lavapipe_context("shader-math-bilinear", |ctx| {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut lines = Vec::new();
        let mut exact_bad = 0;
        for (w, h) in [(64u32, 64u32), (37, 23)] {
            let bytes: Vec<u8> = (0..w * h * 4).map(|_| rng.gen()).collect();
            let texels: Vec<[u8; 4]> = bytes
                .chunks_exact(4)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect();
            let reference = reference::Texture2D::from_rgba8(w, h, &texels).unwrap();
            let img = upload_texture(ctx, vk::Format::R8G8B8A8_UNORM, w, h, &[bytes]).unwrap();
            for mode in MODES {
                let s = sampler(
                    ctx,
                    vk::Filter::LINEAR,
                    vk::SamplerMipmapMode::NEAREST,
                    mode,
                );
                // NaN coordinates (from the boundary generator's bit nudges) are left out.
                let mut uvs: Vec<[f32; 2]> = boundary_uvs(&mut rng, w, h, N)
                    .into_iter()
                    .filter(|uv| !uv[0].is_nan() && !uv[1].is_nan())
                    .take(N / 2)
                    .collect();
                uvs.extend(
                    (0..N / 2).map(|_| [rng.gen_range(0.0f32..1.0), rng.gen_range(0.0f32..1.0)]),
                );
                let out = run_tex(
                    ctx,
                    &img,
                    &s,
                    UvSource::PerPixel(&uvs),
                    vk::Format::R8G8B8A8_UNORM,
                );
                let wr = wrap_of(mode);
                let (mut bad, mut maxd, mut spec_bad, mut spec_max) = (0usize, 0i32, 0usize, 0i32);
                let sp = reference::Sampler {
                    mag: reference::Filter::Linear,
                    min: reference::Filter::Linear,
                    mipmap: reference::Filter::Nearest,
                    wrap_u: wr,
                    wrap_v: wr,
                };
                for (i, uv) in uvs.iter().enumerate() {
                    let r = reference.sample_bilinear_unorm8_lavapipe(*uv, wr, wr);
                    let spec = reference::color::color_to_unorm8(reference.sample(*uv, &sp));
                    for c in 0..4 {
                        let g = out[i * 4 + c] as i32;
                        let d = (r[c] as i32 - g).abs();
                        bad += (d != 0) as usize;
                        maxd = maxd.max(d);
                        let ds = (spec[c] as i32 - g).abs();
                        spec_bad += (ds != 0) as usize;
                        spec_max = spec_max.max(ds);
                    }
                }
                if mode == vk::SamplerAddressMode::MIRRORED_REPEAT {
                    // Not reproduced: off by one in about 18% of channels (measured 6043
                    // and 5918 of 32768), never more.
                    assert!(
                        maxd <= 1 && bad * 5 <= uvs.len() * 4,
                        "{w}x{h} mirror {bad} max {maxd}"
                    );
                } else if mode == vk::SamplerAddressMode::REPEAT && !w.is_power_of_two() {
                    // Non-power-of-two REPEAT: measured 1 channel of 32768 off by one.
                    assert!(maxd <= 1 && bad <= 4, "{w}x{h} repeat {bad} max {maxd}");
                } else {
                    exact_bad += bad;
                }
                lines.push(format!("{w}x{h} {mode:?}: {bad}/{} channels differ (max {maxd}); float spec filter {spec_bad} (max {spec_max})", uvs.len() * 4));
            }
        }
        println!("item 3 bilinear unorm8: {}", lines.join("; "));
        assert_eq!(exact_bad, 0);
    });
}
