//! Safe one-shot work outside the render graph: uploads, readbacks, probes and
//! measurements that record one command buffer, submit it and wait.
//!
//! [`Context::one_shot`] hands the closure a [`OneShot`], whose methods mirror the
//! `vkCmd*` calls (`copy_buffer_to_image` is `vkCmdCopyBufferToImage`, ...) but take
//! borrowed engine objects instead of raw handles. Every object is borrowed for `'r`, a
//! lifetime that outlives the whole call, so nothing recorded can be dropped before the
//! submission has finished (an object made inside the closure cannot be recorded: it
//! does not live long enough). Draw calls exist only on [`OneShotRender`], inside
//! [`OneShot::render`], which begins and ends the rendering scope itself, so scopes stay
//! balanced; transfers and dispatches are errors inside one.
//!
//! Barriers are written out by the caller ([`ImageBarrier`], plain
//! [`vk::MemoryBarrier2`]) as before: the graph derives them for frames, but one-shot
//! work is where learners and probes state them. The validation layer checks layouts,
//! ranges and sizes, as it does for [`Commands`](crate::commands::Commands).
//!
//! ```no_run
//! # use engine::{vk, Context};
//! # use engine::one_shot::ImageBarrier;
//! # use engine::resources::{Buffer, Image};
//! # fn f(ctx: &Context, staging: &Buffer, texture: &Image, regions: &[vk::BufferImageCopy])
//! #     -> engine::Result<()> {
//! // Upload texels and leave the texture ready for sampling: the barriers spelled out
//! // (`OneShot::upload_for_sampling` records the same three commands).
//! ctx.one_shot("upload", |cmd| {
//!     let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
//!     let copy = (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE);
//!     let sample = (
//!         vk::PipelineStageFlags2::FRAGMENT_SHADER,
//!         vk::AccessFlags2::SHADER_SAMPLED_READ,
//!     );
//!     let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
//!     cmd.image_barriers(&[ImageBarrier::new(texture, none, copy, vk::ImageLayout::UNDEFINED, dst)]);
//!     cmd.copy_buffer_to_image(staging, texture, dst, regions)?;
//!     let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
//!     cmd.image_barriers(&[ImageBarrier::new(texture, copy, sample, dst, read)]);
//!     Ok(())
//! })
//! # }
//! ```

use crate::context::{Context, Shared};
use crate::descriptors::DescriptorSet;
use crate::error::{EngineError, Result};
use crate::pipeline::Pipeline;
use crate::readback;
use crate::resources::{Buffer, Image};
use ash::vk;
use std::marker::PhantomData;
use std::sync::Arc;

/// A stage and access mask: one side of a barrier.
pub type Scope = (vk::PipelineStageFlags2, vk::AccessFlags2);

/// An image memory barrier (with a layout transition) on an engine image.
#[derive(Clone, Copy)]
pub struct ImageBarrier<'r> {
    /// The image.
    pub image: &'r Image,
    /// What must finish first.
    pub src: Scope,
    /// What waits.
    pub dst: Scope,
    /// The layout before (`UNDEFINED` discards the contents).
    pub old_layout: vk::ImageLayout,
    /// The layout after.
    pub new_layout: vk::ImageLayout,
    /// The subresources ([`Image::full_range`] from [`ImageBarrier::new`]).
    pub range: vk::ImageSubresourceRange,
}

impl<'r> ImageBarrier<'r> {
    /// A barrier over every subresource of `image`.
    pub fn new(
        image: &'r Image,
        src: Scope,
        dst: Scope,
        old_layout: vk::ImageLayout,
        new_layout: vk::ImageLayout,
    ) -> Self {
        Self {
            image,
            src,
            dst,
            old_layout,
            new_layout,
            range: image.full_range(),
        }
    }

    /// The same barrier over `range` only.
    pub fn range(self, range: vk::ImageSubresourceRange) -> Self {
        Self { range, ..self }
    }

    fn to_vk(self) -> vk::ImageMemoryBarrier2<'static> {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(self.src.0)
            .src_access_mask(self.src.1)
            .dst_stage_mask(self.dst.0)
            .dst_access_mask(self.dst.1)
            .old_layout(self.old_layout)
            .new_layout(self.new_layout)
            .image(self.image.raw)
            .subresource_range(self.range)
    }
}

/// One attachment of [`Rendering`]: an engine image (through its whole-image view).
#[derive(Clone, Copy)]
pub struct Attachment<'r> {
    /// The image.
    pub image: &'r Image,
    /// Its layout during rendering.
    pub layout: vk::ImageLayout,
    /// `CLEAR` (with `clear`), `LOAD` or `DONT_CARE`.
    pub load_op: vk::AttachmentLoadOp,
    /// `STORE` or `DONT_CARE`.
    pub store_op: vk::AttachmentStoreOp,
    /// The clear value for `CLEAR`.
    pub clear: vk::ClearValue,
    /// A multisample resolve: the single-sampled image, the mode and its layout.
    pub resolve: Option<(&'r Image, vk::ResolveModeFlags, vk::ImageLayout)>,
}

impl<'r> Attachment<'r> {
    /// An attachment cleared to `clear` and stored, in `layout`.
    pub fn cleared(image: &'r Image, layout: vk::ImageLayout, clear: vk::ClearValue) -> Self {
        Self {
            image,
            layout,
            load_op: vk::AttachmentLoadOp::CLEAR,
            store_op: vk::AttachmentStoreOp::STORE,
            clear,
            resolve: None,
        }
    }

    /// The same attachment, resolved into `target` with `mode`.
    pub fn resolve(
        self,
        target: &'r Image,
        mode: vk::ResolveModeFlags,
        layout: vk::ImageLayout,
    ) -> Self {
        Self {
            resolve: Some((target, mode, layout)),
            ..self
        }
    }

    fn to_vk(self) -> vk::RenderingAttachmentInfo<'static> {
        let mut a = vk::RenderingAttachmentInfo::default()
            .image_view(self.image.view)
            .image_layout(self.layout)
            .load_op(self.load_op)
            .store_op(self.store_op)
            .clear_value(self.clear);
        if let Some((target, mode, layout)) = self.resolve {
            a = a
                .resolve_mode(mode)
                .resolve_image_view(target.view)
                .resolve_image_layout(layout);
        }
        a
    }
}

/// A dynamic-rendering scope ([`OneShot::render`]): the render area from the origin and
/// the attachments (none at all is allowed).
#[derive(Clone, Default)]
pub struct Rendering<'r> {
    /// The render area's size (from offset 0, 0).
    pub extent: vk::Extent2D,
    /// Colour attachments, by location.
    pub color: Vec<Attachment<'r>>,
    /// The depth attachment.
    pub depth: Option<Attachment<'r>>,
}

/// Records one-shot work through safe methods; see the module docs.
pub struct OneShot<'r> {
    shared: Arc<Shared>,
    cmd: vk::CommandBuffer,
    rendering: bool,
    /// Invariant in `'r`: the recorded objects must outlive the submission.
    _objects: PhantomData<fn(&'r ()) -> &'r ()>,
}

impl<'r> OneShot<'r> {
    fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    fn outside_rendering(&self, call: &str) -> Result<()> {
        if self.rendering {
            return Err(EngineError::InvalidArgument(format!(
                "one-shot work: {call} is not allowed inside a rendering scope"
            )));
        }
        Ok(())
    }

    /// `vkCmdPipelineBarrier2` with global memory barriers and image barriers.
    pub fn pipeline_barrier(
        &mut self,
        memory: &[vk::MemoryBarrier2<'_>],
        images: &[ImageBarrier<'r>],
    ) {
        let images: Vec<_> = images.iter().map(|b| b.to_vk()).collect();
        let info = vk::DependencyInfo::default()
            .memory_barriers(memory)
            .image_memory_barriers(&images);
        // SAFETY: the images outlive the submission ('r); the layer checks the rest.
        unsafe { self.device().cmd_pipeline_barrier2(self.cmd, &info) };
    }

    /// [`OneShot::pipeline_barrier`] with image barriers only.
    pub fn image_barriers(&mut self, images: &[ImageBarrier<'r>]) {
        self.pipeline_barrier(&[], images);
    }

    /// [`OneShot::pipeline_barrier`] with global memory barriers only.
    pub fn memory_barriers(&mut self, memory: &[vk::MemoryBarrier2<'_>]) {
        self.pipeline_barrier(memory, &[]);
    }

    /// `vkCmdCopyBufferToImage` (`dst` in `layout`).
    pub fn copy_buffer_to_image(
        &mut self,
        src: &'r Buffer,
        dst: &'r Image,
        layout: vk::ImageLayout,
        regions: &[vk::BufferImageCopy],
    ) -> Result<()> {
        self.outside_rendering("vkCmdCopyBufferToImage")?;
        // SAFETY: outside rendering; both objects outlive the submission.
        unsafe {
            self.device()
                .cmd_copy_buffer_to_image(self.cmd, src.raw, dst.raw, layout, regions)
        };
        Ok(())
    }

    /// The usual upload: `image` from undefined to `TRANSFER_DST_OPTIMAL`, `regions` of
    /// `staging` copied in, then `SHADER_READ_ONLY_OPTIMAL` for fragment-shader sampling
    /// (what was in the image before is discarded).
    pub fn upload_for_sampling(
        &mut self,
        staging: &'r Buffer,
        image: &'r Image,
        regions: &[vk::BufferImageCopy],
    ) -> Result<()> {
        let none = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
        let copy = (
            vk::PipelineStageFlags2::COPY,
            vk::AccessFlags2::TRANSFER_WRITE,
        );
        let sample = (
            vk::PipelineStageFlags2::FRAGMENT_SHADER,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
        );
        let dst = vk::ImageLayout::TRANSFER_DST_OPTIMAL;
        let read = vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL;
        self.image_barriers(&[ImageBarrier::new(
            image,
            none,
            copy,
            vk::ImageLayout::UNDEFINED,
            dst,
        )]);
        self.copy_buffer_to_image(staging, image, dst, regions)?;
        self.image_barriers(&[ImageBarrier::new(image, copy, sample, dst, read)]);
        Ok(())
    }

    /// `vkCmdCopyImageToBuffer` (`src` in `layout`).
    pub fn copy_image_to_buffer(
        &mut self,
        src: &'r Image,
        layout: vk::ImageLayout,
        dst: &'r Buffer,
        regions: &[vk::BufferImageCopy],
    ) -> Result<()> {
        self.outside_rendering("vkCmdCopyImageToBuffer")?;
        // SAFETY: outside rendering; both objects outlive the submission.
        unsafe {
            self.device()
                .cmd_copy_image_to_buffer(self.cmd, src.raw, layout, dst.raw, regions)
        };
        Ok(())
    }

    /// `vkCmdCopyBuffer`.
    pub fn copy_buffer(
        &mut self,
        src: &'r Buffer,
        dst: &'r Buffer,
        regions: &[vk::BufferCopy],
    ) -> Result<()> {
        self.outside_rendering("vkCmdCopyBuffer")?;
        // SAFETY: outside rendering; both buffers outlive the submission.
        unsafe {
            self.device()
                .cmd_copy_buffer(self.cmd, src.raw, dst.raw, regions)
        };
        Ok(())
    }

    /// `vkCmdFillBuffer`: `size` bytes (or `vk::WHOLE_SIZE`) of `dst` from `offset`.
    pub fn fill_buffer(
        &mut self,
        dst: &'r Buffer,
        offset: u64,
        size: u64,
        value: u32,
    ) -> Result<()> {
        self.outside_rendering("vkCmdFillBuffer")?;
        // SAFETY: outside rendering; the buffer outlives the submission.
        unsafe {
            self.device()
                .cmd_fill_buffer(self.cmd, dst.raw, offset, size, value)
        };
        Ok(())
    }

    /// A readback: copies mip 0 / `layer` of `image` (in `TRANSFER_SRC_OPTIMAL`) tightly
    /// packed into `buffer` and makes it visible to the host (what
    /// [`readback::read_image`] records). A depth/stencil image gives its depth aspect.
    pub fn read_back(&mut self, image: &'r Image, layer: u32, buffer: &'r Buffer) -> Result<()> {
        self.outside_rendering("vkCmdCopyImageToBuffer")?;
        let mut aspect = image.desc.aspect();
        if aspect.contains(vk::ImageAspectFlags::DEPTH) {
            aspect = vk::ImageAspectFlags::DEPTH; // one aspect per copy region
        }
        // SAFETY: recording, outside rendering; both objects outlive the submission; the
        // layer checks the layout and the buffer's size.
        unsafe {
            readback::record_copy_raw(
                self.device(),
                self.cmd,
                image.raw,
                aspect,
                image.desc.extent,
                layer,
                buffer.raw,
            )
        };
        Ok(())
    }

    /// `vkCmdBindPipeline` at the pipeline's bind point (graphics or compute).
    pub fn bind_pipeline(&mut self, pipeline: &'r Pipeline) {
        // SAFETY: the pipeline outlives the submission.
        unsafe {
            self.device()
                .cmd_bind_pipeline(self.cmd, pipeline.bind_point(), pipeline.raw)
        };
    }

    /// `vkCmdBindDescriptorSets`: `set` at `index` of `pipeline`'s layout.
    pub fn bind_descriptor_set(
        &mut self,
        pipeline: &'r Pipeline,
        index: u32,
        set: &'r DescriptorSet,
    ) {
        // SAFETY: the set and the layout outlive the submission.
        unsafe {
            self.device().cmd_bind_descriptor_sets(
                self.cmd,
                pipeline.bind_point(),
                pipeline.layout,
                index,
                &[set.set],
                &[],
            )
        };
    }

    /// `vkCmdPushConstants` with raw bytes; an error unless `pipeline`'s ranges cover
    /// them for `stages` as Vulkan requires.
    pub fn push_constant_bytes(
        &mut self,
        pipeline: &'r Pipeline,
        stages: vk::ShaderStageFlags,
        offset: u32,
        bytes: &[u8],
    ) -> Result<()> {
        if !pipeline.push_fits(stages, offset, bytes.len() as u32) {
            return Err(EngineError::InvalidArgument(format!(
                "one-shot work: {} push-constant bytes at offset {offset} for {stages:?} do not match the ranges of pipeline `{}`",
                bytes.len(),
                pipeline.name()
            )));
        }
        // SAFETY: the layout outlives the submission; the ranges cover the bytes.
        unsafe {
            self.device()
                .cmd_push_constants(self.cmd, pipeline.layout, stages, offset, bytes)
        };
        Ok(())
    }

    /// [`OneShot::push_constant_bytes`] with a plain-data value.
    pub fn push_constants<T: bytemuck::Pod>(
        &mut self,
        pipeline: &'r Pipeline,
        stages: vk::ShaderStageFlags,
        offset: u32,
        value: &T,
    ) -> Result<()> {
        self.push_constant_bytes(pipeline, stages, offset, bytemuck::bytes_of(value))
    }

    /// `vkCmdDispatch`; an error inside a rendering scope.
    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) -> Result<()> {
        self.outside_rendering("vkCmdDispatch")?;
        // SAFETY: outside rendering; the bound pipeline is checked by the layer.
        unsafe { self.device().cmd_dispatch(self.cmd, x, y, z) };
        Ok(())
    }

    /// Begins dynamic rendering with `rendering`, records `f` (which gets the draw calls),
    /// and ends the scope, also when `f` fails. The viewport and scissor are left to `f`.
    pub fn render(
        &mut self,
        rendering: &Rendering<'r>,
        f: impl FnOnce(&mut OneShotRender<'_, 'r>) -> Result<()>,
    ) -> Result<()> {
        self.outside_rendering("vkCmdBeginRendering")?;
        let color: Vec<_> = rendering.color.iter().map(|a| a.to_vk()).collect();
        let depth = rendering.depth.map(|a| a.to_vk());
        let mut info = vk::RenderingInfo::default()
            .render_area(vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: rendering.extent,
            })
            .layer_count(1)
            .color_attachments(&color);
        if let Some(d) = &depth {
            info = info.depth_attachment(d);
        }
        // SAFETY: the attachments outlive the submission; the scope is ended below.
        unsafe { self.device().cmd_begin_rendering(self.cmd, &info) };
        self.rendering = true;
        let result = f(&mut OneShotRender { inner: self });
        self.rendering = false;
        // SAFETY: ends the scope begun above.
        unsafe { self.device().cmd_end_rendering(self.cmd) };
        result
    }
}

/// [`OneShot`] inside a rendering scope: adds the state and draw calls.
pub struct OneShotRender<'a, 'r> {
    inner: &'a mut OneShot<'r>,
}

impl<'r> std::ops::Deref for OneShotRender<'_, 'r> {
    type Target = OneShot<'r>;
    fn deref(&self) -> &OneShot<'r> {
        self.inner
    }
}

impl<'r> std::ops::DerefMut for OneShotRender<'_, 'r> {
    fn deref_mut(&mut self) -> &mut OneShot<'r> {
        self.inner
    }
}

impl<'r> OneShotRender<'_, 'r> {
    /// `vkCmdSetViewport` (viewport 0).
    pub fn set_viewport(&mut self, viewport: vk::Viewport) {
        // SAFETY: dynamic state; no object is referenced.
        unsafe { self.device().cmd_set_viewport(self.cmd, 0, &[viewport]) };
    }

    /// `vkCmdSetScissor` (scissor 0).
    pub fn set_scissor(&mut self, scissor: vk::Rect2D) {
        // SAFETY: dynamic state.
        unsafe { self.device().cmd_set_scissor(self.cmd, 0, &[scissor]) };
    }

    /// The viewport (depth 0 to 1) and scissor covering `extent` from the origin.
    pub fn set_full_viewport(&mut self, extent: vk::Extent2D) {
        self.set_viewport(vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: extent.width as f32,
            height: extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        });
        self.set_scissor(vk::Rect2D {
            offset: vk::Offset2D { x: 0, y: 0 },
            extent,
        });
    }

    /// `vkCmdSetDepthBias` (the pipeline must have depth bias enabled and dynamic).
    pub fn set_depth_bias(&mut self, constant: f32, clamp: f32, slope: f32) {
        // SAFETY: dynamic state.
        unsafe {
            self.device()
                .cmd_set_depth_bias(self.cmd, constant, clamp, slope)
        };
    }

    /// `vkCmdBindVertexBuffers` from binding `first`: `(buffer, offset)` pairs.
    pub fn bind_vertex_buffers(&mut self, first: u32, buffers: &[(&'r Buffer, u64)]) {
        let raw: Vec<_> = buffers.iter().map(|(b, _)| b.raw).collect();
        let offsets: Vec<_> = buffers.iter().map(|&(_, o)| o).collect();
        // SAFETY: the buffers outlive the submission.
        unsafe {
            self.device()
                .cmd_bind_vertex_buffers(self.cmd, first, &raw, &offsets)
        };
    }

    /// `vkCmdDraw`.
    pub fn draw(&mut self, vertices: u32, instances: u32, first_vertex: u32, first_instance: u32) {
        // SAFETY: inside the rendering scope; the bound state is checked by the layer.
        unsafe {
            self.device()
                .cmd_draw(self.cmd, vertices, instances, first_vertex, first_instance)
        };
    }
}

impl Context {
    /// Records `f` into a fresh command buffer, submits it and waits
    /// ([`Context::submit_and_wait`]), with safe recording ([`OneShot`]). Objects `f`
    /// records are borrowed for `'r`, which outlives this call, so they stay alive until
    /// the work has finished.
    pub fn one_shot<'r, T>(
        &'r self,
        name: &str,
        f: impl FnOnce(&mut OneShot<'r>) -> Result<T>,
    ) -> Result<T> {
        self.submit_and_wait(name, |cmd| {
            f(&mut OneShot {
                shared: self.shared().clone(),
                cmd,
                rendering: false,
                _objects: PhantomData,
            })
        })
    }

    /// Records `f` like [`Context::one_shot`] but never submits: the command buffer is
    /// freed after recording. For checks of what the validation layer says about a
    /// recording (a deliberately invalid one never reaches the driver).
    pub fn record_only<'r, T>(
        &'r self,
        name: &str,
        f: impl FnOnce(&mut OneShot<'r>) -> Result<T>,
    ) -> Result<T> {
        let cmd = self.allocate_command_buffer(name)?;
        let device = self.device();
        // SAFETY: a freshly allocated command buffer in the initial state.
        let begun =
            unsafe { device.begin_command_buffer(cmd, &vk::CommandBufferBeginInfo::default()) }
                .map_err(EngineError::vk("vkBeginCommandBuffer"));
        let value = begun.and_then(|()| {
            let value = f(&mut OneShot {
                shared: self.shared().clone(),
                cmd,
                rendering: false,
                _objects: PhantomData,
            });
            // SAFETY: ends the recording begun above; its result does not matter, the
            // buffer is freed unsubmitted.
            let _ = unsafe { device.end_command_buffer(cmd) };
            value
        });
        self.free_command_buffer(cmd);
        value
    }

    /// The format's properties on the context's device
    /// (`vkGetPhysicalDeviceFormatProperties`).
    pub fn format_properties(&self, format: vk::Format) -> vk::FormatProperties {
        // SAFETY: the physical device belongs to the context's live instance.
        unsafe {
            self.instance()
                .get_physical_device_format_properties(self.physical_device(), format)
        }
    }

    /// The format's optimal-tiling features as `VkFormatProperties3` reports them (the
    /// 64-bit flags, with the depth-compare and storage-without-format bits).
    pub fn optimal_tiling_features2(&self, format: vk::Format) -> vk::FormatFeatureFlags2 {
        let mut p3 = vk::FormatProperties3::default();
        let mut p2 = vk::FormatProperties2::default().push_next(&mut p3);
        // SAFETY: valid physical device of this instance; p2 and p3 outlive the call.
        unsafe {
            self.instance().get_physical_device_format_properties2(
                self.physical_device(),
                format,
                &mut p2,
            )
        };
        p3.optimal_tiling_features
    }
}
