//! Reference-only timing of the benchmark configurations (no Vulkan), for profiling:
//! `cargo run --release -p integration --example refbench -- [count] [width] [height] [runs] [filter]`.

#![forbid(unsafe_code)]

use integration::{bench, refdraw::RefDrawer};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let count = a.get(1).and_then(|s| s.parse().ok()).unwrap_or(20000);
    let w = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(1280);
    let h = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(720);
    let runs: usize = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(15);
    let filter = a.get(5).cloned().unwrap_or_default();
    let tris = bench::triangles(w, h, count);
    for c in bench::configs(w, h) {
        let name = format!("{}x {:?}", c.msaa.count(), c.color);
        if !name.contains(filter.as_str()) {
            continue;
        }
        let mut rf = RefDrawer::new(c).unwrap();
        rf.set_triangles(&tris);
        rf.render().unwrap();
        let mut t: Vec<f64> = (0..runs)
            .map(|_| rf.render().unwrap().as_secs_f64() * 1e3)
            .collect();
        t.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "{name:<14} median {:8.3} ms  min {:8.3} ms",
            t[t.len() / 2],
            t[0]
        );
    }
}
