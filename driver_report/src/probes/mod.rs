//! The probes. Each module's `run` renders its experiments on one [`Target`] (a Vulkan
//! device or the software reference) and returns one [`Finding`] per probe: the result
//! against the probe's known answer, and the properties it measured.
//!
//! A probe that cannot run on a target (a missing format, feature or extension) returns
//! a finding with [`Verdict::Skipped`] and the reason: it is counted and shown, never
//! silently left out.

use crate::model::{ProbeResult, Verdict};
use engine::Context;

pub mod depth;
pub mod measure;
pub mod pictures;
pub mod seams;
pub mod technique;
pub mod workaround;

/// Where a probe runs.
#[derive(Clone, Copy)]
pub enum Target<'a> {
    /// A Vulkan device (validation on), known in the report as `id`.
    Vulkan {
        /// The device's context.
        ctx: &'a Context,
        /// Its [`crate::model::Device::id`].
        id: &'a str,
    },
    /// The software reference rasteriser (device id `reference`).
    Reference,
}

impl Target<'_> {
    /// The device id results are filed under.
    pub fn id(&self) -> &str {
        match self {
            Target::Vulkan { id, .. } => id,
            Target::Reference => "reference",
        }
    }
}

/// A probe's identity.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProbeInfo {
    /// Unique key, e.g. `measure/subpixel-bits`.
    pub id: String,
    /// Group heading (Triangles and MSAA, Lines and points, Depth, Texturing, Shading,
    /// Techniques).
    pub group: String,
    /// What it renders and what the right answer is.
    pub description: String,
}

/// One probe's outcome on one target.
#[derive(Debug, Clone)]
pub struct Finding {
    /// Which probe.
    pub probe: ProbeInfo,
    /// Its result (`device` set to the target's id).
    pub result: ProbeResult,
    /// Properties it measured, `(Vulkan property name, measured value)`, for the
    /// reported-against-measured table (e.g. `("subPixelPrecisionBits", "8")`).
    pub measured: Vec<(String, String)>,
}

/// The VUID (or synchronization-validation hazard name) a validation message names, or
/// "(no VUID)".
pub fn vuid(message: &str) -> String {
    message
        .split(|c: char| c.is_whitespace() || c == '"' || c == '\'' || c == ']' || c == '[')
        .find(|w| w.starts_with("VUID-") || w.starts_with("SYNC-"))
        .unwrap_or("(no VUID)")
        .to_owned()
}

/// Which probes a device's worker runs, and whether it says which one it is in: what
/// lets the report attribute a worker's crash to the probe it died in and run the rest
/// again without it, as deqp-runner does with a test list.
#[derive(Debug, Clone, Default)]
pub struct WorkerPlan {
    /// Print `probe start: ID` to standard error, flushed, before each probe.
    pub announce: bool,
    /// Probes not to run (they crashed an earlier run of this worker).
    pub skip: Vec<String>,
    /// If set, the only probes to run.
    pub only: Option<Vec<String>>,
}

/// The reason a probe left out by the [`WorkerPlan`] is skipped with.
pub const NOT_IN_PLAN: &str = "not run by this worker (its plan leaves it out)";

static PLAN: std::sync::OnceLock<WorkerPlan> = std::sync::OnceLock::new();

/// Sets this process's [`WorkerPlan`] (once; the device worker calls it first).
pub fn set_worker_plan(plan: WorkerPlan) {
    let _ = PLAN.set(plan);
}

/// Runs one probe, `id`, on `target` and files under its result the validation messages
/// that arrived while it ran, by VUID, so that the report shows each message beside the
/// probe that caused it. The counter keeps the first 32 messages' texts; any beyond are
/// counted. A probe the [`WorkerPlan`] leaves out is skipped with [`NOT_IN_PLAN`].
pub fn attributed(target: Target<'_>, id: &str, run: impl FnOnce() -> Finding) -> Finding {
    let Target::Vulkan { ctx, .. } = target else {
        return run();
    };
    if let Some(plan) = PLAN.get() {
        let left_out = plan.skip.iter().any(|s| s == id)
            || plan
                .only
                .as_ref()
                .is_some_and(|o| !o.iter().any(|s| s == id));
        if left_out {
            let info = ProbeInfo {
                id: id.to_owned(),
                group: String::new(),
                description: String::new(),
            };
            return Finding::skipped(info, &target, NOT_IN_PLAN);
        }
        if plan.announce {
            use std::io::Write as _;
            let mut err = std::io::stderr().lock();
            let _ = writeln!(err, "probe start: {id}");
            let _ = err.flush();
        }
    }
    let counter = ctx.validation();
    let (count, kept) = (counter.counts().total(), counter.messages().len());
    let mut f = run();
    let new = counter.counts().total().saturating_sub(count);
    if new > 0 {
        let texts = counter.messages();
        let mut vuids: Vec<String> = texts
            .get(kept..)
            .unwrap_or(&[])
            .iter()
            .map(|m| vuid(m))
            .collect();
        let missing = new.saturating_sub(vuids.len() as u64);
        if missing > 0 {
            vuids.push(format!("{missing} more (texts not kept)"));
        }
        f.result.validation.extend(vuids);
    }
    f
}

impl Finding {
    /// A finding for a probe that could not run on `target`.
    pub fn skipped(probe: ProbeInfo, target: &Target<'_>, why: impl Into<String>) -> Finding {
        Finding {
            probe,
            result: ProbeResult {
                device: target.id().to_owned(),
                verdict: Verdict::Skipped(why.into()),
                ..ProbeResult::default()
            },
            measured: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn probe(id: &str) -> ProbeInfo {
        ProbeInfo {
            id: id.into(),
            group: "test".into(),
            description: String::new(),
        }
    }

    /// A deliberately invalid draw (no pipeline bound; recorded, never submitted) inside
    /// the second of three probes: its message is filed under that probe alone, by
    /// VUID.
    #[test]
    fn a_validation_message_is_filed_under_the_probe_that_caused_it() {
        let ctx = engine::Context::new(&engine::ContextDesc::for_lavapipe_tests("attributed"))
            .expect("a lavapipe context with validation (needs mesa-vulkan-drivers)");
        let target = Target::Vulkan {
            ctx: &ctx,
            id: "llvmpipe",
        };
        let clean = |id: &str| Finding::skipped(probe(id), &target, "nothing to do");
        let first = attributed(target, "first", || clean("first"));
        let second = attributed(target, "second", || {
            probekit::probe::record_invalid_draw(&ctx).unwrap();
            clean("second")
        });
        let third = attributed(target, "third", || clean("third"));
        assert_eq!(first.result.validation, Vec::<String>::new());
        assert_eq!(third.result.validation, Vec::<String>::new());
        assert!(!second.result.validation.is_empty());
        for v in &second.result.validation {
            assert!(v.starts_with("VUID-vkCmdDraw-"), "{v}");
        }
        assert_eq!(
            ctx.validation().counts().total(),
            second.result.validation.len() as u64
        );
        // The reference has no validation layer: nothing is filed.
        let r = attributed(Target::Reference, "reference", || clean("reference"));
        assert!(r.result.validation.is_empty());
    }

    #[test]
    fn vuids_are_found_in_the_layers_message_formats() {
        assert_eq!(
            vuid("Validation Error: [ VUID-vkCmdDraw-None-08606 ] Object 0: handle = 0x1"),
            "VUID-vkCmdDraw-None-08606"
        );
        assert_eq!(
            vuid("Validation Error: [ SYNC-HAZARD-WRITE-AFTER-READ ] Object 0"),
            "SYNC-HAZARD-WRITE-AFTER-READ"
        );
        assert_eq!(vuid("no id here"), "(no VUID)");
    }
}
