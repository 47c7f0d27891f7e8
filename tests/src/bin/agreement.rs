//! `agreement`: draws a generated case or a glTF model on lavapipe and on the reference
//! rasteriser and compares them sample by sample.
//!
//! ```text
//! agreement --list
//! agreement --case NAME --seed S --count N --msaa 1|4 [--width W --height H] [--diff PATH]
//! agreement --gltf PATH [--msaa 1|4] [--width W --height H] [--diff PATH]
//! agreement --bench [--count N] [--width W --height H]
//! ```
//!
//! The last line is `mismatched: M of P pixels` (pixels where any sample's coverage
//! count differs). Exit status: 0 agreement, 1 M > 0, 2 bad input (one-line error),
//! 3 a runtime failure (no Vulkan device, a failed Vulkan call), 4 validation messages
//! with `--validation`.

#![forbid(unsafe_code)]

use anyhow::Context as _;
use clap::Parser;
use engine::context::Validation;
use engine::{Context, ContextDesc};
use integration::agree::{explain, pin_lavapipe_cpu, Harness, Passes, Report};
use integration::scene::Msaa;
use integration::{bench, cases, compare, gltf_scene};
use std::path::PathBuf;
use std::process::ExitCode;

/// Compare lavapipe with the reference rasteriser, sample by sample.
#[derive(Debug, Parser)]
#[command(name = "agreement", version)]
struct Cli {
    /// Print the case family names, one per line, and nothing else.
    #[arg(long, conflicts_with_all = ["case", "gltf", "bench"])]
    list: bool,
    /// Case family to generate (see --list).
    #[arg(long, value_name = "NAME", conflicts_with_all = ["gltf", "bench"])]
    case: Option<String>,
    /// A .gltf or .glb file to draw (bind pose, automatic camera).
    #[arg(long, value_name = "PATH", conflicts_with = "bench")]
    gltf: Option<PathBuf>,
    /// Time the reference and lavapipe on the same triangles and print the ratios.
    #[arg(long)]
    bench: bool,
    /// Seed of the case generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of triangles to generate.
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u64).range(0..=10_000_000))]
    count: u64,
    /// Samples per pixel: 1 or 4.
    #[arg(long, default_value_t = 1, value_parser = parse_msaa)]
    msaa: u32,
    /// Target width in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=4096))]
    width: u32,
    /// Target height in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=4096))]
    height: u32,
    /// Write a difference image (PNG) of the interpolated-colour pass to PATH.
    #[arg(long, value_name = "PATH")]
    diff: Option<PathBuf>,
    /// For up to N coverage mismatches, find and print the triangle responsible.
    #[arg(long, value_name = "N", default_value_t = 0)]
    explain: usize,
    /// Enable the Khronos validation layer; exit 4 if it reports anything.
    #[arg(long)]
    validation: bool,
}

fn parse_msaa(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n @ (1 | 4)) => Ok(n),
        _ => Err(format!("'{s}' is not a supported sample count (1 or 4)")),
    }
}

/// A failure with the exit status it maps to.
struct Failure {
    status: u8,
    message: String,
}

fn bad_input(message: impl Into<String>) -> Failure {
    Failure {
        status: 2,
        message: message.into(),
    }
}

fn runtime(e: anyhow::Error) -> Failure {
    // `{:#}` joins the context chain on one line.
    Failure {
        status: 3,
        message: format!("{e:#}"),
    }
}

fn main() -> ExitCode {
    // Before anything else (and before any Vulkan call): llvmpipe reads these once.
    let cpu = pin_lavapipe_cpu();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e)
            if matches!(
                e.kind(),
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion
            ) =>
        {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            let text = e.to_string();
            let first = text
                .lines()
                .next()
                .unwrap_or("bad command line")
                .trim_start_matches("error: ");
            eprintln!("error: {first}");
            return ExitCode::from(2);
        }
    };
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    if cli.list {
        for name in cases::list() {
            println!("{name}");
        }
        return ExitCode::SUCCESS;
    }
    match run(&cli, &cpu) {
        Ok(status) => ExitCode::from(status),
        Err(f) => {
            eprintln!("error: {}", f.message.replace('\n', " "));
            ExitCode::from(f.status)
        }
    }
}

fn run(cli: &Cli, cpu: &str) -> Result<u8, Failure> {
    let msaa = Msaa::from_count(cli.msaa).ok_or_else(|| bad_input("--msaa must be 1 or 4"))?;
    // Validate the input before starting Vulkan, so bad input is cheap and exits 2.
    enum Work {
        Case(cases::Case, String),
        Gltf(gltf_scene::Model),
        Bench,
    }
    let work = if let Some(name) = &cli.case {
        let count = cli.count as usize;
        let case =
            cases::generate(name, cli.seed, count, cli.width, cli.height).ok_or_else(|| {
                bad_input(format!(
                    "unknown case '{name}' (known: {})",
                    cases::list().join(", ")
                ))
            })?;
        Work::Case(
            case,
            format!("case {name}, seed {}, {} triangles", cli.seed, count),
        )
    } else if let Some(path) = &cli.gltf {
        let model =
            gltf_scene::load(path).map_err(|e| bad_input(format!("{}: {e}", path.display())))?;
        Work::Gltf(model)
    } else if cli.bench {
        Work::Bench
    } else {
        return Err(bad_input(
            "nothing to do: give --list, --case NAME, --gltf PATH or --bench",
        ));
    };

    let desc = ContextDesc {
        app_name: "agreement".into(),
        validation: if cli.validation {
            Validation::Required
        } else {
            Validation::Off
        },
        // The reference follows lavapipe's rules, so lavapipe is the default device even
        // on a machine with a GPU; ENGINE_DEVICE compares another driver against them.
        device_name: Some(
            std::env::var(engine::context::DEVICE_ENV)
                .ok()
                .filter(|s| !s.is_empty())
                .unwrap_or_else(|| engine::context::LAVAPIPE_DEVICE.into()),
        ),
        ..ContextDesc::default()
    };
    let ctx = Context::new(&desc)
        .context("creating the Vulkan context")
        .map_err(runtime)?;
    let counter = ctx.validation();
    println!("device: {} [{}], {cpu}", ctx.info().name, ctx.info().driver);

    let status = match work {
        Work::Bench => {
            let rows =
                bench::run(&ctx, cli.width, cli.height, cli.count as usize).map_err(runtime)?;
            println!("{}", bench::table(&rows));
            0
        }
        Work::Case(case, what) => {
            println!(
                "{what}, {}x{}, {}x MSAA",
                cli.width,
                cli.height,
                msaa.count()
            );
            if let Some(vp) = case.viewport {
                println!("viewport: {vp:?}");
            }
            if let Some(s) = case.scissor {
                println!("scissor: {s:?}");
            }
            compare_and_print(&ctx, &case, cli, msaa)?
        }
        Work::Gltf(model) => {
            let case = model.case(cli.width, cli.height);
            println!(
                "glTF {}: {} triangles from {} primitives, {}x{}, {}x MSAA",
                model.name,
                case.triangles.len(),
                model.primitives,
                cli.width,
                cli.height,
                msaa.count()
            );
            compare_and_print(&ctx, &case, cli, msaa)?
        }
    };
    drop(ctx);
    let counts = counter.counts();
    if cli.validation {
        eprintln!("{counts}");
        if counts.total() > 0 {
            return Ok(4);
        }
    }
    Ok(status)
}

fn compare_and_print(
    ctx: &Context,
    case: &cases::Case,
    cli: &Cli,
    msaa: Msaa,
) -> Result<u8, Failure> {
    let (w, h, diff) = (cli.width, cli.height, cli.diff.as_ref());
    let mut harness = Harness::new(ctx);
    let mut report = Report::new(w, h);
    harness
        .run(case, w, h, msaa, Passes::ALL, &mut report)
        .map_err(runtime)?;
    if let (Some(path), Some((e, g))) = (diff, &report.last_smooth) {
        let img = compare::diff_image(&report.coverage, e, g);
        compare::write_png(&img, path)
            .map_err(|e| runtime(anyhow::anyhow!("writing {}: {e}", path.display())))?;
        println!("difference image: {}", path.display());
    }
    if cli.explain > 0 {
        for c in explain(&mut harness, case, w, h, msaa, &report, cli.explain).map_err(runtime)? {
            println!("culprit: {c}");
        }
    }
    println!("{}", report.summary());
    Ok(if report.coverage.mismatched_pixels() > 0 {
        1
    } else {
        0
    })
}
