//! Depth probes, each on a Vulkan device and on the software reference (which follows
//! lavapipe's rules):
//!
//! - `depth/clamp`: triangles crossing the near and far planes drawn with
//!   `depthClampEnable`, the D32_SFLOAT depth buffer compared value for value;
//! - `depth/perspective-interpolation`: a varying across a strongly perspective quad
//!   (w from 1 to 100) written to an R32G32B32A32_SFLOAT target, compared bit for bit with
//!   the reference and with the exact perspective-correct value (f64).
//!
//! On a Vulkan device the answer is the reference's rendering of the same draw; on the
//! reference the reference is recorded as identical to itself (with a note) and measured
//! against the exact answer. Every error (the `probekit` helpers return them rather than
//! panic) becomes a skipped finding.

use super::{Finding, ProbeInfo, Target};
use crate::images::{self, Picture};
use crate::model::{ProbeResult, Verdict};
use anyhow::{anyhow, bail, Result};
use engine::executor::{self, Graph};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState,
};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, vk, Context};
use std::path::Path;
use std::sync::Mutex;

const GROUP: &str = "Depth";

/// The depth-clamp target.
const CLAMP_W: u32 = 128;
const CLAMP_H: u32 = 64;
/// The perspective target: one value of the screen-space fraction per column.
const PERSP_W: u32 = 256;
const PERSP_H: u32 = 8;
/// w at the quad's left and right edges.
const PERSP_W0: f32 = 1.0;
const PERSP_W1: f32 = 100.0;
const F32X4: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

const CLAMP_DESC: &str = "Depth clamp (depthClampEnable). A 128x64 D32_SFLOAT target \
(cleared to 1.0, compare ALWAYS, writes on, viewport depth 0..1) holds two quads of two \
triangles each. Left half, w = 1: NDC z = -0.75 + 2.5 tx + 0.25 ty across the quad \
(tx, ty in 0..1), so it runs from -0.75 to 2.0 and crosses both the near and the far \
plane. Right half, w = 1 at the top to 3 at the bottom: NDC z = -0.5 + 2 tx. With depth \
clamp on, the near and far clip planes are disabled (nothing is clipped away) and each \
sample's depth is clamped to the viewport's depth range [0, 1]. The depth buffer is read \
back and compared value for value with the reference (lavapipe's rules: \
lp_build_depth_clamp, max(min(z, 1), 0)); the image shows depth as grey levels. The exact \
answer at a pixel centre is clamp(NDC z, 0, 1) computed in f64.";

const PERSP_DESC: &str = "Perspective-correct interpolation. A quad covering a 256x8 \
R32G32B32A32_SFLOAT target with w = 1 at its left edge and w = 100 at its right edge \
(clip x = NDC x * w, so the quad is flat on screen) carries a varying u = 0 on the left \
and 1 on the right in the red channel. Per pixel, u is compared bit for bit with the \
reference (lavapipe's plane setup and evaluation) and with the exact perspective-correct \
value from the plane equations of 1/w and u/w in f64: with t = (x + 0.5)/256, \
u = (t/100) / ((1 - t) + t/100). Reported: differing values and the largest ULP difference \
against the reference, the largest absolute error against the exact value and its bits of \
precision, -log2(max error). The image shows u as grey levels.";

/// Runs the depth probes on `target`, writing their pictures into `dir`.
pub fn run(target: Target<'_>, dir: &Path) -> Vec<Finding> {
    vec![
        guarded(info("depth/clamp", CLAMP_DESC), target, |i| {
            clamp(i, target, dir)
        }),
        guarded(
            info("depth/perspective-interpolation", PERSP_DESC),
            target,
            |i| perspective(i, target, dir),
        ),
    ]
}

fn info(id: &str, description: &str) -> ProbeInfo {
    ProbeInfo {
        id: id.to_owned(),
        group: GROUP.to_owned(),
        description: description.to_owned(),
    }
}

fn kv(k: impl Into<String>, v: impl Into<String>) -> (String, String) {
    (k.into(), v.into())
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

/// Runs one probe; an error becomes a skipped finding.
fn guarded(
    probe: ProbeInfo,
    target: Target<'_>,
    f: impl FnOnce(&ProbeInfo) -> Result<ProbeResult>,
) -> Finding {
    super::attributed(target, &probe.id.clone(), || {
        guarded_inner(probe, target, f)
    })
}

fn guarded_inner(
    probe: ProbeInfo,
    target: Target<'_>,
    f: impl FnOnce(&ProbeInfo) -> Result<ProbeResult>,
) -> Finding {
    match f(&probe) {
        Ok(mut result) => {
            result.device = target.id().to_owned();
            Finding {
                probe,
                result,
                measured: Vec::new(),
            }
        }
        Err(e) => {
            let why = match e.downcast_ref::<Skip>() {
                Some(s) => s.0.clone(),
                None => format!("error: {e:#}"),
            };
            Finding::skipped(probe, &target, why)
        }
    }
}

// ---- value comparisons --------------------------------------------------------------

/// `f32` bits mapped to integers in the order of the values (-0 and +0 both 0).
fn ordered(v: f32) -> i64 {
    let b = v.to_bits() as i32;
    i64::from(if b < 0 { i32::MIN.wrapping_sub(b) } else { b })
}

/// Distance in units in the last place between two floats.
fn ulps(a: f32, b: f32) -> u64 {
    ordered(a).abs_diff(ordered(b))
}

/// Values compared, values whose bits differ, and the largest ULP difference.
fn bit_compare(got: &[f32], want: &[f32]) -> (usize, usize, u64) {
    let differing = got
        .iter()
        .zip(want)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    let max = got
        .iter()
        .zip(want)
        .map(|(&a, &b)| ulps(a, b))
        .max()
        .unwrap_or(0);
    (got.len().min(want.len()), differing, max)
}

/// The largest |got - exact|.
fn max_error(got: &[f32], exact: &[f64]) -> f64 {
    got.iter()
        .zip(exact)
        .map(|(&g, &e)| (f64::from(g) - e).abs())
        .fold(0.0, f64::max)
}

/// `-log2(err)` to two decimals, or "exact" for no error.
fn bits_of(err: f64) -> String {
    if err == 0.0 {
        "exact".into()
    } else {
        format!("{:.2}", -err.log2())
    }
}

/// Values in [0, 1] as a `w` x `h` grey picture.
fn grey(w: u32, h: u32, values: &[f32]) -> Result<Picture> {
    let rgba8 = values
        .iter()
        .flat_map(|&v| {
            let g = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
            [g, g, g, 255]
        })
        .collect();
    Picture::new(w, h, rgba8)
}

/// The image comparison of `got` (or, on the reference, of the reference with itself).
fn pictures(
    probe: &ProbeInfo,
    target: Target<'_>,
    dir: &Path,
    (w, h): (u32, u32),
    got: &[f32],
    reference: &[f32],
) -> Result<ProbeResult> {
    images::compare(
        dir,
        &probe.id,
        target.id(),
        &grey(w, h, got)?,
        &grey(w, h, reference)?,
        "reference",
        0,
    )
}

/// The verdict from the bit comparison with the reference; on the reference a note.
fn judge(r: &mut ProbeResult, target: Target<'_>, differing: usize, what: &str) {
    match target {
        Target::Reference => r.values.push(kv(
            "note",
            format!(
                "the reference's own {what} (it follows lavapipe's rules), measured \
                 against the exact answer"
            ),
        )),
        Target::Vulkan { .. } => {
            r.verdict = if differing == 0 {
                Verdict::Identical
            } else {
                Verdict::Different
            };
        }
    }
}

// ---- Vulkan helpers -----------------------------------------------------------------

fn vertex_buffer(ctx: &Context, floats: &[f32]) -> Result<Buffer> {
    Ok(Buffer::with_data(
        ctx,
        "report depth vertices",
        bytemuck::cast_slice(floats),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?)
}

fn vec4_attribute(location: u32, offset: u32) -> vk::VertexInputAttributeDescription {
    vk::VertexInputAttributeDescription {
        location,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset,
    }
}

/// Draws `count` vertices of `pipe` into one cleared `w` x `h` attachment of `format`
/// (a depth format when `depth`), and reads the attachment back as f32 values.
#[allow(clippy::too_many_arguments)]
fn draw_and_read(
    ctx: &Context,
    pipe: &Pipeline,
    vbuf: &Buffer,
    count: u32,
    format: vk::Format,
    depth: bool,
    (w, h): (u32, u32),
    floats_per_texel: u32,
) -> Result<Vec<f32>> {
    let host = readback::host_buffer(
        ctx,
        "report depth readback",
        u64::from(w) * u64::from(h) * 4 * u64::from(floats_per_texel),
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let mut graph = Graph::new();
    let image = graph.create_image("report depth target", GraphImageDesc::new(format, w, h));
    let image = {
        let mut pass = graph.add_pass("report depth draw");
        let image = if depth {
            pass.depth_attachment(
                image,
                Some(ClearValue::DepthStencil {
                    depth: 1.0,
                    stencil: 0,
                }),
            )?
        } else {
            pass.color_attachment(image, Some(ClearValue::Color([0.0; 4])))?
        };
        pass.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipe);
            cmd.bind_vertex_buffers(0, &[(vbuf.into(), 0)])?;
            cmd.draw(count, 1, 0, 0);
            Ok(())
        });
        image
    };
    let hb = graph.import_buffer("report depth readback", &host, ResourceState::UNDEFINED);
    {
        let mut pass = graph.add_pass("report depth readback");
        pass.read(image, AccessType::TransferSrc)?;
        pass.write_buffer(hb, AccessType::TransferDst)?;
        pass.side_effect();
        pass.record(move |cmd| cmd.copy_image_to_buffer(image, hb.into(), 0));
    }
    executor::execute(ctx, graph, CompileOptions::default())?;
    let bytes = host
        .mapped()
        .ok_or_else(|| anyhow!("readback buffer is not host visible"))?;
    Ok(bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

// ---- depth/clamp --------------------------------------------------------------------

/// A quad from NDC x `x0` to `x1` over the full height: two triangles of clip positions,
/// with `z(tx, ty)` the NDC depth and `w(ty)` the clip w at fractions of the quad.
fn quad(
    x0: f32,
    x1: f32,
    z: impl Fn(f32, f32) -> f32,
    w: impl Fn(f32) -> f32,
) -> [[[f32; 4]; 3]; 2] {
    let v = |tx: f32, ty: f32| {
        let (x, y, ww) = (x0 + (x1 - x0) * tx, -1.0 + 2.0 * ty, w(ty));
        [x * ww, y * ww, z(tx, ty) * ww, ww]
    };
    let (tl, tr, bl, br) = (v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0), v(1.0, 1.0));
    [[tl, tr, bl], [tr, br, bl]]
}

fn clamp_left_z(tx: f32, ty: f32) -> f32 {
    -0.75 + 2.5 * tx + 0.25 * ty
}

fn clamp_right_z(tx: f32, _ty: f32) -> f32 {
    -0.5 + 2.0 * tx
}

fn clamp_triangles() -> Vec<[[f32; 4]; 3]> {
    let mut t = quad(-1.0, 0.0, clamp_left_z, |_| 1.0).to_vec();
    t.extend(quad(0.0, 1.0, clamp_right_z, |ty| 1.0 + 2.0 * ty));
    t
}

/// The exact clamped depth at each pixel centre (f64). Both quads' NDC z is affine in
/// screen position (the corners are coplanar), so both triangles of a quad share it.
fn clamp_exact() -> Vec<f64> {
    let half = f64::from(CLAMP_W / 2);
    (0..CLAMP_H)
        .flat_map(|y| (0..CLAMP_W).map(move |x| (x, y)))
        .map(|(x, y)| {
            let px = f64::from(x) + 0.5;
            let ty = (f64::from(y) + 0.5) / f64::from(CLAMP_H);
            let z = if px < half {
                let tx = px / half;
                -0.75 + 2.5 * tx + 0.25 * ty
            } else {
                let tx = (px - half) / half;
                -0.5 + 2.0 * tx
            };
            z.clamp(0.0, 1.0)
        })
        .collect()
}

fn clamp_reference() -> Result<Vec<f32>> {
    use reference::{ClipVertex, CompareOp, DepthOnly, Samples, Viewport};
    let mut t = reference::Target::new(CLAMP_W, CLAMP_H, Samples::X1)?;
    t.clear_depth(1.0);
    let mut p = reference::Pipeline::new(Viewport::full(CLAMP_W, CLAMP_H));
    p.depth = Some(reference::DepthState {
        compare: CompareOp::Always,
        write: true,
    });
    p.depth_clamp = true;
    p.color_write = false;
    let v: Vec<ClipVertex<0>> = clamp_triangles()
        .iter()
        .flatten()
        .map(|&c| ClipVertex::new(c, []))
        .collect();
    reference::draw(&mut t, &p, &v, None, &DepthOnly)?;
    (0..CLAMP_H)
        .flat_map(|y| (0..CLAMP_W).map(move |x| (x, y)))
        .map(|(x, y)| {
            t.sample_depth(x, y, 0)
                .ok_or_else(|| anyhow!("reference depth ({x}, {y}) missing"))
        })
        .collect()
}

fn clamp_device(ctx: &Context) -> Result<Vec<f32>> {
    if ctx.info().features.depth_clamp != vk::TRUE {
        bail!(Skip("the depthClamp feature is not supported".into()));
    }
    let format = vk::Format::D32_SFLOAT;
    let vs = probekit::shaders::AGREE_DEPTH_VERT.words();
    let mut d = GraphicsPipelineDesc::new("report depth clamp", &vs, None, vk::Format::UNDEFINED);
    d.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 16,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    d.vertex_attributes = vec![vec4_attribute(0, 0)];
    d.depth_format = Some(format);
    d.depth = Some(DepthState {
        compare: vk::CompareOp::ALWAYS,
        write: true,
        bias: None,
        clamp: true,
    });
    let pipe = Pipeline::graphics(ctx, &d)?;
    let tris = clamp_triangles();
    let floats: Vec<f32> = tris.iter().flatten().flatten().copied().collect();
    let vbuf = vertex_buffer(ctx, &floats)?;
    draw_and_read(
        ctx,
        &pipe,
        &vbuf,
        (tris.len() * 3) as u32,
        format,
        true,
        (CLAMP_W, CLAMP_H),
        1,
    )
}

fn clamp(probe: &ProbeInfo, target: Target<'_>, dir: &Path) -> Result<ProbeResult> {
    let reference = clamp_reference()?;
    let got = match target {
        Target::Vulkan { ctx, .. } => clamp_device(ctx)?,
        Target::Reference => reference.clone(),
    };
    let exact = clamp_exact();
    let (n, differing, max_ulps) = bit_compare(&got, &reference);
    let mut r = pictures(probe, target, dir, (CLAMP_W, CLAMP_H), &got, &reference)?;
    let count = |v: f32| got.iter().filter(|&&z| z.to_bits() == v.to_bits()).count();
    let err = max_error(&got, &exact);
    let outside = got.iter().filter(|z| !(0.0..=1.0).contains(*z)).count();
    r.values.extend([
        kv("samples compared", n.to_string()),
        kv(
            "samples differing from the reference",
            differing.to_string(),
        ),
        kv("max ULP difference", max_ulps.to_string()),
        kv("samples clamped to 0.0", count(0.0).to_string()),
        kv("samples at 1.0 (clamped)", count(1.0).to_string()),
        kv("samples outside [0, 1]", outside.to_string()),
        kv("max |depth - exact|", format!("{err:e}")),
        kv("bits of precision (-log2 max error)", bits_of(err)),
    ]);
    judge(&mut r, target, differing, "clamped depth");
    if differing > 0 {
        r.explanation = Some(format!(
            "{differing} of {n} depth values differ from the reference, by up to \
             {max_ulps} ULP. The reference clamps each sample's interpolated depth to the \
             viewport's range with max(min(z, 1), 0) after plane evaluation (llvmpipe's \
             lp_build_depth_clamp) and does not clip against the near and far planes."
        ));
    }
    Ok(r)
}

// ---- depth/perspective-interpolation ------------------------------------------------

/// Two triangles covering the target, w = `PERSP_W0` on the left and `PERSP_W1` on the
/// right, each vertex `(clip position, (u, 0, 0, 1))`.
fn persp_triangles() -> Vec<[([f32; 4], [f32; 4]); 3]> {
    let v = |right: bool, y: f32| {
        let (x, w, u) = if right {
            (1.0, PERSP_W1, 1.0)
        } else {
            (-1.0, PERSP_W0, 0.0)
        };
        ([x * w, y * w, 0.5 * w, w], [u, 0.0, 0.0, 1.0])
    };
    let (tl, tr, bl, br) = (v(false, -1.0), v(true, -1.0), v(false, 1.0), v(true, 1.0));
    vec![[tl, tr, bl], [tr, br, bl]]
}

/// The exact perspective-correct u at each pixel centre: the planes of 1/w and u/w are
/// linear in screen x, u = (u/w) / (1/w).
fn persp_exact() -> Vec<f64> {
    let (w0, w1) = (f64::from(PERSP_W0), f64::from(PERSP_W1));
    let row: Vec<f64> = (0..PERSP_W)
        .map(|x| {
            let t = (f64::from(x) + 0.5) / f64::from(PERSP_W);
            let oow = (1.0 - t) / w0 + t / w1;
            let uow = t / w1;
            uow / oow
        })
        .collect();
    (0..PERSP_H).flat_map(|_| row.iter().copied()).collect()
}

fn persp_reference() -> Result<Vec<f32>> {
    use reference::{ClipVertex, Fragment, Samples, Viewport};
    let mut t = reference::Target::new(PERSP_W, PERSP_H, Samples::X1)?;
    let p = reference::Pipeline::new(Viewport::full(PERSP_W, PERSP_H));
    let v: Vec<ClipVertex<4>> = persp_triangles()
        .iter()
        .flatten()
        .map(|&(c, a)| ClipVertex::new(c, a))
        .collect();
    let out = Mutex::new(vec![f32::NAN; (PERSP_W * PERSP_H) as usize]);
    let shader = |f: &Fragment<4>| {
        if let Ok(mut o) = out.lock() {
            if let Some(slot) = o.get_mut((f.y * PERSP_W + f.x) as usize) {
                *slot = f.varyings[0];
            }
        }
        Some(f.varyings)
    };
    reference::draw(&mut t, &p, &v, None, &shader)?;
    out.into_inner()
        .map_err(|_| anyhow!("the reference's output lock was poisoned"))
}

fn persp_device(ctx: &Context) -> Result<Vec<f32>> {
    let vs = probekit::shaders::AGREE_VERT.words();
    let fs = probekit::shaders::AGREE_FRAG.words();
    let mut d = GraphicsPipelineDesc::new("report perspective", &vs, Some(&fs), F32X4);
    d.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 32,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    d.vertex_attributes = vec![vec4_attribute(0, 0), vec4_attribute(1, 16)];
    let pipe = Pipeline::graphics(ctx, &d)?;
    let tris = persp_triangles();
    let floats: Vec<f32> = tris
        .iter()
        .flatten()
        .flat_map(|(p, c)| p.iter().chain(c).copied())
        .collect();
    let vbuf = vertex_buffer(ctx, &floats)?;
    let texels = draw_and_read(
        ctx,
        &pipe,
        &vbuf,
        (tris.len() * 3) as u32,
        F32X4,
        false,
        (PERSP_W, PERSP_H),
        4,
    )?;
    Ok(texels.chunks_exact(4).map(|t| t[0]).collect())
}

fn perspective(probe: &ProbeInfo, target: Target<'_>, dir: &Path) -> Result<ProbeResult> {
    let reference = persp_reference()?;
    if let Some(i) = reference.iter().position(|v| v.is_nan()) {
        bail!(
            "the reference left pixel ({}, {}) uncovered",
            i as u32 % PERSP_W,
            i as u32 / PERSP_W
        );
    }
    let got = match target {
        Target::Vulkan { ctx, .. } => persp_device(ctx)?,
        Target::Reference => reference.clone(),
    };
    let exact = persp_exact();
    let (n, differing, max_ulps) = bit_compare(&got, &reference);
    let err = max_error(&got, &exact);
    let ref_err = max_error(&reference, &exact);
    let worst = got
        .iter()
        .zip(&exact)
        .enumerate()
        .max_by(|a, b| {
            let e = |(_, (&g, &x)): &(usize, (&f32, &f64))| (f64::from(g) - x).abs();
            e(a).total_cmp(&e(b))
        })
        .map(|(i, _)| i as u32 % PERSP_W)
        .unwrap_or(0);
    let mut r = pictures(probe, target, dir, (PERSP_W, PERSP_H), &got, &reference)?;
    r.values.extend([
        kv("values compared", n.to_string()),
        kv("values differing from the reference", differing.to_string()),
        kv(
            "max ULP difference from the reference",
            max_ulps.to_string(),
        ),
        kv("max |u - exact|", format!("{err:e}")),
        kv("column of the max error", worst.to_string()),
        kv("bits of precision (-log2 max error)", bits_of(err)),
        kv("reference: max |u - exact|", format!("{ref_err:e}")),
    ]);
    judge(&mut r, target, differing, "interpolation");
    if differing > 0 {
        r.explanation = Some(format!(
            "{differing} of {n} interpolated values differ from the reference, by up to \
             {max_ulps} ULP. The reference evaluates llvmpipe's plane equations of u/w and \
             1/w (lp_state_setup.c, lp_bld_interp.c: f32 setup, fused multiply-adds at the \
             pixel centre) and divides; a different setup order, or no fused operations, \
             changes the last bits."
        ));
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::ContextDesc;

    fn value<'a>(f: &'a Finding, key: &str) -> &'a str {
        f.result
            .values
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .unwrap_or_else(|| panic!("{}: no {key} in {:?}", f.probe.id, f.result))
    }

    fn tmp() -> std::path::PathBuf {
        let dir = std::env::temp_dir().join("driver_report_depth_test");
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn ulps_are_ordered_distances() {
        assert_eq!(ulps(1.0, 1.0), 0);
        assert_eq!(ulps(0.0, -0.0), 0);
        assert_eq!(ulps(1.0, f32::from_bits(1.0f32.to_bits() + 3)), 3);
        assert_eq!(ulps(-f32::from_bits(1), f32::from_bits(1)), 2);
        assert_eq!(bits_of(0.25), "2.00");
    }

    #[test]
    fn reference_produces_both_findings() {
        let f = run(Target::Reference, &tmp());
        let ids: Vec<&str> = f.iter().map(|x| x.probe.id.as_str()).collect();
        assert_eq!(ids, ["depth/clamp", "depth/perspective-interpolation"]);
        for x in &f {
            eprintln!("{}: {:?}", x.probe.id, x.result.values);
            assert_eq!(x.probe.group, "Depth");
            assert_eq!(x.result.device, "reference");
            assert_eq!(
                x.result.verdict,
                Verdict::Identical,
                "{}: {:?}",
                x.probe.id,
                x.result
            );
            assert_eq!(x.result.images.len(), 4);
        }
        assert_eq!(value(&f[0], "samples outside [0, 1]"), "0");
        assert_ne!(value(&f[0], "samples clamped to 0.0"), "0");
        assert_ne!(value(&f[0], "samples at 1.0 (clamped)"), "0");
    }

    /// On lavapipe (skipped when no lavapipe context can be made): both probes identical
    /// to the reference, with the validation layer silent.
    #[test]
    fn lavapipe_depth_is_identical() {
        let ctx = match engine::Context::new(&ContextDesc::for_lavapipe_tests("depth probes")) {
            Ok(ctx) if ctx.info().is_lavapipe() => ctx,
            Ok(_) => return eprintln!("skipped: the device is not lavapipe"),
            Err(e) => return eprintln!("skipped: no lavapipe context ({e})"),
        };
        let counter = ctx.validation();
        let f = run(
            Target::Vulkan {
                ctx: &ctx,
                id: "llvmpipe",
            },
            &tmp(),
        );
        assert_eq!(f.len(), 2);
        for x in &f {
            eprintln!("{}: {:?}", x.probe.id, x.result.values);
            assert_eq!(
                x.result.verdict,
                Verdict::Identical,
                "{}: {:?}",
                x.probe.id,
                x.result
            );
        }
        drop(ctx);
        let counts = counter.counts();
        assert_eq!(
            counts.total(),
            0,
            "{counts}:\n{}",
            counter.messages().join("\n")
        );
    }
}
