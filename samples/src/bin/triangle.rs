//! `triangle`: a colour-interpolated triangle on a clear background, rendered headless
//! through the render graph with dynamic rendering and written to a PNG.
//! See samples/triangle/README.md.

#![forbid(unsafe_code)]

use anyhow::Result;
use app::frames::FrameArgs;
use app::window::{OrbitCamera, WindowArgs, WindowScene};
use app::CommonArgs;
use clap::Parser;
use engine::executor::Graph;
use engine::graph::{AccessType, ClearValue, ImageHandle, ResourceState};
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::renderer::Renderer;
use engine::resources::{Image, ImageDesc};
use engine::{readback, vk, Context};
use std::process::ExitCode;

/// Renders one colour-interpolated triangle.
#[derive(Parser, Debug)]
#[command(about = "Renders a colour-interpolated triangle headless and writes a PNG")]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    frames: FrameArgs,
    #[command(flatten)]
    window: WindowArgs,
    /// Samples per pixel: 1, or 4 (a transient 4x image resolved into the target).
    #[arg(long, default_value_t = 1, value_parser = app::scene_app::parse_msaa)]
    msaa: u32,
}

/// The triangle in a window: the same pass, its vertices seen through the orbit camera
/// (or as headless, with `--headless-view`).
struct Windowed {
    pipeline: Pipeline,
    format: vk::Format,
    msaa: u32,
}

impl WindowScene for Windowed {
    fn frame<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        camera: Option<&OrbitCamera>,
    ) -> anyhow::Result<()> {
        // Without a camera (`--headless-view`), the headless frame's clip-space vertices.
        let mut push = PUSH;
        if let Some(camera) = camera {
            let view_proj = camera.view_proj(extent.width as f32 / extent.height.max(1) as f32);
            for p in &mut push.positions {
                *p = (view_proj * engine::glam::Vec4::from(*p)).to_array();
            }
        }
        add_triangle_pass(
            graph,
            target,
            &self.pipeline,
            push,
            self.format,
            extent,
            self.msaa,
        )?;
        Ok(())
    }
}

/// The triangle's pipeline for colour `format` at `msaa` samples per pixel.
fn pipeline(ctx: &Context, format: vk::Format, msaa: u32) -> Result<Pipeline> {
    let vs = samples::shaders::TRIANGLE_VERT.words();
    let fs = samples::shaders::TRIANGLE_FRAG.words();
    let mut desc = GraphicsPipelineDesc::new("triangle", &vs, Some(&fs), format);
    desc.samples = vk::SampleCountFlags::from_raw(msaa);
    desc.push_constants = vec![vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::VERTEX)
        .size(std::mem::size_of::<Push>() as u32)];
    Ok(Pipeline::graphics(ctx, &desc)?)
}

/// The clear colour (linear), a dark blue-grey.
const CLEAR: [f32; 4] = [0.02, 0.02, 0.04, 1.0];

/// Push constants: three clip-space positions and three linear colours (std430 vec4s).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    positions: [[f32; 4]; 3],
    colors: [[f32; 4]; 3],
}

const PUSH: Push = Push {
    positions: [
        [0.0, -0.8, 0.0, 1.0],
        [0.8, 0.8, 0.0, 1.0],
        [-0.8, 0.8, 0.0, 1.0],
    ],
    colors: [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
};

/// The triangle pass, headless and windowed alike: clear `target` (`format`, `extent`),
/// draw the triangle with `push` (its clip-space vertices and colours). At `msaa` 4 it
/// draws into a transient 4x image that the graph resolves into `target` at the end of
/// the pass. Returns the target's new version.
fn add_triangle_pass<'a>(
    graph: &mut Graph<'a>,
    target: ImageHandle,
    pipeline: &'a Pipeline,
    push: Push,
    format: vk::Format,
    extent: vk::Extent2D,
    msaa: u32,
) -> Result<ImageHandle> {
    let msaa_image = (msaa > 1).then(|| {
        let desc = engine::graph::ImageDesc {
            samples: vk::SampleCountFlags::from_raw(msaa),
            ..engine::graph::ImageDesc::new(format, extent.width, extent.height)
        };
        graph.create_image("triangle msaa", desc)
    });
    let mut pass = graph.add_pass("triangle");
    let color = match msaa_image {
        None => pass.color_attachment(target, Some(ClearValue::Color(CLEAR)))?,
        Some(m) => {
            let m = pass.color_attachment(m, Some(ClearValue::Color(CLEAR)))?;
            pass.resolve(m, target)?
        }
    };
    pass.render(move |cmd| {
        cmd.bind_graphics_pipeline(pipeline);
        cmd.push_constants(pipeline, vk::ShaderStageFlags::VERTEX, 0, &push)?;
        cmd.draw(3, 1, 0, 0);
        Ok(())
    });
    Ok(color)
}

/// The frame: one pass draws into the imported target. `first` says whether the
/// target's contents are undefined (the first frame) or what the previous frame left (so
/// this frame waits for that frame's writes). Every frame has the same graph, so frames
/// after the first allocate nothing; the image is read back after the last one.
fn frame_graph<'a>(
    target: &'a Image,
    pipeline: &'a Pipeline,
    first: bool,
    msaa: u32,
) -> Result<Graph<'a>> {
    let mut graph = Graph::new();
    let initial = if first {
        ResourceState::UNDEFINED
    } else {
        ResourceState::of(AccessType::ColorAttachmentWrite)
    };
    let color = graph.import_image("target", target, initial);
    let extent = target.desc.extent;
    add_triangle_pass(
        &mut graph,
        color,
        pipeline,
        PUSH,
        target.desc.format,
        extent,
        msaa,
    )?;
    Ok(graph)
}

fn render(ctx: &Context, args: &CommonArgs, frames: &FrameArgs, msaa: u32) -> Result<()> {
    let (w, h) = (args.width, args.height);
    // sRGB target: the shader's linear colours are encoded on store (see README).
    let format = vk::Format::R8G8B8A8_SRGB;
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let target = Image::new(ctx, "triangle target", ImageDesc::new(format, w, h), usage)?;
    let readback = readback::readback_buffer(ctx, &target)?;

    let pipeline = pipeline(ctx, format, msaa)?;

    let mut renderer = Renderer::new(ctx, frames.renderer_desc())?;
    let mut run = app::frames::FrameLoop::new(frames);
    while let Some(i) = run.next_frame(ctx) {
        let graph = frame_graph(&target, &pipeline, i == 0, msaa)?;
        run.render(ctx, &mut renderer, graph)?;
    }
    let report = run.finish(ctx, &mut renderer)?;
    app::report_graph(args, &report)?;
    app::read_back_after_frames(ctx, &target, &readback)?;

    let pixels = readback
        .mapped()
        .ok_or_else(|| anyhow::anyhow!("readback buffer not mapped"))?;
    app::save_png(&args.out_path("triangle"), w, h, pixels)
}

/// The sRGB transfer function (IEC 61966-2-1), what an `_SRGB` target applies on store.
fn linear_to_srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The same frame on the software reference rasteriser (no Vulkan): same vertices, same
/// rules; the sRGB encoding an `_SRGB` target does is done in the fragment function, as
/// lavapipe's store computes it (`techniques::srgb::store`), and the clear colour is
/// encoded as lavapipe packs clear values (the exact curve, rounded).
fn render_soft(args: &CommonArgs, msaa: u32) -> Result<()> {
    use reference::{
        draw, ClipVertex, Fragment, Pipeline as SoftPipeline, Samples, Target, Viewport,
    };
    if args.dot.is_some() || args.timings {
        eprintln!("note: --dot and --timings need the render graph, which the software backend does not use");
    }
    let (w, h) = (args.width, args.height);
    let samples = if msaa == 4 { Samples::X4 } else { Samples::X1 };
    let mut target = Target::new(w, h, samples)?;
    let clear = [CLEAR[0], CLEAR[1], CLEAR[2]].map(|c| (linear_to_srgb(c) * 255.0).round() as u8);
    target.clear_color([clear[0], clear[1], clear[2], 255]);
    let vertices: Vec<ClipVertex<3>> = (0..3)
        .map(|i| {
            let [x, y, ..] = PUSH.positions[i];
            let [r, g, b, _] = PUSH.colors[i];
            ClipVertex::new([x, y, 0.0, 1.0], [r, g, b])
        })
        .collect();
    let mut pipeline = SoftPipeline::new(Viewport::full(w, h));
    pipeline.samples = samples;
    // The store's sRGB encoding as lavapipe does it (k / 255 is stored as exactly k).
    let store = |c: f32| techniques::srgb::store(c) as f32 / 255.0;
    let shade = |f: &Fragment<3>| {
        Some([
            store(f.varyings[0]),
            store(f.varyings[1]),
            store(f.varyings[2]),
            1.0,
        ])
    };
    draw(&mut target, &pipeline, &vertices, None, &shade)?;
    // An sRGB target resolves in linear light, as lavapipe does.
    let pixels = techniques::phong::resolve_srgb(&target);
    app::save_png(&args.out_path("triangle"), w, h, &pixels)
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    if cli.window.window {
        return app::window::run_window(
            "triangle",
            &cli.common,
            &cli.window,
            &cli.frames,
            |ctx, format| {
                Ok(Windowed {
                    pipeline: pipeline(ctx, format, cli.msaa)?,
                    format,
                    msaa: cli.msaa,
                })
            },
        );
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let soft = format!("software reference rasteriser (lavapipe rules, {threads} threads)");
    app::run_with_fallback(
        "triangle",
        &cli.common,
        &soft,
        |ctx| render(ctx, &cli.common, &cli.frames, cli.msaa),
        || render_soft(&cli.common, cli.msaa),
    )
}
