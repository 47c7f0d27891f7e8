//! Declaring a graph: resources, passes and their accesses.

use ash::vk;

use super::access::{AccessType, Applies, ResourceState};
use super::error::GraphError;
use super::resource::{
    BufferDesc, BufferHandle, ClearValue, ExternalId, ImageDesc, ImageHandle, ImportedBuffer,
    ImportedImage, PassId, ResourceId, SubresourceRange,
};

/// What a resource is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ResourceKind {
    /// An image.
    Image(ImageDesc),
    /// A buffer.
    Buffer(BufferDesc),
}

/// How an imported resource enters and leaves the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Import {
    /// Identity execution maps to the real object.
    pub external: ExternalId,
    /// State when the graph starts.
    pub initial: ResourceState,
    /// State to leave it in, if any.
    pub final_state: Option<ResourceState>,
    /// Usage flags the real image was created with, when known: compile checks every
    /// access against them ([`GraphError::MissingUsage`]).
    pub image_usage: Option<vk::ImageUsageFlags>,
    /// Usage flags the real buffer was created with, when known.
    pub buffer_usage: Option<vk::BufferUsageFlags>,
}

/// A declared resource.
#[derive(Debug, Clone, PartialEq, Hash)]
pub struct ResourceDecl {
    /// Name used in errors, dumps and DOT.
    pub name: String,
    /// Image or buffer, with its description.
    pub kind: ResourceKind,
    /// `Some` for imported resources, `None` for transients the graph creates.
    pub import: Option<Import>,
    /// `writers[v - 1]` is the pass that produced version `v`.
    pub writers: Vec<PassId>,
}

impl ResourceDecl {
    /// Newest version.
    pub fn current_version(&self) -> u32 {
        self.writers.len() as u32
    }

    /// Image description, if an image.
    pub fn image_desc(&self) -> Option<&ImageDesc> {
        match &self.kind {
            ResourceKind::Image(d) => Some(d),
            ResourceKind::Buffer(_) => None,
        }
    }
}

/// One access of a pass to a resource, as declared.
#[derive(Debug, Clone, PartialEq, Hash)]
pub struct AccessDecl {
    /// The resource.
    pub resource: ResourceId,
    /// Version the pass consumes (reads, or overwrites).
    pub version: u32,
    /// Version the pass produces, for writes.
    pub new_version: Option<u32>,
    /// How it is accessed.
    pub access: AccessType,
    /// Subresources touched, resolved against the description (buffers: one subresource).
    pub range: SubresourceRange,
    /// Clear value for colour/depth attachment writes.
    pub clear: Option<ClearValue>,
    /// For `ResolveDestination`: index (in this pass's accesses) of the MSAA colour
    /// attachment resolved into this image.
    pub resolve_src: Option<usize>,
    /// For `DepthResolveDestination`: the resolve mode.
    pub resolve_mode: Option<vk::ResolveModeFlags>,
}

/// A declared pass.
#[derive(Debug, Clone, PartialEq, Hash)]
pub struct PassDecl {
    /// Name used in errors, dumps and DOT.
    pub name: String,
    /// Never culled (e.g. writes a host-visible buffer by side channel, or presents).
    pub side_effect: bool,
    /// Accesses in declaration order (attachment order = colour attachment index order).
    pub accesses: Vec<AccessDecl>,
    /// The pass records draws, which need a rendering scope: compile rejects it unless
    /// the pass has an attachment ([`GraphError::DrawsWithoutAttachments`]).
    pub draws: bool,
}

/// The pure-data part of a graph: everything compile looks at, and nothing it can't copy
/// or compare. Record callbacks live beside it in [`RenderGraph`].
#[derive(Debug, Clone, Default, PartialEq, Hash)]
pub struct GraphDecl {
    /// Resources by [`ResourceId`].
    pub resources: Vec<ResourceDecl>,
    /// Passes by [`PassId`] (declaration order).
    pub passes: Vec<PassDecl>,
}

/// A pass's command recording callback. `C` is whatever execution hands to passes (command
/// buffer, bound resources, ...); compile never calls it.
pub type RecordFn<'cb, C> = Box<dyn FnOnce(&mut C) + 'cb>;

/// A render graph being declared.
///
/// ```
/// use ash::vk;
/// use engine::graph::*;
///
/// let mut g = RenderGraph::<()>::new();
/// let desc = ImageDesc::new(vk::Format::R16G16B16A16_SFLOAT, 640, 480);
/// let hdr = g.create_image("hdr", desc);
/// let out = g.import_image(
///     "readback",
///     ImportedImage::new(ExternalId(7), ImageDesc::new(vk::Format::R8G8B8A8_UNORM, 640, 480),
///         ResourceState::UNDEFINED)
///     .with_final(ResourceState::TRANSFER_SRC),
/// );
/// let hdr = {
///     let mut p = g.add_pass("scene");
///     p.color_attachment(hdr, Some(ClearValue::Color([0.0; 4]))).unwrap()
/// };
/// let mut p = g.add_pass("tonemap");
/// p.read(hdr, AccessType::Sampled(ShaderStage::Fragment)).unwrap();
/// p.color_attachment(out, None).unwrap();
/// let compiled = g
///     .compile(&DeviceCaps::typical(), &SimpleMemoryModel::default(), CompileOptions::default())
///     .unwrap();
/// assert_eq!(compiled.schedule.len(), 2);
/// ```
pub struct RenderGraph<'cb, C = ()> {
    decl: GraphDecl,
    records: Vec<Option<RecordFn<'cb, C>>>,
    /// First declaration error, so that `compile` fails even if the caller ignored it.
    error: Option<GraphError>,
}

impl<C> Default for RenderGraph<'_, C> {
    fn default() -> Self {
        RenderGraph {
            decl: GraphDecl::default(),
            records: Vec::new(),
            error: None,
        }
    }
}

impl<'cb, C> RenderGraph<'cb, C> {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// The declared data (what compile sees).
    pub fn decl(&self) -> &GraphDecl {
        &self.decl
    }

    /// The first error met while declaring, if any.
    pub fn declaration_error(&self) -> Option<&GraphError> {
        self.error.as_ref()
    }

    fn add_resource(
        &mut self,
        name: &str,
        kind: ResourceKind,
        import: Option<Import>,
    ) -> ResourceId {
        let id = ResourceId(self.decl.resources.len() as u32);
        self.decl.resources.push(ResourceDecl {
            name: name.to_owned(),
            kind,
            import,
            writers: Vec::new(),
        });
        id
    }

    /// Declares a transient image, created (and memory-aliased) by the graph. Its usage
    /// flags are derived from the accesses passes declare.
    pub fn create_image(&mut self, name: &str, desc: ImageDesc) -> ImageHandle {
        let id = self.add_resource(name, ResourceKind::Image(desc), None);
        ImageHandle { id, version: 0 }
    }

    /// Declares a transient buffer of `size` bytes.
    pub fn create_buffer(&mut self, name: &str, size: u64) -> BufferHandle {
        let id = self.add_resource(name, ResourceKind::Buffer(BufferDesc { size }), None);
        BufferHandle { id, version: 0 }
    }

    /// Imports an existing image. Passes writing it are never culled.
    pub fn import_image(&mut self, name: &str, image: ImportedImage) -> ImageHandle {
        let import = Import {
            external: image.external,
            initial: image.initial,
            final_state: image.final_state,
            image_usage: image.usage,
            buffer_usage: None,
        };
        let id = self.add_resource(name, ResourceKind::Image(image.desc), Some(import));
        ImageHandle { id, version: 0 }
    }

    /// Imports an existing buffer. Passes writing it are never culled.
    pub fn import_buffer(&mut self, name: &str, buffer: ImportedBuffer) -> BufferHandle {
        let import = Import {
            external: buffer.external,
            initial: buffer.initial,
            final_state: buffer.final_state,
            image_usage: None,
            buffer_usage: buffer.usage,
        };
        let id = self.add_resource(name, ResourceKind::Buffer(buffer.desc), Some(import));
        BufferHandle { id, version: 0 }
    }

    /// Starts declaring a pass. The pass exists from this call on, in declaration order.
    pub fn add_pass(&mut self, name: &str) -> PassBuilder<'_, 'cb, C> {
        let pass = PassId(self.decl.passes.len() as u32);
        self.decl.passes.push(PassDecl {
            name: name.to_owned(),
            side_effect: false,
            accesses: Vec::new(),
            draws: false,
        });
        self.records.push(None);
        PassBuilder { graph: self, pass }
    }

    /// Removes and returns a pass's record callback (execution calls this once per
    /// scheduled pass; culled passes' callbacks are simply dropped with the graph).
    pub fn take_record(&mut self, pass: PassId) -> Option<RecordFn<'cb, C>> {
        self.records.get_mut(pass.0 as usize).and_then(Option::take)
    }
}

/// Declares one pass's accesses. Every method validates immediately and returns errors
/// naming the pass and resource; the first error is also kept by the graph so `compile`
/// reports it even when ignored here.
pub struct PassBuilder<'g, 'cb, C> {
    graph: &'g mut RenderGraph<'cb, C>,
    pass: PassId,
}

impl Default for AccessArgs {
    fn default() -> Self {
        AccessArgs {
            range: SubresourceRange::ALL,
            clear: None,
            resolve_src: None,
            resolve_mode: None,
        }
    }
}

/// What a declared access needs beyond the handle.
struct AccessArgs {
    range: SubresourceRange,
    clear: Option<ClearValue>,
    resolve_src: Option<usize>,
    resolve_mode: Option<vk::ResolveModeFlags>,
}

impl<'cb, C> PassBuilder<'_, 'cb, C> {
    /// This pass's id.
    pub fn id(&self) -> PassId {
        self.pass
    }

    /// The pass's name (for messages).
    pub fn name(&self) -> String {
        self.pass_name()
    }

    /// How many accesses the pass has declared so far (the next one gets this index).
    pub fn access_count(&self) -> usize {
        self.graph.decl.passes[self.pass.0 as usize].accesses.len()
    }

    /// Keeps the pass even if nothing uses its results.
    pub fn side_effect(&mut self) -> &mut Self {
        self.pass_decl_mut().side_effect = true;
        self
    }

    /// Sets the command recording callback, called by execution (never by compile).
    pub fn record(&mut self, f: impl FnOnce(&mut C) + 'cb) -> &mut Self {
        self.graph.records[self.pass.0 as usize] = Some(Box::new(f));
        self
    }

    /// Declares that the pass's callback draws (so it needs an attachment).
    pub fn draws(&mut self) -> &mut Self {
        self.pass_decl_mut().draws = true;
        self
    }

    /// Reads every subresource of an image.
    pub fn read(&mut self, image: ImageHandle, access: AccessType) -> Result<(), GraphError> {
        self.read_range(image, access, SubresourceRange::ALL)
    }

    /// Reads some mips/layers of an image.
    pub fn read_range(
        &mut self,
        image: ImageHandle,
        access: AccessType,
        range: SubresourceRange,
    ) -> Result<(), GraphError> {
        let args = AccessArgs {
            range,
            ..AccessArgs::default()
        };
        self.declare(image.id, image.version, access, false, true, args)
            .map(|_| ())
    }

    /// Writes every subresource of an image; returns the new version.
    pub fn write(
        &mut self,
        image: ImageHandle,
        access: AccessType,
    ) -> Result<ImageHandle, GraphError> {
        self.write_range(image, access, SubresourceRange::ALL)
    }

    /// Writes some mips/layers of an image (e.g. one cube face); returns the new version.
    pub fn write_range(
        &mut self,
        image: ImageHandle,
        access: AccessType,
        range: SubresourceRange,
    ) -> Result<ImageHandle, GraphError> {
        let args = AccessArgs {
            range,
            ..AccessArgs::default()
        };
        let version = self.declare(image.id, image.version, access, true, true, args)?;
        Ok(ImageHandle {
            id: image.id,
            version,
        })
    }

    /// Renders into mip 0 / all layers of `image` as colour attachment, clearing it first if
    /// `clear` is given. Returns the new version.
    pub fn color_attachment(
        &mut self,
        image: ImageHandle,
        clear: Option<ClearValue>,
    ) -> Result<ImageHandle, GraphError> {
        self.color_attachment_range(image, SubresourceRange::mip(0), clear)
    }

    /// Renders into one mip and some layers (e.g. one cube face) as colour attachment.
    pub fn color_attachment_range(
        &mut self,
        image: ImageHandle,
        range: SubresourceRange,
        clear: Option<ClearValue>,
    ) -> Result<ImageHandle, GraphError> {
        let args = AccessArgs {
            range,
            clear,
            ..AccessArgs::default()
        };
        let access = AccessType::ColorAttachmentWrite;
        let version = self.declare(image.id, image.version, access, true, true, args)?;
        Ok(ImageHandle {
            id: image.id,
            version,
        })
    }

    /// Uses `image` (mip 0) as depth attachment with depth writes, clearing it first if
    /// `clear` is given. Returns the new version.
    pub fn depth_attachment(
        &mut self,
        image: ImageHandle,
        clear: Option<ClearValue>,
    ) -> Result<ImageHandle, GraphError> {
        self.depth_attachment_range(image, SubresourceRange::mip(0), clear)
    }

    /// Renders depth into one mip and some layers of `image` (e.g. one face of a cube
    /// shadow map). Returns the new version.
    pub fn depth_attachment_range(
        &mut self,
        image: ImageHandle,
        range: SubresourceRange,
        clear: Option<ClearValue>,
    ) -> Result<ImageHandle, GraphError> {
        let args = AccessArgs {
            range,
            clear,
            ..AccessArgs::default()
        };
        let access = AccessType::DepthAttachmentWrite;
        let version = self.declare(image.id, image.version, access, true, true, args)?;
        Ok(ImageHandle {
            id: image.id,
            version,
        })
    }

    /// Uses `image` (mip 0) as read-only depth attachment (depth test, no writes).
    pub fn depth_read(&mut self, image: ImageHandle) -> Result<(), GraphError> {
        self.depth_read_range(image, SubresourceRange::mip(0))
    }

    /// Uses one mip and some layers of `image` as read-only depth attachment.
    pub fn depth_read_range(
        &mut self,
        image: ImageHandle,
        range: SubresourceRange,
    ) -> Result<(), GraphError> {
        let args = AccessArgs {
            range,
            ..AccessArgs::default()
        };
        let access = AccessType::DepthAttachmentRead;
        self.declare(image.id, image.version, access, false, true, args)
            .map(|_| ())
    }

    /// Resolves the multisampled depth attachment `msaa` — the handle this pass got back
    /// from [`depth_attachment`](Self::depth_attachment) — into mip 0 of the
    /// single-sample `dst` with `mode` (`SAMPLE_ZERO`, `MIN` or `MAX`; compile checks it
    /// against the device). Returns `dst`'s new version.
    pub fn resolve_depth(
        &mut self,
        msaa: ImageHandle,
        dst: ImageHandle,
        mode: vk::ResolveModeFlags,
    ) -> Result<ImageHandle, GraphError> {
        let src_index =
            self.resolve_source(msaa, dst, AccessType::DepthAttachmentWrite, "depth")?;
        let args = AccessArgs {
            range: SubresourceRange::mip(0),
            resolve_src: Some(src_index),
            resolve_mode: Some(mode),
            ..AccessArgs::default()
        };
        let access = AccessType::DepthResolveDestination;
        let version = self.declare(dst.id, dst.version, access, true, true, args)?;
        Ok(ImageHandle {
            id: dst.id,
            version,
        })
    }

    /// Resolves (`AVERAGE`) the multisampled colour attachment `msaa` — the handle this pass
    /// got back from [`color_attachment`](Self::color_attachment) — into mip 0 of the
    /// single-sample `dst`. Returns `dst`'s new version.
    pub fn resolve(
        &mut self,
        msaa: ImageHandle,
        dst: ImageHandle,
    ) -> Result<ImageHandle, GraphError> {
        let src_index =
            self.resolve_source(msaa, dst, AccessType::ColorAttachmentWrite, "colour")?;
        let args = AccessArgs {
            range: SubresourceRange::mip(0),
            resolve_src: Some(src_index),
            ..AccessArgs::default()
        };
        let access = AccessType::ResolveDestination;
        let version = self.declare(dst.id, dst.version, access, true, true, args)?;
        Ok(ImageHandle {
            id: dst.id,
            version,
        })
    }

    /// Index of `msaa`'s `src_access` attachment in this pass, checked against `dst`
    /// (multisampled source, single-sampled destination of the same format).
    fn resolve_source(
        &mut self,
        msaa: ImageHandle,
        dst: ImageHandle,
        src_access: AccessType,
        kind: &'static str,
    ) -> Result<usize, GraphError> {
        let pass = &self.graph.decl.passes[self.pass.0 as usize];
        let src_index = pass.accesses.iter().position(|a| {
            a.resource == msaa.id && a.new_version == Some(msaa.version) && a.access == src_access
        });
        let reason = match (src_index, kind) {
            (None, "depth") => Some("the source is not a depth attachment written by this pass"),
            (None, _) => Some("the source is not a colour attachment written by this pass"),
            (Some(_), _) => {
                let src_desc = self.graph.decl.resources[msaa.id.0 as usize]
                    .image_desc()
                    .copied();
                let dst_desc = self
                    .graph
                    .decl
                    .resources
                    .get(dst.id.0 as usize)
                    .and_then(|r| r.image_desc().copied());
                match (src_desc, dst_desc) {
                    (Some(s), _) if s.samples == vk::SampleCountFlags::TYPE_1 => {
                        Some("the source is single-sampled")
                    }
                    (_, Some(d)) if d.samples != vk::SampleCountFlags::TYPE_1 => {
                        Some("the destination is multisampled")
                    }
                    (Some(s), Some(d)) if s.format != d.format => {
                        Some("source and destination formats differ")
                    }
                    _ => None,
                }
            }
        };
        match (src_index, reason) {
            (Some(i), None) => Ok(i),
            (_, reason) => {
                let err = GraphError::InvalidResolve {
                    pass: pass.name.clone(),
                    resource: self.resource_name(dst.id),
                    reason: reason.unwrap_or("invalid resolve"),
                };
                Err(self.fail(err))
            }
        }
    }

    /// Reads a buffer.
    pub fn read_buffer(
        &mut self,
        buffer: BufferHandle,
        access: AccessType,
    ) -> Result<(), GraphError> {
        let args = AccessArgs {
            range: SubresourceRange::single(0, 0),
            ..AccessArgs::default()
        };
        self.declare(buffer.id, buffer.version, access, false, false, args)
            .map(|_| ())
    }

    /// Writes a buffer; returns the new version.
    pub fn write_buffer(
        &mut self,
        buffer: BufferHandle,
        access: AccessType,
    ) -> Result<BufferHandle, GraphError> {
        let args = AccessArgs {
            range: SubresourceRange::single(0, 0),
            ..AccessArgs::default()
        };
        let version = self.declare(buffer.id, buffer.version, access, true, false, args)?;
        Ok(BufferHandle {
            id: buffer.id,
            version,
        })
    }

    fn pass_decl_mut(&mut self) -> &mut PassDecl {
        &mut self.graph.decl.passes[self.pass.0 as usize]
    }

    pub(crate) fn pass_name(&self) -> String {
        self.graph.decl.passes[self.pass.0 as usize].name.clone()
    }

    pub(crate) fn resource_name(&self, id: ResourceId) -> String {
        self.graph
            .decl
            .resources
            .get(id.0 as usize)
            .map_or_else(|| format!("#{}", id.0), |r| r.name.clone())
    }

    /// Remembers the graph's first error and hands it back.
    fn fail(&mut self, err: GraphError) -> GraphError {
        if self.graph.error.is_none() {
            self.graph.error = Some(err.clone());
        }
        err
    }

    /// Validates and records one access; returns the version the pass leaves behind.
    fn declare(
        &mut self,
        id: ResourceId,
        version: u32,
        access: AccessType,
        write: bool,
        image_handle: bool,
        args: AccessArgs,
    ) -> Result<u32, GraphError> {
        match self.check(id, version, access, write, image_handle, &args) {
            Ok(range) => {
                let res = &mut self.graph.decl.resources[id.0 as usize];
                let new_version = if write {
                    res.writers.push(self.pass);
                    Some(res.current_version())
                } else {
                    None
                };
                self.pass_decl_mut().accesses.push(AccessDecl {
                    resource: id,
                    version,
                    new_version,
                    access,
                    range,
                    clear: args.clear,
                    resolve_src: args.resolve_src,
                    resolve_mode: args.resolve_mode,
                });
                Ok(new_version.unwrap_or(version))
            }
            Err(e) => Err(self.fail(e)),
        }
    }

    fn check(
        &self,
        id: ResourceId,
        version: u32,
        access: AccessType,
        write: bool,
        image_handle: bool,
        args: &AccessArgs,
    ) -> Result<SubresourceRange, GraphError> {
        let pass = self.pass_name();
        let Some(res) = self.graph.decl.resources.get(id.0 as usize) else {
            return Err(GraphError::UnknownResource { pass, id: id.0 });
        };
        let invalid = |reason| GraphError::InvalidAccess {
            pass: pass.clone(),
            resource: res.name.clone(),
            access,
            reason,
        };
        let is_image = matches!(res.kind, ResourceKind::Image(_));
        if is_image != image_handle {
            return Err(invalid(
                "the handle's kind (image/buffer) does not match the resource",
            ));
        }
        match (access.applies_to(), is_image) {
            (Applies::Image, false) => return Err(invalid("this access applies to images only")),
            (Applies::Buffer, true) => return Err(invalid("this access applies to buffers only")),
            _ => {}
        }
        if access.is_write() != write {
            return Err(invalid(if write {
                "a read-only access cannot be declared as a write"
            } else {
                "a writing access must be declared with a write method"
            }));
        }
        let current = res.current_version();
        if version != current {
            return Err(GraphError::StaleVersion {
                pass,
                resource: res.name.clone(),
                used: version,
                current,
            });
        }
        if !write && version == 0 && res.import.is_none() {
            return Err(GraphError::ReadBeforeWrite {
                pass,
                resource: res.name.clone(),
                detail: "version 0".to_owned(),
            });
        }
        if let Some(clear) = args.clear {
            let ok = matches!(
                (access, clear),
                (AccessType::ColorAttachmentWrite, ClearValue::Color(_))
                    | (
                        AccessType::DepthAttachmentWrite,
                        ClearValue::DepthStencil { .. }
                    )
            );
            if !ok {
                return Err(invalid("clear value does not match the attachment kind"));
            }
        }
        let ResourceKind::Image(desc) = &res.kind else {
            return Ok(args.range);
        };
        let range_err = |reason| GraphError::InvalidRange {
            pass: pass.clone(),
            resource: res.name.clone(),
            range: args.range.to_string(),
            reason,
        };
        let range = args
            .range
            .resolve(desc)
            .ok_or_else(|| range_err("outside the image or empty"))?;
        if access.is_attachment() && range.mip_count != 1 {
            return Err(range_err("an attachment must be a single mip level"));
        }
        if access.is_attachment() {
            let pass_decl = &self.graph.decl.passes[self.pass.0 as usize];
            let depth = |a: &AccessDecl| {
                matches!(
                    a.access,
                    AccessType::DepthAttachmentWrite | AccessType::DepthAttachmentRead
                )
            };
            let is_depth = matches!(
                access,
                AccessType::DepthAttachmentWrite | AccessType::DepthAttachmentRead
            );
            if is_depth && pass_decl.accesses.iter().any(depth) {
                return Err(invalid("a pass has at most one depth attachment"));
            }
        }
        Ok(range)
    }
}
