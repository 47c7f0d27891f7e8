//! Device-free tests of declaration and compilation.

use std::cell::Cell;

use ash::vk;

use super::compile::topo_sort;
use super::*;

type Graph = RenderGraph<'static, ()>;

const RGBA: vk::Format = vk::Format::R8G8B8A8_UNORM;
const HDR: vk::Format = vk::Format::R16G16B16A16_SFLOAT;
const DEPTH: vk::Format = vk::Format::D32_SFLOAT;
const FRAG: AccessType = AccessType::Sampled(ShaderStage::Fragment);
const COMP: AccessType = AccessType::Sampled(ShaderStage::Compute);

fn mem() -> SimpleMemoryModel {
    SimpleMemoryModel {
        image_alignment: 256,
        buffer_alignment: 256,
        memory_type_bits: 0b11,
    }
}

fn build<C>(g: &RenderGraph<'_, C>) -> CompiledGraph {
    g.compile(&DeviceCaps::typical(), &mem(), CompileOptions::default())
        .unwrap_or_else(|e| panic!("compile failed: {e}"))
}

fn try_build<C>(g: &RenderGraph<'_, C>) -> Result<CompiledGraph, GraphError> {
    g.compile(&DeviceCaps::typical(), &mem(), CompileOptions::default())
}

/// An imported 64×64 RGBA readback target, left in TRANSFER_SRC.
fn readback(g: &mut Graph) -> ImageHandle {
    g.import_image(
        "readback",
        ImportedImage::new(
            ExternalId(1),
            ImageDesc::new(RGBA, 64, 64),
            ResourceState::UNDEFINED,
        )
        .with_final(ResourceState::TRANSFER_SRC),
    )
}

fn images_for<'a>(c: &'a CompiledGraph, pass: &str, res: &str) -> Vec<&'a ImageBarrier> {
    let r = c.resource_id(res).expect("resource");
    c.scheduled_by_name(pass)
        .expect("scheduled pass")
        .barriers
        .images
        .iter()
        .filter(|b| b.resource == r)
        .collect()
}

fn one_image_barrier<'a>(c: &'a CompiledGraph, pass: &str, res: &str) -> &'a ImageBarrier {
    let v = images_for(c, pass, res);
    assert_eq!(
        v.len(),
        1,
        "expected one barrier for `{res}` before `{pass}`: {v:#?}"
    );
    v[0]
}

/// Writer → sampler → consumer writing the readback target.
fn write_then_sample() -> (Graph, ImageHandle) {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let t = g.add_pass("write").color_attachment(t, None).unwrap();
    let mut p = g.add_pass("sample");
    p.read(t, FRAG).unwrap();
    p.color_attachment(out, None).unwrap();
    (g, t)
}

#[test]
fn culls_unused_passes_and_keeps_side_effects() {
    let mut g = Graph::new();
    let a = g.create_image("a", ImageDesc::new(RGBA, 64, 64));
    let b = g.create_image("b", ImageDesc::new(RGBA, 64, 64));
    let c = g.create_image("c", ImageDesc::new(RGBA, 64, 64));
    let d = g.create_image("d", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let a = g.add_pass("A").color_attachment(a, None).unwrap();
    let b = g.add_pass("B unused").color_attachment(b, None).unwrap();
    {
        let mut p = g.add_pass("E reads unused");
        p.read(b, FRAG).unwrap();
        p.color_attachment(c, None).unwrap();
    }
    {
        let mut p = g.add_pass("C output");
        p.read(a, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    {
        let mut p = g.add_pass("D side effect");
        p.side_effect();
        p.color_attachment(d, None).unwrap();
    }
    let cg = build(&g);
    assert_eq!(cg.schedule_names(), ["A", "C output", "D side effect"]);
    let culled: Vec<_> = cg
        .culled
        .iter()
        .map(|p| cg.passes[p.0 as usize].name.as_str())
        .collect();
    assert_eq!(culled, ["B unused", "E reads unused"]);
    // Culled passes contribute neither usage nor memory.
    let c_id = cg.resource_id("c").unwrap();
    assert_eq!(cg.memory.allocations[c_id.0 as usize], None);
    assert!(cg.resources[c_id.0 as usize].lifetime.is_none());
}

#[test]
fn everything_culled_when_no_outputs() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 8, 8));
    g.add_pass("lonely").color_attachment(t, None).unwrap();
    let cg = build(&g);
    assert!(cg.schedule.is_empty());
    assert_eq!(cg.culled, [PassId(0)]);
    assert_eq!(cg.memory.aliased_bytes, 0);
}

#[test]
fn schedule_keeps_declaration_order_for_independent_passes() {
    let mut g = Graph::new();
    for i in 0..5 {
        let t = g.create_image(&format!("t{i}"), ImageDesc::new(RGBA, 8, 8));
        let mut p = g.add_pass(&format!("P{i}"));
        p.side_effect();
        p.color_attachment(t, None).unwrap();
    }
    let cg = build(&g);
    assert_eq!(cg.schedule_names(), ["P0", "P1", "P2", "P3", "P4"]);
}

#[test]
fn topo_sort_respects_edges_and_breaks_ties_by_declaration() {
    // Edges 3 → 0 and 2 → 1: ready set {2, 3}; 2 first, which frees 1 (lower than 3).
    let succ = vec![
        vec![],
        vec![],
        vec![(1, ResourceId(0))],
        vec![(0, ResourceId(0))],
    ];
    let order = topo_sort(4, &[true; 4], &succ).unwrap();
    assert_eq!(order, [2, 1, 3, 0]);
    // Culled nodes are skipped entirely, edges to them included.
    let order = topo_sort(4, &[true, true, false, true], &succ).unwrap();
    assert_eq!(order, [1, 3, 0]);
}

#[test]
fn topo_sort_detects_cycle() {
    let succ = vec![vec![(1, ResourceId(5))], vec![(0, ResourceId(5))], vec![]];
    let err = topo_sort(3, &[true; 3], &succ).unwrap_err();
    assert_eq!(err.1, ResourceId(5));
    assert!(err.0 < 2);
}

#[test]
fn cycle_in_hand_built_declaration_is_an_error() {
    // The builder cannot make a cycle; a hand-edited GraphDecl can.
    let mut g = Graph::new();
    let x = g.create_image("x", ImageDesc::new(RGBA, 8, 8));
    let y = g.create_image("y", ImageDesc::new(RGBA, 8, 8));
    {
        let mut p = g.add_pass("P0");
        p.side_effect();
        p.color_attachment(x, None).unwrap();
    }
    {
        let mut p = g.add_pass("P1");
        p.side_effect();
        p.color_attachment(y, None).unwrap();
    }
    let mut decl = g.decl().clone();
    // P0 reads y v1 (made by P1), P1 reads x v1 (made by P0).
    for (pass, res) in [(0usize, y.id), (1, x.id)] {
        decl.passes[pass].accesses.push(AccessDecl {
            resource: res,
            version: 1,
            new_version: None,
            access: FRAG,
            range: SubresourceRange::single(0, 0),
            clear: None,
            resolve_src: None,
            resolve_mode: None,
        });
    }
    let err = compile(
        &decl,
        &DeviceCaps::typical(),
        &mem(),
        CompileOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&err, GraphError::Cycle { pass, resource } if (pass == "P0" || pass == "P1") && (resource == "x" || resource == "y")),
        "{err}"
    );
}

#[test]
fn write_then_read_barrier_transitions_and_syncs() {
    let (g, _) = write_then_sample();
    let cg = build(&g);
    let first = one_image_barrier(&cg, "write", "t");
    assert_eq!(first.old_layout, vk::ImageLayout::UNDEFINED);
    assert_eq!(first.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(first.src_stage, vk::PipelineStageFlags2::NONE);
    assert_eq!(first.src_access, vk::AccessFlags2::NONE);

    let b = one_image_barrier(&cg, "sample", "t");
    assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(
        b.src_stage,
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
    );
    assert_eq!(b.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
    assert_eq!(b.dst_access, vk::AccessFlags2::SHADER_SAMPLED_READ);
    assert_eq!(b.aspect, vk::ImageAspectFlags::COLOR);
    assert_eq!(b.range, SubresourceRange::single(0, 0));
    // Usage is derived from the accesses.
    let t = &cg.resources[cg.resource_id("t").unwrap().0 as usize];
    assert_eq!(
        t.image_usage,
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED
    );
}

#[test]
fn read_after_read_same_layout_needs_no_barrier() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 64, 64));
    let u = g.create_image("u", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let t = g.add_pass("write").color_attachment(t, None).unwrap();
    let u = {
        let mut p = g.add_pass("read1");
        p.read(t, FRAG).unwrap();
        p.color_attachment(u, None).unwrap()
    };
    let u = {
        let mut p = g.add_pass("read2");
        p.read(t, FRAG).unwrap();
        p.color_attachment(u, None).unwrap()
    };
    let u = {
        let mut p = g.add_pass("read3 compute");
        p.read(t, COMP).unwrap();
        p.write(u, AccessType::StorageWrite(ShaderStage::Compute))
            .unwrap()
    };
    {
        let mut p = g.add_pass("final");
        p.read(u, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    assert_eq!(images_for(&cg, "read1", "t").len(), 1);
    assert!(
        images_for(&cg, "read2", "t").is_empty(),
        "read-after-read must not barrier"
    );
    // Same layout, but compute sampling has not seen the write yet: a sync-only barrier
    // chained through the fragment read (no layout change, nothing left to make available).
    let b = one_image_barrier(&cg, "read3 compute", "t");
    assert_eq!(b.old_layout, b.new_layout);
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
}

#[test]
fn read_to_read_with_layout_change_needs_barrier() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 64, 64));
    let u = g.create_image("u", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let t = g.add_pass("write").color_attachment(t, None).unwrap();
    let u = {
        let mut p = g.add_pass("sample");
        p.read(t, FRAG).unwrap();
        p.color_attachment(u, None).unwrap()
    };
    {
        let mut p = g.add_pass("copy");
        p.read(t, AccessType::TransferSrc).unwrap();
        p.read(u, FRAG).unwrap();
        p.write(out, AccessType::TransferDst).unwrap();
    }
    let cg = build(&g);
    let b = one_image_barrier(&cg, "copy", "t");
    assert_eq!(b.old_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
    // Write-after-read (a transition is a write): execution dependency on the reader only.
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
    assert_eq!(b.src_access, vk::AccessFlags2::NONE);
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::ALL_TRANSFER);
}

#[test]
fn write_after_write_has_memory_dependency_and_loads() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let t = g
        .add_pass("first")
        .color_attachment(t, Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0])))
        .unwrap();
    let t = g.add_pass("second").color_attachment(t, None).unwrap();
    {
        let mut p = g.add_pass("out");
        p.read(t, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let b = one_image_barrier(&cg, "second", "t");
    assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(
        b.src_stage,
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
    );
    assert_eq!(b.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert!(b.dst_access.contains(
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE | vk::AccessFlags2::COLOR_ATTACHMENT_READ
    ));

    let att = |pass: &str| {
        cg.scheduled_by_name(pass)
            .unwrap()
            .rendering
            .as_ref()
            .unwrap()
            .color_attachments[0]
    };
    assert_eq!(att("first").load_op, vk::AttachmentLoadOp::CLEAR);
    assert_eq!(
        att("first").clear,
        Some(ClearValue::Color([0.0, 0.0, 0.0, 1.0]))
    );
    assert_eq!(att("first").store_op, vk::AttachmentStoreOp::STORE);
    assert_eq!(att("second").load_op, vk::AttachmentLoadOp::LOAD);
    // `readback` is imported: first use, UNDEFINED initial layout → don't care; stored.
    assert_eq!(att("out").load_op, vk::AttachmentLoadOp::DONT_CARE);
    assert_eq!(att("out").store_op, vk::AttachmentStoreOp::STORE);
    assert_eq!(
        cg.scheduled_by_name("out")
            .unwrap()
            .rendering
            .as_ref()
            .unwrap()
            .extent,
        vk::Extent2D {
            width: 64,
            height: 64
        }
    );
}

#[test]
fn write_after_read_is_execution_dependency_only() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 64, 64));
    let u = g.create_image("u", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let t = g.add_pass("write").color_attachment(t, None).unwrap();
    let u = {
        let mut p = g.add_pass("read");
        p.read(t, FRAG).unwrap();
        p.color_attachment(u, None).unwrap()
    };
    let t = g
        .add_pass("rewrite")
        .write(t, AccessType::StorageWrite(ShaderStage::Compute))
        .unwrap();
    {
        let mut p = g.add_pass("out");
        p.read(t, FRAG).unwrap();
        p.read(u, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    assert_eq!(cg.schedule_names(), ["write", "read", "rewrite", "out"]);
    let b = one_image_barrier(&cg, "rewrite", "t");
    assert_eq!(b.old_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::GENERAL);
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::FRAGMENT_SHADER);
    assert!(b.src_access.is_empty(), "WAR needs no memory dependency");
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
    // And the read after the storage write waits for it with its writes made available.
    let b = one_image_barrier(&cg, "out", "t");
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
    assert_eq!(b.src_access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
}

#[test]
fn cube_face_write_does_not_wait_on_other_face_reads() {
    let mut g = Graph::new();
    let cube = g.create_image("cube", ImageDesc::cube(HDR, 32));
    let u = g.create_image("u", ImageDesc::new(RGBA, 64, 64));
    let out = readback(&mut g);
    let cube = g
        .add_pass("face2")
        .color_attachment_range(cube, SubresourceRange::layer(2), None)
        .unwrap();
    let u = {
        let mut p = g.add_pass("read face2");
        p.read_range(cube, FRAG, SubresourceRange::layer(2))
            .unwrap();
        p.color_attachment(u, None).unwrap()
    };
    let cube = g
        .add_pass("face3")
        .color_attachment_range(cube, SubresourceRange::layer(3), None)
        .unwrap();
    {
        let mut p = g.add_pass("out");
        p.read_range(cube, FRAG, SubresourceRange::layer(3))
            .unwrap();
        p.read(u, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let b = one_image_barrier(&cg, "face3", "cube");
    assert_eq!(b.range, SubresourceRange::single(0, 3));
    assert_eq!(b.old_layout, vk::ImageLayout::UNDEFINED);
    assert_eq!(
        b.src_stage,
        vk::PipelineStageFlags2::NONE,
        "must not wait on face 2's reader"
    );
    let r = cg
        .scheduled_by_name("face3")
        .unwrap()
        .rendering
        .as_ref()
        .unwrap();
    assert_eq!(
        r.extent,
        vk::Extent2D {
            width: 32,
            height: 32
        }
    );
    assert_eq!(r.layer_count, 1);
    assert_eq!(r.color_attachments[0].range, SubresourceRange::single(0, 3));
}

#[test]
fn per_face_barriers_merge_into_one_range() {
    let mut g = Graph::new();
    let mut cube = g.create_image("cube", ImageDesc::cube(HDR, 32));
    let out = readback(&mut g);
    for face in 0..6 {
        cube = g
            .add_pass(&format!("face{face}"))
            .color_attachment_range(cube, SubresourceRange::layer(face), None)
            .unwrap();
    }
    {
        let mut p = g.add_pass("sample cube");
        p.read(cube, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let b = one_image_barrier(&cg, "sample cube", "cube");
    assert_eq!(
        b.range,
        SubresourceRange {
            base_mip: 0,
            mip_count: 1,
            base_layer: 0,
            layer_count: 6
        }
    );
    assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert!(cg.resources[cg.resource_id("cube").unwrap().0 as usize]
        .image_usage
        .contains(vk::ImageUsageFlags::SAMPLED));
}

#[test]
fn mip_chain_generation_barriers_per_mip() {
    let mut g = Graph::new();
    let mut img = g.create_image("mips", ImageDesc::new(RGBA, 64, 64).mips(4));
    let out = readback(&mut g);
    img = g.add_pass("base").color_attachment(img, None).unwrap();
    for m in 1..4 {
        let mut p = g.add_pass(&format!("down{m}"));
        p.read_range(img, FRAG, SubresourceRange::mip(m - 1))
            .unwrap();
        img = p
            .color_attachment_range(img, SubresourceRange::mip(m), None)
            .unwrap();
    }
    {
        let mut p = g.add_pass("use");
        p.read(img, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    // down2 reads mip 1 (written by down1) and writes mip 2 (fresh): two barriers.
    let v = images_for(&cg, "down2", "mips");
    assert_eq!(v.len(), 2, "{v:#?}");
    let r = cg
        .scheduled_by_name("down2")
        .unwrap()
        .rendering
        .as_ref()
        .unwrap();
    assert_eq!(
        r.extent,
        vk::Extent2D {
            width: 16,
            height: 16
        }
    );
    // `use` reads mips 0..3 (already SHADER_READ_ONLY, already visible to fragment) and
    // mip 3 (still COLOR_ATTACHMENT): only mip 3 needs a barrier.
    let b = one_image_barrier(&cg, "use", "mips");
    assert_eq!(b.range, SubresourceRange::single(3, 0));
}

#[test]
fn aliasing_chain_needs_two_slots() {
    const N: usize = 10;
    let mut g = Graph::new();
    let desc = ImageDesc::new(HDR, 128, 128);
    let ts: Vec<_> = (0..N)
        .map(|i| g.create_image(&format!("t{i}"), desc))
        .collect();
    let out = readback(&mut g);
    let mut prev = g.add_pass("p0").color_attachment(ts[0], None).unwrap();
    for (i, &t) in ts.iter().enumerate().skip(1) {
        let mut p = g.add_pass(&format!("p{i}"));
        p.read(prev, FRAG).unwrap();
        prev = p.color_attachment(t, None).unwrap();
    }
    {
        let mut p = g.add_pass("out");
        p.read(prev, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let size = mem()
        .image_requirements(&desc, vk::ImageUsageFlags::empty())
        .size;
    assert_eq!(cg.memory.unaliased_bytes, N as u64 * size);
    assert_eq!(cg.memory.aliased_bytes, 2 * size, "{:#?}", cg.memory);
    assert_eq!(cg.memory.heaps.len(), 1);
    // Neighbours never share memory; t2 reuses t0's.
    let alloc = |i: usize| cg.memory.allocations[ts[i].id.0 as usize].unwrap();
    for i in 1..N {
        assert_ne!(alloc(i).offset, alloc(i - 1).offset);
    }
    assert!(alloc(2).aliased && !alloc(1).aliased);
    // t2's first barrier starts from UNDEFINED and waits for t0's last users.
    let b = one_image_barrier(&cg, "p2", "t2");
    assert_eq!(b.old_layout, vk::ImageLayout::UNDEFINED);
    assert!(b.src_stage.contains(
        vk::PipelineStageFlags2::FRAGMENT_SHADER | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
    ));
    assert_eq!(b.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    let att = cg
        .scheduled_by_name("p2")
        .unwrap()
        .rendering
        .as_ref()
        .unwrap()
        .color_attachments[0];
    assert_eq!(att.load_op, vk::AttachmentLoadOp::DONT_CARE);
}

#[test]
fn aliasing_respects_alignment_and_memory_types() {
    struct Model;
    impl MemoryModel for Model {
        fn image_requirements(&self, d: &ImageDesc, _: vk::ImageUsageFlags) -> MemoryRequirements {
            // Odd sizes, big alignment; HDR images only in memory type 2.
            let bits = if d.format == HDR { 0b100 } else { 0b011 };
            MemoryRequirements {
                size: 1000,
                alignment: 4096,
                memory_type_bits: bits,
            }
        }
        fn buffer_requirements(
            &self,
            _: &BufferDesc,
            _: vk::BufferUsageFlags,
        ) -> MemoryRequirements {
            MemoryRequirements {
                size: 100,
                alignment: 16,
                memory_type_bits: 0b111,
            }
        }
    }
    let mut g = Graph::new();
    let a = g.create_image("a", ImageDesc::new(RGBA, 8, 8));
    let b = g.create_image("b", ImageDesc::new(RGBA, 8, 8));
    let h = g.create_image("h", ImageDesc::new(HDR, 8, 8));
    let out = readback(&mut g);
    let a = g.add_pass("A").color_attachment(a, None).unwrap();
    let (b, h) = {
        let mut p = g.add_pass("B");
        p.read(a, FRAG).unwrap();
        (
            p.color_attachment(b, None).unwrap(),
            p.color_attachment(h, None).unwrap(),
        )
    };
    {
        let mut p = g.add_pass("C");
        p.read(b, FRAG).unwrap();
        p.read(h, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = g
        .compile(&DeviceCaps::typical(), &Model, CompileOptions::default())
        .unwrap();
    let al = |r: ImageHandle| cg.memory.allocations[r.id.0 as usize].unwrap();
    assert_eq!(al(a).offset % 4096, 0);
    assert_eq!(al(b).offset % 4096, 0);
    assert_ne!(al(a).offset, al(b).offset);
    assert_ne!(
        al(h).heap,
        al(a).heap,
        "incompatible memory types need separate heaps"
    );
    assert_eq!(cg.memory.heaps[al(a).heap].memory_type_bits, 0b011);
    assert_eq!(cg.memory.heaps[al(h).heap].memory_type_bits, 0b100);
    assert_eq!(cg.memory.heaps[al(a).heap].size, 4096 + 1000);
}

#[test]
fn imported_final_state_adds_trailing_barrier() {
    let (g, _) = write_then_sample();
    let cg = build(&g);
    let out = cg.resource_id("readback").unwrap();
    assert_eq!(cg.final_barriers.images.len(), 1);
    let b = cg.final_barriers.images[0];
    assert_eq!(b.resource, out);
    assert_eq!(b.old_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    assert_eq!(b.new_layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
    assert_eq!(
        b.src_stage,
        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
    );
    assert_eq!(b.src_access, vk::AccessFlags2::COLOR_ATTACHMENT_WRITE);
    assert_eq!(b.dst_access, vk::AccessFlags2::TRANSFER_READ);
    // Imported resources get no memory.
    assert_eq!(cg.memory.allocations[out.0 as usize], None);
}

#[test]
fn imported_initial_state_is_respected() {
    let mut g = Graph::new();
    let tex = g.import_image(
        "texture",
        ImportedImage::new(
            ExternalId(9),
            ImageDesc::new(RGBA, 64, 64),
            ResourceState::FRAGMENT_SAMPLED,
        ),
    );
    let out = readback(&mut g);
    {
        let mut p = g.add_pass("use");
        p.read(tex, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    assert!(
        images_for(&cg, "use", "texture").is_empty(),
        "already in the right state"
    );
}

#[test]
fn full_barriers_mode() {
    let (g, _) = write_then_sample();
    let cg = g
        .compile(
            &DeviceCaps::typical(),
            &mem(),
            CompileOptions {
                full_barriers: true,
                ..Default::default()
            },
        )
        .unwrap();
    assert!(cg.schedule[0].barriers.memory.is_empty());
    for sp in &cg.schedule[1..] {
        assert_eq!(sp.barriers.memory, [MemoryBarrier::FULL]);
    }
    assert_eq!(cg.final_barriers.memory, [MemoryBarrier::FULL]);
    let b = one_image_barrier(&cg, "sample", "t");
    assert_eq!(b.new_layout, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::ALL_COMMANDS);
    assert_eq!(
        b.dst_access,
        vk::AccessFlags2::MEMORY_READ | vk::AccessFlags2::MEMORY_WRITE
    );
    assert_eq!(
        cg.final_barriers.images[0].new_layout,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL
    );
}

#[test]
fn drop_barriers_before_empties_exactly_that_batch() {
    let compile = |drop: Option<&'static str>| {
        let (g, _) = write_then_sample();
        g.compile(
            &DeviceCaps::typical(),
            &mem(),
            CompileOptions {
                drop_barriers_before: drop,
                ..Default::default()
            },
        )
    };
    let normal = compile(None).unwrap();
    let dropped = compile(Some("sample")).unwrap();
    let at = |cg: &CompiledGraph, name: &str| {
        cg.schedule
            .iter()
            .find(|sp| cg.passes[sp.pass.0 as usize].name == name)
            .unwrap()
            .barriers
            .clone()
    };
    assert!(!at(&normal, "sample").images.is_empty());
    assert_eq!(at(&dropped, "sample"), BarrierBatch::default());
    // Every other batch is untouched.
    assert_eq!(at(&dropped, "write"), at(&normal, "write"));
    assert_eq!(dropped.final_barriers, normal.final_barriers);
    assert!(matches!(
        compile(Some("no such pass")),
        Err(GraphError::UnknownPass(name)) if name == "no such pass"
    ));
}

#[test]
fn msaa_resolve_rendering_info() {
    let mut g = Graph::new();
    let msaa = g.create_image(
        "msaa",
        ImageDesc::new(RGBA, 64, 64).samples(vk::SampleCountFlags::TYPE_4),
    );
    let depth = g.create_image(
        "depth",
        ImageDesc::new(DEPTH, 64, 64).samples(vk::SampleCountFlags::TYPE_4),
    );
    let out = readback(&mut g);
    {
        let mut p = g.add_pass("scene");
        let m = p
            .color_attachment(msaa, Some(ClearValue::Color([0.0; 4])))
            .unwrap();
        p.depth_attachment(
            depth,
            Some(ClearValue::DepthStencil {
                depth: 1.0,
                stencil: 0,
            }),
        )
        .unwrap();
        p.resolve(m, out).unwrap();
    }
    let cg = build(&g);
    let r = cg
        .scheduled_by_name("scene")
        .unwrap()
        .rendering
        .clone()
        .unwrap();
    let c = r.color_attachments[0];
    assert_eq!(c.load_op, vk::AttachmentLoadOp::CLEAR);
    assert_eq!(
        c.store_op,
        vk::AttachmentStoreOp::DONT_CARE,
        "only the resolve is kept"
    );
    let t = c.resolve.unwrap();
    assert_eq!(t.resource, cg.resource_id("readback").unwrap());
    assert_eq!(t.mode, vk::ResolveModeFlags::AVERAGE);
    assert_eq!(t.layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
    let d = r.depth_attachment.unwrap();
    assert_eq!(d.layout, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    assert_eq!(d.load_op, vk::AttachmentLoadOp::CLEAR);
    assert_eq!(d.store_op, vk::AttachmentStoreOp::DONT_CARE);
    let b = one_image_barrier(&cg, "scene", "depth");
    assert_eq!(b.aspect, vk::ImageAspectFlags::DEPTH);
    assert_eq!(
        b.dst_stage,
        vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS
    );
    let rb = one_image_barrier(&cg, "scene", "readback");
    assert_eq!(rb.new_layout, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
}

#[test]
fn depth_read_and_sampled_in_one_pass_use_read_only_layout() {
    let mut g = Graph::new();
    let depth = g.create_image("depth", ImageDesc::new(DEPTH, 64, 64));
    let out = readback(&mut g);
    let depth = g
        .add_pass("prepass")
        .depth_attachment(
            depth,
            Some(ClearValue::DepthStencil {
                depth: 0.0,
                stencil: 0,
            }),
        )
        .unwrap();
    {
        let mut p = g.add_pass("decals");
        p.depth_read(depth).unwrap();
        p.read(depth, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let b = one_image_barrier(&cg, "decals", "depth");
    assert_eq!(b.new_layout, vk::ImageLayout::READ_ONLY_OPTIMAL);
    let d = cg
        .scheduled_by_name("decals")
        .unwrap()
        .rendering
        .as_ref()
        .unwrap()
        .depth_attachment
        .unwrap();
    assert_eq!(d.layout, vk::ImageLayout::READ_ONLY_OPTIMAL);
    assert_eq!(d.load_op, vk::AttachmentLoadOp::LOAD);
    assert_eq!(d.store_op, vk::AttachmentStoreOp::NONE);
}

#[test]
fn buffer_barriers_and_usage() {
    let mut g = Graph::new();
    let verts = g.create_buffer("verts", 4096);
    let out = readback(&mut g);
    let verts = g
        .add_pass("generate")
        .write_buffer(verts, AccessType::StorageWrite(ShaderStage::Compute))
        .unwrap();
    {
        let mut p = g.add_pass("draw");
        p.read_buffer(verts, AccessType::VertexBuffer).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let cg = build(&g);
    let sp = cg.scheduled_by_name("draw").unwrap();
    assert_eq!(sp.barriers.buffers.len(), 1);
    let b = sp.barriers.buffers[0];
    assert_eq!(b.src_stage, vk::PipelineStageFlags2::COMPUTE_SHADER);
    assert_eq!(b.src_access, vk::AccessFlags2::SHADER_STORAGE_WRITE);
    assert_eq!(b.dst_stage, vk::PipelineStageFlags2::VERTEX_ATTRIBUTE_INPUT);
    assert_eq!(b.dst_access, vk::AccessFlags2::VERTEX_ATTRIBUTE_READ);
    assert!(
        cg.scheduled_by_name("generate")
            .unwrap()
            .barriers
            .buffers
            .is_empty(),
        "nothing to wait for"
    );
    let info = &cg.resources[cg.resource_id("verts").unwrap().0 as usize];
    assert_eq!(
        info.buffer_usage,
        vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::VERTEX_BUFFER
    );
    let a = cg.memory.allocations[info_id(&cg, "verts")].unwrap();
    assert_eq!(cg.memory.heaps[a.heap].kind, HeapKind::Buffers);
}

fn info_id(cg: &CompiledGraph, name: &str) -> usize {
    cg.resource_id(name).unwrap().0 as usize
}

#[test]
fn record_callbacks_are_kept_out_of_compile() {
    let calls = Cell::new(0);
    let mut g: RenderGraph<'_, Vec<&str>> = RenderGraph::new();
    let out = g.import_image(
        "out",
        ImportedImage::new(
            ExternalId(1),
            ImageDesc::new(RGBA, 8, 8),
            ResourceState::UNDEFINED,
        ),
    );
    let id = {
        let mut p = g.add_pass("draw");
        p.color_attachment(out, None).unwrap();
        p.record(|log: &mut Vec<&str>| {
            calls.set(calls.get() + 1);
            log.push("draw");
        });
        p.id()
    };
    let cg = build(&g);
    assert_eq!(calls.get(), 0, "compile must not run callbacks");
    let mut log = Vec::new();
    for sp in &cg.schedule {
        if let Some(f) = g.take_record(sp.pass) {
            f(&mut log);
        }
    }
    assert_eq!(log, ["draw"]);
    assert_eq!(calls.get(), 1);
    assert!(g.take_record(id).is_none());
}

// ---------------------------------------------------------------- errors

fn assert_names(e: &GraphError, pass: &str, res: &str) {
    let msg = e.to_string();
    assert!(
        msg.contains(pass) && msg.contains(res),
        "`{msg}` should name `{pass}` and `{res}`"
    );
}

#[test]
fn error_stale_version_read_and_write() {
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 8, 8));
    let v1 = g.add_pass("w1").color_attachment(t, None).unwrap();
    let _v2 = g.add_pass("w2").color_attachment(v1, None).unwrap();
    let e = g.add_pass("reader").read(v1, FRAG).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::StaleVersion {
                used: 1,
                current: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "reader", "t");
    let e = g.add_pass("writer").color_attachment(t, None).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::StaleVersion {
                used: 0,
                current: 2,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "writer", "t");
    // Compile reports the first declaration error even though the caller moved on.
    assert!(matches!(
        try_build(&g),
        Err(GraphError::StaleVersion { used: 1, .. })
    ));
}

#[test]
fn error_read_before_write() {
    let mut g = Graph::new();
    let t = g.create_image("never written", ImageDesc::new(RGBA, 8, 8));
    let e = g.add_pass("reader").read(t, FRAG).unwrap_err();
    assert!(matches!(e, GraphError::ReadBeforeWrite { .. }));
    assert_names(&e, "reader", "never written");

    // Per subresource: face 0 written, face 1 read.
    let mut g = Graph::new();
    let cube = g.create_image("cube", ImageDesc::cube(HDR, 8));
    let out = readback(&mut g);
    let cube = g
        .add_pass("face0")
        .color_attachment_range(cube, SubresourceRange::layer(0), None)
        .unwrap();
    {
        let mut p = g.add_pass("read face1");
        p.read_range(cube, FRAG, SubresourceRange::layer(1))
            .unwrap();
        p.color_attachment(out, None).unwrap();
    }
    let e = try_build(&g).unwrap_err();
    assert!(
        matches!(&e, GraphError::ReadBeforeWrite { detail, .. } if detail == "mip 0 layer 1"),
        "{e}"
    );
    assert_names(&e, "read face1", "cube");
}

#[test]
fn error_extent_mismatch() {
    let mut g = Graph::new();
    let a = g.create_image("big", ImageDesc::new(RGBA, 64, 64));
    let b = g.create_image("small", ImageDesc::new(RGBA, 32, 32));
    {
        let mut p = g.add_pass("mrt");
        p.side_effect();
        p.color_attachment(a, None).unwrap();
        p.color_attachment(b, None).unwrap();
    }
    let e = try_build(&g).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::ExtentMismatch {
                expected: (64, 64, 1),
                found: (32, 32, 1),
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "mrt", "small");
}

#[test]
fn error_unsupported_format() {
    // A depth format as colour attachment.
    let mut g = Graph::new();
    let d = g.create_image("depth", ImageDesc::new(DEPTH, 8, 8));
    {
        let mut p = g.add_pass("wrong");
        p.side_effect();
        p.color_attachment(d, None).unwrap();
    }
    let e = try_build(&g).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::UnsupportedFormat {
                format: DEPTH,
                access: AccessType::ColorAttachmentWrite,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "wrong", "depth");

    // Sampled without SAMPLED_IMAGE.
    let caps = DeviceCaps::typical().with_format(RGBA, vk::FormatFeatureFlags2::COLOR_ATTACHMENT);
    let mut g = Graph::new();
    let t = g.create_image("t", ImageDesc::new(RGBA, 8, 8));
    let t = g.add_pass("draw").color_attachment(t, None).unwrap();
    {
        let mut p = g.add_pass("sample");
        p.side_effect();
        p.read(t, FRAG).unwrap();
    }
    let e = g
        .compile(&caps, &mem(), CompileOptions::default())
        .unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::UnsupportedFormat {
                access: AccessType::Sampled(_),
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "sample", "t");

    // Storage on an sRGB format (typical caps lack STORAGE_IMAGE for it).
    let mut g = Graph::new();
    let t = g.create_image("srgb", ImageDesc::new(vk::Format::R8G8B8A8_SRGB, 8, 8));
    g.add_pass("store")
        .side_effect()
        .write(t, AccessType::StorageWrite(ShaderStage::Compute))
        .unwrap();
    assert!(matches!(
        try_build(&g),
        Err(GraphError::UnsupportedFormat { .. })
    ));
}

#[test]
fn error_unsupported_sample_count() {
    let mut g = Graph::new();
    let t = g.create_image(
        "msaa16",
        ImageDesc::new(RGBA, 8, 8).samples(vk::SampleCountFlags::TYPE_16),
    );
    g.add_pass("draw")
        .side_effect()
        .color_attachment(t, None)
        .unwrap();
    let e = try_build(&g).unwrap_err();
    assert!(
        matches!(
            e,
            GraphError::UnsupportedSampleCount {
                samples: vk::SampleCountFlags::TYPE_16,
                ..
            }
        ),
        "{e}"
    );
    assert_names(&e, "draw", "msaa16");
}

#[test]
fn error_invalid_declarations() {
    let mut g = Graph::new();
    let buf = g.create_buffer("buf", 64);
    let img = g.create_image("img", ImageDesc::new(RGBA, 8, 8));
    let e = g
        .add_pass("p")
        .write_buffer(buf, AccessType::ColorAttachmentWrite)
        .unwrap_err();
    assert!(matches!(e, GraphError::InvalidAccess { .. }));
    assert_names(&e, "p", "buf");
    let e = g.add_pass("q").write(img, FRAG).unwrap_err();
    assert!(
        matches!(e, GraphError::InvalidAccess { .. }),
        "a read is not a write: {e}"
    );
    let e = g
        .add_pass("r")
        .write_range(img, AccessType::TransferDst, SubresourceRange::layer(3))
        .unwrap_err();
    assert!(matches!(e, GraphError::InvalidRange { .. }));
    assert_names(&e, "r", "img");
    let e = g
        .add_pass("s")
        .color_attachment(
            img,
            Some(ClearValue::DepthStencil {
                depth: 1.0,
                stencil: 0,
            }),
        )
        .unwrap_err();
    assert!(matches!(e, GraphError::InvalidAccess { .. }));

    // A handle from another graph.
    let mut other = Graph::new();
    for i in 0..5 {
        other.create_image(&format!("o{i}"), ImageDesc::new(RGBA, 8, 8));
    }
    let foreign = other.create_image("foreign", ImageDesc::new(RGBA, 8, 8));
    let e = g.add_pass("t").color_attachment(foreign, None).unwrap_err();
    assert!(matches!(e, GraphError::UnknownResource { id: 5, .. }));

    // Two depth attachments.
    let mut g = Graph::new();
    let d1 = g.create_image("d1", ImageDesc::new(DEPTH, 8, 8));
    let d2 = g.create_image("d2", ImageDesc::new(DEPTH, 8, 8));
    let mut p = g.add_pass("two depths");
    p.depth_attachment(d1, None).unwrap();
    let e = p.depth_attachment(d2, None).unwrap_err();
    assert!(matches!(e, GraphError::InvalidAccess { .. }));
    assert_names(&e, "two depths", "d2");
}

#[test]
fn error_invalid_resolve_and_description() {
    let mut g = Graph::new();
    let single = g.create_image("single", ImageDesc::new(RGBA, 8, 8));
    let dst = g.create_image("dst", ImageDesc::new(RGBA, 8, 8));
    let mut p = g.add_pass("resolve");
    let s = p.color_attachment(single, None).unwrap();
    let e = p.resolve(s, dst).unwrap_err();
    assert!(matches!(e, GraphError::InvalidResolve { .. }));
    assert_names(&e, "resolve", "dst");

    let mut g = Graph::new();
    let z = g.create_image("zero", ImageDesc::new(RGBA, 0, 8));
    g.add_pass("uses zero")
        .side_effect()
        .color_attachment(z, None)
        .unwrap();
    let e = try_build(&g).unwrap_err();
    assert!(matches!(e, GraphError::InvalidDescription { .. }));
    assert_names(&e, "uses zero", "zero");
}

#[test]
fn hand_built_declarations_with_bad_indices_are_errors_not_panics() {
    let (g, _) = write_then_sample();
    let caps = DeviceCaps::typical();
    let opts = CompileOptions::default();
    let mut bad = g.decl().clone();
    bad.passes[0].accesses[0].resource = ResourceId(99);
    assert!(matches!(
        compile(&bad, &caps, &mem(), opts),
        Err(GraphError::UnknownResource { id: 99, .. })
    ));
    let mut bad = g.decl().clone();
    bad.passes[1].accesses[0].version = 7;
    assert!(matches!(
        compile(&bad, &caps, &mem(), opts),
        Err(GraphError::StaleVersion { used: 7, .. })
    ));
    let mut bad = g.decl().clone();
    bad.passes[1].accesses[0].range = SubresourceRange::single(3, 0);
    assert!(matches!(
        compile(&bad, &caps, &mem(), opts),
        Err(GraphError::InvalidRange { .. })
    ));
    let mut bad = g.decl().clone();
    bad.resources[0].writers[0] = PassId(42);
    assert!(matches!(
        compile(&bad, &caps, &mem(), opts),
        Err(GraphError::InvalidDescription { .. })
    ));
}

// ---------------------------------------------------------------- inspection

fn demo_graph() -> Graph {
    let mut g = Graph::new();
    let depth = g.create_image("depth \"main\"", ImageDesc::new(DEPTH, 64, 64));
    let hdr = g.create_image("hdr", ImageDesc::new(HDR, 64, 64));
    let unused = g.create_image("unused", ImageDesc::new(HDR, 64, 64));
    let out = readback(&mut g);
    let (hdr, _depth) = {
        let mut p = g.add_pass("gbuffer");
        let d = p
            .depth_attachment(
                depth,
                Some(ClearValue::DepthStencil {
                    depth: 1.0,
                    stencil: 0,
                }),
            )
            .unwrap();
        (
            p.color_attachment(hdr, Some(ClearValue::Color([0.0; 4])))
                .unwrap(),
            d,
        )
    };
    g.add_pass("debug view")
        .color_attachment(unused, None)
        .unwrap();
    {
        let mut p = g.add_pass("tonemap");
        p.read(hdr, FRAG).unwrap();
        p.color_attachment(out, None).unwrap();
    }
    g
}

#[test]
fn dot_output_is_accepted_by_graphviz() {
    let cg = build(&demo_graph());
    let dot = cg.to_dot();
    assert!(dot.starts_with("digraph"));
    assert!(dot.contains("(culled)") && dot.contains("color=grey"));
    assert!(dot.contains("hdr v1") && dot.contains("peripheries=2"));
    assert!(dot.contains("COLOR_ATTACHMENT → SHADER_READ_ONLY"), "{dot}");
    let child = std::process::Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn();
    // Mandatory, not skipped: `scripts/setup.sh` installs it.
    let mut child = child.unwrap_or_else(|e| {
        panic!(
            "`dot` not runnable ({e}): install the Debian package graphviz (scripts/setup.sh does)"
        )
    });
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(dot.as_bytes()).unwrap();
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "dot rejected the graph: {stderr}\n{dot}"
    );
    // Font/config warnings depend on the machine; syntax problems do not.
    assert!(!stderr.contains("syntax error"), "dot: {stderr}\n{dot}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
}

#[test]
fn barrier_dump_lists_every_pass() {
    let cg = build(&demo_graph());
    let dump = cg.barrier_dump();
    assert!(dump.contains("pass #0 `gbuffer`"), "{dump}");
    assert!(dump.contains("pass #1 `tonemap`"), "{dump}");
    assert!(dump.contains("culled `debug view`"), "{dump}");
    assert!(
        dump.contains("UNDEFINED -> COLOR_ATTACHMENT_OPTIMAL"),
        "{dump}"
    );
    assert!(
        dump.contains("end of graph:") && dump.contains("TRANSFER_SRC_OPTIMAL"),
        "{dump}"
    );
    assert!(dump.contains("load CLEAR"), "{dump}");
}

#[test]
fn vk_conversions() {
    let cg = build(&demo_graph());
    let b = cg.schedule[1].barriers.images[0];
    let v = b.to_vk(vk::Image::null());
    assert_eq!(v.old_layout, b.old_layout);
    assert_eq!(v.subresource_range.layer_count, 1);
    let ci = ImageDesc::cube(HDR, 16).to_create_info(vk::ImageUsageFlags::SAMPLED);
    assert_eq!(ci.array_layers, 6);
    assert!(ci.flags.contains(vk::ImageCreateFlags::CUBE_COMPATIBLE));
}

// ---------------------------------------------------------------- properties

mod props {
    use proptest::prelude::*;

    use super::*;

    /// A random op: (pass kind, resource indices).
    fn ops() -> impl Strategy<Value = Vec<(u8, usize, usize, bool)>> {
        prop::collection::vec((0u8..4, 0usize..6, 0usize..6, any::<bool>()), 1..40)
    }

    proptest! {
        // A fixed seed: a failure on one run reproduces on every run (proptest also records
        // the failing case under proptest-regressions/, which is committed).
        #![proptest_config(ProptestConfig {
            cases: 128,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x67726170),
            ..ProptestConfig::default()
        })]

        /// Random graphs compile (or fail with a typed error, never a panic); the schedule
        /// respects every producer → consumer dependency; transients alive at the same
        /// time never overlap in memory.
        #[test]
        fn random_graphs_are_consistent(ops in ops()) {
            let mut g = Graph::new();
            let mut hs: Vec<ImageHandle> = (0..6)
                .map(|i| g.create_image(&format!("r{i}"), ImageDesc::new(RGBA, 16 << (i % 2), 16)))
                .collect();
            let mut out = readback(&mut g);
            let mut written = [false; 6];
            for (i, &(kind, a, b, side)) in ops.iter().enumerate() {
                let mut p = g.add_pass(&format!("p{i}"));
                if side { p.side_effect(); }
                // Only read what was written, so every declaration is valid.
                let kind = if written[a] { kind } else { 0 };
                let r = match kind {
                    0 => p.color_attachment(hs[a], None).map(|h| hs[a] = h),
                    1 => p.read(hs[a], FRAG).and_then(|_| p.write(hs[b], AccessType::StorageWrite(ShaderStage::Compute))).map(|h| hs[b] = h),
                    2 => p.read(hs[a], FRAG).and_then(|_| p.color_attachment(out, None)).map(|h| out = h),
                    _ => p.read(hs[a], AccessType::TransferSrc).and_then(|_| p.write(hs[b], AccessType::TransferDst)).map(|h| hs[b] = h),
                };
                prop_assert!(r.is_ok(), "{r:?}");
                written[a] |= kind == 0;
                written[b] |= kind == 1 || kind == 3;
            }
            let cg = g.compile(&DeviceCaps::typical(), &mem(), CompileOptions::default());
            prop_assert!(cg.is_ok(), "{cg:?}");
            let cg = cg.unwrap();
            for sp in &cg.schedule {
                let pos = cg.passes[sp.pass.0 as usize].position.unwrap();
                for a in &cg.passes[sp.pass.0 as usize].accesses {
                    if a.version == 0 { continue; }
                    let writer = g.decl().resources[a.resource.0 as usize].writers[a.version as usize - 1];
                    if writer != sp.pass {
                        let wpos = cg.passes[writer.0 as usize].position;
                        prop_assert!(wpos.is_some_and(|w| w < pos));
                    }
                }
            }
            let allocs: Vec<_> = cg.memory.allocations.iter().enumerate()
                .filter_map(|(i, a)| a.map(|a| (i, a))).collect();
            for (i, a) in &allocs {
                for (j, b) in &allocs {
                    if i >= j || a.heap != b.heap { continue; }
                    let (fa, la) = cg.resources[*i].lifetime.unwrap();
                    let (fb, lb) = cg.resources[*j].lifetime.unwrap();
                    let time = fa <= lb && fb <= la;
                    let space = a.offset < b.offset + b.requirements.size && b.offset < a.offset + a.requirements.size;
                    prop_assert!(!(time && space), "r{i} and r{j} overlap in time and memory");
                }
                prop_assert!(a.offset + a.requirements.size <= cg.memory.heaps[a.heap].size);
            }
            prop_assert!(cg.memory.aliased_bytes <= cg.memory.unaliased_bytes);
        }
    }
}

#[test]
fn depth_resolve_checks_its_source_and_the_devices_modes() {
    let build = |mode: vk::ResolveModeFlags| {
        let mut g = Graph::new();
        let msaa = g.create_image(
            "msaa depth",
            ImageDesc::new(DEPTH, 64, 64).samples(vk::SampleCountFlags::TYPE_4),
        );
        let dst = g.import_image(
            "resolved",
            ImportedImage::new(
                ExternalId(1),
                ImageDesc::new(DEPTH, 64, 64),
                ResourceState::UNDEFINED,
            ),
        );
        let mut p = g.add_pass("depth");
        let m = p.depth_attachment(msaa, None).unwrap();
        p.resolve_depth(m, dst, mode).unwrap();
        g.compile(&DeviceCaps::typical(), &mem(), CompileOptions::default())
    };
    let cg = build(vk::ResolveModeFlags::MIN).unwrap();
    let r = cg.schedule[0].rendering.as_ref().unwrap();
    let t = r.depth_attachment.as_ref().unwrap().resolve.unwrap();
    assert_eq!(t.mode, vk::ResolveModeFlags::MIN);
    assert_eq!(t.layout, vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    // `typical` caps resolve depth with SAMPLE_ZERO, MIN and MAX only.
    match build(vk::ResolveModeFlags::AVERAGE) {
        Err(GraphError::UnsupportedResolveMode { pass, resource, .. }) => {
            assert_eq!((pass.as_str(), resource.as_str()), ("depth", "resolved"));
        }
        other => panic!("expected UnsupportedResolveMode, got {other:?}"),
    }
    // A colour attachment is not a depth resolve source.
    let mut g = Graph::new();
    let c = g.create_image(
        "colour",
        ImageDesc::new(RGBA, 64, 64).samples(vk::SampleCountFlags::TYPE_4),
    );
    let dst = g.create_image("dst", ImageDesc::new(DEPTH, 64, 64));
    let mut p = g.add_pass("wrong source");
    let c = p.color_attachment(c, None).unwrap();
    let err = p
        .resolve_depth(c, dst, vk::ResolveModeFlags::SAMPLE_ZERO)
        .unwrap_err();
    assert!(matches!(err, GraphError::InvalidResolve { .. }), "{err}");
}
