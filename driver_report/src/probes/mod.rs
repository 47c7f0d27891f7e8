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
