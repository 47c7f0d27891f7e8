//! `host-info`: where the tests run. Prints, one `key<TAB>value` line each, the CPU
//! model, its `rsqrtps` signature (the instruction lavapipe's sRGB store is built on,
//! so exactness claims name it), which recorded CPUs share it, the lavapipe device and
//! the validation layer's version.
//!
//! ```text
//! host-info             # all of it (scripts/test.sh prints this before the tests)
//! host-info --gallery   # docs/gallery-cpu.txt: the CPU family the gallery was rendered on
//! host-info --record DIR  # records this CPU as tests/fixtures/cpu/ holds CPUs:
//!                         # rsqrtps.txt, lavapipe-srgb-store.txt (196,608 stores measured
//!                         # on the live lavapipe) and a README naming the CPU
//! ```
//!
//! Exit status 0, or 2 with a one-line error on a bad argument. A missing Vulkan device
//! is printed as such, not an error: the CPU lines stand on their own.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use engine::context::Validation;
use engine::{Context, ContextDesc};
use integration::cpu::{recording_roots, recordings_under, CpuRecording, HostCpu};
use reference::cpu::{HostRsqrt, RsqrtSignature, RsqrtWidth};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let gallery = match args.as_slice() {
        [] => false,
        [a] if a == "--gallery" => true,
        [a, dir] if a == "--record" => {
            return match record(std::path::Path::new(dir)) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: {e:#}");
                    ExitCode::from(3)
                }
            };
        }
        _ => {
            eprintln!("error: usage: host-info [--gallery | --record DIR]");
            return ExitCode::from(2);
        }
    };
    let cpu = HostCpu::detect();
    let rsqrt = match (HostRsqrt::detect(), RsqrtSignature::host()) {
        (Some(h), Some(sig)) => format!(
            "{sig} ({})",
            match h.width() {
                RsqrtWidth::Avx256 => "256-bit vrsqrtps, as llvmpipe at 256-bit vectors",
                RsqrtWidth::Sse128 => "128-bit rsqrtps",
            }
        ),
        _ => "none: this host has no rsqrtps (lavapipe's sRGB store takes its square-root branch)"
            .to_owned(),
    };
    let device = device_line();
    if gallery {
        println!("# The CPU family lavapipe rendered the gallery images on, written by");
        println!("# scripts/render-images.sh (host-info --gallery). samples/tests/gallery.rs");
        println!("# compares exactly where the host's rsqrtps signature is this one, and allows");
        println!(
            "# one step per sRGB store (the srgb_stores column of docs/gallery.tsv) elsewhere."
        );
        println!("cpu\t{}", cpu.describe());
        println!("rsqrtps\t{rsqrt}");
        println!("lavapipe\t{}", device.0);
        return ExitCode::SUCCESS;
    }
    println!("cpu\t{}", cpu.describe());
    println!("rsqrtps\t{rsqrt}");
    println!("recordings\t{}", recordings_line());
    println!("lavapipe\t{}", device.0);
    println!("validation layer\t{}", device.1);
    ExitCode::SUCCESS
}

/// The lavapipe device and the validation layer, or why there is none.
fn device_line() -> (String, String) {
    let desc = ContextDesc {
        validation: Validation::IfAvailable,
        ..ContextDesc::for_lavapipe_tests("host-info")
    };
    match Context::new(&desc) {
        Ok(ctx) => {
            let i = ctx.info();
            let v = i.api_version;
            let device = format!(
                "{} [{}], Vulkan {}.{}.{}",
                i.name,
                i.driver,
                engine::vk::api_version_major(v),
                engine::vk::api_version_minor(v),
                engine::vk::api_version_patch(v)
            );
            let layer = ctx.validation_layer_version().map_or_else(
                || "not installed (package vulkan-validationlayers)".to_owned(),
                |v| format!("VK_LAYER_KHRONOS_validation {v}"),
            );
            (device, layer)
        }
        Err(e) => (format!("none ({e})"), "unknown (no device)".to_owned()),
    }
}

/// Which recorded CPUs share the host's `rsqrtps`.
fn recordings_line() -> String {
    let Some(host) = RsqrtSignature::host() else {
        return "not compared (no rsqrtps)".to_owned();
    };
    let (shared, project) = recording_roots();
    let mut out = Vec::new();
    for root in shared.iter().chain(std::iter::once(&project)) {
        for dir in recordings_under(root).unwrap_or_default() {
            match CpuRecording::load(&dir) {
                Ok(rec) => out.push(format!(
                    "{} ({})",
                    rec.name(),
                    if RsqrtSignature::of(&rec.rsqrt) == host {
                        "this host's family"
                    } else {
                        "another family"
                    }
                )),
                Err(e) => out.push(format!("{}: {e:#}", dir.display())),
            }
        }
    }
    if out.is_empty() {
        "none found".to_owned()
    } else {
        out.join(", ")
    }
}

/// Records this CPU into `dir`: its `rsqrtps` table, lavapipe's sRGB stores for the
/// 196,608-input sweep, and a README. Every file is written whole or not at all.
fn record(dir: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let host = HostRsqrt::detect().context("this host has no rsqrtps: nothing to record")?;
    let cpu = HostCpu::detect();
    let ctx = Context::new(&ContextDesc::for_lavapipe_tests("host-info record"))
        .context("creating a lavapipe context")?;
    let info = ctx.info();
    anyhow::ensure!(
        info.is_lavapipe(),
        "the device is {}, not lavapipe",
        info.name
    );
    let inputs = integration::cpu::srgb_sweep_inputs();
    let codes = integration::probe::srgb_store(&ctx, &inputs).context("the sRGB store probe")?;
    let device = format!("{} [{}]", info.name, info.driver);
    drop(ctx);
    let sig = RsqrtSignature::of(&host);
    let who = format!(
        "{} {} family {} model {}",
        cpu.model_name, cpu.vendor, cpu.family, cpu.model
    );
    let table = reference::cpu::RecordedRsqrt::record(&host)
        .context("recording rsqrtps")?
        .to_text(&[&format!(
            "rsqrtps on {who}: input bits, result bits ({sig})."
        )]);
    let stores = integration::cpu::SrgbStoreRecording {
        stores: inputs
            .iter()
            .zip(&codes)
            .map(|(x, c)| (x.to_bits(), c[0]))
            .collect(),
    }
    .to_text(&[
        &format!("lavapipe ({device}) on {who}:"),
        "a float written to an R8G8B8A8_SRGB colour attachment (input bits) and the red code stored.",
        "Inputs: every 1024th bit pattern from 0x33800000 (2^-24) up to 1.0.",
    ]);
    let readme = format!(
        "# Recorded CPU behaviour: {who}\n\n\
         Recorded by `host-info --record` (tests/src/bin/host_info.rs) on {} with\n\
         {device}.\n\n\
         - `rsqrtps.txt`: the host's `rsqrtps` ({sig}): for x in [1, 4), 8,192 lines\n  \
           of `input_bits result_bits`, or the word `exact` for a correctly rounded 1/sqrt.\n\
         - `lavapipe-srgb-store.txt`: 196,608 lines of `input_bits code`, what lavapipe stored\n  \
           to an `R8G8B8A8_SRGB` attachment for every 1024th bit pattern from 2^-24 to 1.0.\n\n\
         `tests/tests/cpu_recordings.rs` checks that Mesa's closed form with this `rsqrtps`\n\
         reproduces every store.\n",
        cpu.describe()
    );
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    for (name, text) in [
        ("rsqrtps.txt", table),
        ("lavapipe-srgb-store.txt", stores),
        ("README.md", readme),
    ] {
        let path = dir.join(name);
        let tmp = dir.join(format!(".{name}.tmp"));
        std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, &path).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
