//! Compilation: culling, scheduling, validation, memory plan, barriers, rendering info.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ash::vk;

use super::access::{AccessType, WRITE_ACCESS};
use super::barrier::{
    merge_ranges, BarrierBatch, BufferBarrier, ImageBarrier, MemoryBarrier, SubState, Transition,
    Use,
};
use super::builder::{AccessDecl, GraphDecl, PassDecl, RenderGraph, ResourceDecl, ResourceKind};
use super::caps::{DeviceCaps, MemoryModel};
use super::error::GraphError;
use super::memory::{self, HeapKind, Item, MemoryPlan};
use super::resource::{ClearValue, ExternalId, PassId, ResourceId, SubresourceRange};

/// Compile switches.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct CompileOptions {
    /// Debug aid for bisecting sync bugs: a full `ALL_COMMANDS`/`MEMORY_READ|WRITE` memory
    /// barrier between every pair of passes (and before the trailing batch). Image layout
    /// transitions are kept (with the same full masks) since they are not optional.
    pub full_barriers: bool,
    /// Test aid, never for real frames: drop the whole barrier batch before the pass of
    /// this name, to show that synchronization validation reports the hazard that the
    /// graph's barrier prevents. A name no scheduled pass has is a compile error.
    pub drop_barriers_before: Option<&'static str>,
}

/// What compile derived about one resource.
#[derive(Debug, Clone, PartialEq)]
pub struct ResourceInfo {
    /// Declared name.
    pub name: String,
    /// Image or buffer, with its description.
    pub kind: ResourceKind,
    /// `Some` for imported resources.
    pub imported: Option<ExternalId>,
    /// Image usage required by the live passes (create transients with exactly this).
    pub image_usage: vk::ImageUsageFlags,
    /// Buffer usage required by the live passes.
    pub buffer_usage: vk::BufferUsageFlags,
    /// First and last schedule positions using it (inclusive); `None` if unused.
    pub lifetime: Option<(u32, u32)>,
    /// Number of versions declared (writes).
    pub versions: u32,
}

/// What compile derived about one declared pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassInfo {
    /// Declared name.
    pub name: String,
    /// Declared side-effect flag.
    pub side_effect: bool,
    /// Declared accesses (for inspection and DOT).
    pub accesses: Vec<AccessDecl>,
    /// Position in [`CompiledGraph::schedule`]; `None` if culled.
    pub position: Option<u32>,
}

/// One resolve target of a colour attachment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ResolveTarget {
    /// The single-sample image.
    pub resource: ResourceId,
    /// Its mip/layers.
    pub range: SubresourceRange,
    /// Layout during rendering.
    pub layout: vk::ImageLayout,
    /// `AVERAGE` for colour; the declared mode for depth.
    pub mode: vk::ResolveModeFlags,
}

/// One attachment of dynamic rendering (`VkRenderingAttachmentInfo`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttachmentInfo {
    /// The image.
    pub resource: ResourceId,
    /// Mip and layers of the image view to render to.
    pub range: SubresourceRange,
    /// Layout during rendering.
    pub layout: vk::ImageLayout,
    /// Derived load op (see [`CompiledGraph`]).
    pub load_op: vk::AttachmentLoadOp,
    /// Derived store op.
    pub store_op: vk::AttachmentStoreOp,
    /// Clear value when `load_op` is `CLEAR`.
    pub clear: Option<ClearValue>,
    /// MSAA resolve target, if any.
    pub resolve: Option<ResolveTarget>,
}

/// Everything `vkCmdBeginRendering` needs, minus the image views.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderingInfo {
    /// Render area (offset 0) and viewport/scissor size.
    pub extent: vk::Extent2D,
    /// `layerCount` of the render area.
    pub layer_count: u32,
    /// Colour attachments in declaration order (= shader output locations).
    pub color_attachments: Vec<AttachmentInfo>,
    /// Depth attachment. For formats with stencil, execution passes the same view as
    /// stencil attachment too.
    pub depth_attachment: Option<AttachmentInfo>,
}

/// One pass of the schedule.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduledPass {
    /// The pass.
    pub pass: PassId,
    /// Barriers to record before it.
    pub barriers: BarrierBatch,
    /// `Some` for passes with attachments.
    pub rendering: Option<RenderingInfo>,
    /// Per declared access of the pass (same order): the image layout during the pass
    /// (`UNDEFINED` for buffers).
    pub access_layouts: Vec<vk::ImageLayout>,
}

/// The result of compiling: pure data, inspectable without a device or any callback.
///
/// # Executing it
///
/// 1. Create a `vk::DeviceMemory` per [`MemoryPlan::heaps`] entry (type from its
///    `memory_type_bits`), create each transient from
///    [`ImageDesc::to_create_info`](super::ImageDesc::to_create_info) with
///    [`ResourceInfo::image_usage`] (buffers: `buffer_usage`) and bind it at its
///    [`Allocation::offset`](super::Allocation). Map imported [`ExternalId`]s to their
///    real objects.
/// 2. For each [`ScheduledPass`] in order: if its batch is non-empty, record one
///    `vkCmdPipelineBarrier2` with all of its image/buffer/memory barriers (`to_vk` on each
///    gives the Vulkan struct once the handle is known); if `rendering` is `Some`, create
///    views for the attachment ranges and call `vkCmdBeginRendering` with them (render
///    area and viewport/scissor = `extent`), call the pass's record callback
///    ([`RenderGraph::take_record`]), then `vkCmdEndRendering`; otherwise just call the
///    callback.
/// 3. Record [`CompiledGraph::final_barriers`] the same way.
///
/// # Load and store ops
///
/// Load: `CLEAR` when the pass gives a clear value; else `DONT_CARE` when the contents
/// are undefined (first use of a transient, which also covers reusing aliased memory, or
/// an imported image starting `UNDEFINED`); else `LOAD`. A read-only depth attachment
/// always loads and uses store op `NONE`. Store: `STORE` if the resource is imported or a
/// later scheduled pass uses it, else `DONT_CARE`.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledGraph {
    /// Per [`ResourceId`].
    pub resources: Vec<ResourceInfo>,
    /// Per [`PassId`], culled ones included.
    pub passes: Vec<PassInfo>,
    /// Live passes in execution order.
    pub schedule: Vec<ScheduledPass>,
    /// Passes removed because nothing uses their results, in declaration order.
    pub culled: Vec<PassId>,
    /// Barriers after the last pass (imported resources' final states).
    pub final_barriers: BarrierBatch,
    /// Transient memory.
    pub memory: MemoryPlan,
    /// Options compiled with.
    pub options: CompileOptions,
}

impl CompiledGraph {
    /// The pass declared with `name` (the first, if several share it).
    pub fn pass_id(&self, name: &str) -> Option<PassId> {
        self.passes
            .iter()
            .position(|p| p.name == name)
            .map(|i| PassId(i as u32))
    }

    /// The resource declared with `name`.
    pub fn resource_id(&self, name: &str) -> Option<ResourceId> {
        self.resources
            .iter()
            .position(|r| r.name == name)
            .map(|i| ResourceId(i as u32))
    }

    /// The scheduled entry of a pass; `None` if culled or unknown.
    pub fn scheduled(&self, pass: PassId) -> Option<&ScheduledPass> {
        let pos = self.passes.get(pass.0 as usize)?.position?;
        self.schedule.get(pos as usize)
    }

    /// The scheduled entry of the pass named `name`.
    pub fn scheduled_by_name(&self, name: &str) -> Option<&ScheduledPass> {
        self.scheduled(self.pass_id(name)?)
    }

    /// Names of the scheduled passes, in order.
    pub fn schedule_names(&self) -> Vec<&str> {
        self.schedule
            .iter()
            .map(|s| self.passes[s.pass.0 as usize].name.as_str())
            .collect()
    }
}

impl<C> RenderGraph<'_, C> {
    /// Compiles the declared graph (see [`compile`]). Callbacks are not touched.
    pub fn compile(
        &self,
        caps: &DeviceCaps,
        memory: &dyn MemoryModel,
        options: CompileOptions,
    ) -> Result<CompiledGraph, GraphError> {
        if let Some(e) = self.declaration_error() {
            return Err(e.clone());
        }
        compile(self.decl(), caps, memory, options)
    }
}

/// Bit of one access kind in [`Use::kinds`]; bit 31 marks an external (final) state.
fn access_kind_bit(a: AccessType) -> u32 {
    use super::access::ShaderStage as S;
    let stage = |s: S| match s {
        S::Vertex => 0,
        S::Fragment => 1,
        S::Compute => 2,
    };
    let i = match a {
        AccessType::ColorAttachmentWrite => 0,
        AccessType::DepthAttachmentWrite => 1,
        AccessType::DepthAttachmentRead => 2,
        AccessType::ResolveDestination => 3,
        AccessType::Sampled(s) => 4 + stage(s),
        AccessType::StorageRead(s) => 7 + stage(s),
        AccessType::StorageWrite(s) => 10 + stage(s),
        AccessType::Uniform(s) => 13 + stage(s),
        AccessType::VertexBuffer => 16,
        AccessType::IndexBuffer => 17,
        AccessType::IndirectBuffer => 18,
        AccessType::TransferSrc => 19,
        AccessType::TransferDst => 20,
        AccessType::Present => 21,
        AccessType::DepthResolveDestination => 22,
    };
    1 << i
}

const EXTERNAL_KIND: u32 = 1 << 31;

/// Layouts every read-only access here is happy with in `READ_ONLY_OPTIMAL`.
fn read_only_compatible(l: vk::ImageLayout) -> bool {
    matches!(
        l,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
            | vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL
            | vk::ImageLayout::READ_ONLY_OPTIMAL
    )
}

/// Compiles a declared graph: a pure function of its inputs.
///
/// Steps: validation of descriptions; dependency edges (producer → consumer for every
/// consumed version, reader → next writer for write-after-read ordering); culling
/// backwards from passes that are side-effect or write an imported resource; topological
/// sort with a binary heap keyed by declaration index (O((V+E) log V), declaration order
/// breaks ties); per-pass validation against `caps`; usage derivation and lifetimes;
/// memory aliasing; per-subresource state tracking producing one barrier batch per pass;
/// rendering info with derived load/store ops.
pub fn compile(
    decl: &GraphDecl,
    caps: &DeviceCaps,
    memory_model: &dyn MemoryModel,
    options: CompileOptions,
) -> Result<CompiledGraph, GraphError> {
    let passes = &decl.passes;
    let resources = &decl.resources;
    let np = passes.len();
    let nr = resources.len();

    validate_structure(decl)?;
    validate_descriptions(decl)?;

    // --- Dependency edges. `deps` (producers) drive culling; `succ` drives ordering.
    let mut deps: Vec<Vec<u32>> = vec![Vec::new(); np];
    let mut succ: Vec<Vec<(u32, ResourceId)>> = vec![Vec::new(); np];
    let mut readers: Vec<Vec<u32>> = vec![Vec::new(); nr];
    let mut roots = Vec::new();
    for (pi, p) in passes.iter().enumerate() {
        let pi32 = pi as u32;
        let mut root = p.side_effect;
        for a in &p.accesses {
            let r = &resources[a.resource.0 as usize];
            let rid = a.resource.0 as usize;
            if a.version > 0 {
                // Versions are only created by the builder, so this index is in range;
                // `get` keeps a hand-built `GraphDecl` from panicking anyway.
                if let Some(w) = r.writers.get(a.version as usize - 1) {
                    if w.0 != pi32 {
                        deps[pi].push(w.0);
                        succ[w.0 as usize].push((pi32, a.resource));
                    }
                }
            }
            if a.new_version.is_some() {
                for &rd in &readers[rid] {
                    if rd != pi32 {
                        succ[rd as usize].push((pi32, a.resource));
                    }
                }
                readers[rid].clear();
                root |= r.import.is_some();
            } else {
                readers[rid].push(pi32);
            }
        }
        if root {
            roots.push(pi32);
        }
    }

    // --- Culling: everything a root (transitively) consumes stays.
    let mut live = vec![false; np];
    let mut stack = roots;
    for &r in &stack {
        live[r as usize] = true;
    }
    while let Some(p) = stack.pop() {
        for &d in &deps[p as usize] {
            if !live[d as usize] {
                live[d as usize] = true;
                stack.push(d);
            }
        }
    }

    // --- Topological order over live passes (Kahn, min-heap on declaration index).
    let order = topo_sort(np, &live, &succ).map_err(|(p, r)| GraphError::Cycle {
        pass: passes
            .get(p as usize)
            .map_or_else(String::new, |p| p.name.clone()),
        resource: resources
            .get(r.0 as usize)
            .map_or_else(String::new, |r| r.name.clone()),
    })?;
    let mut position = vec![None; np];
    for (i, &p) in order.iter().enumerate() {
        position[p as usize] = Some(i as u32);
    }

    // --- Validation against the device (all declared passes: a culled pass with an
    // invalid declaration is still a bug worth reporting).
    for p in passes {
        validate_pass(decl, p, caps)?;
    }

    // --- Usage, lifetimes, sync summary per resource (live passes only).
    let mut infos: Vec<ResourceInfo> = resources
        .iter()
        .map(|r| ResourceInfo {
            name: r.name.clone(),
            kind: r.kind,
            imported: r.import.map(|i| i.external),
            image_usage: vk::ImageUsageFlags::empty(),
            buffer_usage: vk::BufferUsageFlags::empty(),
            lifetime: None,
            versions: r.current_version(),
        })
        .collect();
    let mut sync = vec![(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE); nr];
    for (pos, &p) in order.iter().enumerate() {
        let pass = &passes[p as usize];
        if pass.draws && !pass.accesses.iter().any(|a| a.access.is_attachment()) {
            return Err(GraphError::DrawsWithoutAttachments {
                pass: pass.name.clone(),
            });
        }
        for a in &pass.accesses {
            let i = a.access.info();
            let ri = a.resource.0 as usize;
            check_usage(&resources[ri], pass, a.access)?;
            let info = &mut infos[ri];
            info.image_usage |= i.image_usage;
            info.buffer_usage |= i.buffer_usage;
            let pos = pos as u32;
            info.lifetime = Some(match info.lifetime {
                None => (pos, pos),
                Some((f, l)) => (f.min(pos), l.max(pos)),
            });
            sync[ri].0 |= i.stage;
            sync[ri].1 |= i.access & WRITE_ACCESS;
        }
    }

    // --- Memory plan for transients used by live passes.
    let mut items = Vec::new();
    for (ri, r) in resources.iter().enumerate() {
        let info = &infos[ri];
        let (Some((first, last)), None) = (info.lifetime, r.import) else {
            continue;
        };
        let (kind, req) = match &r.kind {
            ResourceKind::Image(d) => (
                HeapKind::Images,
                memory_model.image_requirements(d, info.image_usage),
            ),
            ResourceKind::Buffer(d) => (
                HeapKind::Buffers,
                memory_model.buffer_requirements(d, info.buffer_usage),
            ),
        };
        items.push(Item {
            resource: ResourceId(ri as u32),
            kind,
            req,
            first,
            last,
            stage: sync[ri].0,
            access: sync[ri].1,
        });
    }
    let planned = memory::plan(items, nr);

    // --- Per-subresource state, initialised from imports / aliasing.
    let mut states: Vec<Vec<SubState>> = resources
        .iter()
        .enumerate()
        .map(|(ri, r)| {
            let subs = match &r.kind {
                ResourceKind::Image(d) => (d.mip_levels as usize) * (d.array_layers as usize),
                ResourceKind::Buffer(_) => 1,
            };
            let init = match r.import {
                Some(imp) => {
                    SubState::initial(imp.initial.layout, imp.initial.stage, imp.initial.access)
                }
                None => {
                    let (stage, access) = planned.alias_wait[ri];
                    SubState::initial(vk::ImageLayout::UNDEFINED, stage, access)
                }
            };
            // Only resources live passes touch need state; keep the rest empty (cheap).
            if infos[ri].lifetime.is_some() || r.import.is_some() {
                vec![init; subs]
            } else {
                Vec::new()
            }
        })
        .collect();

    // --- Barriers and rendering info, pass by pass.
    let mut schedule = Vec::with_capacity(order.len());
    let mut uses: Vec<(u32, u32, Use)> = Vec::new();
    for (pos, &p) in order.iter().enumerate() {
        let pass = &passes[p as usize];
        // Rendering info first: load ops look at the state before this pass's barriers.
        let rendering = rendering_info(decl, pass, pos as u32, &infos, &states);
        collect_uses(decl, pass, &mut uses);
        let mut batch = BarrierBatch::default();
        apply_uses(decl, &uses, &mut states, &mut batch, &pass.name)?;
        // Attachment layouts are whatever the tracker settled on (a depth attachment also
        // sampled in the same pass ends up READ_ONLY_OPTIMAL, for example).
        let rendering = rendering.map(|mut r| {
            let layers_of = |res: ResourceId| match &resources[res.0 as usize].kind {
                ResourceKind::Image(d) => d.array_layers,
                ResourceKind::Buffer(_) => 1,
            };
            let layout_at = |res: ResourceId, range: &SubresourceRange| {
                let sub = range.base_mip * layers_of(res) + range.base_layer;
                states[res.0 as usize][sub as usize].layout
            };
            for a in r
                .color_attachments
                .iter_mut()
                .chain(r.depth_attachment.iter_mut())
            {
                a.layout = layout_at(a.resource, &a.range);
                if let Some(t) = a.resolve.as_mut() {
                    t.layout = layout_at(t.resource, &t.range);
                }
            }
            r
        });
        // The layout each access sees during the pass, for bindings (sampled images are
        // bound in the layout the tracker chose, which a mixed use may have changed).
        let access_layouts = pass
            .accesses
            .iter()
            .map(|a| match &resources[a.resource.0 as usize].kind {
                ResourceKind::Image(d) => {
                    let sub = a.range.base_mip * d.array_layers + a.range.base_layer;
                    states[a.resource.0 as usize][sub as usize].layout
                }
                ResourceKind::Buffer(_) => vk::ImageLayout::UNDEFINED,
            })
            .collect();
        schedule.push(ScheduledPass {
            pass: PassId(p),
            barriers: batch,
            rendering,
            access_layouts,
        });
    }

    // --- Trailing batch: imported resources' final states.
    let mut final_barriers = BarrierBatch::default();
    uses.clear();
    for (ri, r) in resources.iter().enumerate() {
        let Some(fin) = r.import.and_then(|i| i.final_state) else {
            continue;
        };
        let u = Use {
            stage: fin.stage,
            access: fin.access,
            layout: fin.layout,
            write: !(fin.access & WRITE_ACCESS).is_empty(),
            kinds: EXTERNAL_KIND,
        };
        for sub in 0..states[ri].len() as u32 {
            uses.push((ri as u32, sub, u));
        }
    }
    apply_uses(
        decl,
        &uses,
        &mut states,
        &mut final_barriers,
        "<end of graph>",
    )?;

    if options.full_barriers {
        for (i, sp) in schedule.iter_mut().enumerate() {
            make_full(&mut sp.barriers, i > 0);
        }
        make_full(&mut final_barriers, !schedule.is_empty());
    }
    if let Some(name) = options.drop_barriers_before {
        let sp = schedule
            .iter_mut()
            .find(|sp| passes[sp.pass.0 as usize].name == name)
            .ok_or_else(|| GraphError::UnknownPass(name.to_owned()))?;
        sp.barriers = BarrierBatch::default();
    }

    let culled = (0..np as u32)
        .filter(|&p| !live[p as usize])
        .map(PassId)
        .collect();
    let pass_infos = passes
        .iter()
        .enumerate()
        .map(|(i, p)| PassInfo {
            name: p.name.clone(),
            side_effect: p.side_effect,
            accesses: p.accesses.clone(),
            position: position[i],
        })
        .collect();
    Ok(CompiledGraph {
        resources: infos,
        passes: pass_infos,
        schedule,
        culled,
        final_barriers,
        memory: planned.plan,
        options,
    })
}

/// Kahn's algorithm over the live subgraph; ties go to the lowest declaration index.
/// Returns the order, or a (pass, resource) on a cycle.
pub(crate) fn topo_sort(
    n: usize,
    live: &[bool],
    succ: &[Vec<(u32, ResourceId)>],
) -> Result<Vec<u32>, (u32, ResourceId)> {
    let mut indeg = vec![0u32; n];
    for (p, s) in succ.iter().enumerate() {
        if !live[p] {
            continue;
        }
        for &(q, _) in s {
            if live[q as usize] {
                indeg[q as usize] += 1;
            }
        }
    }
    let mut heap: BinaryHeap<Reverse<u32>> = (0..n as u32)
        .filter(|&p| live[p as usize] && indeg[p as usize] == 0)
        .map(Reverse)
        .collect();
    let mut order = Vec::with_capacity(n);
    while let Some(Reverse(p)) = heap.pop() {
        order.push(p);
        for &(q, _) in &succ[p as usize] {
            if !live[q as usize] {
                continue;
            }
            indeg[q as usize] -= 1;
            if indeg[q as usize] == 0 {
                heap.push(Reverse(q));
            }
        }
    }
    let live_count = live.iter().filter(|&&l| l).count();
    if order.len() < live_count {
        // Some live pass still waits: it is on (or behind) a cycle. Report one whose
        // incoming edge comes from another waiting pass, with that edge's resource.
        for (p, s) in succ.iter().enumerate() {
            if !live[p] || indeg[p] == 0 {
                continue;
            }
            if let Some(&(q, r)) = s
                .iter()
                .find(|(q, _)| live[*q as usize] && indeg[*q as usize] > 0)
            {
                return Err((q, r));
            }
        }
        return Err((0, ResourceId(0)));
    }
    Ok(order)
}

/// Checks the indices a hand-built [`GraphDecl`] could get wrong (the builder always gets
/// them right), so that the rest of compile can index without panicking.
fn validate_structure(decl: &GraphDecl) -> Result<(), GraphError> {
    let np = decl.passes.len();
    for r in &decl.resources {
        if let Some(w) = r.writers.iter().find(|w| w.0 as usize >= np) {
            return Err(GraphError::InvalidDescription {
                pass: format!("#{}", w.0),
                resource: r.name.clone(),
                reason: "a version's writer is not a pass of this graph",
            });
        }
    }
    for p in &decl.passes {
        for a in &p.accesses {
            let Some(r) = decl.resources.get(a.resource.0 as usize) else {
                return Err(GraphError::UnknownResource {
                    pass: p.name.clone(),
                    id: a.resource.0,
                });
            };
            let current = r.current_version();
            if a.version > current || a.new_version.is_some_and(|v| v == 0 || v > current) {
                return Err(GraphError::StaleVersion {
                    pass: p.name.clone(),
                    resource: r.name.clone(),
                    used: a.version,
                    current,
                });
            }
            let range_ok = match &r.kind {
                ResourceKind::Image(d) => a.range.resolve(d) == Some(a.range),
                ResourceKind::Buffer(_) => true,
            };
            let resolve_ok = a.resolve_src.is_none_or(|i| i < p.accesses.len());
            if !range_ok || !resolve_ok {
                return Err(GraphError::InvalidRange {
                    pass: p.name.clone(),
                    resource: r.name.clone(),
                    range: a.range.to_string(),
                    reason: "outside the image (or a bad resolve source index)",
                });
            }
        }
    }
    Ok(())
}

/// More layers than this is a malformed description, not a real image (devices report
/// `maxImageArrayLayers` of 2048 or so); it also bounds the per-subresource state.
const MAX_ARRAY_LAYERS: u32 = 65_536;

fn validate_descriptions(decl: &GraphDecl) -> Result<(), GraphError> {
    for (ri, r) in decl.resources.iter().enumerate() {
        let reason = match &r.kind {
            ResourceKind::Image(d) => {
                let max_mips = 32 - d.extent.width.max(d.extent.height).max(1).leading_zeros();
                if d.extent.width == 0 || d.extent.height == 0 {
                    Some("zero extent")
                } else if d.mip_levels == 0 || d.mip_levels > max_mips {
                    Some("mip level count is zero or exceeds the full mip chain")
                } else if d.array_layers == 0 || d.array_layers > MAX_ARRAY_LAYERS {
                    Some("array layer count is zero or absurdly large")
                } else if d.samples.as_raw().count_ones() != 1 {
                    Some("sample count must be exactly one SampleCountFlags bit")
                } else if d.samples != vk::SampleCountFlags::TYPE_1 && d.mip_levels != 1 {
                    Some("multisampled images have one mip level")
                } else if d.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE)
                    && (d.array_layers % 6 != 0 || d.extent.width != d.extent.height)
                {
                    Some("cube-compatible images are square with a multiple of six layers")
                } else {
                    None
                }
            }
            ResourceKind::Buffer(d) => (d.size == 0).then_some("zero size"),
        };
        if let Some(reason) = reason {
            let rid = ResourceId(ri as u32);
            let pass = decl
                .passes
                .iter()
                .find(|p| p.accesses.iter().any(|a| a.resource == rid))
                .map_or_else(|| "<none>".to_owned(), |p| p.name.clone());
            return Err(GraphError::InvalidDescription {
                pass,
                resource: r.name.clone(),
                reason,
            });
        }
    }
    Ok(())
}

fn validate_pass(decl: &GraphDecl, p: &PassDecl, caps: &DeviceCaps) -> Result<(), GraphError> {
    let mut area: Option<(u32, u32, u32)> = None;
    let mut samples: Option<vk::SampleCountFlags> = None;
    for a in &p.accesses {
        let r = &decl.resources[a.resource.0 as usize];
        let ResourceKind::Image(d) = &r.kind else {
            continue;
        };
        let info = a.access.info();
        let aspect = d.aspect();
        let is_depth_access = matches!(
            a.access,
            AccessType::DepthAttachmentWrite
                | AccessType::DepthAttachmentRead
                | AccessType::DepthResolveDestination
        );
        let color_only = matches!(
            a.access,
            AccessType::ColorAttachmentWrite
                | AccessType::ResolveDestination
                | AccessType::StorageRead(_)
                | AccessType::StorageWrite(_)
        );
        let aspect_ok = if is_depth_access {
            aspect.intersects(vk::ImageAspectFlags::DEPTH | vk::ImageAspectFlags::STENCIL)
        } else if color_only {
            aspect == vk::ImageAspectFlags::COLOR
        } else {
            true
        };
        if !aspect_ok || !caps.features(d.format).contains(info.format_features) {
            return Err(GraphError::UnsupportedFormat {
                pass: p.name.clone(),
                resource: r.name.clone(),
                format: d.format,
                access: a.access,
                needed: info.format_features,
            });
        }
        if !a.access.is_attachment() {
            continue;
        }
        let supported = if is_depth_access {
            caps.depth_sample_counts
        } else {
            caps.color_sample_counts
        };
        if !supported.contains(d.samples) {
            return Err(GraphError::UnsupportedSampleCount {
                pass: p.name.clone(),
                resource: r.name.clone(),
                samples: d.samples,
            });
        }
        if let (AccessType::DepthResolveDestination, Some(mode)) = (a.access, a.resolve_mode) {
            if !caps.depth_resolve_modes.contains(mode) {
                return Err(GraphError::UnsupportedResolveMode {
                    pass: p.name.clone(),
                    resource: r.name.clone(),
                    mode,
                    supported: caps.depth_resolve_modes,
                });
            }
        }
        if !matches!(
            a.access,
            AccessType::ResolveDestination | AccessType::DepthResolveDestination
        ) {
            match samples {
                None => samples = Some(d.samples),
                Some(s) if s != d.samples => {
                    return Err(GraphError::InvalidAccess {
                        pass: p.name.clone(),
                        resource: r.name.clone(),
                        access: a.access,
                        reason: "attachments of one pass must have the same sample count",
                    })
                }
                Some(_) => {}
            }
        }
        let e = d.mip_extent(a.range.base_mip);
        let here = (e.width, e.height, a.range.layer_count);
        match area {
            None => area = Some(here),
            Some(expected) if expected != here => {
                return Err(GraphError::ExtentMismatch {
                    pass: p.name.clone(),
                    resource: r.name.clone(),
                    expected,
                    found: here,
                })
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Flattens a pass's accesses into per-subresource uses, merged per subresource
/// (several accesses to one subresource in one pass OR together; conflicting layouts
/// fall back to `READ_ONLY_OPTIMAL` for read-only mixes, else `GENERAL`).
fn collect_uses(decl: &GraphDecl, pass: &PassDecl, out: &mut Vec<(u32, u32, Use)>) {
    out.clear();
    for a in &pass.accesses {
        let info = a.access.info();
        let u = Use {
            stage: info.stage,
            access: info.access,
            layout: info.layout,
            write: info.write,
            kinds: access_kind_bit(a.access),
        };
        let r = &decl.resources[a.resource.0 as usize];
        match &r.kind {
            ResourceKind::Image(d) => {
                let rg = a.range;
                for mip in rg.base_mip..rg.base_mip + rg.mip_count {
                    for layer in rg.base_layer..rg.base_layer + rg.layer_count {
                        out.push((a.resource.0, mip * d.array_layers + layer, u));
                    }
                }
            }
            ResourceKind::Buffer(_) => out.push((a.resource.0, 0, u)),
        }
    }
    if out.len() <= 1 {
        return;
    }
    out.sort_by_key(|&(r, s, _)| (r, s));
    let mut w = 0;
    for i in 1..out.len() {
        if out[i].0 == out[w].0 && out[i].1 == out[w].1 {
            let (a, b) = (out[w].2, out[i].2);
            let layout = if a.layout == b.layout {
                a.layout
            } else if !a.write
                && !b.write
                && read_only_compatible(a.layout)
                && read_only_compatible(b.layout)
            {
                vk::ImageLayout::READ_ONLY_OPTIMAL
            } else {
                vk::ImageLayout::GENERAL
            };
            out[w].2 = Use {
                stage: a.stage | b.stage,
                access: a.access | b.access,
                layout,
                write: a.write || b.write,
                kinds: a.kinds | b.kinds,
            };
        } else {
            w += 1;
            out[w] = out[i];
        }
    }
    out.truncate(w + 1);
}

/// Runs uses (sorted by resource, subresource) through the tracker into `batch`.
fn apply_uses(
    decl: &GraphDecl,
    uses: &[(u32, u32, Use)],
    states: &mut [Vec<SubState>],
    batch: &mut BarrierBatch,
    pass_name: &str,
) -> Result<(), GraphError> {
    let mut i = 0;
    let mut transitions: Vec<(u32, Transition)> = Vec::new();
    while i < uses.len() {
        let ri = uses[i].0;
        let r = &decl.resources[ri as usize];
        let mut j = i;
        transitions.clear();
        while j < uses.len() && uses[j].0 == ri {
            let (_, sub, u) = uses[j];
            let st = &mut states[ri as usize][sub as usize];
            let is_image = matches!(r.kind, ResourceKind::Image(_));
            // Reading undefined contents of a transient: caught per subresource here, since
            // versions are per resource (a pass may write face 3 and another read face 2).
            if !u.write
                && u.kinds != EXTERNAL_KIND
                && r.import.is_none()
                && st.layout == vk::ImageLayout::UNDEFINED
                && is_image
            {
                let layers = r.image_desc().map_or(1, |d| d.array_layers);
                return Err(GraphError::ReadBeforeWrite {
                    pass: pass_name.to_owned(),
                    resource: r.name.clone(),
                    detail: format!("mip {} layer {}", sub / layers, sub % layers),
                });
            }
            if let Some(t) = st.apply(&u, is_image) {
                transitions.push((sub, t));
            }
            j += 1;
        }
        match &r.kind {
            ResourceKind::Image(d) => {
                for (range, t) in merge_ranges(&transitions, d.array_layers) {
                    batch.images.push(ImageBarrier {
                        resource: ResourceId(ri),
                        range,
                        aspect: d.aspect(),
                        old_layout: t.old_layout,
                        new_layout: t.new_layout,
                        src_stage: t.src_stage,
                        src_access: t.src_access,
                        dst_stage: t.dst_stage,
                        dst_access: t.dst_access,
                    });
                }
            }
            ResourceKind::Buffer(_) => {
                for (_, t) in &transitions {
                    batch.buffers.push(BufferBarrier {
                        resource: ResourceId(ri),
                        src_stage: t.src_stage,
                        src_access: t.src_access,
                        dst_stage: t.dst_stage,
                        dst_access: t.dst_access,
                    });
                }
            }
        }
        i = j;
    }
    Ok(())
}

/// An access to an imported resource whose real usage flags are known must be covered by
/// them: otherwise the barrier and layout would be valid and the object not.
fn check_usage(res: &ResourceDecl, pass: &PassDecl, access: AccessType) -> Result<(), GraphError> {
    let Some(import) = res.import else {
        return Ok(());
    };
    let i = access.info();
    let missing = match (import.image_usage, import.buffer_usage) {
        (Some(have), _) if !have.contains(i.image_usage) => {
            format!("{:?}", i.image_usage & !have)
        }
        (_, Some(have)) if !have.contains(i.buffer_usage) => {
            format!("{:?}", i.buffer_usage & !have)
        }
        _ => return Ok(()),
    };
    Err(GraphError::MissingUsage {
        pass: pass.name.clone(),
        resource: res.name.clone(),
        access,
        missing,
    })
}

/// Rewrites a batch for `full_barriers`: layout transitions only, with full masks, plus
/// one global barrier when `between` (i.e. not before the first pass).
fn make_full(batch: &mut BarrierBatch, between: bool) {
    let full = MemoryBarrier::FULL;
    batch.buffers.clear();
    batch.images.retain(|b| b.old_layout != b.new_layout);
    for b in &mut batch.images {
        b.src_stage = full.src_stage;
        b.src_access = full.src_access;
        b.dst_stage = full.dst_stage;
        b.dst_access = full.dst_access;
    }
    batch.memory.clear();
    if between {
        batch.memory.push(full);
    }
}

/// Rendering info of a pass from its attachment accesses; `states` is the tracker state
/// *before* the pass (to tell undefined contents from ones to load).
fn rendering_info(
    decl: &GraphDecl,
    pass: &PassDecl,
    pos: u32,
    infos: &[ResourceInfo],
    states: &[Vec<SubState>],
) -> Option<RenderingInfo> {
    let mut rendering: Option<RenderingInfo> = None;
    for (ai, a) in pass.accesses.iter().enumerate() {
        if !matches!(
            a.access,
            AccessType::ColorAttachmentWrite
                | AccessType::DepthAttachmentWrite
                | AccessType::DepthAttachmentRead
        ) {
            continue;
        }
        let r = &decl.resources[a.resource.0 as usize];
        let Some(d) = r.image_desc() else { continue };
        let sub = a.range.base_mip * d.array_layers + a.range.base_layer;
        let undefined = states[a.resource.0 as usize]
            .get(sub as usize)
            .is_none_or(|s| s.layout == vk::ImageLayout::UNDEFINED);
        let used_later = infos[a.resource.0 as usize]
            .lifetime
            .is_some_and(|(_, last)| last > pos);
        let (load_op, store_op) = if a.access == AccessType::DepthAttachmentRead {
            (vk::AttachmentLoadOp::LOAD, vk::AttachmentStoreOp::NONE)
        } else {
            let load = if a.clear.is_some() {
                vk::AttachmentLoadOp::CLEAR
            } else if undefined {
                vk::AttachmentLoadOp::DONT_CARE
            } else {
                vk::AttachmentLoadOp::LOAD
            };
            let store = if r.import.is_some() || used_later {
                vk::AttachmentStoreOp::STORE
            } else {
                vk::AttachmentStoreOp::DONT_CARE
            };
            (load, store)
        };
        let resolve = pass
            .accesses
            .iter()
            .find(|x| {
                matches!(
                    x.access,
                    AccessType::ResolveDestination | AccessType::DepthResolveDestination
                ) && x.resolve_src == Some(ai)
            })
            .map(|x| ResolveTarget {
                resource: x.resource,
                range: x.range,
                layout: x.access.info().layout,
                mode: x.resolve_mode.unwrap_or(vk::ResolveModeFlags::AVERAGE),
            });
        let att = AttachmentInfo {
            resource: a.resource,
            range: a.range,
            layout: a.access.info().layout,
            load_op,
            store_op,
            clear: a.clear,
            resolve,
        };
        let r = rendering.get_or_insert_with(|| RenderingInfo {
            extent: d.mip_extent(a.range.base_mip),
            layer_count: a.range.layer_count,
            color_attachments: Vec::new(),
            depth_attachment: None,
        });
        if a.access == AccessType::ColorAttachmentWrite {
            r.color_attachments.push(att);
        } else {
            r.depth_attachment = Some(att);
        }
    }
    rendering
}
