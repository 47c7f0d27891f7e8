//! Image probes: small rendered experiments whose pictures are compared with an answer.
//!
//! On a Vulkan device each probe renders its experiment and compares the picture with
//! the software reference's rendering of the same experiment (the reference follows
//! lavapipe exactly), or, where the reference does not model the feature (lines,
//! points), with the analytic answer of the specification's rules. On the reference
//! itself a probe compares the reference with the textbook or analytic answer where one
//! exists, and otherwise records the reference's picture as identical to itself (with a
//! note), so that the report can show it.
//!
//! Every probe is small (at most 256x256) and fast; any error (the `probekit` helpers
//! return them rather than panic) becomes a skipped finding with the reason.

use super::technique::{PassImage, Texels};
use super::{technique, Finding, ProbeInfo, Target};
use crate::images::{self, Picture};
use crate::model::{ImageRef, ProbeResult, Verdict};
use algorithms::Pixel;
use anyhow::{anyhow, bail, Context as _, Result};
use engine::binding::ShaderBind;
use engine::descriptors::{Binding, Sampler};
use engine::executor::{self, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState, ShaderStage,
};
use engine::pipeline::{Blend, DepthState, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, vk, Context};
use probekit::cases;
use probekit::lavapipe::Drawer;
use probekit::probe::{self as shader_probe, F32X4, H as PROBE_H, W as PROBE_W};
use probekit::refdraw::RefDrawer;
use probekit::scene::{ColorMode, DrawConfig, Frame, Msaa, Triangle, COUNT_STEP};
use reference::fixed::RasterRules;
use std::path::Path;
use std::process::Command;

const TRIANGLES: &str = "Triangles and MSAA";
const LINES: &str = "Lines and points";
const TEXTURING: &str = "Texturing";
const SHADING: &str = "Shading";
const TECHNIQUES: &str = "Techniques";

const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// Coverage probes draw this many triangles of a family on a target this size.
const COVERAGE_SIZE: (u32, u32) = (160, 120);
const COVERAGE_TRIANGLES: usize = 200;
const COVERAGE_SEED: u64 = 1;

/// Line and point probes draw on a 64x64 target.
const LINE_SIZE: u32 = 64;

/// The line modes of `VK_EXT_line_rasterization`, with their report names.
const LINE_MODES: [(&str, vk::LineRasterizationModeEXT); 3] = [
    ("bresenham", vk::LineRasterizationModeEXT::BRESENHAM),
    ("rectangular", vk::LineRasterizationModeEXT::RECTANGULAR),
    ("smooth", vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH),
];
const LINE_WIDTHS: [u32; 2] = [1, 3];
/// Smooth-line coverage is implementation-defined: the tolerance against exact area
/// coverage, in 8-bit steps.
const SMOOTH_TOLERANCE: u8 = 32;

/// Line segments between pixel centres, every direction, every major length odd (so the
/// ideal line never passes exactly half-way between two pixel centres of a column).
const SEGMENTS: [(Pixel, Pixel); 8] = [
    ((4, 4), (19, 8)),
    ((40, 4), (44, 19)),
    ((60, 30), (47, 36)),
    ((10, 60), (19, 53)),
    ((30, 60), (35, 41)),
    ((4, 30), (21, 30)),
    ((28, 14), (28, 27)),
    ((40, 50), (47, 43)),
];

const POINT_SIZES: [f32; 5] = [1.0, 2.0, 3.0, 5.0, 8.0];

const TECHNIQUE_SIZE: (u32, u32) = technique::SIZE;

const SRGB_EXPLANATION: &str = "lavapipe encodes linear values to sRGB with an \
    approximation (llvmpipe's `lp_build_linear_to_srgb`, `a * x^0.375 + b * x^0.5 + c` \
    built on the x86 `rsqrtps` estimate, whose low bits differ between CPU families): \
    about 6.5% of inputs come out one code away from exact sRGB rounding, and the same \
    input can store one code apart on two CPU families. The reference's \
    `linear_to_srgb8` follows Mesa's function step by step with the host CPU's own \
    `rsqrtps` (0 of 275,732 stores differ on lavapipe, tests/tests/shader_math.rs); elsewhere a \
    one-step difference at an sRGB store is this approximation.";

/// Runs the image probes on `target`, writing their pictures into `dir`.
///
/// `model` holds the rules measured of the device where they differ from lavapipe's
/// ([`super::measure::model_rules`]): a triangle probe that differs is then re-run on the
/// reference under them, and the residual is kept in the result.
pub fn run(target: Target<'_>, dir: &Path, model: Option<RasterRules>) -> Vec<Finding> {
    let mut out = Vec::new();
    let p = Probes { target, dir, model };
    for family in cases::list() {
        let info = info(
            &format!("coverage/{family}"),
            TRIANGLES,
            &format!(
                "{COVERAGE_TRIANGLES} triangles of the agreement family `{family}` ({}), \
                 seed {COVERAGE_SEED}, on {}x{} at 1x: white where covered, yellow where \
                 covered more than once",
                cases::describe(family).unwrap_or(""),
                COVERAGE_SIZE.0,
                COVERAGE_SIZE.1
            ),
        );
        out.push(p.finding(info, |i| p.coverage(i, family)));
    }
    out.push(p.finding(
        info(
            "msaa/resolve-4x",
            TRIANGLES,
            "64 triangles of the `soup` family with interpolated colours on 128x128 at 4x, \
             resolved (AVERAGE): the resolve must equal the reference's",
        ),
        |i| p.msaa(i),
    ));
    for (mode, vk_mode) in LINE_MODES {
        for width in LINE_WIDTHS {
            let info = info(
                &format!("lines/{mode}-w{width}"),
                LINES,
                &format!(
                    "eight {mode} lines of width {width} between pixel centres in every \
                     direction, on {LINE_SIZE}x{LINE_SIZE}; the answer is the \
                     specification's rule (the reference does not draw lines): {}",
                    line_rule(mode)
                ),
            );
            out.push(p.finding(info, |i| p.lines(i, mode, vk_mode, width)));
        }
    }
    for size in POINT_SIZES {
        let info = info(
            &format!("points/size-{size}"),
            LINES,
            &format!(
                "16 points of size {size} at sub-pixel offsets 0, 1/4, 1/2, 3/4 on \
                 {LINE_SIZE}x{LINE_SIZE}; the answer is the specification's square of side \
                 {size} centred on the point, pixel centres on the left and top edges \
                 included"
            ),
        );
        out.push(p.finding(info, |i| p.points(i, size)));
    }
    out.push(p.finding(
        info(
            "texturing/srgb",
            TEXTURING,
            "all 256 codes of an R8G8B8A8_SRGB texture fetched NEAREST (decode) and \
             written to an R8G8B8A8_SRGB target (encode): the round trip must give every \
             code back",
        ),
        |i| p.srgb(i),
    ));
    out.push(p.finding(
        info(
            "texturing/pcf",
            TEXTURING,
            "a 64x64 D32_SFLOAT depth map of three triangles sampled through a LINEAR \
             LESS_OR_EQUAL comparison sampler (2x2 PCF) on 128x128, the reference depth \
             growing from left to right; the answer is `reference::shadow`",
        ),
        |i| p.pcf(i),
    ));
    out.push(p.finding(
        info(
            "texturing/cube-edges",
            TEXTURING,
            "NEAREST lookups of a 16x16 checkered cube map, left: around the corner of \
             +X, +Y and +Z, right: across the edge between +X and +Z; the answer is the \
             reference's face and texel choice (`cube_texel_nearest_lavapipe`)",
        ),
        |i| p.cube_edges(i),
    ));
    out.push(p.finding(
        info(
            "shading/blend-8bit",
            SHADING,
            "alpha blending into R8G8B8A8_UNORM: a ramp of all 256 destination values in \
             each column, blended over with 64 source alphas (one per row) of a fixed \
             colour; the answer is the reference's 8-bit blend arithmetic",
        ),
        |i| p.blend(i),
    ));
    out.push(p.finding(
        info(
            "shading/derivatives",
            SHADING,
            "dFdxCoarse, dFdyCoarse (top), dFdxFine, dFdyFine (bottom) of f = x*x + 3xy at \
             pixel centres, written to a float target (shown as the low bits of 2*value); \
             coarse: the reference's quad differences, fine: the analytic per-row and \
             per-column differences",
        ),
        |i| p.derivatives(i),
    ));
    for t in technique::ALL {
        let info = info(
            &format!("techniques/{}", t.id()),
            TECHNIQUES,
            &format!(
                "{} at {}x{}, through the `techniques` library on the device and on the \
                 reference; within one step where sRGB stores round differently",
                t.describe(),
                TECHNIQUE_SIZE.0,
                TECHNIQUE_SIZE.1
            ),
        );
        out.push(p.finding(info, |i| p.technique(i, t)));
    }
    out
}

fn info(id: &str, group: &str, description: &str) -> ProbeInfo {
    ProbeInfo {
        id: id.to_owned(),
        group: group.to_owned(),
        description: description.to_owned(),
    }
}

fn line_rule(mode: &str) -> &'static str {
    match mode {
        "bresenham" => {
            "the diamond-exit rule (for these lines: the textbook Bresenham without its \
             last pixel), wider lines repeated along the minor axis"
        }
        "rectangular" => {
            "pixel centres inside the rectangle of the line's width around the segment, \
             ties by the top-left rule"
        }
        _ => "alpha = the exact area of the rectangle within each pixel",
    }
}

/// Why a probe is skipped rather than failed.
#[derive(Debug)]
struct Skip(String);

impl std::fmt::Display for Skip {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Skip {}

struct Probes<'a> {
    target: Target<'a>,
    dir: &'a Path,
    model: Option<RasterRules>,
}

impl Probes<'_> {
    fn id(&self) -> &str {
        self.target.id()
    }

    /// Runs one probe; an error becomes a skipped finding.
    fn finding(
        &self,
        info: ProbeInfo,
        f: impl FnOnce(&ProbeInfo) -> Result<ProbeResult>,
    ) -> Finding {
        super::attributed(self.target, &info.id.clone(), || {
            self.finding_inner(info, f)
        })
    }

    fn finding_inner(
        &self,
        info: ProbeInfo,
        f: impl FnOnce(&ProbeInfo) -> Result<ProbeResult>,
    ) -> Finding {
        match f(&info) {
            Ok(mut result) => {
                result.device = self.id().to_owned();
                Finding {
                    probe: info,
                    result,
                    measured: Vec::new(),
                }
            }
            Err(e) => {
                let why = match e.downcast_ref::<Skip>() {
                    Some(s) => s.0.clone(),
                    None => format!("error: {e:#}"),
                };
                Finding::skipped(info, &self.target, why)
            }
        }
    }

    /// The device's picture against the reference's, or on the reference the reference's
    /// picture against itself with `note`.
    fn against_reference(
        &self,
        info: &ProbeInfo,
        device: Option<Picture>,
        reference: &Picture,
        tolerance: u8,
        note: &str,
    ) -> Result<ProbeResult> {
        match device {
            Some(got) => images::compare(
                self.dir,
                &info.id,
                self.id(),
                &got,
                reference,
                "reference",
                tolerance,
            ),
            None => {
                let mut r = images::compare(
                    self.dir,
                    &info.id,
                    "reference",
                    reference,
                    reference,
                    "reference",
                    0,
                )?;
                r.values.push(("note".into(), note.into()));
                Ok(r)
            }
        }
    }

    fn ctx(&self) -> Option<&Context> {
        match self.target {
            Target::Vulkan { ctx, .. } => Some(ctx),
            Target::Reference => None,
        }
    }

    // ---- Triangles and MSAA -------------------------------------------------------

    fn coverage(&self, info: &ProbeInfo, family: &str) -> Result<ProbeResult> {
        let (config, tris) = coverage_case(family)?;
        let reference = RefDrawer::new(config)
            .map_err(|e| anyhow!("reference target: {e}"))?
            .draw(&tris)
            .map_err(|e| anyhow!("reference draw: {e}"))?;
        let device = match self.ctx() {
            Some(ctx) => Some(coverage_picture(&Drawer::new(ctx, config)?.draw(&tris)?)?),
            None => None,
        };
        let mut r = self.against_reference(
            info,
            device.clone(),
            &coverage_picture(&reference)?,
            0,
            "the reference's own coverage (it follows lavapipe's rules; the textbook has \
             no single answer for ties)",
        )?;
        self.check_model(info, &mut r, device.as_ref(), |rules| {
            coverage_picture(&RefDrawer::with_rules(config, rules)?.draw(&tris)?)
        });
        Ok(r)
    }

    /// Where `r` differs and the device was measured to rasterise by other rules, re-runs
    /// the reference under them (`rerun`) and records what still differs.
    fn check_model(
        &self,
        info: &ProbeInfo,
        r: &mut ProbeResult,
        device: Option<&Picture>,
        rerun: impl FnOnce(RasterRules) -> Result<Picture>,
    ) {
        let (Some(rules), Some(got), Some(stats)) = (self.model, device, r.stats.as_ref()) else {
            return;
        };
        if r.verdict != Verdict::Different {
            return;
        }
        let checked = rerun(rules).and_then(|model| {
            images::model_check(
                self.dir,
                &info.id,
                self.id(),
                got,
                stats.differing,
                &model,
                super::measure::model_parameters(&rules),
            )
        });
        match checked {
            Ok(m) => r.model = Some(m),
            Err(e) => r
                .values
                .push(("re-run on the reference".into(), format!("failed: {e:#}"))),
        }
    }

    fn msaa(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let (w, h) = (128, 128);
        let case = cases::generate("soup", 2, 64, w, h).ok_or_else(|| anyhow!("no soup"))?;
        let config = DrawConfig {
            color: ColorMode::Smooth,
            viewport: case.viewport,
            scissor: case.scissor,
            ..DrawConfig::new(w, h, Msaa::X4)
        };
        let reference = RefDrawer::new(config)
            .map_err(|e| anyhow!("reference target: {e}"))?
            .draw(&case.triangles)
            .map_err(|e| anyhow!("reference draw: {e}"))?;
        let device = match self.ctx() {
            Some(ctx) => Some(resolved_picture(
                &Drawer::new(ctx, config)?.draw(&case.triangles)?,
            )?),
            None => None,
        };
        let mut r = self.against_reference(
            info,
            device.clone(),
            &resolved_picture(&reference)?,
            0,
            "the reference's own resolve (four samples decoded as k * (1/255), summed, \
             times 0.25, rounded)",
        )?;
        self.check_model(info, &mut r, device.as_ref(), |rules| {
            resolved_picture(&RefDrawer::with_rules(config, rules)?.draw(&case.triangles)?)
        });
        Ok(r)
    }

    // ---- Lines and points ---------------------------------------------------------

    fn lines(
        &self,
        info: &ProbeInfo,
        mode: &str,
        vk_mode: vk::LineRasterizationModeEXT,
        width: u32,
    ) -> Result<ProbeResult> {
        let n = LINE_SIZE;
        let answer = line_answer(mode, width);
        let (mut result, got_pixels) = match self.ctx() {
            Some(ctx) => {
                if !ctx.info().line_rasterization {
                    return Err(Skip(format!(
                        "VK_EXT_line_rasterization is not enabled on {}",
                        ctx.info().name
                    ))
                    .into());
                }
                if width > 1 && ctx.info().features.wide_lines != vk::TRUE {
                    return Err(Skip(format!(
                        "{} does not support wideLines (lines wider than 1)",
                        ctx.info().name
                    ))
                    .into());
                }
                let (supported, feature) = ctx.info().line_modes.supports(vk_mode);
                if !supported {
                    return Err(
                        Skip(format!("{} does not support {feature}", ctx.info().name)).into(),
                    );
                }
                let smooth = vk_mode == vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH;
                let mut verts = Vec::new();
                for (a, b) in SEGMENTS {
                    for p in [a, b] {
                        verts.push((
                            pixel_to_clip(p.0 as f32 + 0.5, p.1 as f32 + 0.5, n),
                            [1.0; 4],
                        ));
                    }
                }
                let pipe = color_pipeline(
                    ctx,
                    vk::PrimitiveTopology::LINE_LIST,
                    Some(vk_mode),
                    width as f32,
                    if smooth { Blend::Alpha } else { Blend::Off },
                )?;
                let bytes = draw_layers(ctx, n, n, &[(&pipe, &verts)])?;
                let got = alpha_picture(n, n, &bytes)?;
                let lit = lit(&got);
                let tolerance = if smooth { SMOOTH_TOLERANCE } else { 0 };
                let mut r = images::compare(
                    self.dir,
                    &info.id,
                    self.id(),
                    &got,
                    &answer,
                    "specification rule",
                    tolerance,
                )?;
                // The explanations are lavapipe's code paths: another driver's lines
                // are not explained by them.
                let lavapipe = self.ctx().is_some_and(|c| c.info().is_lavapipe());
                if r.verdict != Verdict::Identical && lavapipe {
                    r.explanation = line_explanation(mode, width);
                }
                (r, lit)
            }
            None => {
                let mut r = images::compare(
                    self.dir,
                    &info.id,
                    "reference",
                    &answer,
                    &answer,
                    "specification rule",
                    0,
                )?;
                r.values.push((
                    "note".into(),
                    "the reference does not rasterise lines; shown: the specification's \
                     answer the devices are judged against"
                        .into(),
                ));
                (r, lit(&answer))
            }
        };
        if width == 1 {
            let textbook: Vec<Pixel> = SEGMENTS
                .iter()
                .flat_map(|&(a, b)| algorithms::lines::bresenham(a, b))
                .collect();
            let pic = pixels_picture(n, n, &textbook);
            let file = images::file_name(&info.id, self.id(), "textbook");
            save(&pic, &self.dir.join(&file))?;
            result.images.push(ImageRef {
                label: "textbook Bresenham".into(),
                file,
            });
            let textbook_set: std::collections::BTreeSet<Pixel> = textbook.into_iter().collect();
            let got_set: std::collections::BTreeSet<Pixel> = got_pixels.into_iter().collect();
            let differing = textbook_set.symmetric_difference(&got_set).count();
            result.values.push((
                "pixels differing from the textbook".into(),
                differing.to_string(),
            ));
        }
        Ok(result)
    }

    fn points(&self, info: &ProbeInfo, size: f32) -> Result<ProbeResult> {
        let n = LINE_SIZE;
        let centres: Vec<(f32, f32)> = (0..4)
            .flat_map(|j| (0..4).map(move |i| (i, j)))
            .map(|(i, j)| {
                let off = [0.0, 0.25, 0.5, 0.75];
                (
                    8.0 + 16.0 * i as f32 + off[i] + 0.5,
                    8.0 + 16.0 * j as f32 + off[j] + 0.5,
                )
            })
            .collect();
        let mut answer = vec![0u8; (n * n * 4) as usize];
        for &(cx, cy) in &centres {
            let (lo_x, hi_x) = (cx - size / 2.0, cx + size / 2.0);
            let (lo_y, hi_y) = (cy - size / 2.0, cy + size / 2.0);
            for y in 0..n {
                for x in 0..n {
                    let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                    if lo_x <= px && px < hi_x && lo_y <= py && py < hi_y {
                        answer[((y * n + x) * 4) as usize..][..4].copy_from_slice(&[255; 4]);
                    }
                }
            }
        }
        for px in answer.chunks_mut(4) {
            px[3] = 255;
        }
        let answer = Picture::new(n, n, answer)?;
        match self.ctx() {
            Some(ctx) => {
                let verts: Vec<([f32; 4], [f32; 4])> = centres
                    .iter()
                    .map(|&(x, y)| {
                        let mut p = pixel_to_clip(x, y, n);
                        p[2] = size;
                        (p, [1.0; 4])
                    })
                    .collect();
                let pipe = color_pipeline(
                    ctx,
                    vk::PrimitiveTopology::POINT_LIST,
                    None,
                    1.0,
                    Blend::Off,
                )?;
                let bytes = draw_layers(ctx, n, n, &[(&pipe, &verts)])?;
                let got = alpha_picture(n, n, &bytes)?;
                images::compare(
                    self.dir,
                    &info.id,
                    self.id(),
                    &got,
                    &answer,
                    "specification rule",
                    0,
                )
            }
            None => {
                let mut r = images::compare(
                    self.dir,
                    &info.id,
                    "reference",
                    &answer,
                    &answer,
                    "specification rule",
                    0,
                )?;
                r.values.push((
                    "note".into(),
                    "the reference does not rasterise points; shown: the specification's \
                     answer the devices are judged against"
                        .into(),
                ));
                Ok(r)
            }
        }
    }

    // ---- Texturing ----------------------------------------------------------------

    fn srgb(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let (w, h) = (PROBE_W, PROBE_H);
        let code = |i: u32| (i % 256) as u8;
        let reference: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let c = reference::gpu_math::linear_to_srgb8(reference::gpu_math::srgb8_to_linear(
                    code(i),
                ));
                [c, c, c, 255]
            })
            .collect();
        let reference = Picture::new(w, h, reference)?;
        let identity: Vec<u8> = (0..w * h)
            .flat_map(|i| [code(i), code(i), code(i), 255])
            .collect();
        let identity = Picture::new(w, h, identity)?;
        let Some(ctx) = self.ctx() else {
            let mut r = images::compare(
                self.dir,
                &info.id,
                "reference",
                &reference,
                &identity,
                "exact sRGB round trip",
                1,
            )?;
            r.values.push((
                "note".into(),
                "the reference's decode (`srgb8_to_linear`) and encode (`linear_to_srgb8`) \
                 against the identity"
                    .into(),
            ));
            return Ok(r);
        };
        let texels: Vec<u8> = (0..256u32)
            .flat_map(|k| [k as u8, k as u8, k as u8, 255])
            .collect();
        let img = shader_probe::upload_texture(ctx, vk::Format::R8G8B8A8_SRGB, 256, 1, &[texels])?;
        let sampler = Sampler::new(
            ctx,
            "report srgb",
            vk::Filter::NEAREST,
            vk::SamplerAddressMode::CLAMP_TO_EDGE,
        )?;
        let uvs: Vec<[f32; 4]> = (0..w * h)
            .map(|i| [(code(i) as f32 + 0.5) / 256.0, 0.5, 0.0, 0.0])
            .collect();
        let buf = storage(ctx, bytemuck::cast_slice(&uvs))?;
        let push = u32_bytes(&[0, w, 0, 0, 0, 0, 0, 0]);
        let out = shader_probe::render(
            ctx,
            probekit::shaders::PROBE_FULLSCREEN_VERT,
            probekit::shaders::PROBE_TEX_FRAG,
            vk::PrimitiveTopology::TRIANGLE_LIST,
            3,
            &[vk::Format::R8G8B8A8_SRGB],
            &[Binding::Storage(&buf), Binding::sampled(&img, &sampler)],
            &push,
        )?;
        let got = Picture::new(w, h, out[0].clone())?;
        let mut r = images::compare(
            self.dir,
            &info.id,
            self.id(),
            &got,
            &reference,
            "reference",
            1,
        )?;
        let off = got
            .rgba8
            .chunks(4)
            .zip(identity.rgba8.chunks(4))
            .take(256)
            .filter(|(a, b)| a[0] != b[0])
            .count();
        r.values
            .push(("codes not round-tripped (of 256)".into(), off.to_string()));
        if r.verdict != Verdict::Identical {
            r.explanation = Some(SRGB_EXPLANATION.into());
        }
        Ok(r)
    }

    fn pcf(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let (dw, n) = (64u32, 128u32);
        let tris = pcf_triangles();
        let config = DrawConfig {
            color: ColorMode::DepthOnly,
            depth: true,
            ..DrawConfig::new(dw, dw, Msaa::X1)
        };
        let depth = RefDrawer::new(config)
            .map_err(|e| anyhow!("reference target: {e}"))?
            .draw(&tris)
            .map_err(|e| anyhow!("reference draw: {e}"))?
            .depth
            .ok_or_else(|| anyhow!("no depth"))?;
        let map = reference::shadow::DepthTexture::new(dw, dw, depth)
            .map_err(|e| anyhow!("depth texture: {e}"))?;
        let sampler = reference::shadow::ShadowSampler::default();
        let scale = 1.0 / n as f32;
        let mut pixels = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
                let s = map.sample_compare_lavapipe([fx * scale, fy * scale], fx * scale, &sampler);
                let c = reference::color::float_to_unorm8(s);
                pixels.extend_from_slice(&[c, c, c, 255]);
            }
        }
        let reference = Picture::new(n, n, pixels)?;
        let device = match self.ctx() {
            Some(ctx) => Some(Picture::new(n, n, pcf_device(ctx, &tris, dw, n)?)?),
            None => None,
        };
        self.against_reference(
            info,
            device,
            &reference,
            0,
            "the reference's own PCF (`reference::shadow`, bit-exact with lavapipe in \
             tests/tests/shadow_sampling.rs)",
        )
    }

    fn cube_edges(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let size = 16u32;
        let (w, h) = (PROBE_W, PROBE_H);
        let faces = cube_faces(size);
        let dirs: Vec<[f32; 4]> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let u = (((x % 64) as f32) - 31.5) / 32.0 * 0.125;
                let v = ((y as f32) - 31.5) / 32.0 * 0.125;
                if x < 64 {
                    [1.0 + u, 1.0 + v, 1.0, 0.0]
                } else {
                    [1.0 + u, 8.0 * v, 1.0, 0.0]
                }
            })
            .collect();
        let reference: Vec<u8> = dirs
            .iter()
            .flat_map(|d| {
                let (f, tx, ty) =
                    reference::texture::cube_texel_nearest_lavapipe([d[0], d[1], d[2]], size);
                let i = ((ty * size + tx) * 4) as usize;
                [faces[f][i], faces[f][i + 1], faces[f][i + 2], 255]
            })
            .collect();
        let reference = Picture::new(w, h, reference)?;
        let device = match self.ctx() {
            Some(ctx) => {
                let cube = engine::scene::gpu::upload_cube(
                    ctx,
                    "report cube",
                    size,
                    [
                        &faces[0], &faces[1], &faces[2], &faces[3], &faces[4], &faces[5],
                    ],
                    UNORM,
                )?;
                let sampler = Sampler::new(
                    ctx,
                    "report cube",
                    vk::Filter::NEAREST,
                    vk::SamplerAddressMode::CLAMP_TO_EDGE,
                )?;
                let buf = storage(ctx, bytemuck::cast_slice(&dirs))?;
                let out = shader_probe::render(
                    ctx,
                    probekit::shaders::PROBE_FULLSCREEN_VERT,
                    probekit::shaders::PROBE_CUBE_FRAG,
                    vk::PrimitiveTopology::TRIANGLE_LIST,
                    3,
                    &[UNORM],
                    &[Binding::Storage(&buf), Binding::sampled(&cube, &sampler)],
                    &u32_bytes(&[w, 0, 0, 0]),
                )?;
                Some(Picture::new(w, h, out[0].clone())?)
            }
            None => None,
        };
        self.against_reference(
            info,
            device,
            &reference,
            0,
            "the reference's own face and texel choice (`cube_texel_nearest_lavapipe`, \
             equal to lavapipe's in tests/tests/cube_sampling.rs)",
        )
    }

    // ---- Shading ------------------------------------------------------------------

    fn blend(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let (w, h) = (256u32, 64u32);
        let dst = |x: u32| [x as u8, 255 - x as u8, (x * 7 % 256) as u8, 255u8];
        let src = |y: u32| [200u8, 60, 255, (4 * y + 1) as u8];
        let mut pixels = Vec::new();
        for y in 0..h {
            for x in 0..w {
                pixels
                    .extend_from_slice(&reference::BlendMode::AlphaSeparate.apply(src(y), dst(x)));
            }
        }
        let reference = Picture::new(w, h, pixels)?;
        let device = match self.ctx() {
            Some(ctx) => {
                let f = |c: [u8; 4]| c.map(|k| k as f32 / 255.0);
                let quad = |x0: f32, y0: f32, x1: f32, y1: f32, c: [f32; 4]| {
                    let q = |x: f32, y: f32| {
                        [x / w as f32 * 2.0 - 1.0, y / h as f32 * 2.0 - 1.0, 1.0, 1.0]
                    };
                    vec![
                        (q(x0, y0), c),
                        (q(x1, y0), c),
                        (q(x0, y1), c),
                        (q(x1, y0), c),
                        (q(x1, y1), c),
                        (q(x0, y1), c),
                    ]
                };
                let background: Vec<_> = (0..w)
                    .flat_map(|x| quad(x as f32, 0.0, x as f32 + 1.0, h as f32, f(dst(x))))
                    .collect();
                let overlay: Vec<_> = (0..h)
                    .flat_map(|y| quad(0.0, y as f32, w as f32, y as f32 + 1.0, f(src(y))))
                    .collect();
                let tri = vk::PrimitiveTopology::TRIANGLE_LIST;
                let opaque = color_pipeline(ctx, tri, None, 1.0, Blend::Off)?;
                let alpha = color_pipeline(ctx, tri, None, 1.0, Blend::Alpha)?;
                let bytes = draw_layers(ctx, w, h, &[(&opaque, &background), (&alpha, &overlay)])?;
                Some(Picture::new(w, h, bytes)?)
            }
            None => None,
        };
        self.against_reference(
            info,
            device,
            &reference,
            0,
            "the reference's own 8-bit blend (colour SRC_ALPHA / ONE_MINUS_SRC_ALPHA, \
             alpha ONE / ONE_MINUS_SRC_ALPHA: sat_add(mul_norm8(s, a), mul_norm8(d, 255 - \
             a)), as llvmpipe computes it)",
        )
    }

    fn derivatives(&self, info: &ProbeInfo) -> Result<ProbeResult> {
        let (w, h) = (PROBE_W, PROBE_H);
        let f = |x: u32, y: u32| {
            let (x, y) = (x as f32 + 0.5, y as f32 + 0.5);
            x * x + 3.0 * x * y
        };
        // Coarse: the quad's top-left pixel's differences for all four; fine: each row's
        // (ddx) and column's (ddy) own difference.
        let expected: Vec<[f32; 4]> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| {
                let (qx, qy) = (x & !1, y & !1);
                [
                    f(qx + 1, qy) - f(qx, qy),
                    f(qx, qy + 1) - f(qx, qy),
                    f(qx + 1, y) - f(qx, y),
                    f(x, qy + 1) - f(x, qy),
                ]
            })
            .collect();
        let answer = derivative_picture(w, h, &expected)?;
        let Some(ctx) = self.ctx() else {
            let mut r = images::compare(
                self.dir,
                &info.id,
                "reference",
                &answer,
                &answer,
                "reference",
                0,
            )?;
            r.values.push((
                "note".into(),
                "coarse: the reference's quad derivatives (top-left pixel's differences); \
                 fine: no reference model, the analytic per-row and per-column differences"
                    .into(),
            ));
            return Ok(r);
        };
        let out = shader_probe::render(
            ctx,
            probekit::shaders::PROBE_FULLSCREEN_VERT,
            crate::shaders::REPORT_DERIV_FRAG,
            vk::PrimitiveTopology::TRIANGLE_LIST,
            3,
            &[F32X4],
            &[],
            &u32_bytes(&[0, 0, 0, 0]),
        )?;
        let got = shader_probe::floats(&out[0]);
        let count = |c: usize| {
            got.iter()
                .zip(&expected)
                .filter(|(a, b)| a[c].to_bits() != b[c].to_bits())
                .count()
        };
        let mut r = images::compare(
            self.dir,
            &info.id,
            self.id(),
            &derivative_picture(w, h, &got)?,
            &answer,
            "reference (coarse) / analytic (fine)",
            0,
        )?;
        for (c, name) in ["dFdxCoarse", "dFdyCoarse", "dFdxFine", "dFdyFine"]
            .iter()
            .enumerate()
        {
            r.values.push((
                format!("{name}: values differing (of {})", w * h),
                count(c).to_string(),
            ));
        }
        let coarse_is_fine = got
            .iter()
            .filter(|v| v[0].to_bits() != v[2].to_bits() || v[1].to_bits() != v[3].to_bits())
            .count();
        r.values.push((
            "pixels where coarse differs from fine on the device".into(),
            coarse_is_fine.to_string(),
        ));
        if count(0) + count(1) > 0 && coarse_is_fine == 0 && count(2) + count(3) == 0 {
            r.explanation = Some(
                "lavapipe computes dFdxCoarse and dFdyCoarse exactly like the fine \
                 derivatives (gallivm's `lp_build_ddx`/`lp_build_ddy` difference each row \
                 and column of the 2x2 quad; NIR's coarse and fine variants reach the same \
                 code), so the coarse values differ from the quad's top-left differences on \
                 the bottom row (ddx) and right column (ddy) of every quad. GLSL allows \
                 this: coarse derivatives \"will possibly, but not necessarily\" use the \
                 current fragment's own neighbours."
                    .into(),
            );
        }
        Ok(r)
    }

    // ---- Techniques ---------------------------------------------------------------

    fn technique(&self, info: &ProbeInfo, t: technique::Technique) -> Result<ProbeResult> {
        let (w, h) = TECHNIQUE_SIZE;
        let (soft_passes, rgba) =
            technique::split_picture(t, technique::render_reference_passes(t, w, h)?)?;
        let soft = Picture::new(w, h, rgba)?;
        // On a device: TRIES times, each in a process of its own, so a driver that dies
        // now and then is a crash or a flake with its rate (deqp-runner's statuses), the
        // same standing run after run, rather than a pass one run and a flake the next.
        let mut died = Vec::new();
        let mut picture = None;
        let mut passes = Vec::new();
        let mut validation = Vec::new();
        if let Some(ctx) = self.ctx() {
            for _ in 0..TRIES {
                match technique_on_device(&ctx.info().name, t)? {
                    Ok(frame) => {
                        for v in frame.validation {
                            if !validation.contains(&v) {
                                validation.push(v);
                            }
                        }
                        if picture.is_none() {
                            picture = Some(frame.picture);
                            passes = frame.passes;
                        }
                    }
                    Err(how) => died.push(how),
                }
            }
        }
        let tries = TRIES;
        let rate = format!("{} of {tries}", died.len());
        if self.ctx().is_some() && picture.is_none() {
            return Ok(ProbeResult {
                device: self.id().to_owned(),
                verdict: Verdict::Crash(format!(
                    "its process died on all {tries} tries: {}",
                    died[0]
                )),
                values: vec![("tries that died".into(), rate)],
                ..ProbeResult::default()
            });
        }
        let on_device = picture.is_some();
        let mut r = self.against_reference(
            info,
            picture,
            &soft,
            1,
            "the technique's software half (the reference rasteriser)",
        )?;
        if matches!(r.verdict, Verdict::WithinTolerance(_)) {
            r.explanation = Some(SRGB_EXPLANATION.into());
        }
        if on_device {
            self.first_diverging_pass(info, &mut r, &passes, &soft_passes)?;
        }
        r.validation = validation;
        if !died.is_empty() {
            let finished = r.verdict.word();
            r.verdict = Verdict::Flake(format!(
                "its process died on {rate} tries ({}); the first that finished was {finished}",
                died[0]
            ));
            r.values.push(("tries that died".into(), rate));
        }
        Ok(r)
    }
}

impl Probes<'_> {
    /// Compares each depth pass of a technique frame (the shadow map, or each cube face)
    /// with the reference's, in the order the frame runs them, then the picture `r`
    /// already judged: the first that differs beyond its bound (0 codes for depth, the
    /// picture's tolerance for the lit pass) is named, with its images.
    fn first_diverging_pass(
        &self,
        info: &ProbeInfo,
        r: &mut ProbeResult,
        device: &[PassImage],
        reference: &[PassImage],
    ) -> Result<()> {
        if device.len() != reference.len() {
            bail!(
                "{}: the device read back {} depth passes, the reference has {}",
                info.id,
                device.len(),
                reference.len()
            );
        }
        let mut first = None;
        for (d, s) in device.iter().zip(reference) {
            let (Texels::D16(a), Texels::D16(b)) = (&d.texels, &s.texels) else {
                bail!("{}: pass {} is not a depth pass", info.id, d.name);
            };
            if d.name != s.name || a.len() != b.len() {
                bail!(
                    "{}: pass {} against {} ({} against {} texels)",
                    info.id,
                    d.name,
                    s.name,
                    a.len(),
                    b.len()
                );
            }
            let (mut differing, mut max) = (0usize, 0u16);
            for (x, y) in a.iter().zip(b) {
                let e = x.abs_diff(*y);
                differing += usize::from(e > 0);
                max = max.max(e);
            }
            let text = if differing == 0 {
                "identical".to_owned()
            } else {
                format!(
                    "{differing} of {} texels differ, by at most {max} D16 codes",
                    a.len()
                )
            };
            r.values.push((format!("pass: {}", d.name), text));
            if differing > 0 && first.is_none() {
                first = Some(d.name.clone());
                r.images
                    .extend(depth_pass_images(self.dir, &info.id, self.id(), d, a, b)?);
            }
        }
        let lit = match &r.stats {
            Some(s) if s.differing == 0 => "identical".to_owned(),
            Some(s) => format!(
                "{} of {} pixels differ, by at most {} steps",
                s.differing, s.pixels, s.max_diff
            ),
            None => "not compared".to_owned(),
        };
        let lit_name = "the picture (lit pass)";
        r.values.push((format!("pass: {lit_name}"), lit));
        if first.is_none() && r.verdict == Verdict::Different {
            first = Some(lit_name.to_owned());
        }
        r.values.push((
            "first diverging pass".into(),
            first.unwrap_or_else(|| "none: every pass within its bound".into()),
        ));
        Ok(())
    }
}

/// The device's and the reference's depth pass, and where they differ, as 8-bit
/// pictures at most 512 texels on a side (every k-th texel; a differing texel in a
/// k x k block marks the block): depth rescaled over the reference's range.
fn depth_pass_images(
    dir: &Path,
    probe: &str,
    device: &str,
    pass: &PassImage,
    got: &[u16],
    want: &[u16],
) -> Result<Vec<ImageRef>> {
    let (w, h) = (pass.width, pass.height);
    let k = w.div_ceil(512).max(1);
    let (sw, sh) = (w / k, h / k);
    let lo = want
        .iter()
        .copied()
        .filter(|&c| c < u16::MAX)
        .min()
        .unwrap_or(0);
    let hi = want
        .iter()
        .copied()
        .filter(|&c| c < u16::MAX)
        .max()
        .unwrap_or(u16::MAX);
    let span = f32::from(hi.saturating_sub(lo).max(1));
    let grey = |c: u16| -> u8 {
        if c == u16::MAX {
            255
        } else {
            (f32::from(c.saturating_sub(lo)) / span * 254.0).round() as u8
        }
    };
    let (mut a, mut b, mut d) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..sh {
        for x in 0..sw {
            let i = ((y * k) * w + x * k) as usize;
            a.extend([grey(got[i]); 3].into_iter().chain([255]));
            b.extend([grey(want[i]); 3].into_iter().chain([255]));
            let differs = (0..k).any(|dy| {
                (0..k).any(|dx| {
                    let j = ((y * k + dy) * w + x * k + dx) as usize;
                    got[j] != want[j]
                })
            });
            d.extend(if differs {
                [255, 64, 32, 255]
            } else {
                [0, 0, 0, 255]
            });
        }
    }
    let scale = if k > 1 {
        format!(", every {k}th texel")
    } else {
        String::new()
    };
    let mut out = Vec::new();
    for (label, suffix, rgba) in [
        (format!("{}: {device}{scale}", pass.name), "pass-device", a),
        (
            format!("{}: reference{scale}", pass.name),
            "pass-reference",
            b,
        ),
        (format!("{}: texels that differ", pass.name), "pass-diff", d),
    ] {
        let file = images::file_name(probe, device, suffix);
        save(&Picture::new(sw, sh, rgba)?, &dir.join(&file))?;
        out.push(ImageRef { label, file });
    }
    Ok(out)
}

/// What a technique's process on a device gave back.
struct DeviceFrame {
    picture: Picture,
    /// Its depth passes, in frame order.
    passes: Vec<PassImage>,
    /// The validation messages it had, by VUID.
    validation: Vec<String>,
}

/// How many times a technique picture is tried on a device.
const TRIES: usize = 5;

/// Renders technique `t` on the device `name` in a child process of this executable
/// (`--technique`), which inherits this worker's settings (`LP_*`): lavapipe 22.3.6 at
/// `LP_NATIVE_VECTOR_WIDTH=128` corrupts its heap in the 2D-shadow Phong shader's JIT
/// code, and that crash must fail the probe, not the device's whole run.
/// The outer error: the child could not be started or its picture read. The inner one:
/// the child died (a signal, or a status other than 0 and 3), with how.
fn technique_on_device(
    name: &str,
    t: technique::Technique,
) -> Result<std::result::Result<DeviceFrame, String>> {
    let exe = std::env::current_exe()?;
    let png = std::env::temp_dir().join(format!(
        "driver-report-{}-{}.png",
        std::process::id(),
        t.id()
    ));
    let o = Command::new(&exe)
        .args(["--technique", t.id(), "--device", name, "--out"])
        .arg(&png)
        .output()
        .with_context(|| format!("running {}", exe.display()))?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    let stderr = String::from_utf8_lossy(&o.stderr);
    // Status 3: finished, with validation messages, which it listed by VUID.
    let result = if o.status.success() || o.status.code() == Some(3) {
        let vuids: Vec<String> = stdout
            .lines()
            .filter_map(|l| l.strip_prefix("validation message: "))
            .map(str::to_owned)
            .collect();
        if o.status.code() == Some(3) && vuids.is_empty() {
            bail!(
                "the validation layer reported on it but no message was listed: {}",
                stdout.lines().last().unwrap_or("")
            );
        }
        image::open(&png)
            .with_context(|| format!("reading {}", png.display()))
            .and_then(|img| {
                let img = img.to_rgba8();
                Picture::new(img.width(), img.height(), img.into_raw())
            })
            .and_then(|p| {
                Ok(DeviceFrame {
                    picture: p,
                    passes: technique::read_passes(&png)?,
                    validation: vuids,
                })
            })
            .map(Ok)
    } else {
        Ok(Err(format!(
            "{}{}",
            o.status,
            stderr
                .trim()
                .lines()
                .last()
                .map_or(String::new(), |l| format!(": {l}"))
        )))
    };
    let _ = std::fs::remove_file(&png);
    result
}

// ---- Pictures ---------------------------------------------------------------------

/// The coverage probe of family `family`: its draw configuration (1x, counting) and its
/// triangles, each adding one count step.
fn coverage_case(family: &str) -> Result<(DrawConfig, Vec<Triangle>)> {
    let (w, h) = COVERAGE_SIZE;
    let case = cases::generate(family, COVERAGE_SEED, COVERAGE_TRIANGLES, w, h)
        .ok_or_else(|| anyhow!("unknown family {family}"))?;
    let config = DrawConfig {
        viewport: case.viewport,
        scissor: case.scissor,
        ..DrawConfig::coverage(w, h, Msaa::X1)
    };
    let tris = case
        .triangles
        .iter()
        .map(|t| t.with_color(COUNT_STEP))
        .collect();
    Ok((config, tris))
}

fn save(p: &Picture, path: &Path) -> Result<()> {
    image::save_buffer(path, &p.rgba8, p.width, p.height, image::ColorType::Rgba8)
        .with_context(|| format!("writing {}", path.display()))
}

/// White where a coverage-counting frame was covered once, yellow where more often.
fn coverage_picture(f: &Frame) -> Result<Picture> {
    let bytes = f
        .color
        .iter()
        .flat_map(|c| match c[0] {
            0 => [0, 0, 0, 255],
            1 => [255, 255, 255, 255],
            _ => [255, 255, 0, 255],
        })
        .collect();
    Picture::new(f.width, f.height, bytes)
}

fn resolved_picture(f: &Frame) -> Result<Picture> {
    let bytes = f
        .resolved
        .iter()
        .flat_map(|c| [c[0], c[1], c[2], 255])
        .collect();
    Picture::new(f.width, f.height, bytes)
}

/// Grey = the alpha channel (coverage), opaque.
fn alpha_picture(w: u32, h: u32, rgba: &[u8]) -> Result<Picture> {
    let bytes = rgba
        .chunks_exact(4)
        .flat_map(|c| [c[3], c[3], c[3], 255])
        .collect();
    Picture::new(w, h, bytes)
}

/// Pixels with a non-zero grey.
fn lit(p: &Picture) -> Vec<Pixel> {
    (0..p.height as i32)
        .flat_map(|y| (0..p.width as i32).map(move |x| (x, y)))
        .filter(|&(x, y)| p.rgba8[((y as u32 * p.width + x as u32) * 4) as usize] > 0)
        .collect()
}

/// White at `pixels` (those inside the picture), black elsewhere.
fn pixels_picture(w: u32, h: u32, pixels: &[Pixel]) -> Picture {
    let mut bytes = vec![0u8; (w * h * 4) as usize];
    for px in bytes.chunks_mut(4) {
        px[3] = 255;
    }
    for &(x, y) in pixels {
        if (0..w as i32).contains(&x) && (0..h as i32).contains(&y) {
            let i = ((y as u32 * w + x as u32) * 4) as usize;
            bytes[i..i + 4].copy_from_slice(&[255; 4]);
        }
    }
    Picture {
        width: w,
        height: h,
        rgba8: bytes,
    }
}

/// The four derivative channels as quadrants (coarse top, fine bottom), each value shown
/// as the low bits of `2 * value` (exact for these half-integer values).
fn derivative_picture(w: u32, h: u32, values: &[[f32; 4]]) -> Result<Picture> {
    let (pw, ph) = (2 * w, 2 * h);
    let mut bytes = vec![0u8; (pw * ph * 4) as usize];
    for y in 0..h {
        for x in 0..w {
            let v = values[(y * w + x) as usize];
            for (c, (ox, oy)) in [(0, 0), (w, 0), (0, h), (w, h)].into_iter().enumerate() {
                let k = (v[c] * 2.0).round() as i64;
                let exact = (v[c] * 2.0).fract() == 0.0;
                let i = (((y + oy) * pw + x + ox) * 4) as usize;
                bytes[i..i + 4].copy_from_slice(&[
                    (k & 255) as u8,
                    ((k >> 8) & 255) as u8 * 64,
                    if exact { 128 } else { 255 },
                    255,
                ]);
            }
        }
    }
    Picture::new(pw, ph, bytes)
}

/// Clip-space position of framebuffer point `(x, y)` on an `n` x `n` target.
fn pixel_to_clip(x: f32, y: f32, n: u32) -> [f32; 4] {
    let n = n.max(1) as f32;
    [x / n * 2.0 - 1.0, y / n * 2.0 - 1.0, 1.0, 1.0]
}

/// The specification's answer for the line probe: grey = coverage.
fn line_answer(mode: &str, width: u32) -> Picture {
    let n = LINE_SIZE;
    let mut cov = vec![0.0f64; (n * n) as usize];
    for &(a, b) in &SEGMENTS {
        match mode {
            "bresenham" => {
                let mut px = algorithms::lines::bresenham(a, b);
                px.pop();
                let x_major = (b.0 - a.0).abs() >= (b.1 - a.1).abs();
                let half = (width as i32 - 1) / 2;
                for (x, y) in px {
                    for k in -half..=half {
                        let (x, y) = if x_major { (x, y + k) } else { (x + k, y) };
                        if (0..n as i32).contains(&x) && (0..n as i32).contains(&y) {
                            cov[(y as u32 * n + x as u32) as usize] = 1.0;
                        }
                    }
                }
            }
            "rectangular" => {
                for y in 0..n {
                    for x in 0..n {
                        if rect_covers(a, b, width as f64, x as f64 + 0.5, y as f64 + 0.5) {
                            cov[(y * n + x) as usize] = 1.0;
                        }
                    }
                }
            }
            _ => {
                const S: u32 = 16;
                for y in 0..n {
                    for x in 0..n {
                        let mut hits = 0;
                        for j in 0..S {
                            for i in 0..S {
                                let px = x as f64 + (i as f64 + 0.5) / S as f64;
                                let py = y as f64 + (j as f64 + 0.5) / S as f64;
                                hits += rect_inside(a, b, width as f64, px, py) as u32;
                            }
                        }
                        let c = &mut cov[(y * n + x) as usize];
                        *c = c.max(hits as f64 / (S * S) as f64);
                    }
                }
            }
        }
    }
    let bytes = cov
        .iter()
        .flat_map(|&c| {
            let g = (c * 255.0).round() as u8;
            [g, g, g, 255]
        })
        .collect();
    Picture {
        width: n,
        height: n,
        rgba8: bytes,
    }
}

/// Signed distances of `(px, py)` from the rectangle's four sides (positive inside):
/// along the segment from `a`'s end and from `b`'s end, across from each side. Segment
/// ends are pixel centres.
fn rect_distances(a: Pixel, b: Pixel, width: f64, px: f64, py: f64) -> [f64; 4] {
    let (ax, ay) = (a.0 as f64 + 0.5, a.1 as f64 + 0.5);
    let (bx, by) = (b.0 as f64 + 0.5, b.1 as f64 + 0.5);
    let (dx, dy) = (bx - ax, by - ay);
    let len = (dx * dx + dy * dy).sqrt();
    let along = ((px - ax) * dx + (py - ay) * dy) / len;
    let across = ((px - ax) * dy - (py - ay) * dx) / len;
    [
        along,
        len - along,
        width / 2.0 + across,
        width / 2.0 - across,
    ]
}

fn rect_inside(a: Pixel, b: Pixel, width: f64, px: f64, py: f64) -> bool {
    rect_distances(a, b, width, px, py).iter().all(|&d| d > 0.0)
}

/// Pixel centre `(px, py)` inside the rectangle, ties on the end caps by the top-left
/// rule (the caps are the only edges through pixel centres here).
fn rect_covers(a: Pixel, b: Pixel, width: f64, px: f64, py: f64) -> bool {
    let d = rect_distances(a, b, width, px, py);
    let (dx, dy) = ((b.0 - a.0) as f64, (b.1 - a.1) as f64);
    const EPS: f64 = 1e-9;
    // Inward normals of the caps: +d at a, -d at b. An edge is "left" when its inward
    // normal points right, "top" when it points straight down (y grows downwards).
    let top_left = |nx: f64, ny: f64| nx > 0.0 || (nx == 0.0 && ny > 0.0);
    let cap = |dist: f64, nx: f64, ny: f64| {
        if dist.abs() < EPS {
            top_left(nx, ny)
        } else {
            dist > 0.0
        }
    };
    cap(d[0], dx, dy) && cap(d[1], -dx, -dy) && d[2] > 0.0 && d[3] > 0.0
}

fn line_explanation(mode: &str, width: u32) -> Option<String> {
    let text = match (mode, width) {
        ("bresenham", 1) => {
            "lavapipe 22.3's \"bresenham\" lines are not a DDA but a one-pixel-thick \
             parallelogram whose ends move half a pixel along the major axis after float \
             diamond-exit tests (`lp_setup_line.c`, `try_setup_line`); measured here: the \
             last pixel is dropped (the diamond-exit rule) and, for steep lines drawn \
             upwards, the first as well (docs/lavapipe-findings.md)."
        }
        ("bresenham", _) => {
            "lavapipe 22.3 draws wide \"bresenham\" lines as a parallelogram round(w) \
             pixels thick along the minor axis, with the end points moved after the float \
             diamond-exit tests (`lp_setup_line.c`, `try_setup_line`): the ends differ \
             from repeating the one-pixel line along the minor axis."
        }
        ("rectangular", _) => {
            "lavapipe rasterises rectangular lines as four edge planes with the triangle \
             rules; the corners are snap(v - 0.5) -/+ the half-width offset snapped on \
             its own (`lp_setup_line.c`), so pixel centres within 1/256 pixel of a side \
             can fall either way."
        }
        _ => {
            "smooth lines come from the draw module's anti-aliased line stage \
             (`draw_pipe_aaline.c`): two triangles extended 0.5 px at each end, half width \
             max(1, 0.5w + 0.5), alpha multiplied by a coverage term from the distance to \
             the sides and ends. The specification leaves smooth coverage to the \
             implementation, so this is compared with the exact area coverage within a \
             tolerance."
        }
    };
    Some(text.into())
}

// ---- Vulkan helpers ---------------------------------------------------------------

fn u32_bytes(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn storage(ctx: &Context, bytes: &[u8]) -> Result<Buffer> {
    Ok(Buffer::with_data(
        ctx,
        "report probe items",
        bytes,
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?)
}

/// A pipeline of `report_color.vert/.frag` (vec4 position, vec4 flat colour per vertex)
/// into one R8G8B8A8_UNORM attachment.
fn color_pipeline(
    ctx: &Context,
    topology: vk::PrimitiveTopology,
    line_mode: Option<vk::LineRasterizationModeEXT>,
    line_width: f32,
    blend: Blend,
) -> Result<Pipeline> {
    let vs = crate::shaders::REPORT_COLOR_VERT.words();
    let fs = crate::shaders::REPORT_COLOR_FRAG.words();
    let mut desc = GraphicsPipelineDesc::new("report colour", &vs, Some(&fs), UNORM);
    desc.topology = topology;
    desc.line_mode = line_mode;
    desc.line_width = line_width;
    desc.blend = blend;
    desc.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    desc.vertex_attributes = vec![
        vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32A32_SFLOAT,
            offset: 0,
        },
        vk::VertexInputAttributeDescription {
            location: 1,
            binding: 0,
            format: vk::Format::R32G32B32A32_SFLOAT,
            offset: 16,
        },
    ];
    Ok(Pipeline::graphics(ctx, &desc)?)
}

type Vertex = ([f32; 4], [f32; 4]);

/// Draws each layer (pipeline, vertices) in order into one cleared `w` x `h`
/// R8G8B8A8_UNORM target and reads it back.
fn draw_layers(
    ctx: &Context,
    w: u32,
    h: u32,
    layers: &[(&Pipeline, &Vec<Vertex>)],
) -> Result<Vec<u8>> {
    let buffers: Vec<(Buffer, u32)> = layers
        .iter()
        .map(|(_, v)| {
            let bytes: Vec<u8> = v
                .iter()
                .flat_map(|(p, c)| p.iter().chain(c.iter()).flat_map(|f| f.to_le_bytes()))
                .collect();
            Buffer::with_data(
                ctx,
                "report vertices",
                &bytes,
                vk::BufferUsageFlags::VERTEX_BUFFER,
            )
            .map(|b| (b, v.len() as u32))
        })
        .collect::<engine::Result<_>>()?;
    let host = readback::host_buffer(
        ctx,
        "report readback",
        u64::from(w) * u64::from(h) * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let mut graph = Graph::new();
    let target = graph.create_image("report target", GraphImageDesc::new(UNORM, w, h));
    let target = {
        let mut pass = graph.add_pass("report draw");
        let target = pass.color_attachment(target, Some(ClearValue::Color([0.0; 4])))?;
        let draws: Vec<(&Pipeline, &Buffer, u32)> = layers
            .iter()
            .zip(&buffers)
            .map(|((p, _), (b, n))| (*p, b, *n))
            .collect();
        pass.render(move |cmd| {
            for (pipeline, vbuf, count) in draws {
                cmd.bind_graphics_pipeline(pipeline);
                cmd.bind_vertex_buffers(0, &[(vbuf.into(), 0)])?;
                cmd.draw(count, 1, 0, 0);
            }
            Ok(())
        });
        target
    };
    let hb = graph.import_buffer("report readback", &host, ResourceState::UNDEFINED);
    add_readback(&mut graph, target, hb)?;
    executor::execute(ctx, graph, CompileOptions::default())?;
    Ok(host
        .mapped()
        .ok_or_else(|| anyhow!("readback buffer is not host visible"))?
        .to_vec())
}

fn add_readback(
    graph: &mut Graph<'_>,
    image: engine::graph::ImageHandle,
    buffer: engine::graph::BufferHandle,
) -> Result<()> {
    let mut pass = graph.add_pass("report readback");
    pass.read(image, AccessType::TransferSrc)?;
    pass.write_buffer(buffer, AccessType::TransferDst)?;
    pass.side_effect();
    pass.record(move |cmd| cmd.copy_image_to_buffer(image, buffer.into(), 0));
    Ok(())
}

/// Three overlapping triangles at depths 0.3, 0.5 and 0.7 (clip space, w = 1).
fn pcf_triangles() -> Vec<Triangle> {
    let t = |p: [[f32; 2]; 3], z: f32| {
        Triangle::flat(
            [
                [p[0][0], p[0][1], z, 1.0],
                [p[1][0], p[1][1], z, 1.0],
                [p[2][0], p[2][1], z, 1.0],
            ],
            [0.0; 4],
        )
    };
    vec![
        t([[-0.9, -0.8], [0.7, -0.6], [-0.5, 0.9]], 0.3),
        t([[-0.2, -0.95], [0.95, 0.1], [0.1, 0.85]], 0.5),
        t([[-0.95, 0.2], [0.6, 0.3], [0.0, 0.97]], 0.7),
    ]
}

/// The PCF probe on the device: a depth pass into a `dw` x `dw` D32_SFLOAT map, then an
/// `n` x `n` pass sampling it with a LINEAR LESS_OR_EQUAL comparison sampler.
fn pcf_device(ctx: &Context, tris: &[Triangle], dw: u32, n: u32) -> Result<Vec<u8>> {
    let depth_format = vk::Format::D32_SFLOAT;
    let vs = probekit::shaders::AGREE_DEPTH_VERT.words();
    let mut desc = GraphicsPipelineDesc::new("report pcf depth", &vs, None, vk::Format::UNDEFINED);
    desc.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 16,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    desc.vertex_attributes = vec![vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 0,
    }];
    desc.depth_format = Some(depth_format);
    desc.depth = Some(DepthState {
        compare: vk::CompareOp::LESS,
        write: true,
        bias: None,
        clamp: false,
    });
    let depth_pipe = Pipeline::graphics(ctx, &desc)?;
    let bytes: Vec<u8> = tris
        .iter()
        .flat_map(|t| t.positions.iter().flatten().flat_map(|f| f.to_le_bytes()))
        .collect();
    let vbuf = Buffer::with_data(
        ctx,
        "report pcf vertices",
        &bytes,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let count = (tris.len() * 3) as u32;

    let stages = vk::ShaderStageFlags::FRAGMENT;
    let fvs = probekit::shaders::PROBE_FULLSCREEN_VERT.words();
    let ffs = crate::shaders::REPORT_PCF_FRAG.words();
    // The layout (the depth map, the 16-byte push block) comes from the shaders.
    let sdesc = GraphicsPipelineDesc::reflected("report pcf", &fvs, Some(&ffs), UNORM);
    let sample_pipe = Pipeline::graphics(ctx, &sdesc)?;
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk::Filter::LINEAR)
        .min_filter(vk::Filter::LINEAR)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .compare_enable(true)
        .compare_op(vk::CompareOp::LESS_OR_EQUAL)
        .min_lod(0.0)
        .max_lod(0.0);
    let sampler = Sampler::with_info(ctx, "report pcf", &info)?;
    let scale = 1.0 / n as f32;
    let push: [f32; 4] = [scale, scale, scale, 0.0];
    let host = readback::host_buffer(
        ctx,
        "report pcf readback",
        u64::from(n) * u64::from(n) * 4,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;

    let mut graph = Graph::new();
    let depth = graph.create_image(
        "report pcf depth",
        GraphImageDesc::new(depth_format, dw, dw),
    );
    let depth = {
        let mut pass = graph.add_pass("report pcf depth");
        let depth = pass.depth_attachment(
            depth,
            Some(ClearValue::DepthStencil {
                depth: 1.0,
                stencil: 0,
            }),
        )?;
        let (pipe, vbuf) = (&depth_pipe, &vbuf);
        pass.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipe);
            cmd.bind_vertex_buffers(0, &[(vbuf.into(), 0)])?;
            cmd.draw(count, 1, 0, 0);
            Ok(())
        });
        depth
    };
    let target = graph.create_image("report pcf target", GraphImageDesc::new(UNORM, n, n));
    let target = {
        let mut pass = graph.add_pass("report pcf sample");
        let depth = pass.sampled(depth, ShaderStage::Fragment)?;
        let target = pass.color_attachment(target, Some(ClearValue::Color([0.0; 4])))?;
        let (pipe, sampler) = (&sample_pipe, &sampler);
        pass.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipe);
            cmd.bind_set(pipe, 0, &[ShaderBind::Sampled(0, depth, sampler)])?;
            cmd.push_constants(pipe, stages, 0, &push)?;
            cmd.draw(3, 1, 0, 0);
            Ok(())
        });
        target
    };
    let hb = graph.import_buffer("report pcf readback", &host, ResourceState::UNDEFINED);
    add_readback(&mut graph, target, hb)?;
    executor::execute(ctx, graph, CompileOptions::default())?;
    Ok(host
        .mapped()
        .ok_or_else(|| anyhow!("readback buffer is not host visible"))?
        .to_vec())
}

/// Six 16x16-style faces: a per-face colour on a checkerboard, texel (x, y) also
/// carrying its own coordinates in the low bits so neighbouring texels differ.
fn cube_faces(size: u32) -> [Vec<u8>; 6] {
    const COLOURS: [[u8; 3]; 6] = [
        [220, 60, 60],
        [60, 200, 200],
        [70, 200, 70],
        [200, 70, 200],
        [70, 90, 220],
        [220, 200, 60],
    ];
    std::array::from_fn(|f| {
        let mut v = Vec::new();
        for y in 0..size {
            for x in 0..size {
                let dark = (x + y) % 2 == 1;
                let c = COLOURS[f].map(|k| if dark { k / 2 } else { k });
                v.extend_from_slice(&[
                    c[0].wrapping_add(x as u8 & 3),
                    c[1].wrapping_add(y as u8 & 3),
                    c[2],
                    255,
                ]);
            }
        }
        v
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!(
            "driver_report_pictures_{name}_{}",
            std::process::id()
        ));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn reference_findings_all_have_images() {
        let dir = tmp("reference");
        let findings = run(Target::Reference, &dir, None);
        assert!(findings.len() >= 20, "{} findings", findings.len());
        let mut ids = std::collections::BTreeSet::new();
        for f in &findings {
            assert!(ids.insert(f.probe.id.clone()), "duplicate {}", f.probe.id);
            assert_eq!(f.result.device, "reference");
            if f.probe.group == TECHNIQUES {
                // The sample binaries may not be built next to the test binary.
                if matches!(f.result.verdict, Verdict::Skipped(_)) {
                    continue;
                }
            }
            assert!(
                !matches!(f.result.verdict, Verdict::Skipped(_)),
                "{}: {:?}",
                f.probe.id,
                f.result.verdict
            );
            assert!(!f.result.images.is_empty(), "{} has no images", f.probe.id);
            for i in &f.result.images {
                assert!(dir.join(&i.file).is_file(), "{}: {}", f.probe.id, i.file);
            }
        }
    }

    #[test]
    fn lavapipe_coverage_families_are_identical() {
        let ctx = match engine::Context::new(&engine::ContextDesc::for_lavapipe_tests("pictures")) {
            Ok(c) => c,
            Err(e) => panic!("pictures: {e} (needs mesa-vulkan-drivers)"),
        };
        let dir = tmp("lavapipe");
        let target = Target::Vulkan {
            ctx: &ctx,
            id: "llvmpipe",
        };
        let p = Probes {
            target,
            dir: &dir,
            model: None,
        };
        for family in ["soup", "mesh", "clip"] {
            let f = p.finding(info(&format!("coverage/{family}"), TRIANGLES, ""), |i| {
                p.coverage(i, family)
            });
            assert_eq!(
                f.result.verdict,
                Verdict::Identical,
                "{family}: {:?}",
                f.result
            );
            assert_eq!(f.result.images.len(), 4);
        }
        let f = p.finding(info("lines/bresenham-w1", LINES, ""), |i| {
            p.lines(i, "bresenham", vk::LineRasterizationModeEXT::BRESENHAM, 1)
        });
        assert!(
            f.result
                .values
                .iter()
                .any(|(k, _)| k == "pixels differing from the textbook"),
            "{:?}",
            f.result
        );
        let counts = ctx.validation().counts();
        assert_eq!(counts.total(), 0, "{counts}");
    }

    fn coverage_of(family: &str, rules: RasterRules) -> Picture {
        let (config, tris) = coverage_case(family).unwrap();
        coverage_picture(
            &RefDrawer::with_rules(config, rules)
                .unwrap()
                .draw(&tris)
                .unwrap(),
        )
        .unwrap()
    }

    /// A "device" that snaps to 4 sub-pixel bits (the reference under those rules)
    /// differs from the plain reference; re-run with 4 bits, every difference vanishes,
    /// and re-run with 5 bits, some remain: the check can tell a right model from a wrong
    /// one.
    #[test]
    fn a_difference_is_explained_by_the_measured_rules_and_not_by_others() {
        let dir = tmp("model");
        let bits = |n| RasterRules {
            subpixel_bits: n,
            ..RasterRules::LAVAPIPE
        };
        let device = coverage_of("soup", bits(4));
        let plain = coverage_of("soup", RasterRules::LAVAPIPE);
        let probe = info("coverage/soup", TRIANGLES, "");
        let base =
            images::compare(&dir, &probe.id, "coarse", &device, &plain, "reference", 0).unwrap();
        assert_eq!(base.verdict, Verdict::Different);
        let before = base.stats.as_ref().unwrap().differing;
        assert!(before > 0);
        let check = |model: RasterRules| {
            let p = Probes {
                target: Target::Reference,
                dir: &dir,
                model: Some(model),
            };
            let mut r = base.clone();
            p.check_model(&probe, &mut r, Some(&device), |rules| {
                Ok(coverage_of("soup", rules))
            });
            r.model.expect("a model check")
        };
        let right = check(bits(4));
        assert_eq!((right.before, right.residual), (before, 0));
        assert_eq!(
            right.verdict(),
            format!(
                "explained: 100% of the {before} differing pixels vanish with \
                 subPixelPrecisionBits = 4 (measured: measure/subpixel-bits), sample \
                 positions = the standard ones"
            )
        );
        assert_eq!(right.images.len(), 2);
        for i in &right.images {
            assert!(dir.join(&i.file).is_file(), "{}", i.file);
        }
        let wrong = check(bits(5));
        assert_eq!(wrong.before, before);
        assert!(wrong.residual > 0, "{wrong:?}");
        assert!(wrong.verdict().contains("remain"), "{}", wrong.verdict());
        // No check where nothing differs, or no other rules were measured.
        let p = Probes {
            target: Target::Reference,
            dir: &dir,
            model: None,
        };
        let mut r = base.clone();
        p.check_model(&probe, &mut r, Some(&device), |_| unreachable!());
        assert_eq!(r.model, None);
    }

    fn d16(name: &str, codes: Vec<u16>) -> PassImage {
        PassImage {
            name: name.into(),
            width: 4,
            height: 2,
            texels: Texels::D16(codes),
        }
    }

    /// Two depth passes, the second with two texels off by 3 and 9 codes: it is the
    /// first diverging pass, with its images; with every pass equal, none is named.
    #[test]
    fn the_first_pass_beyond_its_bound_is_named() {
        let dir = tmp("passes");
        let p = Probes {
            target: Target::Reference,
            dir: &dir,
            model: None,
        };
        let probe = info("techniques/t", TECHNIQUES, "");
        let a = d16("face a", vec![100; 8]);
        let b = d16("face b", vec![200; 8]);
        let mut b2 = b.clone();
        if let Texels::D16(c) = &mut b2.texels {
            c[1] += 3;
            c[6] -= 9;
        }
        let picture = ProbeResult {
            verdict: Verdict::Different,
            ..ProbeResult::default()
        };
        let mut r = picture.clone();
        p.first_diverging_pass(&probe, &mut r, &[a.clone(), b2], &[a.clone(), b.clone()])
            .unwrap();
        let value = |r: &ProbeResult, k: &str| {
            r.values
                .iter()
                .find(|(key, _)| key == k)
                .map(|(_, v)| v.clone())
                .unwrap_or_else(|| panic!("no {k} in {:?}", r.values))
        };
        assert_eq!(value(&r, "pass: face a"), "identical");
        assert_eq!(
            value(&r, "pass: face b"),
            "2 of 8 texels differ, by at most 9 D16 codes"
        );
        assert_eq!(value(&r, "first diverging pass"), "face b");
        assert_eq!(r.images.len(), 3);
        // Equal depth passes: the picture, different, is the first.
        let mut r = picture.clone();
        p.first_diverging_pass(
            &probe,
            &mut r,
            &[a.clone(), b.clone()],
            &[a.clone(), b.clone()],
        )
        .unwrap();
        assert_eq!(value(&r, "first diverging pass"), "the picture (lit pass)");
        let mut r = ProbeResult::default();
        p.first_diverging_pass(
            &probe,
            &mut r,
            std::slice::from_ref(&a),
            std::slice::from_ref(&a),
        )
        .unwrap();
        assert_eq!(
            value(&r, "first diverging pass"),
            "none: every pass within its bound"
        );
        // Passes that do not pair up are an error naming them.
        let e = p
            .first_diverging_pass(&probe, &mut r, std::slice::from_ref(&a), &[a.clone(), b])
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "techniques/t: the device read back 1 depth passes, the reference has 2"
        );
    }
}

#[cfg(test)]
mod lavapipe_all {
    use super::*;

    /// Every probe on lavapipe, verdicts printed (`cargo test --release -p driver_report
    /// --lib pictures -- --ignored --nocapture`).
    #[test]
    #[ignore = "a report of every verdict for a person to read, not a check: the other tests assert the verdicts"]
    fn print_every_verdict_on_lavapipe() {
        let ctx = engine::Context::new(&engine::ContextDesc::for_lavapipe_tests("pictures-all"))
            .expect("lavapipe");
        let dir = std::env::temp_dir().join("driver_report_pictures_all");
        std::fs::create_dir_all(&dir).unwrap();
        let start = std::time::Instant::now();
        let findings = run(
            Target::Vulkan {
                ctx: &ctx,
                id: "llvmpipe",
            },
            &dir,
            None,
        );
        for f in &findings {
            let s = f.result.stats.as_ref();
            println!(
                "{:28} {:18} differing {:>6} max {:>3} {:?} {:?}",
                f.probe.id,
                f.result.verdict.word(),
                s.map_or(0, |s| s.differing),
                s.map_or(0, |s| s.max_diff),
                f.result.values,
                match &f.result.verdict {
                    Verdict::Skipped(w) => w.as_str(),
                    _ => "",
                }
            );
        }
        println!("{} findings in {:?}", findings.len(), start.elapsed());
    }
}
