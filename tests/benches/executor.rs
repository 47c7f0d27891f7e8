//! The renderer's per-frame CPU cost, excluding the passes' own recording (their
//! callbacks record nothing): declaring the graph, planning (compile, or the cache
//! look-up), binding the cached transients, recording barriers and submitting, for chains
//! of 10, 100 and 1000 passes, with and without the compiled-graph cache.
//!
//! Each pass copies nothing: it declares a transfer write of its own small transient
//! buffer and a transfer read of the previous one, so every pass gets a barrier and the
//! GPU (lavapipe here) has next to nothing to execute.
//!
//! Timed: the whole `Renderer::render` call minus its `vkQueueSubmit2`, because lavapipe
//! executes the command buffer inside the submit call; what remains is the executor's own
//! CPU work (plus the declaration, which a frame loop does every frame too).
//!
//! `cargo bench -p integration --bench executor`

#![forbid(unsafe_code)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use engine::executor::Graph;
use engine::graph::AccessType;
use engine::renderer::{FrameSync, Renderer, RendererDesc};
use engine::{Context, ContextDesc};
use std::time::{Duration, Instant};

fn chain(n: usize) -> Graph<'static> {
    let mut g = Graph::new();
    let mut prev = None;
    for i in 0..n {
        let b = g.create_buffer(&format!("b{i}"), 256);
        let mut p = g.add_pass(&format!("pass {i}"));
        if let Some(prev) = prev {
            p.read_buffer(prev, AccessType::TransferSrc).unwrap();
        }
        let b = p.write_buffer(b, AccessType::TransferDst).unwrap();
        if i + 1 == n {
            p.side_effect();
        }
        p.record(|_| Ok(()));
        prev = Some(b);
    }
    g
}

fn executor(c: &mut Criterion) {
    let ctx = match Context::new(&ContextDesc {
        app_name: "executor bench".into(),
        ..ContextDesc::default()
    }) {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("SKIPPED: no Vulkan device ({e})");
            return;
        }
    };
    let mut group = c.benchmark_group("executor frame");
    group
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(20);
    for n in [10usize, 100, 1000] {
        for cached in [true, false] {
            // No timestamps: reading them back is lavapipe's cost, not the executor's
            // (about 35 µs per query in vkGetQueryPoolResults).
            let desc = RendererDesc {
                cache_compiled: cached,
                gpu_timings: false,
                ..RendererDesc::default()
            };
            let mut r = Renderer::new(&ctx, desc).unwrap();
            let name = if cached {
                "cached"
            } else {
                "compile every frame"
            };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, &n| {
                // The executor's CPU time: the whole call minus vkQueueSubmit2, inside which
                // lavapipe executes the frame (the "GPU" time of a CPU driver).
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iters {
                        let t0 = Instant::now();
                        let s = r.render(&ctx, chain(n), &FrameSync::default()).unwrap();
                        let submit = Duration::from_secs_f64(s.submit_ms / 1e3);
                        total += t0.elapsed().saturating_sub(submit);
                    }
                    total
                });
            });
            r.wait_idle().unwrap();
        }
    }
    group.finish();
}

criterion_group!(benches, executor);
criterion_main!(benches);
