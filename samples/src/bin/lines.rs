//! `lines`: rasterises one line segment with the naive, incremental or Bresenham
//! algorithm (CPU, integer screen space), prints Bresenham's decision-variable trace on
//! request, draws the same line on the Vulkan device in the three
//! `VK_EXT_line_rasterization` modes (bresenham, rectangular, smooth) through the render
//! graph, lists where each driver mode and the textbook differ, and writes a zoomed
//! picture of the pixel grid (textbook panel, then one panel per driver mode).
//! See samples/lines/README.md.

#![forbid(unsafe_code)]

use algorithms::image::{draw_text, fit_zoom, text_width, FONT_HEIGHT};
use algorithms::lines::{self, Method};
use algorithms::{polygon::parse_point, Pixel, RgbaImage};
use anyhow::{Context as _, Result};
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::executor::{self, Graph};
use engine::graph::{ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState};
use engine::pipeline::{Blend, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, vk, Context};
use samples::ColorPush;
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

    let vs = samples::shaders::LEARN_POS_VERT.words();
    let fs = samples::shaders::LEARN_COLOR_FRAG.words();
    let mut pipelines = Vec::new();
    for (name, mode) in MODES {
        let (supported, feature) = ctx.info().line_modes.supports(mode);
        if !supported {
            // SwiftShader has no smooth lines: say so, draw the others.
            println!(
                "driver {name}: skipped, {} does not support {feature}",
                ctx.info().name
            );
            continue;
        }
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
        app::add_readback_pass(&mut graph, &format!("{name} readback"), target, buffer)?;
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

/// Grey between and around the panels (and behind the labels and the legend).
const GAP: u32 = 4;
const BACKDROP: [u8; 4] = [128, 128, 128, 255];
const WHITE: [u8; 4] = [255, 255, 255, 255];
/// The marks of `lines::render_zoomed`, repeated for the legend's swatches.
const INK: [u8; 4] = [40, 70, 160, 255];
const IDEAL: [u8; 4] = [220, 30, 30, 255];
const GRID: [u8; 4] = [200, 200, 200, 255];

/// A legend swatch, `size` pixels square.
#[derive(Clone, Copy)]
enum Swatch {
    /// A lit pixel: a filled cell.
    Lit,
    /// The ideal segment: a red stroke across an empty cell.
    Ideal,
    /// The pixel grid: an empty cell with its grid lines.
    Grid,
}

fn draw_swatch(img: &mut RgbaImage, x: i64, y: i64, size: i64, swatch: Swatch) {
    let fill = if matches!(swatch, Swatch::Lit) {
        INK
    } else {
        WHITE
    };
    img.fill_rect(x, y, size, size, GRID);
    img.fill_rect(x + 1, y + 1, size - 2, size - 2, fill);
    if matches!(swatch, Swatch::Ideal) {
        let t = (size / 8).max(1);
        img.fill_rect(x + 1, y + (size - t) / 2, size - 2, t, IDEAL);
    }
}

/// Puts `panels` side by side, `GAP` grey pixels apart (and around), each under its
/// label, with the legend below: every item a swatch and its text, wrapped onto more
/// rows where the picture is too narrow. Text is at scale 2 when every label fits over
/// its panel at that size, else at scale 1; a label still too wide is cut at its panel's
/// edge.
fn compose(panels: &[(String, RgbaImage)], legend: &[(Swatch, &str)]) -> RgbaImage {
    let fits2 = panels
        .iter()
        .all(|(label, p)| text_width(label, 2) <= p.width);
    let scale = if fits2 { 2 } else { 1 };
    let text_h = FONT_HEIGHT * scale;
    let band = text_h + 4;
    let w = (panels.iter().map(|(_, p)| p.width + GAP).sum::<u32>() + GAP).max(1);
    let panels_h = panels.iter().map(|(_, p)| p.height).max().unwrap_or(0);
    // Legend layout: items left to right, a new row when the next would pass the edge.
    let item_w = |text: &str| text_h + text_h / 2 + text_width(text, scale);
    let spacing = text_width("   ", scale);
    let mut rows: Vec<Vec<(Swatch, &str)>> = vec![Vec::new()];
    let mut used = 0;
    for &(swatch, text) in legend {
        let need = item_w(text) + if used > 0 { spacing } else { 0 };
        if used > 0 && GAP + used + need > w.saturating_sub(GAP) {
            rows.push(Vec::new());
            used = 0;
        }
        used += item_w(text) + if used > 0 { spacing } else { 0 };
        rows.last_mut().expect("one row").push((swatch, text));
    }
    let legend_h = rows.len() as u32 * band;
    let h = GAP + band + panels_h + GAP + legend_h + GAP;
    let mut img = RgbaImage::new(w, h, BACKDROP);
    let mut ox = GAP;
    for (label, p) in panels {
        // The label in a strip the panel's width, so it never runs into the next one.
        let mut strip = RgbaImage::new(p.width, band, BACKDROP);
        draw_text(&mut strip, 0, 2, label, scale, WHITE);
        for (y, x, c) in (0..band)
            .flat_map(|y| (0..p.width).map(move |x| (y, x)))
            .filter_map(|(y, x)| strip.get(i64::from(x), i64::from(y)).map(|c| (y, x, c)))
        {
            img.put(i64::from(ox + x), i64::from(GAP + y), c);
        }
        for y in 0..p.height {
            for x in 0..p.width {
                if let Some(c) = p.get(i64::from(x), i64::from(y)) {
                    img.put(i64::from(ox + x), i64::from(GAP + band + y), c);
                }
            }
        }
        ox += p.width + GAP;
    }
    let mut oy = i64::from(GAP + band + panels_h + GAP);
    for row in rows {
        let mut x = i64::from(GAP);
        for (swatch, text) in row {
            draw_swatch(&mut img, x, oy + 2, i64::from(text_h), swatch);
            let tx = x + i64::from(text_h + text_h / 2);
            draw_text(&mut img, tx, oy + 2, text, scale, WHITE);
            x += i64::from(item_w(text) + spacing);
        }
        oy += i64::from(band);
    }
    img
}

/// The zoomed picture: one labelled panel per line (the textbook's, then each driver
/// mode's) and the legend, at the largest integer zoom for which the whole picture fits
/// in `max_w` x `max_h` (zoom 1, and larger than asked, when none does).
fn picture(
    p0: Pixel,
    p1: Pixel,
    lines_drawn: &[(String, &[Pixel])],
    smooth: bool,
    max_w: u32,
    max_h: u32,
) -> RgbaImage {
    let (cols, rows) = lines::grid_dims(p0, p1);
    let n = lines_drawn.len().max(1) as u32;
    let lit = if smooth {
        "pixel lit (smooth: any coverage)"
    } else {
        "pixel lit"
    };
    let legend = [
        (Swatch::Lit, lit),
        (Swatch::Ideal, "ideal line, centre to centre"),
        (Swatch::Grid, "1 square = 1 pixel"),
    ];
    let draw = |zoom: u32| {
        let panels: Vec<(String, RgbaImage)> = lines_drawn
            .iter()
            .map(|(label, px)| (label.clone(), lines::render_zoomed(p0, p1, px, zoom)))
            .collect();
        compose(&panels, &legend)
    };
    // An upper bound: the grids alone, less the gaps; then down until everything fits.
    let mut zoom = fit_zoom(cols * n, rows, max_w.saturating_sub((n + 1) * GAP), max_h);
    loop {
        let img = draw(zoom);
        if zoom == 1 || (img.width <= max_w && img.height <= max_h) {
            return img;
        }
        zoom -= 1;
    }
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
            app::report_graph(&cli.common, &report)?;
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
    if !driver.is_empty() {
        let names: Vec<&str> = driver.iter().map(|d| d.name).collect();
        println!(
            "panels (left to right): textbook {method:?}, driver {}",
            names.join(", driver ")
        );
    }
    // Panel labels: the driver's are named after lavapipe where it drew them.
    let who = match ctx {
        Some(ctx) if ctx.info().name.contains("llvmpipe") => "lavapipe",
        _ => "driver",
    };
    let method_name = match method {
        Method::Naive => "naive",
        Method::Incremental => "incremental",
        Method::Bresenham => "Bresenham",
    };
    let mut drawn: Vec<(String, &[Pixel])> = vec![(format!("textbook ({method_name})"), &pixels)];
    drawn.extend(
        driver
            .iter()
            .map(|d| (format!("{who} {}", d.name), d.pixels.as_slice())),
    );
    let smooth = driver.iter().any(|d| d.name == "smooth");
    let img = picture(p0, p1, &drawn, smooth, cli.common.width, cli.common.height);
    app::save_png(
        &cli.common.out_path("lines"),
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
    let (p0, p1, method) = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // The algorithms run on the CPU either way; without Vulkan only the driver
    // comparison is skipped.
    app::run_with_fallback(
        "lines",
        &cli.common,
        "CPU (textbook algorithms, no Vulkan)",
        |ctx| run(&cli, Some(ctx), p0, p1, method),
        || run(&cli, None, p0, p1, method),
    )
}
