//! Graphics pipelines for dynamic rendering (no render pass objects), and compute
//! pipelines.
//!
//! A pipeline's layout is either written by hand ([`GraphicsPipelineDesc::set_layouts`]
//! and [`GraphicsPipelineDesc::push_constants`]) or, the way forward, derived from its
//! shaders by SPIR-V reflection ([`GraphicsPipelineDesc::reflect_layout`],
//! [`ComputePipelineDesc::reflect_layout`]): the pipeline then owns one
//! [`DescriptorSetLayout`] per set its shaders use ([`Pipeline::set_layout`]) and the
//! binds of a pass are checked against them
//! ([`Commands::bind_set`](crate::commands::Commands::bind_set)).

use crate::context::{Context, ObjectKind, Shared};
use crate::descriptors::DescriptorSetLayout;
use crate::error::{EngineError, Result};
use crate::reflect::{ReflectedLayout, ShaderReflection};
use ash::vk;
use std::sync::Arc;

/// Colour blending of one colour attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Blend {
    /// Write the fragment colour.
    #[default]
    Off,
    /// `src * a + dst * (1 - a)`.
    Alpha,
    /// `src + dst` (one, one).
    Additive,
}

/// The attachment blend state of `b` (write mask set by the caller).
fn blend_state(b: Blend) -> vk::PipelineColorBlendAttachmentState {
    match b {
        Blend::Off => vk::PipelineColorBlendAttachmentState::default(),
        Blend::Alpha => vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
            .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
            .alpha_blend_op(vk::BlendOp::ADD),
        Blend::Additive => vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::ONE)
            .dst_color_blend_factor(vk::BlendFactor::ONE)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ONE)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE)
            .alpha_blend_op(vk::BlendOp::ADD),
    }
}

/// Depth test settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthState {
    /// Compare operation.
    pub compare: vk::CompareOp,
    /// Whether passing fragments write depth.
    pub write: bool,
    /// Constant and slope depth bias (shadow maps), `None` for off.
    pub bias: Option<(f32, f32)>,
    /// Clamp instead of clip against near/far (needs the `depthClamp` feature).
    pub clamp: bool,
}

impl Default for DepthState {
    fn default() -> Self {
        Self {
            compare: vk::CompareOp::LESS,
            write: true,
            bias: None,
            clamp: false,
        }
    }
}

/// Everything that defines a graphics pipeline. Viewport and scissor are dynamic state.
#[derive(Debug, Clone)]
pub struct GraphicsPipelineDesc<'a> {
    /// Debug name.
    pub name: &'a str,
    /// Vertex shader SPIR-V.
    pub vertex: &'a [u32],
    /// Fragment shader SPIR-V; `None` for depth-only passes.
    pub fragment: Option<&'a [u32]>,
    /// Vertex buffer bindings.
    pub vertex_bindings: Vec<vk::VertexInputBindingDescription>,
    /// Vertex attributes.
    pub vertex_attributes: Vec<vk::VertexInputAttributeDescription>,
    /// Primitive topology.
    pub topology: vk::PrimitiveTopology,
    /// Fill, line or point polygons.
    pub polygon_mode: vk::PolygonMode,
    /// Cull mode.
    pub cull: vk::CullModeFlags,
    /// Which winding is front facing.
    pub front_face: vk::FrontFace,
    /// Line rasterization mode (`VK_EXT_line_rasterization`), `None` for default.
    pub line_mode: Option<vk::LineRasterizationModeEXT>,
    /// Line width.
    pub line_width: f32,
    /// Colour attachment formats (dynamic rendering).
    pub color_formats: Vec<vk::Format>,
    /// Depth attachment format, if any. A combined depth/stencil format is also set as
    /// the stencil attachment format.
    pub depth_format: Option<vk::Format>,
    /// Depth test, if any.
    pub depth: Option<DepthState>,
    /// Blending of every colour attachment (unless `attachment_blends` says otherwise).
    pub blend: Blend,
    /// Blending per colour attachment, in `color_formats` order; empty: `blend` for all.
    pub attachment_blends: Vec<Blend>,
    /// Depth bias set per draw with `Commands::set_depth_bias` (dynamic state) instead of
    /// from `depth.bias`.
    pub dynamic_depth_bias: bool,
    /// Colour write mask; empty disables colour writes.
    pub color_write_mask: vk::ColorComponentFlags,
    /// Samples per pixel.
    pub samples: vk::SampleCountFlags,
    /// Minimum sample shading fraction (`None`: per-pixel shading).
    pub sample_shading: Option<f32>,
    /// Descriptor set layouts (hand-written; leave empty with `reflect_layout`).
    pub set_layouts: Vec<vk::DescriptorSetLayout>,
    /// Push constant ranges (hand-written; leave empty with `reflect_layout`).
    pub push_constants: Vec<vk::PushConstantRange>,
    /// Derive the set layouts and the push-constant range from the shaders' SPIR-V
    /// ([`crate::reflect`]) instead of `set_layouts` and `push_constants`, which must
    /// then be empty. The pipeline owns the layouts it makes ([`Pipeline::set_layout`]).
    pub reflect_layout: bool,
}

impl<'a> GraphicsPipelineDesc<'a> {
    /// A triangle-list pipeline with no vertex input, no culling, one colour attachment.
    pub fn new(
        name: &'a str,
        vertex: &'a [u32],
        fragment: Option<&'a [u32]>,
        color_format: vk::Format,
    ) -> Self {
        Self {
            name,
            vertex,
            fragment,
            vertex_bindings: Vec::new(),
            vertex_attributes: Vec::new(),
            topology: vk::PrimitiveTopology::TRIANGLE_LIST,
            polygon_mode: vk::PolygonMode::FILL,
            cull: vk::CullModeFlags::NONE,
            front_face: vk::FrontFace::COUNTER_CLOCKWISE,
            line_mode: None,
            line_width: 1.0,
            color_formats: if color_format == vk::Format::UNDEFINED {
                vec![]
            } else {
                vec![color_format]
            },
            depth_format: None,
            depth: None,
            blend: Blend::Off,
            attachment_blends: Vec::new(),
            dynamic_depth_bias: false,
            color_write_mask: vk::ColorComponentFlags::RGBA,
            samples: vk::SampleCountFlags::TYPE_1,
            sample_shading: None,
            set_layouts: Vec::new(),
            push_constants: Vec::new(),
            reflect_layout: false,
        }
    }

    /// [`GraphicsPipelineDesc::new`] with the layout derived from the shaders
    /// ([`GraphicsPipelineDesc::reflect_layout`]).
    pub fn reflected(
        name: &'a str,
        vertex: &'a [u32],
        fragment: Option<&'a [u32]>,
        color_format: vk::Format,
    ) -> Self {
        Self {
            reflect_layout: true,
            ..Self::new(name, vertex, fragment, color_format)
        }
    }
}

/// Everything that defines a compute pipeline.
#[derive(Debug, Clone)]
pub struct ComputePipelineDesc<'a> {
    /// Debug name.
    pub name: &'a str,
    /// Compute shader SPIR-V.
    pub code: &'a [u32],
    /// Descriptor set layouts (hand-written; leave empty with `reflect_layout`).
    pub set_layouts: Vec<vk::DescriptorSetLayout>,
    /// Push constant ranges (hand-written; leave empty with `reflect_layout`).
    pub push_constants: Vec<vk::PushConstantRange>,
    /// Derive the layout from the shader, as [`GraphicsPipelineDesc::reflect_layout`].
    pub reflect_layout: bool,
}

impl<'a> ComputePipelineDesc<'a> {
    /// A compute pipeline whose layout is derived from `code` by reflection.
    pub fn reflected(name: &'a str, code: &'a [u32]) -> Self {
        Self {
            name,
            code,
            set_layouts: Vec::new(),
            push_constants: Vec::new(),
            reflect_layout: true,
        }
    }
}

/// The layout a pipeline derived from its shaders, and the set layouts it owns.
pub struct PipelineReflection {
    /// What the shaders declare, merged.
    pub layout: ReflectedLayout,
    /// One layout per set index, `set_layouts[i]` for set `i` (empty for unused sets).
    pub set_layouts: Vec<DescriptorSetLayout>,
}

impl PipelineReflection {
    /// Reflects `stages` (`(shader name, words)`) and creates their set layouts.
    fn new(ctx: &Context, pipeline: &str, stages: &[(String, &[u32])]) -> Result<Self> {
        let reflected = stages
            .iter()
            .map(|(name, words)| ShaderReflection::new(name, words))
            .collect::<Result<Vec<_>, _>>()?;
        let layout = ReflectedLayout::merge(&reflected)?;
        let set_layouts = layout
            .sets
            .iter()
            .map(|set| {
                DescriptorSetLayout::from_reflection(
                    ctx,
                    &format!("{pipeline} set {}", set.index),
                    set,
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            layout,
            set_layouts,
        })
    }

    fn raw_layouts(&self) -> Vec<vk::DescriptorSetLayout> {
        self.set_layouts.iter().map(|l| l.raw).collect()
    }
}

/// The layout handles and push ranges for a pipeline layout: hand-written, or reflected
/// (then `reflection` holds the set layouts the pipeline owns).
fn layout_parts(
    ctx: &Context,
    name: &str,
    reflect: bool,
    set_layouts: &[vk::DescriptorSetLayout],
    push_constants: &[vk::PushConstantRange],
    stages: &[(String, &[u32])],
) -> Result<(
    Vec<vk::DescriptorSetLayout>,
    Vec<vk::PushConstantRange>,
    Option<PipelineReflection>,
)> {
    if !reflect {
        return Ok((set_layouts.to_vec(), push_constants.to_vec(), None));
    }
    if !set_layouts.is_empty() || !push_constants.is_empty() {
        return Err(EngineError::InvalidArgument(format!(
            "pipeline '{name}': reflect_layout derives the layout from the shaders, so set_layouts and push_constants must be empty"
        )));
    }
    let r = PipelineReflection::new(ctx, name, stages)?;
    Ok((r.raw_layouts(), r.layout.push_constant_ranges(), Some(r)))
}

/// An owned pipeline and its layout.
pub struct Pipeline {
    shared: Arc<Shared>,
    /// The pipeline.
    pub raw: vk::Pipeline,
    /// Its layout.
    pub layout: vk::PipelineLayout,
    bind_point: vk::PipelineBindPoint,
    push_ranges: Vec<vk::PushConstantRange>,
    name: String,
    /// Declared after the handles, so Drop destroys the pipeline layout before these.
    reflection: Option<PipelineReflection>,
}

struct ShaderModule<'a> {
    shared: &'a Shared,
    raw: vk::ShaderModule,
}

impl Drop for ShaderModule<'_> {
    fn drop(&mut self) {
        // SAFETY: modules are only needed during pipeline creation.
        unsafe { self.shared.device.destroy_shader_module(self.raw, None) };
        self.shared.count_destroyed(ObjectKind::ShaderModule);
    }
}

fn module<'a>(ctx: &'a Context, code: &[u32], name: &str) -> Result<ShaderModule<'a>> {
    let info = vk::ShaderModuleCreateInfo::default().code(code);
    // SAFETY: code is SPIR-V words (checked by the compiler or `shaders::spirv`).
    let raw = unsafe { ctx.device().create_shader_module(&info, None) }
        .map_err(EngineError::vk("vkCreateShaderModule"))?;
    ctx.shared().count_created(ObjectKind::ShaderModule);
    ctx.set_name(raw, name);
    Ok(ShaderModule {
        shared: ctx.shared(),
        raw,
    })
}

impl Pipeline {
    /// Creates a graphics pipeline for dynamic rendering.
    pub fn graphics(ctx: &Context, desc: &GraphicsPipelineDesc<'_>) -> Result<Self> {
        let device = ctx.device();
        let mut stages_code = vec![(format!("{} vertex", desc.name), desc.vertex)];
        if let Some(f) = desc.fragment {
            stages_code.push((format!("{} fragment", desc.name), f));
        }
        let (set_layouts, push_constants, reflection) = layout_parts(
            ctx,
            desc.name,
            desc.reflect_layout,
            &desc.set_layouts,
            &desc.push_constants,
            &stages_code,
        )?;
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&push_constants);
        // SAFETY: valid create info; destroyed in Drop (or below on error).
        let layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .map_err(EngineError::vk("vkCreatePipelineLayout"))?;
        ctx.shared().count_created(ObjectKind::PipelineLayout);
        ctx.set_name(layout, &format!("{} layout", desc.name));
        let mut pipeline = Self {
            shared: ctx.shared().clone(),
            raw: vk::Pipeline::null(),
            layout,
            bind_point: vk::PipelineBindPoint::GRAPHICS,
            push_ranges: push_constants,
            name: desc.name.to_owned(),
            reflection,
        };

        let vs = module(ctx, desc.vertex, &format!("{} vs", desc.name))?;
        let fs = desc
            .fragment
            .map(|f| module(ctx, f, &format!("{} fs", desc.name)))
            .transpose()?;
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs.raw)
            .name(c"main")];
        if let Some(fs) = &fs {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs.raw)
                    .name(c"main"),
            );
        }
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(&desc.vertex_bindings)
            .vertex_attribute_descriptions(&desc.vertex_attributes);
        let assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(desc.topology);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let mut line_state = vk::PipelineRasterizationLineStateCreateInfoEXT::default();
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(desc.polygon_mode)
            .cull_mode(desc.cull)
            .front_face(desc.front_face)
            .line_width(desc.line_width);
        if desc.dynamic_depth_bias {
            raster = raster.depth_bias_enable(true);
        }
        if let Some(d) = desc.depth {
            raster = raster.depth_clamp_enable(d.clamp);
            if let Some((constant, slope)) = d.bias {
                raster = raster
                    .depth_bias_enable(true)
                    .depth_bias_constant_factor(constant)
                    .depth_bias_slope_factor(slope);
            }
        }
        if desc.line_width != 1.0 && ctx.info().features.wide_lines != vk::TRUE {
            return Err(EngineError::InvalidArgument(format!(
                "pipeline '{}' asks for line width {}, but {} does not support wideLines",
                desc.name,
                desc.line_width,
                ctx.info().name
            )));
        }
        if let Some(mode) = desc.line_mode {
            if !ctx.info().line_rasterization {
                return Err(EngineError::InvalidArgument(format!(
                    "pipeline '{}' asks for line mode {mode:?} but VK_EXT_line_rasterization is not enabled on {}",
                    desc.name,
                    ctx.info().name
                )));
            }
            let (supported, feature) = ctx.info().line_modes.supports(mode);
            if !supported {
                return Err(EngineError::InvalidArgument(format!(
                    "pipeline '{}' asks for line mode {mode:?}, but {} does not support {feature}",
                    desc.name,
                    ctx.info().name
                )));
            }
            line_state = line_state.line_rasterization_mode(mode);
            raster = raster.push_next(&mut line_state);
        }
        let mut multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(desc.samples);
        if let Some(min) = desc.sample_shading {
            multisample = multisample
                .sample_shading_enable(true)
                .min_sample_shading(min);
        }
        let depth = desc.depth.unwrap_or(DepthState {
            compare: vk::CompareOp::ALWAYS,
            write: false,
            bias: None,
            clamp: false,
        });
        let depth_stencil = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth.is_some())
            .depth_write_enable(desc.depth.is_some() && depth.write)
            .depth_compare_op(depth.compare);
        let blends = if desc.attachment_blends.is_empty() {
            vec![desc.blend; desc.color_formats.len()]
        } else if desc.attachment_blends.len() == desc.color_formats.len() {
            desc.attachment_blends.clone()
        } else {
            return Err(EngineError::InvalidArgument(format!(
                "pipeline '{}': {} attachment blends for {} colour attachments",
                desc.name,
                desc.attachment_blends.len(),
                desc.color_formats.len()
            )));
        };
        if blends.windows(2).any(|w| w[0] != w[1])
            && ctx.info().features.independent_blend != vk::TRUE
        {
            return Err(EngineError::InvalidArgument(format!(
                "pipeline '{}': different blends per attachment need the independentBlend feature, which {} lacks",
                desc.name,
                ctx.info().name
            )));
        }
        let attachments: Vec<_> = blends
            .iter()
            .map(|b| blend_state(*b).color_write_mask(desc.color_write_mask))
            .collect();
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
        let mut dynamic_states = vec![vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        if desc.dynamic_depth_bias {
            dynamic_states.push(vk::DynamicState::DEPTH_BIAS);
        }
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let depth_format = desc.depth_format.unwrap_or(vk::Format::UNDEFINED);
        let stencil_format = if crate::resources::format_aspect(depth_format)
            .contains(vk::ImageAspectFlags::STENCIL)
        {
            depth_format
        } else {
            vk::Format::UNDEFINED
        };
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&desc.color_formats)
            .depth_attachment_format(depth_format)
            .stencil_attachment_format(stencil_format);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth_stencil)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering);
        // SAFETY: all referenced state lives until this call returns.
        let raw =
            unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }
                .map_err(|(_, e)| EngineError::vk("vkCreateGraphicsPipelines")(e))?[0];
        ctx.shared().count_created(ObjectKind::Pipeline);
        ctx.set_name(raw, desc.name);
        pipeline.raw = raw;
        Ok(pipeline)
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: nothing pending uses the pipeline (waited above).
        unsafe {
            if self.raw != vk::Pipeline::null() {
                self.shared.device.destroy_pipeline(self.raw, None);
                self.shared.count_destroyed(ObjectKind::Pipeline);
            }
            self.shared
                .device
                .destroy_pipeline_layout(self.layout, None);
        }
        self.shared.count_destroyed(ObjectKind::PipelineLayout);
    }
}

impl Pipeline {
    /// Whether pushing `size` bytes at `offset` for `stages` follows the layout's push
    /// constant ranges: every byte lies in a range for each of `stages`, and `stages`
    /// covers every stage of each range that overlaps it.
    pub fn push_fits(&self, stages: vk::ShaderStageFlags, offset: u32, size: u32) -> bool {
        let end = offset as u64 + size as u64;
        size > 0
            && (offset..offset.saturating_add(size)).all(|byte| {
                let over = self.push_ranges.iter().filter(|r| {
                    byte >= r.offset && (byte as u64) < r.offset as u64 + r.size as u64
                });
                let covered = over
                    .clone()
                    .fold(vk::ShaderStageFlags::empty(), |acc, r| acc | r.stage_flags);
                covered.contains(stages) && over.clone().all(|r| stages.contains(r.stage_flags))
            })
            && end <= u32::MAX as u64
    }

    /// `GRAPHICS` or `COMPUTE`: where descriptor sets for this pipeline bind.
    pub fn bind_point(&self) -> vk::PipelineBindPoint {
        self.bind_point
    }

    /// The pipeline's debug name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// What the shaders declare, when the layout was derived from them
    /// ([`GraphicsPipelineDesc::reflect_layout`]).
    pub fn reflection(&self) -> Option<&ReflectedLayout> {
        self.reflection.as_ref().map(|r| &r.layout)
    }

    /// The layout of set `index` the pipeline derived from its shaders (`None` for a
    /// hand-written layout or an index past the last set).
    pub fn set_layout(&self, index: u32) -> Option<&DescriptorSetLayout> {
        self.reflection
            .as_ref()
            .and_then(|r| r.set_layouts.get(index as usize))
    }

    /// The push-constant ranges of the layout.
    pub fn push_ranges(&self) -> &[vk::PushConstantRange] {
        &self.push_ranges
    }

    /// Creates a compute pipeline with a hand-written layout (see also
    /// [`Pipeline::compute_with`]).
    pub fn compute(
        ctx: &Context,
        name: &str,
        code: &[u32],
        set_layouts: &[vk::DescriptorSetLayout],
        push_constants: &[vk::PushConstantRange],
    ) -> Result<Self> {
        Self::compute_with(
            ctx,
            &ComputePipelineDesc {
                name,
                code,
                set_layouts: set_layouts.to_vec(),
                push_constants: push_constants.to_vec(),
                reflect_layout: false,
            },
        )
    }

    /// Creates a compute pipeline from `desc` (its layout reflected or hand-written).
    pub fn compute_with(ctx: &Context, desc: &ComputePipelineDesc<'_>) -> Result<Self> {
        let (name, code) = (desc.name, desc.code);
        let (set_layouts, push_constants, reflection) = layout_parts(
            ctx,
            name,
            desc.reflect_layout,
            &desc.set_layouts,
            &desc.push_constants,
            &[(format!("{name} compute"), code)],
        )?;
        let layout_info = vk::PipelineLayoutCreateInfo::default()
            .set_layouts(&set_layouts)
            .push_constant_ranges(&push_constants);
        // SAFETY: valid create info; destroyed in Drop.
        let layout = unsafe { ctx.device().create_pipeline_layout(&layout_info, None) }
            .map_err(EngineError::vk("vkCreatePipelineLayout"))?;
        ctx.shared().count_created(ObjectKind::PipelineLayout);
        ctx.set_name(layout, &format!("{name} layout"));
        let mut pipeline = Self {
            shared: ctx.shared().clone(),
            raw: vk::Pipeline::null(),
            layout,
            bind_point: vk::PipelineBindPoint::COMPUTE,
            push_ranges: push_constants,
            name: name.to_owned(),
            reflection,
        };
        let cs = module(ctx, code, &format!("{name} cs"))?;
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(cs.raw)
            .name(c"main");
        let info = vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(layout);
        // SAFETY: the module and layout are alive for this call.
        let raw = unsafe {
            ctx.device()
                .create_compute_pipelines(vk::PipelineCache::null(), &[info], None)
        }
        .map_err(|(_, e)| EngineError::vk("vkCreateComputePipelines")(e))?[0];
        ctx.shared().count_created(ObjectKind::Pipeline);
        ctx.set_name(raw, name);
        pipeline.raw = raw;
        Ok(pipeline)
    }
}
