//! Many frames: `--frames N` (render N frames, write the last) and `--bench N` (after a
//! warm-up, render N frames and print frame-time statistics), shared by every sample that
//! draws.
//!
//! `--bench` prints, after the run (times in milliseconds):
//!
//! ```text
//! bench: N frames after W warm-up, F frames in flight
//! cpu frame ms: mean M median D p95 P
//! cpu wait ms: mean M (waiting for the GPU to free a frame slot)
//! cpu split ms: plan P record R submit S
//! gpu frame ms: mean M median D (sum of the passes' timestamps)
//! gpu pass ms: NAME M/D, NAME M/D, ...   (mean/median per pass)
//! ```
//!
//! (the two gpu lines read `n/a (no timestamps)` with `--no-timestamps`), then
//!
//! ```text
//! fps: R
//! ```
//!
//! With more than 3 frames (either option) it also prints one line about memory:
//!
//! ```text
//! memory: objects created after frame 3: K, bytes allocated after frame 3: B, resident KiB after frame 100: R1, after frame N: R2
//! ```
//!
//! (`n/a` for the figure after frame 100 when fewer frames ran), and one about Vulkan
//! objects, by kind ([`engine::ObjectKind`]; `none` for an empty list):
//!
//! ```text
//! objects: created by kind: KIND N, KIND N, ...; after frame 3: KIND N, ...; live at the end: L
//! ```
//!
//! Objects are every kind the engine counts but descriptor sets (a frame's sets come
//! from its slot's recycled pools every frame by design); the by-kind lists include them.

use clap::Args;
use engine::context::format_kinds;
use engine::executor::{FrameReport, Graph};
use engine::renderer::{FrameSync, Renderer, RendererDesc};
use engine::{Context, ObjectCounts};
use std::time::Instant;

/// Frame-loop options.
#[derive(Debug, Clone, Args)]
pub struct FrameArgs {
    /// Render N frames and write the last one to --out.
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..=10_000_000), conflicts_with = "bench")]
    pub frames: u64,
    /// After a warm-up, render N frames and print CPU/GPU frame times and frames per second.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000_000))]
    pub bench: Option<u64>,
    /// Frames the CPU may record ahead of the GPU.
    #[arg(long, value_name = "N", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(1..=8))]
    pub frames_in_flight: u32,
    /// No GPU timestamps (the gpu lines of --bench then read n/a). Reading timestamps back
    /// makes lavapipe 22.3 wait for its queue to drain, which hides CPU/GPU overlap.
    #[arg(long)]
    pub no_timestamps: bool,
}

impl FrameArgs {
    /// The renderer settings these options ask for.
    pub fn renderer_desc(&self) -> RendererDesc {
        RendererDesc {
            frames_in_flight: self.frames_in_flight,
            gpu_timings: !self.no_timestamps,
            ..RendererDesc::default()
        }
    }

    fn warm_up(&self) -> u64 {
        self.bench.map_or(0, |n| (n / 10).clamp(5, 100))
    }
}

/// Resident memory of this process in KiB (`VmRSS`), where the OS tells.
pub fn resident_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Drives a sample's frames and gathers what `--bench` and the memory line print.
pub struct FrameLoop {
    total: u64,
    warm_up: u64,
    bench: bool,
    frames_in_flight: u32,
    next: u64,
    cpu_ms: Vec<f64>,
    wait_ms: Vec<f64>,
    split_ms: Vec<[f64; 3]>,
    gpu_frame_ms: Vec<f64>,
    /// Each pass's GPU times, in first-seen order.
    gpu_pass_ms: Vec<(String, Vec<f64>)>,
    seen_serial: u64,
    measured_start: Option<Instant>,
    after_3: Option<ObjectCounts>,
    resident_100: Option<u64>,
}

impl FrameLoop {
    /// A loop over the frames `args` ask for.
    pub fn new(args: &FrameArgs) -> Self {
        let warm_up = args.warm_up();
        Self {
            total: args.bench.map_or(args.frames, |n| warm_up + n),
            warm_up,
            bench: args.bench.is_some(),
            frames_in_flight: args.frames_in_flight,
            next: 0,
            cpu_ms: Vec::new(),
            wait_ms: Vec::new(),
            split_ms: Vec::new(),
            gpu_frame_ms: Vec::new(),
            gpu_pass_ms: Vec::new(),
            seen_serial: 0,
            measured_start: None,
            after_3: None,
            resident_100: None,
        }
    }

    /// The index of the next frame to render, or `None` when all are done.
    pub fn next_frame(&mut self, ctx: &Context) -> Option<u64> {
        if self.next >= self.total {
            return None;
        }
        let i = self.next;
        if i == 3 {
            self.after_3 = Some(ctx.object_counts());
        }
        if i == 100 {
            self.resident_100 = resident_kib();
        }
        if i == self.warm_up && self.bench {
            self.measured_start = Some(Instant::now());
        }
        self.next += 1;
        Some(i)
    }

    /// The context's object counts as frame 3 began (once it has): what
    /// [`FrameLoop::finish`]'s "after frame 3" figures are counted from.
    pub fn counts_at_frame_3(&self) -> Option<ObjectCounts> {
        self.after_3
    }

    /// Whether every frame has been started.
    pub fn done(&self) -> bool {
        self.next >= self.total
    }

    /// Whether frame `i` is the last one (the one whose image is written).
    pub fn is_last(&self, i: u64) -> bool {
        i + 1 == self.total
    }

    /// Renders `graph` as the current frame and records its timings.
    pub fn render(
        &mut self,
        ctx: &Context,
        renderer: &mut Renderer,
        graph: Graph<'_>,
    ) -> anyhow::Result<()> {
        self.render_with(ctx, renderer, graph, &FrameSync::default())
    }

    /// Like [`FrameLoop::render`], with semaphores (a swapchain frame).
    pub fn render_with(
        &mut self,
        ctx: &Context,
        renderer: &mut Renderer,
        graph: Graph<'_>,
        sync: &FrameSync,
    ) -> anyhow::Result<()> {
        let t0 = Instant::now();
        let s = renderer.render(ctx, graph, sync)?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        if self.next > self.warm_up {
            self.cpu_ms.push(ms);
            self.wait_ms.push(s.wait_ms);
            self.split_ms.push([s.plan_ms, s.record_ms, s.submit_ms]);
            self.collect(renderer);
        }
        Ok(())
    }

    /// GPU figures of the newest finished frame, once per frame.
    fn collect(&mut self, renderer: &Renderer) {
        let Some(r) = renderer.last_report() else {
            return;
        };
        if r.serial <= self.seen_serial {
            return;
        }
        self.seen_serial = r.serial;
        let mut frame = 0.0;
        let mut timed = false;
        for t in &r.timings {
            let Some(g) = t.gpu_ms else { continue };
            frame += g;
            timed = true;
            match self.gpu_pass_ms.iter_mut().find(|p| p.0 == t.name) {
                Some(p) => p.1.push(g),
                None => self.gpu_pass_ms.push((t.name.clone(), vec![g])),
            }
        }
        if timed {
            self.gpu_frame_ms.push(frame);
        }
    }

    /// Waits for the last frame, prints `--bench` statistics and the memory line, and
    /// returns the last frame's report.
    pub fn finish(
        &mut self,
        ctx: &Context,
        renderer: &mut Renderer,
    ) -> anyhow::Result<FrameReport> {
        let report = renderer
            .wait_idle()?
            .ok_or_else(|| anyhow::anyhow!("no frame was rendered"))?;
        if self.bench {
            let elapsed = self
                .measured_start
                .map_or(0.0, |t| t.elapsed().as_secs_f64());
            self.print_bench(elapsed);
        }
        if self.total > 3 {
            let end = ctx.object_counts();
            let after_3 = self.after_3.unwrap_or(end);
            let fmt = |v: Option<u64>| v.map_or_else(|| "n/a".to_owned(), |v| v.to_string());
            println!(
                "memory: objects created after frame 3: {}, bytes allocated after frame 3: {}, resident KiB after frame 100: {}, after frame {}: {}",
                end.objects_created_since(&after_3),
                end.bytes_allocated - after_3.bytes_allocated,
                fmt(self.resident_100),
                self.total,
                fmt(resident_kib()),
            );
            println!(
                "objects: created by kind: {}; after frame 3: {}; live at the end: {}",
                format_kinds(&end.created_since(&ObjectCounts::default())),
                format_kinds(&end.created_since(&after_3)),
                end.live(),
            );
        }
        Ok(report)
    }

    fn print_bench(&self, elapsed_s: f64) {
        let n = self.total - self.warm_up;
        println!(
            "bench: {n} frames after {} warm-up, {} frames in flight",
            self.warm_up, self.frames_in_flight
        );
        let (mean, median, p95) = stats(&self.cpu_ms);
        println!("cpu frame ms: mean {mean:.3} median {median:.3} p95 {p95:.3}");
        println!(
            "cpu wait ms: mean {:.3} (waiting for the GPU to free a frame slot)",
            stats(&self.wait_ms).0
        );
        let split = |k: usize| stats(&self.split_ms.iter().map(|v| v[k]).collect::<Vec<_>>()).0;
        println!(
            "cpu split ms: plan {:.3} record {:.3} submit {:.3}",
            split(0),
            split(1),
            split(2)
        );
        if self.gpu_frame_ms.is_empty() {
            println!("gpu frame ms: n/a (no timestamps)");
        } else {
            let (mean, median, _) = stats(&self.gpu_frame_ms);
            println!(
                "gpu frame ms: mean {mean:.3} median {median:.3} (sum of the passes' timestamps)"
            );
        }
        let passes: Vec<String> = self
            .gpu_pass_ms
            .iter()
            .map(|(name, v)| {
                let (mean, median, _) = stats(v);
                format!("{name} {mean:.3}/{median:.3}")
            })
            .collect();
        if passes.is_empty() {
            println!("gpu pass ms: n/a (no timestamps)");
        } else {
            println!("gpu pass ms: {}", passes.join(", "));
        }
        let fps = if elapsed_s > 0.0 {
            n as f64 / elapsed_s
        } else {
            0.0
        };
        println!("fps: {fps:.1}");
    }
}

/// Mean, median and 95th percentile (nearest rank) of `v`; zeros when empty.
pub fn stats(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0, 0.0);
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let mean = s.iter().sum::<f64>() / s.len() as f64;
    let rank = |p: f64| s[((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1];
    (mean, rank(0.5), rank(0.95))
}
