//! Barrier types and the per-subresource state tracker that derives them.

use ash::vk;

use super::access::WRITE_ACCESS;
use super::resource::{ResourceId, SubresourceRange};

/// One image memory barrier (maps 1:1 to `VkImageMemoryBarrier2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageBarrier {
    /// The image.
    pub resource: ResourceId,
    /// Subresources (adjacent ones with identical transitions are merged).
    pub range: SubresourceRange,
    /// Aspect mask of the image's format.
    pub aspect: vk::ImageAspectFlags,
    /// Layout before (`UNDEFINED` discards contents).
    pub old_layout: vk::ImageLayout,
    /// Layout after.
    pub new_layout: vk::ImageLayout,
    /// Stages to wait for.
    pub src_stage: vk::PipelineStageFlags2,
    /// Writes to make available (empty for write-after-read: execution dependency only).
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses the data is made visible to.
    pub dst_access: vk::AccessFlags2,
}

impl ImageBarrier {
    /// The Vulkan barrier for the real image execution bound to `resource`.
    pub fn to_vk(&self, image: vk::Image) -> vk::ImageMemoryBarrier2<'static> {
        vk::ImageMemoryBarrier2::default()
            .src_stage_mask(self.src_stage)
            .src_access_mask(self.src_access)
            .dst_stage_mask(self.dst_stage)
            .dst_access_mask(self.dst_access)
            .old_layout(self.old_layout)
            .new_layout(self.new_layout)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(image)
            .subresource_range(self.range.to_vk(self.aspect))
    }
}

/// One buffer memory barrier over the whole buffer (`VkBufferMemoryBarrier2`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BufferBarrier {
    /// The buffer.
    pub resource: ResourceId,
    /// Stages to wait for.
    pub src_stage: vk::PipelineStageFlags2,
    /// Writes to make available.
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses the data is made visible to.
    pub dst_access: vk::AccessFlags2,
}

impl BufferBarrier {
    /// The Vulkan barrier for the real buffer execution bound to `resource`.
    pub fn to_vk(&self, buffer: vk::Buffer) -> vk::BufferMemoryBarrier2<'static> {
        vk::BufferMemoryBarrier2::default()
            .src_stage_mask(self.src_stage)
            .src_access_mask(self.src_access)
            .dst_stage_mask(self.dst_stage)
            .dst_access_mask(self.dst_access)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(buffer)
            .offset(0)
            .size(vk::WHOLE_SIZE)
    }
}

/// A global memory barrier (`VkMemoryBarrier2`); used by the `full_barriers` debug mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MemoryBarrier {
    /// Stages to wait for.
    pub src_stage: vk::PipelineStageFlags2,
    /// Writes to make available.
    pub src_access: vk::AccessFlags2,
    /// Stages that wait.
    pub dst_stage: vk::PipelineStageFlags2,
    /// Accesses the data is made visible to.
    pub dst_access: vk::AccessFlags2,
}

impl MemoryBarrier {
    /// Everything waits for everything: the `full_barriers` sledgehammer.
    pub const FULL: MemoryBarrier = MemoryBarrier {
        src_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        src_access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::MEMORY_READ.as_raw() | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
        ),
        dst_stage: vk::PipelineStageFlags2::ALL_COMMANDS,
        dst_access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::MEMORY_READ.as_raw() | vk::AccessFlags2::MEMORY_WRITE.as_raw(),
        ),
    };

    /// The Vulkan barrier.
    pub fn to_vk(&self) -> vk::MemoryBarrier2<'static> {
        vk::MemoryBarrier2::default()
            .src_stage_mask(self.src_stage)
            .src_access_mask(self.src_access)
            .dst_stage_mask(self.dst_stage)
            .dst_access_mask(self.dst_access)
    }
}

/// All barriers recorded before one pass (or after the last one): execution issues them
/// with a single `vkCmdPipelineBarrier2`, so the driver sees one batch per pass.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct BarrierBatch {
    /// Image barriers, with layout transitions.
    pub images: Vec<ImageBarrier>,
    /// Buffer barriers.
    pub buffers: Vec<BufferBarrier>,
    /// Global memory barriers.
    pub memory: Vec<MemoryBarrier>,
}

impl BarrierBatch {
    /// True when there is nothing to record (skip the `vkCmdPipelineBarrier2` call).
    pub fn is_empty(&self) -> bool {
        self.images.is_empty() && self.buffers.is_empty() && self.memory.is_empty()
    }

    /// Number of barriers of all kinds.
    pub fn len(&self) -> usize {
        self.images.len() + self.buffers.len() + self.memory.len()
    }
}

/// A needed transition of one subresource (or buffer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Transition {
    pub old_layout: vk::ImageLayout,
    pub new_layout: vk::ImageLayout,
    pub src_stage: vk::PipelineStageFlags2,
    pub src_access: vk::AccessFlags2,
    pub dst_stage: vk::PipelineStageFlags2,
    pub dst_access: vk::AccessFlags2,
}

/// The combined use of one subresource by one pass (all its accesses to it OR-ed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Use {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
    pub write: bool,
    /// Bit set of access kinds (see `access_kind_bit`), to know exactly which readers have
    /// already seen the last write. Tracking stages and access masks separately would
    /// wrongly treat "fragment sampled + compute storage read" as covering compute sampling.
    pub kinds: u32,
}

/// Synchronization state of one subresource (or buffer) between passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct SubState {
    pub layout: vk::ImageLayout,
    /// Stages of the last write (or of the layout transition's consumer).
    pub write_stage: vk::PipelineStageFlags2,
    /// Write accesses still to be made available.
    pub write_access: vk::AccessFlags2,
    /// Access kinds that have seen the last write.
    pub visible_kinds: u32,
    /// Stages that read since the last write (a later write must wait for them: WAR).
    pub read_stage: vk::PipelineStageFlags2,
}

impl SubState {
    /// State at graph start: `layout`, with `stage`/`access` as the previous use.
    pub fn initial(
        layout: vk::ImageLayout,
        stage: vk::PipelineStageFlags2,
        access: vk::AccessFlags2,
    ) -> SubState {
        let writes = access & WRITE_ACCESS;
        if writes.is_empty() && !stage.is_empty() {
            // A read-only previous use: later writes only need an execution dependency.
            SubState {
                layout,
                write_stage: vk::PipelineStageFlags2::NONE,
                write_access: vk::AccessFlags2::NONE,
                visible_kinds: 0,
                read_stage: stage,
            }
        } else {
            SubState {
                layout,
                write_stage: stage,
                write_access: writes,
                visible_kinds: 0,
                read_stage: vk::PipelineStageFlags2::NONE,
            }
        }
    }

    /// Applies `u`, returning the barrier it needs first, if any.
    ///
    /// Rules (per subresource):
    /// - layout change or write: wait for the readers since the last write if there were any
    ///   (WAR: execution dependency only — those readers were already ordered after the
    ///   write, so the chain covers WAW too), else for the last write with its accesses made
    ///   available (WAW/RAW through a transition);
    /// - read in the same layout: nothing if no write is pending or this kind of read
    ///   already saw it (read-after-read), else wait for the write (RAW).
    pub fn apply(&mut self, u: &Use, is_image: bool) -> Option<Transition> {
        let layout_change = is_image && self.layout != u.layout;
        let old_layout = self.layout;
        if u.write || layout_change {
            let (src_stage, src_access) = if !self.read_stage.is_empty() {
                (self.read_stage, vk::AccessFlags2::NONE)
            } else {
                (self.write_stage, self.write_access)
            };
            let needed = layout_change || !src_stage.is_empty() || !src_access.is_empty();
            if u.write {
                *self = SubState {
                    layout: u.layout,
                    write_stage: u.stage,
                    write_access: u.access & WRITE_ACCESS,
                    visible_kinds: 0,
                    read_stage: vk::PipelineStageFlags2::NONE,
                };
            } else {
                // A read that needed a transition: the transition is the last "write"; the
                // barrier made it visible to this read only, so other readers still need
                // one (chained through this read's stages, nothing left to make available).
                *self = SubState {
                    layout: u.layout,
                    write_stage: u.stage,
                    write_access: vk::AccessFlags2::NONE,
                    visible_kinds: u.kinds,
                    read_stage: u.stage,
                };
            }
            if !needed || (!layout_change && u.stage.is_empty() && u.access.is_empty()) {
                return None;
            }
            return Some(Transition {
                old_layout: if is_image { old_layout } else { u.layout },
                new_layout: u.layout,
                src_stage,
                src_access,
                dst_stage: u.stage,
                dst_access: u.access,
            });
        }
        let pending = !self.write_stage.is_empty() || !self.write_access.is_empty();
        let seen = u.kinds & !self.visible_kinds == 0;
        self.read_stage |= u.stage;
        if !pending || seen || (u.stage.is_empty() && u.access.is_empty()) {
            self.visible_kinds |= u.kinds;
            return None;
        }
        self.visible_kinds |= u.kinds;
        Some(Transition {
            old_layout: self.layout,
            new_layout: self.layout,
            src_stage: self.write_stage,
            src_access: self.write_access,
            dst_stage: u.stage,
            dst_access: u.access,
        })
    }
}

/// Merges per-subresource transitions of one image (given in ascending `mip * layers +
/// layer` order) into rectangles of identical transitions: first runs of layers, then runs
/// of mips with the same layer run.
pub(crate) fn merge_ranges(
    transitions: &[(u32, Transition)],
    layers: u32,
) -> Vec<(SubresourceRange, Transition)> {
    let layers = layers.max(1);
    let mut rects: Vec<(SubresourceRange, Transition)> = Vec::new();
    let mut i = 0;
    while i < transitions.len() {
        let (sub, t) = transitions[i];
        let mip = sub / layers;
        let layer = sub % layers;
        let mut j = i + 1;
        while j < transitions.len()
            && transitions[j].0 == sub + (j - i) as u32
            && transitions[j].0 / layers == mip
            && transitions[j].1 == t
        {
            j += 1;
        }
        let count = (j - i) as u32;
        // Extend a rectangle that ended at the previous mip with the same layer run.
        let extend = rects.iter_mut().rev().find(|(r, rt)| {
            r.base_mip + r.mip_count == mip
                && r.base_layer == layer
                && r.layer_count == count
                && *rt == t
        });
        match extend {
            Some((r, _)) => r.mip_count += 1,
            None => rects.push((
                SubresourceRange {
                    base_mip: mip,
                    mip_count: 1,
                    base_layer: layer,
                    layer_count: count,
                },
                t,
            )),
        }
        i = j;
    }
    rects
}
