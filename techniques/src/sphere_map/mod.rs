//! Sphere mapping: reflections looked up in one 2D image of a mirrored sphere
//! (`techniques/shaders/envmap.*`), built from a cube map. The Vulkan pipelines are made
//! from [`crate::shaders::ENVMAP_VERT`] and [`crate::shaders::ENVMAP_FRAG`]; [`twin`]
//! holds their Rust twins for the reference rasteriser.

pub mod twin;
