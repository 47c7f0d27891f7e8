//! `engine`: an explicit Vulkan 1.3 rendering engine on `ash`.
//!
//! The pieces, bottom up:
//! - [`context::Context`] owns the instance, the chosen device, its queue, a command pool
//!   and the `gpu-allocator` allocator, and destroys them in the right order.
//! - [`validation`] routes the Khronos validation layer (with synchronization validation)
//!   through the `log` facade and counts errors and warnings.
//! - [`resources`] holds owning buffer and image wrappers with debug names.
//! - [`shaders`] gives [`shaders::Shader`], the type of the stages every crate embeds from
//!   its own `shaders/` folder at build time, and a runtime compiler with the same options
//!   (resolving `#include` against a root the caller names).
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
//!
//! # A frame, worked through
//!
//! Open a context with validation, make a target, declare one pass that clears it and
//! draws a triangle, and read the pixels back. The graph derives the layout transitions,
//! the barriers and the final copy's synchronization from what the passes declare.
//!
//! ```no_run
//! use engine::graph::{AccessType, ClearValue, ImageDesc, ResourceState};
//! use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
//! use engine::resources::Image;
//! use engine::shaders::ShaderCompiler;
//! use engine::{executor, readback, vk, Context, ContextDesc};
//!
//! # fn main() -> engine::Result<()> {
//! let ctx = Context::new(&ContextDesc::for_tests("worked example"))?;
//! let format = vk::Format::R8G8B8A8_SRGB;
//! let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
//! let target = Image::new(&ctx, "target", ImageDesc::new(format, 64, 64), usage)?;
//!
//! // GLSL compiled at run time with the engine's options (a crate embeds its own shaders
//! // at build time the same way, as `engine::shaders::Shader` constants: see `techniques`).
//! let compiler = ShaderCompiler::new(".")?;
//! let vs = compiler.compile_source("#version 450
//!     void main() { vec2 p[3] = vec2[](vec2(-1, 1), vec2(1, 1), vec2(0, -1));
//!                   gl_Position = vec4(p[gl_VertexIndex], 0, 1); }", "tri.vert".as_ref())?;
//! let fs = compiler.compile_source("#version 450
//!     layout(location = 0) out vec4 c; void main() { c = vec4(1, 0.5, 0, 1); }", "tri.frag".as_ref())?;
//! let pipeline = Pipeline::graphics(&ctx, &GraphicsPipelineDesc::new("tri", &vs, Some(&fs), format))?;
//!
//! let mut graph = executor::Graph::new();
//! let color = graph.import_image("target", &target, ResourceState::UNDEFINED);
//! let mut pass = graph.add_pass("triangle");
//! let color = pass.color_attachment(color, Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0])))?;
//! pass.render(|cmd| {
//!     cmd.bind_graphics_pipeline(&pipeline);
//!     cmd.draw(3, 1, 0, 0);
//!     Ok(())
//! });
//! let _ = color;
//! executor::execute(&ctx, graph, Default::default())?;
//!
//! let layout = ResourceState::of(AccessType::ColorAttachmentWrite).layout;
//! let rgba = readback::read_image(&ctx, &target, layout, 0)?;
//! readback::write_png(std::path::Path::new("triangle.png"), 64, 64, &rgba)?;
//! # Ok(()) }
//! ```
//!
//! Techniques (shadow maps, the Phong pass, sky boxes, cube captures) are functions over
//! such a graph in the `techniques` crate; `docs/architecture.md` shows the crates.

#![warn(missing_docs)]

pub mod binding;
pub mod commands;
pub mod context;
pub mod descriptors;
pub mod drivers;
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
