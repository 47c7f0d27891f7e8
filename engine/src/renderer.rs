//! The persistent executor: runs a render graph every frame without redoing per-frame
//! what frames can share.
//!
//! A [`Renderer`] owns, per frame in flight (default 2), a command pool and buffer, a
//! fence, a timestamp query pool and descriptor pools. It caches compiled graphs by the
//! declaration's structure (an unchanged frame skips compiling) and the transient images,
//! buffers, views and memory of each compiled graph, per frame slot (two frames in flight
//! never share a transient), freeing entries unused for a few frames. A frame is:
//!
//! 1. **begin**: wait for the slot's previous frame, collect its GPU timings;
//! 2. **plan**: compile, or take the cached compiled graph;
//! 3. **bind**: take the slot's cached transients for that graph, or create them;
//! 4. **record**: barriers, dynamic rendering and each pass's callback;
//! 5. **submit**: without waiting. [`Renderer::wait_idle`] (or [`execute`], the one-call
//!    helper for single-frame headless samples) waits when asked.

use crate::binding::{
    next_graph_serial, DeclaredToken, SampledImage, StorageBuffer, StorageImage, TokenOrigin,
    UniformBuffer,
};
use crate::commands::{Commands, DeclaredAccess, RenderCommands};
use crate::context::{Context, ObjectKind, Shared};
use crate::descriptors::DescriptorSetLayout;
use crate::error::{EngineError, Result};
use crate::executor::{device_caps, DeviceMemoryModel, FrameReport, PassTiming};
use crate::graph::{
    format_aspect, AccessType, AttachmentInfo, BarrierBatch, BufferHandle, CompileOptions,
    CompiledGraph, DeviceCaps, ExternalId, GraphDecl, GraphError, ImageDesc as GraphImageDesc,
    ImageHandle, ImportedBuffer, ImportedImage, PassBuilder, RenderGraph, ResourceKind,
    ResourceState, ShaderStage, SubresourceRange,
};
use crate::resources::{Buffer, Image, MemoryBlock};
use crate::swapchain::{AcquiredImage, Swapchain};
use ash::vk;
use std::cell::RefCell;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::ops::{Deref, DerefMut};
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

/// The real object behind an imported resource.
#[derive(Clone, Copy)]
enum ImportObject {
    Image {
        image: vk::Image,
        view: vk::ImageView,
        desc: GraphImageDesc,
    },
    Buffer(vk::Buffer),
}

/// The stage a frame's submission must wait on the swapchain's acquire semaphore at:
/// [`Graph::import_swapchain_image`] starts the image's first barrier there.
pub const ACQUIRE_WAIT_STAGE: vk::PipelineStageFlags2 =
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT;

/// An image the engine does not own, for [`Graph::import_external_image`].
#[derive(Debug, Clone, Copy)]
pub struct ExternalImage {
    /// The image.
    pub image: vk::Image,
    /// A view of the whole image.
    pub view: vk::ImageView,
    /// What it is.
    pub desc: GraphImageDesc,
    /// The usage flags it was created with.
    pub usage: vk::ImageUsageFlags,
}

/// A render graph for the [`Renderer`]: the pure declaration plus the real objects behind
/// its imports, which borrow for `'cb` (so they outlive the recording).
pub struct Graph<'cb> {
    inner: RenderGraph<'cb, Commands>,
    imports: Vec<ImportObject>,
    /// Distinguishes this graph's binding tokens from other graphs'.
    serial: u64,
    /// The binding tokens each pass declared (by pass index), checked when it records.
    tokens: Vec<Vec<DeclaredToken>>,
    _borrows: std::marker::PhantomData<&'cb ()>,
}

impl Default for Graph<'_> {
    fn default() -> Self {
        Self::new()
    }
}

impl<'cb> Graph<'cb> {
    /// An empty graph.
    pub fn new() -> Self {
        Self {
            inner: RenderGraph::new(),
            imports: Vec::new(),
            serial: next_graph_serial(),
            tokens: Vec::new(),
            _borrows: std::marker::PhantomData,
        }
    }

    fn next_external(&self) -> ExternalId {
        ExternalId(self.imports.len() as u64)
    }

    /// Imports `image` in state `initial`, left wherever its last pass leaves it. Its
    /// description and usage flags come from the image itself; compile checks every
    /// access against the usage ([`crate::graph::GraphError::MissingUsage`]).
    pub fn import_image(
        &mut self,
        name: &str,
        image: &'cb Image,
        initial: ResourceState,
    ) -> ImageHandle {
        self.import_image_as(name, image, initial, None)
    }

    /// Like [`Graph::import_image`], leaving every subresource in `final_state` at the end
    /// of the graph (e.g. `PRESENT` or `TRANSFER_SRC`).
    pub fn import_image_to(
        &mut self,
        name: &str,
        image: &'cb Image,
        initial: ResourceState,
        final_state: ResourceState,
    ) -> ImageHandle {
        self.import_image_as(name, image, initial, Some(final_state))
    }

    fn import_image_as(
        &mut self,
        name: &str,
        image: &'cb Image,
        initial: ResourceState,
        final_state: Option<ResourceState>,
    ) -> ImageHandle {
        let desc = image.desc;
        let mut decl =
            ImportedImage::new(self.next_external(), desc, initial).with_usage(image.usage);
        decl.final_state = final_state;
        self.imports.push(ImportObject::Image {
            image: image.raw,
            view: image.view,
            desc,
        });
        self.inner.import_image(name, decl)
    }

    /// Imports an image the engine does not own (a swapchain image), in state `initial`,
    /// left in `final_state` if given.
    ///
    /// # Safety
    /// `image.image` and `image.view` (a view of the whole image) must stay alive until
    /// the frame that records this graph has finished on the GPU, and `image.desc` and
    /// `image.usage` must describe the image truthfully.
    pub unsafe fn import_external_image(
        &mut self,
        name: &str,
        image: ExternalImage,
        initial: ResourceState,
        final_state: Option<ResourceState>,
    ) -> ImageHandle {
        let mut decl =
            ImportedImage::new(self.next_external(), image.desc, initial).with_usage(image.usage);
        decl.final_state = final_state;
        self.imports.push(ImportObject::Image {
            image: image.image,
            view: image.view,
            desc: image.desc,
        });
        self.inner.import_image(name, decl)
    }

    /// Imports the swapchain image `acquired` (of `swapchain`, which the graph borrows, so
    /// it outlives the recording; recreating or dropping it waits for the device), from
    /// `UNDEFINED` and left ready to present.
    pub fn import_swapchain_image(
        &mut self,
        name: &str,
        swapchain: &'cb Swapchain,
        acquired: &AcquiredImage,
    ) -> Result<ImageHandle> {
        if !swapchain.owns(acquired) {
            return Err(EngineError::InvalidArgument(format!(
                "`{name}`: image {} is not an image of this swapchain (recreated since acquiring?)",
                acquired.index
            )));
        }
        let desc = GraphImageDesc::new(
            acquired.format,
            acquired.extent.width,
            acquired.extent.height,
        );
        let image = ExternalImage {
            image: acquired.image,
            view: acquired.view,
            desc,
            usage: swapchain.image_usage(),
        };
        // The contents are discarded (UNDEFINED), but the first barrier's source stage is
        // the one the acquire semaphore's wait names, so the layout transition waits for
        // the presentation engine to release the image.
        let initial = ResourceState {
            stage: ACQUIRE_WAIT_STAGE,
            access: vk::AccessFlags2::NONE,
            layout: vk::ImageLayout::UNDEFINED,
        };
        // SAFETY: the swapchain is borrowed for the graph's lifetime and waits for the
        // device before destroying its images; the description is the swapchain's own.
        Ok(unsafe {
            self.import_external_image(name, image, initial, Some(ResourceState::PRESENT))
        })
    }

    /// Imports `buffer` in state `initial`; compile checks accesses against its usage.
    pub fn import_buffer(
        &mut self,
        name: &str,
        buffer: &'cb Buffer,
        initial: ResourceState,
    ) -> BufferHandle {
        let decl = ImportedBuffer::new(self.next_external(), buffer.size, initial)
            .with_usage(buffer.usage);
        self.imports.push(ImportObject::Buffer(buffer.raw));
        self.inner.import_buffer(name, decl)
    }

    /// The newest version of `image`'s resource: what a pass added after code that
    /// wrote it without handing the handle back (a window scene's frame, say) reads.
    pub fn latest(&self, image: ImageHandle) -> ImageHandle {
        let version = self
            .inner
            .decl()
            .resources
            .get(image.id.0 as usize)
            .map_or(image.version, |r| r.current_version());
        ImageHandle { version, ..image }
    }

    /// Starts declaring a pass (see [`Pass`]).
    pub fn add_pass(&mut self, name: &str) -> Pass<'_, 'cb> {
        let inner = self.inner.add_pass(name);
        let index = inner.id().0 as usize;
        if self.tokens.len() <= index {
            self.tokens.resize_with(index + 1, Vec::new);
        }
        Pass {
            inner,
            tokens: &mut self.tokens[index],
            serial: self.serial,
        }
    }
}

impl<'cb> Deref for Graph<'cb> {
    type Target = RenderGraph<'cb, Commands>;
    fn deref(&self) -> &Self::Target {
        &self.inner
    }
}

impl DerefMut for Graph<'_> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.inner
    }
}

/// Declares one pass: its accesses (the [`PassBuilder`] methods, through `Deref`) and
/// what it records.
///
/// Shader reads and writes declared with [`Pass::sampled`], [`Pass::storage_image_read`],
/// [`Pass::storage_image_write`], [`Pass::storage_buffer_read`],
/// [`Pass::storage_buffer_write`] and [`Pass::uniform`] return the token the pass binds
/// them with ([`crate::binding`]); the plain [`PassBuilder::read`] keeps working for
/// passes that bind with [`Commands::bind_resources`].
pub struct Pass<'g, 'cb> {
    inner: PassBuilder<'g, 'cb, Commands>,
    tokens: &'g mut Vec<DeclaredToken>,
    serial: u64,
}

impl<'g, 'cb> Deref for Pass<'g, 'cb> {
    type Target = PassBuilder<'g, 'cb, Commands>;
    fn deref(&self) -> &Self::Target {
        &self.inner
    }
}

impl DerefMut for Pass<'_, '_> {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.inner
    }
}

impl<'cb> Pass<'_, 'cb> {
    /// Remembers the access just declared on `resource` as a token of this pass.
    fn token(&mut self, resource: u32, kind: AccessType) -> TokenOrigin {
        let access = self.inner.access_count() - 1;
        self.tokens.push(DeclaredToken {
            access,
            resource,
            kind,
        });
        TokenOrigin {
            graph: self.serial,
            pass: self.inner.id(),
            access,
        }
    }

    /// Declares that `stage` samples every subresource of `image`; the returned token is
    /// what [`Commands::bind_set`] binds it with ([`ShaderBind::Sampled`](crate::binding::ShaderBind::Sampled)), and the pass
    /// must bind it.
    pub fn sampled(
        &mut self,
        image: ImageHandle,
        stage: ShaderStage,
    ) -> Result<SampledImage, GraphError> {
        self.sampled_range(image, stage, SubresourceRange::ALL)
    }

    /// [`Pass::sampled`] for some mips/layers (a cube face, a mip chain's base).
    pub fn sampled_range(
        &mut self,
        image: ImageHandle,
        stage: ShaderStage,
        range: SubresourceRange,
    ) -> Result<SampledImage, GraphError> {
        let access = AccessType::Sampled(stage);
        self.inner.read_range(image, access, range)?;
        Ok(SampledImage {
            origin: self.token(image.id.0, access),
        })
    }

    /// Declares that `stage` reads `image` as a storage image; bind the token with
    /// [`ShaderBind::StorageImage`](crate::binding::ShaderBind::StorageImage).
    pub fn storage_image_read(
        &mut self,
        image: ImageHandle,
        stage: ShaderStage,
    ) -> Result<StorageImage, GraphError> {
        let access = AccessType::StorageRead(stage);
        self.inner.read(image, access)?;
        Ok(StorageImage {
            origin: self.token(image.id.0, access),
        })
    }

    /// Declares that `stage` writes `image` as a storage image: returns the image's new
    /// version and the token to bind ([`ShaderBind::StorageImage`](crate::binding::ShaderBind::StorageImage)).
    pub fn storage_image_write(
        &mut self,
        image: ImageHandle,
        stage: ShaderStage,
    ) -> Result<(ImageHandle, StorageImage), GraphError> {
        let access = AccessType::StorageWrite(stage);
        let written = self.inner.write(image, access)?;
        let origin = self.token(image.id.0, access);
        Ok((written, StorageImage { origin }))
    }

    /// Declares that `stage` reads `buffer` as a storage buffer; bind the token with
    /// [`ShaderBind::StorageBuffer`](crate::binding::ShaderBind::StorageBuffer).
    pub fn storage_buffer_read(
        &mut self,
        buffer: BufferHandle,
        stage: ShaderStage,
    ) -> Result<StorageBuffer, GraphError> {
        let access = AccessType::StorageRead(stage);
        self.inner.read_buffer(buffer, access)?;
        Ok(StorageBuffer {
            origin: self.token(buffer.id.0, access),
        })
    }

    /// Declares that `stage` writes `buffer` as a storage buffer: returns its new version
    /// and the token to bind ([`ShaderBind::StorageBuffer`](crate::binding::ShaderBind::StorageBuffer)).
    pub fn storage_buffer_write(
        &mut self,
        buffer: BufferHandle,
        stage: ShaderStage,
    ) -> Result<(BufferHandle, StorageBuffer), GraphError> {
        let access = AccessType::StorageWrite(stage);
        let written = self.inner.write_buffer(buffer, access)?;
        let origin = self.token(buffer.id.0, access);
        Ok((written, StorageBuffer { origin }))
    }

    /// Declares that `stage` reads `buffer` as a uniform buffer; bind the token with
    /// [`ShaderBind::UniformBuffer`](crate::binding::ShaderBind::UniformBuffer).
    pub fn uniform(
        &mut self,
        buffer: BufferHandle,
        stage: ShaderStage,
    ) -> Result<UniformBuffer, GraphError> {
        let access = AccessType::Uniform(stage);
        self.inner.read_buffer(buffer, access)?;
        Ok(UniformBuffer {
            origin: self.token(buffer.id.0, access),
        })
    }

    /// [`Pass::uniform`] for a block read by every stage in `stages` (a frame block the
    /// vertex and fragment shaders share; the flags a reflected binding gives): one read
    /// per stage, so the graph's barrier reaches each, and one token standing for all.
    /// `stages` must name at least one of the vertex, fragment and compute stages, and
    /// no other.
    pub fn uniform_in(
        &mut self,
        buffer: BufferHandle,
        stages: vk::ShaderStageFlags,
    ) -> Result<UniformBuffer, GraphError> {
        let known = [
            (vk::ShaderStageFlags::VERTEX, ShaderStage::Vertex),
            (vk::ShaderStageFlags::FRAGMENT, ShaderStage::Fragment),
            (vk::ShaderStageFlags::COMPUTE, ShaderStage::Compute),
        ];
        let all = known
            .iter()
            .fold(vk::ShaderStageFlags::empty(), |a, k| a | k.0);
        let listed: Vec<ShaderStage> = known
            .iter()
            .filter(|k| stages.contains(k.0))
            .map(|k| k.1)
            .collect();
        let Some((&first, rest)) = listed.split_first().filter(|_| all.contains(stages)) else {
            return Err(GraphError::UnsupportedStages {
                pass: self.inner.pass_name(),
                resource: self.inner.resource_name(buffer.id),
                stages: crate::binding::stage_words(stages),
            });
        };
        let token = self.uniform(buffer, first)?;
        for &stage in rest {
            self.inner.read_buffer(buffer, AccessType::Uniform(stage))?;
        }
        Ok(token)
    }

    /// Records a pass without draws (compute, copies). Its error stops the frame.
    pub fn record(&mut self, f: impl FnOnce(&mut Commands) -> Result<()> + 'cb) -> &mut Self {
        self.inner.record(move |c: &mut Commands| {
            c.result = f(c);
        });
        self
    }

    /// Records a pass that draws, inside its rendering scope. Compile rejects it unless
    /// the pass declares an attachment.
    pub fn render(
        &mut self,
        f: impl FnOnce(&mut RenderCommands<'_>) -> Result<()> + 'cb,
    ) -> &mut Self {
        self.inner.draws();
        self.inner.record(move |c: &mut Commands| {
            let r = f(&mut RenderCommands { inner: c });
            c.result = r;
        });
        self
    }
}

/// How a [`Renderer`] runs frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RendererDesc {
    /// Frames the CPU may record ahead of the GPU (at least 1).
    pub frames_in_flight: u32,
    /// Compile switches for every frame.
    pub compile: CompileOptions,
    /// Cached transients (and compiled graphs) unused for this many frames are freed.
    pub evict_after_frames: u64,
    /// Reuse compiled graphs across frames (off: compile every frame, for comparison).
    pub cache_compiled: bool,
    /// Two GPU timestamps per pass, read back when the frame's slot is reused. Reading
    /// them is not free on every driver: lavapipe 22.3 spends about 35 µs per query in
    /// `vkGetQueryPoolResults`, so turn them off where CPU time per pass matters.
    pub gpu_timings: bool,
}

impl Default for RendererDesc {
    fn default() -> Self {
        Self {
            frames_in_flight: 2,
            compile: CompileOptions::default(),
            evict_after_frames: 8,
            cache_compiled: true,
            gpu_timings: true,
        }
    }
}

/// Semaphores a frame's submission waits on and signals (swapchain acquire / present).
#[derive(Debug, Clone, Default)]
pub struct FrameSync {
    /// Binary semaphores to wait on, with the stages that wait.
    pub wait: Vec<(vk::Semaphore, vk::PipelineStageFlags2)>,
    /// Binary semaphores to signal when the frame's commands finish.
    pub signal: Vec<vk::Semaphore>,
}

/// What [`Renderer::render`] did on the CPU for one frame (its GPU figures arrive later,
/// in [`Renderer::last_report`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Submitted {
    /// The frame's submission serial.
    pub serial: u64,
    /// Whether the compiled graph came from the cache.
    pub cache_hit: bool,
    /// Waiting for the frame slot (the GPU finishing an older frame), ms.
    pub wait_ms: f64,
    /// Planning: compile or cache look-up, ms.
    pub plan_ms: f64,
    /// Binding and recording the command buffer, ms.
    pub record_ms: f64,
    /// `vkQueueSubmit2`, ms. Drivers that execute at submission (lavapipe runs the
    /// command buffer inside this call) put their whole GPU time here.
    pub submit_ms: f64,
}

/// Counters of the renderer's caches.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RendererStats {
    /// Frames submitted.
    pub frames: u64,
    /// Frames whose compiled graph came from the cache.
    pub compile_hits: u64,
    /// Frames that compiled.
    pub compile_misses: u64,
    /// Transient sets created (a slot meeting a compiled graph for the first time).
    pub transient_sets_created: u64,
    /// Transient sets freed for being unused.
    pub transient_sets_evicted: u64,
}

struct CachedGraph {
    key: u64,
    decl: GraphDecl,
    compiled: Arc<CompiledGraph>,
    last_used: u64,
}

/// Transients of one compiled graph in one slot. Drop order: views (destroyed by hand in
/// `Drop`), then images and buffers, then the memory blocks they are bound into.
struct TransientSet {
    shared: Arc<Shared>,
    key: u64,
    last_used: u64,
    views: HashMap<ViewKey, vk::ImageView>,
    images: Vec<Option<Image>>,
    buffers: Vec<Option<Buffer>>,
    blocks: Vec<MemoryBlock>,
}

impl Drop for TransientSet {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        for (_, view) in self.views.drain() {
            // SAFETY: nothing pending uses the view (waited above); we created it.
            unsafe { self.shared.device.destroy_image_view(view, None) };
            self.shared.count_destroyed(ObjectKind::ImageView);
        }
        self.images.clear();
        self.buffers.clear();
        self.blocks.clear();
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct ViewKey {
    resource: u32,
    range: SubresourceRange,
    sampled: bool,
}

/// The resources one frame's passes resolve their handles to, and the per-frame pools
/// they allocate from. Lent to [`Commands`] while recording.
pub(crate) struct FrameState {
    names: Vec<String>,
    bound: Vec<Bound>,
    /// Views of transients, owned by the slot's transient set (persist across frames).
    transient_views: HashMap<ViewKey, vk::ImageView>,
    /// Views of imports made for this frame, destroyed when the slot is reused.
    frame_views: Vec<vk::ImageView>,
    descriptors: DescriptorArena,
}

#[derive(Clone, Copy, Default)]
struct Bound {
    image: vk::Image,
    /// The whole-image view of an import (transients get theirs from the cache).
    import_view: vk::ImageView,
    buffer: vk::Buffer,
    desc: Option<GraphImageDesc>,
    transient: bool,
}

impl FrameState {
    pub(crate) fn resource_name(&self, r: u32) -> String {
        self.names
            .get(r as usize)
            .cloned()
            .unwrap_or_else(|| format!("#{r}"))
    }

    pub(crate) fn image(&self, r: u32) -> vk::Image {
        self.bound[r as usize].image
    }

    pub(crate) fn buffer(&self, r: u32) -> vk::Buffer {
        self.bound[r as usize].buffer
    }

    pub(crate) fn image_desc(&self, r: u32) -> Option<GraphImageDesc> {
        self.bound[r as usize].desc
    }

    /// A view of `range` of resource `r` for `access`: cached for transients, the import's
    /// own view when it fits, else made for this frame.
    pub(crate) fn view(
        &mut self,
        shared: &Shared,
        r: u32,
        range: SubresourceRange,
        access: AccessType,
    ) -> Result<vk::ImageView> {
        let b = self.bound[r as usize];
        let desc = b.desc.ok_or_else(|| {
            EngineError::InvalidArgument(format!("`{}` is not an image", self.resource_name(r)))
        })?;
        let sampled = matches!(
            access,
            AccessType::Sampled(_) | AccessType::StorageRead(_) | AccessType::StorageWrite(_)
        );
        let resolved = range.resolve(&desc).ok_or_else(|| {
            EngineError::InvalidArgument(format!("range outside `{}`", self.resource_name(r)))
        })?;
        let aspect = format_aspect(desc.format);
        let depth_stencil =
            aspect.contains(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL);
        if !b.transient && resolved == desc.full_range() && !(sampled && depth_stencil) {
            return Ok(b.import_view);
        }
        let key = ViewKey {
            resource: r,
            range: resolved,
            sampled,
        };
        if b.transient {
            if let Some(v) = self.transient_views.get(&key) {
                return Ok(*v);
            }
        }
        let cube = desc.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE);
        let view_type = match resolved.layer_count {
            6 if sampled && cube => vk::ImageViewType::CUBE,
            n if sampled && cube && n % 6 == 0 => vk::ImageViewType::CUBE_ARRAY,
            1 => vk::ImageViewType::TYPE_2D,
            _ => vk::ImageViewType::TYPE_2D_ARRAY,
        };
        // Sampling reads one aspect: a depth/stencil image is sampled through its depth.
        let aspect = if sampled && aspect.contains(vk::ImageAspectFlags::DEPTH) {
            vk::ImageAspectFlags::DEPTH
        } else {
            aspect
        };
        let info = vk::ImageViewCreateInfo::default()
            .image(b.image)
            .view_type(view_type)
            .format(desc.format)
            .subresource_range(resolved.to_vk(aspect));
        // SAFETY: the image is alive for the frame (transient of the slot, or a borrowed
        // import); the range lies inside it (resolved above).
        let view = unsafe { shared.device.create_image_view(&info, None) }
            .map_err(EngineError::vk("vkCreateImageView"))?;
        shared.count_created(ObjectKind::ImageView);
        shared.set_name(view, &format!("{} view {resolved}", self.resource_name(r)));
        if b.transient {
            self.transient_views.insert(key, view);
        } else {
            self.frame_views.push(view);
        }
        Ok(view)
    }

    pub(crate) fn allocate_set(
        &mut self,
        shared: &Shared,
        layout: &DescriptorSetLayout,
    ) -> Result<vk::DescriptorSet> {
        self.descriptors.allocate(shared, layout)
    }
}

/// Descriptor pools of one slot, reset when the slot is reused; a new pool is added only
/// when the existing ones run out.
#[derive(Default)]
struct DescriptorArena {
    pools: Vec<vk::DescriptorPool>,
    current: usize,
    /// Sets allocated since the last reset (a reset or destroying the pools frees them).
    sets: u64,
}

const SETS_PER_POOL: u32 = 256;

impl DescriptorArena {
    fn allocate(
        &mut self,
        shared: &Shared,
        layout: &DescriptorSetLayout,
    ) -> Result<vk::DescriptorSet> {
        loop {
            if self.current == self.pools.len() {
                self.pools.push(Self::new_pool(shared)?);
            }
            let layouts = [layout.raw];
            let info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(self.pools[self.current])
                .set_layouts(&layouts);
            // SAFETY: the pool belongs to this slot, which is not in flight while recording.
            match unsafe { shared.device.allocate_descriptor_sets(&info) } {
                Ok(sets) => {
                    shared.count_created(ObjectKind::DescriptorSet);
                    self.sets += 1;
                    return Ok(sets[0]);
                }
                Err(vk::Result::ERROR_OUT_OF_POOL_MEMORY | vk::Result::ERROR_FRAGMENTED_POOL) => {
                    self.current += 1;
                }
                Err(e) => return Err(EngineError::vk("vkAllocateDescriptorSets")(e)),
            }
        }
    }

    fn new_pool(shared: &Shared) -> Result<vk::DescriptorPool> {
        let n = SETS_PER_POOL * 4;
        let sizes = [
            vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            vk::DescriptorType::STORAGE_IMAGE,
            vk::DescriptorType::STORAGE_BUFFER,
            vk::DescriptorType::UNIFORM_BUFFER,
        ]
        .map(|ty| vk::DescriptorPoolSize {
            ty,
            descriptor_count: n,
        });
        let info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(SETS_PER_POOL)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; destroyed with the slot.
        let pool = unsafe { shared.device.create_descriptor_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorPool"))?;
        shared.count_created(ObjectKind::DescriptorPool);
        Ok(pool)
    }

    /// Makes every set allocated so far free again (the slot's frame has finished).
    fn reset(&mut self, shared: &Shared) -> Result<()> {
        for &pool in &self.pools {
            // SAFETY: the slot's previous frame finished (its fence was waited).
            unsafe {
                shared
                    .device
                    .reset_descriptor_pool(pool, vk::DescriptorPoolResetFlags::empty())
            }
            .map_err(EngineError::vk("vkResetDescriptorPool"))?;
        }
        shared.count_destroyed_n(ObjectKind::DescriptorSet, std::mem::take(&mut self.sets));
        self.current = 0;
        Ok(())
    }

    /// Destroys the pools (which frees their sets). The slot's frame has finished.
    fn destroy(self, shared: &Shared) {
        for pool in self.pools {
            // SAFETY: the caller waited for the slot's frame; the pools are the slot's.
            unsafe { shared.device.destroy_descriptor_pool(pool, None) };
            shared.count_destroyed(ObjectKind::DescriptorPool);
        }
        shared.count_destroyed_n(ObjectKind::DescriptorSet, self.sets);
    }
}

/// What a submitted frame needs to produce its report once it finishes.
struct Pending {
    serial: u64,
    compiled: Arc<CompiledGraph>,
    compile_ms: f64,
    cache_hit: bool,
    cpu_ms: Vec<f64>,
    wait_ms: f64,
    record_ms: f64,
}

/// One frame in flight's objects.
struct Slot {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    queries: Option<(vk::QueryPool, u32)>,
    descriptors: DescriptorArena,
    transients: Vec<TransientSet>,
    frame_views: Vec<vk::ImageView>,
    pending: Option<Pending>,
}

/// The persistent executor. See the module docs.
///
/// Thread safety: a `Renderer` records on one thread at a time (`&mut self`); its
/// submissions go through the context's queue lock, so other threads may submit to the
/// same [`Context`] concurrently.
pub struct Renderer {
    shared: Arc<Shared>,
    queue: vk::Queue,
    desc: RendererDesc,
    timestamps: bool,
    timestamp_period: f64,
    caps: DeviceCaps,
    known_formats: Vec<vk::Format>,
    graphs: Vec<CachedGraph>,
    slots: Vec<Slot>,
    frame: u64,
    stats: RendererStats,
    last_report: Option<FrameReport>,
    /// Time [`Renderer::wait_next_slot`] waited, reported with the frame that follows.
    carried_wait_ms: f64,
}

/// Cached compiled graphs kept at most.
const MAX_CACHED_GRAPHS: usize = 16;

fn structure_key(decl: &GraphDecl, options: &CompileOptions) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    decl.hash(&mut h);
    options.hash(&mut h);
    h.finish()
}

impl Renderer {
    /// A renderer on `ctx`'s queue.
    pub fn new(ctx: &Context, desc: RendererDesc) -> Result<Self> {
        if desc.frames_in_flight == 0 {
            return Err(EngineError::InvalidArgument(
                "frames in flight must be at least 1".into(),
            ));
        }
        let shared = ctx.shared().clone();
        let mut this = Self {
            shared: shared.clone(),
            queue: ctx.queue,
            desc,
            timestamps: ctx.info().timestamps && desc.gpu_timings,
            timestamp_period: ctx.info().limits.timestamp_period as f64,
            caps: device_caps(ctx, []),
            known_formats: Vec::new(),
            graphs: Vec::new(),
            slots: Vec::new(),
            frame: 0,
            stats: RendererStats::default(),
            last_report: None,
            carried_wait_ms: 0.0,
        };
        for i in 0..desc.frames_in_flight {
            let slot = this.new_slot(ctx, i)?;
            this.slots.push(slot);
        }
        Ok(this)
    }

    fn new_slot(&self, ctx: &Context, i: u32) -> Result<Slot> {
        let shared = &self.shared;
        let device = &shared.device;
        let info = vk::CommandPoolCreateInfo::default()
            .flags(vk::CommandPoolCreateFlags::TRANSIENT)
            .queue_family_index(ctx.queue_family);
        // SAFETY: valid create info; destroyed in Drop.
        let pool = unsafe { device.create_command_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateCommandPool"))?;
        shared.count_created(ObjectKind::CommandPool);
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created; only this slot uses it.
        let cmd = match unsafe { device.allocate_command_buffers(&alloc) } {
            Ok(cmds) => cmds[0],
            Err(e) => {
                destroy_slot_objects(shared, pool, 0, None);
                return Err(EngineError::vk("vkAllocateCommandBuffers")(e));
            }
        };
        shared.count_created(ObjectKind::CommandBuffer);
        let fence_info = vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
        // SAFETY: valid create info; destroyed in Drop.
        let fence = match unsafe { device.create_fence(&fence_info, None) } {
            Ok(f) => f,
            Err(e) => {
                destroy_slot_objects(shared, pool, 1, None);
                return Err(EngineError::vk("vkCreateFence")(e));
            }
        };
        shared.count_created(ObjectKind::Fence);
        ctx.set_name(pool, &format!("frame {i} command pool"));
        ctx.set_name(cmd, &format!("frame {i}"));
        ctx.set_name(fence, &format!("frame {i} fence"));
        Ok(Slot {
            pool,
            cmd,
            fence,
            queries: None,
            descriptors: DescriptorArena::default(),
            transients: Vec::new(),
            frame_views: Vec::new(),
            pending: None,
        })
    }

    /// The cache counters.
    pub fn stats(&self) -> RendererStats {
        self.stats
    }

    /// Frames in flight.
    pub fn frames_in_flight(&self) -> u32 {
        self.desc.frames_in_flight
    }

    /// The report of the newest frame known to have finished (GPU times included).
    pub fn last_report(&self) -> Option<&FrameReport> {
        self.last_report.as_ref()
    }

    /// Waits until the slot the next [`Renderer::render`] uses is free, and returns its
    /// index: per-slot objects the caller keeps (a swapchain acquire semaphore) are then
    /// safe to reuse.
    pub fn wait_next_slot(&mut self) -> Result<usize> {
        let slot = (self.frame % self.slots.len() as u64) as usize;
        self.carried_wait_ms += self.finish_slot(slot)?;
        Ok(slot)
    }

    /// Waits for every submitted frame and returns the newest one's report.
    pub fn wait_idle(&mut self) -> Result<Option<FrameReport>> {
        let mut order: Vec<usize> = (0..self.slots.len()).collect();
        order.sort_by_key(|&i| self.slots[i].pending.as_ref().map_or(0, |p| p.serial));
        for i in order {
            self.finish_slot(i)?;
        }
        Ok(self.last_report.clone())
    }

    /// Waits for slot `i`'s frame (if any), turns it into a report, frees what the frame
    /// made for itself and makes the slot's pools reusable.
    fn finish_slot(&mut self, i: usize) -> Result<f64> {
        let t0 = Instant::now();
        let device = &self.shared.device;
        let fence = self.slots[i].fence;
        // SAFETY: the fence belongs to this slot.
        unsafe {
            device.wait_for_fences(
                &[fence],
                true,
                crate::context::FENCE_TIMEOUT.as_nanos() as u64,
            )
        }
        .map_err(|e| match e {
            vk::Result::TIMEOUT => EngineError::Timeout {
                what: "frame".into(),
                timeout_ms: crate::context::FENCE_TIMEOUT.as_millis() as u64,
            },
            e => EngineError::vk("vkWaitForFences")(e),
        })?;
        let wait_ms = t0.elapsed().as_secs_f64() * 1e3;
        let slot = &mut self.slots[i];
        for view in slot.frame_views.drain(..) {
            // SAFETY: the frame that used the view has finished (fence waited).
            unsafe { device.destroy_image_view(view, None) };
            self.shared.count_destroyed(ObjectKind::ImageView);
        }
        slot.descriptors.reset(&self.shared)?;
        if let Some(p) = slot.pending.take() {
            self.shared.mark_completed(p.serial);
            let n = p.cpu_ms.len();
            let gpu: Vec<Option<f64>> = match slot.queries {
                Some((pool, _)) if n > 0 => {
                    let mut stamps = vec![0u64; n * 2];
                    // SAFETY: the frame finished, so its queries are available.
                    let got = unsafe {
                        device.get_query_pool_results(
                            pool,
                            0,
                            &mut stamps,
                            vk::QueryResultFlags::TYPE_64,
                        )
                    };
                    let period = self.timestamp_period;
                    (0..n)
                        .map(|k| {
                            got.is_ok().then(|| {
                                stamps[2 * k + 1].saturating_sub(stamps[2 * k]) as f64 * period
                                    / 1e6
                            })
                        })
                        .collect()
                }
                _ => vec![None; n],
            };
            let timings = p
                .compiled
                .schedule
                .iter()
                .zip(p.cpu_ms.iter().zip(gpu))
                .map(|(sp, (&cpu, gpu))| PassTiming {
                    name: p.compiled.passes[sp.pass.0 as usize].name.clone(),
                    gpu_ms: gpu,
                    cpu_ms: cpu,
                })
                .collect();
            self.last_report = Some(FrameReport {
                compiled: p.compiled,
                timings,
                compile_ms: p.compile_ms,
                cache_hit: p.cache_hit,
                serial: p.serial,
                wait_ms: p.wait_ms,
                record_ms: p.record_ms,
            });
        }
        Ok(wait_ms)
    }

    /// Compiles `graph`'s declaration, or returns the cached result for the same
    /// structure and options.
    fn plan(
        &mut self,
        ctx: &Context,
        graph: &Graph<'_>,
    ) -> Result<(Arc<CompiledGraph>, u64, bool)> {
        let decl = graph.decl();
        let key = structure_key(decl, &self.desc.compile);
        let cached = self.desc.cache_compiled;
        if let Some(c) = self
            .graphs
            .iter_mut()
            .find(|c| cached && c.key == key && &c.decl == decl)
        {
            c.last_used = self.frame;
            self.stats.compile_hits += 1;
            return Ok((c.compiled.clone(), key, true));
        }
        let formats: Vec<vk::Format> = decl
            .resources
            .iter()
            .filter_map(|r| r.image_desc().map(|d| d.format))
            .filter(|f| !self.known_formats.contains(f))
            .collect();
        if !formats.is_empty() {
            let more = device_caps(ctx, formats.iter().copied());
            self.caps.merge(&more);
            self.known_formats.extend(formats);
        }
        let compiled =
            Arc::new(graph.compile(&self.caps, &DeviceMemoryModel(ctx), self.desc.compile)?);
        self.stats.compile_misses += 1;
        if let Some(c) = self.graphs.iter_mut().find(|c| c.key == key) {
            // Uncached mode (or a hash collision): replace the entry, so the transients
            // keyed by it stay valid for this structure.
            c.decl = decl.clone();
            c.compiled = compiled.clone();
            c.last_used = self.frame;
            return Ok((compiled, key, false));
        }
        if self.graphs.len() >= MAX_CACHED_GRAPHS {
            let oldest = (0..self.graphs.len())
                .min_by_key(|&i| self.graphs[i].last_used)
                .unwrap_or(0);
            self.graphs.swap_remove(oldest);
        }
        self.graphs.push(CachedGraph {
            key,
            decl: decl.clone(),
            compiled: compiled.clone(),
            last_used: self.frame,
        });
        Ok((compiled, key, false))
    }

    /// The slot's transients for `compiled`, created on first use.
    fn bind_transients(
        &mut self,
        ctx: &Context,
        slot: usize,
        key: u64,
        compiled: &CompiledGraph,
        decl: &GraphDecl,
    ) -> Result<usize> {
        let frame = self.frame;
        let evict = self.desc.evict_after_frames;
        let s = &mut self.slots[slot];
        // Free what this slot has not used for a while (its frames are finished).
        let before = s.transients.len();
        s.transients
            .retain(|t| t.key == key || frame.saturating_sub(t.last_used) <= evict);
        self.stats.transient_sets_evicted += (before - s.transients.len()) as u64;
        if let Some(i) = s.transients.iter().position(|t| t.key == key) {
            s.transients[i].last_used = frame;
            return Ok(i);
        }
        let mut blocks = Vec::new();
        for (i, heap) in compiled.memory.heaps.iter().enumerate() {
            blocks.push(MemoryBlock::new(
                ctx,
                &format!("graph heap {i} ({:?})", heap.kind),
                heap.size,
                heap.alignment,
                heap.memory_type_bits,
            )?);
        }
        let n = compiled.resources.len();
        let mut images: Vec<Option<Image>> = (0..n).map(|_| None).collect();
        let mut buffers: Vec<Option<Buffer>> = (0..n).map(|_| None).collect();
        for (i, res) in compiled.resources.iter().enumerate() {
            if res.imported.is_some() {
                continue;
            }
            let Some(alloc) = compiled.memory.allocations[i] else {
                continue;
            };
            let block = &blocks[alloc.heap];
            match &decl.resources[i].kind {
                ResourceKind::Image(d) => {
                    // SAFETY: the plan placed this image at an offset aligned to its
                    // requirements inside a block sized and typed for it; the block
                    // outlives the image (TransientSet drops images first).
                    let image = unsafe {
                        Image::new_bound(
                            ctx,
                            &res.name,
                            *d,
                            res.image_usage,
                            block.memory(),
                            block.offset() + alloc.offset,
                        )
                    }?;
                    images[i] = Some(image);
                }
                ResourceKind::Buffer(d) => {
                    // SAFETY: as for images.
                    let buffer = unsafe {
                        Buffer::new_bound(
                            ctx,
                            &res.name,
                            d.size.max(1),
                            res.buffer_usage,
                            block.memory(),
                            block.offset() + alloc.offset,
                        )
                    }?;
                    buffers[i] = Some(buffer);
                }
            }
        }
        self.stats.transient_sets_created += 1;
        let s = &mut self.slots[slot];
        s.transients.push(TransientSet {
            shared: self.shared.clone(),
            key,
            last_used: frame,
            views: HashMap::new(),
            images,
            buffers,
            blocks,
        });
        Ok(s.transients.len() - 1)
    }

    /// Runs `graph` as the next frame: waits for the slot it reuses, plans, binds,
    /// records and submits without waiting for the GPU. Returns the frame's serial.
    pub fn render(
        &mut self,
        ctx: &Context,
        mut graph: Graph<'_>,
        sync: &FrameSync,
    ) -> Result<Submitted> {
        if !Arc::ptr_eq(&self.shared, ctx.shared()) {
            return Err(EngineError::InvalidArgument(
                "the renderer belongs to another context".into(),
            ));
        }
        let slot = (self.frame % self.slots.len() as u64) as usize;
        let wait_ms = self.finish_slot(slot)? + std::mem::take(&mut self.carried_wait_ms);
        let started = Instant::now();
        let (compiled, key, cache_hit) = self.plan(ctx, &graph)?;
        let compile_ms = started.elapsed().as_secs_f64() * 1e3;
        let set = self.bind_transients(ctx, slot, key, &compiled, graph.decl())?;
        self.ensure_queries(slot, compiled.schedule.len() as u32)?;

        // Resolve every resource to its real object for this frame.
        let decl = graph.decl();
        let mut bound = vec![Bound::default(); compiled.resources.len()];
        {
            let t = &self.slots[slot].transients[set];
            for (i, res) in compiled.resources.iter().enumerate() {
                let desc = decl.resources[i].image_desc().copied();
                bound[i] = match (res.imported, &t.images[i], &t.buffers[i]) {
                    (Some(ext), _, _) => match graph.imports.get(ext.0 as usize) {
                        Some(ImportObject::Image { image, view, desc }) => Bound {
                            image: *image,
                            import_view: *view,
                            desc: Some(*desc),
                            ..Bound::default()
                        },
                        Some(ImportObject::Buffer(b)) => Bound {
                            buffer: *b,
                            ..Bound::default()
                        },
                        None => {
                            return Err(EngineError::InvalidArgument(format!(
                                "imported `{}` has no object",
                                res.name
                            )))
                        }
                    },
                    (None, Some(img), _) => Bound {
                        image: img.raw,
                        desc,
                        transient: true,
                        ..Bound::default()
                    },
                    (None, _, Some(buf)) => Bound {
                        buffer: buf.raw,
                        transient: true,
                        ..Bound::default()
                    },
                    // Culled-only resources have no object; nothing scheduled uses them.
                    _ => Bound {
                        desc,
                        ..Bound::default()
                    },
                };
            }
        }
        let state = Rc::new(RefCell::new(FrameState {
            names: decl.resources.iter().map(|r| r.name.clone()).collect(),
            bound,
            transient_views: std::mem::take(&mut self.slots[slot].transients[set].views),
            frame_views: Vec::new(),
            descriptors: std::mem::take(&mut self.slots[slot].descriptors),
        }));

        let record_start = Instant::now();
        let recorded = self.record(slot, &compiled, &mut graph, &state);
        let record_ms = record_start.elapsed().as_secs_f64() * 1e3;
        // Give the caches back to the slot whatever happened.
        let state = Rc::try_unwrap(state)
            .map_err(|_| EngineError::InvalidArgument("a pass kept its Commands".into()))?
            .into_inner();
        let s = &mut self.slots[slot];
        s.transients[set].views = state.transient_views;
        s.frame_views = state.frame_views;
        s.descriptors = state.descriptors;
        let cpu_ms = recorded?;

        let submit_start = Instant::now();
        let serial = self.submit(slot, sync)?;
        let submit_ms = submit_start.elapsed().as_secs_f64() * 1e3;
        self.slots[slot].pending = Some(Pending {
            serial,
            compiled,
            compile_ms,
            cache_hit,
            cpu_ms,
            wait_ms,
            record_ms,
        });
        self.frame += 1;
        self.stats.frames += 1;
        // Compiled graphs nobody used for a while go too.
        let (frame, evict) = (self.frame, self.desc.evict_after_frames);
        self.graphs
            .retain(|g| frame.saturating_sub(g.last_used) <= evict.max(1) * 4);
        Ok(Submitted {
            serial,
            cache_hit,
            wait_ms,
            plan_ms: compile_ms,
            record_ms,
            submit_ms,
        })
    }

    fn ensure_queries(&mut self, slot: usize, passes: u32) -> Result<()> {
        if !self.timestamps || passes == 0 {
            return Ok(());
        }
        let device = &self.shared.device;
        let s = &mut self.slots[slot];
        if let Some((pool, cap)) = s.queries {
            if cap >= passes * 2 {
                return Ok(());
            }
            // SAFETY: the slot's frame finished; the pool is ours.
            unsafe { device.destroy_query_pool(pool, None) };
            self.shared.count_destroyed(ObjectKind::QueryPool);
            s.queries = None;
        }
        let cap = (passes * 2).next_power_of_two().max(16);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(cap);
        // SAFETY: valid create info; destroyed with the slot.
        let pool = unsafe { device.create_query_pool(&info, None) }
            .map_err(EngineError::vk("vkCreateQueryPool"))?;
        self.shared.count_created(ObjectKind::QueryPool);
        s.queries = Some((pool, cap));
        Ok(())
    }

    /// Records the frame into the slot's command buffer; returns per-pass CPU ms.
    fn record(
        &mut self,
        slot: usize,
        compiled: &CompiledGraph,
        graph: &mut Graph<'_>,
        state: &Rc<RefCell<FrameState>>,
    ) -> Result<Vec<f64>> {
        let shared = self.shared.clone();
        let device = &shared.device;
        let s = &self.slots[slot];
        let cmd = s.cmd;
        // SAFETY: the slot's previous frame finished (finish_slot), so its pool is idle.
        unsafe { device.reset_command_pool(s.pool, vk::CommandPoolResetFlags::empty()) }
            .map_err(EngineError::vk("vkResetCommandPool"))?;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the buffer is in the initial state after the pool reset.
        unsafe { device.begin_command_buffer(cmd, &begin) }
            .map_err(EngineError::vk("vkBeginCommandBuffer"))?;
        let queries = s.queries.map(|(p, _)| p);
        let n = compiled.schedule.len() as u32;
        if let Some(pool) = queries {
            // SAFETY: our pool, outside rendering; reset before use.
            unsafe { device.cmd_reset_query_pool(cmd, pool, 0, n * 2) };
        }
        let result = self.record_passes(&shared, cmd, queries, compiled, graph, state);
        // SAFETY: ends the recording begun above (also after an error, so the pool reset
        // at the next use finds a buffer in a valid state).
        let ended = unsafe { device.end_command_buffer(cmd) }
            .map_err(EngineError::vk("vkEndCommandBuffer"));
        let cpu = result?;
        ended?;
        Ok(cpu)
    }

    fn record_passes(
        &self,
        shared: &Arc<Shared>,
        cmd: vk::CommandBuffer,
        queries: Option<vk::QueryPool>,
        compiled: &CompiledGraph,
        graph: &mut Graph<'_>,
        state: &Rc<RefCell<FrameState>>,
    ) -> Result<Vec<f64>> {
        let device = &shared.device;
        let mut cpu_ms = Vec::with_capacity(compiled.schedule.len());
        for (i, sp) in compiled.schedule.iter().enumerate() {
            let t0 = Instant::now();
            let pass = &compiled.passes[sp.pass.0 as usize];
            shared.begin_label(cmd, &pass.name);
            if let Some(pool) = queries {
                // SAFETY: query index inside the pool (ensure_queries sized it).
                unsafe {
                    device.cmd_write_timestamp2(
                        cmd,
                        vk::PipelineStageFlags2::TOP_OF_PIPE,
                        pool,
                        2 * i as u32,
                    )
                };
            }
            record_batch(device, cmd, &sp.barriers, &state.borrow());
            let mut extent = None;
            if let Some(r) = &sp.rendering {
                begin_rendering(shared, cmd, r, &mut state.borrow_mut())?;
                extent = Some(r.extent);
            }
            let tokens = graph
                .tokens
                .get_mut(sp.pass.0 as usize)
                .map(std::mem::take)
                .unwrap_or_default();
            let record = graph.take_record(sp.pass);
            if record.is_some() || !tokens.is_empty() {
                let mut c = Commands {
                    shared: shared.clone(),
                    cmd,
                    pass: pass.name.clone(),
                    pass_id: sp.pass,
                    graph_serial: graph.serial,
                    tokens: tokens.into_iter().map(|t| (t, false)).collect(),
                    accesses: pass
                        .accesses
                        .iter()
                        .zip(&sp.access_layouts)
                        .map(|(a, &layout)| DeclaredAccess {
                            resource: a.resource.0,
                            access: a.access,
                            range: a.range,
                            layout,
                        })
                        .collect(),
                    frame: state.clone(),
                    extent,
                    result: Ok(()),
                };
                if let Some(record) = record {
                    record(&mut c);
                }
                if c.result.is_ok() {
                    c.result = c.check_tokens_bound();
                }
                if let Err(e) = c.result {
                    if sp.rendering.is_some() {
                        // SAFETY: closes the scope begun above before giving up.
                        unsafe { device.cmd_end_rendering(cmd) };
                    }
                    shared.end_label(cmd);
                    return Err(e);
                }
            }
            if sp.rendering.is_some() {
                // SAFETY: closes the rendering scope begun above.
                unsafe { device.cmd_end_rendering(cmd) };
            }
            if let Some(pool) = queries {
                // SAFETY: query index inside the pool.
                unsafe {
                    device.cmd_write_timestamp2(
                        cmd,
                        vk::PipelineStageFlags2::ALL_COMMANDS,
                        pool,
                        2 * i as u32 + 1,
                    )
                };
            }
            shared.end_label(cmd);
            cpu_ms.push(t0.elapsed().as_secs_f64() * 1e3);
        }
        record_batch(device, cmd, &compiled.final_barriers, &state.borrow());
        Ok(cpu_ms)
    }

    fn submit(&mut self, slot: usize, sync: &FrameSync) -> Result<u64> {
        let device = &self.shared.device;
        let s = &self.slots[slot];
        // SAFETY: the fence is signalled (finish_slot waited) and not in use.
        unsafe { device.reset_fences(&[s.fence]) }.map_err(EngineError::vk("vkResetFences"))?;
        let waits: Vec<_> = sync
            .wait
            .iter()
            .map(|&(sem, stage)| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(sem)
                    .stage_mask(stage)
            })
            .collect();
        let signals: Vec<_> = sync
            .signal
            .iter()
            .map(|&sem| {
                vk::SemaphoreSubmitInfo::default()
                    .semaphore(sem)
                    .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            })
            .collect();
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(s.cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals)];
        let serial = self.shared.next_submission();
        let _queue = self.shared.lock_queue();
        // SAFETY: the command buffer is executable, the fence unsignalled, the queue lock
        // held; the objects it uses outlive the frame (borrowed for the graph's lifetime,
        // owned by the slot, and owning wrappers wait for in-flight work before dropping).
        unsafe { device.queue_submit2(self.queue, &submit, s.fence) }
            .map_err(EngineError::vk("vkQueueSubmit2"))?;
        Ok(serial)
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        let device = &self.shared.device;
        // SAFETY: wait for our frames, then destroy what the slots own.
        unsafe {
            let fences: Vec<_> = self.slots.iter().map(|s| s.fence).collect();
            let _ = device.wait_for_fences(
                &fences,
                true,
                crate::context::FENCE_TIMEOUT.as_nanos() as u64,
            );
        }
        let newest = self
            .slots
            .iter()
            .filter_map(|s| s.pending.as_ref().map(|p| p.serial))
            .max();
        if let Some(serial) = newest {
            self.shared.mark_completed(serial);
        }
        for s in self.slots.drain(..) {
            // SAFETY: the slot's frame finished (fences waited above).
            unsafe {
                for view in &s.frame_views {
                    device.destroy_image_view(*view, None);
                    self.shared.count_destroyed(ObjectKind::ImageView);
                }
                if let Some((pool, _)) = s.queries {
                    device.destroy_query_pool(pool, None);
                    self.shared.count_destroyed(ObjectKind::QueryPool);
                }
            }
            s.descriptors.destroy(&self.shared);
            destroy_slot_objects(&self.shared, s.pool, 1, Some(s.fence));
            drop(s.transients);
        }
    }
}

/// Destroys a frame slot's command pool (which frees its `buffers` command buffers) and
/// its fence. Nothing pending uses them: the slot's frame finished, or never ran.
fn destroy_slot_objects(
    shared: &Shared,
    pool: vk::CommandPool,
    buffers: u64,
    fence: Option<vk::Fence>,
) {
    let device = &shared.device;
    // SAFETY: the caller guarantees nothing pending uses the pool or the fence; destroying
    // the pool frees its command buffer.
    unsafe {
        if let Some(fence) = fence {
            device.destroy_fence(fence, None);
            shared.count_destroyed(ObjectKind::Fence);
        }
        device.destroy_command_pool(pool, None);
    }
    shared.count_destroyed_n(ObjectKind::CommandBuffer, buffers);
    shared.count_destroyed(ObjectKind::CommandPool);
}

fn record_batch(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    batch: &BarrierBatch,
    state: &FrameState,
) {
    if batch.is_empty() {
        return;
    }
    let images: Vec<_> = batch
        .images
        .iter()
        .map(|b| b.to_vk(state.bound[b.resource.0 as usize].image))
        .collect();
    let buffers: Vec<_> = batch
        .buffers
        .iter()
        .map(|b| b.to_vk(state.bound[b.resource.0 as usize].buffer))
        .collect();
    let memory: Vec<_> = batch.memory.iter().map(|b| b.to_vk()).collect();
    let dep = vk::DependencyInfo::default()
        .image_memory_barriers(&images)
        .buffer_memory_barriers(&buffers)
        .memory_barriers(&memory);
    // SAFETY: every handle in the barriers is alive for the whole submission.
    unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// `vkCmdBeginRendering` for a pass's attachments, then viewport and scissor over the
/// whole render area.
fn begin_rendering(
    shared: &Shared,
    cmd: vk::CommandBuffer,
    r: &crate::graph::RenderingInfo,
    state: &mut FrameState,
) -> Result<()> {
    let mut attach = |a: &AttachmentInfo| -> Result<vk::RenderingAttachmentInfo<'static>> {
        let view = state.view(
            shared,
            a.resource.0,
            a.range,
            AccessType::ColorAttachmentWrite,
        )?;
        let mut info = vk::RenderingAttachmentInfo::default()
            .image_view(view)
            .image_layout(a.layout)
            .load_op(a.load_op)
            .store_op(a.store_op);
        if let Some(c) = a.clear {
            info = info.clear_value(c.to_vk());
        }
        if let Some(res) = &a.resolve {
            let rview = state.view(
                shared,
                res.resource.0,
                res.range,
                AccessType::ResolveDestination,
            )?;
            info = info
                .resolve_mode(res.mode)
                .resolve_image_view(rview)
                .resolve_image_layout(res.layout);
        }
        Ok(info)
    };
    let colors = r
        .color_attachments
        .iter()
        .map(&mut attach)
        .collect::<Result<Vec<_>>>()?;
    let depth = r.depth_attachment.as_ref().map(&mut attach).transpose()?;
    let area = vk::Rect2D {
        offset: vk::Offset2D::default(),
        extent: r.extent,
    };
    let mut rendering = vk::RenderingInfo::default()
        .render_area(area)
        .layer_count(r.layer_count.max(1))
        .color_attachments(&colors);
    if let (Some(d), Some(a)) = (depth.as_ref(), r.depth_attachment.as_ref()) {
        rendering = rendering.depth_attachment(d);
        // A combined depth/stencil format is attached as both, through the same view.
        let has_stencil = state
            .image_desc(a.resource.0)
            .is_some_and(|desc| format_aspect(desc.format).contains(vk::ImageAspectFlags::STENCIL));
        if has_stencil {
            rendering = rendering.stencil_attachment(d);
        }
    }
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: r.extent.width as f32,
        height: r.extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: views and images are alive; the pass's barriers put every attachment in the
    // layout named here.
    unsafe {
        shared.device.cmd_begin_rendering(cmd, &rendering);
        shared.device.cmd_set_viewport(cmd, 0, &[viewport]);
        shared.device.cmd_set_scissor(cmd, 0, &[area]);
    }
    Ok(())
}

/// Runs `graph` once on a fresh single-frame [`Renderer`] and waits for it: the one-call
/// helper for single-frame headless samples and tests.
pub fn execute(ctx: &Context, graph: Graph<'_>, options: CompileOptions) -> Result<FrameReport> {
    let mut renderer = Renderer::new(
        ctx,
        RendererDesc {
            frames_in_flight: 1,
            compile: options,
            ..RendererDesc::default()
        },
    )?;
    renderer.render(ctx, graph, &FrameSync::default())?;
    renderer
        .wait_idle()?
        .ok_or_else(|| EngineError::InvalidArgument("no frame was rendered".into()))
}
