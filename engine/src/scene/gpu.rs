//! Uploading a [`Scene`] to the device: one vertex buffer and one index buffer for all
//! primitives, every texture through a staging buffer with its mip chain generated on
//! the device by blitting, and one sampler per distinct [`SamplerDesc`].
//!
//! A texture's format follows its use: base-colour textures are `R8G8B8A8_SRGB` (the
//! sampler decodes to linear), normal maps `R8G8B8A8_UNORM`. An image used both ways is
//! uploaded twice.

use super::{Filter, SamplerDesc, Scene, Wrap};
use crate::context::Context;
use crate::descriptors::Sampler;
use crate::error::{EngineError, Result};
use crate::resources::{Buffer, Image, ImageDesc};
use ash::vk;
use std::collections::HashMap;

/// Where one primitive's data lies in the shared buffers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GpuPrimitive {
    /// First index in the index buffer (indexed draws).
    pub first_index: u32,
    /// Vertices drawn (indices for indexed draws).
    pub count: u32,
    /// Index of the primitive's first vertex in the vertex buffer.
    pub first_vertex: u32,
    /// Whether it draws with indices.
    pub indexed: bool,
}

/// How a texture is used, which decides its format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureUse {
    /// Colour data in sRGB: `R8G8B8A8_SRGB`.
    Color,
    /// Linear data (normal maps): `R8G8B8A8_UNORM`.
    Data,
}

impl TextureUse {
    /// The image format for this use.
    pub fn format(self) -> vk::Format {
        match self {
            TextureUse::Color => vk::Format::R8G8B8A8_SRGB,
            TextureUse::Data => vk::Format::R8G8B8A8_UNORM,
        }
    }
}

/// A scene's device resources.
pub struct GpuScene {
    /// Every primitive's vertices ([`super::Vertex`]), back to back.
    pub vertices: Buffer,
    /// Every indexed primitive's `u32` indices, back to back.
    pub indices: Buffer,
    /// Per mesh, per primitive: where its data lies.
    pub primitives: Vec<Vec<GpuPrimitive>>,
    images: HashMap<(usize, TextureUse), Image>,
    samplers: HashMap<SamplerDesc, Sampler>,
    /// 1x1 white (`R8G8B8A8_SRGB`), bound where a material has no base-colour texture.
    pub white: Image,
    /// 1x1 flat normal (128, 128, 255) (`R8G8B8A8_UNORM`), bound where there is no normal map.
    pub flat_normal: Image,
    /// Nearest, repeat sampler for the 1x1 defaults.
    pub default_sampler: Sampler,
}

/// Mip levels of a full chain down to 1x1.
pub fn mip_levels(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

fn vk_filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

fn vk_wrap(w: Wrap) -> vk::SamplerAddressMode {
    match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
    }
}

/// Creates the sampler for `desc` (no mipmap filter: LOD clamped to level 0).
pub fn create_sampler(ctx: &Context, desc: &SamplerDesc) -> Result<Sampler> {
    let (mip, max_lod) = match desc.mipmap {
        Some(Filter::Linear) => (vk::SamplerMipmapMode::LINEAR, vk::LOD_CLAMP_NONE),
        Some(Filter::Nearest) => (vk::SamplerMipmapMode::NEAREST, vk::LOD_CLAMP_NONE),
        None => (vk::SamplerMipmapMode::NEAREST, 0.0),
    };
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(vk_filter(desc.mag))
        .min_filter(vk_filter(desc.min))
        .mipmap_mode(mip)
        .address_mode_u(vk_wrap(desc.wrap_u))
        .address_mode_v(vk_wrap(desc.wrap_v))
        .address_mode_w(vk::SamplerAddressMode::REPEAT)
        .max_lod(max_lod);
    Sampler::with_info(ctx, &format!("sampler {desc:?}"), &info)
}

/// Uploads RGBA8 texels as a sampled image in `format` with `mips` levels: level 0 is
/// copied from a staging buffer, each further level blitted (linear filter) from the one
/// above, and every level left in `SHADER_READ_ONLY_OPTIMAL` for fragment shaders.
pub fn upload_texture(
    ctx: &Context,
    name: &str,
    width: u32,
    height: u32,
    rgba8: &[u8],
    format: vk::Format,
    mips: u32,
) -> Result<Image> {
    if width == 0 || height == 0 || rgba8.len() as u64 != 4 * width as u64 * height as u64 {
        return Err(EngineError::InvalidArgument(format!(
            "texture '{name}': {} bytes for {width}x{height} RGBA8",
            rgba8.len()
        )));
    }
    let mips = mips.clamp(1, mip_levels(width, height));
    if mips > 1 {
        // SAFETY: a query on the context's instance and physical device.
        let props = unsafe {
            ctx.instance()
                .get_physical_device_format_properties(ctx.physical_device(), format)
        };
        let need = vk::FormatFeatureFlags::BLIT_SRC
            | vk::FormatFeatureFlags::BLIT_DST
            | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
        if !props.optimal_tiling_features.contains(need) {
            return Err(EngineError::InvalidArgument(format!(
                "texture '{name}': {format:?} cannot be blitted with a linear filter on this device, so its mip chain cannot be generated"
            )));
        }
    }
    let staging = Buffer::with_data(
        ctx,
        &format!("{name} (staging)"),
        rgba8,
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    let desc = ImageDesc {
        mip_levels: mips,
        ..ImageDesc::new(format, width, height)
    };
    let usage = vk::ImageUsageFlags::SAMPLED
        | vk::ImageUsageFlags::TRANSFER_DST
        | vk::ImageUsageFlags::TRANSFER_SRC;
    let image = Image::new(ctx, name, desc, usage)?;
    let level = |m: u32| vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: m,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    };
    let barrier =
        |range,
         src: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
         dst: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout)| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(src.0)
                .src_access_mask(src.1)
                .old_layout(src.2)
                .dst_stage_mask(dst.0)
                .dst_access_mask(dst.1)
                .new_layout(dst.2)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image.raw)
                .subresource_range(range)
        };
    use vk::{AccessFlags2 as A, ImageLayout as L, PipelineStageFlags2 as S};
    let none = (S::NONE, A::NONE, L::UNDEFINED);
    let dst = (S::ALL_TRANSFER, A::TRANSFER_WRITE, L::TRANSFER_DST_OPTIMAL);
    let src = (S::ALL_TRANSFER, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL);
    let read = (
        S::FRAGMENT_SHADER,
        A::SHADER_SAMPLED_READ,
        L::SHADER_READ_ONLY_OPTIMAL,
    );
    let device = ctx.device();
    ctx.submit_and_wait(&format!("upload {name}"), |cmd| {
        let pipeline_barrier = |barriers: &[vk::ImageMemoryBarrier2<'_>]| {
            let dep = vk::DependencyInfo::default().image_memory_barriers(barriers);
            // SAFETY: cmd is recording; the image is alive for the whole submit.
            unsafe { device.cmd_pipeline_barrier2(cmd, &dep) };
        };
        let mut all = image.full_range();
        pipeline_barrier(&[barrier(all, none, dst)]);
        let copy = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            });
        // SAFETY: staging holds width*height texels (checked above); level 0 is TRANSFER_DST.
        unsafe {
            device.cmd_copy_buffer_to_image(
                cmd,
                staging.raw,
                image.raw,
                L::TRANSFER_DST_OPTIMAL,
                &[copy],
            )
        };
        let size = |m: u32| ((width >> m).max(1) as i32, (height >> m).max(1) as i32);
        for m in 1..mips {
            pipeline_barrier(&[barrier(level(m - 1), dst, src)]);
            let (sw, sh) = size(m - 1);
            let (dw, dh) = size(m);
            let layers = |mip_level| vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level,
                base_array_layer: 0,
                layer_count: 1,
            };
            let blit = vk::ImageBlit::default()
                .src_subresource(layers(m - 1))
                .src_offsets([vk::Offset3D::default(), vk::Offset3D { x: sw, y: sh, z: 1 }])
                .dst_subresource(layers(m))
                .dst_offsets([vk::Offset3D::default(), vk::Offset3D { x: dw, y: dh, z: 1 }]);
            // SAFETY: level m-1 is TRANSFER_SRC and level m TRANSFER_DST (barriers above);
            // the format supports linear blits (checked above).
            unsafe {
                device.cmd_blit_image(
                    cmd,
                    image.raw,
                    L::TRANSFER_SRC_OPTIMAL,
                    image.raw,
                    L::TRANSFER_DST_OPTIMAL,
                    &[blit],
                    vk::Filter::LINEAR,
                )
            };
        }
        // Levels 0..mips-1 are TRANSFER_SRC, the last one TRANSFER_DST.
        let mut finals = Vec::new();
        if mips > 1 {
            all.level_count = mips - 1;
            finals.push(barrier(all, src, read));
        }
        finals.push(barrier(level(mips - 1), dst, read));
        pipeline_barrier(&finals);
        Ok(())
    })?;
    Ok(image)
}

/// Uploads a cube map: six square `size` x `size` RGBA8 faces, in Vulkan's layer order
/// +X, -X, +Y, -Y, +Z, -Z (each face's first row is t = 0, see the specification's
/// "Cube Map Face Selection"), as one cube-compatible image in `format` with a single
/// mip level. All six layers are copied from one staging buffer and left in
/// `SHADER_READ_ONLY_OPTIMAL` for fragment shaders; the image's default view is a cube
/// view ([`ImageDesc::cube`]), so it binds as a `samplerCube`.
pub fn upload_cube(
    ctx: &Context,
    name: &str,
    size: u32,
    faces: [&[u8]; 6],
    format: vk::Format,
) -> Result<Image> {
    let face_bytes = 4 * size as u64 * size as u64;
    if size == 0 || faces.iter().any(|f| f.len() as u64 != face_bytes) {
        return Err(EngineError::InvalidArgument(format!(
            "cube map '{name}': faces of {:?} bytes for {size}x{size} RGBA8",
            faces.map(|f| f.len())
        )));
    }
    let staging = Buffer::with_data(
        ctx,
        &format!("{name} (staging)"),
        &faces.concat(),
        vk::BufferUsageFlags::TRANSFER_SRC,
    )?;
    let usage = vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST;
    let image = Image::new(ctx, name, ImageDesc::cube(format, size), usage)?;
    let range = image.full_range();
    let to_dst = [vk::ImageMemoryBarrier2::default()
        .dst_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
        .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw)
        .subresource_range(range)];
    let to_read = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::FRAGMENT_SHADER)
        .dst_access_mask(vk::AccessFlags2::SHADER_SAMPLED_READ)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image.raw)
        .subresource_range(range)];
    // The faces lie back to back in the staging buffer, so one region copies all six
    // layers (layer i starts at i * face_bytes).
    let copy = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 6,
        })
        .image_extent(vk::Extent3D {
            width: size,
            height: size,
            depth: 1,
        });
    let device = ctx.device();
    ctx.submit_and_wait(&format!("upload {name}"), |cmd| {
        // SAFETY: cmd is recording; the image and the staging buffer (6 faces of
        // size*size texels, checked above) are alive for the whole submit, and the image
        // is in the layouts the barriers establish.
        unsafe {
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_dst),
            );
            device.cmd_copy_buffer_to_image(
                cmd,
                staging.raw,
                image.raw,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[copy],
            );
            device.cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&to_read),
            );
        }
        Ok(())
    })?;
    Ok(image)
}

impl GpuScene {
    /// Uploads `scene`'s geometry, textures and samplers.
    pub fn upload(ctx: &Context, scene: &Scene) -> Result<GpuScene> {
        let mut vertices = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut primitives = Vec::with_capacity(scene.meshes.len());
        for mesh in &scene.meshes {
            let mut prims = Vec::with_capacity(mesh.primitives.len());
            for p in &mesh.primitives {
                let first_vertex = u32::try_from(vertices.len()).map_err(|_| {
                    EngineError::InvalidArgument(format!(
                        "scene '{}': more than 2^32 vertices",
                        scene.source
                    ))
                })?;
                vertices.extend_from_slice(&p.vertices);
                let first_index = indices.len() as u32;
                if let Some(i) = &p.indices {
                    indices.extend_from_slice(i);
                }
                prims.push(GpuPrimitive {
                    first_index,
                    count: p.draw_count(),
                    first_vertex,
                    indexed: p.indices.is_some(),
                });
            }
            primitives.push(prims);
        }
        if vertices.is_empty() {
            // Keep the buffers valid for scenes with nothing to draw.
            vertices.push(super::Vertex::default());
        }
        if indices.is_empty() {
            indices.push(0);
        }
        let name = &scene.source;
        let vertex_buffer = Buffer::upload(
            ctx,
            &format!("{name} vertices"),
            bytemuck::cast_slice(&vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER,
        )?;
        let index_buffer = Buffer::upload(
            ctx,
            &format!("{name} indices"),
            bytemuck::cast_slice(&indices),
            vk::BufferUsageFlags::INDEX_BUFFER,
        )?;

        let mut images = HashMap::new();
        let mut samplers = HashMap::new();
        let mut want = Vec::new();
        for m in &scene.materials {
            if let Some(t) = m.base_color_texture {
                want.push((t.texture, TextureUse::Color));
            }
            if let Some(t) = m.normal_texture {
                want.push((t.texture, TextureUse::Data));
            }
        }
        for (t, usage) in want {
            let Some(texture) = scene.textures.get(t) else {
                return Err(EngineError::InvalidArgument(format!(
                    "scene '{name}': texture {t} does not exist"
                )));
            };
            if let std::collections::hash_map::Entry::Vacant(e) = samplers.entry(texture.sampler) {
                e.insert(create_sampler(ctx, &texture.sampler)?);
            }
            if images.contains_key(&(texture.image, usage)) {
                continue;
            }
            let Some(data) = scene.images.get(texture.image) else {
                return Err(EngineError::InvalidArgument(format!(
                    "scene '{name}': image {} does not exist",
                    texture.image
                )));
            };
            let mips = if texture.sampler.mipmap.is_some() {
                mip_levels(data.width, data.height)
            } else {
                1
            };
            let image = upload_texture(
                ctx,
                &format!("{name} image {} ({})", texture.image, data.name),
                data.width,
                data.height,
                &data.rgba8,
                usage.format(),
                mips,
            )?;
            images.insert((texture.image, usage), image);
        }
        let white = upload_texture(
            ctx,
            "white 1x1",
            1,
            1,
            &[255; 4],
            TextureUse::Color.format(),
            1,
        )?;
        let flat_normal = upload_texture(
            ctx,
            "flat normal 1x1",
            1,
            1,
            &[128, 128, 255, 255],
            TextureUse::Data.format(),
            1,
        )?;
        let default_sampler = create_sampler(
            ctx,
            &SamplerDesc {
                mag: Filter::Nearest,
                min: Filter::Nearest,
                mipmap: None,
                ..SamplerDesc::default()
            },
        )?;
        Ok(GpuScene {
            vertices: vertex_buffer,
            indices: index_buffer,
            primitives,
            images,
            samplers,
            white,
            flat_normal,
            default_sampler,
        })
    }

    /// The image and sampler for scene texture `texture` used as `usage`, or the 1x1
    /// default for that use when the scene has no such texture.
    pub fn texture(
        &self,
        scene: &Scene,
        texture: Option<usize>,
        usage: TextureUse,
    ) -> (&Image, &Sampler) {
        let found = texture.and_then(|t| {
            let tex = scene.textures.get(t)?;
            Some((
                self.images.get(&(tex.image, usage))?,
                self.samplers.get(&tex.sampler)?,
            ))
        });
        found.unwrap_or(match usage {
            TextureUse::Color => (&self.white, &self.default_sampler),
            TextureUse::Data => (&self.flat_normal, &self.default_sampler),
        })
    }

    /// Number of uploaded images (not counting the two defaults).
    pub fn image_count(&self) -> usize {
        self.images.len()
    }
}

/// Fills in `desc`'s vertex input for [`super::Vertex`] at binding 0: one interleaved
/// buffer, locations 0..5 (position, normal, tangent, uv0, uv1, colour) as 32-bit floats.
pub fn set_vertex_layout(desc: &mut crate::pipeline::GraphicsPipelineDesc<'_>) {
    desc.vertex_bindings = vec![vk::VertexInputBindingDescription::default()
        .binding(0)
        .stride(super::Vertex::STRIDE)
        .input_rate(vk::VertexInputRate::VERTEX)];
    desc.vertex_attributes = super::Vertex::ATTRIBUTES
        .iter()
        .map(|a| {
            vk::VertexInputAttributeDescription::default()
                .location(a.location)
                .binding(0)
                .format(match a.components {
                    1 => vk::Format::R32_SFLOAT,
                    2 => vk::Format::R32G32_SFLOAT,
                    3 => vk::Format::R32G32B32_SFLOAT,
                    _ => vk::Format::R32G32B32A32_SFLOAT,
                })
                .offset(a.offset)
        })
        .collect();
}
