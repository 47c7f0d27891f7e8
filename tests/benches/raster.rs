//! The same triangles at the same resolution on lavapipe and on the reference, at 1x and
//! 4x, depth-only, flat colour and interpolated colour (depth test on in all).
//!
//! lavapipe time = record + submit + wait of the draw (no readback); reference time = the
//! `reference::draw` call. `cargo run --release -p integration --bin agreement -- --bench`
//! prints the reference/lavapipe ratios as a table.

#![forbid(unsafe_code)]

use criterion::{criterion_group, criterion_main, Criterion};
use engine::{Context, ContextDesc};
use integration::agree::pin_lavapipe_cpu;
use integration::bench::{configs, triangles};
use integration::lavapipe::Drawer;
use integration::refdraw::RefDrawer;
use std::time::Duration;

const SIZE: u32 = 256;
const TRIANGLES: usize = 2000;

fn raster(c: &mut Criterion) {
    let setting = pin_lavapipe_cpu();
    eprintln!("lavapipe CPU setting: {setting}");
    let ctx = match Context::new(&ContextDesc {
        app_name: "raster bench".into(),
        ..ContextDesc::default()
    }) {
        Ok(ctx) => ctx,
        Err(e) => {
            eprintln!("SKIPPED: no Vulkan device ({e})");
            return;
        }
    };
    let tris = triangles(SIZE, SIZE, TRIANGLES);
    for config in configs(SIZE, SIZE) {
        let name = format!(
            "{}x {:?} {TRIANGLES} tris {SIZE}x{SIZE}",
            config.msaa.count(),
            config.color
        );
        let mut group = c.benchmark_group(name);
        group
            .sample_size(20)
            .measurement_time(Duration::from_secs(3))
            .warm_up_time(Duration::from_millis(500));
        let mut vk = Drawer::new(&ctx, config).expect("lavapipe drawer");
        vk.set_triangles(&tris).expect("upload");
        group.bench_function("lavapipe", |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| vk.render().expect("lavapipe draw"))
                    .sum()
            })
        });
        let mut rf = RefDrawer::new(config).expect("reference target");
        rf.set_triangles(&tris);
        group.bench_function("reference", |b| {
            b.iter_custom(|iters| {
                (0..iters)
                    .map(|_| rf.render().expect("reference draw"))
                    .sum()
            })
        });
        group.finish();
    }
}

criterion_group!(benches, raster);
criterion_main!(benches);
