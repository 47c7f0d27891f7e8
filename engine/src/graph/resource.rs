//! Resource descriptions, handles and subresource ranges.

use std::fmt;

use ash::vk;

use super::access::ResourceState;

/// Index of a resource in its graph (stable across versions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ResourceId(pub u32);

/// Index of a pass in its graph, in declaration order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PassId(pub u32);

/// A versioned handle to an image of the graph. Each write returns a new version; only the
/// newest version may be used, which keeps the declared data flow acyclic and explicit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageHandle {
    /// The resource.
    pub id: ResourceId,
    /// Version: 0 before any write, +1 per writing pass access.
    pub version: u32,
}

/// A versioned handle to a buffer of the graph (see [`ImageHandle`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferHandle {
    /// The resource.
    pub id: ResourceId,
    /// Version: 0 before any write, +1 per writing pass access.
    pub version: u32,
}

/// Opaque identity of an imported resource. Execution maps it to the real `vk::Image` /
/// `vk::Buffer`, so the graph (and its tests) need no device objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ExternalId(pub u64);

/// Description of an image: what a transient image is created from, and what the graph
/// validates imported images against. Usage flags are not part of it: the graph derives
/// them from the declared accesses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    /// Texel format.
    pub format: vk::Format,
    /// Width and height of mip level 0.
    pub extent: vk::Extent2D,
    /// Samples per texel (a single `SampleCountFlags` bit).
    pub samples: vk::SampleCountFlags,
    /// Mip levels.
    pub mip_levels: u32,
    /// Array layers (a cube map has six).
    pub array_layers: u32,
    /// Create flags, e.g. `CUBE_COMPATIBLE`.
    pub flags: vk::ImageCreateFlags,
}

impl ImageDesc {
    /// A single-sample, single-mip, single-layer 2D image.
    pub fn new(format: vk::Format, width: u32, height: u32) -> Self {
        ImageDesc {
            format,
            extent: vk::Extent2D { width, height },
            samples: vk::SampleCountFlags::TYPE_1,
            mip_levels: 1,
            array_layers: 1,
            flags: vk::ImageCreateFlags::empty(),
        }
    }

    /// A cube map: six layers, cube-compatible.
    pub fn cube(format: vk::Format, size: u32) -> Self {
        ImageDesc {
            array_layers: 6,
            flags: vk::ImageCreateFlags::CUBE_COMPATIBLE,
            ..ImageDesc::new(format, size, size)
        }
    }

    /// Sets the sample count.
    pub fn samples(mut self, samples: vk::SampleCountFlags) -> Self {
        self.samples = samples;
        self
    }

    /// Sets the number of mip levels.
    pub fn mips(mut self, mip_levels: u32) -> Self {
        self.mip_levels = mip_levels;
        self
    }

    /// Sets the number of array layers.
    pub fn layers(mut self, array_layers: u32) -> Self {
        self.array_layers = array_layers;
        self
    }

    /// Extent of a mip level (never zero).
    pub fn mip_extent(&self, mip: u32) -> vk::Extent2D {
        vk::Extent2D {
            width: (self.extent.width >> mip.min(31)).max(1),
            height: (self.extent.height >> mip.min(31)).max(1),
        }
    }

    /// Aspect flags of the format (depth and/or stencil, else colour).
    pub fn aspect(&self) -> vk::ImageAspectFlags {
        format_aspect(self.format)
    }

    /// The whole image as a range.
    pub fn full_range(&self) -> SubresourceRange {
        SubresourceRange {
            base_mip: 0,
            mip_count: self.mip_levels,
            base_layer: 0,
            layer_count: self.array_layers,
        }
    }

    /// The create info execution should use for a transient image with the derived usage.
    /// Memory is bound by execution at the offset the memory plan gives.
    pub fn to_create_info(&self, usage: vk::ImageUsageFlags) -> vk::ImageCreateInfo<'static> {
        vk::ImageCreateInfo::default()
            .flags(self.flags)
            .image_type(vk::ImageType::TYPE_2D)
            .format(self.format)
            .extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            })
            .mip_levels(self.mip_levels)
            .array_layers(self.array_layers)
            .samples(self.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
    }
}

/// Description of a buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct BufferDesc {
    /// Size in bytes.
    pub size: u64,
}

/// An existing image handed to the graph, e.g. a swapchain image or a readback target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImportedImage {
    /// Identity execution maps to the real image.
    pub external: ExternalId,
    /// What the image is (format, extent, ...), for validation and barrier ranges.
    pub desc: ImageDesc,
    /// State of every subresource when the graph starts.
    pub initial: ResourceState,
    /// State to leave every subresource in when the graph ends (a trailing barrier batch);
    /// `None` leaves it wherever the last pass left it.
    pub final_state: Option<ResourceState>,
    /// The usage flags the real image has, when known: compile checks every access.
    pub usage: Option<vk::ImageUsageFlags>,
}

impl ImportedImage {
    /// Imports `desc` in state `initial`, leaving it where the last pass leaves it.
    pub fn new(external: ExternalId, desc: ImageDesc, initial: ResourceState) -> Self {
        ImportedImage {
            external,
            desc,
            initial,
            final_state: None,
            usage: None,
        }
    }

    /// States the real image's usage flags, so compile can check every access.
    pub fn with_usage(mut self, usage: vk::ImageUsageFlags) -> Self {
        self.usage = Some(usage);
        self
    }

    /// Requests a final state, e.g. [`ResourceState::TRANSFER_SRC`] for readback.
    pub fn with_final(mut self, state: ResourceState) -> Self {
        self.final_state = Some(state);
        self
    }
}

/// An existing buffer handed to the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImportedBuffer {
    /// Identity execution maps to the real buffer.
    pub external: ExternalId,
    /// Size in bytes.
    pub desc: BufferDesc,
    /// State when the graph starts (layout ignored).
    pub initial: ResourceState,
    /// State to leave it in when the graph ends (layout ignored).
    pub final_state: Option<ResourceState>,
    /// The usage flags the real buffer has, when known: compile checks every access.
    pub usage: Option<vk::BufferUsageFlags>,
}

impl ImportedBuffer {
    /// Imports a buffer of `size` bytes in state `initial`.
    pub fn new(external: ExternalId, size: u64, initial: ResourceState) -> Self {
        ImportedBuffer {
            external,
            desc: BufferDesc { size },
            initial,
            final_state: None,
            usage: None,
        }
    }

    /// States the real buffer's usage flags, so compile can check every access.
    pub fn with_usage(mut self, usage: vk::BufferUsageFlags) -> Self {
        self.usage = Some(usage);
        self
    }

    /// Requests a final state.
    pub fn with_final(mut self, state: ResourceState) -> Self {
        self.final_state = Some(state);
        self
    }
}

/// Mip levels × array layers of an image a pass touches. Counts of
/// [`SubresourceRange::REMAINING`] extend to the end of the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SubresourceRange {
    /// First mip level.
    pub base_mip: u32,
    /// Number of mip levels.
    pub mip_count: u32,
    /// First array layer.
    pub base_layer: u32,
    /// Number of array layers.
    pub layer_count: u32,
}

impl SubresourceRange {
    /// "To the end of the image" for a count.
    pub const REMAINING: u32 = u32::MAX;

    /// Every mip and layer.
    pub const ALL: SubresourceRange = SubresourceRange {
        base_mip: 0,
        mip_count: Self::REMAINING,
        base_layer: 0,
        layer_count: Self::REMAINING,
    };

    /// One mip level, all layers.
    pub const fn mip(mip: u32) -> Self {
        SubresourceRange {
            base_mip: mip,
            mip_count: 1,
            base_layer: 0,
            layer_count: Self::REMAINING,
        }
    }

    /// One array layer (e.g. one cube face), all mips.
    pub const fn layer(layer: u32) -> Self {
        SubresourceRange {
            base_mip: 0,
            mip_count: Self::REMAINING,
            base_layer: layer,
            layer_count: 1,
        }
    }

    /// One mip of one layer.
    pub const fn single(mip: u32, layer: u32) -> Self {
        SubresourceRange {
            base_mip: mip,
            mip_count: 1,
            base_layer: layer,
            layer_count: 1,
        }
    }

    /// Resolves `REMAINING` against `desc`; `None` if out of bounds or empty.
    pub fn resolve(self, desc: &ImageDesc) -> Option<SubresourceRange> {
        let mips = if self.mip_count == Self::REMAINING {
            desc.mip_levels.checked_sub(self.base_mip)?
        } else {
            self.mip_count
        };
        let layers = if self.layer_count == Self::REMAINING {
            desc.array_layers.checked_sub(self.base_layer)?
        } else {
            self.layer_count
        };
        let mip_end = self.base_mip.checked_add(mips)?;
        let layer_end = self.base_layer.checked_add(layers)?;
        if mips == 0 || layers == 0 || mip_end > desc.mip_levels || layer_end > desc.array_layers {
            return None;
        }
        Some(SubresourceRange {
            base_mip: self.base_mip,
            mip_count: mips,
            base_layer: self.base_layer,
            layer_count: layers,
        })
    }

    /// The Vulkan range with the given aspect.
    pub fn to_vk(self, aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: aspect,
            base_mip_level: self.base_mip,
            level_count: self.mip_count,
            base_array_layer: self.base_layer,
            layer_count: self.layer_count,
        }
    }
}

impl fmt::Display for SubresourceRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let end = |base: u32, count: u32| {
            if count == Self::REMAINING {
                "..".to_string()
            } else {
                format!("{}", base as u64 + count as u64)
            }
        };
        write!(
            f,
            "mips {}..{} layers {}..{}",
            self.base_mip,
            end(self.base_mip, self.mip_count),
            self.base_layer,
            end(self.base_layer, self.layer_count)
        )
    }
}

/// Clear value of an attachment. Own type (not `vk::ClearValue`, a union) so compiled
/// graphs stay comparable and printable.
#[derive(Debug, Clone, Copy, PartialEq)]
// Hash by bit pattern, for the compiled-graph cache key (equal values hash equally).
pub enum ClearValue {
    /// Colour as four floats (converted by execution for integer formats if needed).
    Color([f32; 4]),
    /// Depth and stencil.
    DepthStencil {
        /// Depth value.
        depth: f32,
        /// Stencil value.
        stencil: u32,
    },
}

impl std::hash::Hash for ClearValue {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        match *self {
            ClearValue::Color(c) => {
                0u8.hash(state);
                c.map(f32::to_bits).hash(state);
            }
            ClearValue::DepthStencil { depth, stencil } => {
                1u8.hash(state);
                (depth.to_bits(), stencil).hash(state);
            }
        }
    }
}

impl ClearValue {
    /// Depth `depth`, stencil 0: the usual depth clear (1.0 for a `LESS` test).
    pub const fn depth(depth: f32) -> ClearValue {
        ClearValue::DepthStencil { depth, stencil: 0 }
    }

    /// The Vulkan clear value.
    pub fn to_vk(self) -> vk::ClearValue {
        match self {
            ClearValue::Color(c) => vk::ClearValue {
                color: vk::ClearColorValue { float32: c },
            },
            ClearValue::DepthStencil { depth, stencil } => vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue { depth, stencil },
            },
        }
    }
}

/// Aspect flags of a format: depth and/or stencil for depth formats, else colour.
pub fn format_aspect(format: vk::Format) -> vk::ImageAspectFlags {
    match format {
        vk::Format::D16_UNORM | vk::Format::D32_SFLOAT | vk::Format::X8_D24_UNORM_PACK32 => {
            vk::ImageAspectFlags::DEPTH
        }
        vk::Format::D16_UNORM_S8_UINT
        | vk::Format::D24_UNORM_S8_UINT
        | vk::Format::D32_SFLOAT_S8_UINT => {
            vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL
        }
        vk::Format::S8_UINT => vk::ImageAspectFlags::STENCIL,
        _ => vk::ImageAspectFlags::COLOR,
    }
}

/// Bytes per texel of common uncompressed formats; `None` for others. Used by
/// [`SimpleMemoryModel`](super::SimpleMemoryModel) only — real sizes come from the driver.
pub fn format_texel_size(format: vk::Format) -> Option<u64> {
    use vk::Format as F;
    Some(match format {
        F::R8_UNORM | F::R8_SNORM | F::R8_UINT | F::R8_SINT | F::R8_SRGB | F::S8_UINT => 1,
        F::R8G8_UNORM
        | F::R8G8_UINT
        | F::R16_SFLOAT
        | F::R16_UNORM
        | F::R16_UINT
        | F::D16_UNORM => 2,
        F::D16_UNORM_S8_UINT => 3,
        F::R8G8B8A8_UNORM
        | F::R8G8B8A8_SRGB
        | F::B8G8R8A8_UNORM
        | F::B8G8R8A8_SRGB
        | F::R8G8B8A8_UINT
        | F::A2B10G10R10_UNORM_PACK32
        | F::A2R10G10B10_UNORM_PACK32
        | F::B10G11R11_UFLOAT_PACK32
        | F::E5B9G9R9_UFLOAT_PACK32
        | F::R16G16_SFLOAT
        | F::R16G16_UNORM
        | F::R32_SFLOAT
        | F::R32_UINT
        | F::R32_SINT
        | F::D32_SFLOAT
        | F::D24_UNORM_S8_UINT
        | F::X8_D24_UNORM_PACK32 => 4,
        F::D32_SFLOAT_S8_UINT => 5,
        F::R16G16B16A16_SFLOAT | F::R16G16B16A16_UNORM | F::R32G32_SFLOAT | F::R32G32_UINT => 8,
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT => 16,
        _ => return None,
    })
}
