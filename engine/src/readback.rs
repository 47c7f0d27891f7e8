//! Headless output: copy an image to a host-visible buffer and write a PNG.
//!
//! Colour space: samples render into `R8G8B8A8_SRGB` targets, so shaders work in linear
//! light and the hardware encodes to sRGB on store; the bytes read back are therefore
//! already sRGB-encoded and go into the PNG unchanged (PNG's default space is sRGB).

use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::resources::{Buffer, Image};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::path::Path;

/// Bytes per texel of the formats readback supports.
pub fn texel_size(format: vk::Format) -> Option<u32> {
    match format {
        vk::Format::R8G8B8A8_UNORM
        | vk::Format::R8G8B8A8_SRGB
        | vk::Format::B8G8R8A8_UNORM
        | vk::Format::B8G8R8A8_SRGB => Some(4),
        vk::Format::D32_SFLOAT | vk::Format::R32_SFLOAT | vk::Format::R32_UINT => Some(4),
        vk::Format::R32G32B32A32_SFLOAT => Some(16),
        vk::Format::D16_UNORM => Some(2),
        _ => None,
    }
}

/// Records a copy of mip 0 / `layer` of `image` (which must be in `TRANSFER_SRC_OPTIMAL`
/// and single-sampled) into `buffer`, followed by a barrier that makes it host-visible.
///
/// # Safety
/// `cmd` must be a command buffer of this device in the recording state, outside a
/// rendering scope, and `image` and `buffer` must stay alive until its submission has
/// finished. Inside a render graph, use
/// [`Commands::copy_image_to_buffer`](crate::commands::Commands::copy_image_to_buffer).
pub unsafe fn record_copy_to_buffer(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: &Image,
    layer: u32,
    buffer: &Buffer,
) {
    // SAFETY: the handles come from live engine objects; the rest is the caller's contract.
    unsafe {
        record_copy_raw(
            ctx.device(),
            cmd,
            image.raw,
            image.desc.aspect(),
            image.desc.extent,
            layer,
            buffer.raw,
        )
    };
}

/// [`record_copy_to_buffer`] on raw handles, for images a render graph created: copies
/// mip 0 / `layer` (in `TRANSFER_SRC_OPTIMAL`, tightly packed rows) and makes the copy
/// visible to the host.
///
/// # Safety
/// `cmd` must be a command buffer of `device` in the recording state, outside a
/// rendering scope; `image` (in `TRANSFER_SRC_OPTIMAL`, single-sampled, with `aspect`
/// and `extent`) and `buffer` (large enough) must be live objects of `device` until the
/// submission has finished.
pub unsafe fn record_copy_raw(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    aspect: vk::ImageAspectFlags,
    extent: vk::Extent2D,
    layer: u32,
    buffer: vk::Buffer,
) {
    let region = vk::BufferImageCopy::default()
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: aspect,
            mip_level: 0,
            base_array_layer: layer,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        });
    let to_host = [vk::MemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::COPY)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .dst_stage_mask(vk::PipelineStageFlags2::HOST)
        .dst_access_mask(vk::AccessFlags2::HOST_READ)];
    // SAFETY: the caller guarantees both handles are alive until the submission finishes,
    // the image is in TRANSFER_SRC_OPTIMAL and the buffer is large enough.
    unsafe {
        device.cmd_copy_image_to_buffer(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            buffer,
            &[region],
        );
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().memory_barriers(&to_host),
        );
    }
}

/// A host-readable buffer of `size` bytes (GPU to CPU memory).
pub fn host_buffer(
    ctx: &Context,
    name: &str,
    size: u64,
    usage: vk::BufferUsageFlags,
) -> Result<Buffer> {
    Buffer::new(ctx, name, size, usage, MemoryLocation::GpuToCpu)
}

/// A host-visible buffer big enough for one layer of `image`.
pub fn readback_buffer(ctx: &Context, image: &Image) -> Result<Buffer> {
    let texel = texel_size(image.desc.format).ok_or_else(|| {
        EngineError::InvalidArgument(format!(
            "readback of format {:?} is not supported",
            image.desc.format
        ))
    })?;
    let size = image.desc.extent.width as u64 * image.desc.extent.height as u64 * texel as u64;
    Buffer::new(
        ctx,
        &format!("{} readback", image.name()),
        size,
        vk::BufferUsageFlags::TRANSFER_DST,
        MemoryLocation::GpuToCpu,
    )
}

/// Transitions `image` from `layout` to TRANSFER_SRC, copies layer `layer` and returns the
/// bytes (tightly packed rows). Waits for the GPU.
pub fn read_image(
    ctx: &Context,
    image: &Image,
    layout: vk::ImageLayout,
    layer: u32,
) -> Result<Vec<u8>> {
    let buffer = readback_buffer(ctx, image)?;
    ctx.submit_and_wait(&format!("read back {}", image.name()), |cmd| {
        let barrier = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)
            .src_access_mask(vk::AccessFlags2::MEMORY_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COPY)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(layout)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(image.raw)
            .subresource_range(image.full_range())];
        // SAFETY: recording into a command buffer in the recording state.
        unsafe {
            ctx.device().cmd_pipeline_barrier2(
                cmd,
                &vk::DependencyInfo::default().image_memory_barriers(&barrier),
            )
        };
        // SAFETY: `cmd` is recording (submit_and_wait), outside rendering; the image and
        // buffer outlive the wait.
        unsafe { record_copy_to_buffer(ctx, cmd, image, layer, &buffer) };
        Ok(())
    })?;
    Ok(buffer
        .mapped()
        .ok_or_else(|| EngineError::InvalidArgument("readback buffer is not host visible".into()))?
        .to_vec())
}

/// Writes RGBA8 pixels as a PNG, atomically: to a temporary file in the same folder,
/// then renamed, so a failure never leaves a half-written file at `path`.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<()> {
    if rgba.len() != width as usize * height as usize * 4 {
        return Err(EngineError::InvalidArgument(format!(
            "{}: {} bytes is not {width}x{height} RGBA8",
            path.display(),
            rgba.len()
        )));
    }
    let file_name = path.file_name().ok_or_else(|| {
        EngineError::InvalidArgument(format!("{}: not a file path", path.display()))
    })?;
    let tmp = path.with_file_name(format!(".{}.tmp", file_name.to_string_lossy()));
    let result = image::save_buffer_with_format(
        &tmp,
        rgba,
        width,
        height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .map_err(|e| match e {
        image::ImageError::IoError(source) => EngineError::Io {
            path: path.to_owned(),
            source,
        },
        other => EngineError::Image {
            path: path.to_owned(),
            message: other.to_string(),
        },
    })
    .and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| EngineError::Io {
            path: path.to_owned(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
