//! The frame driver the scene samples share, so each sample's file holds its technique
//! and nothing else: a sample implements [`VkFrame`] (its passes on the render graph) and
//! [`SoftFrame`] (the same frame on the reference rasteriser), and [`run`] gives it the
//! command-line contract: headless PNG by default, `--frames`, `--bench`, `--timings`,
//! `--dot`, `--window`, `--backend`, `--validation`.

use crate::frames::{stats, FrameArgs, FrameLoop};
use crate::window::{OrbitCamera, WindowArgs, WindowScene};
use crate::CommonArgs;
use anyhow::Result;
use clap::Args;
use engine::executor::Graph;
use engine::graph::{AccessType, ImageHandle, ResourceState};
use engine::renderer::Renderer;
use engine::resources::{Image, ImageDesc};
use engine::{readback, vk, Context};
use std::cell::Cell;
use std::process::ExitCode;
use std::time::Instant;
use techniques::phong::COLOR_FORMAT;

/// Options of every sample that draws geometry.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// Samples per pixel of the main pass: 1, or 4 (transient 4x colour and depth,
    /// resolved by the graph).
    #[arg(long, default_value_t = 4, value_parser = parse_msaa)]
    pub msaa: u32,
    /// Write the alpha channel as rendered (it holds the covered share of each pixel,
    /// which the agreement test compares) instead of opaque.
    #[arg(long, hide = true)]
    pub coverage_alpha: bool,
}

/// Parses `--msaa`: 1 or 4, the sample counts the samples support (lavapipe's).
pub fn parse_msaa(s: &str) -> Result<u32, String> {
    match s {
        "1" => Ok(1),
        "4" => Ok(4),
        _ => Err(format!(
            "'{s}' is not a sample count the samples support (1 or 4)"
        )),
    }
}

/// Which frame is drawn: its index and, in a window, the user's orbit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTime {
    /// Frame number from 0.
    pub index: u64,
    /// The window's orbit camera (headless: `None`, the sample's own view).
    pub orbit: Option<OrbitCamera>,
}

/// A sample's frame on Vulkan.
pub trait VkFrame {
    /// Declares the frame's passes, drawing the final image into the single-sample
    /// `target` (`extent` pixels); returns the target's newest version.
    fn declare<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        time: FrameTime,
    ) -> Result<ImageHandle>;
}

/// CPU milliseconds per named pass of one software frame.
#[derive(Debug, Default, Clone)]
pub struct PassTimes(pub Vec<(String, f64)>);

impl PassTimes {
    /// Runs `f` as pass `name`, timing it.
    pub fn time<T>(&mut self, name: &str, f: impl FnOnce() -> Result<T>) -> Result<T> {
        let t0 = Instant::now();
        let r = f();
        self.0
            .push((name.to_owned(), t0.elapsed().as_secs_f64() * 1e3));
        r
    }
}

/// A sample's frame on the software reference rasteriser.
pub trait SoftFrame {
    /// Renders the frame at `width` x `height` and returns its RGBA8 pixels (the same
    /// bytes the Vulkan frame's target holds).
    fn render(
        &self,
        width: u32,
        height: u32,
        time: FrameTime,
        passes: &mut PassTimes,
    ) -> Result<Vec<u8>>;
}

/// Runs a scene sample per the command-line contract.
pub fn run<V: VkFrame, S: SoftFrame>(
    name: &str,
    common: &CommonArgs,
    frames: &FrameArgs,
    window: &WindowArgs,
    scene: &SceneArgs,
    make_vk: impl Fn(&Context, vk::Format) -> Result<V>,
    make_soft: impl FnOnce() -> Result<S>,
) -> ExitCode {
    run_labelled(name, common, frames, window, scene, &[], make_vk, make_soft)
}

/// [`run`] for a figure of side-by-side panels: the PNG gets `labels[i]` at the top left
/// of the i-th of `labels.len()` equal-width panels ([`draw_labels`]), on both backends
/// alike, so the two still agree pixel for pixel. The window shows no labels.
#[allow(clippy::too_many_arguments)]
pub fn run_labelled<V: VkFrame, S: SoftFrame>(
    name: &str,
    common: &CommonArgs,
    frames: &FrameArgs,
    window: &WindowArgs,
    scene: &SceneArgs,
    labels: &[String],
    make_vk: impl Fn(&Context, vk::Format) -> Result<V>,
    make_soft: impl FnOnce() -> Result<S>,
) -> ExitCode {
    if window.window {
        return crate::window::run_window(name, common, window, frames, |ctx, format| {
            Ok(Windowed {
                frame: make_vk(ctx, format)?,
                counter: Cell::new(0),
            })
        });
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let soft_device = format!("software reference rasteriser (lavapipe rules, {threads} threads)");
    crate::run_with_fallback(
        name,
        common,
        &soft_device,
        |ctx| {
            render_vk(
                ctx,
                name,
                common,
                frames,
                (scene, labels),
                &make_vk(ctx, COLOR_FORMAT)?,
            )
        },
        || render_soft(name, common, frames, (scene, labels), &make_soft()?),
    )
}

struct Windowed<V> {
    frame: V,
    counter: Cell<u64>,
}

impl<V: VkFrame> WindowScene for Windowed<V> {
    fn frame<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        camera: Option<&OrbitCamera>,
    ) -> Result<()> {
        let index = self.counter.get();
        self.counter.set(index + 1);
        self.frame.declare(
            graph,
            target,
            extent,
            FrameTime {
                index,
                orbit: camera.copied(),
            },
        )?;
        Ok(())
    }
}

/// Scale 2 text from this picture height up, scale 1 below.
const LABEL_SCALE_2_FROM: u32 = 360;

/// Draws `labels[i]` at the top left of the i-th of `labels.len()` equal-width panels of
/// the RGBA picture `pixels` (`width` x `height`): white 8x8-font text (scale 2 from a
/// height of 360, else 1) on an opaque black box with a 2-pixel margin, 4 pixels in from
/// the panel's corner, cut at the panel's right edge.
pub fn draw_labels(pixels: &mut [u8], width: u32, height: u32, labels: &[String]) {
    use algorithms::image::{draw_text, text_width, RgbaImage, FONT_HEIGHT};
    if labels.is_empty() || pixels.len() != 4 * width as usize * height as usize {
        return;
    }
    let scale = if height >= LABEL_SCALE_2_FROM { 2 } else { 1 };
    let panel = width / labels.len() as u32;
    for (i, label) in labels.iter().enumerate() {
        let x0 = i as u32 * panel;
        let box_w = (text_width(label, scale) + 4).min(panel.saturating_sub(4));
        let box_h = FONT_HEIGHT * scale + 4;
        if box_w == 0 || box_h + 4 > height {
            continue;
        }
        let mut tag = RgbaImage::new(box_w, box_h, [0, 0, 0, 255]);
        draw_text(&mut tag, 2, 2, label, scale, [255, 255, 255, 255]);
        for y in 0..box_h {
            for x in 0..box_w {
                let (px, py) = (x0 + 4 + x, 4 + y);
                let d = 4 * (py as usize * width as usize + px as usize);
                let s = 4 * (y as usize * box_w as usize + x as usize);
                pixels[d..d + 4].copy_from_slice(&tag.data[s..s + 4]);
            }
        }
    }
}

/// Opaque unless `--coverage-alpha`.
fn finish_alpha(pixels: &mut [u8], scene: &SceneArgs) {
    if !scene.coverage_alpha {
        for p in pixels.chunks_exact_mut(4) {
            p[3] = 255;
        }
    }
}

fn render_vk<V: VkFrame>(
    ctx: &Context,
    name: &str,
    common: &CommonArgs,
    frames: &FrameArgs,
    (scene, labels): (&SceneArgs, &[String]),
    frame: &V,
) -> Result<()> {
    let (w, h) = (common.width, common.height);
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let target = Image::new(
        ctx,
        &format!("{name} target"),
        ImageDesc::new(COLOR_FORMAT, w, h),
        usage,
    )?;
    let host = readback::readback_buffer(ctx, &target)?;
    let extent = vk::Extent2D {
        width: w,
        height: h,
    };
    let mut renderer = Renderer::new(ctx, frames.renderer_desc())?;
    let mut run = FrameLoop::new(frames);
    while let Some(i) = run.next_frame(ctx) {
        let mut graph = Graph::new();
        let initial = if i == 0 {
            ResourceState::UNDEFINED
        } else {
            ResourceState::of(AccessType::ColorAttachmentWrite)
        };
        let t = graph.import_image("target", &target, initial);
        frame.declare(
            &mut graph,
            t,
            extent,
            FrameTime {
                index: i,
                orbit: None,
            },
        )?;
        run.render(ctx, &mut renderer, graph)?;
    }
    let report = run.finish(ctx, &mut renderer)?;
    crate::report_graph(common, &report)?;
    crate::read_back_after_frames(ctx, &target, &host)?;
    let mut pixels = host
        .mapped()
        .ok_or_else(|| anyhow::anyhow!("readback buffer not mapped"))?
        .to_vec();
    finish_alpha(&mut pixels, scene);
    draw_labels(&mut pixels, w, h, labels);
    crate::save_png(&common.out_path(name), w, h, &pixels)
}

fn render_soft<S: SoftFrame>(
    name: &str,
    common: &CommonArgs,
    frames: &FrameArgs,
    (scene, labels): (&SceneArgs, &[String]),
    frame: &S,
) -> Result<()> {
    if common.dot.is_some() {
        eprintln!("note: --dot needs the render graph, which the software backend does not use");
    }
    let (w, h) = (common.width, common.height);
    let warm_up = frames.bench.map_or(0, |n| (n / 10).clamp(1, 10));
    let total = frames.bench.map_or(frames.frames, |n| n + warm_up);
    let mut cpu = Vec::new();
    let mut per_pass: Vec<(String, Vec<f64>)> = Vec::new();
    let mut last = Vec::new();
    let mut passes = PassTimes::default();
    let start = Instant::now();
    let mut measured_from = start;
    for i in 0..total {
        if i == warm_up {
            measured_from = Instant::now();
        }
        passes.0.clear();
        let t0 = Instant::now();
        last = frame.render(
            w,
            h,
            FrameTime {
                index: i,
                orbit: None,
            },
            &mut passes,
        )?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        if i >= warm_up {
            cpu.push(ms);
            for (n, t) in &passes.0 {
                match per_pass.iter_mut().find(|p| &p.0 == n) {
                    Some(p) => p.1.push(*t),
                    None => per_pass.push((n.clone(), vec![*t])),
                }
            }
        }
    }
    // mean/median per pass (the `--timings` line of a single frame shows the one time).
    let table: Vec<String> = per_pass
        .iter()
        .map(|(n, v)| {
            let (mean, median, _) = stats(v);
            if v.len() > 1 {
                format!("{n} {mean:.3}/{median:.3}")
            } else {
                format!("{n} {mean:.3}")
            }
        })
        .collect();
    if let Some(n) = frames.bench {
        let (mean, median, p95) = stats(&cpu);
        println!("bench: {n} frames after {warm_up} warm-up, software backend");
        println!("cpu frame ms: mean {mean:.3} median {median:.3} p95 {p95:.3}");
        println!("cpu pass ms (mean/median): {}", table.join(", "));
        println!("gpu frame ms: n/a (software backend: the frame is the CPU's work)");
        let secs = measured_from.elapsed().as_secs_f64();
        println!("fps: {:.1}", if secs > 0.0 { n as f64 / secs } else { 0.0 });
    } else if common.timings {
        println!(
            "pass timings (software backend, CPU ms): {}",
            table.join(", ")
        );
    }
    finish_alpha(&mut last, scene);
    draw_labels(&mut last, w, h, labels);
    crate::save_png(&common.out_path(name), w, h, &last)
}
