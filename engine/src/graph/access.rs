//! Access types: how a pass uses a resource, and what that means for Vulkan sync.

use ash::vk;

/// Shader stage of a shader-side access (sampling, storage, uniform reads).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShaderStage {
    /// Vertex shader.
    Vertex,
    /// Fragment shader.
    Fragment,
    /// Compute shader.
    Compute,
}

impl ShaderStage {
    /// The synchronization-2 stage flag of this shader stage.
    pub const fn stage_flags(self) -> vk::PipelineStageFlags2 {
        match self {
            ShaderStage::Vertex => vk::PipelineStageFlags2::VERTEX_SHADER,
            ShaderStage::Fragment => vk::PipelineStageFlags2::FRAGMENT_SHADER,
            ShaderStage::Compute => vk::PipelineStageFlags2::COMPUTE_SHADER,
        }
    }
}

/// How a pass uses a resource. Each maps to a fixed (stage, access, layout, usage) tuple
/// (see [`AccessType::info`]), so passes never spell out Vulkan sync by hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AccessType {
    /// Colour attachment written (and, with `LOAD`, read) by rasterization.
    ColorAttachmentWrite,
    /// Depth(/stencil) attachment with depth writes enabled.
    DepthAttachmentWrite,
    /// Depth(/stencil) attachment used for depth tests only (read-only layout).
    DepthAttachmentRead,
    /// Single-sample image that receives the MSAA resolve of a colour attachment.
    ResolveDestination,
    /// Single-sample depth image that receives the MSAA resolve of a depth attachment
    /// (Vulkan 1.2 depth/stencil resolve; the mode must be in the device's
    /// `supportedDepthResolveModes`).
    DepthResolveDestination,
    /// Image sampled (or texel-fetched) in a shader stage.
    Sampled(ShaderStage),
    /// Storage image or storage buffer read in a shader stage.
    StorageRead(ShaderStage),
    /// Storage image or storage buffer written (possibly also read) in a shader stage.
    StorageWrite(ShaderStage),
    /// Uniform buffer read in a shader stage (buffers only).
    Uniform(ShaderStage),
    /// Vertex buffer (buffers only).
    VertexBuffer,
    /// Index buffer (buffers only).
    IndexBuffer,
    /// Indirect draw/dispatch arguments (buffers only).
    IndirectBuffer,
    /// Source of a copy/blit.
    TransferSrc,
    /// Destination of a copy/blit/clear.
    TransferDst,
    /// Handed to the presentation engine (images only). Usually an imported image's
    /// final state rather than a pass access.
    Present,
}

/// Which kinds of resource an access applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Applies {
    Image,
    Buffer,
    Both,
}

/// The Vulkan meaning of an [`AccessType`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AccessInfo {
    /// Pipeline stages that perform the access.
    pub stage: vk::PipelineStageFlags2,
    /// Memory accesses performed.
    pub access: vk::AccessFlags2,
    /// Image layout required (ignored for buffers).
    pub layout: vk::ImageLayout,
    /// Image usage flag the image must be created with.
    pub image_usage: vk::ImageUsageFlags,
    /// Buffer usage flag the buffer must be created with.
    pub buffer_usage: vk::BufferUsageFlags,
    /// Optimal-tiling format features the image format must have.
    pub format_features: vk::FormatFeatureFlags2,
    /// Whether the access modifies the resource.
    pub write: bool,
}

/// All write bits of `AccessFlags2` the graph produces. Only these belong in a source access
/// mask: read bits there are meaningless (nothing to make available).
pub(crate) const WRITE_ACCESS: vk::AccessFlags2 = vk::AccessFlags2::from_raw(
    vk::AccessFlags2::SHADER_WRITE.as_raw()
        | vk::AccessFlags2::SHADER_STORAGE_WRITE.as_raw()
        | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw()
        | vk::AccessFlags2::TRANSFER_WRITE.as_raw()
        | vk::AccessFlags2::HOST_WRITE.as_raw()
        | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
);

impl AccessType {
    /// The (stage, access, layout, usage, format features) tuple of this access.
    ///
    /// Attachment writes include the attachment *read* bit too: a `LOAD` op and blending
    /// read the attachment, and a barrier's destination scope must cover those reads.
    pub const fn info(self) -> AccessInfo {
        use vk::AccessFlags2 as A;
        use vk::FormatFeatureFlags2 as F;
        use vk::ImageLayout as L;
        use vk::PipelineStageFlags2 as S;
        let none_b = vk::BufferUsageFlags::empty();
        let none_i = vk::ImageUsageFlags::empty();
        let depth_stages =
            S::from_raw(S::EARLY_FRAGMENT_TESTS.as_raw() | S::LATE_FRAGMENT_TESTS.as_raw());
        let (stage, access, layout, image_usage, buffer_usage, format_features, write) = match self
        {
            AccessType::ColorAttachmentWrite => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::from_raw(A::COLOR_ATTACHMENT_READ.as_raw() | A::COLOR_ATTACHMENT_WRITE.as_raw()),
                L::COLOR_ATTACHMENT_OPTIMAL,
                vk::ImageUsageFlags::COLOR_ATTACHMENT,
                none_b,
                F::COLOR_ATTACHMENT,
                true,
            ),
            AccessType::DepthAttachmentWrite => (
                depth_stages,
                A::from_raw(
                    A::DEPTH_STENCIL_ATTACHMENT_READ.as_raw()
                        | A::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
                ),
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                none_b,
                F::DEPTH_STENCIL_ATTACHMENT,
                true,
            ),
            AccessType::DepthAttachmentRead => (
                depth_stages,
                A::DEPTH_STENCIL_ATTACHMENT_READ,
                L::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                none_b,
                F::DEPTH_STENCIL_ATTACHMENT,
                false,
            ),
            // Resolves run in the colour-attachment-output stage with colour-attachment
            // access, depth/stencil ones included (the spec's resolve rules).
            AccessType::DepthResolveDestination => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_WRITE,
                L::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
                none_b,
                F::DEPTH_STENCIL_ATTACHMENT,
                true,
            ),
            // Dynamic-rendering resolves run in the colour-attachment-output stage.
            AccessType::ResolveDestination => (
                S::COLOR_ATTACHMENT_OUTPUT,
                A::COLOR_ATTACHMENT_WRITE,
                L::COLOR_ATTACHMENT_OPTIMAL,
                vk::ImageUsageFlags::COLOR_ATTACHMENT,
                none_b,
                F::COLOR_ATTACHMENT,
                true,
            ),
            AccessType::Sampled(s) => (
                s.stage_flags(),
                A::SHADER_SAMPLED_READ,
                L::SHADER_READ_ONLY_OPTIMAL,
                vk::ImageUsageFlags::SAMPLED,
                none_b,
                F::SAMPLED_IMAGE,
                false,
            ),
            AccessType::StorageRead(s) => (
                s.stage_flags(),
                A::SHADER_STORAGE_READ,
                L::GENERAL,
                vk::ImageUsageFlags::STORAGE,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                F::STORAGE_IMAGE,
                false,
            ),
            // Storage writes are usually read-modify-write; covering the read keeps RAW safe.
            AccessType::StorageWrite(s) => (
                s.stage_flags(),
                A::from_raw(A::SHADER_STORAGE_READ.as_raw() | A::SHADER_STORAGE_WRITE.as_raw()),
                L::GENERAL,
                vk::ImageUsageFlags::STORAGE,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                F::STORAGE_IMAGE,
                true,
            ),
            AccessType::Uniform(s) => (
                s.stage_flags(),
                A::UNIFORM_READ,
                L::UNDEFINED,
                none_i,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                F::empty(),
                false,
            ),
            AccessType::VertexBuffer => (
                S::VERTEX_ATTRIBUTE_INPUT,
                A::VERTEX_ATTRIBUTE_READ,
                L::UNDEFINED,
                none_i,
                vk::BufferUsageFlags::VERTEX_BUFFER,
                F::empty(),
                false,
            ),
            AccessType::IndexBuffer => (
                S::INDEX_INPUT,
                A::INDEX_READ,
                L::UNDEFINED,
                none_i,
                vk::BufferUsageFlags::INDEX_BUFFER,
                F::empty(),
                false,
            ),
            AccessType::IndirectBuffer => (
                S::DRAW_INDIRECT,
                A::INDIRECT_COMMAND_READ,
                L::UNDEFINED,
                none_i,
                vk::BufferUsageFlags::INDIRECT_BUFFER,
                F::empty(),
                false,
            ),
            AccessType::TransferSrc => (
                S::ALL_TRANSFER,
                A::TRANSFER_READ,
                L::TRANSFER_SRC_OPTIMAL,
                vk::ImageUsageFlags::TRANSFER_SRC,
                vk::BufferUsageFlags::TRANSFER_SRC,
                F::TRANSFER_SRC,
                false,
            ),
            AccessType::TransferDst => (
                S::ALL_TRANSFER,
                A::TRANSFER_WRITE,
                L::TRANSFER_DST_OPTIMAL,
                vk::ImageUsageFlags::TRANSFER_DST,
                vk::BufferUsageFlags::TRANSFER_DST,
                F::TRANSFER_DST,
                true,
            ),
            // The presentation engine synchronizes through the semaphore, so no stage/access.
            AccessType::Present => (
                S::NONE,
                A::NONE,
                L::PRESENT_SRC_KHR,
                none_i,
                none_b,
                F::empty(),
                false,
            ),
        };
        AccessInfo {
            stage,
            access,
            layout,
            image_usage,
            buffer_usage,
            format_features,
            write,
        }
    }

    /// Whether the access is a colour/depth/resolve attachment of dynamic rendering.
    pub const fn is_attachment(self) -> bool {
        matches!(
            self,
            AccessType::ColorAttachmentWrite
                | AccessType::DepthAttachmentWrite
                | AccessType::DepthAttachmentRead
                | AccessType::ResolveDestination
                | AccessType::DepthResolveDestination
        )
    }

    /// Whether the access modifies the resource.
    pub const fn is_write(self) -> bool {
        self.info().write
    }

    pub(crate) const fn applies_to(self) -> Applies {
        match self {
            AccessType::ColorAttachmentWrite
            | AccessType::DepthAttachmentWrite
            | AccessType::DepthAttachmentRead
            | AccessType::ResolveDestination
            | AccessType::DepthResolveDestination
            | AccessType::Sampled(_)
            | AccessType::Present => Applies::Image,
            AccessType::Uniform(_)
            | AccessType::VertexBuffer
            | AccessType::IndexBuffer
            | AccessType::IndirectBuffer => Applies::Buffer,
            AccessType::StorageRead(_)
            | AccessType::StorageWrite(_)
            | AccessType::TransferSrc
            | AccessType::TransferDst => Applies::Both,
        }
    }
}

/// Synchronization state of a resource outside the graph: the state an imported resource
/// is in when the graph starts, or must be left in when it ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ResourceState {
    /// Stages that last accessed (initial) or will next access (final) the resource.
    pub stage: vk::PipelineStageFlags2,
    /// The accesses of those stages.
    pub access: vk::AccessFlags2,
    /// Image layout (ignored for buffers).
    pub layout: vk::ImageLayout,
}

impl ResourceState {
    /// Contents don't matter / nothing pending: `UNDEFINED`, no stage, no access.
    pub const UNDEFINED: ResourceState = ResourceState {
        stage: vk::PipelineStageFlags2::NONE,
        access: vk::AccessFlags2::NONE,
        layout: vk::ImageLayout::UNDEFINED,
    };

    /// The state a given access leaves (or needs) a resource in.
    pub const fn of(access: AccessType) -> ResourceState {
        let i = access.info();
        ResourceState {
            stage: i.stage,
            access: i.access,
            layout: i.layout,
        }
    }

    /// Ready to be copied from (e.g. readback into a host-visible buffer).
    pub const TRANSFER_SRC: ResourceState = ResourceState::of(AccessType::TransferSrc);

    /// Ready to be presented.
    pub const PRESENT: ResourceState = ResourceState::of(AccessType::Present);

    /// Sampled by fragment shaders (e.g. a texture rendered once and kept).
    pub const FRAGMENT_SAMPLED: ResourceState =
        ResourceState::of(AccessType::Sampled(ShaderStage::Fragment));
}
