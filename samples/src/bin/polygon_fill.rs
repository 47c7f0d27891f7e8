//! `polygon_fill`: fills a simple polygon with integer vertices by the scanline algorithm
//! (edge table and active edge list), checks it against the per-pixel crossing test,
//! fills it on the Vulkan device too (a triangle fan counted with additive blending, odd
//! counts inside) through the render graph, lists where the driver and the textbook
//! differ, prints the trace on request and writes a zoomed picture (textbook panel, then
//! driver panel). See samples/polygon_fill/README.md.

#![forbid(unsafe_code)]

use algorithms::image::fit_zoom;
use algorithms::polygon::{self, parse_polygon};
use algorithms::{Pixel, RgbaImage};
use anyhow::{bail, Context as _, Result};
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::executor::{self, Graph};
use engine::graph::{ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState};
use engine::pipeline::{Blend, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, vk, Context};
use samples::ColorPush;
use std::process::ExitCode;

/// Fills a polygon the textbook way and on the driver, and shows which pixels each sets.
#[derive(Parser, Debug)]
#[command(
    about = "Fills a polygon by the scanline algorithm, compares it with the driver's fill, and writes a zoomed PNG of the pixel grid"
)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// Vertices in order, `"x0,y0 x1,y1 ..."` (integers, at least 3; y grows downwards).
    #[arg(
        long,
        value_name = "VERTICES",
        default_value = "2,1 14,4 9,8 15,14 3,12 6,7",
        allow_hyphen_values = true
    )]
    polygon: String,
    /// Print only the trace: the edge table, then for every scanline the active edge list
    /// and the spans (no driver comparison, no picture).
    #[arg(long)]
    trace: bool,
    /// With --trace: print each active edge's x where it crosses the pixel centres' row
    /// (y + 0.5, what the fill and the hardware use) instead of at the scanline y (the
    /// textbook's loop).
    #[arg(long, requires = "trace")]
    at_centres: bool,
}

/// The bounding box is at most this many pixels on a side (the crossing-test check
/// visits every pixel of it).
const MAX_CELLS: i64 = 4096;

/// UNORM so that the bytes read back are the sums the blending computed.
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

fn inputs(cli: &Cli) -> Result<Vec<Pixel>, InputError> {
    let poly = parse_polygon(&cli.polygon).map_err(|e| InputError(format!("--polygon: {e}")))?;
    if cli.trace && (cli.common.dot.is_some() || cli.common.timings) {
        return Err(InputError(
            "--trace prints only the trace and runs no render graph; drop --dot/--timings".into(),
        ));
    }
    let extent = |f: fn(&Pixel) -> i32| {
        let (lo, hi) = (
            poly.iter().map(f).min().unwrap_or(0),
            poly.iter().map(f).max().unwrap_or(0),
        );
        i64::from(hi) - i64::from(lo)
    };
    let span = extent(|p| p.0).max(extent(|p| p.1));
    if span > MAX_CELLS {
        return Err(InputError(format!(
            "--polygon spans {span} pixels; at most {MAX_CELLS}"
        )));
    }
    Ok(poly)
}

/// What the driver filled.
struct DriverFill {
    /// Pixels covered an odd number of times, in screen coordinates, row by row.
    pixels: Vec<Pixel>,
    /// Fan triangles drawn.
    triangles: usize,
    /// Largest number of fan triangles covering one pixel centre.
    max_count: u8,
}

/// Fills `poly` on the device: the fan (v0, vi, vi+1) covers every inside point an odd
/// number of times and every outside point an even number (each fan triangle flips the
/// parity of the points it covers, and together they flip exactly the polygon: the
/// even-odd rule, so concave polygons work without triangulating them). Each triangle
/// adds 1/255 to an R8G8B8A8_UNORM target with additive blending, which in 8 bits adds
/// exactly 1 per covering triangle, so the byte read back is the count.
///
/// The target is the picture's grid (column 0 is `min x - 1`, row 0 `min y - 1`);
/// vertices go to clip space on the CPU, so the driver gets the same integer corners.
fn driver_fill(ctx: &Context, poly: &[Pixel]) -> Result<(DriverFill, executor::FrameReport)> {
    let minx = poly.iter().map(|p| p.0).min().unwrap_or(0) - 1;
    let miny = poly.iter().map(|p| p.1).min().unwrap_or(0) - 1;
    let (w, h) = polygon::grid_dims(poly);
    let clip = |p: Pixel| {
        [
            (p.0 - minx) as f32 / w as f32 * 2.0 - 1.0,
            (p.1 - miny) as f32 / h as f32 * 2.0 - 1.0,
        ]
    };
    let fan: Vec<[f32; 2]> = (1..poly.len() - 1)
        .flat_map(|i| [clip(poly[0]), clip(poly[i]), clip(poly[i + 1])])
        .collect();
    let triangles = fan.len() / 3;
    let vertices: Vec<u8> = fan
        .iter()
        .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    let vbuf = Buffer::with_data(
        ctx,
        "fan vertices",
        &vertices,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;

    let vs = samples::shaders::LEARN_POS_VERT.words();
    let fs = samples::shaders::LEARN_COLOR_FRAG.words();
    let mut desc = GraphicsPipelineDesc::new("fan count", &vs, Some(&fs), UNORM);
    desc.vertex_bindings = vec![vk::VertexInputBindingDescription::default()
        .binding(0)
        .stride(8)
        .input_rate(vk::VertexInputRate::VERTEX)];
    desc.vertex_attributes = vec![vk::VertexInputAttributeDescription::default()
        .location(0)
        .binding(0)
        .format(vk::Format::R32G32_SFLOAT)
        .offset(0)];
    desc.push_constants = vec![vk::PushConstantRange::default()
        .stage_flags(vk::ShaderStageFlags::FRAGMENT)
        .size(std::mem::size_of::<ColorPush>() as u32)];
    // Fan triangles of a concave polygon have both windings; none may be culled.
    desc.cull = vk::CullModeFlags::NONE;
    desc.blend = Blend::Additive;
    let pipeline = Pipeline::graphics(ctx, &desc)?;

    let bytes = u64::from(w) * u64::from(h) * 4;
    let buffer = readback::host_buffer(
        ctx,
        "fill readback",
        bytes,
        vk::BufferUsageFlags::TRANSFER_DST,
    )?;
    let mut graph = Graph::new();
    let target = graph.create_image("fan counts", GraphImageDesc::new(UNORM, w, h));
    let target = {
        let mut pass = graph.add_pass("fan fill");
        let target = pass.color_attachment(target, Some(ClearValue::Color([0.0; 4])))?;
        let push = ColorPush {
            color: [1.0 / 255.0; 4],
        };
        let (pipeline, vbuf) = (&pipeline, &vbuf);
        pass.render(move |cmd| {
            cmd.bind_graphics_pipeline(pipeline);
            cmd.bind_vertex_buffers(0, &[(vbuf.into(), 0)])?;
            cmd.push_constants(pipeline, vk::ShaderStageFlags::FRAGMENT, 0, &push)?;
            cmd.draw(3 * triangles as u32, 1, 0, 0);
            Ok(())
        });
        target
    };
    let host = graph.import_buffer("fill pixels (host)", &buffer, ResourceState::UNDEFINED);
    app::add_readback_pass(&mut graph, "fill readback", target, host)?;
    let report = executor::execute(ctx, graph, CompileOptions::default())?;
    let rgba = buffer
        .mapped()
        .context("readback buffer is not host visible")?;
    let max_count = rgba.chunks_exact(4).map(|p| p[0]).max().unwrap_or(0);
    let pixels = algorithms::lit_pixels(w, h, rgba, |p| p[0] % 2 == 1)
        .into_iter()
        .map(|(x, y)| (x + minx, y + miny))
        .collect();
    Ok((
        DriverFill {
            pixels,
            triangles,
            max_count,
        },
        report,
    ))
}

/// Puts `panels` side by side, 4 grey pixels apart (and around).
fn side_by_side(panels: &[RgbaImage]) -> RgbaImage {
    const GAP: u32 = 4;
    let w = panels.iter().map(|p| p.width + GAP).sum::<u32>() + GAP;
    let h = panels.iter().map(|p| p.height).max().unwrap_or(1) + 2 * GAP;
    let mut img = RgbaImage::new(w, h, [128, 128, 128, 255]);
    let mut ox = GAP;
    for p in panels {
        for y in 0..p.height {
            for x in 0..p.width {
                if let Some(c) = p.get(i64::from(x), i64::from(y)) {
                    img.put(i64::from(ox + x), i64::from(GAP + y), c);
                }
            }
        }
        ox += p.width + GAP;
    }
    img
}

fn run(cli: &Cli, ctx: Option<&Context>, poly: &[Pixel]) -> Result<()> {
    let trace = polygon::scanline_fill_trace(poly);
    if cli.trace {
        // The trace is the whole output, so it can be diffed against a hand computation.
        let at = if cli.at_centres {
            polygon::TraceX::Centres
        } else {
            polygon::TraceX::Scanline
        };
        print!("{}", polygon::format_trace(&trace, at));
        return Ok(());
    }
    let spans: Vec<_> = trace
        .scanlines
        .iter()
        .flat_map(|s| s.spans.iter().copied())
        .collect();
    let pixels = polygon::spans_to_pixels(&spans);
    // The slow reference must agree exactly; if not, that is a bug worth failing on.
    let diff = algorithms::diff_pixels(&pixels, &polygon::crossing_fill(poly));
    if !diff.is_empty() {
        bail!(
            "scanline fill and crossing test disagree: {} vs {} pixels differ",
            diff.only_a.len(),
            diff.only_b.len()
        );
    }
    println!(
        "{} edges, {} scanlines, {} spans, {} pixels (crossing test agrees)",
        trace.edge_table.len(),
        trace.scanlines.len(),
        spans.len(),
        pixels.len()
    );
    let driver = match ctx {
        Some(ctx) => {
            let (fill, report) = driver_fill(ctx, poly)?;
            println!(
                "driver fill (fan of {} triangles, odd count = inside, largest count {}): {} pixels",
                fill.triangles,
                fill.max_count,
                fill.pixels.len()
            );
            let diff = algorithms::diff_pixels(&fill.pixels, &pixels);
            println!(
                "driver vs textbook: {}",
                diff.describe("driver", "textbook", 20)
            );
            app::report_graph(&cli.common, &report)?;
            Some(fill.pixels)
        }
        None => {
            if cli.common.dot.is_some() || cli.common.timings {
                println!(
                    "--dot/--timings: no render graph in soft mode (nothing drawn on a device)"
                );
            }
            None
        }
    };
    let (cols, rows) = polygon::grid_dims(poly);
    let panels = if driver.is_some() { 2 } else { 1 };
    let zoom = fit_zoom(cols * panels, rows, cli.common.width, cli.common.height);
    let img = match &driver {
        Some(d) => {
            println!("panels (left to right): textbook scanline, driver");
            side_by_side(&[
                polygon::render_zoomed(poly, &pixels, zoom),
                polygon::render_zoomed(poly, d, zoom),
            ])
        }
        None => polygon::render_zoomed(poly, &pixels, zoom),
    };
    app::save_png(
        &cli.common.out_path("polygon_fill"),
        img.width,
        img.height,
        &img.data,
    )
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    if cli.trace {
        // stdout is then exactly the trace (and the validation line, if asked for).
        app::device_line_to_stderr();
    }
    let poly = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // The algorithms run on the CPU either way; without Vulkan only the driver
    // comparison is skipped.
    app::run_with_fallback(
        "polygon_fill",
        &cli.common,
        "CPU (textbook algorithms, no Vulkan)",
        |ctx| run(&cli, Some(ctx), &poly),
        || run(&cli, None, &poly),
    )
}
