//! Typed errors of graph declaration and compilation.

use ash::vk;

use super::access::AccessType;

/// Everything that can go wrong while declaring or compiling a render graph.
///
/// Every variant names the pass and the resource involved (by their declared names) so a
/// message points straight at the offending line of declaration code.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    /// A handle older than the resource's newest version was read or written. Versioned
    /// handles make "read the result of the pass that runs later" impossible to express;
    /// using an old handle is almost always a forgotten `let x = pass.write(x, ..)?`.
    #[error("pass `{pass}` uses stale version v{used} of `{resource}` (newest is v{current})")]
    StaleVersion {
        /// Pass that used the stale handle.
        pass: String,
        /// Resource the handle refers to.
        resource: String,
        /// Version carried by the handle.
        used: u32,
        /// Newest version of the resource.
        current: u32,
    },
    /// A transient resource (or one of its subresources) was read before any pass wrote it:
    /// its contents would be undefined.
    #[error("pass `{pass}` reads `{resource}` ({detail}) but nothing wrote it before")]
    ReadBeforeWrite {
        /// Reading pass.
        pass: String,
        /// Resource read.
        resource: String,
        /// Which subresource, for per-mip/per-layer reads.
        detail: String,
    },
    /// The dependency graph has a cycle. Versioned handles make this impossible through
    /// the public API; compile still checks, since a silent hang or wrong order is worse.
    #[error("dependency cycle through pass `{pass}` (via resource `{resource}`)")]
    Cycle {
        /// A pass on the cycle.
        pass: String,
        /// A resource carried by one of the cycle's edges.
        resource: String,
    },
    /// Attachments of one pass must share one render area.
    #[error(
        "pass `{pass}`: attachment `{resource}` is {found:?} but the pass renders at {expected:?}"
    )]
    ExtentMismatch {
        /// Pass with the mismatching attachments.
        pass: String,
        /// The attachment that differs from the first attachment of the pass.
        resource: String,
        /// Extent (and layer count) of the pass's first attachment.
        expected: (u32, u32, u32),
        /// Extent (and layer count) of `resource` at the used mip level.
        found: (u32, u32, u32),
    },
    /// The device cannot use the resource's format the way the pass declares.
    #[error(
        "pass `{pass}`: format {format:?} of `{resource}` cannot serve {access:?} (needs {needed:?})"
    )]
    UnsupportedFormat {
        /// Pass declaring the access.
        pass: String,
        /// Resource with the unsuitable format.
        resource: String,
        /// The format.
        format: vk::Format,
        /// The declared access.
        access: AccessType,
        /// Format features (optimal tiling) the access needs.
        needed: vk::FormatFeatureFlags2,
    },
    /// The device does not support the sample count for this use.
    #[error(
        "pass `{pass}`: `{resource}` uses {samples:?}, which the device does not support here"
    )]
    UnsupportedSampleCount {
        /// Pass declaring the access.
        pass: String,
        /// Resource with the unsupported sample count.
        resource: String,
        /// The sample count.
        samples: vk::SampleCountFlags,
    },
    /// A multi-stage declaration named no stage, or a stage the graph does not track.
    #[error(
        "pass `{pass}`: `{resource}` is declared for {stages}; give one or more of the vertex, fragment and compute stages"
    )]
    UnsupportedStages {
        /// Pass declaring the access.
        pass: String,
        /// Resource accessed.
        resource: String,
        /// The stages given, in words (`no stage`, `geometry`).
        stages: String,
    },
    /// The access does not make sense for this resource (e.g. a buffer as colour attachment,
    /// two depth attachments in one pass).
    #[error("pass `{pass}`: {access:?} on `{resource}` is invalid: {reason}")]
    InvalidAccess {
        /// Pass declaring the access.
        pass: String,
        /// Resource accessed.
        resource: String,
        /// The declared access.
        access: AccessType,
        /// What is wrong.
        reason: &'static str,
    },
    /// A subresource range lies outside the image, or is unsuitable for the access.
    #[error("pass `{pass}`: range {range} of `{resource}` is invalid: {reason}")]
    InvalidRange {
        /// Pass declaring the access.
        pass: String,
        /// Resource accessed.
        resource: String,
        /// The range as written, for the message.
        range: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// An MSAA resolve whose source and destination do not match.
    #[error("pass `{pass}`: resolve into `{resource}` is invalid: {reason}")]
    InvalidResolve {
        /// Pass declaring the resolve.
        pass: String,
        /// Resolve destination.
        resource: String,
        /// What is wrong.
        reason: &'static str,
    },
    /// An imported resource lacks a usage flag that one of its accesses needs.
    #[error("pass `{pass}`: imported `{resource}` lacks usage {missing} needed for {access:?}")]
    MissingUsage {
        /// Pass declaring the access.
        pass: String,
        /// The imported resource.
        resource: String,
        /// The declared access.
        access: AccessType,
        /// The missing flag(s), e.g. `SAMPLED`.
        missing: String,
    },
    /// The device cannot resolve depth with the declared mode.
    #[error("pass `{pass}`: depth resolve into `{resource}` with {mode:?} is not supported (supported: {supported:?})")]
    UnsupportedResolveMode {
        /// Pass declaring the resolve.
        pass: String,
        /// Resolve destination.
        resource: String,
        /// The declared mode.
        mode: vk::ResolveModeFlags,
        /// `supportedDepthResolveModes` of the device.
        supported: vk::ResolveModeFlags,
    },
    /// A pass that records draws has no colour or depth attachment (no rendering scope).
    #[error("pass `{pass}` draws but declares no colour or depth attachment")]
    DrawsWithoutAttachments {
        /// The pass.
        pass: String,
    },
    /// A compile option names a pass that is not scheduled (unknown or culled).
    #[error("compile option names pass `{0}`, which is not scheduled (unknown or culled)")]
    UnknownPass(String),
    /// A handle that does not belong to this graph (e.g. from another graph).
    #[error("pass `{pass}` uses a handle to resource #{id}, which this graph does not have")]
    UnknownResource {
        /// Pass using the handle.
        pass: String,
        /// Raw resource index of the handle.
        id: u32,
    },
    /// A resource description that cannot be created (zero extent, zero mips, ...).
    #[error("resource `{resource}` (first used by pass `{pass}`) is invalid: {reason}")]
    InvalidDescription {
        /// First pass using it, or `<none>`.
        pass: String,
        /// The resource.
        resource: String,
        /// What is wrong.
        reason: &'static str,
    },
}
