//! Owning buffer and image wrappers, allocated with `gpu-allocator`.
//!
//! Each holds an `Arc` of the device owner, so it can be dropped at any time before or
//! after the [`Context`]: destruction order is correct by construction.

use crate::context::{Context, ObjectKind, Shared};
use crate::error::{EngineError, Result};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// A buffer with its memory.
pub struct Buffer {
    shared: Arc<Shared>,
    /// The raw handle.
    pub raw: vk::Buffer,
    /// Size in bytes.
    pub size: u64,
    /// Usage flags it was created with.
    pub usage: vk::BufferUsageFlags,
    allocation: Option<Allocation>,
    name: String,
}

impl Buffer {
    /// Creates the buffer object alone (no memory yet), named `name`.
    fn unbound(ctx: &Context, name: &str, size: u64, usage: vk::BufferUsageFlags) -> Result<Self> {
        if size == 0 {
            return Err(EngineError::InvalidArgument(format!(
                "buffer '{name}' has size 0"
            )));
        }
        let shared = ctx.shared().clone();
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info; the buffer is destroyed in Drop.
        let raw = unsafe { shared.device.create_buffer(&info, None) }
            .map_err(EngineError::vk("vkCreateBuffer"))?;
        shared.count_created(ObjectKind::Buffer);
        shared.set_name(raw, name);
        Ok(Self {
            shared,
            raw,
            size,
            usage,
            allocation: None,
            name: name.to_owned(),
        })
    }

    /// Creates a buffer of `size` bytes in `location` (GPU-only, CPU-to-GPU, GPU-to-CPU).
    pub fn new(
        ctx: &Context,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self> {
        let mut buffer = Self::unbound(ctx, name, size, usage)?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe {
            buffer
                .shared
                .device
                .get_buffer_memory_requirements(buffer.raw)
        };
        let allocation = buffer
            .shared
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| EngineError::Allocation {
                name: name.to_owned(),
                source,
            })?;
        buffer.shared.count_allocated(allocation.size());
        // Owned before binding, so a failed bind frees it in Drop.
        // SAFETY: the handle only binds this object, while the allocation stays owned.
        let (memory, offset) = (unsafe { allocation.memory() }, allocation.offset());
        buffer.allocation = Some(allocation);
        // SAFETY: memory comes from an allocation satisfying `requirements`.
        unsafe {
            buffer
                .shared
                .device
                .bind_buffer_memory(buffer.raw, memory, offset)
        }
        .map_err(EngineError::vk("vkBindBufferMemory"))?;
        Ok(buffer)
    }

    /// Creates a buffer bound at `offset` into `memory` owned by someone else (aliasing).
    ///
    /// # Safety
    /// `memory` must outlive the buffer, and `offset` must satisfy the buffer's memory
    /// requirements (size, alignment, memory type).
    pub unsafe fn new_bound(
        ctx: &Context,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        memory: vk::DeviceMemory,
        offset: u64,
    ) -> Result<Self> {
        let buffer = Self::unbound(ctx, name, size, usage)?;
        // SAFETY: the caller guarantees memory/offset validity (see the function contract).
        unsafe {
            buffer
                .shared
                .device
                .bind_buffer_memory(buffer.raw, memory, offset)
        }
        .map_err(EngineError::vk("vkBindBufferMemory"))?;
        Ok(buffer)
    }

    /// Creates a host-visible buffer holding `data`.
    pub fn with_data(
        ctx: &Context,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let mut buffer = Self::new(
            ctx,
            name,
            data.len() as u64,
            usage,
            MemoryLocation::CpuToGpu,
        )?;
        buffer.write(0, data)?;
        Ok(buffer)
    }

    /// Creates a GPU-only buffer and fills it from a staging buffer.
    pub fn upload(
        ctx: &Context,
        name: &str,
        data: &[u8],
        usage: vk::BufferUsageFlags,
    ) -> Result<Self> {
        let staging = Self::with_data(
            ctx,
            &format!("{name} (staging)"),
            data,
            vk::BufferUsageFlags::TRANSFER_SRC,
        )?;
        let buffer = Self::new(
            ctx,
            name,
            data.len() as u64,
            usage | vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuOnly,
        )?;
        ctx.submit_and_wait(&format!("upload {name}"), |cmd| {
            let region = [vk::BufferCopy::default().size(data.len() as u64)];
            // SAFETY: both buffers are alive and large enough; the submit waits before they drop.
            unsafe {
                ctx.device()
                    .cmd_copy_buffer(cmd, staging.raw, buffer.raw, &region)
            };
            Ok(())
        })?;
        Ok(buffer)
    }

    /// Host-mapped contents, if the buffer is host visible.
    pub fn mapped(&self) -> Option<&[u8]> {
        self.allocation.as_ref()?.mapped_slice()
    }

    /// Copies `data` into the buffer at `offset` (host-visible buffers only).
    pub fn write(&mut self, offset: usize, data: &[u8]) -> Result<()> {
        let name = self.name.clone();
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .ok_or_else(|| {
                EngineError::InvalidArgument(format!("buffer '{name}' is not host visible"))
            })?;
        let end = offset
            .checked_add(data.len())
            .filter(|&e| e <= slice.len())
            .ok_or_else(|| {
                EngineError::InvalidArgument(format!(
                    "write of {} bytes at {offset} overflows buffer '{name}'",
                    data.len()
                ))
            })?;
        slice[offset..end].copy_from_slice(data);
        Ok(())
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: no submitted work is pending (waited above), so nothing uses the buffer.
        unsafe { self.shared.device.destroy_buffer(self.raw, None) };
        self.shared.count_destroyed(ObjectKind::Buffer);
        if let Some(a) = self.allocation.take() {
            let _ = self.shared.allocator().free(a);
            self.shared.count_destroyed(ObjectKind::Allocation);
        }
    }
}

/// What an image is: the render graph's description, one type for graph transients and
/// engine images alike. Usage flags are separate ([`Image::new`] takes them; the graph
/// derives them for transients).
pub use crate::graph::ImageDesc;

pub use crate::graph::format_aspect;

/// An image, its default view (all mips and layers) and its memory.
///
/// Memory is either owned (a dedicated gpu-allocator allocation) or provided by the
/// caller (the render graph binds aliased transients into one shared allocation).
pub struct Image {
    shared: Arc<Shared>,
    /// The raw handle.
    pub raw: vk::Image,
    /// View of the whole image (2D, 2D array or cube).
    pub view: vk::ImageView,
    /// What it is.
    pub desc: ImageDesc,
    /// The usage flags it was created with.
    pub usage: vk::ImageUsageFlags,
    allocation: Option<Allocation>,
    name: String,
}

impl Image {
    /// Creates an image described by `desc` with `usage`, with its own device memory.
    pub fn new(
        ctx: &Context,
        name: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> Result<Self> {
        let (shared, raw) = Self::create_raw(ctx, name, &desc, usage)?;
        // SAFETY: raw was just created on this device.
        let requirements = unsafe { shared.device.get_image_memory_requirements(raw) };
        let mut image = Self {
            shared,
            raw,
            view: vk::ImageView::null(),
            desc,
            usage,
            allocation: None,
            name: name.to_owned(),
        };
        let allocation = image
            .shared
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| EngineError::Allocation {
                name: name.to_owned(),
                source,
            })?;
        image.shared.count_allocated(allocation.size());
        // Owned before binding, so a failed bind frees it in Drop.
        // SAFETY: the handle only binds this object, while the allocation stays owned.
        let (memory, offset) = (unsafe { allocation.memory() }, allocation.offset());
        image.allocation = Some(allocation);
        // SAFETY: the allocation satisfies the image's requirements.
        unsafe { image.shared.device.bind_image_memory(raw, memory, offset) }
            .map_err(EngineError::vk("vkBindImageMemory"))?;
        image.create_view()?;
        Ok(image)
    }

    /// Creates an image bound at `offset` into `memory` owned by someone else (aliasing).
    ///
    /// # Safety
    /// `memory` must outlive the image, and `offset` must satisfy the image's memory
    /// requirements (size, alignment, memory type), as queried with
    /// [`Image::memory_requirements`].
    pub unsafe fn new_bound(
        ctx: &Context,
        name: &str,
        desc: ImageDesc,
        usage: vk::ImageUsageFlags,
        memory: vk::DeviceMemory,
        offset: u64,
    ) -> Result<Self> {
        let (shared, raw) = Self::create_raw(ctx, name, &desc, usage)?;
        let mut image = Self {
            shared,
            raw,
            view: vk::ImageView::null(),
            desc,
            usage,
            allocation: None,
            name: name.to_owned(),
        };
        // SAFETY: the caller guarantees memory/offset validity (see the function contract).
        unsafe { image.shared.device.bind_image_memory(raw, memory, offset) }
            .map_err(EngineError::vk("vkBindImageMemory"))?;
        image.create_view()?;
        Ok(image)
    }

    /// Memory requirements of an image with `desc`, without creating it.
    pub fn memory_requirements(
        ctx: &Context,
        desc: &ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> vk::MemoryRequirements {
        let info = desc.to_create_info(usage);
        let query = vk::DeviceImageMemoryRequirements::default().create_info(&info);
        let mut out = vk::MemoryRequirements2::default();
        // SAFETY: a pure query (Vulkan 1.3 core) with a valid create info.
        unsafe {
            ctx.device()
                .get_device_image_memory_requirements(&query, &mut out)
        };
        out.memory_requirements
    }

    fn create_raw(
        ctx: &Context,
        name: &str,
        desc: &ImageDesc,
        usage: vk::ImageUsageFlags,
    ) -> Result<(Arc<Shared>, vk::Image)> {
        let cube = desc.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE);
        let limit = ctx.info().limits.max_image_dimension2_d;
        if desc.extent.width == 0
            || desc.extent.height == 0
            || desc.extent.width > limit
            || desc.extent.height > limit
        {
            return Err(EngineError::InvalidArgument(format!(
                "image '{name}': extent {}x{} outside 1..={limit}",
                desc.extent.width, desc.extent.height
            )));
        }
        if desc.mip_levels == 0 || desc.array_layers == 0 || (cube && desc.array_layers % 6 != 0) {
            return Err(EngineError::InvalidArgument(format!(
                "image '{name}': {} mips, {} layers (cube: {}) is not a valid shape",
                desc.mip_levels, desc.array_layers, cube
            )));
        }
        let shared = ctx.shared().clone();
        // SAFETY: create info validated above; destroyed in Drop.
        let raw = unsafe {
            shared
                .device
                .create_image(&desc.to_create_info(usage), None)
        }
        .map_err(EngineError::vk("vkCreateImage"))?;
        shared.count_created(ObjectKind::Image);
        shared.set_name(raw, name);
        Ok((shared, raw))
    }

    fn create_view(&mut self) -> Result<()> {
        let d = &self.desc;
        let cube = d.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE);
        let view_type = if cube && d.array_layers == 6 {
            vk::ImageViewType::CUBE
        } else if cube {
            vk::ImageViewType::CUBE_ARRAY
        } else if d.array_layers > 1 {
            vk::ImageViewType::TYPE_2D_ARRAY
        } else {
            vk::ImageViewType::TYPE_2D
        };
        self.view = self.create_subview(
            view_type,
            0,
            d.mip_levels,
            0,
            d.array_layers,
            &format!("{} view", self.name),
        )?;
        Ok(())
    }

    /// Creates an extra view (e.g. one cube face as a 2D attachment). The caller destroys
    /// it with [`Image::destroy_view`] before the image drops.
    pub fn create_subview(
        &self,
        view_type: vk::ImageViewType,
        base_mip: u32,
        mips: u32,
        base_layer: u32,
        layers: u32,
        name: &str,
    ) -> Result<vk::ImageView> {
        let info = vk::ImageViewCreateInfo::default()
            .image(self.raw)
            .view_type(view_type)
            .format(self.desc.format)
            .subresource_range(vk::ImageSubresourceRange {
                aspect_mask: self.desc.aspect(),
                base_mip_level: base_mip,
                level_count: mips,
                base_array_layer: base_layer,
                layer_count: layers,
            });
        // SAFETY: the image is alive and the range lies within it (Vulkan validates the rest).
        let view = unsafe { self.shared.device.create_image_view(&info, None) }
            .map_err(EngineError::vk("vkCreateImageView"))?;
        self.shared.count_created(ObjectKind::ImageView);
        self.shared.set_name(view, name);
        Ok(view)
    }

    /// Destroys a view made by [`Image::create_subview`] (waiting first if submitted
    /// work may still use it).
    ///
    /// # Safety
    /// `view` must come from this image's [`Image::create_subview`] and not be destroyed
    /// already.
    pub unsafe fn destroy_view(&self, view: vk::ImageView) {
        self.shared.wait_if_in_flight();
        // SAFETY: the caller owns the view (contract above); nothing pending uses it.
        unsafe { self.shared.device.destroy_image_view(view, None) };
        self.shared.count_destroyed(ObjectKind::ImageView);
    }

    /// The full subresource range.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.desc.aspect(),
            base_mip_level: 0,
            level_count: self.desc.mip_levels,
            base_array_layer: 0,
            layer_count: self.desc.array_layers,
        }
    }

    /// The debug name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: no submitted work is pending (waited above), so nothing uses the image.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.shared.device.destroy_image_view(self.view, None);
                self.shared.count_destroyed(ObjectKind::ImageView);
            }
            self.shared.device.destroy_image(self.raw, None);
        }
        self.shared.count_destroyed(ObjectKind::Image);
        if let Some(a) = self.allocation.take() {
            let _ = self.shared.allocator().free(a);
            self.shared.count_destroyed(ObjectKind::Allocation);
        }
    }
}

/// A block of device memory that several resources are bound into (the render graph's
/// aliased transients). Resources bound into it must be destroyed before it is.
pub struct MemoryBlock {
    shared: Arc<Shared>,
    allocation: Option<Allocation>,
}

impl MemoryBlock {
    /// Allocates `size` bytes aligned to `alignment` from a device-local memory type in
    /// `memory_type_bits`.
    pub fn new(
        ctx: &Context,
        name: &str,
        size: u64,
        alignment: u64,
        memory_type_bits: u32,
    ) -> Result<Self> {
        if size == 0 || memory_type_bits == 0 {
            return Err(EngineError::InvalidArgument(format!(
                "memory block '{name}': size {size}, memory types {memory_type_bits:#x}"
            )));
        }
        let shared = ctx.shared().clone();
        let requirements = vk::MemoryRequirements {
            size,
            alignment: alignment.max(1),
            memory_type_bits,
        };
        let allocation = shared
            .allocator()
            .allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                // The block's offset is aligned to `alignment`, so offsets planned relative
                // to the block (multiples of each resource's alignment) stay aligned.
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            })
            .map_err(|source| EngineError::Allocation {
                name: name.to_owned(),
                source,
            })?;
        shared.count_allocated(allocation.size());
        Ok(Self {
            shared,
            allocation: Some(allocation),
        })
    }

    /// The device memory object.
    pub fn memory(&self) -> vk::DeviceMemory {
        // SAFETY: the allocation is alive until Drop; the handle is only used for binding.
        self.allocation
            .as_ref()
            .map(|a| unsafe { a.memory() })
            .unwrap_or_default()
    }

    /// Offset of this block inside [`MemoryBlock::memory`].
    pub fn offset(&self) -> u64 {
        self.allocation.as_ref().map(|a| a.offset()).unwrap_or(0)
    }

    /// Size in bytes.
    pub fn size(&self) -> u64 {
        self.allocation.as_ref().map(|a| a.size()).unwrap_or(0)
    }
}

impl Drop for MemoryBlock {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        if let Some(a) = self.allocation.take() {
            let _ = self.shared.allocator().free(a);
            self.shared.count_destroyed(ObjectKind::Allocation);
        }
    }
}
