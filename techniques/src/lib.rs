//! Rendering techniques as library units.
//!
//! A frame is a few calls, each taking the render graph, the scene and its parameters and
//! returning what the next call takes (see [`lit`] for both halves side by side):
//!
//! ```no_run
//! # fn frame<'a>(graph: &mut engine::executor::Graph<'a>, scene: &'a techniques::VkLitScene,
//! #     phong: &'a techniques::phong::PhongPass, target: techniques::msaa::Target,
//! #     view: techniques::View) -> anyhow::Result<()> {
//! use techniques::{lit, shadow};
//! let map = shadow::add_spot_shadow(graph, scene, &shadow::ShadowParams::default())?;
//! let shadows = lit::Shadows { map_2d: Some(&map), cube: None };
//! lit::add_lit_pass(graph, scene, phong, &lit::LitParams::new(target, view), shadows)?;
//! # Ok(()) }
//! ```
//!
//! `examples/game.rs` is a whole game loop (glTF level, spot shadow, sky box, 4x MSAA, in
//! a window) on these calls. Each module owns one technique on both
//! backends: its Vulkan half (pipelines, descriptor layouts, the passes it adds to a
//! render graph) and its software-reference twin (the Rust transcription of its shaders,
//! run on the `reference` rasteriser), side by side, with the uniform blocks both read.
//!
//! - [`phong`]: the Blinn-Phong scene pass and its effects (2D and cube shadow maps,
//!   environment reflections, light maps): [`phong::PhongPass`] / [`phong::VkScene`] on
//!   Vulkan, [`phong::SoftScene`] on the reference, twins in [`phong::twin`] and
//!   [`phong::fx`], blocks in [`phong::uniforms`].
//! - [`lit`]: a lit scene on each backend ([`VkLitScene`], [`SoftLitScene`]) and the lit
//!   pass in one call ([`lit::add_lit_pass`], [`lit::draw_lit_soft`]).
//! - [`shadow`]: shadow maps for spot and directional lights (2D) and point lights
//!   (cube) in one call each ([`shadow::add_spot_shadow`], [`shadow::add_point_shadow`],
//!   twins [`shadow::spot_shadow_soft`], ...), with [`shadow::ShadowParams`] (size,
//!   format, bias, PCF, filter) and their documented defaults.
//! - [`msaa`]: the multisampled target resolved at the end of its pass, and the
//!   reference's sRGB resolve.
//! - [`offscreen`]: one frame into an offscreen image, read back (tools, the report).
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
pub mod lit;
pub mod msaa;
pub mod offscreen;
pub mod phong;
pub mod render_to_texture;
pub mod shaders;
pub mod shadow;
pub mod sky;
pub mod sphere_map;
pub mod srgb;
pub mod view;

pub use lit::{LitScene, SoftLitScene, VkLitScene};
pub use view::{SceneLight, View};
