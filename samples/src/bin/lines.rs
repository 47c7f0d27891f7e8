//! `lines`: rasterises one line segment with the naive, incremental or Bresenham
//! algorithm (CPU, integer screen space), prints Bresenham's decision-variable trace on
//! request and writes a zoomed picture of the pixel grid with the ideal line drawn over
//! it. See samples/lines/README.md.

use algorithms::lines::{self, Method};
use algorithms::{image::fit_zoom, polygon::parse_point, Pixel};
use anyhow::Result;
use clap::Parser;
use samples::{Backend, CommonArgs, InputError};
use std::process::ExitCode;

/// Draws a line the textbook way and shows which pixels it sets.
#[derive(Parser, Debug)]
#[command(
    about = "Rasterises a line (naive, incremental or Bresenham) and writes a zoomed PNG of the pixel grid"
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
    /// Print Bresenham's trace: a header `x y F`, then `x y F` for every pixel set.
    #[arg(long)]
    trace: bool,
    /// Line algorithm.
    #[arg(long, value_name = "METHOD", default_value = "bresenham")]
    method: String,
}

/// The grid is at most this many cells on a side, so the picture stays readable.
const MAX_CELLS: i64 = 4096;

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

fn run(cli: &Cli, p0: Pixel, p1: Pixel, method: Method) -> Result<()> {
    if cli.trace {
        print!("{}", lines::format_trace(&lines::bresenham_trace(p0, p1)));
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
    let (cols, rows) = lines::grid_dims(p0, p1);
    let zoom = fit_zoom(cols, rows, cli.common.width, cli.common.height);
    let img = lines::render_zoomed(p0, p1, &pixels, zoom);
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
    let (p0, p1, method) = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if cli.common.backend == Backend::Soft {
        // The algorithms run on the CPU either way; soft skips opening Vulkan.
        println!("device: CPU (textbook algorithms, no Vulkan)");
        return samples::finish(Ok((run(&cli, p0, p1, method), None)));
    }
    samples::run_vulkan("lines", &cli.common, |_ctx| run(&cli, p0, p1, method))
}
