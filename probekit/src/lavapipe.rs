//! The Vulkan side of the agreement harness: draws [`Triangle`]s with lavapipe and reads
//! back every sample's colour and depth, and the resolved image.
//!
//! One [`Drawer`] owns the pipeline, attachments and readback buffers for one
//! [`DrawConfig`], so a test can draw many batches without re-creating them.
//!
//! Readback: at 1x the attachments are copied to host-visible buffers
//! ([`engine::one_shot::OneShot::read_back`], the machinery behind `read_image`); at 4x
//! transfer commands cannot address single samples, so `msaa_unpack.comp` `texelFetch`es
//! each sample (colour and the depth aspect) into storage buffers, and the resolved image
//! comes from the rendering's resolve attachment (AVERAGE), copied like a 1x image.
//! Everything is recorded into one submission per draw.

use crate::scene::{BlendMode, ColorMode, DrawConfig, Frame, Msaa, Triangle};
use crate::shaders;
use engine::descriptors::{Binding, DescriptorSet, Sampler};
use engine::one_shot::{Attachment, ImageBarrier, OneShot, Rendering, Scope};
use engine::pipeline::{Blend, DepthState, GraphicsPipelineDesc, Pipeline};
use engine::readback;
use engine::resources::{Buffer, Image, ImageDesc};
use engine::{vk, Context, EngineError, Result};
use gpu_allocator::MemoryLocation;
use std::time::{Duration, Instant};

/// Colour attachment format.
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// Depth attachment format.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Bytes per vertex in the vertex buffer: vec4 position + vec4 colour.
const VERTEX_STRIDE: u32 = 32;

/// The 4x unpack pass: compute pipeline, its descriptor set and output buffers.
struct Unpack {
    pipeline: Pipeline,
    // Kept alive for the descriptor set that refers to it.
    _sampler: Sampler,
    set: DescriptorSet,
    color_out: Buffer,
    depth_out: Buffer,
    flags: u32,
}

/// Draws triangles on lavapipe for one fixed [`DrawConfig`] and reads the results back.
pub struct Drawer<'a> {
    ctx: &'a Context,
    config: DrawConfig,
    pipeline: Pipeline,
    /// Colour attachment (multisampled at 4x); `None` for depth-only.
    color: Option<Image>,
    /// Single-sample resolve target at 4x.
    resolve: Option<Image>,
    depth: Option<Image>,
    unpack: Option<Unpack>,
    /// 1x colour, or 4x resolved colour, readback.
    color_readback: Option<Buffer>,
    /// 1x depth readback.
    depth_readback: Option<Buffer>,
    vertices: Option<Buffer>,
    vertex_count: u32,
}

fn image_barrier(
    image: &Image,
    src: Scope,
    dst: Scope,
    old_layout: vk::ImageLayout,
    new_layout: vk::ImageLayout,
) -> ImageBarrier<'_> {
    ImageBarrier::new(image, src, dst, old_layout, new_layout)
}

const COLOR_OUT: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
);
const COLOR_RW: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::COLOR_ATTACHMENT_READ.as_raw(),
    ),
);
const DEPTH_STAGES: vk::PipelineStageFlags2 = vk::PipelineStageFlags2::from_raw(
    vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS.as_raw()
        | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
);
const DEPTH_OUT: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    DEPTH_STAGES,
    vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
);
const DEPTH_RW: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    DEPTH_STAGES,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
            | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ.as_raw(),
    ),
);
/// Whatever the previous draw did with an attachment (copies, sampling, rendering): the
/// next draw discards the contents, so only ordering against earlier writes is needed.
const ANY_PREVIOUS: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    vk::PipelineStageFlags2::ALL_COMMANDS,
    vk::AccessFlags2::MEMORY_WRITE,
);
const COPY_READ: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    vk::PipelineStageFlags2::COPY,
    vk::AccessFlags2::TRANSFER_READ,
);
const COMPUTE_SAMPLE: (vk::PipelineStageFlags2, vk::AccessFlags2) = (
    vk::PipelineStageFlags2::COMPUTE_SHADER,
    vk::AccessFlags2::SHADER_SAMPLED_READ,
);

impl<'a> Drawer<'a> {
    /// Creates the pipeline, attachments and readback resources for `config`.
    pub fn new(ctx: &'a Context, config: DrawConfig) -> Result<Self> {
        let (w, h) = (config.width, config.height);
        if w == 0 || h == 0 {
            return Err(EngineError::InvalidArgument(format!("target size {w}x{h}")));
        }
        let samples = match config.msaa {
            Msaa::X1 => vk::SampleCountFlags::TYPE_1,
            Msaa::X4 => vk::SampleCountFlags::TYPE_4,
        };
        let multisampled = config.msaa == Msaa::X4;
        let has_color = config.color != ColorMode::DepthOnly;
        if !has_color && !config.depth {
            return Err(EngineError::InvalidArgument(
                "a depth-only draw needs depth on".into(),
            ));
        }

        let (vs, fs) = match config.color {
            ColorMode::DepthOnly => (shaders::AGREE_DEPTH_VERT, None),
            ColorMode::Flat => (shaders::AGREE_FLAT_VERT, Some(shaders::AGREE_FLAT_FRAG)),
            ColorMode::Smooth => (shaders::AGREE_VERT, Some(shaders::AGREE_FRAG)),
        };
        let (vs, fs) = (vs.words(), fs.map(|f| f.words()));
        let color_format = if has_color {
            COLOR_FORMAT
        } else {
            vk::Format::UNDEFINED
        };
        let mut desc =
            GraphicsPipelineDesc::new("agreement draw", &vs, fs.as_deref(), color_format);
        desc.vertex_bindings = vec![vk::VertexInputBindingDescription {
            binding: 0,
            stride: VERTEX_STRIDE,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        desc.vertex_attributes = vec![vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32A32_SFLOAT,
            offset: 0,
        }];
        if has_color {
            desc.vertex_attributes
                .push(vk::VertexInputAttributeDescription {
                    location: 1,
                    binding: 0,
                    format: vk::Format::R32G32B32A32_SFLOAT,
                    offset: 16,
                });
        }
        desc.samples = samples;
        desc.blend = match config.blend {
            BlendMode::Off => Blend::Off,
            BlendMode::Additive => Blend::Additive,
        };
        if config.depth {
            desc.depth_format = Some(DEPTH_FORMAT);
            desc.depth = Some(DepthState {
                compare: vk::CompareOp::LESS,
                write: true,
                bias: None,
                clamp: false,
            });
        }
        let pipeline = Pipeline::graphics(ctx, &desc)?;

        let color = if has_color {
            let mut usage = vk::ImageUsageFlags::COLOR_ATTACHMENT;
            usage |= if multisampled {
                vk::ImageUsageFlags::SAMPLED
            } else {
                vk::ImageUsageFlags::TRANSFER_SRC
            };
            Some(Image::new(
                ctx,
                "agreement colour",
                ImageDesc::new(COLOR_FORMAT, w, h).samples(samples),
                usage,
            )?)
        } else {
            None
        };
        let resolve = if has_color && multisampled {
            let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
            Some(Image::new(
                ctx,
                "agreement resolve",
                ImageDesc::new(COLOR_FORMAT, w, h),
                usage,
            )?)
        } else {
            None
        };
        let depth = if config.depth {
            let mut usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT;
            usage |= if multisampled {
                vk::ImageUsageFlags::SAMPLED
            } else {
                vk::ImageUsageFlags::TRANSFER_SRC
            };
            Some(Image::new(
                ctx,
                "agreement depth",
                ImageDesc::new(DEPTH_FORMAT, w, h).samples(samples),
                usage,
            )?)
        } else {
            None
        };

        let color_readback = match (&resolve, &color) {
            (Some(r), _) => Some(readback::readback_buffer(ctx, r)?),
            (None, Some(c)) => Some(readback::readback_buffer(ctx, c)?),
            _ => None,
        };
        let (depth_readback, unpack) = if multisampled {
            (
                None,
                Some(Self::create_unpack(
                    ctx,
                    w,
                    h,
                    color.as_ref(),
                    depth.as_ref(),
                )?),
            )
        } else {
            (
                depth
                    .as_ref()
                    .map(|d| readback::readback_buffer(ctx, d))
                    .transpose()?,
                None,
            )
        };
        Ok(Self {
            ctx,
            config,
            pipeline,
            color,
            resolve,
            depth,
            unpack,
            color_readback,
            depth_readback,
            vertices: None,
            vertex_count: 0,
        })
    }

    fn create_unpack(
        ctx: &Context,
        w: u32,
        h: u32,
        color: Option<&Image>,
        depth: Option<&Image>,
    ) -> Result<Unpack> {
        let code = shaders::MSAA_UNPACK_COMP.words();
        let set = DescriptorSet::with_kinds(
            ctx,
            "msaa unpack",
            vk::ShaderStageFlags::COMPUTE,
            &[
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                vk::DescriptorType::STORAGE_BUFFER,
                vk::DescriptorType::STORAGE_BUFFER,
            ],
        )?;
        let push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: 16,
        }];
        let pipeline = Pipeline::compute(ctx, "msaa unpack", &code, &[set.layout], &push)?;
        let sampler = Sampler::new(
            ctx,
            "msaa unpack sampler",
            vk::Filter::NEAREST,
            vk::SamplerAddressMode::CLAMP_TO_EDGE,
        )?;
        let per_sample = w as u64 * h as u64 * 4 * 4;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        // Absent outputs still get a (tiny) buffer: every binding must be written.
        let color_out = Buffer::new(
            ctx,
            "msaa colour samples",
            if color.is_some() { per_sample } else { 4 },
            storage,
            MemoryLocation::GpuToCpu,
        )?;
        let depth_out = Buffer::new(
            ctx,
            "msaa depth samples",
            if depth.is_some() { per_sample } else { 4 },
            storage,
            MemoryLocation::GpuToCpu,
        )?;
        // Absent images are stood in for by the present one (both are float-sampled
        // 4x images, so the descriptor type matches); the flags say not to read them.
        let stand_in = color
            .or(depth)
            .ok_or_else(|| EngineError::InvalidArgument("nothing to unpack".into()))?;
        let layout = vk::ImageLayout::READ_ONLY_OPTIMAL;
        for (binding, image) in [
            (0, color.unwrap_or(stand_in)),
            (1, depth.unwrap_or(stand_in)),
        ] {
            let b = Binding::SampledImage {
                image,
                layout,
                sampler: &sampler,
            };
            set.write(binding, b);
        }
        set.write(2, Binding::Storage(&color_out));
        set.write(3, Binding::Storage(&depth_out));
        let flags = color.is_some() as u32 | (depth.is_some() as u32) << 1;
        Ok(Unpack {
            pipeline,
            _sampler: sampler,
            set,
            color_out,
            depth_out,
            flags,
        })
    }

    /// The configuration this drawer was made for.
    pub fn config(&self) -> &DrawConfig {
        &self.config
    }

    /// Uploads `triangles` as the vertex buffer of the next [`Drawer::render`].
    pub fn set_triangles(&mut self, triangles: &[Triangle]) -> Result<()> {
        let count = triangles
            .len()
            .checked_mul(3)
            .filter(|&c| c <= u32::MAX as usize)
            .ok_or_else(|| {
                EngineError::InvalidArgument(format!(
                    "{} triangles is too many for one draw",
                    triangles.len()
                ))
            })?;
        self.vertex_count = count as u32;
        if count == 0 {
            return Ok(());
        }
        let mut bytes = Vec::with_capacity(count * VERTEX_STRIDE as usize);
        for t in triangles {
            for v in 0..3 {
                for f in t.positions[v].iter().chain(t.colors[v].iter()) {
                    bytes.extend_from_slice(&f.to_le_bytes());
                }
            }
        }
        match &mut self.vertices {
            Some(b) if b.size >= bytes.len() as u64 => b.write(0, &bytes)?,
            _ => {
                self.vertices = Some(Buffer::with_data(
                    self.ctx,
                    "agreement vertices",
                    &bytes,
                    vk::BufferUsageFlags::VERTEX_BUFFER,
                )?)
            }
        }
        Ok(())
    }

    /// Records the draw of the uploaded triangles: layout transitions, a cleared render
    /// (colour 0, depth 1.0) with resolve at 4x, and nothing else.
    fn record_draw<'r>(&'r self, cmd: &mut OneShot<'r>) -> Result<()> {
        let mut barriers = Vec::new();
        for img in self.color.iter().chain(self.resolve.iter()) {
            barriers.push(image_barrier(
                img,
                ANY_PREVIOUS,
                COLOR_RW,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ));
        }
        if let Some(d) = &self.depth {
            barriers.push(image_barrier(
                d,
                ANY_PREVIOUS,
                DEPTH_RW,
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            ));
        }
        let mut color = Vec::new();
        if let Some(c) = &self.color {
            let mut a = Attachment::cleared(
                c,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                vk::ClearValue {
                    color: vk::ClearColorValue { float32: [0.0; 4] },
                },
            );
            if let Some(r) = &self.resolve {
                a = a.resolve(
                    r,
                    vk::ResolveModeFlags::AVERAGE,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                );
            }
            color.push(a);
        }
        let depth = self.depth.as_ref().map(|d| {
            Attachment::cleared(
                d,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
            )
        });
        let rendering = Rendering {
            extent: vk::Extent2D {
                width: self.config.width,
                height: self.config.height,
            },
            color,
            depth,
        };
        let vp = self.config.viewport();
        let viewport = vk::Viewport {
            x: vp.x,
            y: vp.y,
            width: vp.width,
            height: vp.height,
            min_depth: vp.min_depth,
            max_depth: vp.max_depth,
        };
        let s = self.config.scissor();
        let scissor = vk::Rect2D {
            offset: vk::Offset2D {
                x: s.x as i32,
                y: s.y as i32,
            },
            extent: vk::Extent2D {
                width: s.width,
                height: s.height,
            },
        };
        cmd.image_barriers(&barriers);
        cmd.render(&rendering, |r| {
            r.bind_pipeline(&self.pipeline);
            r.set_viewport(viewport);
            r.set_scissor(scissor);
            if let (Some(vb), true) = (&self.vertices, self.vertex_count > 0) {
                r.bind_vertex_buffers(0, &[(vb, 0)]);
                r.draw(self.vertex_count, 1, 0, 0);
            }
            Ok(())
        })
    }

    /// Barriers taking the colour and depth attachments, as the draw left them, to `dst`
    /// in `layout`.
    fn attachment_barriers(&self, dst: Scope, layout: vk::ImageLayout) -> Vec<ImageBarrier<'_>> {
        let color = self.color.iter().map(|c| {
            image_barrier(
                c,
                COLOR_OUT,
                dst,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                layout,
            )
        });
        let depth = self.depth.iter().map(|d| {
            image_barrier(
                d,
                DEPTH_OUT,
                dst,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
                layout,
            )
        });
        color.chain(depth).collect()
    }

    /// Records the readback of everything the draw wrote into host-visible buffers.
    fn record_readback<'r>(&'r self, cmd: &mut OneShot<'r>) -> Result<()> {
        if let Some(unpack) = &self.unpack {
            let mut barriers =
                self.attachment_barriers(COMPUTE_SAMPLE, vk::ImageLayout::READ_ONLY_OPTIMAL);
            if let Some(r) = &self.resolve {
                barriers.push(image_barrier(
                    r,
                    COLOR_OUT,
                    COPY_READ,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                ));
            }
            let push: Vec<u8> = [
                self.config.width,
                self.config.height,
                self.config.msaa.count(),
                unpack.flags,
            ]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
            let to_host = [vk::MemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
                .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)];
            // The descriptor set refers to this drawer's images in READ_ONLY_OPTIMAL, the
            // layout the barrier establishes.
            cmd.image_barriers(&barriers);
            cmd.bind_pipeline(&unpack.pipeline);
            cmd.bind_descriptor_set(&unpack.pipeline, 0, &unpack.set);
            cmd.push_constant_bytes(&unpack.pipeline, vk::ShaderStageFlags::COMPUTE, 0, &push)?;
            cmd.dispatch(
                self.config.width.div_ceil(8),
                self.config.height.div_ceil(8),
                1,
            )?;
            cmd.memory_barriers(&to_host);
            if let (Some(r), Some(buf)) = (&self.resolve, &self.color_readback) {
                cmd.read_back(r, 0, buf)?;
            }
        } else {
            let barriers =
                self.attachment_barriers(COPY_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
            cmd.image_barriers(&barriers);
            if let (Some(c), Some(buf)) = (&self.color, &self.color_readback) {
                cmd.read_back(c, 0, buf)?;
            }
            if let (Some(d), Some(buf)) = (&self.depth, &self.depth_readback) {
                cmd.read_back(d, 0, buf)?;
            }
        }
        Ok(())
    }

    /// Draws `triangles` into cleared attachments and reads every sample back.
    pub fn draw(&mut self, triangles: &[Triangle]) -> Result<Frame> {
        self.set_triangles(triangles)?;
        self.ctx.one_shot("agreement draw + readback", |cmd| {
            self.record_draw(cmd)?;
            self.record_readback(cmd)
        })?;
        self.frame()
    }

    /// Submits the draw of the triangles given to [`Drawer::set_triangles`] and waits,
    /// without readback; returns the wall time of record + submit + wait (the benchmark's
    /// lavapipe time).
    pub fn render(&self) -> Result<Duration> {
        let start = Instant::now();
        self.ctx
            .one_shot("agreement draw", |cmd| self.record_draw(cmd))?;
        Ok(start.elapsed())
    }

    /// Decodes the readback buffers of the last [`Drawer::draw`].
    fn frame(&self) -> Result<Frame> {
        let (w, h, samples) = (
            self.config.width,
            self.config.height,
            self.config.msaa.count(),
        );
        let n = w as usize * h as usize;
        let not_mapped = |what: &str| {
            EngineError::InvalidArgument(format!("{what} readback buffer is not host visible"))
        };
        let texels = |bytes: &[u8], count: usize| -> Vec<[u8; 4]> {
            bytes
                .chunks_exact(4)
                .take(count)
                .map(|c| [c[0], c[1], c[2], c[3]])
                .collect()
        };
        let floats = |bytes: &[u8], count: usize| -> Vec<f32> {
            bytes
                .chunks_exact(4)
                .take(count)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        };
        let resolved = match &self.color_readback {
            Some(b) => texels(b.mapped().ok_or_else(|| not_mapped("colour"))?, n),
            None => Vec::new(),
        };
        let (color, depth) = match &self.unpack {
            Some(u) => {
                let color = if self.color.is_some() {
                    texels(
                        u.color_out.mapped().ok_or_else(|| not_mapped("sample"))?,
                        n * samples as usize,
                    )
                } else {
                    Vec::new()
                };
                let depth = if self.depth.is_some() {
                    Some(floats(
                        u.depth_out
                            .mapped()
                            .ok_or_else(|| not_mapped("depth sample"))?,
                        n * samples as usize,
                    ))
                } else {
                    None
                };
                (color, depth)
            }
            None => {
                let depth = match &self.depth_readback {
                    Some(b) => Some(floats(b.mapped().ok_or_else(|| not_mapped("depth"))?, n)),
                    None => None,
                };
                (resolved.clone(), depth)
            }
        };
        Ok(Frame {
            width: w,
            height: h,
            samples,
            color,
            resolved,
            depth,
        })
    }
}
