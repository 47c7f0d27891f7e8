//! The shading side that both backends share.
//!
//! - [`uniforms`]: the Phong pass's uniform blocks and push constants as `#[repr(C)]`
//!   structs laid out like `shaders/phong.glsl` (std140 / std430), so the CPU fills one
//!   value that the Vulkan backend uploads and the software backend reads.
//! - [`phong`]: the Rust twins of `shaders/phong.vert` and `shaders/phong.frag`, line for
//!   line, run on the reference rasteriser.
//! - [`fx`]: the Phong pass's effects (shadow maps, environment reflections, light
//!   maps): their uniform block and the twins of `shaders/phong_fx.glsl`.
//! - [`skybox`]: the twins of `shaders/skybox.vert` and `shaders/skybox.frag`.
//! - [`srgb`]: the sRGB transfer functions an `_SRGB` texture or target applies.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod envmap;
pub mod fx;
pub mod phong;
pub mod skybox;
pub mod srgb;
pub mod uniforms;

pub use uniforms::{DrawPush, FrameData, LightData, MaterialData, MAX_LIGHTS};
