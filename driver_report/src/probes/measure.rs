//! The probes that **measure** device properties by rendering, each on a Vulkan device and
//! on the software reference (which follows lavapipe's rules):
//!
//! - `measure/subpixel-bits`: `subPixelPrecisionBits`, from the steps in which triangle
//!   coverage changes while a vertex moves in 1/1024-pixel steps;
//! - `measure/sample-positions-4x`: the four 4x sample positions (and so
//!   `standardSampleLocations`), from per-sample coverage of edges swept across a pixel;
//! - `measure/depth-bias-r`: the depth-bias unit `r` of D16, D24 and D32 formats and the
//!   slope factor's scale;
//! - `measure/subtexel-bits`: `subTexelPrecisionBits`, from LINEAR filtering between two
//!   texel centres;
//! - `measure/mipmap-bits`: `mipmapPrecisionBits`, from LINEAR mipmap filtering between two
//!   levels with an explicit level of detail.
//!
//! On a Vulkan device the known answer is what the reference measures with the same
//! experiment; on the reference it is what analysis of lavapipe's rules (and the Vulkan
//! specification) says. Every Vulkan error becomes a skipped finding.

use super::{Finding, ProbeInfo, Target};
use crate::model::{ModelCheck, ProbeResult, Verdict};
use anyhow::{anyhow, bail, Result};
use engine::descriptors::{Binding, DescriptorSet, Sampler};
use engine::one_shot::{Attachment, ImageBarrier, Rendering};
use engine::pipeline::{DepthState, GraphicsPipelineDesc, Pipeline};
use engine::readback;
use engine::resources::{Buffer, Image, ImageDesc};
use engine::{vk, Context};
use probekit::lavapipe::Drawer;
use probekit::refdraw::RefDrawer;
use probekit::scene::{DrawConfig, Frame, Msaa, Triangle};
use reference::fixed::{RasterRules, FIXED_ORDER};
use std::path::Path;

const GROUP_RASTER: &str = "Triangles and MSAA";
const GROUP_DEPTH: &str = "Depth";
const GROUP_TEXTURE: &str = "Texturing";

/// Runs the measurement probes on `target`. They write no images, so `_dir` is unused.
pub fn run(target: Target<'_>, _dir: &Path) -> Vec<Finding> {
    let one =
        |id: &str, f: &dyn Fn(Target<'_>) -> Finding| super::attributed(target, id, || f(target));
    let subpixel = one("measure/subpixel-bits", &subpixel_bits);
    let rules = model_rules(std::slice::from_ref(&subpixel));
    vec![
        subpixel,
        one("measure/sample-positions-4x", &|t| {
            sample_positions(t, rules)
        }),
        one("measure/depth-bias-r", &depth_bias),
        one("measure/subtexel-bits", &subtexel_bits),
        one("measure/mipmap-bits", &mipmap_bits),
    ]
}

fn info(id: &str, group: &str, description: &str) -> ProbeInfo {
    ProbeInfo {
        id: id.to_owned(),
        group: group.to_owned(),
        description: description.to_owned(),
    }
}

/// A finding with `values`, `measured` and, unless `problem` is `None`, a Different
/// verdict explained by `problem`.
fn finding(
    probe: ProbeInfo,
    target: &Target<'_>,
    values: Vec<(String, String)>,
    measured: Vec<(String, String)>,
    problem: Option<String>,
) -> Finding {
    let (verdict, explanation) = match problem {
        None => (Verdict::Identical, None),
        Some(why) => (Verdict::Different, Some(why)),
    };
    Finding {
        probe,
        result: ProbeResult {
            device: target.id().to_owned(),
            verdict,
            stats: None,
            values,
            images: Vec::new(),
            explanation,
            model: None,
            validation: Vec::new(),
        },
        measured,
    }
}

fn kv(k: impl Into<String>, v: impl Into<String>) -> (String, String) {
    (k.into(), v.into())
}

/// Greatest common divisor of the distances of `points` from the first; `None` with fewer
/// than two points.
fn spacing(points: &[u32]) -> Option<u32> {
    fn gcd(a: u32, b: u32) -> u32 {
        if b == 0 {
            a
        } else {
            gcd(b, a % b)
        }
    }
    let first = *points.first()?;
    let g = points[1..].iter().fold(0, |g, &p| gcd(g, p - first));
    (g > 0).then_some(g)
}

/// Bits of precision from the spacing `g` of changes in a sweep of `2^sweep_bits` steps
/// per unit: `sweep_bits - log2(g)`; `Err` with the reason when `g` is not a power of two.
fn bits_from_spacing(g: u32, sweep_bits: u32) -> Result<u32, String> {
    if !g.is_power_of_two() || g.trailing_zeros() > sweep_bits {
        return Err(format!(
            "changes are {g}/2^{sweep_bits} apart, not a power-of-two step"
        ));
    }
    Ok(sweep_bits - g.trailing_zeros())
}

/// `n` bits, written `>= n` when `n` is the sweep's own resolution (finer steps would be
/// needed to see more).
fn bits_text(n: u32, sweep_bits: u32) -> String {
    if n >= sweep_bits {
        format!(">= {sweep_bits}")
    } else {
        n.to_string()
    }
}

/// The reference's rules with what these findings measured of a device, when that
/// differs from lavapipe's: today its sub-pixel bits, when fewer than 8. The driver
/// report re-runs a differing probe under these rules to test whether they explain the
/// difference ([`ModelCheck`]).
pub fn model_rules(findings: &[Finding]) -> Option<RasterRules> {
    let bits = findings
        .iter()
        .filter(|f| f.probe.id == "measure/subpixel-bits")
        .flat_map(|f| &f.measured)
        .find(|(k, _)| k == "subPixelPrecisionBits")
        .and_then(|(_, v)| v.parse::<u32>().ok())?;
    (1..FIXED_ORDER).contains(&bits).then_some(RasterRules {
        subpixel_bits: bits,
        ..RasterRules::LAVAPIPE
    })
}

/// The parameters of a model run under `rules`, named as the report shows them.
pub fn model_parameters(rules: &RasterRules) -> Vec<(String, String)> {
    let mut p = vec![kv(
        "subPixelPrecisionBits",
        format!("{} (measured: measure/subpixel-bits)", rules.subpixel_bits),
    )];
    let (x, y) = rules.sample_offset;
    p.push(kv(
        "sample positions",
        if (x, y) == (0, 0) {
            "the standard ones".to_owned()
        } else {
            format!("the standard ones + ({x}, {y})/256 px")
        },
    ));
    p
}

fn draw_frame(target: Target<'_>, config: DrawConfig, tris: &[Triangle]) -> Result<Frame> {
    Ok(match target {
        Target::Vulkan { ctx, .. } => Drawer::new(ctx, config)?.draw(tris)?,
        Target::Reference => RefDrawer::new(config)?.draw(tris)?,
    })
}

/// Two triangles covering the axis-aligned rectangle `[x0, x1] x [y0, y1]` (pixels) of a
/// `w` x `h` target, white.
fn rect(x0: f32, y0: f32, x1: f32, y1: f32, w: u32, h: u32) -> [Triangle; 2] {
    let p = |x: f32, y: f32| {
        [
            x / (w as f32 / 2.0) - 1.0,
            y / (h as f32 / 2.0) - 1.0,
            0.5,
            1.0,
        ]
    };
    let white = [1.0; 4];
    [
        Triangle::flat([p(x0, y0), p(x1, y0), p(x0, y1)], white),
        Triangle::flat([p(x1, y0), p(x1, y1), p(x0, y1)], white),
    ]
}

// ---------------------------------------------------------------------------------------
// measure/subpixel-bits

/// Cell size: one sweep step per cell.
const SP_CELL: u32 = 64;
/// Cells per row of the target.
const SP_COLS: u32 = 16;
/// Sweep steps of 1/1024 pixel (a quarter of a pixel in all).
const SP_STEPS: u32 = 256;
/// Sweep resolution: 2^10 steps per pixel.
const SP_SWEEP_BITS: u32 = 10;
/// Triangles per cell, side by side.
const SP_TRIS: u32 = 8;
const SP_SIZE: u32 = SP_CELL * SP_COLS;

const SUBPIXEL_DESC: &str = "Measures subPixelPrecisionBits. A 1024x1024 target holds 256 \
cells of 64x64 pixels; cell k holds 8 tall, thin triangles whose two fixed vertices are the \
same in every cell (relative to the cell), while the third vertex is moved right by \
(k + 0.5)/1024 pixel (the extra half step keeps every position off the snapping grid's \
rounding ties). A rasteriser snaps vertices to a grid of 2^-n pixel before evaluating \
edges, so a cell's coverage (the long edges cross pixel centres at many different \
fractions) changes only where the moving vertex crosses a snapping boundary: the changes \
between neighbouring cells come 2^(10-n) steps apart. n = 10 - log2(the greatest common \
divisor of the distances between changes). Answer: 8 on lavapipe (FIXED_ORDER 8) and on \
the reference.";

fn subpixel_triangles() -> Vec<Triangle> {
    let ndc = |v: f32| v / (SP_SIZE as f32 / 2.0) - 1.0;
    let p = |x: f32, y: f32| [ndc(x), ndc(y), 0.5, 1.0];
    let mut out = Vec::new();
    for k in 0..SP_STEPS {
        let cx = (k % SP_COLS * SP_CELL) as f32;
        let cy = (k / SP_COLS * SP_CELL) as f32;
        // Exact in f32: at most 21 significant bits.
        let off = (k as f32 + 0.5) / (1 << SP_SWEEP_BITS) as f32;
        for m in 0..SP_TRIS {
            let m = m as f32;
            let x0 = cx + 8.0 * m + 0.5 + m / 16.0;
            let a = p(x0, cy + 1.0);
            let b = p(x0 + 0.75, cy + 63.0);
            let c = p(x0 + 6.0 + off, cy + 17.375 + 4.0 * m);
            out.push(Triangle::flat([a, c, b], [1.0; 4]));
        }
    }
    out
}

/// Sweep steps (1..SP_STEPS) at which a cell's coverage differs from the previous cell's.
fn subpixel_changes(target: Target<'_>) -> Result<Vec<u32>> {
    let frame = draw_frame(
        target,
        DrawConfig::new(SP_SIZE, SP_SIZE, Msaa::X1),
        &subpixel_triangles(),
    )?;
    let cell = |k: u32| -> Vec<bool> {
        let (cx, cy) = (k % SP_COLS * SP_CELL, k / SP_COLS * SP_CELL);
        (0..SP_CELL * SP_CELL)
            .map(|i| {
                let idx = frame.index(cx + i % SP_CELL, cy + i / SP_CELL, 0);
                frame.color.get(idx).is_some_and(|c| c[0] != 0)
            })
            .collect()
    };
    let mut changes = Vec::new();
    let mut prev = cell(0);
    if !prev.iter().any(|&b| b) {
        bail!("the first cell has no coverage at all");
    }
    for k in 1..SP_STEPS {
        let cur = cell(k);
        if cur != prev {
            changes.push(k);
        }
        prev = cur;
    }
    Ok(changes)
}

/// Bits from the coverage changes, and the text for them.
fn subpixel_measure(target: Target<'_>) -> Result<(Vec<u32>, Result<u32, String>)> {
    let changes = subpixel_changes(target)?;
    let bits = match spacing(&changes) {
        Some(g) => bits_from_spacing(g, SP_SWEEP_BITS),
        None => Err(format!(
            "only {} coverage change(s) in the sweep",
            changes.len()
        )),
    };
    Ok((changes, bits))
}

fn subpixel_bits(target: Target<'_>) -> Finding {
    let probe = info("measure/subpixel-bits", GROUP_RASTER, SUBPIXEL_DESC);
    let (changes, bits) = match subpixel_measure(target) {
        Ok(m) => m,
        Err(e) => return Finding::skipped(probe, &target, format!("{e:#}")),
    };
    let listed: Vec<String> = changes.iter().take(12).map(|c| c.to_string()).collect();
    let mut values = vec![
        kv("coverage changes in the sweep", changes.len().to_string()),
        kv(
            "first changes (1/1024 px)",
            format!(
                "{}{}",
                listed.join(", "),
                if changes.len() > 12 { ", ..." } else { "" }
            ),
        ),
    ];
    let mut measured = Vec::new();
    let n = match bits {
        Ok(n) => {
            let text = bits_text(n, SP_SWEEP_BITS);
            values.push(kv("sub-pixel bits", text.clone()));
            measured.push(kv("subPixelPrecisionBits", text));
            n
        }
        Err(why) => {
            values.push(kv("sub-pixel bits", "not measurable"));
            let problem = format!("The sweep found no regular snapping grid: {why}.");
            return finding(probe, &target, values, measured, Some(problem));
        }
    };
    let expected = match target {
        Target::Reference => Ok(Ok(8)),
        Target::Vulkan { .. } => subpixel_measure(Target::Reference).map(|(_, b)| b),
    };
    let problem = match expected {
        Ok(Ok(want)) if want == n => None,
        Ok(Ok(want)) => Some(format!(
            "Coverage changes every 2^-{n} pixel here; the reference (lavapipe's rules: \
             vertices snapped to 1/256 pixel, FIXED_ORDER 8 in lp_setup_tri.c) measures \
             {want} bits. The Vulkan specification only requires subPixelPrecisionBits >= 4."
        )),
        Ok(Err(why)) => Some(format!("The reference's own sweep failed: {why}.")),
        Err(e) => Some(format!("The reference's own sweep failed: {e:#}.")),
    };
    finding(probe, &target, values, measured, problem)
}

// ---------------------------------------------------------------------------------------
// measure/sample-positions-4x

/// Sweep steps per pixel (positions are found to the nearest 1/64 pixel).
const SL_STEPS: u32 = 64;
const SL_W: u32 = 2 * SL_STEPS;
const SL_H: u32 = 4;
/// The standard 4x locations in 1/16 pixel.
const STANDARD_4X: [(u32, u32); 4] = [(6, 2), (14, 6), (2, 10), (10, 14)];

const SAMPLES_DESC: &str = "Measures the 4x sample positions (standardSampleLocations). \
In a 128x4 4x target, pixel (2k, 0) holds a rectangle from the pixel's left side to \
x = (k + 0.5)/64 (a vertical edge) and pixel (2k, 2) one from its top to y = (k + 0.5)/64 \
(a horizontal edge), for k = 0..63. Each sample is read back on its own; a sample at x \
is covered once the edge passes it, so the first covering k gives its x to the nearest \
1/64 pixel (likewise y). Answer: the standard locations (0.375, 0.125), (0.875, 0.375), \
(0.125, 0.625), (0.625, 0.875), i.e. (6,2), (14,6), (2,10), (10,14) in 1/16 pixel.";

fn sample_triangles() -> Vec<Triangle> {
    let mut out = Vec::new();
    for k in 0..SL_STEPS {
        let x = (2 * k) as f32;
        let edge = (k as f32 + 0.5) / SL_STEPS as f32;
        out.extend(rect(x, 0.0, x + edge, 1.0, SL_W, SL_H));
        out.extend(rect(x, 2.0, x + 1.0, 2.0 + edge, SL_W, SL_H));
    }
    out
}

/// Each sample's position in 1/64 pixel, as `draw` renders the sweep.
fn sample_positions_64(
    draw: impl FnOnce(DrawConfig, &[Triangle]) -> Result<Frame>,
) -> Result<[(u32, u32); 4]> {
    let frame = draw(DrawConfig::new(SL_W, SL_H, Msaa::X4), &sample_triangles())?;
    if frame.samples != 4 {
        bail!("read back {} samples per pixel, not 4", frame.samples);
    }
    let covered = |x: u32, y: u32, s: u32| {
        frame
            .color
            .get(frame.index(x, y, s))
            .is_some_and(|c| c[0] != 0)
    };
    let first = |row: u32, s: u32| -> Result<u32> {
        let hits: Vec<bool> = (0..SL_STEPS).map(|k| covered(2 * k, row, s)).collect();
        let k = hits
            .iter()
            .position(|&h| h)
            .ok_or_else(|| anyhow!("sample {s} is never covered in row {row}"))?;
        if hits[k..].iter().any(|&h| !h) {
            bail!("sample {s}'s coverage in row {row} is not monotonic in the edge position");
        }
        Ok(k as u32)
    };
    let mut out = [(0, 0); 4];
    for (s, o) in out.iter_mut().enumerate() {
        *o = (first(0, s as u32)?, first(2, s as u32)?);
    }
    Ok(out)
}

fn sixteenths(v: u32) -> String {
    if v % 4 == 0 {
        (v / 4).to_string()
    } else {
        format!("{}", v as f32 / 4.0)
    }
}

fn sample_positions(target: Target<'_>, rules: Option<RasterRules>) -> Finding {
    let probe = info("measure/sample-positions-4x", GROUP_RASTER, SAMPLES_DESC);
    if let Target::Vulkan { ctx, .. } = target {
        let counts = ctx.info().limits.framebuffer_color_sample_counts;
        if !counts.contains(vk::SampleCountFlags::TYPE_4) {
            return Finding::skipped(probe, &target, "4x colour attachments are not supported");
        }
    }
    let pos = match sample_positions_64(|c, t| draw_frame(target, c, t)) {
        Ok(p) => p,
        Err(e) => return Finding::skipped(probe, &target, format!("{e:#}")),
    };
    let text = |p: &[(u32, u32)]| {
        p.iter()
            .map(|&(x, y)| format!("({},{})", sixteenths(x), sixteenths(y)))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let standard: Vec<(u32, u32)> = STANDARD_4X.iter().map(|&(x, y)| (4 * x, 4 * y)).collect();
    let is_standard = pos.as_slice() == standard.as_slice();
    let mut values: Vec<(String, String)> = pos
        .iter()
        .enumerate()
        .map(|(s, &(x, y))| {
            kv(
                format!("sample {s} (px)"),
                format!("({}, {})", x as f32 / 64.0, y as f32 / 64.0),
            )
        })
        .collect();
    values.push(kv("positions (1/16 px)", text(&pos)));
    values.push(kv("standard positions", is_standard.to_string()));
    let measured = vec![
        kv("standardSampleLocations", is_standard.to_string()),
        kv("samplePositions4x (1/16 px)", text(&pos)),
    ];
    let problem = (!is_standard).then(|| {
        format!(
            "The 4x samples measure as {} (1/16 pixel), not as the standard locations {}. \
             Were they really there, that would be allowed only when \
             standardSampleLocations is false (Vulkan specification, Multisampling: \
             standard sample locations).",
            text(&pos),
            text(&standard)
        )
    });
    // Coarser snapping moves the swept edges too: re-measure the standard positions on
    // the reference snapping as this device was measured to.
    let mut f = finding(probe, &target, values, measured, problem);
    if let (false, Some(rules)) = (is_standard, rules) {
        match sample_positions_model(&pos, &standard, rules) {
            Ok((check, model_pos)) => {
                if check.residual == 0 {
                    // Every position is what the standard ones measure as under this
                    // device's snapping: the sweep's finding is the snapping, not the
                    // positions (it resolves only 1/2^bits pixel here).
                    for (k, v) in f.measured.iter_mut() {
                        if k == "standardSampleLocations" {
                            *v = "true".into();
                        }
                    }
                    f.result.values.push(kv(
                        "standard positions, under this device's snapping",
                        "true (the standard locations measure exactly so)",
                    ));
                }
                if let Some(e) = f.result.explanation.as_mut() {
                    e.push_str(&format!(
                        " The reference with the standard locations, snapping vertices to \
                         {} sub-pixel bits as this device does, measures {}.",
                        rules.subpixel_bits,
                        text(&model_pos)
                    ));
                }
                f.result.model = Some(check);
            }
            Err(e) => f
                .result
                .values
                .push(kv("re-run on the reference", format!("failed: {e:#}"))),
        }
    }
    f
}

/// The sample-position sweep on the reference under `rules` with the standard
/// locations: how many of the device's `pos` differ from the standard ones (before) and
/// from the re-run's (the residual).
fn sample_positions_model(
    pos: &[(u32, u32); 4],
    standard: &[(u32, u32)],
    rules: RasterRules,
) -> Result<(ModelCheck, [(u32, u32); 4])> {
    let model = sample_positions_64(|c, t| Ok(RefDrawer::with_rules(c, rules)?.draw(t)?))?;
    let count = |other: &[(u32, u32)]| pos.iter().zip(other).filter(|(a, b)| a != b).count();
    Ok((
        ModelCheck {
            parameters: model_parameters(&rules),
            unit: "sample positions".into(),
            before: count(standard) as u64,
            residual: count(&model) as u64,
            images: Vec::new(),
        },
        model,
    ))
}

// ---------------------------------------------------------------------------------------
// measure/depth-bias-r

const DB_W: u32 = 128;
const DB_H: u32 = 16;
/// Region width: five 16x16 regions side by side.
const DB_REGION: u32 = 16;
/// Depth of the flat quads for unorm formats: low enough that f32 depth (ulp 2^-30
/// there) resolves every 24-bit code.
const DB_Z_UNORM: f32 = 1.0 / 64.0;
/// Depth of the flat quads for float formats (r depends on the exponent of |z|), and of
/// the extra pair showing f32 rounding at 0.5 for unorm formats.
const DB_Z_HALF: f32 = 0.5;
/// Depth of the sloped quads at their left and right sides.
const DB_SLOPE_Z: (f32, f32) = (0.25, 0.41);
/// The larger constant factor (for resolution).
const DB_BIG: f32 = 16.0;

const DEPTH_DESC: &str = "Measures the depth-bias unit r per depth format. 16x16 quads \
are drawn side by side with depth compare ALWAYS and writes on, each with its own \
vkCmdSetDepthBias (clamp 0): a flat quad without bias, with depthBiasConstantFactor 1 and \
with 16 (slope 0), at z = 1/64 for unorm formats (where f32 depth resolves every code) \
and z = 0.5 for D32_SFLOAT; a quad whose depth rises 0.01 per pixel along x without bias \
and with depthBiasSlopeFactor 1; and, for unorm formats, a flat pair at z = 0.5 without \
bias and with constant 16. r = (biased - unbiased depth) / constant factor, read at the \
quads' centres; the slope quad's offset divided by max(|dz/dx|, |dz/dy|) = 0.01 should be \
1. Answers (lavapipe's rules, the reference): unorm formats r = 2/(2^n - 1) (2/65535 for \
D16, 2/16777215 for D24; the specification allows up to 2 x 2^-n); D32_SFLOAT \
r = 2^(e - 23) with e the exponent of the primitive's largest |z|, so 2^-24 at z = 0.5. \
At z = 0.5 a D24 target shows 31 codes for constant 16, not 32: the biased depth is an \
f32 (ulp 2^-24, about one D24 code) before it is converted to a code.";

/// One depth format to measure.
#[derive(Debug, Clone, Copy)]
struct DepthCase {
    format: vk::Format,
    reference: reference::DepthFormat,
    /// Unorm bits, `None` for float.
    unorm_bits: Option<u32>,
}

impl DepthCase {
    /// The depth of the flat quads that give `r`.
    fn flat_z(&self) -> f32 {
        match self.unorm_bits {
            Some(_) => DB_Z_UNORM,
            None => DB_Z_HALF,
        }
    }
}

/// A depth format's measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
struct DepthMeasure {
    /// r from the constant factor 1.
    r1: f64,
    /// r from the constant factor 16.
    r16: f64,
    /// Slope-factor offset / max slope.
    slope_ratio: f64,
    /// The offset of constant 16 at z = 0.5, divided by 16 (f32 depth rounding included).
    half16: f64,
}

/// One biased quad: two triangles' clip-space vertices and (constant, clamp, slope).
type BiasedQuad = ([[f32; 4]; 6], (f32, f32, f32));

/// The quads, one per 16-pixel region from the left, flat ones at `flat_z`.
fn depth_draws(flat_z: f32) -> Vec<BiasedQuad> {
    let quad = |r: u32, z: (f32, f32)| -> [[f32; 4]; 6] {
        let x0 = (r * DB_REGION) as f32 / (DB_W as f32 / 2.0) - 1.0;
        let x1 = ((r + 1) * DB_REGION) as f32 / (DB_W as f32 / 2.0) - 1.0;
        let (y0, y1) = (-1.0, 1.0);
        [
            [x0, y0, z.0, 1.0],
            [x1, y0, z.1, 1.0],
            [x0, y1, z.0, 1.0],
            [x1, y0, z.1, 1.0],
            [x1, y1, z.1, 1.0],
            [x0, y1, z.0, 1.0],
        ]
    };
    vec![
        (quad(0, (flat_z, flat_z)), (0.0, 0.0, 0.0)),
        (quad(1, (flat_z, flat_z)), (1.0, 0.0, 0.0)),
        (quad(2, (flat_z, flat_z)), (DB_BIG, 0.0, 0.0)),
        (quad(3, DB_SLOPE_Z), (0.0, 0.0, 0.0)),
        (quad(4, DB_SLOPE_Z), (0.0, 0.0, 1.0)),
        (quad(5, (DB_Z_HALF, DB_Z_HALF)), (0.0, 0.0, 0.0)),
        (quad(6, (DB_Z_HALF, DB_Z_HALF)), (DB_BIG, 0.0, 0.0)),
    ]
}

/// The depth, in [0, 1], at the centre pixel of each region, from the stored values.
fn depth_measure(depth_at: impl Fn(u32) -> f64) -> DepthMeasure {
    let at = |r: u32| depth_at(r * DB_REGION + DB_REGION / 2);
    let plain = at(0);
    let slope = f64::from((DB_SLOPE_Z.1 - DB_SLOPE_Z.0) / DB_REGION as f32);
    DepthMeasure {
        r1: at(1) - plain,
        r16: (at(2) - plain) / f64::from(DB_BIG),
        slope_ratio: (at(4) - at(3)) / slope,
        half16: (at(6) - at(5)) / f64::from(DB_BIG),
    }
}

/// Draws [`depth_draws`] on the Vulkan device into `case.format` and returns the row
/// `DB_H / 2` of stored depths (unorm codes divided by `2^n - 1`).
fn vulkan_depth(ctx: &Context, case: DepthCase) -> Result<Vec<f64>> {
    let format = case.format;
    let vs = probekit::shaders::AGREE_DEPTH_VERT.words();
    let mut d = GraphicsPipelineDesc::new("measure depth bias", &vs, None, vk::Format::UNDEFINED);
    d.vertex_bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: 16,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    d.vertex_attributes = vec![vk::VertexInputAttributeDescription {
        location: 0,
        binding: 0,
        format: vk::Format::R32G32B32A32_SFLOAT,
        offset: 0,
    }];
    d.depth_format = Some(format);
    d.depth = Some(DepthState {
        compare: vk::CompareOp::ALWAYS,
        write: true,
        bias: None,
        clamp: false,
    });
    d.dynamic_depth_bias = true;
    let pipe = Pipeline::graphics(ctx, &d)?;
    let draws = depth_draws(case.flat_z());
    let verts: Vec<[f32; 4]> = draws.iter().flat_map(|(v, _)| *v).collect();
    let vbuf = Buffer::with_data(
        ctx,
        "measure depth bias vertices",
        bytemuck::cast_slice(&verts),
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;
    let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let depth = Image::new(
        ctx,
        "measure depth bias target",
        ImageDesc::new(format, DB_W, DB_H),
        usage,
    )?;
    let texel: u64 = if format == vk::Format::D16_UNORM {
        2
    } else {
        4
    };
    let rb = readback::host_buffer(
        ctx,
        "measure depth bias readback",
        u64::from(DB_W * DB_H) * texel,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    ctx.one_shot("measure depth bias", |cmd| {
        let stages = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let layout = vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
        let to_attachment = ImageBarrier::new(
            &depth,
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            (
                stages,
                vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
            vk::ImageLayout::UNDEFINED,
            layout,
        );
        let to_copy = ImageBarrier::new(
            &depth,
            (stages, vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE),
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
            layout,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let extent = vk::Extent2D {
            width: DB_W,
            height: DB_H,
        };
        let rendering = Rendering {
            extent,
            color: Vec::new(),
            depth: Some(Attachment::cleared(
                &depth,
                layout,
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
            )),
        };
        // The pipeline has dynamic depth bias with depth bias enabled.
        cmd.image_barriers(&[to_attachment]);
        cmd.render(&rendering, |r| {
            r.bind_pipeline(&pipe);
            r.set_full_viewport(extent);
            r.bind_vertex_buffers(0, &[(&vbuf, 0)]);
            for (i, (_, (constant, clamp, slope))) in draws.iter().enumerate() {
                r.set_depth_bias(*constant, *clamp, *slope);
                r.draw(6, 1, 6 * i as u32, 0);
            }
            Ok(())
        })?;
        cmd.image_barriers(&[to_copy]);
        // The depth aspect, as the readback of a depth/stencil image takes it.
        cmd.read_back(&depth, 0, &rb)
    })?;
    let bytes = rb
        .mapped()
        .ok_or_else(|| anyhow!("the depth readback buffer is not host visible"))?;
    let row = (DB_H / 2 * DB_W) as usize;
    let t = texel as usize;
    let stored = |i: usize| -> Result<f64> {
        let b = bytes
            .get((row + i) * t..(row + i + 1) * t)
            .ok_or_else(|| anyhow!("depth readback too short"))?;
        Ok(match (format, case.unorm_bits) {
            (vk::Format::D16_UNORM, _) => f64::from(u16::from_le_bytes([b[0], b[1]])) / 65_535.0,
            (_, Some(bits)) => {
                let code = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) & ((1 << bits) - 1);
                f64::from(code) / f64::from((1u32 << bits) - 1)
            }
            (_, None) => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        })
    };
    (0..DB_W as usize).map(stored).collect()
}

/// The reference's row `DB_H / 2` for the same draws.
fn reference_depth(case: DepthCase) -> Result<Vec<f64>> {
    use reference::{ClipVertex, CompareOp, DepthBias, DepthOnly, Samples, Viewport};
    let fmt = case.reference;
    let mut target = reference::Target::with_depth_format(DB_W, DB_H, Samples::X1, fmt)?;
    target.clear_depth(1.0);
    let mut p = reference::Pipeline::new(Viewport::full(DB_W, DB_H));
    p.depth = Some(reference::DepthState {
        compare: CompareOp::Always,
        write: true,
    });
    p.color_write = false;
    for (verts, (constant, clamp, slope)) in depth_draws(case.flat_z()) {
        p.depth_bias = Some(DepthBias {
            constant,
            slope,
            clamp,
        });
        let v = verts.map(|c| ClipVertex::new(c, []));
        reference::draw(&mut target, &p, &v, None, &DepthOnly)?;
    }
    (0..DB_W)
        .map(|x| {
            let z = target
                .sample_depth(x, DB_H / 2, 0)
                .ok_or_else(|| anyhow!("reference depth ({x}, {}) missing", DB_H / 2))?;
            // sample_depth decodes unorm codes; quantize gives the code back exactly.
            Ok(match case.unorm_bits {
                Some(bits) => f64::from(fmt.quantize(z)) / f64::from((1u32 << bits) - 1),
                None => f64::from(z),
            })
        })
        .collect()
}

/// `r` written as a multiple of `2/(2^n - 1)` (unorm) or a power of two (float).
fn r_text(r: f64, unorm_bits: Option<u32>) -> String {
    match unorm_bits {
        Some(n) => {
            let k = r * f64::from((1u32 << n) - 1);
            if (k - k.round()).abs() < 1e-6 {
                format!("{}/(2^{n}-1)", k.round())
            } else {
                format!("{r:e}")
            }
        }
        None => {
            let e = r.log2();
            if r > 0.0 && (e - e.round()).abs() < 1e-9 {
                format!("2^{}", e.round())
            } else {
                format!("{r:e}")
            }
        }
    }
}

/// `r` times `2^n`, the multiple of the specification's `2^-n` unit (unorm only).
fn r_over_unit(r: f64, n: u32) -> String {
    format!("{:.5} x 2^-{n}", r * f64::from(1u32 << n))
}

/// The D24 format the device can render, if any.
fn d24_format(ctx: &Context) -> Option<vk::Format> {
    [
        vk::Format::X8_D24_UNORM_PACK32,
        vk::Format::D24_UNORM_S8_UINT,
    ]
    .into_iter()
    .find(|&f| is_depth_attachment(ctx, f))
}

fn is_depth_attachment(ctx: &Context, format: vk::Format) -> bool {
    let props = ctx.format_properties(format);
    props
        .optimal_tiling_features
        .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
}

/// The expected (reference-analysis) measurement of `case`.
fn depth_expected(case: DepthCase) -> DepthMeasure {
    let (r, half16) = match case.unorm_bits {
        Some(n) => {
            let max = f64::from((1u32 << n) - 1);
            // At z = 0.5 the biased depth is an f32 (ulp 2^-24) before it becomes a code,
            // round(z * (2^n - 1)) in f32: for D24 that loses about one code in 32.
            let bias = (f64::from(DB_BIG) * 2.0 / max) as f32;
            let code = |z: f32| f64::from((z * max as f32).round_ties_even());
            let moved = code(DB_Z_HALF + bias) - code(DB_Z_HALF);
            (2.0 / max, moved / f64::from(DB_BIG) / max)
        }
        // 0.5 = 1.0 x 2^-1: r = 2^(-1 - 23).
        None => (2f64.powi(-24), 2f64.powi(-24)),
    };
    DepthMeasure {
        r1: r,
        r16: r,
        slope_ratio: 1.0,
        half16,
    }
}

/// Whether two measurements agree: r to 1e-9 relative (exact on a bit-exact device), the
/// slope ratio to 1e-4 (float noise; unorm formats to a code's worth).
fn depth_agrees(a: &DepthMeasure, b: &DepthMeasure, unorm_bits: Option<u32>) -> bool {
    let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * y.abs().max(f64::MIN_POSITIVE);
    let slope_tol = match unorm_bits {
        Some(n) => 2.0 / f64::from((1u32 << n) - 1) / 0.01,
        None => 1e-4,
    };
    close(a.r1, b.r1, 1e-9)
        && close(a.r16, b.r16, 1e-9)
        && close(a.half16, b.half16, 1e-9)
        && (a.slope_ratio - b.slope_ratio).abs() <= slope_tol
}

fn depth_bias(target: Target<'_>) -> Finding {
    let probe = info("measure/depth-bias-r", GROUP_DEPTH, DEPTH_DESC);
    let mut cases = Vec::new();
    let mut values = Vec::new();
    let d16 = (
        vk::Format::D16_UNORM,
        reference::DepthFormat::D16Unorm,
        Some(16),
    );
    let d32 = (
        vk::Format::D32_SFLOAT,
        reference::DepthFormat::D32Float,
        None,
    );
    let d24 = match target {
        Target::Vulkan { ctx, .. } => d24_format(ctx),
        Target::Reference => Some(vk::Format::X8_D24_UNORM_PACK32),
    };
    for (format, reference, unorm_bits) in [
        Some(d16),
        d24.map(|f| (f, reference::DepthFormat::D24Unorm, Some(24))),
        Some(d32),
    ]
    .into_iter()
    .flatten()
    {
        if let Target::Vulkan { ctx, .. } = target {
            if !is_depth_attachment(ctx, format) {
                values.push(kv(format!("{format:?}"), "not a depth attachment here"));
                continue;
            }
        }
        cases.push(DepthCase {
            format,
            reference,
            unorm_bits,
        });
    }
    if d24.is_none() {
        values.push(kv("D24", "no D24 depth attachment format here"));
    }
    if cases.is_empty() {
        return Finding::skipped(probe, &target, "no depth attachment format to measure");
    }
    let mut measured = Vec::new();
    let mut problems = Vec::new();
    for case in cases {
        let name = format!("{:?}", case.format);
        let got = match target {
            Target::Vulkan { ctx, .. } => vulkan_depth(ctx, case),
            Target::Reference => reference_depth(case),
        }
        .map(|row| depth_measure(|x| row[x as usize]));
        let got = match got {
            Ok(m) => m,
            Err(e) => {
                values.push(kv(name.clone(), format!("failed: {e:#}")));
                problems.push(format!("{name} could not be measured: {e:#}."));
                continue;
            }
        };
        let key = match case.unorm_bits {
            Some(_) => format!("depthBiasR({name})"),
            None => format!("depthBiasR({name}, z=0.5)"),
        };
        let mut r_value = r_text(got.r16, case.unorm_bits);
        if let Some(n) = case.unorm_bits {
            r_value = format!("{r_value} = {}", r_over_unit(got.r16, n));
        }
        values.push(kv(
            format!("r {name} (constant 1)"),
            format!("{:e} = {}", got.r1, r_text(got.r1, case.unorm_bits)),
        ));
        values.push(kv(
            format!("r {name} (constant 16)"),
            format!("{:e} = {r_value}", got.r16),
        ));
        if let Some(n) = case.unorm_bits {
            values.push(kv(
                format!("r {name} at z = 0.5 (constant 16, f32 depth rounding)"),
                format!(
                    "{:e} = {} codes / 16",
                    got.half16,
                    (got.half16 * f64::from(DB_BIG) * f64::from((1u32 << n) - 1)).round()
                ),
            ));
        }
        values.push(kv(
            format!("slope offset / max slope {name}"),
            format!("{:.4}", got.slope_ratio),
        ));
        measured.push(kv(key, r_text(got.r16, case.unorm_bits)));
        measured.push(kv(
            format!("depthBiasSlope({name})"),
            format!("{:.4} x max(|dz/dx|, |dz/dy|)", got.slope_ratio),
        ));
        let (want, source) = match target {
            Target::Reference => (Ok(depth_expected(case)), "lavapipe's rules"),
            Target::Vulkan { .. } => (
                reference_depth(case).map(|row| depth_measure(|x| row[x as usize])),
                "the reference",
            ),
        };
        match want {
            Ok(want) if depth_agrees(&got, &want, case.unorm_bits) => {}
            Ok(want) => problems.push(format!(
                "{name}: r = {} (constant 1), {} (constant 16), slope ratio {:.4}; {source} \
                 gives r = {}, slope ratio {:.4}.",
                r_text(got.r1, case.unorm_bits),
                r_text(got.r16, case.unorm_bits),
                got.slope_ratio,
                r_text(want.r16, case.unorm_bits),
                want.slope_ratio
            )),
            Err(e) => problems.push(format!("{name}: the reference failed: {e:#}.")),
        }
    }
    let problem = (!problems.is_empty()).then(|| {
        format!(
            "{} Lavapipe applies units x 2/(2^n - 1) to unorm formats and 2^(e - 23) to \
             D32_SFLOAT (llvmpipe lp_setup_tri.c / lp_state_setup.c); the specification \
             requires r <= 2 x 2^-n for unorm and r = 2^(e - 23) for float formats.",
            problems.join(" ")
        )
    });
    finding(probe, &target, values, measured, problem)
}

// ---------------------------------------------------------------------------------------
// Texture sweeps (measure/subtexel-bits, measure/mipmap-bits)

/// Probe target size: one sweep step per pixel.
const TX_W: u32 = 64;
const TX_H: u32 = 64;
/// Steps per sweep: 2^12.
const TX_SWEEP_BITS: u32 = 12;
const TX_STEPS: u32 = 1 << TX_SWEEP_BITS;
const F32X4: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// Whether `format` can be sampled with LINEAR filtering.
fn filters_linearly(ctx: &Context, format: vk::Format) -> bool {
    engine::executor::device_caps(ctx, [format])
        .format_features
        .get(&format)
        .is_some_and(|f| f.contains(vk::FormatFeatureFlags2::SAMPLED_IMAGE_FILTER_LINEAR))
}

/// A sampled image with `levels` (level 0 first, each half the previous size, tightly
/// packed texels), uploaded and left in SHADER_READ_ONLY_OPTIMAL.
fn upload_texture(
    ctx: &Context,
    format: vk::Format,
    (w, h): (u32, u32),
    levels: &[Vec<u8>],
) -> Result<Image> {
    Ok(probekit::probe::upload_texture(ctx, format, w, h, levels)?)
}

/// Renders TX_W x TX_H with `probe_fullscreen.vert` and `fs` into an RGBA32F attachment and
/// returns every pixel, row-major.
fn render_probe(
    ctx: &Context,
    fs: engine::shaders::Shader,
    bindings: &[Binding<'_>],
    push: &[u8],
) -> Result<Vec<[f32; 4]>> {
    let set = DescriptorSet::new(ctx, "measure probe set", STAGES, bindings)?;
    let vs_code = probekit::shaders::PROBE_FULLSCREEN_VERT.words();
    let fs_code = fs.words();
    let mut d = GraphicsPipelineDesc::new("measure probe", &vs_code, Some(&fs_code), F32X4);
    d.set_layouts = vec![set.layout];
    d.push_constants = vec![vk::PushConstantRange {
        stage_flags: STAGES,
        offset: 0,
        size: push.len() as u32,
    }];
    let pipe = Pipeline::graphics(ctx, &d)?;
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let image = Image::new(
        ctx,
        "measure probe target",
        ImageDesc::new(F32X4, TX_W, TX_H),
        usage,
    )?;
    let buf = readback::readback_buffer(ctx, &image)?;
    ctx.one_shot("measure probe", |cmd| {
        let color_write = (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
        );
        let to_attachment = ImageBarrier::new(
            &image,
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            color_write,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        );
        let to_copy = ImageBarrier::new(
            &image,
            color_write,
            (
                vk::PipelineStageFlags2::COPY,
                vk::AccessFlags2::TRANSFER_READ,
            ),
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let extent = vk::Extent2D {
            width: TX_W,
            height: TX_H,
        };
        let rendering = Rendering {
            extent,
            color: vec![Attachment::cleared(
                &image,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::ClearValue {
                    color: vk::ClearColorValue { float32: [-7.0; 4] },
                },
            )],
            depth: None,
        };
        cmd.image_barriers(&[to_attachment]);
        cmd.render(&rendering, |r| {
            r.bind_pipeline(&pipe);
            r.set_full_viewport(extent);
            r.bind_descriptor_set(&pipe, 0, &set);
            r.push_constant_bytes(&pipe, STAGES, 0, push)?;
            r.draw(3, 1, 0, 0);
            Ok(())
        })?;
        cmd.image_barriers(&[to_copy]);
        cmd.read_back(&image, 0, &buf)
    })?;
    let bytes = buf
        .mapped()
        .ok_or_else(|| anyhow!("the probe readback buffer is not host visible"))?;
    let n = (TX_W * TX_H) as usize;
    if bytes.len() < n * 16 {
        bail!("probe readback too short");
    }
    Ok(bytes[..n * 16]
        .chunks_exact(16)
        .map(|t| {
            std::array::from_fn(|c| {
                f32::from_le_bytes([t[4 * c], t[4 * c + 1], t[4 * c + 2], t[4 * c + 3]])
            })
        })
        .collect())
}

/// Sweep steps (1..) at which the value differs from the previous step's.
fn changes(values: &[f32]) -> Vec<u32> {
    (1..values.len())
        .filter(|&i| values[i].to_bits() != values[i - 1].to_bits())
        .map(|i| i as u32)
        .collect()
}

/// Bits from a sweep's changes (their spacing), as a number or the reason it is not one.
fn sweep_bits(values: &[f32]) -> Result<u32, String> {
    let c = changes(values);
    match spacing(&c) {
        Some(g) => bits_from_spacing(g, TX_SWEEP_BITS),
        None => Err(format!("only {} change(s) in the sweep", c.len())),
    }
}

fn distinct(values: &[f32]) -> usize {
    let mut v: Vec<u32> = values.iter().map(|f| f.to_bits()).collect();
    v.sort_unstable();
    v.dedup();
    v.len()
}

// ---------------------------------------------------------------------------------------
// measure/subtexel-bits

const SUBTEXEL_DESC: &str = "Measures subTexelPrecisionBits. A 2x1 texture (black, white) \
is sampled with LINEAR filtering and CLAMP_TO_EDGE at u = 0.25 + 0.5 (i + 0.5)/4096, \
i = 0..4095 (from the first texel's centre to the second's in 1/4096 of a texel; the half \
step keeps clear of rounding ties), one sample per pixel \
of a 64x64 RGBA32F target. The filter weight is quantised to 2^-n of a texel, so the output \
changes every 2^(12-n) steps: n = 12 - log2(the greatest common divisor of the distances \
between changes). Measured on R8G8B8A8_UNORM (the reported value) and on \
R32G32B32A32_SFLOAT. Answer (lavapipe's 8-bit filtering path, the reference): 8 bits for \
unorm8 textures; float textures take llvmpipe's float path, whose weights are not \
quantised (>= 12 in this sweep).";

fn subtexel_uvs() -> Vec<[f32; 2]> {
    (0..TX_STEPS)
        .map(|i| [0.25 + 0.5 * ((i as f32 + 0.5) / TX_STEPS as f32), 0.5])
        .collect()
}

/// The red channel of the sweep on `format` (RGBA8 unorm or RGBA32 float).
fn subtexel_sweep(target: Target<'_>, float: bool) -> Result<Vec<f32>> {
    let uvs = subtexel_uvs();
    match target {
        Target::Reference => {
            use reference::{Sampler as RefSampler, Texture2D, Wrap};
            let tex = Texture2D::from_rgba8(2, 1, &[[0, 0, 0, 255], [255, 255, 255, 255]])?;
            let s = RefSampler {
                mag: reference::Filter::Linear,
                min: reference::Filter::Linear,
                mipmap: reference::Filter::Nearest,
                wrap_u: Wrap::ClampToEdge,
                wrap_v: Wrap::ClampToEdge,
            };
            Ok(uvs
                .iter()
                .map(|&uv| {
                    if float {
                        tex.sample(uv, &s)[0]
                    } else {
                        let k = tex.sample_bilinear_unorm8_lavapipe(
                            uv,
                            Wrap::ClampToEdge,
                            Wrap::ClampToEdge,
                        );
                        reference::color::unorm8_to_float(k[0])
                    }
                })
                .collect())
        }
        Target::Vulkan { ctx, .. } => {
            let (format, texels) = if float {
                let t: Vec<f32> = vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0];
                (F32X4, bytemuck::cast_slice::<f32, u8>(&t).to_vec())
            } else {
                (
                    vk::Format::R8G8B8A8_UNORM,
                    vec![0, 0, 0, 255, 255, 255, 255, 255],
                )
            };
            if !filters_linearly(ctx, format) {
                bail!("{format:?} cannot be filtered LINEAR here");
            }
            let tex = upload_texture(ctx, format, (2, 1), &[texels])?;
            let sampler = Sampler::new(
                ctx,
                "measure subtexel sampler",
                vk::Filter::LINEAR,
                vk::SamplerAddressMode::CLAMP_TO_EDGE,
            )?;
            let data: Vec<[f32; 4]> = uvs.iter().map(|uv| [uv[0], uv[1], 0.0, 0.0]).collect();
            let ubuf = Buffer::with_data(
                ctx,
                "measure subtexel uvs",
                bytemuck::cast_slice(&data),
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?;
            // probe_tex.frag mode 0: uv = uvs[y * width + x].xy.
            let push: Vec<u8> = [0u32, TX_W, 0, 0, 0, 0, 0, 0]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            let out = render_probe(
                ctx,
                probekit::shaders::PROBE_TEX_FRAG,
                &[Binding::Storage(&ubuf), Binding::sampled(&tex, &sampler)],
                &push,
            )?;
            Ok(out.iter().map(|t| t[0]).collect())
        }
    }
}

fn subtexel_bits(target: Target<'_>) -> Finding {
    let probe = info("measure/subtexel-bits", GROUP_TEXTURE, SUBTEXEL_DESC);
    let unorm = match subtexel_sweep(target, false) {
        Ok(v) => v,
        Err(e) => return Finding::skipped(probe, &target, format!("{e:#}")),
    };
    let mut values = Vec::new();
    let mut measured = Vec::new();
    let bits = sweep_bits(&unorm);
    values.push(kv(
        "R8G8B8A8_UNORM: distinct outputs",
        distinct(&unorm).to_string(),
    ));
    let text = match &bits {
        Ok(n) => bits_text(*n, TX_SWEEP_BITS),
        Err(why) => format!("not measurable ({why})"),
    };
    values.push(kv("R8G8B8A8_UNORM: sub-texel bits", text.clone()));
    if bits.is_ok() {
        measured.push(kv("subTexelPrecisionBits", text));
    }
    let float_bits = match subtexel_sweep(target, true) {
        Ok(f) => {
            values.push(kv(
                "R32G32B32A32_SFLOAT: distinct outputs",
                distinct(&f).to_string(),
            ));
            let b = sweep_bits(&f);
            let t = match &b {
                Ok(n) => bits_text(*n, TX_SWEEP_BITS),
                Err(why) => format!("not measurable ({why})"),
            };
            values.push(kv("R32G32B32A32_SFLOAT: sub-texel bits", t.clone()));
            measured.push(kv("subTexelPrecisionBits(R32G32B32A32_SFLOAT)", t));
            Some(b)
        }
        Err(e) => {
            values.push(kv("R32G32B32A32_SFLOAT", format!("not measured: {e:#}")));
            None
        }
    };
    let (want, want_float) = match target {
        Target::Reference => (Ok(8), Some(Ok(TX_SWEEP_BITS))),
        Target::Vulkan { .. } => (
            subtexel_sweep(Target::Reference, false)
                .map_err(|e| format!("{e:#}"))
                .and_then(|v| sweep_bits(&v)),
            subtexel_sweep(Target::Reference, true)
                .ok()
                .map(|v| sweep_bits(&v)),
        ),
    };
    let mut problems = Vec::new();
    match (&bits, &want) {
        (Ok(a), Ok(b)) if a == b => {}
        (Ok(a), Ok(b)) => problems.push(format!(
            "Unorm8 LINEAR filtering weights are quantised to {} bits here; the reference \
             (llvmpipe's 8-bit AoS path, lp_bld_sample_aos.c: weights with 8 fractional bits) \
             measures {}.",
            bits_text(*a, TX_SWEEP_BITS),
            bits_text(*b, TX_SWEEP_BITS)
        )),
        (Err(why), _) => problems.push(format!("The unorm8 sweep has no regular steps: {why}.")),
        (_, Err(why)) => problems.push(format!("The reference's sweep failed: {why}.")),
    }
    if let (Some(Ok(a)), Some(Ok(b))) = (&float_bits, &want_float) {
        if a != b {
            problems.push(format!(
                "Float-texture weights are quantised to {} bits here, the reference's to {}.",
                bits_text(*a, TX_SWEEP_BITS),
                bits_text(*b, TX_SWEEP_BITS)
            ));
        }
    }
    let problem = (!problems.is_empty()).then(|| problems.join(" "));
    finding(probe, &target, values, measured, problem)
}

// ---------------------------------------------------------------------------------------
// measure/mipmap-bits

const MIPMAP_DESC: &str = "Measures mipmapPrecisionBits. An R8G8B8A8_UNORM texture with a \
black 2x2 level 0 and a white 1x1 level 1 is sampled at its centre with LINEAR min, mag \
and mipmap filters and an explicit level of detail lod = (i + 0.5)/4096, i = 0..4095 \
(textureLod, one per pixel of a 64x64 RGBA32F target), so the output follows the weight \
of level 1. The weight is quantised to 2^-n, so the output changes every 2^(12-n) steps: \
n = 12 - log2(the greatest common divisor of the distances between changes). (Counting \
distinct outputs would undercount: an 8-bit lerp from 0 to 255 maps weights 128 and 129 \
to the same value.) The reference models implicit-LOD sampling only, so its sweep sets \
the derivatives that give the same lods through lavapipe's LOD computation (piecewise \
linear log2). Answer (lavapipe's 8-bit path, the reference: level weight \
trunc(fraction x 256)): 8.";

fn mip_sweep(target: Target<'_>) -> Result<Vec<f32>> {
    match target {
        Target::Reference => {
            use reference::{Filter, Sampler as RefSampler, Texture2D, Wrap};
            let mut tex = Texture2D::from_rgba8(2, 2, &[[0, 0, 0, 255]; 4])?;
            tex.set_levels_rgba8(&[
                (2, 2, vec![[0, 0, 0, 255]; 4]),
                (1, 1, vec![[255, 255, 255, 255]]),
            ])?;
            let s = RefSampler {
                mag: Filter::Linear,
                min: Filter::Linear,
                mipmap: Filter::Linear,
                wrap_u: Wrap::ClampToEdge,
                wrap_v: Wrap::ClampToEdge,
            };
            // lavapipe's lod = fast_log2(rho^2) / 2, linear within each octave of rho^2:
            // rho^2 = 1 + 2 lod below lod 0.5, 4 lod above; rho^2 = (2 d)^2 here.
            Ok((0..TX_STEPS)
                .map(|i| {
                    let lod = (f64::from(i) + 0.5) / f64::from(TX_STEPS);
                    let rho2 = if lod < 0.5 {
                        1.0 + 2.0 * lod
                    } else {
                        4.0 * lod
                    };
                    let d = (rho2.sqrt() / 2.0) as f32;
                    tex.sample_implicit_lavapipe([0.5, 0.5], [d, 0.0], [0.0, d], &s, false, true)[0]
                })
                .collect())
        }
        Target::Vulkan { ctx, .. } => {
            let format = vk::Format::R8G8B8A8_UNORM;
            if !filters_linearly(ctx, format) {
                bail!("{format:?} cannot be filtered LINEAR here");
            }
            let levels = vec![[0u8, 0, 0, 255].repeat(4), vec![255u8; 4]];
            let tex = upload_texture(ctx, format, (2, 2), &levels)?;
            let sampler = Sampler::with_info(
                ctx,
                "measure mipmap sampler",
                &vk::SamplerCreateInfo::default()
                    .min_filter(vk::Filter::LINEAR)
                    .mag_filter(vk::Filter::LINEAR)
                    .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
                    .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                    .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                    .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
                    .max_lod(vk::LOD_CLAMP_NONE),
            )?;
            let lods: Vec<[f32; 4]> = (0..TX_STEPS)
                .map(|i| [(i as f32 + 0.5) / TX_STEPS as f32, 0.0, 0.0, 0.0])
                .collect();
            let lbuf = Buffer::with_data(
                ctx,
                "measure mipmap lods",
                bytemuck::cast_slice(&lods),
                vk::BufferUsageFlags::STORAGE_BUFFER,
            )?;
            let push: Vec<u8> = [TX_W, 0, 0, 0]
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            let out = render_probe(
                ctx,
                crate::shaders::REPORT_MEASURE_LOD_FRAG,
                &[Binding::Storage(&lbuf), Binding::sampled(&tex, &sampler)],
                &push,
            )?;
            Ok(out.iter().map(|t| t[0]).collect())
        }
    }
}

fn mipmap_bits(target: Target<'_>) -> Finding {
    let probe = info("measure/mipmap-bits", GROUP_TEXTURE, MIPMAP_DESC);
    let sweep = match mip_sweep(target) {
        Ok(v) => v,
        Err(e) => return Finding::skipped(probe, &target, format!("{e:#}")),
    };
    let bits = sweep_bits(&sweep);
    let mut values = vec![
        kv("distinct outputs", distinct(&sweep).to_string()),
        kv("output changes", changes(&sweep).len().to_string()),
    ];
    let mut measured = Vec::new();
    let text = match &bits {
        Ok(n) => bits_text(*n, TX_SWEEP_BITS),
        Err(why) => format!("not measurable ({why})"),
    };
    values.push(kv("mipmap bits", text.clone()));
    if bits.is_ok() {
        measured.push(kv("mipmapPrecisionBits", text));
    }
    let want = match target {
        Target::Reference => Ok(8),
        Target::Vulkan { .. } => mip_sweep(Target::Reference)
            .map_err(|e| format!("{e:#}"))
            .and_then(|v| sweep_bits(&v)),
    };
    let problem = match (&bits, &want) {
        (Ok(a), Ok(b)) if a == b => None,
        (Ok(a), Ok(b)) => Some(format!(
            "The level weight is quantised to {} bits here; the reference (llvmpipe's \
             8-bit path: weight trunc(fraction x 256), lp_bld_sample_aos.c) measures {}.",
            bits_text(*a, TX_SWEEP_BITS),
            bits_text(*b, TX_SWEEP_BITS)
        )),
        (Err(why), _) => Some(format!("The lod sweep has no regular steps: {why}.")),
        (_, Err(why)) => Some(format!("The reference's sweep failed: {why}.")),
    };
    finding(probe, &target, values, measured, problem)
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::ContextDesc;

    fn measured<'a>(f: &'a [Finding], id: &str, key: &str) -> &'a str {
        let finding = f
            .iter()
            .find(|f| f.probe.id == id)
            .unwrap_or_else(|| panic!("no finding {id}"));
        finding
            .measured
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
            .unwrap_or_else(|| panic!("{id}: no {key} in {:?}", finding.result))
    }

    #[test]
    fn reference_measures_lavapipe_rules() {
        let dir = std::env::temp_dir();
        let f = run(Target::Reference, &dir);
        assert_eq!(f.len(), 5);
        for x in &f {
            assert_eq!(
                x.result.verdict,
                Verdict::Identical,
                "{}: {:?}",
                x.probe.id,
                x.result
            );
            assert_eq!(x.result.device, "reference");
        }
        assert_eq!(
            measured(&f, "measure/subpixel-bits", "subPixelPrecisionBits"),
            "8"
        );
        assert_eq!(
            measured(&f, "measure/sample-positions-4x", "standardSampleLocations"),
            "true"
        );
        assert_eq!(
            measured(
                &f,
                "measure/sample-positions-4x",
                "samplePositions4x (1/16 px)"
            ),
            "(6,2) (14,6) (2,10) (10,14)"
        );
        let d = "measure/depth-bias-r";
        assert_eq!(measured(&f, d, "depthBiasR(D16_UNORM)"), "2/(2^16-1)");
        assert_eq!(
            measured(&f, d, "depthBiasR(X8_D24_UNORM_PACK32)"),
            "2/(2^24-1)"
        );
        assert_eq!(measured(&f, d, "depthBiasR(D32_SFLOAT, z=0.5)"), "2^-24");
        assert_eq!(
            measured(&f, "measure/subtexel-bits", "subTexelPrecisionBits"),
            "8"
        );
        assert_eq!(
            measured(&f, "measure/mipmap-bits", "mipmapPrecisionBits"),
            "8"
        );
    }

    /// Analytic: at 4 sub-pixel bits an edge at (k + 0.5)/64 px snaps to round((k +
    /// 0.5)/4)/16, and covers a sample at p/16 (a tie is outside: it is a right or bottom
    /// edge) once that exceeds p, first for k = 4p + 2: the standard positions measure
    /// 0.5/16 px later. At 5 bits the first is k = 4p + 1.
    #[test]
    fn standard_positions_snapped_coarser_measure_later() {
        let at = |bits| {
            let rules = RasterRules {
                subpixel_bits: bits,
                ..RasterRules::LAVAPIPE
            };
            sample_positions_64(|c, t| Ok(RefDrawer::with_rules(c, rules)?.draw(t)?)).unwrap()
        };
        let later = |d: u32| STANDARD_4X.map(|(x, y)| (4 * x + d, 4 * y + d));
        assert_eq!(at(4), later(2));
        assert_eq!(at(5), later(1));
        assert_eq!(at(8), later(0));
        // SwiftShader's measured positions are explained by 4 bits, not by 5.
        let standard = later(0);
        let check = |bits| {
            let rules = RasterRules {
                subpixel_bits: bits,
                ..RasterRules::LAVAPIPE
            };
            sample_positions_model(&later(2), &standard, rules)
                .unwrap()
                .0
        };
        assert_eq!((check(4).before, check(4).residual), (4, 0));
        assert_eq!((check(5).before, check(5).residual), (4, 4));
        assert_eq!(check(4).unit, "sample positions");
    }

    #[test]
    fn spacing_and_bits() {
        assert_eq!(spacing(&[2, 6, 18, 30]), Some(4));
        assert_eq!(spacing(&[5]), None);
        assert_eq!(bits_from_spacing(4, 10), Ok(8));
        assert_eq!(bits_from_spacing(1, 10), Ok(10));
        assert!(bits_from_spacing(3, 10).is_err());
        assert_eq!(bits_text(10, 10), ">= 10");
    }

    /// On lavapipe (skipped when no lavapipe context can be made): 8 sub-pixel bits, the
    /// standard positions, and every measurement equal to the reference's, with the
    /// validation layer silent.
    #[test]
    fn lavapipe_measures_like_the_reference() {
        let ctx = match engine::Context::new(&ContextDesc::for_lavapipe_tests("measure")) {
            Ok(ctx) if ctx.info().is_lavapipe() => ctx,
            Ok(_) => return eprintln!("skipped: the device is not lavapipe"),
            Err(e) => return eprintln!("skipped: no lavapipe context ({e})"),
        };
        let counter = ctx.validation();
        let dir = std::env::temp_dir();
        let start = std::time::Instant::now();
        let f = run(
            Target::Vulkan {
                ctx: &ctx,
                id: "llvmpipe",
            },
            &dir,
        );
        eprintln!("lavapipe measurements took {:?}", start.elapsed());
        for x in &f {
            eprintln!("{}: {:?} {:?}", x.probe.id, x.result.values, x.measured);
            assert_eq!(
                x.result.verdict,
                Verdict::Identical,
                "{}: {:?}",
                x.probe.id,
                x.result
            );
        }
        assert_eq!(
            measured(&f, "measure/subpixel-bits", "subPixelPrecisionBits"),
            "8"
        );
        assert_eq!(
            measured(&f, "measure/sample-positions-4x", "standardSampleLocations"),
            "true"
        );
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
