//! Descriptor sets and samplers, in small owning wrappers.
//!
//! [`DescriptorSet`] owns its layout, a pool sized for exactly one set, and the set, so a
//! pass can build what it binds in one call. Every binding must be written before the
//! set is bound: lavapipe 22.3.6 crashes on an unwritten sampler binding, so
//! [`DescriptorSet::new`] takes the resources up front and writes all of them.

use crate::binding::{check_static_set, ShaderBind};
use crate::context::{Context, ObjectKind, Shared};
use crate::error::{EngineError, Result};
use crate::reflect::{ReflectedLayout, ReflectedSet};
use crate::resources::{Buffer, Image};
use ash::vk;
use std::sync::Arc;

/// The layout bindings of a reflected set: each with its type, count and stages.
fn layout_bindings(set: &ReflectedSet) -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
    set.bindings
        .iter()
        .map(|b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b.binding)
                .descriptor_type(b.ty)
                .descriptor_count(b.count)
                .stage_flags(b.stages)
        })
        .collect()
}

/// One binding's resource.
#[derive(Clone, Copy)]
pub enum Binding<'a> {
    /// A combined image sampler: the image's default view in `layout`, sampled with
    /// `sampler`.
    SampledImage {
        /// The image to sample (borrowed, so it outlives the write).
        image: &'a Image,
        /// Its layout while sampled (usually SHADER_READ_ONLY_OPTIMAL).
        layout: vk::ImageLayout,
        /// The sampler.
        sampler: &'a Sampler,
    },
    /// A storage image (its default view) in GENERAL layout.
    StorageImage {
        /// The image (borrowed).
        image: &'a Image,
    },
    /// A uniform buffer, whole.
    Uniform(&'a Buffer),
    /// A storage buffer, whole.
    Storage(&'a Buffer),
}

impl<'a> Binding<'a> {
    fn kind(&self) -> vk::DescriptorType {
        match self {
            Binding::SampledImage { .. } => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            Binding::StorageImage { .. } => vk::DescriptorType::STORAGE_IMAGE,
            Binding::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Binding::Storage(_) => vk::DescriptorType::STORAGE_BUFFER,
        }
    }

    /// A sampled image in SHADER_READ_ONLY_OPTIMAL (its default view).
    pub fn sampled(image: &'a Image, sampler: &'a Sampler) -> Binding<'a> {
        Binding::SampledImage {
            image,
            layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            sampler,
        }
    }
}

/// A descriptor set layout, for sets the renderer allocates per frame
/// ([`Commands::bind_resources`](crate::commands::Commands::bind_resources)) and for
/// pipeline layouts.
pub struct DescriptorSetLayout {
    shared: Arc<Shared>,
    /// The layout.
    pub raw: vk::DescriptorSetLayout,
    /// `(binding, type)` of every binding, for sizing pools.
    pub bindings: Vec<(u32, vk::DescriptorType)>,
    /// The reflected set it was made from ([`DescriptorSetLayout::from_reflection`]).
    reflected: Option<ReflectedSet>,
}

impl DescriptorSetLayout {
    /// A layout with one descriptor per `(binding, type)`, visible to `stages`.
    pub fn new(
        ctx: &Context,
        name: &str,
        stages: vk::ShaderStageFlags,
        bindings: &[(u32, vk::DescriptorType)],
    ) -> Result<Self> {
        let vk_bindings: Vec<_> = bindings
            .iter()
            .map(|&(b, ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b)
                    .descriptor_type(ty)
                    .descriptor_count(1)
                    .stage_flags(stages)
            })
            .collect();
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe {
            ctx.device().create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings),
                None,
            )
        }
        .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        ctx.shared().count_created(ObjectKind::DescriptorSetLayout);
        ctx.set_name(raw, name);
        Ok(Self {
            shared: ctx.shared().clone(),
            raw,
            bindings: bindings.to_vec(),
            reflected: None,
        })
    }

    /// The layout of a set the shaders declare (see [`crate::reflect`]): each binding with
    /// its reflected type, count and stages. An empty set gives an empty layout (what a
    /// pipeline layout needs for a set index no shader uses).
    pub fn from_reflection(ctx: &Context, name: &str, set: &ReflectedSet) -> Result<Self> {
        let vk_bindings = layout_bindings(set);
        // SAFETY: valid create info (bindings are unique: reflection merges by number);
        // destroyed in Drop.
        let raw = unsafe {
            ctx.device().create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&vk_bindings),
                None,
            )
        }
        .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        ctx.shared().count_created(ObjectKind::DescriptorSetLayout);
        ctx.set_name(raw, name);
        Ok(Self {
            shared: ctx.shared().clone(),
            raw,
            bindings: set.bindings.iter().map(|b| (b.binding, b.ty)).collect(),
            reflected: Some(set.clone()),
        })
    }

    /// The reflected set this layout was made from, if it was.
    pub fn reflected(&self) -> Option<&ReflectedSet> {
        self.reflected.as_ref()
    }
}

impl Drop for DescriptorSetLayout {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: nothing pending uses the layout (waited above).
        unsafe {
            self.shared
                .device
                .destroy_descriptor_set_layout(self.raw, None)
        };
        self.shared.count_destroyed(ObjectKind::DescriptorSetLayout);
    }
}

/// A descriptor set with its own layout and pool; bindings are numbered 0.. in order.
pub struct DescriptorSet {
    shared: Arc<Shared>,
    /// The layout (for pipeline layouts).
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    /// The set.
    pub set: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Creates a set whose binding `i` is `bindings[i]`, visible to `stages`, and writes them all.
    pub fn new(
        ctx: &Context,
        name: &str,
        stages: vk::ShaderStageFlags,
        bindings: &[Binding<'_>],
    ) -> Result<Self> {
        let kinds: Vec<_> = bindings.iter().map(Binding::kind).collect();
        let set = Self::with_kinds(ctx, name, stages, &kinds)?;
        for (i, b) in bindings.iter().enumerate() {
            set.write(i as u32, *b);
        }
        Ok(set)
    }

    /// Creates a set with bindings of `kinds`, unwritten: the caller must [`write`](Self::write)
    /// every binding before binding the set (e.g. inside a render-graph pass, once the
    /// graph has created the transient image to sample).
    pub fn with_kinds(
        ctx: &Context,
        name: &str,
        stages: vk::ShaderStageFlags,
        kinds: &[vk::DescriptorType],
    ) -> Result<Self> {
        let layout_bindings: Vec<_> = kinds
            .iter()
            .enumerate()
            .map(|(i, k)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(*k)
                    .descriptor_count(1)
                    .stage_flags(stages)
            })
            .collect();
        Self::with_layout_bindings(ctx, name, &layout_bindings)
    }

    /// Creates the layout of `layout_bindings`, a pool for one set of it, and the set
    /// (unwritten).
    fn with_layout_bindings(
        ctx: &Context,
        name: &str,
        layout_bindings: &[vk::DescriptorSetLayoutBinding<'_>],
    ) -> Result<Self> {
        let device = ctx.device();
        // SAFETY: valid create info; destroyed in Drop.
        let layout = unsafe {
            device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(layout_bindings),
                None,
            )
        }
        .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        ctx.shared().count_created(ObjectKind::DescriptorSetLayout);
        let mut this = Self {
            shared: ctx.shared().clone(),
            layout,
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
        };
        ctx.set_name(layout, &format!("{name} layout"));
        // A pool needs at least one size, even for a set without bindings.
        let mut sizes: Vec<_> = layout_bindings
            .iter()
            .map(|b| vk::DescriptorPoolSize {
                ty: b.descriptor_type,
                descriptor_count: b.descriptor_count,
            })
            .collect();
        if sizes.is_empty() {
            sizes.push(vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: 1,
            });
        }
        // SAFETY: valid create info; destroyed in Drop.
        this.pool = unsafe {
            device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default()
                    .max_sets(1)
                    .pool_sizes(&sizes),
                None,
            )
        }
        .map_err(EngineError::vk("vkCreateDescriptorPool"))?;
        ctx.shared().count_created(ObjectKind::DescriptorPool);
        let layouts = [layout];
        // SAFETY: the pool has room for exactly this set.
        this.set = unsafe {
            device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default()
                    .descriptor_pool(this.pool)
                    .set_layouts(&layouts),
            )
        }
        .map_err(EngineError::vk("vkAllocateDescriptorSets"))?[0];
        ctx.shared().count_created(ObjectKind::DescriptorSet);
        ctx.set_name(this.set, name);
        Ok(this)
    }

    /// Writes one binding. Pending work that uses the set is waited for first, so
    /// rewriting a set in use is safe; the objects in `b` must outlive the set's use
    /// (they are borrowed here; dropping one waits for pending work too).
    pub fn write(&self, binding: u32, b: Binding<'_>) {
        self.shared.wait_if_in_flight();
        let image = match b {
            Binding::SampledImage {
                image,
                layout,
                sampler,
            } => [vk::DescriptorImageInfo {
                sampler: sampler.raw,
                image_view: image.view,
                image_layout: layout,
            }],
            Binding::StorageImage { image } => [vk::DescriptorImageInfo {
                sampler: vk::Sampler::null(),
                image_view: image.view,
                image_layout: vk::ImageLayout::GENERAL,
            }],
            _ => [vk::DescriptorImageInfo::default()],
        };
        let buffer = match b {
            Binding::Uniform(buf) | Binding::Storage(buf) => [vk::DescriptorBufferInfo {
                buffer: buf.raw,
                offset: 0,
                range: vk::WHOLE_SIZE,
            }],
            _ => [vk::DescriptorBufferInfo::default()],
        };
        let w = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(b.kind());
        let w = match b {
            Binding::SampledImage { .. } | Binding::StorageImage { .. } => w.image_info(&image),
            Binding::Uniform(_) | Binding::Storage(_) => w.buffer_info(&buffer),
        };
        // SAFETY: the referenced view, sampler or buffer is alive; the infos outlive the call;
        // callers do not update a set in use by pending work.
        unsafe { self.shared.device.update_descriptor_sets(&[w], &[]) };
    }

    /// Writes a storage buffer binding from a raw handle.
    ///
    /// # Safety
    /// `buffer` must be a live buffer of this device with `STORAGE_BUFFER` usage, alive
    /// while any command buffer that binds this set is recorded or pending. Prefer
    /// [`Commands::bind_resources`](crate::commands::Commands::bind_resources) for graph
    /// buffers.
    pub unsafe fn write_storage_buffer(&self, binding: u32, buffer: vk::Buffer) {
        self.shared.wait_if_in_flight();
        let info = [vk::DescriptorBufferInfo {
            buffer,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let w = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&info);
        // SAFETY: as in `write`.
        unsafe { self.shared.device.update_descriptor_sets(&[w], &[]) };
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: nothing pending uses the set (waited above); destroying the pool frees it.
        // Null handles (creation failed midway) are ignored by Vulkan and not counted.
        unsafe {
            self.shared.device.destroy_descriptor_pool(self.pool, None);
            self.shared
                .device
                .destroy_descriptor_set_layout(self.layout, None);
        }
        if self.set != vk::DescriptorSet::null() {
            self.shared.count_destroyed(ObjectKind::DescriptorSet);
        }
        if self.pool != vk::DescriptorPool::null() {
            self.shared.count_destroyed(ObjectKind::DescriptorPool);
        }
        self.shared.count_destroyed(ObjectKind::DescriptorSetLayout);
    }
}

/// A descriptor set written once, outside any pass, from engine images and buffers (a
/// material: its uniform block and textures), with its layout reflected from the shaders
/// that read it. Its binds are checked like [`Commands::bind_set`](crate::commands::Commands::bind_set)'s
/// when it is made, and [`Commands::bind_static_set`](crate::commands::Commands::bind_static_set)
/// checks that the pipeline declares the same set.
pub struct StaticSet {
    set: DescriptorSet,
    name: String,
    reflected: ReflectedSet,
}

impl StaticSet {
    /// Makes set `index` of `shaders` (a merged reflection: every stage that reads the
    /// set) and writes `binds` into it: each binding the shaders declare given once, with
    /// its declared type, and nothing else. Only engine resources
    /// ([`ShaderBind::Texture`], [`ShaderBind::Uniform`], [`ShaderBind::Storage`]) can
    /// be given; the error ([`BindError::StaticSet`](crate::binding::BindError::StaticSet)) names the set and the binding.
    pub fn new(
        ctx: &Context,
        name: &str,
        shaders: &ReflectedLayout,
        index: u32,
        binds: &[ShaderBind<'_>],
    ) -> Result<Self> {
        let reflected = shaders.set(index).cloned().unwrap_or(ReflectedSet {
            index,
            bindings: Vec::new(),
        });
        check_static_set(name, &shaders.shader_names(), &reflected, binds)?;
        let set = DescriptorSet::with_layout_bindings(ctx, name, &layout_bindings(&reflected))?;
        for b in binds {
            let binding = match *b {
                ShaderBind::Texture(_, image, sampler) => Binding::sampled(image, sampler),
                ShaderBind::Uniform(_, buffer) => Binding::Uniform(buffer),
                ShaderBind::Storage(_, buffer) => Binding::Storage(buffer),
                // check_static_set refused tokens.
                _ => unreachable!("a graph token in a checked static set"),
            };
            set.write(b.binding(), binding);
        }
        Ok(Self {
            set,
            name: name.into(),
            reflected,
        })
    }

    /// Its name (for messages and debuggers).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The reflected set it was made for.
    pub fn reflected(&self) -> &ReflectedSet {
        &self.reflected
    }

    /// The Vulkan set.
    pub(crate) fn raw(&self) -> vk::DescriptorSet {
        self.set.set
    }
}

/// An owned sampler.
pub struct Sampler {
    shared: Arc<Shared>,
    /// The raw handle.
    pub raw: vk::Sampler,
}

impl Sampler {
    /// A sampler with `filter` for min/mag/mip and `address` on all axes.
    pub fn new(
        ctx: &Context,
        name: &str,
        filter: vk::Filter,
        address: vk::SamplerAddressMode,
    ) -> Result<Self> {
        let mip = if filter == vk::Filter::LINEAR {
            vk::SamplerMipmapMode::LINEAR
        } else {
            vk::SamplerMipmapMode::NEAREST
        };
        Self::with_info(
            ctx,
            name,
            &vk::SamplerCreateInfo::default()
                .min_filter(filter)
                .mag_filter(filter)
                .mipmap_mode(mip)
                .address_mode_u(address)
                .address_mode_v(address)
                .address_mode_w(address)
                .max_lod(vk::LOD_CLAMP_NONE),
        )
    }

    /// A sampler from a full create info (e.g. depth compare for shadow maps).
    pub fn with_info(ctx: &Context, name: &str, info: &vk::SamplerCreateInfo<'_>) -> Result<Self> {
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_sampler(info, None) }
            .map_err(EngineError::vk("vkCreateSampler"))?;
        ctx.shared().count_created(ObjectKind::Sampler);
        ctx.set_name(raw, name);
        Ok(Self {
            shared: ctx.shared().clone(),
            raw,
        })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: nothing pending uses the sampler (waited above).
        unsafe { self.shared.device.destroy_sampler(self.raw, None) };
        self.shared.count_destroyed(ObjectKind::Sampler);
    }
}
