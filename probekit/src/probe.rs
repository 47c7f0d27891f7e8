//! The probe harness of the shader-arithmetic and texture tests (`tests/tests/shader_math.rs`,
//! `tests/tests/texture_mip.rs`): draw one W x H frame with a probe shader pair into
//! float attachments and read every pixel back, so a shader's results on lavapipe can be
//! compared with `reference::gpu_math` and `reference::texture` value for value.
//!
//! Every helper returns [`engine::Result`]: the tests unwrap it, the driver report records
//! an error as a skipped finding.

use engine::descriptors::{Binding, DescriptorSet};
use engine::one_shot::{Attachment, ImageBarrier, Rendering, Scope};
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::readback;
use engine::resources::{Buffer, Image, ImageDesc};
use engine::shaders::Shader;
use engine::{vk, Context, EngineError, Result};

/// Probe target width: one item per pixel.
pub const W: u32 = 128;
/// Probe target height.
pub const H: u32 = 64;
/// The float attachment format results are written in.
pub const F32X4: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// Stages the probe sets and push constants are visible to.
pub const STAGES: vk::ShaderStageFlags = vk::ShaderStageFlags::from_raw(
    vk::ShaderStageFlags::VERTEX.as_raw() | vk::ShaderStageFlags::FRAGMENT.as_raw(),
);

/// Renders W x H with `vs`/`fs` into attachments of `formats` (cleared to `clear`) and
/// returns each attachment's bytes.
#[allow(clippy::too_many_arguments)]
pub fn render(
    ctx: &Context,
    vs: Shader,
    fs: Shader,
    topology: vk::PrimitiveTopology,
    vertices: u32,
    formats: &[vk::Format],
    bindings: &[Binding<'_>],
    push: &[u8],
) -> Result<Vec<Vec<u8>>> {
    let set = DescriptorSet::new(ctx, "probe set", STAGES, bindings)?;
    render_with_set(ctx, vs, fs, topology, vertices, formats, &set, push)
}

/// [`render`] with a set the caller made (and wrote as far as it chose: the driver
/// report's unwritten-binding probe leaves a binding its shader does not use unwritten).
/// An empty `push` declares no push constants.
#[allow(clippy::too_many_arguments)]
pub fn render_with_set(
    ctx: &Context,
    vs: Shader,
    fs: Shader,
    topology: vk::PrimitiveTopology,
    vertices: u32,
    formats: &[vk::Format],
    set: &DescriptorSet,
    push: &[u8],
) -> Result<Vec<Vec<u8>>> {
    let first = *formats
        .first()
        .ok_or_else(|| EngineError::InvalidArgument("a probe needs an attachment".into()))?;
    let (vs_code, fs_code) = (vs.words(), fs.words());
    let mut d = GraphicsPipelineDesc::new("probe", &vs_code, Some(&fs_code), first);
    d.color_formats = formats.to_vec();
    d.topology = topology;
    d.set_layouts = vec![set.layout];
    if !push.is_empty() {
        d.push_constants = vec![vk::PushConstantRange {
            stage_flags: STAGES,
            offset: 0,
            size: push.len() as u32,
        }];
    }
    let pipe = Pipeline::graphics(ctx, &d)?;
    let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
    let images: Vec<Image> = formats
        .iter()
        .map(|&f| Image::new(ctx, "probe target", ImageDesc::new(f, W, H), usage))
        .collect::<Result<_>>()?;
    let bufs: Vec<Buffer> = images
        .iter()
        .map(|i| readback::readback_buffer(ctx, i))
        .collect::<Result<_>>()?;
    const NOTHING: Scope = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE);
    const COLOR_WRITE: Scope = (
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
    );
    const COPY_READ: Scope = (
        vk::PipelineStageFlags2::COPY,
        vk::AccessFlags2::TRANSFER_READ,
    );
    ctx.one_shot("shader probe", |cmd| {
        let to_attachment: Vec<_> = images
            .iter()
            .map(|img| {
                ImageBarrier::new(
                    img,
                    NOTHING,
                    COLOR_WRITE,
                    vk::ImageLayout::UNDEFINED,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                )
            })
            .collect();
        let to_copy: Vec<_> = images
            .iter()
            .map(|img| {
                ImageBarrier::new(
                    img,
                    COLOR_WRITE,
                    COPY_READ,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                )
            })
            .collect();
        let clear = vk::ClearValue {
            color: vk::ClearColorValue {
                float32: [-7.0, -7.0, -7.0, -7.0],
            },
        };
        let extent = vk::Extent2D {
            width: W,
            height: H,
        };
        let rendering = Rendering {
            extent,
            color: images
                .iter()
                .map(|img| {
                    Attachment::cleared(img, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL, clear)
                })
                .collect(),
            depth: None,
        };
        cmd.image_barriers(&to_attachment);
        cmd.render(&rendering, |r| {
            r.bind_pipeline(&pipe);
            r.set_full_viewport(extent);
            r.bind_descriptor_set(&pipe, 0, set);
            if !push.is_empty() {
                r.push_constant_bytes(&pipe, STAGES, 0, push)?;
            }
            r.draw(vertices, 1, 0, 0);
            Ok(())
        })?;
        cmd.image_barriers(&to_copy);
        for (img, buf) in images.iter().zip(&bufs) {
            cmd.read_back(img, 0, buf)?;
        }
        Ok(())
    })?;
    bufs.iter()
        .map(|b| {
            b.mapped().map(<[u8]>::to_vec).ok_or_else(|| {
                EngineError::InvalidArgument("probe readback buffer is not host visible".into())
            })
        })
        .collect()
}

/// Records, and never submits, a draw with no pipeline bound (in an empty rendering
/// scope: the safe API has draws only there): the validation layer reports it
/// (`VUID-vkCmdDraw-…`) and the driver never sees it. What the tests that check the
/// validation counter, and the report's attribution of messages to probes, provoke.
pub fn record_invalid_draw(ctx: &Context) -> Result<()> {
    ctx.record_only("deliberately invalid", |cmd| {
        let nothing = Rendering {
            extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            ..Rendering::default()
        };
        cmd.render(&nothing, |r| {
            r.draw(3, 1, 0, 0);
            Ok(())
        })
    })
}

/// RGBA32F texels from read-back bytes.
pub fn floats(bytes: &[u8]) -> Vec<[f32; 4]> {
    bytemuck::cast_slice::<u8, [f32; 4]>(bytes).to_vec()
}

/// A sampled image with `levels`, uploaded and left in SHADER_READ_ONLY_OPTIMAL: `levels`
/// are tightly packed texels of `format` (each level's size is checked), level 0 first,
/// each half the previous size.
pub fn upload_texture(
    ctx: &Context,
    format: vk::Format,
    w: u32,
    h: u32,
    levels: &[Vec<u8>],
) -> Result<Image> {
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let desc = ImageDesc::new(format, w, h).mips(levels.len() as u32);
    let image = Image::new(ctx, "probe texture", desc, usage)?;
    let texel = engine::graph::format_texel_size(format)
        .ok_or_else(|| EngineError::InvalidArgument(format!("{format:?} has no texel size")))?;
    let bytes: Vec<u8> = levels.concat();
    let staging = Buffer::with_data(
        ctx,
        "probe texels",
        &bytes,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    let mut regions = Vec::new();
    let mut offset = 0u64;
    for (i, l) in levels.iter().enumerate() {
        let (lw, lh) = ((w >> i).max(1), (h >> i).max(1));
        if l.len() as u64 != u64::from(lw * lh) * texel {
            return Err(EngineError::InvalidArgument(format!(
                "level {i} has {} bytes, not {} ({lw}x{lh} texels of {format:?})",
                l.len(),
                u64::from(lw * lh) * texel
            )));
        }
        regions.push(
            vk::BufferImageCopy::default()
                .buffer_offset(offset)
                .image_subresource(vk::ImageSubresourceLayers {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    mip_level: i as u32,
                    base_array_layer: 0,
                    layer_count: 1,
                })
                .image_extent(vk::Extent3D {
                    width: lw,
                    height: lh,
                    depth: 1,
                }),
        );
        offset += l.len() as u64;
    }
    ctx.one_shot("upload probe texture", |cmd| {
        // Image and staging buffer are alive until the wait.
        cmd.upload_for_sampling(&staging, &image, &regions)
    })?;
    Ok(image)
}

/// One input of `probe_ops.glsl` (std430: a `mat4` and three `vec4`s).
#[repr(C)]
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct OpsItem {
    /// The `mat4` operand (column-major).
    pub m: [[f32; 4]; 4],
    /// First vector operand.
    pub a: [f32; 4],
    /// Second vector operand.
    pub b: [f32; 4],
    /// Third vector operand.
    pub c: [f32; 4],
}

/// Draws `items` (at most W x H, padded with zeros) through `probe_ops` operation `op`
/// with the shader pair `vs`/`fs` into attachments of `formats`, and returns each
/// attachment's bytes. More items than pixels is an [`EngineError::InvalidArgument`].
#[allow(clippy::too_many_arguments)]
pub fn render_ops(
    ctx: &Context,
    vs: Shader,
    fs: Shader,
    topology: vk::PrimitiveTopology,
    vertices: u32,
    op: u32,
    items: &[OpsItem],
    formats: &[vk::Format],
) -> Result<Vec<Vec<u8>>> {
    let n = (W * H) as usize;
    if items.len() > n {
        return Err(EngineError::InvalidArgument(format!(
            "{} probe items for {n} pixels",
            items.len()
        )));
    }
    let mut all = items.to_vec();
    all.resize(n, OpsItem::default());
    let buf = Buffer::with_data(
        ctx,
        "probe items",
        bytemuck::cast_slice(&all),
        vk::BufferUsageFlags::STORAGE_BUFFER,
    )?;
    let push: Vec<u8> = [op, W, H, 0].iter().flat_map(|v| v.to_le_bytes()).collect();
    render(
        ctx,
        vs,
        fs,
        topology,
        vertices,
        formats,
        &[Binding::Storage(&buf)],
        &push,
    )
}

/// What lavapipe stores for each of `values` written by a fragment shader to an
/// `R8G8B8A8_SRGB` colour attachment (`probe_ops` operation 5 writes the value to all
/// four channels: rgb through the sRGB encode, alpha linearly), in batches of W x H.
pub fn srgb_store(ctx: &Context, values: &[f32]) -> Result<Vec<[u8; 4]>> {
    let mut out = Vec::with_capacity(values.len());
    for batch in values.chunks((W * H) as usize) {
        let items: Vec<OpsItem> = batch
            .iter()
            .map(|&v| OpsItem {
                a: [v; 4],
                ..OpsItem::default()
            })
            .collect();
        let images = render_ops(
            ctx,
            crate::shaders::PROBE_FULLSCREEN_VERT,
            crate::shaders::PROBE_MATH_FRAG,
            vk::PrimitiveTopology::TRIANGLE_LIST,
            3,
            5,
            &items,
            &[vk::Format::R8G8B8A8_SRGB, F32X4],
        )?;
        // One byte vector per format: [0] is the sRGB attachment.
        out.extend(
            images[0]
                .chunks_exact(4)
                .take(batch.len())
                .map(|c| [c[0], c[1], c[2], c[3]]),
        );
    }
    Ok(out)
}
