//! The render graph: declared passes, derived barriers and layouts, culling, aliasing.
//!
//! A frame is declared as passes that name what they read and write, each with an
//! [`AccessType`] (which fixes stage, access mask, layout and usage) and a subresource
//! range. Handles are versioned: every write returns a new handle, and using an outdated
//! one is an error, so the data flow is explicit and acyclic by construction.
//!
//! [`compile`] (or [`RenderGraph::compile`]) turns the declaration, plus [`DeviceCaps`] and
//! a [`MemoryModel`], into a [`CompiledGraph`]: pure data (schedule, culled passes, one
//! barrier batch per pass, rendering info with load/store ops, memory plan with aliasing)
//! that needs no device and is testable as such. Record callbacks stay in the
//! [`RenderGraph`]; execution takes them with [`RenderGraph::take_record`] while walking
//! the schedule (see [`CompiledGraph`] for the exact recipe).
//!
//! [`CompiledGraph::to_dot`] and [`CompiledGraph::barrier_dump`] show what was derived.

mod access;
mod barrier;
mod builder;
mod caps;
mod compile;
mod error;
mod inspect;
mod memory;
mod resource;

#[cfg(test)]
mod tests;

pub use access::{AccessInfo, AccessType, ResourceState, ShaderStage};
pub use barrier::{BarrierBatch, BufferBarrier, ImageBarrier, MemoryBarrier};
pub use builder::{
    AccessDecl, GraphDecl, Import, PassBuilder, PassDecl, RecordFn, RenderGraph, ResourceDecl,
    ResourceKind,
};
pub use caps::{DeviceCaps, MemoryModel, MemoryRequirements, SimpleMemoryModel};
pub use compile::{
    compile, AttachmentInfo, CompileOptions, CompiledGraph, PassInfo, RenderingInfo, ResolveTarget,
    ResourceInfo, ScheduledPass,
};
pub use error::GraphError;
pub use memory::{Allocation, HeapKind, HeapPlan, MemoryPlan};
pub use resource::{
    format_aspect, format_texel_size, BufferDesc, BufferHandle, ClearValue, ExternalId, ImageDesc,
    ImageHandle, ImportedBuffer, ImportedImage, PassId, ResourceId, SubresourceRange,
};
