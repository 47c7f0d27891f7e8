//! Render to texture: a scene pass into an offscreen image (a security camera's feed)
//! that a later pass in the same frame samples as one material's base colour. On Vulkan
//! the image stays a graph image, bound per frame through [`crate::phong::LiveTexture`]
//! (the graph orders the passes and transitions the layout); on the reference its
//! resolved bytes become a [`SoftTexture`] ([`soft_feed`]).

use crate::phong::{resolve_srgb, SoftTexture};
use anyhow::Result;
use engine::descriptors::Sampler;
use engine::scene::gpu::TextureUse;
use engine::scene::{Filter, SamplerDesc, Wrap};
use engine::Context;

/// How the screen reads the feed: texel for texel where it can, so NEAREST, clamped,
/// level 0 only (the feed has no mips).
pub const FEED_SAMPLER: SamplerDesc = SamplerDesc {
    mag: Filter::Nearest,
    min: Filter::Nearest,
    mipmap: None,
    wrap_u: Wrap::ClampToEdge,
    wrap_v: Wrap::ClampToEdge,
};

/// [`FEED_SAMPLER`] on the device.
pub fn feed_sampler(ctx: &Context) -> Result<Sampler> {
    Ok(engine::scene::gpu::create_sampler(ctx, &FEED_SAMPLER)?)
}

/// The reference's feed: `target` (an `R8G8B8A8_SRGB` render, any sample count)
/// resolved as lavapipe resolves it and read as an sRGB colour texture with
/// [`FEED_SAMPLER`].
pub fn soft_feed(target: &reference::Target) -> Result<SoftTexture> {
    SoftTexture::new(
        target.width(),
        target.height(),
        &resolve_srgb(target),
        TextureUse::Color,
        &FEED_SAMPLER,
    )
}
