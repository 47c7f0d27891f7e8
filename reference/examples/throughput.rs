//! Quick throughput check: 10k random triangles at 1280x720, 1x and 4x, for the
//! depth-only, flat-colour and interpolated-colour fast paths.
//!
//! Run with `cargo run --release -p reference --example throughput [max_size_px]`.

use reference::*;
use std::time::Instant;

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// Process CPU time (user + system) in ms from /proc, to see through a shared machine's
/// load; `None` where /proc is unavailable.
fn cpu_ms() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks * 10.0) // USER_HZ is 100 on Linux
}

fn main() {
    let size: f32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(64.0);
    let (w, h) = (1280u32, 720u32);
    let mut rng = Lcg(12345);
    let mut verts = Vec::new();
    for _ in 0..10_000 {
        let cx = rng.next() * w as f32;
        let cy = rng.next() * h as f32;
        let z = rng.next();
        let col = [rng.next(), rng.next(), rng.next(), 1.0];
        for _ in 0..3 {
            let x = cx + (rng.next() - 0.5) * size;
            let y = cy + (rng.next() - 0.5) * size;
            verts.push(ClipVertex::new(
                [x / w as f32 * 2.0 - 1.0, y / h as f32 * 2.0 - 1.0, z, 1.0],
                col,
            ));
        }
    }
    println!(
        "10k triangles, vertices within {size} px boxes, {} threads",
        rayon::current_num_threads()
    );
    for samples in [Samples::X1, Samples::X4] {
        let mut p = Pipeline::new(Viewport::full(w, h));
        p.samples = samples;
        p.depth = Some(DepthState {
            compare: CompareOp::Less,
            write: true,
        });
        let mut t = Target::new(w, h, samples).unwrap();
        let runs = 20;
        let filter = std::env::args().nth(2).unwrap_or_default();
        let mut time = |name: &str, f: &mut dyn FnMut(&mut Target)| {
            if !format!("{samples:?} {name}").contains(filter.as_str()) {
                return;
            }
            f(&mut t); // warm-up
            let start = Instant::now();
            let cpu0 = cpu_ms();
            for _ in 0..runs {
                t.clear_depth(1.0);
                f(&mut t);
            }
            let ms = start.elapsed().as_secs_f64() * 1000.0 / runs as f64;
            let cpu = match (cpu0, cpu_ms()) {
                (Some(a), Some(b)) => format!("{:8.1} ms CPU", (b - a) / runs as f64),
                _ => String::new(),
            };
            println!("{:?} {name:>13}: {ms:8.2} ms wall {cpu}", samples);
        };
        time("depth-only", &mut |t| {
            draw(t, &p, &verts, None, &DepthOnly).unwrap();
        });
        time("flat colour", &mut |t| {
            draw(t, &p, &verts, None, &FlatColor([0.2, 0.4, 0.6, 1.0])).unwrap();
        });
        time("interp colour", &mut |t| {
            draw(t, &p, &verts, None, &InterpolatedColor).unwrap();
        });
    }
}
