//! One frame rendered into an offscreen image and read back: what tools, tests and the
//! driver report use to see a technique's pixels without a window.
//!
//! ```no_run
//! # fn f(ctx: &engine::Context, scene: &techniques::VkLitScene,
//! #     phong: &techniques::phong::PhongPass, view: techniques::View) -> anyhow::Result<()> {
//! use techniques::{lit, offscreen::Offscreen};
//! let out = Offscreen::new(ctx, "picture", 320, 180, techniques::phong::COLOR_FORMAT)?;
//! let mut graph = engine::executor::Graph::new();
//! let target = out.target(&mut graph, 1);
//! let image = lit::add_lit_pass(&mut graph, scene, phong, &lit::LitParams::new(target, view),
//!     lit::Shadows::default())?;
//! let rgba: Vec<u8> = out.finish(ctx, graph, image)?;
//! # Ok(()) }
//! ```

use crate::msaa;
use anyhow::{anyhow, Result};
use engine::executor::Graph;
use engine::graph::{
    AccessType, BufferHandle, CompileOptions, ImageDesc, ImageHandle, ResourceState,
};
use engine::resources::{Buffer, Image};
use engine::{readback, vk, Context};

/// Adds a pass `name` to `graph` that copies the single-sample `image` (tightly packed)
/// into the imported host-visible `buffer` and makes the copy visible to the host; the
/// graph derives the layout transition and the draw-to-copy barrier.
pub fn add_readback_pass(
    graph: &mut Graph<'_>,
    name: &str,
    image: ImageHandle,
    buffer: BufferHandle,
) -> Result<()> {
    let mut pass = graph.add_pass(name);
    pass.read(image, AccessType::TransferSrc)?;
    pass.write_buffer(buffer, AccessType::TransferDst)?;
    // The buffer is read by the host after the graph, which the graph cannot see.
    pass.side_effect();
    pass.record(move |cmd| cmd.copy_image_to_buffer(image, buffer.into(), 0));
    Ok(())
}

/// An offscreen colour image and the host-visible buffer it is read back into.
pub struct Offscreen {
    image: Image,
    host: Buffer,
}

impl Offscreen {
    /// A `width` x `height` `format` image (colour attachment, copy source) named `name`.
    pub fn new(
        ctx: &Context,
        name: &str,
        width: u32,
        height: u32,
        format: vk::Format,
    ) -> Result<Offscreen> {
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let image = Image::new(ctx, name, ImageDesc::new(format, width, height), usage)?;
        let host = readback::readback_buffer(ctx, &image)?;
        Ok(Offscreen { image, host })
    }

    /// Imports the image into `graph` (its old contents undefined) and returns it as the
    /// target of a pass with `samples` per pixel.
    pub fn target<'a>(&'a self, graph: &mut Graph<'a>, samples: u32) -> msaa::Target {
        let image = graph.import_image("offscreen", &self.image, ResourceState::UNDEFINED);
        let e = self.image.desc.extent;
        msaa::Target {
            image,
            layer: None,
            format: self.image.desc.format,
            extent: vk::Extent2D {
                width: e.width,
                height: e.height,
            },
            samples,
            depth_format: msaa::DEFAULT_DEPTH_FORMAT,
        }
    }

    /// Reads `image` (the last version of [`Offscreen::target`]'s image) back at the end
    /// of `graph`, runs it once and waits: the image's bytes, rows top to bottom.
    pub fn finish<'a>(
        &'a self,
        ctx: &Context,
        mut graph: Graph<'a>,
        image: ImageHandle,
    ) -> Result<Vec<u8>> {
        let host = graph.import_buffer("offscreen readback", &self.host, ResourceState::UNDEFINED);
        add_readback_pass(&mut graph, "offscreen readback", image, host)?;
        engine::executor::execute(ctx, graph, CompileOptions::default())?;
        Ok(self
            .host
            .mapped()
            .ok_or_else(|| anyhow!("the readback buffer is not mapped"))?
            .to_vec())
    }
}
