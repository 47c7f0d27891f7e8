//! `lines`: rasterises one line segment with the naive, incremental or Bresenham
//! algorithm (CPU, integer screen space), prints Bresenham's decision-variable trace on
//! request, draws the same line on the Vulkan device in the three
//! `VK_EXT_line_rasterization` modes (bresenham, rectangular, smooth) through the render
//! graph, lists where each driver mode and the textbook differ, and writes a zoomed
//! picture of the pixel grid (textbook panel, then one panel per driver mode).
//! See samples/lines/README.md.

use algorithms::lines::{self, Method};
use algorithms::{image::fit_zoom, polygon::parse_point, Pixel, RgbaImage};
use anyhow::{Context as _, Result};
use clap::Parser;
use engine::executor::{self, Graph};
use engine::graph::{ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState};
use engine::pipeline::{Blend, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, shaders, vk, Context};
use samples::{ColorPush, CommonArgs, InputError};
use std::process::ExitCode;

/// Draws a line the textbook way, then on the driver, and shows which pixels each sets.
#[derive(Parser, Debug)]
#[command(
    about = "Rasterises a line (naive, incremental or Bresenham), compares it with the driver's bresenham, rectangular and smooth lines, and writes a zoomed PNG of the pixel grid"
)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// First endpoint, integer pixel coordinates `X,Y` (y grows downwards).
    #[arg(
        long,
        value_name = "X0,Y0",
        default_value = "0,0",
        allow_hyphen_values = true
    )]
    from: String,
    /// Second endpoint, `X,Y`.
    #[arg(
        long,
        value_name = "X1,Y1",
        default_value = "5,2",
        allow_hyphen_values = true
    )]
    to: String,
    /// Print only Bresenham's trace: a header `x y F`, then `x y F` for every pixel set
    /// (no driver comparison, no picture).
    #[arg(long)]
    trace: bool,
    /// Line algorithm.
    #[arg(long, value_name = "METHOD", default_value = "bresenham")]
    method: String,
}

/// The grid is at most this many cells on a side, so the picture stays readable.
const MAX_CELLS: i64 = 4096;

/// Driver targets are UNORM so that the bytes read back are the values written
/// (coverage 0.5 reads 128, not its sRGB encoding).
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The three `VK_EXT_line_rasterization` modes compared, in report order.
const MODES: [(&str, vk::LineRasterizationModeEXT); 3] = [
    ("bresenham", vk::LineRasterizationModeEXT::BRESENHAM),
    ("rectangular", vk::LineRasterizationModeEXT::RECTANGULAR),
    ("smooth", vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH),
];

/// Coverage values are listed pixel by pixel up to this many lit pixels.
const MAX_LISTED: usize = 64;

fn inputs(cli: &Cli) -> Result<(Pixel, Pixel, Method), InputError> {
    let p0 = parse_point(&cli.from).map_err(|e| InputError(format!("--from: {e}")))?;
    let p1 = parse_point(&cli.to).map_err(|e| InputError(format!("--to: {e}")))?;
    let method: Method = cli
        .method
        .parse()
        .map_err(|e| InputError(format!("--method: {e}")))?;
    if cli.trace && method != Method::Bresenham {
        return Err(InputError(
            "--trace prints Bresenham's decision variable; use it with --method bresenham".into(),
        ));
    }
    if cli.trace && (cli.common.dot.is_some() || cli.common.timings) {
        return Err(InputError(
            "--trace prints only the trace and runs no render graph; drop --dot/--timings".into(),
        ));
    }
    let span = (i64::from(p0.0) - i64::from(p1.0))
        .abs()
        .max((i64::from(p0.1) - i64::from(p1.1)).abs());
    if span > MAX_CELLS {
        return Err(InputError(format!(
            "the line spans {span} pixels; at most {MAX_CELLS} can be drawn zoomed"
        )));
    }
    Ok((p0, p1, method))
}

/// What the driver drew in one line mode.
struct DriverLine {
    /// Mode name as printed (`bresenham`, `rectangular`, `smooth`).
    name: &'static str,
    /// Pixels with alpha > 0, in screen coordinates, row by row.
    pixels: Vec<Pixel>,
    /// Alpha / 255 of each lit pixel: 1 for the aliased modes, the coverage for smooth.
    coverage: Vec<f64>,
}

/// Draws the line once per mode, each into its own transient target the size of the
/// grid, reads every target back, and returns the lit pixels per mode.
///
/// The grid's column 0 is `min x - 1` (as in the picture), so the endpoints' pixel
/// centres are at `(x - minx + 0.5, y - miny + 0.5)` in framebuffer coordinates; they are
/// converted to clip space on the CPU so the driver gets exactly those points.
fn driver_lines(
    ctx: &Context,
    p0: Pixel,
    p1: Pixel,
) -> Result<(Vec<DriverLine>, executor::FrameReport)> {
    let (minx, miny) = (p0.0.min(p1.0) - 1, p0.1.min(p1.1) - 1);
    let (w, h) = lines::grid_dims(p0, p1);
    let clip = |p: Pixel| {
        let fx = (p.0 - minx) as f32 + 0.5;
        let fy = (p.1 - miny) as f32 + 0.5;
        [fx / w as f32 * 2.0 - 1.0, fy / h as f32 * 2.0 - 1.0]
    };
    let vertices: Vec<u8> = [clip(p0), clip(p1)]
        .iter()
        .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    let vbuf = Buffer::with_data(
        ctx,
        "line vertices",
        &vertices,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;

    let vs = shaders::spirv("learn_pos.vert")?;
    let fs = shaders::spirv("learn_color.frag")?;
    let mut pipelines = Vec::new();
    for (name, mode) in MODES {
        let mut desc = GraphicsPipelineDesc::new(name, &vs, Some(&fs), UNORM);
        desc.topology = vk::PrimitiveTopology::LINE_LIST;
        desc.line_mode = Some(mode);
        desc.line_width = 1.0;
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
        // Smooth lines carry their coverage in alpha; blending stores it (over a clear
        // of 0, the stored alpha is the coverage). The aliased modes write it directly.
        desc.blend = if mode == vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH {
            Blend::Alpha
        } else {
            Blend::Off
        };
        pipelines.push(Pipeline::graphics(ctx, &desc)?);
    }
    let bytes = u64::from(w) * u64::from(h) * 4;
    let buffers: Vec<Buffer> = MODES
        .iter()
        .map(|(name, _)| {
            readback::host_buffer(
                ctx,
                &format!("{name} readback"),
                bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
            )
        })
        .collect::<engine::Result<_>>()?;

    let mut graph = Graph::new();
    let push = ColorPush { color: [1.0; 4] };
    for (((name, _), pipeline), host) in MODES.iter().zip(&pipelines).zip(&buffers) {
        let target = graph.create_image(&format!("{name} line"), GraphImageDesc::new(UNORM, w, h));
        let target = {
            let mut pass = graph.add_pass(&format!("{name} line"));
            let target = pass.color_attachment(target, Some(ClearValue::Color([0.0; 4])))?;
            let vbuf = &vbuf;
            pass.render(move |cmd| {
                cmd.bind_graphics_pipeline(pipeline);
                cmd.bind_vertex_buffers(0, &[(vbuf.into(), 0)])?;
                cmd.push_constants(pipeline, vk::ShaderStageFlags::FRAGMENT, 0, &push)?;
                cmd.draw(2, 1, 0, 0);
                Ok(())
            });
            target
        };
        let buffer = graph.import_buffer(
            &format!("{name} pixels (host)"),
            host,
            ResourceState::UNDEFINED,
        );
        samples::add_readback_pass(&mut graph, &format!("{name} readback"), target, buffer)?;
    }
    let report = executor::execute(ctx, graph, CompileOptions::default())?;

    let drawn = MODES
        .iter()
        .zip(&buffers)
        .map(|((name, _), buffer)| {
            let rgba = buffer
                .mapped()
                .context("readback buffer is not host visible")?;
            let lit = algorithms::lit_pixels(w, h, rgba, |p| p[3] > 0);
            let coverage = lit
                .iter()
                .map(|&(x, y)| {
                    f64::from(rgba[((y as usize) * w as usize + x as usize) * 4 + 3]) / 255.0
                })
                .collect();
            let pixels = lit.iter().map(|&(x, y)| (x + minx, y + miny)).collect();
            Ok(DriverLine {
                name,
                pixels,
                coverage,
            })
        })
        .collect::<Result<_>>()?;
    Ok((drawn, report))
}

/// `(x,y)=c` for every lit pixel, coverage with 3 decimals.
fn format_coverage(line: &DriverLine) -> String {
    line.pixels
        .iter()
        .zip(&line.coverage)
        .map(|(p, c)| format!("({},{})={}", p.0, p.1, algorithms::format_decimal(*c)))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Prints, per driver mode, its pixels and how they differ from the textbook Bresenham.
fn print_comparison(driver: &[DriverLine], textbook: &[Pixel]) {
    for line in driver {
        if line.pixels.is_empty() {
            println!("driver {}: 0 pixels lit", line.name);
        } else if line.pixels.len() <= MAX_LISTED {
            println!(
                "driver {}: {} pixels lit (alpha > 0): {}",
                line.name,
                line.pixels.len(),
                format_coverage(line)
            );
        } else {
            let min = line.coverage.iter().copied().fold(1.0, f64::min);
            println!(
                "driver {}: {} pixels lit (alpha > 0), coverage {}..1",
                line.name,
                line.pixels.len(),
                algorithms::format_decimal(min)
            );
        }
        let diff = algorithms::diff_pixels(&line.pixels, textbook);
        println!(
            "driver {} vs textbook: {}",
            line.name,
            diff.describe("driver", "textbook", 20)
        );
    }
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

fn run(cli: &Cli, ctx: Option<&Context>, p0: Pixel, p1: Pixel, method: Method) -> Result<()> {
    if cli.trace {
        // The trace is the whole output, so it can be diffed against a hand computation.
        print!("{}", lines::format_trace(&lines::bresenham_trace(p0, p1)));
        return Ok(());
    }
    let pixels = match lines::draw(method, p0, p1) {
        Ok(p) => p,
        Err(failure) => {
            // The failure is the lesson: report it and draw the empty grid.
            println!("{method:?} line cannot be drawn: {failure}");
            Vec::new()
        }
    };
    println!(
        "{method:?} line ({},{}) to ({},{}): {} pixels, {}8-connected",
        p0.0,
        p0.1,
        p1.0,
        p1.1,
        pixels.len(),
        if lines::is_8_connected(&pixels) && !pixels.is_empty() {
            ""
        } else {
            "not "
        }
    );
    let driver = match ctx {
        Some(ctx) if ctx.info().line_rasterization => {
            let (d, report) = driver_lines(ctx, p0, p1)?;
            // The driver is always compared with Bresenham, whatever --method drew.
            print_comparison(&d, &lines::bresenham(p0, p1));
            samples::report_graph(&cli.common, &report)?;
            d
        }
        Some(ctx) => {
            println!(
                "driver comparison skipped: VK_EXT_line_rasterization is not enabled on {}",
                ctx.info().name
            );
            Vec::new()
        }
        None => {
            if cli.common.dot.is_some() || cli.common.timings {
                println!(
                    "--dot/--timings: no render graph in soft mode (nothing drawn on a device)"
                );
            }
            Vec::new()
        }
    };
    let (cols, rows) = lines::grid_dims(p0, p1);
    let panels = 1 + driver.len() as u32;
    let zoom = fit_zoom(cols * panels, rows, cli.common.width, cli.common.height);
    let mut images = vec![lines::render_zoomed(p0, p1, &pixels, zoom)];
    images.extend(
        driver
            .iter()
            .map(|d| lines::render_zoomed(p0, p1, &d.pixels, zoom)),
    );
    if !driver.is_empty() {
        let names: Vec<&str> = driver.iter().map(|d| d.name).collect();
        println!(
            "panels (left to right): textbook {method:?}, driver {}",
            names.join(", driver ")
        );
    }
    let img = if images.len() == 1 {
        images.remove(0)
    } else {
        side_by_side(&images)
    };
    samples::save_png(
        &cli.common.out_path("lines"),
        img.width,
        img.height,
        &img.data,
    )
}

fn main() -> ExitCode {
    samples::init_logging();
    let cli: Cli = samples::parse();
    if cli.trace {
        // stdout is then exactly the trace (and the validation line, if asked for).
        samples::device_line_to_stderr();
    }
    let (p0, p1, method) = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // The algorithms run on the CPU either way; without Vulkan only the driver
    // comparison is skipped.
    samples::run_with_fallback(
        "lines",
        &cli.common,
        "CPU (textbook algorithms, no Vulkan)",
        |ctx| run(&cli, Some(ctx), p0, p1, method),
        || run(&cli, None, p0, p1, method),
    )
}
