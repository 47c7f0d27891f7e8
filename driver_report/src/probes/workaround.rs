//! The engine's driver workarounds, checked on every driver. Each probe does on the
//! device what the workaround avoids, in a process of its own (`--workaround ID`), so a
//! driver that crashes on it fails that probe alone.
//!
//! - `workarounds/unwritten-binding`: the engine writes every binding of a set before it
//!   is bound (`engine::descriptors`), and each Phong variant's set holds only the
//!   bindings its shaders use, because lavapipe 22.3.6 crashed on a bound set with an
//!   unwritten sampler binding. Leaving a binding that no shader of the pipeline uses
//!   unwritten is valid Vulkan: only a statically used descriptor must be valid
//!   (`VUID-vkCmdDraw-None-08114`).

use super::{Finding, ProbeInfo, Target};
use crate::model::{ProbeResult, Verdict};
use anyhow::{anyhow, Context as _, Result};
use engine::descriptors::{Binding, DescriptorSet};
use engine::resources::Buffer;
use engine::{vk, Context};
use probekit::probe::{self, F32X4, H, W};
use std::process::Command;

/// The workaround probes, by the id `--workaround` takes.
pub const ALL: [&str; 1] = [UNWRITTEN];

/// The unwritten-binding probe's id.
pub const UNWRITTEN: &str = "unwritten-binding";

/// The colour the probe's uniform block holds: exact in f32, so every pixel of the float
/// target must be exactly it.
const COLOUR: [f32; 4] = [0.25, 0.5, 0.75, 1.0];

/// How many times the probe's process is run on a device.
const TRIES: usize = 3;

const DESC: &str = "A set whose layout holds a uniform block (binding 0, written, read by \
the fragment shader) and a combined image sampler (binding 1, never written, declared by \
no shader) is bound for a full-screen draw into a 128x64 R32G32B32A32_SFLOAT target. That \
is valid Vulkan: only a statically used descriptor must be valid. lavapipe 22.3.6 crashed \
on such sets, so the engine writes every binding before a set is bound and gives each \
Phong variant only the bindings it uses. Answer: every pixel (0.25, 0.5, 0.75, 1), the \
process alive; each device is tried 3 times, each in a process of its own.";

/// In the probe's own process: the draw, and how many of the pixels are the colour.
pub fn unwritten_binding(ctx: &Context) -> Result<(usize, usize)> {
    let bytes: Vec<u8> = COLOUR.iter().flat_map(|c| c.to_le_bytes()).collect();
    let block = Buffer::with_data(ctx, "colour", &bytes, vk::BufferUsageFlags::UNIFORM_BUFFER)?;
    let set = DescriptorSet::with_kinds(
        ctx,
        "one binding unwritten",
        probe::STAGES,
        &[
            vk::DescriptorType::UNIFORM_BUFFER,
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        ],
    )?;
    set.write(0, Binding::Uniform(&block));
    let out = probe::render_with_set(
        ctx,
        probekit::shaders::PROBE_FULLSCREEN_VERT,
        crate::shaders::REPORT_UNIFORM_FRAG,
        vk::PrimitiveTopology::TRIANGLE_LIST,
        3,
        &[F32X4],
        &set,
        &[],
    )?;
    let texels = probe::floats(&out[0]);
    let right = texels.iter().filter(|t| **t == COLOUR).count();
    Ok((right, (W * H) as usize))
}

/// Runs the workaround probes on `target`.
pub fn run(target: Target<'_>) -> Vec<Finding> {
    let info = ProbeInfo {
        id: format!("workarounds/{UNWRITTEN}"),
        group: "Workarounds".into(),
        description: DESC.into(),
    };
    let name = match target {
        Target::Vulkan { ctx, .. } => ctx.info().name.clone(),
        Target::Reference => {
            return vec![Finding::skipped(
                info,
                &target,
                "the reference has no descriptor sets: this checks drivers",
            )]
        }
    };
    let finding = super::attributed(target, &info.id, || match tries(&name, UNWRITTEN) {
        Ok(result) => Finding {
            probe: info.clone(),
            result: ProbeResult {
                device: target.id().to_owned(),
                ..result
            },
            measured: Vec::new(),
        },
        Err(e) => Finding::skipped(info.clone(), &target, format!("error: {e:#}")),
    });
    vec![finding]
}

/// Runs probe `id` on device `name` [`TRIES`] times, each in a child process: Identical
/// when every pixel is right, Different when some are not, Crash or Flake (with the
/// tries that died) when the process dies.
fn tries(name: &str, id: &str) -> Result<ProbeResult> {
    let exe = std::env::current_exe()?;
    let (mut died, mut counts) = (Vec::new(), None);
    let mut validation = Vec::new();
    for _ in 0..TRIES {
        let o = Command::new(&exe)
            .args(["--workaround", id, "--device", name])
            .output()
            .with_context(|| format!("running {}", exe.display()))?;
        let stdout = String::from_utf8_lossy(&o.stdout);
        for v in stdout
            .lines()
            .filter_map(|l| l.strip_prefix("validation message: "))
        {
            if !validation.iter().any(|x| x == v) {
                validation.push(v.to_owned());
            }
        }
        if o.status.success() || o.status.code() == Some(3) {
            let line = stdout
                .lines()
                .find_map(|l| l.strip_prefix("pixels right: "))
                .ok_or_else(|| anyhow!("the probe's process printed no result: {stdout}"))?;
            let (k, n) = line
                .split_once(" of ")
                .and_then(|(k, n)| Some((k.parse::<usize>().ok()?, n.parse::<usize>().ok()?)))
                .ok_or_else(|| anyhow!("unreadable result `{line}`"))?;
            counts = counts.or(Some((k, n)));
        } else {
            let stderr = String::from_utf8_lossy(&o.stderr);
            let last = stderr
                .trim()
                .lines()
                .last()
                .map_or(String::new(), |l| format!(": {l}"));
            died.push(format!("{}{last}", o.status));
        }
    }
    let rate = format!("{} of {TRIES}", died.len());
    let mut values = vec![("tries that died".to_owned(), rate.clone())];
    let verdict = match counts {
        None => Verdict::Crash(format!(
            "its process died on all {TRIES} tries: {}",
            died[0]
        )),
        Some((k, n)) => {
            values.push(("pixels right".into(), format!("{k} of {n}")));
            let v = if k == n {
                Verdict::Identical
            } else {
                Verdict::Different
            };
            if died.is_empty() {
                v
            } else {
                Verdict::Flake(format!(
                    "its process died on {rate} tries ({}); the first that finished was {}",
                    died[0],
                    v.word()
                ))
            }
        }
    };
    Ok(ProbeResult {
        verdict,
        values,
        validation,
        ..ProbeResult::default()
    })
}
