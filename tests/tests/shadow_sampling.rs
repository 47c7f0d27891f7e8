//! Depth-comparison sampling as lavapipe does it, measured on the driver and checked
//! against `reference::shadow` bit for bit: `texture(sampler2DShadow, vec3(uv, ref))` on
//! `D32_SFLOAT` (and `D16_UNORM`) images with every compare op, NEAREST and LINEAR
//! (2x2 PCF) filters, CLAMP_TO_EDGE and CLAMP_TO_BORDER (opaque white, transparent
//! black) addressing. The queries include texel boundaries and centres (and one ulp
//! either side), manual-PCF offsets `uv + vec2(i, j) / size`, the edges, huge and
//! non-finite coordinates, references equal to a texel (ties), outside [0, 1], denormal
//! and NaN, and texels 0, 1, -0, negative, above 1, denormal and NaN.

#![forbid(unsafe_code)]

use engine::descriptors::{Binding, Sampler};
use engine::resources::{Buffer, Image, ImageDesc};
use engine::{vk, Context};
use integration::probe::{floats, render, F32X4, H, W};
use integration::with_lavapipe_context;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reference::shadow::{
    d16_to_float_lavapipe, BorderColor, DepthTexture, ShadowSampler, ShadowWrap,
};
use reference::{CompareOp, Filter};

const OPS: [CompareOp; 8] = [
    CompareOp::Never,
    CompareOp::Less,
    CompareOp::Equal,
    CompareOp::LessOrEqual,
    CompareOp::Greater,
    CompareOp::NotEqual,
    CompareOp::GreaterOrEqual,
    CompareOp::Always,
];

const EDGE: ShadowWrap = ShadowWrap::ClampToEdge;
const WHITE: ShadowWrap = ShadowWrap::ClampToBorder(BorderColor::OpaqueWhite);
const BLACK: ShadowWrap = ShadowWrap::ClampToBorder(BorderColor::TransparentBlack);

fn vk_op(op: CompareOp) -> vk::CompareOp {
    match op {
        CompareOp::Never => vk::CompareOp::NEVER,
        CompareOp::Less => vk::CompareOp::LESS,
        CompareOp::Equal => vk::CompareOp::EQUAL,
        CompareOp::LessOrEqual => vk::CompareOp::LESS_OR_EQUAL,
        CompareOp::Greater => vk::CompareOp::GREATER,
        CompareOp::NotEqual => vk::CompareOp::NOT_EQUAL,
        CompareOp::GreaterOrEqual => vk::CompareOp::GREATER_OR_EQUAL,
        CompareOp::Always => vk::CompareOp::ALWAYS,
    }
}

fn vk_wrap(w: ShadowWrap) -> (vk::SamplerAddressMode, Option<vk::BorderColor>) {
    match w {
        ShadowWrap::ClampToEdge => (vk::SamplerAddressMode::CLAMP_TO_EDGE, None),
        ShadowWrap::ClampToBorder(b) => (
            vk::SamplerAddressMode::CLAMP_TO_BORDER,
            Some(match b {
                BorderColor::TransparentBlack => vk::BorderColor::FLOAT_TRANSPARENT_BLACK,
                BorderColor::OpaqueBlack => vk::BorderColor::FLOAT_OPAQUE_BLACK,
                BorderColor::OpaqueWhite => vk::BorderColor::FLOAT_OPAQUE_WHITE,
            }),
        ),
    }
}

/// The Vulkan comparison sampler for `s` (one level, LOD clamped to 0).
fn make_sampler(ctx: &Context, s: &ShadowSampler) -> Sampler {
    let filter = match s.filter {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    };
    let (au, bu) = vk_wrap(s.wrap_u);
    let (av, bv) = vk_wrap(s.wrap_v);
    let border = bu.or(bv).unwrap_or(vk::BorderColor::FLOAT_OPAQUE_WHITE);
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(au)
        .address_mode_v(av)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .border_color(border)
        .compare_enable(true)
        .compare_op(vk_op(s.compare))
        .min_lod(0.0)
        .max_lod(0.0);
    Sampler::with_info(ctx, "shadow probe sampler", &info).unwrap()
}

/// Optimal-tiling format features of `format` (`VkFormatProperties3`).
fn features(ctx: &Context, format: vk::Format) -> vk::FormatFeatureFlags2 {
    ctx.optimal_tiling_features2(format)
}

/// A depth image (`format`, texel bytes row-major) uploaded and left in
/// SHADER_READ_ONLY_OPTIMAL.
fn upload_depth(ctx: &Context, format: vk::Format, w: u32, h: u32, bytes: &[u8]) -> Image {
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let image = Image::new(
        ctx,
        "shadow probe depth",
        ImageDesc::new(format, w, h),
        usage,
    )
    .unwrap();
    let staging = Buffer::with_data(
        ctx,
        "shadow probe texels",
        bytes,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )
    .unwrap();
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::DEPTH,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: w,
            height: h,
            depth: 1,
        });
    ctx.one_shot("upload shadow probe depth", |cmd| {
        cmd.upload_for_sampling(&staging, &image, &[region])
    })
    .unwrap();
    image
}

/// Samples `image` at every query through four samplers; returns W*H results each.
fn lavapipe_sample(
    ctx: &Context,
    image: &Image,
    samplers: &[ShadowSampler; 4],
    queries: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    assert_eq!(queries.len(), (W * H) as usize);
    let vk_samplers: Vec<Sampler> = samplers.iter().map(|s| make_sampler(ctx, s)).collect();
    let buf = Buffer::with_data(
        ctx,
        "shadow probe queries",
        bytemuck::cast_slice(queries),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )
    .unwrap();
    let push: [u32; 4] = [W, 0, 0, 0];
    let mut bindings = vec![Binding::Storage(&buf)];
    bindings.extend(vk_samplers.iter().map(|s| Binding::sampled(image, s)));
    let out = render(
        ctx,
        probekit::shaders::PROBE_FULLSCREEN_VERT,
        integration::shaders::PROBE_SHADOW_FRAG,
        vk::PrimitiveTopology::TRIANGLE_LIST,
        3,
        &[F32X4],
        &bindings,
        bytemuck::bytes_of(&push),
    )
    .unwrap();
    floats(&out[0])
}

/// `f` moved by `k` units in the last place (zero and non-finite values unchanged).
fn ulps(f: f32, k: i32) -> f32 {
    if f == 0.0 || !f.is_finite() {
        return f;
    }
    f32::from_bits((f.to_bits() as i64 + k as i64) as u32)
}

/// Texel values for a D32 texture: a palette of special values and random depths.
fn d32_texels(rng: &mut ChaCha8Rng, n: usize) -> Vec<f32> {
    let palette = [
        0.0f32,
        1.0,
        0.5,
        0.25,
        0.75,
        -0.0,
        -0.25,
        1.5,
        1e-40, // denormal
        f32::MIN_POSITIVE,
        0.1,
        1.0 / 3.0,
    ];
    let mut t: Vec<f32> = (0..n)
        .map(|i| {
            if i % 3 == 0 {
                palette[rng.gen_range(0..palette.len())]
            } else {
                rng.gen_range(0.0f32..1.0)
            }
        })
        .collect();
    // One NaN texel (ordered compares fail on it, NOT_EQUAL passes).
    t[n / 2 + 1] = f32::NAN;
    t
}

/// D16 codes whose lavapipe float is not the correctly rounded `k / 65535`.
fn d16_off_codes() -> Vec<u16> {
    (0..=65535u16)
        .filter(|&k| d16_to_float_lavapipe(k) != (k as f64 / 65535.0) as f32)
        .collect()
}

/// D16 codes: endpoints, neighbours of the ends, codes whose conversion is not correctly
/// rounded, and random codes.
fn d16_codes(rng: &mut ChaCha8Rng, n: usize) -> Vec<u16> {
    let palette = [0u16, 1, 2, 65535, 65534, 32767, 32768, 21845, 43690];
    let off = d16_off_codes();
    (0..n)
        .map(|i| match i % 3 {
            0 => palette[rng.gen_range(0..palette.len())],
            1 => off[rng.gen_range(0..off.len())],
            _ => rng.gen(),
        })
        .collect()
}

/// W*H queries (u, v, ref, 0) for `tex`.
fn queries(rng: &mut ChaCha8Rng, tex: &DepthTexture) -> Vec<[f32; 4]> {
    let (w, h) = (tex.width(), tex.height());
    let (wf, hf) = (w as f32, h as f32);
    let n = (W * H) as usize;
    let texels = tex.texels();
    let special_refs = [
        0.0f32,
        1.0,
        -0.0,
        0.5,
        -0.5,
        1.5,
        1e-40,
        -1e-40,
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        ulps(1.0, -1),
        ulps(1.0, 1),
    ];
    let pick_ref = |rng: &mut ChaCha8Rng, uv: [f32; 2]| -> f32 {
        match rng.gen_range(0..4) {
            // A tie with one of the texels around uv (or any texel).
            0 | 1 => {
                let x = ((uv[0] * wf - 0.5).floor() as i64 + rng.gen_range(0..2))
                    .clamp(0, w as i64 - 1);
                let y = ((uv[1] * hf - 0.5).floor() as i64 + rng.gen_range(0..2))
                    .clamp(0, h as i64 - 1);
                let t = texels[(y * w as i64 + x) as usize];
                if rng.gen_range(0..4) == 0 {
                    ulps(t, rng.gen_range(-1..=1))
                } else {
                    t
                }
            }
            2 => special_refs[rng.gen_range(0..special_refs.len())],
            _ => rng.gen_range(-0.25f32..1.25),
        }
    };
    let mut q = Vec::with_capacity(n);
    while q.len() < n {
        let uv: [f32; 2] = match q.len() % 8 {
            0 => [rng.gen_range(-0.25f32..1.25), rng.gen_range(-0.25f32..1.25)],
            // Texel boundaries, and one ulp either side.
            1 => [
                ulps(rng.gen_range(0..=w) as f32 / wf, rng.gen_range(-1..=1)),
                ulps(rng.gen_range(0..=h) as f32 / hf, rng.gen_range(-1..=1)),
            ],
            // Texel centres (bilinear weight 0 or exact halves).
            2 => [
                (rng.gen_range(0..w) as f32 + 0.5) / wf,
                (rng.gen_range(0..h) as f32 + 0.5) / hf,
            ],
            // Manual PCF: uv + vec2(i, j) / size around a random point.
            3 => {
                let base = [rng.gen_range(0.0f32..1.0), rng.gen_range(0.0f32..1.0)];
                let (i, j) = (rng.gen_range(-2..=2) as f32, rng.gen_range(-2..=2) as f32);
                [base[0] + i / wf, base[1] + j / hf]
            }
            // Edges.
            4 => {
                let e = [
                    0.0f32,
                    -0.0,
                    1.0,
                    0.5 / wf,
                    1.0 - 0.5 / wf,
                    -1e-7,
                    1.0 + 1e-7,
                    -0.5 / wf,
                    1.0 + 0.5 / wf,
                    ulps(1.0, -1),
                    ulps(1.0, 1),
                ];
                [e[rng.gen_range(0..e.len())], e[rng.gen_range(0..e.len())]]
            }
            // Far outside and non-finite.
            5 => {
                let s = [
                    1e20f32,
                    -1e20,
                    3e9,
                    -3e9,
                    f32::INFINITY,
                    f32::NEG_INFINITY,
                    f32::NAN,
                    0.5,
                    2.0,
                    -1.0,
                ];
                [s[rng.gen_range(0..s.len())], rng.gen_range(0.0f32..1.0)]
            }
            6 => {
                let s = [1e20f32, -1e20, f32::INFINITY, f32::NAN, 2.0, -1.0];
                [rng.gen_range(0.0f32..1.0), s[rng.gen_range(0..s.len())]]
            }
            // Near the centre of a 2x2 footprint: small random fractions.
            _ => [
                (rng.gen_range(0..w) as f32 + 0.5 + rng.gen_range(-0.01f32..0.01)) / wf,
                (rng.gen_range(0..h) as f32 + 0.5 + rng.gen_range(-0.01f32..0.01)) / hf,
            ],
        };
        let r = pick_ref(rng, uv);
        q.push([uv[0], uv[1], r, 0.0]);
    }
    q
}

fn same(a: f32, b: f32) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// Every sampler configuration to check, four per draw.
fn configs(linear: bool) -> Vec<[ShadowSampler; 4]> {
    let mut filters = vec![Filter::Nearest];
    if linear {
        filters.push(Filter::Linear);
    }
    let mut out = Vec::new();
    for filter in filters {
        for (wrap_u, wrap_v) in [(EDGE, EDGE), (WHITE, WHITE), (BLACK, BLACK), (EDGE, WHITE)] {
            for ops in OPS.chunks(4) {
                out.push(std::array::from_fn(|i| ShadowSampler {
                    filter,
                    compare: ops[i],
                    wrap_u,
                    wrap_v,
                }));
            }
        }
    }
    out
}

/// Tallies of one texture's run.
#[derive(Default)]
struct Tally {
    checked: usize,
    bad: usize,
    /// Results where the textbook (unfused, spec) arithmetic differs from lavapipe.
    spec_differs: usize,
    fractional: usize,
}

fn check_texture(
    ctx: &Context,
    label: &str,
    format: vk::Format,
    tex: &DepthTexture,
    bytes: &[u8],
    linear: bool,
    rng: &mut ChaCha8Rng,
) -> Tally {
    let image = upload_depth(ctx, format, tex.width(), tex.height(), bytes);
    let q = queries(rng, tex);
    let mut t = Tally::default();
    for samplers in configs(linear) {
        let got = lavapipe_sample(ctx, &image, &samplers, &q);
        for (qi, g) in q.iter().zip(&got) {
            for (c, s) in samplers.iter().enumerate() {
                let want = tex.sample_compare_lavapipe([qi[0], qi[1]], qi[2], s);
                t.checked += 1;
                if !same(g[c], want) {
                    t.bad += 1;
                    if t.bad <= 12 {
                        eprintln!(
                            "{label} {s:?} uv ({:e}, {:e}) ref {:e}: lavapipe {:e} ({:#x}), reference {:e} ({:#x})",
                            qi[0], qi[1], qi[2], g[c], g[c].to_bits(), want, want.to_bits()
                        );
                    }
                }
                let spec = tex.sample_compare_spec([qi[0], qi[1]], qi[2], s);
                t.spec_differs += !same(g[c], spec) as usize;
                t.fractional += (g[c] != 0.0 && g[c] != 1.0) as usize;
            }
        }
    }
    t
}

/// D32_SFLOAT (16x16 and 7x5) and D16_UNORM (16x16) shadow sampling: lavapipe equals
/// `DepthTexture::sample_compare_lavapipe` for every query and sampler (goal and result:
/// 0 mismatches).
#[test]
fn shadow_sampling_matches_reference() {
    with_lavapipe_context("shadow-sampling", |ctx| {
        let f32_feat = features(ctx, vk::Format::D32_SFLOAT);
        let d16_feat = features(ctx, vk::Format::D16_UNORM);
        let has = |f: vk::FormatFeatureFlags2, bit: vk::FormatFeatureFlags2| f.contains(bit);
        let cmp = vk::FormatFeatureFlags2::SAMPLED_IMAGE_DEPTH_COMPARISON;
        let lin = vk::FormatFeatureFlags2::SAMPLED_IMAGE_FILTER_LINEAR;
        println!(
            "format features: D32_SFLOAT depth comparison {}, linear filter {}; D16_UNORM depth comparison {}, linear filter {}",
            has(f32_feat, cmp),
            has(f32_feat, lin),
            has(d16_feat, cmp),
            has(d16_feat, lin)
        );
        // LINEAR with compareEnable needs only SAMPLED_IMAGE_DEPTH_COMPARISON
        // (VUID-vkCmdDraw-magFilter-04553 exempts comparison samplers from
        // SAMPLED_IMAGE_FILTER_LINEAR, which lavapipe does not report for depth formats).
        assert!(
            has(f32_feat, cmp),
            "D32_SFLOAT lacks SAMPLED_IMAGE_DEPTH_COMPARISON"
        );
        let mut rng = ChaCha8Rng::seed_from_u64(0x5ad0);
        let mut lines = Vec::new();
        let mut total_bad = 0;
        for (w, h) in [(16u32, 16u32), (7, 5)] {
            let texels = d32_texels(&mut rng, (w * h) as usize);
            let tex = DepthTexture::new(w, h, texels.clone()).unwrap();
            let t = check_texture(
                ctx,
                &format!("D32 {w}x{h}"),
                vk::Format::D32_SFLOAT,
                &tex,
                bytemuck::cast_slice(&texels),
                true,
                &mut rng,
            );
            total_bad += t.bad;
            lines.push(format!(
                "D32_SFLOAT {w}x{h}: {}/{} results differ ({} fractional; textbook arithmetic would differ on {})",
                t.bad, t.checked, t.fractional, t.spec_differs
            ));
        }
        if has(d16_feat, cmp) {
            let (w, h) = (16u32, 16u32);
            let codes = d16_codes(&mut rng, (w * h) as usize);
            let tex = DepthTexture::from_d16(w, h, &codes).unwrap();
            let t = check_texture(
                ctx,
                "D16 16x16",
                vk::Format::D16_UNORM,
                &tex,
                bytemuck::cast_slice(&codes),
                true,
                &mut rng,
            );
            total_bad += t.bad;
            lines.push(format!(
                "D16_UNORM {w}x{h}: {}/{} results differ ({} fractional; textbook arithmetic would differ on {})",
                t.bad, t.checked, t.fractional, t.spec_differs
            ));
        } else {
            lines.push("D16_UNORM: no depth comparison support, skipped".into());
        }
        // The D16 conversion is not the correctly rounded k / 65535 for every code.
        let off = d16_off_codes().len();
        lines.push(format!(
            "D16 codes whose lavapipe float is not round(k / 65535): {off}"
        ));
        println!("shadow sampling: {}", lines.join("; "));
        assert_eq!(total_bad, 0, "{}", lines.join("; "));
    });
}

/// The checker can fail: lavapipe's LINEAR LESS_OR_EQUAL results, compared with the
/// reference evaluated with LESS (wrong on every tie), disagree.
#[test]
fn shadow_checker_detects_wrong_reference() {
    with_lavapipe_context("shadow-sampling-negative", |ctx| {
        let mut rng = ChaCha8Rng::seed_from_u64(0xbad);
        let (w, h) = (8u32, 8u32);
        let texels = d32_texels(&mut rng, (w * h) as usize);
        let tex = DepthTexture::new(w, h, texels.clone()).unwrap();
        let image = upload_depth(
            ctx,
            vk::Format::D32_SFLOAT,
            w,
            h,
            bytemuck::cast_slice(&texels),
        );
        let q = queries(&mut rng, &tex);
        let right = ShadowSampler::default();
        let samplers = [right; 4];
        let got = lavapipe_sample(ctx, &image, &samplers, &q);
        let wrong = ShadowSampler {
            compare: CompareOp::Less,
            ..right
        };
        let (mut bad_right, mut bad_wrong) = (0, 0);
        for (qi, g) in q.iter().zip(&got) {
            let uv = [qi[0], qi[1]];
            bad_right += !same(g[0], tex.sample_compare_lavapipe(uv, qi[2], &right)) as usize;
            bad_wrong += !same(g[0], tex.sample_compare_lavapipe(uv, qi[2], &wrong)) as usize;
        }
        println!(
            "shadow checker: right op {bad_right}/{n} differ, LESS instead of LESS_OR_EQUAL {bad_wrong}/{n} differ",
            n = q.len()
        );
        assert_eq!(bad_right, 0);
        assert!(bad_wrong > 0, "a wrong compare op went unnoticed");
    });
}
