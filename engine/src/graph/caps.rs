//! What compile needs to know about the device, as plain data (so tests can fake it).

use std::collections::HashMap;

use ash::vk;

use super::resource::{format_texel_size, BufferDesc, ImageDesc};

/// Device capabilities the graph validates against. Execution fills it from
/// `vkGetPhysicalDeviceFormatProperties2` (optimal tiling features) and
/// `VkPhysicalDeviceLimits`; tests build it by hand.
#[derive(Debug, Clone, Default)]
pub struct DeviceCaps {
    /// Optimal-tiling features per format. A format missing here supports nothing.
    pub format_features: HashMap<vk::Format, vk::FormatFeatureFlags2>,
    /// `framebufferColorSampleCounts`.
    pub color_sample_counts: vk::SampleCountFlags,
    /// `framebufferDepthSampleCounts`.
    pub depth_sample_counts: vk::SampleCountFlags,
    /// `supportedDepthResolveModes` (Vulkan 1.2); empty when depth resolve is unsupported.
    pub depth_resolve_modes: vk::ResolveModeFlags,
}

impl DeviceCaps {
    /// Caps with no formats and single-sampling only.
    pub fn new() -> Self {
        DeviceCaps {
            format_features: HashMap::new(),
            color_sample_counts: vk::SampleCountFlags::TYPE_1,
            depth_sample_counts: vk::SampleCountFlags::TYPE_1,
            depth_resolve_modes: vk::ResolveModeFlags::empty(),
        }
    }

    /// Sets the supported depth resolve modes.
    pub fn with_depth_resolve_modes(mut self, modes: vk::ResolveModeFlags) -> Self {
        self.depth_resolve_modes = modes;
        self
    }

    /// Adds (or replaces) the features of a format.
    pub fn with_format(mut self, format: vk::Format, features: vk::FormatFeatureFlags2) -> Self {
        self.format_features.insert(format, features);
        self
    }

    /// Adds every format of `other` (its sample counts replace these).
    pub fn merge(&mut self, other: &DeviceCaps) {
        self.format_features
            .extend(other.format_features.iter().map(|(f, v)| (*f, *v)));
        self.color_sample_counts = other.color_sample_counts;
        self.depth_sample_counts = other.depth_sample_counts;
        self.depth_resolve_modes = other.depth_resolve_modes;
    }

    /// Sets the supported framebuffer sample counts.
    pub fn with_sample_counts(
        mut self,
        color: vk::SampleCountFlags,
        depth: vk::SampleCountFlags,
    ) -> Self {
        self.color_sample_counts = color;
        self.depth_sample_counts = depth;
        self
    }

    /// Features of `format` (empty if unknown).
    pub fn features(&self, format: vk::Format) -> vk::FormatFeatureFlags2 {
        self.format_features
            .get(&format)
            .copied()
            .unwrap_or(vk::FormatFeatureFlags2::empty())
    }

    /// A plausible desktop GPU: common colour formats renderable, sampleable, storage
    /// (except sRGB storage), common depth formats as depth attachments and sampled,
    /// 1/2/4/8 samples. Meant for tests, benchmarks and tools without a device.
    pub fn typical() -> Self {
        use vk::Format as F;
        use vk::FormatFeatureFlags2 as FF;
        let transfer = FF::TRANSFER_SRC | FF::TRANSFER_DST;
        let color = FF::COLOR_ATTACHMENT | FF::COLOR_ATTACHMENT_BLEND | FF::SAMPLED_IMAGE;
        let mut caps = DeviceCaps::new().with_sample_counts(
            vk::SampleCountFlags::TYPE_1
                | vk::SampleCountFlags::TYPE_2
                | vk::SampleCountFlags::TYPE_4
                | vk::SampleCountFlags::TYPE_8,
            vk::SampleCountFlags::TYPE_1
                | vk::SampleCountFlags::TYPE_2
                | vk::SampleCountFlags::TYPE_4
                | vk::SampleCountFlags::TYPE_8,
        );
        for f in [
            F::R8G8B8A8_UNORM,
            F::B8G8R8A8_UNORM,
            F::R16G16B16A16_SFLOAT,
            F::R32G32B32A32_SFLOAT,
            F::R16G16_SFLOAT,
            F::R32_SFLOAT,
            F::R8_UNORM,
            F::B10G11R11_UFLOAT_PACK32,
            F::A2B10G10R10_UNORM_PACK32,
        ] {
            caps = caps.with_format(f, color | FF::STORAGE_IMAGE | transfer);
        }
        for f in [F::R8G8B8A8_SRGB, F::B8G8R8A8_SRGB] {
            caps = caps.with_format(f, color | transfer);
        }
        for f in [
            F::D32_SFLOAT,
            F::D16_UNORM,
            F::D24_UNORM_S8_UINT,
            F::D32_SFLOAT_S8_UINT,
        ] {
            caps = caps.with_format(
                f,
                FF::DEPTH_STENCIL_ATTACHMENT | FF::SAMPLED_IMAGE | transfer,
            );
        }
        caps.with_depth_resolve_modes(
            vk::ResolveModeFlags::SAMPLE_ZERO
                | vk::ResolveModeFlags::MIN
                | vk::ResolveModeFlags::MAX,
        )
    }
}

/// Memory needs of one resource, as `VkMemoryRequirements`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryRequirements {
    /// Bytes.
    pub size: u64,
    /// Required offset alignment (a power of two).
    pub alignment: u64,
    /// Memory types the resource may live in.
    pub memory_type_bits: u32,
}

/// Source of memory requirements for transient resources. Execution implements it with
/// `vkGetDeviceImageMemoryRequirements` / `vkGetDeviceBufferMemoryRequirements` (no
/// objects needed); tests use [`SimpleMemoryModel`].
pub trait MemoryModel {
    /// Requirements of an image created from `desc` with `usage`.
    fn image_requirements(
        &self,
        desc: &ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> MemoryRequirements;
    /// Requirements of a buffer created from `desc` with `usage`.
    fn buffer_requirements(
        &self,
        desc: &BufferDesc,
        usage: vk::BufferUsageFlags,
    ) -> MemoryRequirements;
}

/// A device-free memory model: tightly packed texels (full mip chain, all layers, all
/// samples), aligned to `image_alignment`; buffers aligned to `buffer_alignment`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SimpleMemoryModel {
    /// Image alignment (64 KiB is typical for optimal-tiling images).
    pub image_alignment: u64,
    /// Buffer alignment.
    pub buffer_alignment: u64,
    /// Memory type bits reported for every resource.
    pub memory_type_bits: u32,
}

impl Default for SimpleMemoryModel {
    fn default() -> Self {
        SimpleMemoryModel {
            image_alignment: 65536,
            buffer_alignment: 256,
            memory_type_bits: 0b1,
        }
    }
}

impl MemoryModel for SimpleMemoryModel {
    fn image_requirements(
        &self,
        desc: &ImageDesc,
        _usage: vk::ImageUsageFlags,
    ) -> MemoryRequirements {
        // Unknown formats count as 16 bytes per texel: overestimating is harmless here.
        let texel = format_texel_size(desc.format).unwrap_or(16);
        let samples = u64::from(desc.samples.as_raw().max(1));
        let mut bytes = 0u64;
        for mip in 0..desc.mip_levels.min(32) {
            let e = desc.mip_extent(mip);
            bytes = bytes.saturating_add(u64::from(e.width) * u64::from(e.height));
        }
        let size = bytes
            .saturating_mul(texel)
            .saturating_mul(samples)
            .saturating_mul(u64::from(desc.array_layers));
        MemoryRequirements {
            size: align_up(size.max(1), self.image_alignment),
            alignment: self.image_alignment,
            memory_type_bits: self.memory_type_bits,
        }
    }

    fn buffer_requirements(
        &self,
        desc: &BufferDesc,
        _usage: vk::BufferUsageFlags,
    ) -> MemoryRequirements {
        MemoryRequirements {
            size: align_up(desc.size.max(1), self.buffer_alignment),
            alignment: self.buffer_alignment,
            memory_type_bits: self.memory_type_bits,
        }
    }
}

/// Rounds `v` up to a multiple of `align` (0 or 1 mean none), saturating. Vulkan alignments
/// are powers of two, but a fake model may use anything, so no bit tricks.
pub(crate) fn align_up(v: u64, align: u64) -> u64 {
    if align <= 1 {
        return v;
    }
    v.div_ceil(align).saturating_mul(align)
}
