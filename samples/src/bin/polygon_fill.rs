//! `polygon_fill`: fills a simple polygon with integer vertices by the scanline algorithm
//! (edge table and active edge list), checks it against the per-pixel crossing test,
//! prints the trace on request and writes a zoomed picture. See
//! samples/polygon_fill/README.md.

use algorithms::image::fit_zoom;
use algorithms::polygon::{self, parse_polygon};
use algorithms::Pixel;
use anyhow::{bail, Result};
use clap::Parser;
use samples::{Backend, CommonArgs, InputError};
use std::process::ExitCode;

/// Fills a polygon the textbook way and shows which pixels it sets.
#[derive(Parser, Debug)]
#[command(
    about = "Fills a polygon by the scanline algorithm and writes a zoomed PNG of the pixel grid"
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
    /// Print the edge table, then for every scanline the active edge list and the spans.
    #[arg(long)]
    trace: bool,
}

/// The bounding box is at most this many pixels on a side (the crossing-test check
/// visits every pixel of it).
const MAX_CELLS: i64 = 4096;

fn inputs(cli: &Cli) -> Result<Vec<Pixel>, InputError> {
    let poly = parse_polygon(&cli.polygon).map_err(|e| InputError(format!("--polygon: {e}")))?;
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

fn run(cli: &Cli, poly: &[Pixel]) -> Result<()> {
    let trace = polygon::scanline_fill_trace(poly);
    if cli.trace {
        print!("{}", polygon::format_trace(&trace));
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
    let (cols, rows) = polygon::grid_dims(poly);
    let zoom = fit_zoom(cols, rows, cli.common.width, cli.common.height);
    let img = polygon::render_zoomed(poly, &pixels, zoom);
    samples::save_png(
        &cli.common.out_path("polygon_fill"),
        img.width,
        img.height,
        &img.data,
    )
}

fn main() -> ExitCode {
    samples::init_logging();
    let cli: Cli = samples::parse();
    let poly = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if cli.common.backend == Backend::Soft {
        println!("device: CPU (textbook algorithms, no Vulkan)");
        return samples::finish(Ok((run(&cli, &poly), None)));
    }
    samples::run_vulkan("polygon_fill", &cli.common, |_ctx| run(&cli, &poly))
}
