//! `antialiasing`: computes one test pattern (a star of thin spokes and thin lines at
//! many angles) with exact area coverage and with every sampling method, prints the
//! table of cost and error against the exact answer, and the jitter measurement, and
//! writes a grid picture comparing them. See samples/antialiasing/README.md.

use algorithms::aa;
use anyhow::Result;
use clap::Parser;
use samples::{Backend, CommonArgs, InputError};
use std::process::ExitCode;

/// Compares antialiasing methods on one pattern.
#[derive(Parser, Debug)]
#[command(
    about = "Compares exact coverage, supersampling, weighted, jittered and adaptive sampling on one pattern"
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

fn run(cli: &Cli, w: u32, h: u32) -> Result<()> {
    let scene = aa::test_pattern(w, h);
    let methods = aa::standard_methods(cli.seed);
    let reports = aa::compare_methods(&scene, &methods);
    print!("{}", aa::format_table(&reports));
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
    let img = aa::render_comparison(&reports, zoom, columns);
    samples::save_png(
        &cli.common.out_path("antialiasing"),
        img.width,
        img.height,
        &img.data,
    )
}

fn main() -> ExitCode {
    samples::init_logging();
    let cli: Cli = samples::parse();
    let (w, h) = match inputs(&cli) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if cli.common.backend == Backend::Soft {
        println!("device: CPU (textbook algorithms, no Vulkan)");
        return samples::finish(Ok((run(&cli, w, h), None)));
    }
    samples::run_vulkan("antialiasing", &cli.common, |_ctx| run(&cli, w, h))
}
