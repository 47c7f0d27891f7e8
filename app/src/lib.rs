//! What every sample application shares: the command line contract ([`CommonArgs`],
//! [`parse`]), context creation with the `device:` line, the exit statuses, PNG output
//! and graph reports; the frame driver over both backends ([`frames`], [`scene_app`])
//! and the window with its orbit camera ([`window`]).
//!
//! Exit statuses: 0 success; 1 a runtime failure; 2 bad input (command line, unknown
//! device, no Vulkan); 3 the run finished and wrote its output but the validation layer
//! reported errors or warnings.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod frames;
pub mod lit_sample;
pub mod scene_app;
pub mod window;

use anyhow::Context as _;
use clap::Args;
use engine::context::Validation;
use engine::{Context, ContextDesc, EngineError};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Largest accepted `--width` / `--height`; devices may allow less (checked at image creation).
pub const MAX_DIMENSION: u32 = 16384;

/// Which rasteriser draws the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// Vulkan if a device exists, otherwise the software reference (where the sample has one).
    Auto,
    /// Vulkan only.
    Vulkan,
    /// The software reference rasteriser.
    Soft,
}

/// Options every sample accepts.
#[derive(Debug, Clone, Args)]
pub struct CommonArgs {
    /// Where to write the PNG (default: `<sample>.png`).
    #[arg(long, value_name = "PATH")]
    pub out: Option<PathBuf>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 1280, value_parser = clap::value_parser!(u32).range(1..=MAX_DIMENSION as i64))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 720, value_parser = clap::value_parser!(u32).range(1..=MAX_DIMENSION as i64))]
    pub height: u32,
    /// Pick the Vulkan device whose name contains NAME (case-insensitive), e.g. llvmpipe;
    /// or a driver by its stable name: lavapipe-22, lavapipe-25 or swiftshader (what
    /// scripts/setup.sh made available).
    #[arg(long, value_name = "NAME")]
    pub device: Option<String>,
    /// Enable the Khronos validation layer with synchronization validation; prints
    /// `validation: E errors, W warnings` last and exits 3 if E + W > 0.
    #[arg(long)]
    pub validation: bool,
    /// Write the compiled render graph as Graphviz DOT to PATH.
    #[arg(long, value_name = "PATH")]
    pub dot: Option<PathBuf>,
    /// Print the per-pass GPU and CPU timing table.
    #[arg(long)]
    pub timings: bool,
    /// Rasteriser to use.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
}

impl CommonArgs {
    /// The output path, defaulting to `<sample>.png`.
    pub fn out_path(&self, sample: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("{sample}.png")))
    }

    /// Context options from the command line.
    pub fn context_desc(&self, sample: &str) -> ContextDesc {
        ContextDesc {
            app_name: sample.to_owned(),
            validation: if self.validation {
                Validation::IfAvailable
            } else {
                Validation::Off
            },
            // A driver's stable name selected the driver itself (`parse`): the only one
            // loaded, so any device it offers.
            device_name: self
                .device
                .clone()
                .filter(|d| !engine::drivers::is_driver_name(d)),
            ..ContextDesc::default()
        }
    }
}

/// Parses the command line. Usage errors print one line and exit with status 2;
/// `--help` and `--version` print and exit 0. `--device` naming a driver
/// (`lavapipe-22`, `lavapipe-25`, `swiftshader`: see [`engine::drivers`]) runs the
/// program again with that driver selected, and exits with its status.
pub fn parse<T: clap::Parser>() -> T {
    select_driver();
    match T::try_parse() {
        Ok(t) => t,
        Err(e) => match e.kind() {
            clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                e.exit()
            }
            _ => {
                // One line: clap's first paragraph, its indented continuation lines
                // (e.g. which required argument is missing) joined onto it.
                let text = e.render().to_string();
                let line = text
                    .lines()
                    .take_while(|l| !l.trim().is_empty())
                    .map(str::trim)
                    .collect::<Vec<_>>()
                    .join(" ");
                if line.is_empty() {
                    eprintln!("error: invalid command line");
                } else {
                    eprintln!("{line}");
                }
                std::process::exit(2);
            }
        },
    }
}

/// The driver a Vulkan run without `--device` prefers, when setup made it available.
pub const PREFERRED_DRIVER: &str = "lavapipe-25";

/// The value of `--device` (`--device NAME` or `--device=NAME`) in `args`.
fn device_arg(args: &[std::ffi::OsString]) -> Option<String> {
    let args: Vec<String> = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    args.iter()
        .enumerate()
        .find_map(|(i, a)| match a.strip_prefix("--device") {
            Some("") => args.get(i + 1).cloned(),
            Some(rest) => rest.strip_prefix('=').map(str::to_owned),
            None => None,
        })
}

/// `--device` with a driver's stable name: unless this run already has that driver
/// ([`engine::drivers::SELECTED_ENV`]), runs this executable again with the driver's
/// environment and exits with its status. The loader and the dynamic linker read that
/// environment when the process starts, so it cannot be set from inside. A driver the
/// machine lacks is a usage error (status 2) saying why.
///
/// Without `--device`, a Vulkan run prefers [`PREFERRED_DRIVER`] where setup made it
/// available: it agrees with the reference exactly on every sample, as lavapipe 22 does,
/// and is faster (`samples/tests/driver_matrix.rs`, `scripts/driver-bench.sh`). Where
/// it is missing, the system's driver draws, as before.
fn select_driver() {
    use engine::drivers::{self, DriverError, Drivers};
    let args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if std::env::var_os(drivers::SELECTED_ENV).is_some() {
        // This run was started with a driver (by us, or by a test naming one).
        return;
    }
    let device = device_arg(&args);
    let soft = args.iter().zip(args.iter().skip(1)).any(|(a, b)| {
        (a == "--backend" && b == "soft") || a == "--backend=soft" || b == "--backend=soft"
    });
    let name = match device {
        Some(name) if drivers::is_driver_name(&name) => name,
        // A part of a device's name: the system's drivers, as always.
        Some(_) => return,
        None if soft => return,
        // A device named through the environment, or drivers named for the loader
        // (VK_DRIVER_FILES, VK_ICD_FILENAMES), are the user's choice: keep it.
        None if [
            "VK_DRIVER_FILES",
            "VK_ICD_FILENAMES",
            engine::context::DEVICE_ENV,
        ]
        .iter()
        .any(|k| std::env::var_os(k).is_some()) =>
        {
            return
        }
        None => match Drivers::locate() {
            Ok(Some(list)) if list.available(PREFERRED_DRIVER).is_ok() => {
                PREFERRED_DRIVER.to_string()
            }
            _ => return,
        },
    };
    let driver = match Drivers::locate() {
        Ok(Some(list)) => list.available(&name).cloned(),
        Ok(None) => Err(DriverError::NoList { name: name.clone() }),
        Err(e) => Err(e),
    };
    let driver = driver.unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2);
    });
    let current = std::env::var("LD_LIBRARY_PATH").ok();
    let status = std::env::current_exe()
        .and_then(|exe| {
            std::process::Command::new(exe)
                .args(&args[1..])
                .envs(driver.env(current.as_deref()))
                .status()
        })
        .unwrap_or_else(|e| {
            eprintln!("error: running this program again with driver `{name}`: {e}");
            std::process::exit(1);
        });
    use std::os::unix::process::ExitStatusExt;
    // A driver that kills the process shows as the shell would show it (128 + signal).
    let code = status
        .code()
        .unwrap_or_else(|| 128 + status.signal().unwrap_or(0));
    std::process::exit(code);
}

/// Sets up logging: warnings and errors (including validation messages) to stderr;
/// `RUST_LOG` overrides.
pub fn init_logging() {
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .format_timestamp(None)
        .try_init();
}

/// Whether an error is the user's input (status 2) rather than a runtime failure.
fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain().any(|e| {
        matches!(
            e.downcast_ref::<EngineError>(),
            Some(
                EngineError::DeviceNotFound { .. }
                    | EngineError::LoaderMissing(_)
                    | EngineError::NoUsableDevice { .. }
                    | EngineError::InvalidArgument(_)
                    | EngineError::NoDisplay(_)
                    | EngineError::Graph(_)
            )
        ) || e.downcast_ref::<InputError>().is_some()
    })
}

/// An error in the sample's own inputs (files, option values); maps to status 2.
#[derive(Debug)]
pub struct InputError(pub String);

impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

/// Opens the Vulkan context and prints the device it runs on.
pub fn open_context(args: &CommonArgs, sample: &str) -> anyhow::Result<Context> {
    let ctx = Context::new(&args.context_desc(sample))?;
    print_device(&ctx);
    Ok(ctx)
}

static DEVICE_LINE_TO_STDERR: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Sends the `device:` line to stderr instead of stdout, for modes whose stdout is a
/// machine-checkable format (`--trace`) that must start with its own header.
pub fn device_line_to_stderr() {
    DEVICE_LINE_TO_STDERR.store(true, std::sync::atomic::Ordering::Relaxed);
}

fn say_device(line: &str) {
    if DEVICE_LINE_TO_STDERR.load(std::sync::atomic::Ordering::Relaxed) {
        eprintln!("device: {line}");
    } else {
        println!("device: {line}");
    }
}

pub(crate) fn print_device(ctx: &Context) {
    let info = ctx.info();
    let selected = std::env::var(engine::drivers::SELECTED_ENV)
        .ok()
        .filter(|d| engine::drivers::is_driver_name(d))
        .map_or(String::new(), |d| format!(", {d}"));
    say_device(&format!(
        "{} ({:?}, driver {}{selected})",
        info.name, info.device_type, info.driver
    ));
}

/// Runs `body` on an open context, destroys the context, then prints the validation
/// line (when the layer is on) and maps the outcome to an exit status.
fn run_on(ctx: Context, body: impl FnOnce(&Context) -> anyhow::Result<()>) -> ExitCode {
    let counter = ctx.validation();
    let enabled = ctx.validation_enabled();
    let result = body(&ctx);
    drop(ctx); // leak reports arrive while the device and instance are destroyed
    finish(result, enabled.then(|| counter.counts()))
}

/// Runs a Vulkan sample body with the shared contract: opens the context, runs `body`,
/// destroys everything, then prints the validation line (when `--validation`) and maps
/// the outcome to an exit status.
pub fn run_vulkan(
    sample: &str,
    args: &CommonArgs,
    body: impl FnOnce(&Context) -> anyhow::Result<()>,
) -> ExitCode {
    match open_context(args, sample) {
        Ok(ctx) => run_on(ctx, body),
        Err(e) => report_error(&e),
    }
}

/// Like [`run_vulkan`], for samples the software reference rasteriser can also draw:
/// `--backend soft` draws with `soft` and never touches Vulkan; `--backend auto` falls
/// back to `soft` (and says so) when there is no Vulkan loader or device. `soft_device`
/// names what draws instead, for the `device:` line.
pub fn run_with_fallback(
    sample: &str,
    args: &CommonArgs,
    soft_device: &str,
    vulkan: impl FnOnce(&Context) -> anyhow::Result<()>,
    soft: impl FnOnce() -> anyhow::Result<()>,
) -> ExitCode {
    let run_soft = |soft: Box<dyn FnOnce() -> anyhow::Result<()> + '_>| {
        say_device(soft_device);
        if args.validation {
            eprintln!("note: --validation has no effect without Vulkan (no Vulkan calls are made)");
        }
        finish(soft(), None)
    };
    match args.backend {
        Backend::Soft => run_soft(Box::new(soft)),
        Backend::Vulkan => run_vulkan(sample, args, vulkan),
        Backend::Auto => match Context::new(&args.context_desc(sample)) {
            Ok(ctx) => {
                print_device(&ctx);
                run_on(ctx, vulkan)
            }
            Err(e @ (EngineError::LoaderMissing(_) | EngineError::NoUsableDevice { .. })) => {
                eprintln!("note: {e}; running on {soft_device} instead");
                run_soft(Box::new(soft))
            }
            Err(e) => report_error(&e.into()),
        },
    }
}

/// Maps a sample's result plus validation counts to the exit status, printing the
/// validation line last.
pub fn finish(
    result: anyhow::Result<()>,
    counts: Option<engine::validation::ValidationCounts>,
) -> ExitCode {
    let status = match &result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => report_error(e),
    };
    if let Some(c) = counts {
        println!("{c}");
        if c.total() > 0 && result.is_ok() {
            return ExitCode::from(3);
        }
    }
    status
}

fn report_error(e: &anyhow::Error) -> ExitCode {
    // One line: the error and its causes joined.
    eprintln!("error: {e:#}");
    if is_input_error(e) {
        ExitCode::from(2)
    } else {
        ExitCode::FAILURE
    }
}

/// Writes RGBA8 pixels to `path` atomically and says so.
pub fn save_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> anyhow::Result<()> {
    engine::readback::write_png(path, width, height, rgba)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {} ({width}x{height})", path.display());
    Ok(())
}

/// Handles `--dot` (writes the compiled graph, atomically) and `--timings` (prints the
/// per-pass table) for a graph execution.
pub fn report_graph(
    args: &CommonArgs,
    report: &engine::executor::FrameReport,
) -> anyhow::Result<()> {
    if let Some(path) = &args.dot {
        let tmp = path.with_extension("dot.tmp");
        std::fs::write(&tmp, report.compiled.to_dot())
            .and_then(|()| std::fs::rename(&tmp, path))
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if args.timings {
        println!("{}", report.timings_table());
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Reading a graph image back (the learner samples and the scene frame loops).

/// Adds a pass that copies a single-sample image into a host-visible buffer (the
/// learner samples read each render target back this way).
pub use techniques::offscreen::add_readback_pass;

/// Copies `image`, last written as a colour attachment by a frame loop, into the
/// host-visible `buffer` in a graph of its own, and waits. The frame loops read their
/// image back this way after the last frame, so that every frame's graph is the same
/// (frames after the first then create no objects and allocate nothing).
pub fn read_back_after_frames(
    ctx: &engine::Context,
    image: &engine::resources::Image,
    buffer: &engine::resources::Buffer,
) -> anyhow::Result<()> {
    use engine::graph::{AccessType, ResourceState};
    let mut graph = engine::executor::Graph::new();
    let written = ResourceState::of(AccessType::ColorAttachmentWrite);
    let color = graph.import_image("target", image, written);
    let host = graph.import_buffer("readback", buffer, ResourceState::UNDEFINED);
    add_readback_pass(&mut graph, "readback", color, host)?;
    engine::executor::execute(ctx, graph, engine::graph::CompileOptions::default())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<std::ffi::OsString> {
        a.iter().map(|s| (*s).into()).collect()
    }

    #[test]
    fn the_device_argument_is_found_in_both_spellings() {
        assert_eq!(
            device_arg(&args(&[
                "showcase",
                "--device",
                "swiftshader",
                "--frames",
                "1"
            ])),
            Some("swiftshader".into())
        );
        assert_eq!(
            device_arg(&args(&["showcase", "--device=lavapipe-25"])),
            Some("lavapipe-25".into())
        );
        assert_eq!(device_arg(&args(&["showcase", "--frames", "1"])), None);
        // `--device` last, with no value: clap reports it; nothing is selected here.
        assert_eq!(device_arg(&args(&["showcase", "--device"])), None);
        // Another flag that starts alike is not it.
        assert_eq!(device_arg(&args(&["showcase", "--devices", "x"])), None);
    }
}
