//! Render graph declaration + compile cost on synthetic graphs of 10, 100 and 1000 passes.
//!
//! Run: `cargo bench -p engine --bench graph -- --warm-up-time 1 --measurement-time 3`.
//! Goal: under 5 µs per pass at 1000 passes, growing no faster than n log n.

use std::hint::black_box;

use ash::vk;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use engine::graph::{
    AccessType, ClearValue, CompileOptions, CompiledGraph, DeviceCaps, ExternalId, ImageDesc,
    ImageHandle, ImportedImage, RenderGraph, ResourceState, ShaderStage, SimpleMemoryModel,
    SubresourceRange,
};

/// A frame-like graph: a chain of raster passes, each sampling the two previous outputs,
/// with every fourth pass a compute pass (storage write), every eighth also rendering into
/// a cube face, a few dead branches to cull, and a final pass writing an imported target.
fn declare(n: usize) -> RenderGraph<'static, ()> {
    let mut g = RenderGraph::new();
    let frag = AccessType::Sampled(ShaderStage::Fragment);
    let desc = |i: usize| {
        ImageDesc::new(
            vk::Format::R16G16B16A16_SFLOAT,
            256 << (i % 3),
            256 << (i % 3),
        )
    };
    let mut cube = g.create_image(
        "cube",
        ImageDesc::cube(vk::Format::R16G16B16A16_SFLOAT, 128),
    );
    let out = g.import_image(
        "out",
        ImportedImage::new(
            ExternalId(0),
            ImageDesc::new(vk::Format::R8G8B8A8_UNORM, 256, 256),
            ResourceState::UNDEFINED,
        )
        .with_final(ResourceState::TRANSFER_SRC),
    );
    let mut outputs: Vec<ImageHandle> = Vec::with_capacity(n);
    let mut cube_written = false;
    for i in 0..n.saturating_sub(1) {
        let t = g.create_image(&format!("t{i}"), desc(i));
        let mut p = g.add_pass(&format!("pass{i}"));
        for back in [1, 2] {
            if let Some(&h) = i.checked_sub(back).and_then(|j| outputs.get(j)) {
                let access = if i % 4 == 0 {
                    AccessType::Sampled(ShaderStage::Compute)
                } else {
                    frag
                };
                p.read(h, access).expect("valid read");
            }
        }
        if i % 8 == 7 && cube_written {
            p.read_range(
                cube,
                frag,
                SubresourceRange::layer(((i / 8 + 5) % 6) as u32),
            )
            .expect("cube read");
        }
        let h = if i % 4 == 0 {
            p.write(t, AccessType::StorageWrite(ShaderStage::Compute))
                .expect("storage write")
        } else {
            p.color_attachment(t, Some(ClearValue::Color([0.0; 4])))
                .expect("attachment")
        };
        if i % 8 == 3 {
            // A dead branch every eighth pass: written, never read, culled.
            let dead = g.create_image(&format!("dead{i}"), desc(0));
            g.add_pass(&format!("dead{i}"))
                .color_attachment(dead, None)
                .expect("dead");
        }
        if i % 8 == 5 {
            cube = g
                .add_pass(&format!("face{i}"))
                .color_attachment_range(cube, SubresourceRange::layer(((i / 8) % 6) as u32), None)
                .expect("face");
            cube_written = i / 8 >= 5;
        }
        outputs.push(h);
    }
    let mut p = g.add_pass("final");
    if let Some(&h) = outputs.last() {
        p.read(h, frag).expect("final read");
    }
    p.color_attachment(out, None).expect("final write");
    g
}

fn compile(
    g: &RenderGraph<'static, ()>,
    caps: &DeviceCaps,
    mem: &SimpleMemoryModel,
) -> CompiledGraph {
    g.compile(caps, mem, CompileOptions::default())
        .expect("synthetic graph compiles")
}

fn bench(c: &mut Criterion) {
    let caps = DeviceCaps::typical();
    let mem = SimpleMemoryModel::default();
    let mut group = c.benchmark_group("graph");
    for n in [10usize, 100, 1000] {
        // Sanity (and a visible summary) before timing.
        let cg = compile(&declare(n), &caps, &mem);
        eprintln!(
            "n={n}: {} declared, {} scheduled, {} culled, memory {} KiB aliased vs {} KiB",
            cg.passes.len(),
            cg.schedule.len(),
            cg.culled.len(),
            cg.memory.aliased_bytes / 1024,
            cg.memory.unaliased_bytes / 1024
        );
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(BenchmarkId::new("declare+compile", n), &n, |b, &n| {
            b.iter(|| compile(&black_box(declare(n)), &caps, &mem))
        });
        let g = declare(n);
        group.bench_with_input(BenchmarkId::new("compile", n), &n, |b, _| {
            b.iter(|| compile(black_box(&g), &caps, &mem))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
