//! Transient memory planning: lifetimes and aliasing.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ash::vk;

use super::caps::{align_up, MemoryRequirements};
use super::resource::ResourceId;

/// Whether a heap holds images or buffers. They never share a heap, which sidesteps
/// `bufferImageGranularity` (linear and optimal resources on one page) entirely.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum HeapKind {
    /// Optimal-tiling images.
    Images,
    /// Buffers.
    Buffers,
}

/// One memory allocation execution makes; transients are bound inside it at offsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeapPlan {
    /// What lives here.
    pub kind: HeapKind,
    /// Bytes to allocate.
    pub size: u64,
    /// Largest alignment of the resources inside.
    pub alignment: u64,
    /// Intersection of the resources' `memory_type_bits`: allocate from one of these.
    pub memory_type_bits: u32,
}

/// Where one transient lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Allocation {
    /// Index into [`MemoryPlan::heaps`].
    pub heap: usize,
    /// Byte offset inside the heap (aligned).
    pub offset: u64,
    /// What the memory model asked for.
    pub requirements: MemoryRequirements,
    /// True when the range (or part of it) was used by an earlier transient: the first
    /// barrier of this resource waits for that transient's last use.
    pub aliased: bool,
}

/// The memory plan of a compiled graph.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct MemoryPlan {
    /// Allocations to make.
    pub heaps: Vec<HeapPlan>,
    /// Placement per resource ([`ResourceId`] index); `None` for imported resources and
    /// transients no live pass uses.
    pub allocations: Vec<Option<Allocation>>,
    /// Bytes of all heaps (with aliasing).
    pub aliased_bytes: u64,
    /// Bytes of all transients allocated separately (without aliasing).
    pub unaliased_bytes: u64,
}

/// A transient to place.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Item {
    pub resource: ResourceId,
    pub kind: HeapKind,
    pub req: MemoryRequirements,
    /// First and last schedule positions using it (inclusive).
    pub first: u32,
    pub last: u32,
    /// Stages of all its uses and its write accesses: what a later occupant waits for.
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
}

/// A free range, remembering what its previous occupants did (for the aliasing barrier).
#[derive(Debug, Clone, Copy)]
struct Free {
    offset: u64,
    end: u64,
    used: bool,
    stage: vk::PipelineStageFlags2,
    access: vk::AccessFlags2,
}

struct Heap {
    plan: HeapPlan,
    /// Sorted by offset, coalesced; the last block extends to `u64::MAX` (heap growth).
    free: Vec<Free>,
}

impl Heap {
    fn new(kind: HeapKind, bits: u32) -> Heap {
        Heap {
            plan: HeapPlan {
                kind,
                size: 0,
                alignment: 1,
                memory_type_bits: bits,
            },
            free: vec![Free {
                offset: 0,
                end: u64::MAX,
                used: false,
                stage: vk::PipelineStageFlags2::NONE,
                access: vk::AccessFlags2::NONE,
            }],
        }
    }

    /// First free block that fits, as (block index, aligned offset).
    fn find(&self, req: &MemoryRequirements, reuse_only: bool) -> Option<(usize, u64)> {
        self.free.iter().enumerate().find_map(|(i, b)| {
            if reuse_only && !b.used {
                return None;
            }
            let at = align_up(b.offset, req.alignment);
            let end = at.checked_add(req.size)?;
            (end <= b.end).then_some((i, at))
        })
    }

    /// Takes `[at, at + size)` out of block `i`; returns that block.
    fn take(&mut self, i: usize, at: u64, size: u64) -> Free {
        let b = self.free[i];
        let end = at + size;
        let mut pieces = Vec::with_capacity(2);
        if b.offset < at {
            pieces.push(Free { end: at, ..b });
        }
        if end < b.end {
            pieces.push(Free { offset: end, ..b });
        }
        self.free.splice(i..=i, pieces);
        self.plan.size = self.plan.size.max(end);
        b
    }

    /// Returns `[offset, end)` to the free list, coalescing neighbours (their sync merges:
    /// over-waiting is safe, under-waiting is not).
    fn give_back(&mut self, mut block: Free) {
        let i = self.free.partition_point(|b| b.offset < block.offset);
        let mut lo = i;
        let mut hi = i;
        if lo > 0 && self.free[lo - 1].end == block.offset {
            lo -= 1;
        }
        if hi < self.free.len() && self.free[hi].offset == block.end {
            hi += 1;
        }
        for b in &self.free[lo..hi] {
            block.offset = block.offset.min(b.offset);
            block.end = block.end.max(b.end);
            block.used |= b.used;
            block.stage |= b.stage;
            block.access |= b.access;
        }
        self.free.splice(lo..hi, [block]);
    }
}

/// Per-resource result of planning: placement and what its first use must wait for.
pub(crate) struct Planned {
    pub plan: MemoryPlan,
    /// Per resource: (stages, accesses) of earlier occupants of its memory.
    pub alias_wait: Vec<(vk::PipelineStageFlags2, vk::AccessFlags2)>,
}

/// Greedy interval placement: transients in order of first use (larger first on ties) go
/// to the first free block that fits, preferring memory freed by transients whose
/// lifetimes ended; blocks return to the free list after their last use. O(n log n) plus
/// the free-list scans, which stay short because freed blocks coalesce.
pub(crate) fn plan(mut items: Vec<Item>, resource_count: usize) -> Planned {
    items.sort_by_key(|it| (it.first, Reverse(it.req.size), it.resource));
    let mut heaps: Vec<Heap> = Vec::new();
    let mut allocations = vec![None; resource_count];
    let mut alias_wait =
        vec![(vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE); resource_count];
    // Live allocations by last use: (last, item index, heap, offset).
    let mut active: BinaryHeap<Reverse<(u32, usize, usize, u64)>> = BinaryHeap::new();
    let mut unaliased = 0u64;
    for (idx, it) in items.iter().enumerate() {
        while let Some(Reverse((last, j, h, off))) = active.peek().copied() {
            if last >= it.first {
                break;
            }
            active.pop();
            let done = &items[j];
            heaps[h].give_back(Free {
                offset: off,
                end: off.saturating_add(done.req.size),
                used: true,
                stage: done.stage,
                access: done.access,
            });
        }
        unaliased = unaliased.saturating_add(it.req.size);
        let compatible = |h: &Heap| {
            h.plan.kind == it.kind && h.plan.memory_type_bits & it.req.memory_type_bits != 0
        };
        // Prefer reusing freed memory; else grow the first compatible heap; else a new one.
        let mut choice = heaps
            .iter()
            .enumerate()
            .filter(|(_, h)| compatible(h))
            .find_map(|(hi, h)| h.find(&it.req, true).map(|(bi, at)| (hi, bi, at)));
        if choice.is_none() {
            choice = heaps
                .iter()
                .enumerate()
                .filter(|(_, h)| compatible(h))
                .find_map(|(hi, h)| h.find(&it.req, false).map(|(bi, at)| (hi, bi, at)));
        }
        let (hi, bi, at) = match choice {
            Some(c) => c,
            None => {
                heaps.push(Heap::new(it.kind, it.req.memory_type_bits));
                let hi = heaps.len() - 1;
                // A fresh heap's single block starts at 0, which every alignment accepts;
                // only a size near u64::MAX can fail, and then it saturates to the block.
                let (bi, at) = heaps[hi].find(&it.req, false).unwrap_or((0, 0));
                (hi, bi, at)
            }
        };
        let heap = &mut heaps[hi];
        let size = it.req.size.min(u64::MAX - at);
        let block = heap.take(bi, at, size);
        heap.plan.alignment = heap.plan.alignment.max(it.req.alignment.max(1));
        heap.plan.memory_type_bits &= it.req.memory_type_bits;
        allocations[it.resource.0 as usize] = Some(Allocation {
            heap: hi,
            offset: at,
            requirements: it.req,
            aliased: block.used,
        });
        if block.used {
            alias_wait[it.resource.0 as usize] = (block.stage, block.access);
        }
        active.push(Reverse((it.last, idx, hi, at)));
    }
    let heaps: Vec<HeapPlan> = heaps.into_iter().map(|h| h.plan).collect();
    let aliased_bytes = heaps.iter().fold(0u64, |a, h| a.saturating_add(h.size));
    Planned {
        plan: MemoryPlan {
            heaps,
            allocations,
            aliased_bytes,
            unaliased_bytes: unaliased,
        },
        alias_wait,
    }
}
