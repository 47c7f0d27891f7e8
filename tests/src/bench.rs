//! Timing of the same triangles on lavapipe and on the reference: the `--bench` mode of
//! the `agreement` binary (the criterion benchmark in `benches/raster.rs` measures the
//! same two calls).
//!
//! lavapipe time = record + submit + wait of the draw (clears included, no readback);
//! reference time = the `reference::draw` call (the target is cleared before timing).

use crate::cases;
use crate::lavapipe::Drawer;
use crate::refdraw::RefDrawer;
use crate::scene::{ColorMode, DrawConfig, Msaa, Triangle};
use anyhow::{anyhow, Context as _};
use engine::Context;
use std::fmt::Write as _;
use std::time::Duration;

/// One measured configuration.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    /// Samples per pixel.
    pub msaa: Msaa,
    /// Colour mode (depth is on in every row).
    pub mode: ColorMode,
    /// Triangles drawn.
    pub triangles: usize,
    /// Median lavapipe time.
    pub lavapipe: Duration,
    /// Median reference time.
    pub reference: Duration,
}

impl Row {
    /// reference / lavapipe.
    pub fn ratio(&self) -> f64 {
        self.reference.as_secs_f64() / self.lavapipe.as_secs_f64().max(1e-12)
    }
}

/// The configurations benchmarked: 1x and 4x, each depth-only, flat and interpolated
/// colour, all with depth test and writes.
pub fn configs(width: u32, height: u32) -> Vec<DrawConfig> {
    let mut out = Vec::new();
    for msaa in [Msaa::X1, Msaa::X4] {
        for color in [ColorMode::DepthOnly, ColorMode::Flat, ColorMode::Smooth] {
            out.push(DrawConfig {
                depth: true,
                color,
                ..DrawConfig::new(width, height, msaa)
            });
        }
    }
    out
}

/// The benchmark's triangles: a random soup (seed 1).
pub fn triangles(width: u32, height: u32, count: usize) -> Vec<Triangle> {
    cases::generate("soup", 1, count, width, height)
        .map(|c| c.triangles)
        .unwrap_or_default()
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

/// Measures every configuration of [`configs`] (median of `runs` after a warm-up).
pub fn measure(
    ctx: &Context,
    config: DrawConfig,
    tris: &[Triangle],
    runs: usize,
) -> anyhow::Result<Row> {
    let mut vk = Drawer::new(ctx, config).context("creating the lavapipe drawer")?;
    vk.set_triangles(tris).context("uploading triangles")?;
    let mut rf = RefDrawer::new(config).map_err(|e| anyhow!("reference target: {e}"))?;
    rf.set_triangles(tris);
    // Warm-up: llvmpipe compiles shader variants at the first draw.
    for _ in 0..2 {
        vk.render()?;
        rf.render().map_err(|e| anyhow!("reference draw: {e}"))?;
    }
    let mut lt = Vec::with_capacity(runs);
    let mut rt = Vec::with_capacity(runs);
    for _ in 0..runs.max(1) {
        lt.push(vk.render()?);
        rt.push(rf.render().map_err(|e| anyhow!("reference draw: {e}"))?);
    }
    Ok(Row {
        msaa: config.msaa,
        mode: config.color,
        triangles: tris.len(),
        lavapipe: median(lt),
        reference: median(rt),
    })
}

/// Runs the whole benchmark at `width` x `height` with `count` triangles.
pub fn run(ctx: &Context, width: u32, height: u32, count: usize) -> anyhow::Result<Vec<Row>> {
    let tris = triangles(width, height, count);
    configs(width, height)
        .into_iter()
        .map(|c| measure(ctx, c, &tris, 15))
        .collect()
}

/// The rows as a table with the reference/lavapipe ratio.
pub fn table(rows: &[Row]) -> String {
    let mut s = String::from(
        "msaa  mode          triangles   lavapipe ms  reference ms  reference/lavapipe\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:>3}x  {:<12}  {:>9}  {:>12.3}  {:>12.3}  {:>18.3}",
            r.msaa.count(),
            format!("{:?}", r.mode),
            r.triangles,
            r.lavapipe.as_secs_f64() * 1e3,
            r.reference.as_secs_f64() * 1e3,
            r.ratio()
        );
    }
    s.pop();
    s
}
