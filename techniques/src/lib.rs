//! Rendering techniques as library units. Each module owns one technique on both
//! backends: its Vulkan half (pipelines, descriptor layouts, the passes it adds to a
//! render graph) and its software-reference twin (the Rust transcription of its shaders,
//! run on the `reference` rasteriser), side by side, with the uniform blocks both read.
//!
//! - [`phong`]: the Blinn-Phong scene pass and its effects (2D and cube shadow maps,
//!   environment reflections, light maps): [`phong::PhongPass`] / [`phong::VkScene`] on
//!   Vulkan, [`phong::SoftScene`] on the reference, twins in [`phong::twin`] and
//!   [`phong::fx`], blocks in [`phong::uniforms`].
//! - [`shadow`]: shadow maps for spot and directional lights (2D) and point lights
//!   (cube), with their bias and PCF parameters.
//! - [`cube_capture`]: environment cube maps captured from a point (six face passes).
//! - [`render_to_texture`]: an offscreen scene pass sampled later in the frame.
//! - [`sky`]: the sky box (procedural cube map, drawn behind the scene).
//! - [`sphere_map`]: the sphere-map (matcap-style environment) shader twins.
//! - [`view`]: cameras and placed lights shared by all of them.
//! - [`shaders`]: the techniques' GLSL (`techniques/shaders/`), compiled at build time and
//!   embedded as typed constants ([`shaders::PHONG_VERT`], ...).
//! - [`srgb`]: the sRGB transfer functions an `_SRGB` texture or target applies.
//!
//! Formats, sizes, sample counts and biases are parameters; the documented defaults
//! ([`phong::COLOR_FORMAT`], [`phong::DEPTH_FORMAT`], [`shadow::Bias`], ...) are what the
//! samples and their committed gallery images use.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cube_capture;
pub mod phong;
pub mod render_to_texture;
pub mod shaders;
pub mod shadow;
pub mod sky;
pub mod sphere_map;
pub mod srgb;
pub mod view;

pub use view::{SceneLight, View};
