//! `antialiasing`: computes one test pattern (a star of thin spokes and thin lines at
//! many angles) with exact area coverage and with every sampling method, draws the same
//! pattern on the Vulkan device (1 sample, 4x MSAA resolved, and with the thin lines as
//! smooth lines) through the render graph, prints the table of cost and error against
//! the exact answer, compares the driver's 4x MSAA with the CPU's standard 4x pattern,
//! prints the jitter measurement, and writes a grid picture comparing them all.
//! See samples/antialiasing/README.md.

#![forbid(unsafe_code)]

use algorithms::aa::{self, CoverageImage, MethodReport, Point, Scene};
use algorithms::image::{draw_text, text_width, FONT_HEIGHT};
use algorithms::RgbaImage;
use anyhow::{Context as _, Result};
use app::{CommonArgs, InputError};
use clap::Parser;
use engine::commands::RenderCommands;
use engine::executor::{self, FrameReport, Graph};
use engine::graph::{ClearValue, CompileOptions, ImageDesc as GraphImageDesc, ResourceState};
use engine::pipeline::{Blend, GraphicsPipelineDesc, Pipeline};
use engine::resources::Buffer;
use engine::{readback, vk, Context};
use samples::ColorPush;
use std::process::ExitCode;
use std::time::Duration;

/// Compares antialiasing methods on one pattern.
#[derive(Parser, Debug)]
#[command(
    about = "Compares exact coverage, supersampling, weighted, jittered and adaptive sampling, and the driver's MSAA and smooth lines, on one pattern"
)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// Test pattern resolution `WxH` in pixels (the picture enlarges it to fit --width x --height).
    #[arg(long, value_name = "WxH", default_value = "120x60")]
    pattern: String,
    /// Seed for the jittered sampler.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// UNORM targets: the bytes read back are the linear coverage times 255.
const UNORM: vk::Format = vk::Format::R8G8B8A8_UNORM;

/// The driver's draws, in table order: (row name, draw pass name).
const ROWS: [(&str, &str); 3] = [
    ("lavapipe 1x", "draw 1x"),
    ("lavapipe msaa 4x", "draw msaa 4x"),
    ("lavapipe smooth lines", "draw smooth lines"),
];

fn inputs(cli: &Cli) -> Result<(u32, u32), InputError> {
    let bad = || {
        InputError(format!(
            "--pattern: '{}' is not WxH with 8..=1024 each",
            cli.pattern
        ))
    };
    let (w, h) = cli.pattern.split_once('x').ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.parse().map_err(|_| bad())?, h.parse().map_err(|_| bad())?);
    if !(8..=1024).contains(&w) || !(8..=1024).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// A thin line of the pattern as a segment: `aa::thick_line(a, b, width)` returns the
/// rectangle `[a - n, b - n, b + n, a + n]`, so `a` and `b` are the midpoints of its
/// short sides and the width is their length.
struct Segment {
    a: Point,
    b: Point,
    width: f64,
}

fn as_segment(poly: &[Point]) -> Option<Segment> {
    let [p0, p1, p2, p3] = poly else { return None };
    let mid = |p: &Point, q: &Point| ((p.0 + q.0) / 2.0, (p.1 + q.1) / 2.0);
    Some(Segment {
        a: mid(p0, p3),
        b: mid(p1, p2),
        width: ((p3.0 - p0.0).powi(2) + (p3.1 - p0.1).powi(2)).sqrt(),
    })
}

/// The driver's rows of the table, its 4x MSAA coverage, and the graph that drew them.
struct Lavapipe {
    rows: Vec<MethodReport>,
    msaa: CoverageImage,
    /// Width the smooth lines were drawn with (0: not drawn, no line rasterization).
    line_width: f32,
    /// Why that width: the device's `lineWidthRange` and `wideLines` feature.
    line_width_why: String,
    report: FrameReport,
}

fn vertex_layout(desc: &mut GraphicsPipelineDesc<'_>) {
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
}

/// Draws the pattern on the device three times, each into its own target through one
/// render graph: every polygon as triangles at 1 sample per pixel; the same at 4x MSAA,
/// resolved (the driver averages the 4 samples); and the spokes at 1 sample with the
/// thin lines as `RECTANGULAR_SMOOTH` lines of the pattern's width, alpha-blended (the
/// driver's analytic line coverage). Each result is read back as coverage (R / 255) and
/// measured against the exact coverage; the time column is the draw pass's GPU time.
fn lavapipe(ctx: &Context, scene: &Scene, exact: &CoverageImage) -> Result<Lavapipe> {
    let (w, h) = (scene.width, scene.height);
    // Pixel coordinates of the pattern are framebuffer coordinates (both y-down, pixel
    // (x, y) the square [x, x+1] x [y, y+1]); clip space is computed once, on the CPU.
    let clip = |p: &Point| {
        [
            (p.0 / f64::from(w) * 2.0 - 1.0) as f32,
            (p.1 / f64::from(h) * 2.0 - 1.0) as f32,
        ]
    };
    // Vertex ranges: [spoke triangles][line-rectangle triangles][line segments].
    let (lines, spokes): (Vec<&Vec<Point>>, Vec<&Vec<Point>>) =
        scene.polygons.iter().partition(|p| as_segment(p).is_some());
    let fan = |p: &Vec<Point>| {
        (1..p.len() - 1)
            .flat_map(|i| [clip(&p[0]), clip(&p[i]), clip(&p[i + 1])])
            .collect::<Vec<_>>()
    };
    let mut verts: Vec<[f32; 2]> = spokes.iter().flat_map(|p| fan(p)).collect();
    let spoke_verts = verts.len() as u32;
    verts.extend(lines.iter().flat_map(|p| fan(p)));
    let tri_verts = verts.len() as u32;
    let segments: Vec<Segment> = lines.iter().filter_map(|p| as_segment(p)).collect();
    verts.extend(segments.iter().flat_map(|s| [clip(&s.a), clip(&s.b)]));
    let line_verts = verts.len() as u32 - tri_verts;
    let bytes: Vec<u8> = verts
        .iter()
        .flat_map(|v| v.iter().flat_map(|c| c.to_le_bytes()))
        .collect();
    let vbuf = Buffer::with_data(
        ctx,
        "pattern vertices",
        &bytes,
        vk::BufferUsageFlags::VERTEX_BUFFER,
    )?;

    // Line width: the pattern's, where the device allows widths other than 1.
    let features = ctx.info().features;
    let range = ctx.info().limits.line_width_range;
    let wanted = segments.first().map_or(1.0, |s| s.width as f32);
    let line_width = if features.wide_lines == vk::TRUE {
        wanted.clamp(range[0], range[1])
    } else {
        1.0
    };

    let vs = samples::shaders::LEARN_POS_VERT.words();
    let fs = samples::shaders::LEARN_COLOR_FRAG.words();
    let mut desc = GraphicsPipelineDesc::new("pattern 1x", &vs, Some(&fs), UNORM);
    vertex_layout(&mut desc);
    let tri1 = Pipeline::graphics(ctx, &desc)?;
    desc.name = "pattern msaa 4x";
    desc.samples = vk::SampleCountFlags::TYPE_4;
    let tri4 = Pipeline::graphics(ctx, &desc)?;
    desc.name = "pattern smooth lines";
    desc.samples = vk::SampleCountFlags::TYPE_1;
    desc.topology = vk::PrimitiveTopology::LINE_LIST;
    desc.line_mode = Some(vk::LineRasterizationModeEXT::RECTANGULAR_SMOOTH);
    desc.line_width = line_width;
    desc.blend = Blend::Alpha;
    let smooth = ctx
        .info()
        .line_modes
        .smooth
        .then(|| Pipeline::graphics(ctx, &desc))
        .transpose()?;

    let size = u64::from(w) * u64::from(h) * 4;
    let buffers: Vec<Buffer> = ROWS
        .iter()
        .map(|(name, _)| {
            readback::host_buffer(
                ctx,
                &format!("{name} readback"),
                size,
                vk::BufferUsageFlags::TRANSFER_DST,
            )
        })
        .collect::<engine::Result<_>>()?;
    let white = ColorPush { color: [1.0; 4] };
    let clear = Some(ClearValue::Color([0.0; 4]));
    let vb = &vbuf;
    // One draw: bind `pipeline` and draw `count` vertices from `first`.
    let draw = move |cmd: &mut RenderCommands<'_>,
                     pipeline: &Pipeline,
                     first: u32,
                     count: u32|
          -> engine::Result<()> {
        cmd.bind_graphics_pipeline(pipeline);
        cmd.bind_vertex_buffers(0, &[(vb.into(), 0)])?;
        cmd.push_constants(pipeline, vk::ShaderStageFlags::FRAGMENT, 0, &white)?;
        cmd.draw(count, 1, first, 0);
        Ok(())
    };

    let mut graph = Graph::new();
    let host: Vec<_> = ROWS
        .iter()
        .zip(&buffers)
        .map(|((name, _), buffer)| {
            graph.import_buffer(
                &format!("{name} pixels (host)"),
                buffer,
                ResourceState::UNDEFINED,
            )
        })
        .collect();
    // 1x: every polygon as triangles.
    let single = graph.create_image("pattern 1x", GraphImageDesc::new(UNORM, w, h));
    let single = {
        let mut pass = graph.add_pass(ROWS[0].1);
        let t = pass.color_attachment(single, clear)?;
        let tri1 = &tri1;
        pass.render(move |cmd| draw(cmd, tri1, 0, tri_verts));
        t
    };
    app::add_readback_pass(&mut graph, "read 1x", single, host[0])?;
    // 4x MSAA, resolved at the end of the pass into a single-sample image.
    let msaa = graph.create_image(
        "pattern msaa 4x",
        GraphImageDesc::new(UNORM, w, h).samples(vk::SampleCountFlags::TYPE_4),
    );
    let resolved = graph.create_image("pattern msaa resolved", GraphImageDesc::new(UNORM, w, h));
    let resolved = {
        let mut pass = graph.add_pass(ROWS[1].1);
        let m = pass.color_attachment(msaa, clear)?;
        let r = pass.resolve(m, resolved)?;
        let tri4 = &tri4;
        pass.render(move |cmd| draw(cmd, tri4, 0, tri_verts));
        r
    };
    app::add_readback_pass(&mut graph, "read msaa 4x", resolved, host[1])?;
    // Smooth lines: spokes as 1x triangles, thin lines as smooth lines.
    if let Some(smooth) = &smooth {
        let target = graph.create_image("pattern smooth lines", GraphImageDesc::new(UNORM, w, h));
        let target = {
            let mut pass = graph.add_pass(ROWS[2].1);
            let t = pass.color_attachment(target, clear)?;
            let tri1 = &tri1;
            pass.render(move |cmd| {
                draw(cmd, tri1, 0, spoke_verts)?;
                draw(cmd, smooth, tri_verts, line_verts)
            });
            t
        };
        app::add_readback_pass(&mut graph, "read smooth lines", target, host[2])?;
    }
    let drawn = if smooth.is_some() { 3 } else { 2 };
    let report = executor::execute(ctx, graph, CompileOptions::default())?;

    let mut rows = Vec::new();
    let mut msaa_image = CoverageImage::new(w, h);
    for (i, ((name, pass), buffer)) in ROWS.iter().zip(&buffers).enumerate().take(drawn) {
        let rgba = buffer
            .mapped()
            .context("readback buffer is not host visible")?;
        let image = CoverageImage::from_rgba_channel(w, h, rgba, 0);
        let gpu_ms = report
            .timings
            .iter()
            .find(|t| t.name == *pass)
            .and_then(|t| t.gpu_ms)
            .unwrap_or(0.0);
        if i == 1 {
            msaa_image = image.clone();
        }
        rows.push(MethodReport {
            name: (*name).to_string(),
            samples_per_pixel: Some(if i == 1 { 4.0 } else { 1.0 }),
            error: aa::error_stats(&image, exact),
            time: Duration::from_secs_f64(gpu_ms.max(0.0) / 1e3),
            image,
        });
    }
    Ok(Lavapipe {
        rows,
        msaa: msaa_image,
        line_width: if smooth.is_some() { line_width } else { 0.0 },
        line_width_why: format!(
            "lineWidthRange {}..{}, wideLines {}",
            algorithms::format_decimal(f64::from(range[0])),
            algorithms::format_decimal(f64::from(range[1])),
            if features.wide_lines == vk::TRUE {
                "yes"
            } else {
                "no"
            }
        ),
        report,
    })
}

/// Compares the driver's resolved 4x MSAA with the CPU's point sampling at the standard
/// positions, in whole samples: a resolved byte b is round(4 b / 255) covered samples.
fn compare_msaa(driver: &CoverageImage, cpu: &CoverageImage) -> String {
    let mut differ = Vec::new();
    let mut samples = 0u32;
    for y in 0..driver.height {
        for x in 0..driver.width {
            let d = (driver.get(x, y) * 4.0).round() as i32;
            let c = (cpu.get(x, y) * 4.0).round() as i32;
            if d != c {
                samples += d.abs_diff(c);
                differ.push(format!("({x},{y}) {d}/4 vs {c}/4"));
            }
        }
    }
    let n = differ.len();
    differ.truncate(12);
    let more = if n > 12 { " ..." } else { "" };
    format!(
        "lavapipe msaa 4x vs CPU msaa 4x pattern: {n} of {} pixels differ ({samples} samples){}{}{more}",
        driver.width * driver.height,
        if n > 0 { ": " } else { "" },
        differ.join(", ")
    )
}

/// The columns `x0..` of `img`.
fn crop_from(img: &CoverageImage, x0: u32) -> CoverageImage {
    let mut out = CoverageImage::new(img.width - x0, img.height);
    for y in 0..img.height {
        for x in x0..img.width {
            out.data[(y * out.width + x - x0) as usize] = img.get(x, y);
        }
    }
    out
}

/// RMS error over the thin-line cells only (the right part of the pattern, right of the
/// star's square), where smooth lines apply: the whole-image rows mix in the star, which
/// the smooth-lines draw leaves at 1 sample.
fn line_cells_error(reports: &[MethodReport], w: u32, h: u32) -> String {
    let x0 = h.min(w / 2);
    let exact = crop_from(&reports[0].image, x0);
    let rows: Vec<String> = reports
        .iter()
        .filter(|r| {
            ["1 sample", "msaa 4x pattern", "box 8x8"].contains(&r.name.as_str())
                || r.name.starts_with("lavapipe")
        })
        .map(|r| {
            let e = aa::error_stats(&crop_from(&r.image, x0), &exact);
            format!("{} {:.4}", r.name, e.rms)
        })
        .collect();
    format!(
        "thin-line cells only (x >= {x0}), rms_error: {}",
        rows.join(", ")
    )
}

/// The words of a cell's label: the method's name, and its RMS error against the exact
/// coverage (the first report is the exact one: "ground truth").
fn label_parts(k: usize, r: &MethodReport) -> (String, String) {
    let figure = if k == 0 {
        "ground truth".to_string()
    } else {
        format!("rms {:.4}", r.error.rms)
    };
    (r.name.clone(), figure)
}

/// Splits a label into at most two lines of at most `max` characters: the name's words
/// fill the first line, the rest of the name and then `figure` the second. A name too
/// long for that loses its last words (the table prints it whole); the figure is kept.
fn two_lines(name: &str, figure: &str, max: usize) -> [String; 2] {
    let mut words = name.split(' ').filter(|w| !w.is_empty()).peekable();
    let mut first = String::new();
    while let Some(w) = words.peek() {
        let len = first.len() + usize::from(!first.is_empty()) + w.len();
        if len > max && !first.is_empty() {
            break;
        }
        if !first.is_empty() {
            first.push(' ');
        }
        first.push_str(w);
        words.next();
    }
    let mut rest: Vec<&str> = words.collect();
    loop {
        let mut second = rest.join(" ");
        if !second.is_empty() {
            second.push(' ');
        }
        second.push_str(figure);
        if second.len() <= max || rest.is_empty() {
            return [first, second];
        }
        rest.pop();
    }
}

/// `aa::render_comparison`'s grid with a label over every cell: the method's name and its
/// RMS error (one line at scale 2 where it fits the tile's width, else two lines at
/// scale 1). The label band's position comes from `aa::comparison_size` for one cell
/// (gap around the tiles, band height), so it follows the library's layout.
fn labelled_comparison(
    reports: &[MethodReport],
    w: u32,
    h: u32,
    zoom: u32,
    columns: u32,
) -> RgbaImage {
    // The library labels cells with the bare name; blank it and label here instead.
    let blank: Vec<MethodReport> = reports
        .iter()
        .map(|r| MethodReport {
            name: String::new(),
            ..r.clone()
        })
        .collect();
    let mut img = aa::render_comparison(&blank, zoom, columns);
    let columns = columns.clamp(1, (reports.len() as u32).max(1));
    let (tw, th) = (w * zoom.max(1), h * zoom.max(1));
    let (cell_w, cell_h) = aa::comparison_size(w, h, 1, zoom, 1);
    let gap = (cell_w - tw) / 2;
    let band = cell_h - 2 * th - 3 * gap;
    let fill = img.get(0, 0).unwrap_or([128, 128, 128, 255]);
    let white = [255, 255, 255, 255];
    for (k, r) in reports.iter().enumerate() {
        let (col, row) = (k as u32 % columns, k as u32 / columns);
        let ox = gap + col * (tw + gap);
        let oy = gap + row * (band + 2 * th + 2 * gap);
        // Drawn into a strip the tile's width, so a label never runs into the next cell.
        let mut strip = RgbaImage::new(tw, band, fill);
        let (name, figure) = label_parts(k, r);
        let one = format!("{name}  {figure}");
        let big = FONT_HEIGHT * 2;
        if text_width(&one, 2) <= tw && band >= big {
            draw_text(&mut strip, 0, i64::from((band - big) / 2), &one, 2, white);
        } else {
            let max = (tw / text_width("x", 1)) as usize;
            let line_h = i64::from(band / 2);
            for (i, line) in two_lines(&name, &figure, max).iter().enumerate() {
                draw_text(&mut strip, 0, 1 + i as i64 * line_h, line, 1, white);
            }
        }
        for y in 0..band {
            for x in 0..tw {
                if let Some(c) = strip.get(i64::from(x), i64::from(y)) {
                    img.put(i64::from(ox + x), i64::from(oy + y), c);
                }
            }
        }
    }
    img
}

fn run(cli: &Cli, ctx: Option<&Context>, w: u32, h: u32) -> Result<()> {
    let scene = aa::test_pattern(w, h);
    let methods = aa::standard_methods(cli.seed);
    let mut reports = aa::compare_methods(&scene, &methods);
    let mut notes = Vec::new();
    let mut graph_report = None;
    match ctx {
        Some(ctx) => {
            let exact = reports[0].image.clone();
            let lp = lavapipe(ctx, &scene, &exact)?;
            let cpu = aa::sample_pattern(&scene, &aa::VULKAN_STANDARD_4X);
            notes.push(compare_msaa(&lp.msaa, &cpu.image));
            notes.push(
                "lavapipe rows: time_ms is the draw pass's GPU time (timestamps); 1x and smooth lines take 1 sample per pixel".to_string(),
            );
            if lp.line_width > 0.0 {
                let segments: Vec<Segment> = scene
                    .polygons
                    .iter()
                    .filter_map(|p| as_segment(p))
                    .collect();
                notes.push(format!(
                    "lavapipe smooth lines: the {} thin lines as RECTANGULAR_SMOOTH lines of width {} (pattern width {}; {}), spokes at 1 sample",
                    segments.len(),
                    algorithms::format_decimal(f64::from(lp.line_width)),
                    algorithms::format_decimal(segments.first().map_or(0.0, |s| s.width)),
                    lp.line_width_why
                ));
            } else {
                notes.push(format!(
                    "lavapipe smooth lines: skipped, {} does not support smoothLines (VK_EXT_line_rasterization)",
                    ctx.info().name
                ));
            }
            reports.extend(lp.rows);
            graph_report = Some(lp.report);
        }
        None => {
            notes.push("lavapipe rows: none in soft mode (no device)".to_string());
            if cli.common.dot.is_some() || cli.common.timings {
                notes.push(
                    "--dot/--timings: no render graph in soft mode (nothing drawn on a device)"
                        .to_string(),
                );
            }
        }
    }
    print!("{}", aa::format_table(&reports));
    for n in &notes {
        println!("{n}");
    }
    if ctx.is_some() {
        println!("{}", line_cells_error(&reports, w, h));
    }
    if let Some(r) = &graph_report {
        app::report_graph(&cli.common, r)?;
    }
    let j = aa::jitter_structure(4, cli.seed);
    println!(
        "jitter structure ({} spp, edge slope 1/23, 256 columns): peak/mean error power regular {:.1}, jittered {:.1} (ratio {:.1}); rms regular {:.4}, jittered {:.4}",
        j.samples_per_pixel,
        j.regular,
        j.jittered,
        j.regular / j.jittered,
        j.regular_rms,
        j.jittered_rms
    );
    let names: Vec<&str> = reports.iter().map(|r| r.name.as_str()).collect();
    println!("tiles (left to right, top to bottom): {}", names.join(", "));
    let (zoom, columns) = aa::comparison_layout(
        w,
        h,
        reports.len() as u32,
        cli.common.width,
        cli.common.height,
    );
    let img = labelled_comparison(&reports, w, h, zoom, columns);
    app::save_png(
        &cli.common.out_path("antialiasing"),
        img.width,
        img.height,
        &img.data,
    )
}

fn main() -> ExitCode {
    app::init_logging();
    let cli: Cli = app::parse();
    let (w, h) = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    // The algorithms run on the CPU either way; without Vulkan only the driver
    // comparison is skipped.
    app::run_with_fallback(
        "antialiasing",
        &cli.common,
        "CPU (textbook algorithms, no Vulkan)",
        |ctx| run(&cli, Some(ctx), w, h),
        || run(&cli, None, w, h),
    )
}
