//! `engine`: an explicit Vulkan 1.3 rendering engine on `ash`.
//!
//! The pieces, bottom up:
//! - [`context::Context`] owns the instance, the chosen device, its queue, a command pool
//!   and the `gpu-allocator` allocator, and destroys them in the right order.
//! - [`validation`] routes the Khronos validation layer (with synchronization validation)
//!   through the `log` facade and counts errors and warnings.
//! - [`resources`] holds owning buffer and image wrappers with debug names.
//! - [`shaders`] gives the SPIR-V compiled from `shaders/` at build time, and a runtime
//!   compiler with the same options.
//! - [`pipeline`] builds graphics pipelines for dynamic rendering, and compute pipelines.
//! - [`binding`] checks what a pass binds against what its shaders declare, with tokens
//!   only a declared access gives.
//! - [`descriptors`] owns descriptor sets (all bindings written up front) and samplers.
//! - [`reflect`] reads descriptor bindings and push constants from SPIR-V, so set layouts
//!   and binding checks come from the shaders.
//! - [`one_shot`] records work outside the graph (uploads, probes) through safe methods
//!   ([`Context::one_shot`]).
//! - [`readback`] copies images to the host and writes PNG files atomically.
//! - [`graph`] is the render graph: declared passes, derived barriers and layouts;
//!   [`executor`] runs it on the device.
//! - [`swapchain`] opens the path to the screen: window surfaces, swapchains, present
//!   modes.
//! - [`scene`] holds scenes on the host (meshes, materials, textures, a node hierarchy,
//!   cameras, lights) and loads them from glTF 2.0 files.

#![warn(missing_docs)]

pub mod binding;
pub mod commands;
pub mod context;
pub mod descriptors;
pub mod error;
pub mod executor;
pub mod graph;
pub mod one_shot;
pub mod pipeline;
pub mod readback;
pub mod reflect;
pub mod renderer;
pub mod resources;
pub mod scene;
pub mod shaders;
pub mod swapchain;
pub mod sync;
pub mod validation;

pub use ash;
pub use ash::vk;
pub use context::{Context, ContextDesc, DeviceInfo, ObjectCounts, ObjectKind};
pub use error::{EngineError, Result};
pub use glam;
pub use raw_window_handle;
pub use swapchain::{Acquire, AcquiredImage, PresentMode, PresentOutcome, Surface, Swapchain};
pub use winit;
