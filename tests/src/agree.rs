//! Runs one case through lavapipe and the reference and compares them: the shared core of
//! the `agreement` binary, the agreement tests and the benchmark.

use crate::cases::Case;
use crate::compare::{ColorStats, CoverageStats, DepthStats, ShapeMismatch};
use crate::lavapipe::Drawer;
use crate::refdraw::RefDrawer;
use crate::scene::{
    BlendMode, ColorMode, DrawConfig, Frame, Msaa, Triangle, COUNT_STEP, MAX_COUNT_BATCH,
};
use anyhow::Context as _;
use engine::Context;
use std::fmt::Write as _;

/// Environment variable that pins llvmpipe's CPU feature set.
pub const CPU_CAPS_ENV: &str = "GALLIUM_OVERRIDE_CPU_CAPS";
/// Environment variable that pins llvmpipe's SIMD width in bits.
pub const VECTOR_WIDTH_ENV: &str = "LP_NATIVE_VECTOR_WIDTH";
/// The pinned CPU feature set: `avx` keeps AVX2 and FMA and turns AVX-512 off (Mesa 22.3
/// `u_cpu_detect.c`). FMA stays on because the reference evaluates attribute planes with
/// fused multiply-adds (`f32::mul_add`), as llvmpipe does on FMA hosts.
pub const PINNED_CPU_CAPS: &str = "avx";
/// The pinned SIMD width for [`PINNED_CPU_CAPS`].
pub const PINNED_VECTOR_WIDTH: &str = "256";

/// Sets [`CPU_CAPS_ENV`] and [`VECTOR_WIDTH_ENV`] to the pinned values unless the user
/// already set them, and returns the setting in effect as `NAME=value NAME=value`.
///
/// Must run before the first Vulkan context of the process: llvmpipe reads them once.
/// Call it from `main` (or the start of each test) before other threads exist.
pub fn pin_lavapipe_cpu() -> String {
    for (name, value) in [
        (CPU_CAPS_ENV, PINNED_CPU_CAPS),
        (VECTOR_WIDTH_ENV, PINNED_VECTOR_WIDTH),
    ] {
        if std::env::var_os(name).is_none() {
            std::env::set_var(name, value);
        }
    }
    lavapipe_cpu_setting()
}

/// The current values of [`CPU_CAPS_ENV`] and [`VECTOR_WIDTH_ENV`], `unset` when absent.
pub fn lavapipe_cpu_setting() -> String {
    let get = |n: &str| std::env::var(n).unwrap_or_else(|_| "unset".into());
    format!(
        "{CPU_CAPS_ENV}={} {VECTOR_WIDTH_ENV}={}",
        get(CPU_CAPS_ENV),
        get(VECTOR_WIDTH_ENV)
    )
}

/// Environment variable that selects the [`Tolerance`] of the agreement tests.
pub const TOLERANCE_ENV: &str = "AGREEMENT_TOLERANCE";

/// How closely lavapipe and the reference must agree.
///
/// With lavapipe pinned ([`pin_lavapipe_cpu`]) on an x86-64 host with FMA, the reference
/// reproduces it operation for operation, so the default is [`Tolerance::Exact`]. On a
/// host where the pin cannot hold (no AVX2/FMA, so llvmpipe rounds its interpolation
/// differently), select [`Tolerance::Unpinned`] explicitly with
/// `AGREEMENT_TOLERANCE=unpinned`; it is never chosen by default.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tolerance {
    /// Coverage equal, colour equal, depth equal to the bit.
    Exact,
    /// Coverage equal and flat colour equal; interpolated colour within 1/255 and depth
    /// within 4 ULPs, for hosts where llvmpipe fuses multiply-adds differently.
    Unpinned,
}

impl Tolerance {
    /// The tolerance named by [`TOLERANCE_ENV`] (`exact`, the default, or `unpinned`).
    pub fn from_env() -> Result<Self, String> {
        match std::env::var(TOLERANCE_ENV).as_deref() {
            Err(_) | Ok("") | Ok("exact") => Ok(Tolerance::Exact),
            Ok("unpinned") => Ok(Tolerance::Unpinned),
            Ok(other) => Err(format!(
                "{TOLERANCE_ENV}={other:?}: expected \"exact\" or \"unpinned\""
            )),
        }
    }

    /// Largest accepted interpolated-colour difference, in unorm8 steps.
    pub fn color_steps(self) -> u8 {
        match self {
            Tolerance::Exact => 0,
            Tolerance::Unpinned => 1,
        }
    }

    /// Largest accepted depth difference, in ULPs.
    pub fn depth_ulps(self) -> u64 {
        match self {
            Tolerance::Exact => 0,
            Tolerance::Unpinned => 4,
        }
    }
}

/// Which comparisons to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Passes {
    /// Coverage counting (additive, batches of at most 255 triangles).
    pub coverage: bool,
    /// Flat colour, no depth, blending off: colour must be exact.
    pub flat: bool,
    /// Interpolated colour, no depth, blending off.
    pub smooth: bool,
    /// Depth only, LESS with writes.
    pub depth: bool,
}

impl Passes {
    /// Every pass.
    pub const ALL: Passes = Passes {
        coverage: true,
        flat: true,
        smooth: true,
        depth: true,
    };
}

/// The figures of one or more runs at one target size.
#[derive(Debug, Clone)]
pub struct Report {
    /// Triangles drawn (per pass).
    pub triangles: usize,
    /// Coverage agreement.
    pub coverage: CoverageStats,
    /// Flat colour per sample.
    pub flat: ColorStats,
    /// Flat colour, resolved.
    pub flat_resolved: ColorStats,
    /// Interpolated colour per sample.
    pub smooth: ColorStats,
    /// Interpolated colour, resolved.
    pub smooth_resolved: ColorStats,
    /// Depth per sample.
    pub depth: DepthStats,
    /// The last smooth-colour frames (reference, lavapipe), for a difference image.
    pub last_smooth: Option<(Frame, Frame)>,
}

impl Report {
    /// Empty figures for a `width` x `height` target.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            triangles: 0,
            coverage: CoverageStats::new(width, height),
            flat: ColorStats::default(),
            flat_resolved: ColorStats::default(),
            smooth: ColorStats::default(),
            smooth_resolved: ColorStats::default(),
            depth: DepthStats::default(),
            last_smooth: None,
        }
    }

    /// Adds the figures of `other` (same target size) to these.
    pub fn merge(&mut self, other: &Report) -> Result<(), ShapeMismatch> {
        self.coverage.merge(&other.coverage)?;
        self.triangles += other.triangles;
        self.flat.merge(&other.flat);
        self.flat_resolved.merge(&other.flat_resolved);
        self.smooth.merge(&other.smooth);
        self.smooth_resolved.merge(&other.smooth_resolved);
        self.depth.merge(&other.depth);
        Ok(())
    }

    /// Every comparison of these figures against `tolerance`: coverage equal, flat colour
    /// exact, interpolated colour and depth within the tolerance, nothing empty. Returns
    /// one line per failed comparison (empty when everything agrees).
    pub fn check(&self, tolerance: Tolerance) -> Vec<String> {
        let steps = tolerance.color_steps();
        [
            self.coverage.check(),
            self.flat.check("flat colour (samples)", 0),
            self.flat_resolved.check("flat colour (resolved)", 0),
            self.smooth.check("interpolated colour (samples)", steps),
            self.smooth_resolved
                .check("interpolated colour (resolved)", steps),
            self.depth.check(tolerance.depth_ulps()),
        ]
        .into_iter()
        .filter_map(|r| r.err().map(|e| e.to_string()))
        .collect()
    }

    /// The figures as text, ending with the `mismatched: M of P pixels` line.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let c = &self.coverage;
        let _ = writeln!(s, "triangles: {}", self.triangles);
        let _ = writeln!(
            s,
            "coverage: {} draws, {} of {} samples differ; {} of {} pixels covered",
            c.draws,
            c.differing_samples,
            c.samples,
            c.covered_pixels(),
            c.pixels()
        );
        for m in &c.first {
            let _ = writeln!(
                s,
                "  differs: draw {} pixel ({}, {}) sample {}: reference count {}, lavapipe {}",
                m.draw, m.x, m.y, m.sample, m.expected, m.got
            );
        }
        let _ = writeln!(s, "flat colour (samples): {}", self.flat);
        let _ = writeln!(s, "flat colour (resolved): {}", self.flat_resolved);
        let _ = writeln!(s, "interpolated colour (samples): {}", self.smooth);
        let _ = writeln!(
            s,
            "interpolated colour (resolved): {}",
            self.smooth_resolved
        );
        let _ = writeln!(s, "depth: {}", self.depth);
        let _ = write!(
            s,
            "mismatched: {} of {} pixels",
            c.mismatched_pixels(),
            c.pixels()
        );
        s
    }
}

/// Drawers for both rasterisers, cached by configuration so that many cases at one size
/// reuse pipelines and attachments.
pub struct Harness<'a> {
    ctx: &'a Context,
    drawers: Vec<(DrawConfig, Drawer<'a>, RefDrawer)>,
}

impl<'a> Harness<'a> {
    /// A harness drawing with `ctx`.
    pub fn new(ctx: &'a Context) -> Self {
        Self {
            ctx,
            drawers: Vec::new(),
        }
    }

    /// Draws `triangles` with `config` on both sides: (reference, lavapipe).
    pub fn draw_both(
        &mut self,
        config: DrawConfig,
        triangles: &[Triangle],
    ) -> anyhow::Result<(Frame, Frame)> {
        let i = match self.drawers.iter().position(|(c, _, _)| *c == config) {
            Some(i) => i,
            None => {
                // Keep the cache small: attachments of other sizes are not reused.
                if self.drawers.len() >= 16 {
                    self.drawers.remove(0);
                }
                let vk = Drawer::new(self.ctx, config).context("creating the lavapipe drawer")?;
                let rf = RefDrawer::new(config)
                    .map_err(|e| anyhow::anyhow!("creating the reference target: {e}"))?;
                self.drawers.push((config, vk, rf));
                self.drawers.len() - 1
            }
        };
        let (_, vk, rf) = &mut self.drawers[i];
        let expected = rf
            .draw(triangles)
            .map_err(|e| anyhow::anyhow!("reference draw: {e}"))?;
        let got = vk.draw(triangles).context("lavapipe draw")?;
        Ok((expected, got))
    }

    /// Runs `passes` for `case` on a `width` x `height` target and adds to `report`.
    pub fn run(
        &mut self,
        case: &Case,
        width: u32,
        height: u32,
        msaa: Msaa,
        passes: Passes,
        report: &mut Report,
    ) -> anyhow::Result<()> {
        let base = DrawConfig {
            viewport: case.viewport,
            scissor: case.scissor,
            ..DrawConfig::new(width, height, msaa)
        };
        report.triangles += case.triangles.len();
        if passes.coverage {
            let config = DrawConfig {
                blend: BlendMode::Additive,
                ..base
            };
            let counting: Vec<Triangle> = case
                .triangles
                .iter()
                .map(|t| t.with_color(COUNT_STEP))
                .collect();
            for batch in counting.chunks(MAX_COUNT_BATCH) {
                let (e, g) = self.draw_both(config, batch)?;
                report.coverage.add(&e, &g)?;
            }
        }
        if passes.flat {
            let (e, g) = self.draw_both(base, &case.triangles)?;
            report.flat.add_samples(&e, &g)?;
            report.flat_resolved.add_resolved(&e, &g)?;
        }
        if passes.smooth {
            let (e, g) = self.draw_both(
                DrawConfig {
                    color: ColorMode::Smooth,
                    ..base
                },
                &case.triangles,
            )?;
            report.smooth.add_samples(&e, &g)?;
            report.smooth_resolved.add_resolved(&e, &g)?;
            report.last_smooth = Some((e, g));
        }
        if passes.depth {
            let (e, g) = self.draw_both(
                DrawConfig {
                    color: ColorMode::DepthOnly,
                    depth: true,
                    ..base
                },
                &case.triangles,
            )?;
            report.depth.add_frames(&e, &g)?;
        }
        Ok(())
    }
}

/// One triangle found responsible for a coverage mismatch.
#[derive(Debug, Clone, PartialEq)]
pub struct Culprit {
    /// Index of the triangle in the case.
    pub triangle: usize,
    /// Its clip-space vertices.
    pub positions: [[f32; 4]; 3],
    /// Pixel and sample where the two disagree.
    pub pixel: (u32, u32),
    /// Sample index.
    pub sample: u32,
    /// Sample position in pixels (window coordinates).
    pub sample_position: (f32, f32),
    /// Whether the reference covers the sample.
    pub reference: bool,
    /// Whether lavapipe covers the sample.
    pub lavapipe: bool,
}

impl std::fmt::Display for Culprit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = &self.positions;
        write!(
            f,
            "triangle {} clip [{:?}, {:?}, {:?}] (bits [{}]), pixel ({}, {}) sample {} at ({}, {}): reference {}, lavapipe {}",
            self.triangle,
            p[0],
            p[1],
            p[2],
            p.iter().flatten().map(|v| format!("{:#010x}", v.to_bits())).collect::<Vec<_>>().join(" "),
            self.pixel.0,
            self.pixel.1,
            self.sample,
            self.sample_position.0,
            self.sample_position.1,
            if self.reference { "covers" } else { "misses" },
            if self.lavapipe { "covers" } else { "misses" },
        )
    }
}

/// The 4x sample positions within a pixel.
const SAMPLE_OFFSETS_4X: [(f32, f32); 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.125, 0.625),
    (0.625, 0.875),
];

/// Finds the triangles behind the first `limit` coverage mismatches of `report` by
/// drawing each triangle of the mismatching batch on its own.
pub fn explain(
    harness: &mut Harness,
    case: &Case,
    width: u32,
    height: u32,
    msaa: Msaa,
    report: &Report,
    limit: usize,
) -> anyhow::Result<Vec<Culprit>> {
    let config = DrawConfig {
        viewport: case.viewport,
        scissor: case.scissor,
        blend: BlendMode::Additive,
        ..DrawConfig::new(width, height, msaa)
    };
    let mut out = Vec::new();
    for m in report.coverage.first.iter().take(limit) {
        let start = m.draw * MAX_COUNT_BATCH;
        let end = (start + MAX_COUNT_BATCH).min(case.triangles.len());
        for t in start..end {
            let tri = case.triangles[t].with_color(COUNT_STEP);
            let (e, g) = harness.draw_both(config, &[tri])?;
            let i = e.index(m.x, m.y, m.sample);
            let (re, la) = (e.color[i][0] > 0, g.color[i][0] > 0);
            if re != la {
                let (ox, oy) = if msaa == Msaa::X4 {
                    SAMPLE_OFFSETS_4X[m.sample as usize & 3]
                } else {
                    (0.5, 0.5)
                };
                out.push(Culprit {
                    triangle: t,
                    positions: case.triangles[t].positions,
                    pixel: (m.x, m.y),
                    sample: m.sample,
                    sample_position: (m.x as f32 + ox, m.y as f32 + oy),
                    reference: re,
                    lavapipe: la,
                });
            }
        }
    }
    out.dedup_by(|a, b| a.triangle == b.triangle);
    Ok(out)
}
