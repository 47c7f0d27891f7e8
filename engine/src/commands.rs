//! Safe pass recording: what a pass's callback records through.
//!
//! Each method issues the `vkCmd*` its name mirrors (`bind_graphics_pipeline` is
//! `vkCmdBindPipeline`, `draw_indexed` is `vkCmdDrawIndexed`, ...) so learners still see
//! the Vulkan call, but it takes borrowed engine objects (so the borrow checker keeps them
//! alive while the graph that records them exists) and graph handles (resolved to the real
//! objects, with an error naming the pass and the resource when the pass did not declare
//! them). Objects in flight are safe to drop: every owning wrapper waits for submitted
//! work before destroying its object.
//!
//! [`Commands`] is what every pass gets. [`RenderCommands`], handed to passes declared
//! with [`Pass::render`](crate::renderer::Pass::render), adds the draw calls: they only
//! exist inside a rendering scope, so only passes with attachments can call them.

use crate::binding::{
    access_words, check_set, set_words, BindError, DeclaredToken, ShaderBind, TokenOrigin,
};
use crate::context::Shared;
use crate::descriptors::{DescriptorSet, DescriptorSetLayout, Sampler, StaticSet};
use crate::error::{EngineError, Result};
use crate::graph::{
    format_aspect, AccessType, BufferHandle, ImageHandle, PassId, SubresourceRange,
};
use crate::pipeline::Pipeline;
use crate::renderer::FrameState;
use crate::resources::{Buffer, Image};
use ash::vk;
use std::cell::RefCell;
use std::ops::{Deref, DerefMut};
use std::rc::Rc;
use std::sync::Arc;

/// One declared access of the recording pass, as the renderer resolved it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DeclaredAccess {
    pub resource: u32,
    pub access: AccessType,
    pub range: SubresourceRange,
    /// The layout the graph chose for the pass (what descriptors must name).
    pub layout: vk::ImageLayout,
}

/// A buffer to bind or copy: an engine buffer, or a graph buffer the pass declared.
#[derive(Clone, Copy)]
pub enum BufferRef<'a> {
    /// An engine buffer (kept alive by the borrow).
    Buffer(&'a Buffer),
    /// A graph buffer; the pass must declare an access to it.
    Graph(BufferHandle),
}

impl<'a> From<&'a Buffer> for BufferRef<'a> {
    fn from(b: &'a Buffer) -> Self {
        BufferRef::Buffer(b)
    }
}

impl From<BufferHandle> for BufferRef<'_> {
    fn from(h: BufferHandle) -> Self {
        BufferRef::Graph(h)
    }
}

/// One descriptor of a set built for this frame by [`Commands::bind_resources`].
#[derive(Clone, Copy)]
pub enum Bind<'a> {
    /// A graph image the pass declared as `Sampled`, with a sampler; bound with the layout
    /// the graph chose and a view of the declared range (cube or array views for cube or
    /// layered ranges, the depth aspect alone for depth/stencil formats).
    Sampled(u32, ImageHandle, &'a Sampler),
    /// A graph image the pass declared as a storage read or write (`GENERAL` layout).
    StorageImage(u32, ImageHandle),
    /// A graph buffer the pass declared as a storage read or write.
    StorageBuffer(u32, BufferHandle),
    /// A graph buffer the pass declared as `Uniform`.
    UniformBuffer(u32, BufferHandle),
    /// An engine image outside the graph (a static texture: its layout is the caller's,
    /// `SHADER_READ_ONLY_OPTIMAL`), with a sampler.
    Texture(u32, &'a Image, &'a Sampler),
    /// An engine buffer outside the graph, as a uniform buffer.
    Uniform(u32, &'a Buffer),
}

/// One descriptor resolved to Vulkan objects, ready to write.
struct Resolved {
    binding: u32,
    ty: vk::DescriptorType,
    image: Option<vk::DescriptorImageInfo>,
    buffer: Option<vk::Buffer>,
}

/// What every pass records through. See the module docs.
pub struct Commands {
    pub(crate) shared: Arc<Shared>,
    pub(crate) cmd: vk::CommandBuffer,
    pub(crate) pass: String,
    /// The recording pass, and its graph's serial: what a token must come from.
    pub(crate) pass_id: PassId,
    pub(crate) graph_serial: u64,
    /// The tokens the pass declared, and whether `bind_set` has bound each yet.
    pub(crate) tokens: Vec<(DeclaredToken, bool)>,
    pub(crate) accesses: Vec<DeclaredAccess>,
    pub(crate) frame: Rc<RefCell<FrameState>>,
    pub(crate) extent: Option<vk::Extent2D>,
    pub(crate) result: Result<()>,
}

impl Commands {
    fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// The pass's name.
    pub fn pass_name(&self) -> &str {
        &self.pass
    }

    /// The render area of an attachment pass (`None` for compute and transfer passes).
    pub fn extent(&self) -> Option<vk::Extent2D> {
        self.extent
    }

    fn not_in_rendering(&self, call: &str) -> Result<()> {
        if self.extent.is_some() {
            return Err(EngineError::InvalidArgument(format!(
                "pass `{}`: {call} is not allowed inside a rendering scope (declare it in a pass without attachments)",
                self.pass
            )));
        }
        Ok(())
    }

    fn declared(&self, resource: u32, what: &str) -> Result<&DeclaredAccess> {
        self.declared_as(resource, what, |_| true)
    }

    /// The pass's access to `resource` that `ok` accepts; the error says whether the pass
    /// did not declare the resource at all or declared it for another use.
    fn declared_as(
        &self,
        resource: u32,
        what: &str,
        ok: impl Fn(AccessType) -> bool,
    ) -> Result<&DeclaredAccess> {
        let mut mine = self.accesses.iter().filter(|a| a.resource == resource);
        let any = mine.clone().next().is_some();
        mine.find(|a| ok(a.access)).ok_or_else(|| {
            let name = self.frame.borrow().resource_name(resource);
            let problem = if any {
                format!("binds `{name}` as {what}, but declared it otherwise")
            } else {
                format!("uses {what} `{name}`, which it did not declare")
            };
            EngineError::InvalidArgument(format!("pass `{}` {problem}", self.pass))
        })
    }

    /// The view and layout of graph image `h`, declared by this pass with an access `ok`
    /// accepts.
    fn graph_view(
        &self,
        h: ImageHandle,
        what: &str,
        ok: impl Fn(AccessType) -> bool,
    ) -> Result<(vk::ImageView, vk::ImageLayout)> {
        let a = *self.declared_as(h.id.0, what, ok)?;
        let view = self
            .frame
            .borrow_mut()
            .view(&self.shared, a.resource, a.range, a.access)?;
        Ok((view, a.layout))
    }

    /// The real image behind `h`; an error unless the pass declared it.
    pub fn image(&self, h: ImageHandle) -> Result<vk::Image> {
        self.declared(h.id.0, "image")?;
        Ok(self.frame.borrow().image(h.id.0))
    }

    /// The real buffer behind `h`; an error unless the pass declared it.
    pub fn buffer(&self, h: BufferHandle) -> Result<vk::Buffer> {
        self.declared(h.id.0, "buffer")?;
        Ok(self.frame.borrow().buffer(h.id.0))
    }

    /// A view of the range of `h` this pass declared (one cube face, one mip, ...); cube
    /// and array views for sampled cube and layered ranges, the depth aspect alone for a
    /// sampled depth/stencil image.
    pub fn view(&self, h: ImageHandle) -> Result<vk::ImageView> {
        let a = *self.declared(h.id.0, "image")?;
        self.frame
            .borrow_mut()
            .view(&self.shared, a.resource, a.range, a.access)
    }

    /// The raw buffer behind `b`; a graph buffer must be declared by this pass as `access`.
    fn raw_buffer(&self, b: BufferRef<'_>, what: &str, access: AccessType) -> Result<vk::Buffer> {
        match b {
            BufferRef::Buffer(b) => Ok(b.raw),
            BufferRef::Graph(h) => {
                self.declared_as(h.id.0, what, |a| a == access)?;
                Ok(self.frame.borrow().buffer(h.id.0))
            }
        }
    }

    /// `vkCmdBindPipeline` with a graphics pipeline.
    pub fn bind_graphics_pipeline(&mut self, pipeline: &Pipeline) {
        // SAFETY: the pipeline is alive (borrowed); binding has no other precondition.
        unsafe {
            self.device()
                .cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, pipeline.raw)
        };
    }

    /// `vkCmdBindPipeline` with a compute pipeline.
    pub fn bind_compute_pipeline(&mut self, pipeline: &Pipeline) {
        // SAFETY: as above.
        unsafe {
            self.device()
                .cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw)
        };
    }

    /// `vkCmdPushConstants`: `value` at `offset` for `stages` of `pipeline`'s layout; an
    /// error unless the layout's push constant ranges cover it exactly as Vulkan requires.
    pub fn push_constants<T: bytemuck::Pod>(
        &mut self,
        pipeline: &Pipeline,
        stages: vk::ShaderStageFlags,
        offset: u32,
        value: &T,
    ) -> Result<()> {
        let bytes = bytemuck::bytes_of(value);
        if !pipeline.push_fits(stages, offset, bytes.len() as u32) {
            return Err(EngineError::InvalidArgument(format!(
                "pass `{}`: {} push-constant bytes at offset {offset} for {stages:?} do not match the pipeline layout's ranges",
                self.pass,
                bytes.len()
            )));
        }
        // SAFETY: the layout is alive and its ranges cover the bytes for these stages
        // (checked above).
        unsafe {
            self.device()
                .cmd_push_constants(self.cmd, pipeline.layout, stages, offset, bytes)
        };
        Ok(())
    }

    /// `vkCmdBindVertexBuffers` from binding `first`.
    pub fn bind_vertex_buffers(
        &mut self,
        first: u32,
        buffers: &[(BufferRef<'_>, u64)],
    ) -> Result<()> {
        let mut raw = Vec::with_capacity(buffers.len());
        let mut offsets = Vec::with_capacity(buffers.len());
        for &(b, off) in buffers {
            raw.push(self.raw_buffer(b, "a vertex buffer", AccessType::VertexBuffer)?);
            offsets.push(off);
        }
        // SAFETY: the buffers are alive (borrowed, or graph resources of this frame).
        unsafe {
            self.device()
                .cmd_bind_vertex_buffers(self.cmd, first, &raw, &offsets)
        };
        Ok(())
    }

    /// `vkCmdBindIndexBuffer`.
    pub fn bind_index_buffer(
        &mut self,
        buffer: BufferRef<'_>,
        offset: u64,
        index_type: vk::IndexType,
    ) -> Result<()> {
        let raw = self.raw_buffer(buffer, "an index buffer", AccessType::IndexBuffer)?;
        // SAFETY: the buffer is alive (borrowed, or a graph resource of this frame).
        unsafe {
            self.device()
                .cmd_bind_index_buffer(self.cmd, raw, offset, index_type)
        };
        Ok(())
    }

    /// `vkCmdBindDescriptorSets` with one set built earlier ([`DescriptorSet`], e.g. a
    /// static material), at `index` of `pipeline`'s layout.
    pub fn bind_descriptor_set(&mut self, pipeline: &Pipeline, index: u32, set: &DescriptorSet) {
        // The set and layout are alive (borrowed).
        self.bind_raw_set(pipeline, index, set.set);
    }

    /// Allocates a descriptor set of `layout` from this frame's pool, writes `binds` into
    /// it (graph resources with the views and layouts the graph chose) and binds it at
    /// `index` (`vkAllocateDescriptorSets`, `vkUpdateDescriptorSets`,
    /// `vkCmdBindDescriptorSets`). Sets are per frame, so a set an earlier frame still
    /// uses is never rewritten.
    pub fn bind_resources(
        &mut self,
        pipeline: &Pipeline,
        index: u32,
        layout: &DescriptorSetLayout,
        binds: &[Bind<'_>],
    ) -> Result<()> {
        // First resolve everything (so errors come before any write), then write.
        let mut resolved = Vec::with_capacity(binds.len());
        let storage =
            |a: AccessType| matches!(a, AccessType::StorageRead(_) | AccessType::StorageWrite(_));
        for b in binds {
            use vk::DescriptorType as T;
            // (binding, type, image info or buffer info)
            let (binding, ty, image, buffer) = match *b {
                Bind::Sampled(binding, h, sampler) => {
                    let (view, layout) = self.graph_view(h, "a sampled image", |a| {
                        matches!(a, AccessType::Sampled(_))
                    })?;
                    let info = vk::DescriptorImageInfo::default()
                        .sampler(sampler.raw)
                        .image_view(view)
                        .image_layout(layout);
                    (binding, T::COMBINED_IMAGE_SAMPLER, Some(info), None)
                }
                Bind::StorageImage(binding, h) => {
                    let (view, layout) = self.graph_view(h, "a storage image", storage)?;
                    let info = vk::DescriptorImageInfo::default()
                        .image_view(view)
                        .image_layout(layout);
                    (binding, T::STORAGE_IMAGE, Some(info), None)
                }
                Bind::StorageBuffer(binding, h) => {
                    self.declared_as(h.id.0, "a storage buffer", storage)?;
                    let buffer = self.frame.borrow().buffer(h.id.0);
                    (binding, T::STORAGE_BUFFER, None, Some(buffer))
                }
                Bind::UniformBuffer(binding, h) => {
                    self.declared_as(h.id.0, "a uniform buffer", |a| {
                        matches!(a, AccessType::Uniform(_))
                    })?;
                    let buffer = self.frame.borrow().buffer(h.id.0);
                    (binding, T::UNIFORM_BUFFER, None, Some(buffer))
                }
                Bind::Texture(binding, image, sampler) => {
                    let info = vk::DescriptorImageInfo::default()
                        .sampler(sampler.raw)
                        .image_view(image.view)
                        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
                    (binding, T::COMBINED_IMAGE_SAMPLER, Some(info), None)
                }
                Bind::Uniform(binding, buffer) => {
                    (binding, T::UNIFORM_BUFFER, None, Some(buffer.raw))
                }
            };
            resolved.push(Resolved {
                binding,
                ty,
                image,
                buffer,
            });
        }
        self.write_and_bind(pipeline, index, layout, &resolved)
    }

    /// Allocates a set of `layout` from the frame's pool, writes the resolved descriptors
    /// and binds it at `index` of `pipeline`'s layout.
    fn write_and_bind(
        &mut self,
        pipeline: &Pipeline,
        index: u32,
        layout: &DescriptorSetLayout,
        resolved: &[Resolved],
    ) -> Result<()> {
        let set = self.frame.borrow_mut().allocate_set(&self.shared, layout)?;
        let mut images = Vec::with_capacity(resolved.len());
        let mut buffers = Vec::with_capacity(resolved.len());
        let mut writes: Vec<(u32, vk::DescriptorType, bool, usize)> = Vec::new();
        for r in resolved {
            if let Some(info) = r.image {
                images.push(info);
                writes.push((r.binding, r.ty, true, images.len() - 1));
            }
            if let Some(buffer) = r.buffer {
                buffers.push(
                    vk::DescriptorBufferInfo::default()
                        .buffer(buffer)
                        .range(vk::WHOLE_SIZE),
                );
                writes.push((r.binding, r.ty, false, buffers.len() - 1));
            }
        }
        let vk_writes: Vec<vk::WriteDescriptorSet<'_>> = writes
            .iter()
            .map(|&(binding, ty, is_image, i)| {
                let w = vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(binding)
                    .descriptor_type(ty);
                if is_image {
                    w.image_info(std::slice::from_ref(&images[i]))
                } else {
                    w.buffer_info(std::slice::from_ref(&buffers[i]))
                }
            })
            .collect();
        // SAFETY: the set is fresh from this frame's pool (not in use); every view, sampler
        // and buffer written is alive for the frame.
        unsafe { self.device().update_descriptor_sets(&vk_writes, &[]) };
        // The set was just allocated with `layout`, which the pipeline's set `index` uses.
        self.bind_raw_set(pipeline, index, set);
        Ok(())
    }

    /// Binds set `index` of `pipeline` (whose layout was reflected from its shaders) with
    /// `binds`, checked against what the shaders declare: every declared binding given
    /// once, with its declared type, and nothing else ([`BindError`] names the pass, the
    /// pipeline, the set and the binding). Tokens must come from this pass's declarations;
    /// each bound token counts as bound for the end-of-pass check
    /// ([`BindError::DeclaredNotBound`]). Descriptors are written like
    /// [`Commands::bind_resources`]: a fresh set from the frame's pool, graph images in
    /// the layout and through the view of the declared range.
    pub fn bind_set(
        &mut self,
        pipeline: &Pipeline,
        index: u32,
        binds: &[ShaderBind<'_>],
    ) -> Result<()> {
        let (Some(reflected), Some(layout)) = (pipeline.reflection(), pipeline.set_layout(index))
        else {
            return Err(match pipeline.reflection() {
                None => BindError::NotReflected {
                    pass: self.pass.clone(),
                    pipeline: pipeline.name().into(),
                },
                Some(r) => BindError::NoSuchSet {
                    pass: self.pass.clone(),
                    pipeline: pipeline.name().into(),
                    set: index,
                    sets: r.sets.len() as u32,
                },
            }
            .into());
        };
        let set = reflected
            .set(index)
            .expect("a reflected pipeline has a layout per reflected set");
        check_set(&self.pass, pipeline.name(), set, binds)?;
        for b in binds {
            self.check_stages(pipeline, set, b)?;
        }
        let mut resolved = Vec::with_capacity(binds.len());
        let mut bound = Vec::with_capacity(binds.len());
        for b in binds {
            use vk::DescriptorType as T;
            let r = match *b {
                ShaderBind::Sampled(binding, t, sampler) => {
                    let (view, layout) = self.token_view(t.origin, &mut bound)?;
                    Resolved {
                        binding,
                        ty: T::COMBINED_IMAGE_SAMPLER,
                        image: Some(
                            vk::DescriptorImageInfo::default()
                                .sampler(sampler.raw)
                                .image_view(view)
                                .image_layout(layout),
                        ),
                        buffer: None,
                    }
                }
                ShaderBind::StorageImage(binding, t) => {
                    let (view, layout) = self.token_view(t.origin, &mut bound)?;
                    Resolved {
                        binding,
                        ty: T::STORAGE_IMAGE,
                        image: Some(
                            vk::DescriptorImageInfo::default()
                                .image_view(view)
                                .image_layout(layout),
                        ),
                        buffer: None,
                    }
                }
                ShaderBind::StorageBuffer(binding, t) => Resolved {
                    binding,
                    ty: T::STORAGE_BUFFER,
                    image: None,
                    buffer: Some(self.token_buffer(t.origin, &mut bound)?),
                },
                ShaderBind::UniformBuffer(binding, t) => Resolved {
                    binding,
                    ty: T::UNIFORM_BUFFER,
                    image: None,
                    buffer: Some(self.token_buffer(t.origin, &mut bound)?),
                },
                ShaderBind::Texture(binding, image, sampler) => Resolved {
                    binding,
                    ty: T::COMBINED_IMAGE_SAMPLER,
                    image: Some(
                        vk::DescriptorImageInfo::default()
                            .sampler(sampler.raw)
                            .image_view(image.view)
                            .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                    ),
                    buffer: None,
                },
                ShaderBind::Uniform(binding, buffer) => Resolved {
                    binding,
                    ty: T::UNIFORM_BUFFER,
                    image: None,
                    buffer: Some(buffer.raw),
                },
                ShaderBind::Storage(binding, buffer) => Resolved {
                    binding,
                    ty: T::STORAGE_BUFFER,
                    image: None,
                    buffer: Some(buffer.raw),
                },
            };
            resolved.push(r);
        }
        self.write_and_bind(pipeline, index, layout, &resolved)?;
        // Only a set actually bound marks its tokens bound.
        for i in bound {
            self.tokens[i].1 = true;
        }
        Ok(())
    }

    /// For a token bind: every stage the shaders use the binding in is a stage the pass
    /// declared the token's resource for, so the graph's barrier reaches each of them.
    fn check_stages(
        &self,
        pipeline: &Pipeline,
        set: &crate::reflect::ReflectedSet,
        b: &ShaderBind<'_>,
    ) -> Result<()> {
        let origin = match *b {
            ShaderBind::Sampled(_, t, _) => t.origin,
            ShaderBind::StorageImage(_, t) => t.origin,
            ShaderBind::StorageBuffer(_, t) => t.origin,
            ShaderBind::UniformBuffer(_, t) => t.origin,
            _ => return Ok(()),
        };
        let i = self.token_index(origin)?;
        let resource = self.tokens[i].0.resource;
        let declared = self
            .accesses
            .iter()
            .filter(|a| a.resource == resource)
            .filter_map(|a| shader_stage_of(a.access))
            .fold(vk::ShaderStageFlags::empty(), |acc, s| acc | s);
        let Some(reflected) = set.binding(b.binding()) else {
            return Ok(());
        };
        if declared.contains(reflected.stages) {
            return Ok(());
        }
        Err(BindError::StageNotDeclared {
            pass: self.pass.clone(),
            pipeline: pipeline.name().into(),
            set: set.index,
            binding: reflected.binding,
            name: reflected.name.clone(),
            resource: self.frame.borrow().resource_name(resource),
            used: reflected.stages,
            declared,
        }
        .into())
    }

    /// Binds `set`, made once outside the graph ([`StaticSet`]: a material), at `index` of
    /// `pipeline`, whose layout was reflected from its shaders. The pipeline's set
    /// `index` must be declared exactly as the static set was made (same bindings, types,
    /// counts and stages); otherwise [`BindError::IncompatibleSet`] names both.
    pub fn bind_static_set(
        &mut self,
        pipeline: &Pipeline,
        index: u32,
        set: &StaticSet,
    ) -> Result<()> {
        let Some(reflected) = pipeline.reflection() else {
            return Err(BindError::NotReflected {
                pass: self.pass.clone(),
                pipeline: pipeline.name().into(),
            }
            .into());
        };
        let empty = crate::reflect::ReflectedSet {
            index,
            bindings: Vec::new(),
        };
        let declared = reflected.set(index).unwrap_or(&empty);
        if !declared.same_layout(set.reflected()) {
            return Err(BindError::IncompatibleSet {
                pass: self.pass.clone(),
                pipeline: pipeline.name().into(),
                set: index,
                set_name: set.name().into(),
                declared: set_words(declared).into(),
                made_for: set_words(set.reflected()).into(),
            }
            .into());
        }
        // The set is alive (borrowed) and its layout is identically defined to the
        // pipeline's set `index` (checked above), so the bind is valid.
        self.bind_raw_set(pipeline, index, set.raw());
        Ok(())
    }

    /// `vkCmdBindDescriptorSets` of one live set at `index` of `pipeline`'s layout.
    fn bind_raw_set(&mut self, pipeline: &Pipeline, index: u32, set: vk::DescriptorSet) {
        // SAFETY: callers pass a live set whose layout is compatible with set `index` of
        // the (borrowed, live) pipeline's layout.
        unsafe {
            self.device().cmd_bind_descriptor_sets(
                self.cmd,
                pipeline.bind_point(),
                pipeline.layout,
                index,
                &[set],
                &[],
            )
        };
    }

    /// The index (in `tokens`) of the token `origin` names; an error unless this pass
    /// declared it.
    fn token_index(&self, origin: TokenOrigin) -> Result<usize> {
        let found = (origin.graph == self.graph_serial && origin.pass == self.pass_id)
            .then(|| {
                self.tokens
                    .iter()
                    .position(|(t, _)| t.access == origin.access)
            })
            .flatten();
        found.ok_or_else(|| {
            let resource = if origin.graph == self.graph_serial {
                self.accesses
                    .get(origin.access)
                    .map(|a| self.frame.borrow().resource_name(a.resource))
                    .unwrap_or_else(|| "?".into())
            } else {
                "?".into()
            };
            let declared_by = if origin.graph == self.graph_serial {
                format!("pass #{} of this graph", origin.pass.0)
            } else {
                "another graph".into()
            };
            BindError::ForeignToken {
                pass: self.pass.clone(),
                resource,
                declared_by,
            }
            .into()
        })
    }

    /// The view and layout of the image access a token names.
    fn token_view(
        &self,
        origin: TokenOrigin,
        bound: &mut Vec<usize>,
    ) -> Result<(vk::ImageView, vk::ImageLayout)> {
        let i = self.token_index(origin)?;
        bound.push(i);
        let a = self.accesses[self.tokens[i].0.access];
        let view = self
            .frame
            .borrow_mut()
            .view(&self.shared, a.resource, a.range, a.access)?;
        Ok((view, a.layout))
    }

    /// The buffer of the buffer access a token names.
    fn token_buffer(&self, origin: TokenOrigin, bound: &mut Vec<usize>) -> Result<vk::Buffer> {
        let i = self.token_index(origin)?;
        bound.push(i);
        Ok(self.frame.borrow().buffer(self.tokens[i].0.resource))
    }

    /// The end-of-pass check: every token the pass declared was bound by
    /// [`Commands::bind_set`] (a declared read nothing binds is a mistake, and its barrier
    /// would be wasted).
    pub(crate) fn check_tokens_bound(&self) -> Result<()> {
        match self.tokens.iter().find(|(_, bound)| !bound) {
            None => Ok(()),
            Some((t, _)) => Err(BindError::DeclaredNotBound {
                pass: self.pass.clone(),
                resource: self.frame.borrow().resource_name(t.resource),
                access: access_words(t.kind),
            }
            .into()),
        }
    }

    /// `vkCmdSetViewport` (attachment passes start with the full render area).
    pub fn set_viewport(&mut self, viewport: vk::Viewport) {
        // SAFETY: dynamic state; no object is referenced.
        unsafe { self.device().cmd_set_viewport(self.cmd, 0, &[viewport]) };
    }

    /// `vkCmdSetScissor`.
    pub fn set_scissor(&mut self, scissor: vk::Rect2D) {
        // SAFETY: dynamic state.
        unsafe { self.device().cmd_set_scissor(self.cmd, 0, &[scissor]) };
    }

    /// `vkCmdSetDepthBias` (the pipeline must have depth bias enabled and dynamic).
    pub fn set_depth_bias(&mut self, constant: f32, clamp: f32, slope: f32) {
        // SAFETY: dynamic state.
        unsafe {
            self.device()
                .cmd_set_depth_bias(self.cmd, constant, clamp, slope)
        };
    }

    /// `vkCmdDispatch`; an error inside a rendering scope.
    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) -> Result<()> {
        self.not_in_rendering("vkCmdDispatch")?;
        // SAFETY: outside rendering; the bound pipeline is validated by the layer.
        unsafe { self.device().cmd_dispatch(self.cmd, x, y, z) };
        Ok(())
    }

    /// `vkCmdFillBuffer` over the whole graph buffer `dst` (declared `TransferDst`).
    pub fn fill_buffer(&mut self, dst: BufferHandle, value: u32) -> Result<()> {
        self.not_in_rendering("vkCmdFillBuffer")?;
        self.declared_as(dst.id.0, "a transfer destination", |a| {
            a == AccessType::TransferDst
        })?;
        let raw = self.frame.borrow().buffer(dst.id.0);
        // SAFETY: outside rendering; the buffer is a live graph resource.
        unsafe {
            self.device()
                .cmd_fill_buffer(self.cmd, raw, 0, vk::WHOLE_SIZE, value)
        };
        Ok(())
    }

    /// `vkCmdUpdateBuffer`: writes `data` (a multiple of 4 bytes, at most 65536) at the
    /// start of the graph buffer `dst` (declared `TransferDst`). The bytes travel inside
    /// the command buffer, so per-frame constants (a frame's uniform block) need no
    /// host-visible buffer per frame in flight.
    pub fn update_buffer(&mut self, dst: BufferHandle, data: &[u8]) -> Result<()> {
        self.not_in_rendering("vkCmdUpdateBuffer")?;
        if data.is_empty() || data.len() % 4 != 0 || data.len() > 65536 {
            return Err(EngineError::InvalidArgument(format!(
                "pass `{}`: vkCmdUpdateBuffer takes 4 to 65536 bytes in multiples of 4, not {}",
                self.pass,
                data.len()
            )));
        }
        self.declared_as(dst.id.0, "a transfer destination", |a| {
            a == AccessType::TransferDst
        })?;
        let raw = self.frame.borrow().buffer(dst.id.0);
        // SAFETY: outside rendering; the buffer is a live graph resource; the size rules
        // were checked above (the layer checks it fits the buffer).
        unsafe { self.device().cmd_update_buffer(self.cmd, raw, 0, data) };
        Ok(())
    }

    /// `vkCmdCopyBuffer`: `size` bytes from the start of `src` to the start of `dst`.
    pub fn copy_buffer(&mut self, src: BufferRef<'_>, dst: BufferRef<'_>, size: u64) -> Result<()> {
        self.not_in_rendering("vkCmdCopyBuffer")?;
        let s = self.raw_buffer(src, "a transfer source", AccessType::TransferSrc)?;
        let d = self.raw_buffer(dst, "a transfer destination", AccessType::TransferDst)?;
        let region = vk::BufferCopy::default().size(size);
        // SAFETY: outside rendering; both buffers are alive; the layer checks the size.
        unsafe { self.device().cmd_copy_buffer(self.cmd, s, d, &[region]) };
        Ok(())
    }

    /// `vkCmdCopyImageToBuffer`: mip 0, layer 0 of the graph image `src` (declared
    /// `TransferSrc`), tightly packed into `dst` at `offset` — a readback.
    pub fn copy_image_to_buffer(
        &mut self,
        src: ImageHandle,
        dst: BufferRef<'_>,
        offset: u64,
    ) -> Result<()> {
        self.copy_image_layer_to_buffer(src, 0, dst, offset)
    }

    /// [`Commands::copy_image_to_buffer`] for array layer `layer` (a cube map's face).
    /// A layer past the image's is an error naming both.
    pub fn copy_image_layer_to_buffer(
        &mut self,
        src: ImageHandle,
        layer: u32,
        dst: BufferRef<'_>,
        offset: u64,
    ) -> Result<()> {
        self.not_in_rendering("vkCmdCopyImageToBuffer")?;
        self.declared_as(src.id.0, "a transfer source", |a| {
            a == AccessType::TransferSrc
        })?;
        let buffer = self.raw_buffer(dst, "a transfer destination", AccessType::TransferDst)?;
        let (image, desc) = {
            let f = self.frame.borrow();
            (f.image(src.id.0), f.image_desc(src.id.0))
        };
        let desc = desc.ok_or_else(|| EngineError::InvalidArgument("not an image".into()))?;
        if layer >= desc.array_layers {
            return Err(EngineError::InvalidArgument(format!(
                "vkCmdCopyImageToBuffer: layer {layer} of an image with {} layer(s)",
                desc.array_layers
            )));
        }
        let mut aspect = format_aspect(desc.format);
        if aspect.contains(vk::ImageAspectFlags::DEPTH) {
            aspect = vk::ImageAspectFlags::DEPTH; // one aspect per copy region
        }
        let region = vk::BufferImageCopy::default()
            .buffer_offset(offset)
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: aspect,
                mip_level: 0,
                base_array_layer: layer,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            });
        // SAFETY: outside rendering; the graph put the image in TRANSFER_SRC_OPTIMAL for
        // this pass; both objects are alive; the layer checks the buffer's size.
        unsafe {
            self.device().cmd_copy_image_to_buffer(
                self.cmd,
                image,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                buffer,
                &[region],
            )
        };
        Ok(())
    }

    /// The escape hatch: the device and the command buffer, for calls this type lacks.
    ///
    /// # Safety
    /// The caller must keep every object it records alive until the frame finishes, keep
    /// the rendering scope balanced, and must not touch the graph's resources in ways its
    /// declared accesses (and so its barriers) do not cover.
    pub unsafe fn raw(&mut self) -> (&ash::Device, vk::CommandBuffer) {
        (&self.shared.device, self.cmd)
    }
}

/// [`Commands`] inside a rendering scope: adds the draw calls. See the module docs.
pub struct RenderCommands<'a> {
    pub(crate) inner: &'a mut Commands,
}

impl Deref for RenderCommands<'_> {
    type Target = Commands;
    fn deref(&self) -> &Commands {
        self.inner
    }
}

impl DerefMut for RenderCommands<'_> {
    fn deref_mut(&mut self) -> &mut Commands {
        self.inner
    }
}

impl RenderCommands<'_> {
    /// `vkCmdDraw`.
    pub fn draw(&mut self, vertices: u32, instances: u32, first_vertex: u32, first_instance: u32) {
        // SAFETY: inside the pass's rendering scope (the renderer only hands this type out
        // there); the bound pipeline and buffers are checked by the layer.
        unsafe {
            self.inner.shared.device.cmd_draw(
                self.inner.cmd,
                vertices,
                instances,
                first_vertex,
                first_instance,
            )
        };
    }

    /// `vkCmdDrawIndexed`.
    pub fn draw_indexed(
        &mut self,
        indices: u32,
        instances: u32,
        first_index: u32,
        vertex_offset: i32,
        first_instance: u32,
    ) {
        // SAFETY: as for `draw`.
        unsafe {
            self.inner.shared.device.cmd_draw_indexed(
                self.inner.cmd,
                indices,
                instances,
                first_index,
                vertex_offset,
                first_instance,
            )
        };
    }
}

/// The shader stage of a shader access (none for attachments and transfers).
fn shader_stage_of(a: AccessType) -> Option<vk::ShaderStageFlags> {
    let stage = match a {
        AccessType::Sampled(s)
        | AccessType::Uniform(s)
        | AccessType::StorageRead(s)
        | AccessType::StorageWrite(s) => s,
        _ => return None,
    };
    Some(match stage {
        crate::graph::ShaderStage::Vertex => vk::ShaderStageFlags::VERTEX,
        crate::graph::ShaderStage::Fragment => vk::ShaderStageFlags::FRAGMENT,
        crate::graph::ShaderStage::Compute => vk::ShaderStageFlags::COMPUTE,
    })
}
