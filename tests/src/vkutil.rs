//! Small owning Vulkan wrappers the engine does not have yet: a sampler, a descriptor set
//! with its layout and pool, and a compute pipeline. Candidates to move into `engine`.
//!
//! Each holds an `Arc` of the device owner, like the engine's resources, so drop order
//! against the [`Context`] does not matter.

use engine::context::Shared;
use engine::{vk, Context, EngineError, Result};
use std::sync::Arc;

/// An owned sampler.
pub struct Sampler {
    shared: Arc<Shared>,
    /// The raw handle.
    pub raw: vk::Sampler,
}

impl Sampler {
    /// A nearest-filtering, clamp-to-edge sampler (the `texelFetch` paths ignore it, but a
    /// combined image sampler needs one).
    pub fn nearest(ctx: &Context, name: &str) -> Result<Self> {
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device().create_sampler(&info, None) }
            .map_err(EngineError::vk("vkCreateSampler"))?;
        ctx.set_name(raw, name);
        Ok(Self {
            shared: ctx.shared().clone(),
            raw,
        })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: callers wait for work using the sampler before dropping it.
        unsafe { self.shared.device().destroy_sampler(self.raw, None) };
    }
}

/// One descriptor set, its layout and a pool sized exactly for it.
pub struct DescriptorSet {
    shared: Arc<Shared>,
    /// The set layout (for pipeline layouts).
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    /// The set.
    pub raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// Creates a layout with `bindings` (binding i has type `bindings[i]`, one descriptor,
    /// visible to `stages`), a pool and one set.
    pub fn new(
        ctx: &Context,
        name: &str,
        bindings: &[vk::DescriptorType],
        stages: vk::ShaderStageFlags,
    ) -> Result<Self> {
        let device = ctx.device();
        let layout_bindings: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(t)
                    .descriptor_count(1)
                    .stage_flags(stages)
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings);
        // SAFETY: valid create info; destroyed in Drop (or below on error).
        let layout = unsafe { device.create_descriptor_set_layout(&info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorSetLayout"))?;
        let mut set = Self {
            shared: ctx.shared().clone(),
            layout,
            pool: vk::DescriptorPool::null(),
            raw: vk::DescriptorSet::null(),
        };
        ctx.set_name(layout, &format!("{name} layout"));
        let mut sizes: Vec<vk::DescriptorPoolSize> = Vec::new();
        for &t in bindings {
            match sizes.iter_mut().find(|s| s.ty == t) {
                Some(s) => s.descriptor_count += 1,
                None => sizes.push(vk::DescriptorPoolSize {
                    ty: t,
                    descriptor_count: 1,
                }),
            }
        }
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(1)
            .pool_sizes(&sizes);
        // SAFETY: valid create info; destroyed in Drop.
        set.pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
            .map_err(EngineError::vk("vkCreateDescriptorPool"))?;
        ctx.set_name(set.pool, &format!("{name} pool"));
        let layouts = [layout];
        let alloc = vk::DescriptorSetAllocateInfo::default()
            .descriptor_pool(set.pool)
            .set_layouts(&layouts);
        // SAFETY: the pool was sized for exactly this one set.
        set.raw = unsafe { device.allocate_descriptor_sets(&alloc) }
            .map_err(EngineError::vk("vkAllocateDescriptorSets"))?[0];
        ctx.set_name(set.raw, name);
        Ok(set)
    }

    /// Writes a combined image sampler at `binding`.
    pub fn write_image(
        &self,
        binding: u32,
        view: vk::ImageView,
        layout: vk::ImageLayout,
        sampler: vk::Sampler,
    ) {
        let info = [vk::DescriptorImageInfo {
            sampler,
            image_view: view,
            image_layout: layout,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
            .image_info(&info);
        // SAFETY: the set is not in use by pending work (writes happen before recording).
        unsafe { self.shared.device().update_descriptor_sets(&[write], &[]) };
    }

    /// Writes a whole storage buffer at `binding`.
    pub fn write_storage_buffer(&self, binding: u32, buffer: vk::Buffer) {
        let info = [vk::DescriptorBufferInfo {
            buffer,
            offset: 0,
            range: vk::WHOLE_SIZE,
        }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
            .buffer_info(&info);
        // SAFETY: as in write_image.
        unsafe { self.shared.device().update_descriptor_sets(&[write], &[]) };
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        // SAFETY: callers wait for work using the set; destroying the pool frees the set.
        unsafe {
            if self.pool != vk::DescriptorPool::null() {
                self.shared
                    .device()
                    .destroy_descriptor_pool(self.pool, None);
            }
            self.shared
                .device()
                .destroy_descriptor_set_layout(self.layout, None);
        }
    }
}

/// An owned compute pipeline and its layout.
pub struct ComputePipeline {
    shared: Arc<Shared>,
    /// The pipeline.
    pub raw: vk::Pipeline,
    /// Its layout.
    pub layout: vk::PipelineLayout,
}

impl ComputePipeline {
    /// Creates a compute pipeline from SPIR-V `code` (entry point `main`).
    pub fn new(
        ctx: &Context,
        name: &str,
        code: &[u32],
        set_layouts: &[vk::DescriptorSetLayout],
        push_constants: &[vk::PushConstantRange],
    ) -> Result<Self> {
        let device = ctx.device();
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(set_layouts)
            .push_constant_ranges(push_constants);
        // SAFETY: valid create info; destroyed in Drop.
        let layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .map_err(EngineError::vk("vkCreatePipelineLayout"))?;
        let mut pipeline = Self {
            shared: ctx.shared().clone(),
            raw: vk::Pipeline::null(),
            layout,
        };
        ctx.set_name(layout, &format!("{name} layout"));
        let module_info = vk::ShaderModuleCreateInfo::default().code(code);
        // SAFETY: `code` is SPIR-V from `engine::shaders::spirv`, which checks the magic.
        let module = unsafe { device.create_shader_module(&module_info, None) }
            .map_err(EngineError::vk("vkCreateShaderModule"))?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout);
        // SAFETY: the module and layout are alive for the call.
        let created =
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) };
        // SAFETY: the module is only needed during pipeline creation.
        unsafe { device.destroy_shader_module(module, None) };
        pipeline.raw = created.map_err(|(_, e)| EngineError::vk("vkCreateComputePipelines")(e))?[0];
        ctx.set_name(pipeline.raw, name);
        Ok(pipeline)
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: callers wait for work using the pipeline before dropping it.
        unsafe {
            if self.raw != vk::Pipeline::null() {
                self.shared.device().destroy_pipeline(self.raw, None);
            }
            self.shared
                .device()
                .destroy_pipeline_layout(self.layout, None);
        }
    }
}
