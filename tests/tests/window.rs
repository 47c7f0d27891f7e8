//! Windows and swapchains on a (virtual) X display, with the validation layer on.
//!
//! Run with `xvfb-run -a cargo test --release -p integration --test window`.
//!
//! winit wants its event loop on the main thread, once per process, so this target has
//! its own `main` (`harness = false` in tests/Cargo.toml): it runs the cases in order on
//! one event loop and one window, and ends with libtest's summary line. The no-display
//! cases run in child processes of this binary, with the display variables removed.
//! Without a display the window cases are skipped, and recorded through
//! `integration::skip` so that `scripts/test.sh` counts them.
//!
//! The FIFO case reads back what the window shows from the X server (`xwd`, parsed by
//! `samples::x11`; Xvfb has no compositor, so that is what was presented) before the
//! resize, after it and after a simulated minimise, and checks every pixel not within a
//! pixel of the triangle's edges against a prediction from the vertices and the
//! viewport. Without `xwd` (Debian package x11-apps) those checks are recorded as skipped.

#![forbid(unsafe_code)]

use engine::executor::Graph;
use engine::graph::ClearValue;
use engine::pipeline::{GraphicsPipelineDesc, Pipeline};
use engine::renderer::{FrameSync, Renderer, RendererDesc, ACQUIRE_WAIT_STAGE};
use engine::swapchain::{self, Acquire, PresentMode, PresentOutcome, Surface, Swapchain};
use engine::sync::Semaphore;
use engine::{vk, Context, ContextDesc, EngineError, ObjectKind};
use integration::skip::skip;
use std::panic::{self, AssertUnwindSafe};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::platform::pump_events::{EventLoopExtPumpEvents, PumpStatus};
use winit::raw_window_handle::{HasWindowHandle as _, RawWindowHandle};
use winit::window::{Window, WindowId};

/// Set in child processes: which no-display check to run instead of the cases.
const CHILD_ENV: &str = "WINDOW_TEST_CHILD";
/// The window's size at creation, and the size the test resizes it to.
const INITIAL: PhysicalSize<u32> = PhysicalSize::new(320, 240);
const RESIZED: PhysicalSize<u32> = PhysicalSize::new(400, 288);
/// Frames rendered in the main case, and the one before which the window is resized.
const FRAMES: usize = 300;
const RESIZE_AT: usize = 100;
/// Frames in flight: each has its own fence, acquire semaphore and command buffer.
const IN_FLIGHT: usize = 2;
/// How long to wait for the window system (window creation, a resize) before failing.
const WINDOW_TIMEOUT: Duration = Duration::from_secs(10);

fn main() {
    if let Ok(which) = std::env::var(CHILD_ENV) {
        no_display_child(&which);
    }
    let _ = env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn"))
        .is_test(true)
        .try_init();
    let filter = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    let mut run = Runner::new(filter);
    run.case("no_display_is_a_typed_error", no_display_is_a_typed_error);
    run.case("unreachable_display_is_a_typed_error", unreachable_display);

    let window_cases: [(&str, WindowCase); 3] = [
        (
            "headless_context_refuses_surfaces",
            headless_context_refuses_surfaces,
        ),
        (
            "fifo_swapchain_shows_the_triangle_across_a_resize_and_a_simulated_minimise",
            fifo_render_resize_suspend,
        ),
        (
            "every_present_mode_runs_or_falls_back_to_fifo",
            present_mode_fallback,
        ),
    ];
    if let Err(e) = swapchain::check_display() {
        for (name, _) in window_cases {
            run.skip(name, &e.to_string());
        }
    } else if window_cases.iter().any(|(name, _)| run.selected(name)) {
        let mut event_loop = swapchain::create_event_loop().expect("event loop on the display");
        let mut app = App::default();
        let window = app.wait_for_window(&mut event_loop);
        for (name, case) in window_cases {
            run.case(name, || case(&mut event_loop, &mut app, &window));
        }
    } else {
        run.filtered += window_cases.len();
    }
    run.finish();
}

// ---------------------------------------------------------------------------------------
// A tiny libtest look-alike.

/// Runs cases, catching panics, and prints libtest's lines.
struct Runner {
    filter: Option<String>,
    passed: usize,
    failed: Vec<String>,
    ignored: usize,
    filtered: usize,
}

impl Runner {
    fn new(filter: Option<String>) -> Self {
        println!();
        Self {
            filter,
            passed: 0,
            failed: Vec::new(),
            ignored: 0,
            filtered: 0,
        }
    }

    fn selected(&self, name: &str) -> bool {
        self.filter.as_deref().is_none_or(|f| name.contains(f))
    }

    fn case(&mut self, name: &str, f: impl FnOnce()) {
        if !self.selected(name) {
            self.filtered += 1;
            return;
        }
        let start = Instant::now();
        let outcome = panic::catch_unwind(AssertUnwindSafe(f));
        let secs = start.elapsed().as_secs_f64();
        if outcome.is_ok() {
            println!("test {name} ... ok ({secs:.1} s)");
            self.passed += 1;
        } else {
            println!("test {name} ... FAILED ({secs:.1} s)");
            self.failed.push(name.to_owned());
        }
    }

    /// Reports a selected case as ignored, and records the skip for `scripts/test.sh`.
    fn skip(&mut self, name: &str, reason: &str) {
        if self.selected(name) {
            skip(&format!("window test {name}"), reason).unwrap();
            println!("test {name} ... ignored, no display");
            self.ignored += 1;
        } else {
            self.filtered += 1;
        }
    }

    fn finish(self) -> ! {
        println!();
        if !self.failed.is_empty() {
            println!("failures:");
            self.failed.iter().for_each(|n| println!("    {n}"));
            println!();
        }
        let result = if self.failed.is_empty() {
            "ok"
        } else {
            "FAILED"
        };
        println!(
            "test result: {result}. {} passed; {} failed; {} ignored; 0 measured; {} filtered out",
            self.passed,
            self.failed.len(),
            self.ignored,
            self.filtered
        );
        std::process::exit(if self.failed.is_empty() { 0 } else { 101 });
    }
}

// ---------------------------------------------------------------------------------------
// No display.

/// In a child process: creates the event loop with the environment the parent gave, and
/// prints what happened. Exit status 0 only for [`EngineError::NoDisplay`].
fn no_display_child(which: &str) -> ! {
    match swapchain::create_event_loop() {
        Err(e @ EngineError::NoDisplay(_)) => {
            println!("{which}: {e}");
            std::process::exit(0)
        }
        Err(e) => {
            println!("{which}: unexpected error: {e}");
            std::process::exit(2)
        }
        Ok(_) => {
            println!("{which}: an event loop was created without a display");
            std::process::exit(3)
        }
    }
}

/// Runs [`no_display_child`] with the display variables removed, then `DISPLAY` set to
/// `display` if given; returns its output line.
fn run_child(which: &str, display: Option<&str>) -> String {
    let mut cmd = Command::new(std::env::current_exe().expect("test binary path"));
    cmd.env(CHILD_ENV, which)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET");
    if let Some(display) = display {
        cmd.env("DISPLAY", display);
    }
    let out = cmd.output().expect("run the test binary as a child");
    let stdout = String::from_utf8_lossy(&out.stdout).trim().to_owned();
    println!("    child: {stdout}");
    assert!(
        out.status.success(),
        "{which}: {:?}, stdout: {stdout}, stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn no_display_is_a_typed_error() {
    let line = run_child("unset", None);
    assert_eq!(
        line,
        "unset: no display to open a window on: neither DISPLAY nor WAYLAND_DISPLAY is set \
         (run in a desktop session, or under `xvfb-run -a`)."
    );
}

fn unreachable_display() {
    // Display 4242 has no server (xvfb-run -a counts up from 99).
    let line = run_child("unreachable", Some(":4242"));
    // The part in brackets is winit's (Xlib's) wording; the source location it adds is
    // not shown.
    let prefix = "unreachable: no display to open a window on: cannot connect to the X \
                  server at DISPLAY=:4242 (";
    assert!(
        line.starts_with(prefix) && line.ends_with(").") && !line.contains(".rs:"),
        "{line}"
    );
}

// ---------------------------------------------------------------------------------------
// The window.

/// A case that runs on the shared event loop and window.
type WindowCase = fn(&mut EventLoop<()>, &mut App, &Arc<Window>);

/// The winit application: makes the window, remembers the latest size the window system
/// reported.
#[derive(Default)]
struct App {
    window: Option<Arc<Window>>,
    error: Option<String>,
    resized: Option<PhysicalSize<u32>>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let attributes = Window::default_attributes()
            .with_title("engine window test")
            .with_inner_size(INITIAL);
        match event_loop.create_window(attributes) {
            Ok(window) => self.window = Some(Arc::new(window)),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn window_event(&mut self, _: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        if let WindowEvent::Resized(size) = event {
            self.resized = Some(size);
        }
    }
}

impl App {
    /// Handles the pending events without blocking.
    fn pump(&mut self, event_loop: &mut EventLoop<()>) {
        let status = event_loop.pump_app_events(Some(Duration::ZERO), self);
        assert!(
            matches!(status, PumpStatus::Continue),
            "the event loop exited"
        );
    }

    fn wait_for_window(&mut self, event_loop: &mut EventLoop<()>) -> Arc<Window> {
        let start = Instant::now();
        loop {
            event_loop.pump_app_events(Some(Duration::from_millis(10)), self);
            if let Some(e) = &self.error {
                panic!("creating the window failed: {e}");
            }
            if let Some(window) = &self.window {
                return window.clone();
            }
            assert!(
                start.elapsed() < WINDOW_TIMEOUT,
                "no window after {WINDOW_TIMEOUT:?}"
            );
        }
    }
}

fn extent_of(size: PhysicalSize<u32>) -> vk::Extent2D {
    vk::Extent2D {
        width: size.width,
        height: size.height,
    }
}

/// A validated context that can present to windows of `event_loop`'s display.
fn presenting_context(event_loop: &EventLoop<()>, name: &str) -> Context {
    let desc = ContextDesc::for_tests(name)
        .with_display(event_loop)
        .expect("the event loop's display handle");
    let ctx = Context::new(&desc).unwrap_or_else(|e| {
        panic!("{name}: {e} (tests need mesa-vulkan-drivers and vulkan-validationlayers)")
    });
    assert!(ctx.validation_enabled() && ctx.presentation_enabled());
    println!("    device: {} [{}]", ctx.info().name, ctx.info().driver);
    ctx
}

/// Runs `f`, drops the context, and asserts the layer reported nothing, destruction
/// included (leaked objects are reported when the instance goes), and that no object the
/// engine counts is left alive.
fn validated(ctx: Context, f: impl FnOnce(&Context)) {
    let counter = ctx.validation();
    let shared = ctx.shared().clone();
    f(&ctx);
    drop(ctx);
    let objects = shared.object_counts();
    drop(shared);
    let counts = counter.counts();
    assert_eq!(
        counts.total(),
        0,
        "{counts}:\n{}",
        counter.messages().join("\n")
    );
    integration::assert_no_live_objects("window test", &objects);
}

/// Live presentation objects: surfaces, swapchains, image views, semaphores. This file's
/// tests make their fences and acquire semaphores by hand, so every live engine view and
/// semaphore is a swapchain image's.
fn live_presentation(ctx: &Context) -> [u64; 4] {
    let c = ctx.object_counts();
    [
        ObjectKind::Surface,
        ObjectKind::Swapchain,
        ObjectKind::ImageView,
        ObjectKind::Semaphore,
    ]
    .map(|k| c.live_of(k))
}

/// What a live `swapchain` of one surface should hold: one surface, one swapchain (none
/// while suspended), a view and a semaphore per image, plus `acquire` semaphores of the
/// frames in flight.
fn expected_presentation(swapchain: &Swapchain, acquire: u64) -> [u64; 4] {
    let n = swapchain.image_count() as u64;
    [1, u64::from(!swapchain.is_suspended()), n, n + acquire]
}

// ---------------------------------------------------------------------------------------
// Frames.

/// What a frame shows: a clear colour and, optionally, [`TRIANGLE`] in one colour (all
/// linear RGBA, the swapchain's sRGB format encodes them).
#[derive(Debug, Clone, Copy)]
struct Content {
    clear: [f32; 4],
    triangle: Option<[f32; 4]>,
}

/// The triangle's clip-space vertices (x, y): the pixels it covers are predicted from
/// these and the viewport (the whole image), in [`expected_pixel`].
const TRIANGLE: [[f32; 2]; 3] = [[-0.6, -0.7], [0.7, 0.5], [-0.4, 0.6]];

/// Push constants of `triangle.vert`: three clip positions and three linear colours.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct TrianglePush {
    positions: [[f32; 4]; 3],
    colors: [[f32; 4]; 3],
}

/// The frames in flight (a [`Renderer`] and one acquire semaphore per slot), the
/// triangle's pipeline, and how the run went.
struct Frames {
    renderer: Renderer,
    acquire: Vec<Semaphore>,
    pipeline: Pipeline,
    /// Frames submitted (each is then presented, whatever present reports).
    next: usize,
    presented: usize,
    suboptimal: usize,
    /// Presents that reported the swapchain out of date.
    out_of_date: usize,
    /// Acquires that did (nothing was submitted then).
    stale_acquires: usize,
}

impl Frames {
    /// Frames for swapchain images of `format` (recreating a swapchain keeps its format).
    fn new(ctx: &Context, format: vk::Format) -> Self {
        let renderer = Renderer::new(
            ctx,
            RendererDesc {
                frames_in_flight: IN_FLIGHT as u32,
                ..RendererDesc::default()
            },
        )
        .expect("renderer");
        let acquire = (0..IN_FLIGHT)
            .map(|i| Semaphore::new(ctx, &format!("frame {i} image available")).expect("semaphore"))
            .collect();
        let vs = samples::shaders::TRIANGLE_VERT.words();
        let fs = samples::shaders::TRIANGLE_FRAG.words();
        let mut desc = GraphicsPipelineDesc::new("window triangle", &vs, Some(&fs), format);
        desc.push_constants = vec![vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::VERTEX)
            .size(std::mem::size_of::<TrianglePush>() as u32)];
        let pipeline = Pipeline::graphics(ctx, &desc).expect("triangle pipeline");
        Self {
            renderer,
            acquire,
            pipeline,
            next: 0,
            presented: 0,
            suboptimal: 0,
            out_of_date: 0,
            stale_acquires: 0,
        }
    }

    /// Renders and presents one frame showing `content`. Returns whether the swapchain
    /// must be recreated (out of date or suboptimal), and counts what happened.
    fn draw(&mut self, ctx: &Context, swapchain: &mut Swapchain, content: Content) -> bool {
        // Waiting for the slot frees its acquire semaphore (its last wait has run).
        let slot = self.renderer.wait_next_slot().expect("frame slot");
        let sem = self.acquire[slot].raw;
        let image = match swapchain.acquire(sem).expect("acquire") {
            Acquire::Image(image) => image,
            Acquire::OutOfDate => {
                // Nothing was signalled: the semaphore is reusable.
                self.stale_acquires += 1;
                return true;
            }
        };
        {
            let mut graph = Graph::new();
            let target = graph
                .import_swapchain_image("swapchain", swapchain, &image)
                .expect("import the swapchain image");
            let pipeline = &self.pipeline;
            let mut pass = graph.add_pass("window frame");
            pass.color_attachment(target, Some(ClearValue::Color(content.clear)))
                .expect("colour attachment");
            if let Some(color) = content.triangle {
                let push = TrianglePush {
                    positions: TRIANGLE.map(|[x, y]| [x, y, 0.0, 1.0]),
                    colors: [color; 3],
                };
                pass.render(move |cmd| {
                    cmd.bind_graphics_pipeline(pipeline);
                    cmd.push_constants(pipeline, vk::ShaderStageFlags::VERTEX, 0, &push)?;
                    cmd.draw(3, 1, 0, 0);
                    Ok(())
                });
            }
            let sync = FrameSync {
                wait: vec![(sem, ACQUIRE_WAIT_STAGE)],
                signal: vec![image.render_finished],
            };
            self.renderer
                .render(ctx, graph, &sync)
                .expect("render the frame");
        }
        let outcome = swapchain
            .present(ctx.queue, image.index, image.render_finished)
            .expect("present");
        self.next += 1;
        match outcome {
            PresentOutcome::Presented => self.presented += 1,
            PresentOutcome::Suboptimal => self.suboptimal += 1,
            PresentOutcome::OutOfDate => self.out_of_date += 1,
        }
        image.suboptimal || outcome != PresentOutcome::Presented
    }

    /// Waits for every frame; the objects go when `self` is dropped.
    fn destroy(mut self) {
        self.renderer.wait_idle().expect("wait for the frames");
    }
}

/// A colour that cycles through the hues, so a watched run visibly animates.
fn colour(frame: usize) -> [f32; 4] {
    let t = (frame % 120) as f32 / 120.0 * std::f32::consts::TAU;
    let channel = |phase: f32| 0.5 + 0.5 * (t + phase).cos();
    [channel(0.0), channel(2.1), channel(4.2), 1.0]
}

// ---------------------------------------------------------------------------------------
// What the screen shows.

/// The clear colour and the triangle's colours before the resize, after it, and after
/// the simulated minimise (linear). Each has a channel at 0.21586, which the sRGB curve
/// takes to 127.9999 (8-bit 128): a UNORM swapchain would show 55 there, and each
/// colour's 0 and 255 channels sit elsewhere, so swapped channels show too.
const CLEAR: [f32; 4] = [0.0, 0.21586, 1.0, 1.0];
const BEFORE: [f32; 4] = [1.0, 0.21586, 0.0, 1.0];
const AFTER: [f32; 4] = [0.0, 1.0, 0.21586, 1.0];
const RESUMED: [f32; 4] = [1.0, 1.0, 0.21586, 1.0];

/// The sRGB encoding (IEC 61966-2-1) of a linear colour, rounded to 8 bits.
fn srgb8(linear: [f32; 4]) -> [u8; 3] {
    let encode = |c: f32| {
        let c = c as f64;
        let s = if c <= 0.003_130_8 {
            c * 12.92
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        (s * 255.0).round() as u8
    };
    [encode(linear[0]), encode(linear[1]), encode(linear[2])]
}

/// Whether pixel (`x`, `y`) of a `width` x `height` image lies inside [`TRIANGLE`]
/// (`Some(true)`), outside (`Some(false)`), or within one pixel of an edge (`None`: the
/// rasteriser's tie rules decide, so it is not checked). The viewport is the whole image,
/// so clip (x, y) is at pixel ((x + 1) / 2 * width, (y + 1) / 2 * height), y down.
fn expected_pixel(x: u32, y: u32, width: u32, height: u32) -> Option<bool> {
    let p = TRIANGLE.map(|[cx, cy]| {
        (
            (cx as f64 + 1.0) / 2.0 * width as f64,
            (cy as f64 + 1.0) / 2.0 * height as f64,
        )
    });
    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
    let mut signs = [0.0; 3];
    for (i, s) in signs.iter_mut().enumerate() {
        let (a, b) = (p[i], p[(i + 1) % 3]);
        let (ex, ey) = (b.0 - a.0, b.1 - a.1);
        // Signed distance from the edge's line.
        *s = (ex * (py - a.1) - ey * (px - a.0)) / (ex * ex + ey * ey).sqrt();
    }
    if signs.iter().any(|d| d.abs() < 1.0) {
        None
    } else {
        Some(signs.iter().all(|&d| d > 0.0) || signs.iter().all(|&d| d < 0.0))
    }
}

/// The X11 window id of `window`.
fn x11_window_id(window: &Window) -> u64 {
    match window.window_handle().expect("window handle").as_raw() {
        RawWindowHandle::Xlib(h) => h.window,
        RawWindowHandle::Xcb(h) => u64::from(h.window.get()),
        other => panic!("not an X11 window: {other:?}"),
    }
}

/// Waits for the frames, captures the window (`xwd`) and checks every pixel away from
/// the triangle's edges: `triangle` inside, [`CLEAR`] outside, the capture `size` big.
/// Without `xwd` the check is recorded as skipped.
fn check_window(
    what: &str,
    frames: &mut Frames,
    window: &Window,
    size: PhysicalSize<u32>,
    triangle: [f32; 4],
) {
    let missing = samples::x11::missing_tools(&["xwd"]);
    if !missing.is_empty() {
        skip(
            &format!("window test: the presented triangle {what}"),
            &format!("{} not found", missing.join(", ")),
        )
        .unwrap();
        return;
    }
    frames.renderer.wait_idle().expect("wait for the frames");
    let display = std::env::var("DISPLAY").expect("DISPLAY");
    let capture = samples::x11::capture(&display, x11_window_id(window)).expect("capture");
    assert_eq!(
        (capture.width, capture.height),
        (size.width, size.height),
        "the captured window's size"
    );
    let (inside, outside) = (srgb8(triangle), srgb8(CLEAR));
    let (mut counts, mut wrong) = ([0usize; 3], Vec::new());
    for y in 0..capture.height {
        for x in 0..capture.width {
            let got = capture.pixel(x, y);
            let want = match expected_pixel(x, y, capture.width, capture.height) {
                Some(true) => (0, inside),
                Some(false) => (1, outside),
                None => {
                    counts[2] += 1;
                    continue;
                }
            };
            counts[want.0] += 1;
            if got != want.1 {
                wrong.push((x, y, got, want.1));
            }
        }
    }
    println!(
        "    capture {what}, {}x{}: {} pixels inside the triangle {inside:?}, {} outside {outside:?}, \
         {} within a pixel of an edge not checked; {} wrong",
        capture.width,
        capture.height,
        counts[0],
        counts[1],
        counts[2],
        wrong.len()
    );
    assert!(counts[0] > 0 && counts[1] > 0, "both sides are checked");
    assert!(
        wrong.is_empty(),
        "{} pixels differ from the prediction, first (x, y, got, want): {:?}",
        wrong.len(),
        &wrong[..wrong.len().min(5)]
    );
}

// ---------------------------------------------------------------------------------------
// The cases.

fn headless_context_refuses_surfaces(_: &mut EventLoop<()>, _: &mut App, window: &Arc<Window>) {
    let ctx = Context::new(&ContextDesc::for_tests("headless surface")).expect("context");
    assert!(!ctx.presentation_enabled());
    validated(ctx, |ctx| match Surface::new(ctx, window.clone()) {
        Err(EngineError::SurfaceUnsupported { reason }) => {
            println!(
                "    {}",
                EngineError::SurfaceUnsupported {
                    reason: reason.clone()
                }
            );
            assert!(reason.contains("ContextDesc::display"), "{reason}");
        }
        Err(e) => panic!("expected SurfaceUnsupported, got {e}"),
        Ok(_) => panic!("a headless context made a surface"),
    });
}

fn fifo_render_resize_suspend(event_loop: &mut EventLoop<()>, app: &mut App, window: &Arc<Window>) {
    let ctx = presenting_context(event_loop, "window fifo");
    validated(ctx, |ctx| {
        let surface = Surface::new(ctx, window.clone()).expect("surface");
        assert!(ctx
            .queue_supports_present(&surface)
            .expect("present support query"));
        let mut swapchain = Swapchain::new(
            ctx,
            &surface,
            extent_of(window.inner_size()),
            PresentMode::Fifo,
        )
        .expect("swapchain");
        let initial = swapchain.extent();
        println!(
            "    swapchain: {}x{} {:?}, {} images, {}",
            initial.width,
            initial.height,
            swapchain.format(),
            swapchain.image_count(),
            swapchain.present_mode()
        );
        assert_eq!(swapchain.present_mode(), PresentMode::Fifo);
        assert_eq!(swapchain.fallback_note(), None);
        assert!(
            swapchain.image_count() >= 2,
            "{} images",
            swapchain.image_count()
        );
        assert_eq!(initial, extent_of(INITIAL), "the window's size at creation");
        assert_eq!(live_presentation(ctx), expected_presentation(&swapchain, 0));
        let mut frames = Frames::new(ctx, swapchain.format());
        let before_frames = ctx.object_counts();

        let resized_extent =
            render_with_resize(event_loop, app, ctx, &mut swapchain, &mut frames, window);
        assert_ne!(
            resized_extent, initial,
            "the swapchain was recreated with a new extent"
        );
        assert_eq!(resized_extent, extent_of(RESIZED));
        // Each recreation made one swapchain with a view and a semaphore per image, and
        // destroyed the old ones: nothing else was made, and nothing of the old is left.
        let recreated = swapchain.created_count() - 1;
        let all = ctx.object_counts().created_since(&before_frames);
        println!(
            "    {recreated} recreations and the frames made: {}",
            engine::context::format_kinds(&all)
        );
        // The renderer makes each frame slot's timestamp query pool on the slot's first
        // frame; everything else is the recreations'.
        let (setup, made): (Vec<_>, Vec<_>) = all
            .into_iter()
            .partition(|(k, _)| *k == ObjectKind::QueryPool);
        assert_eq!(setup, [(ObjectKind::QueryPool, IN_FLIGHT as u64)]);
        assert!(recreated >= 1);
        assert_eq!(made.len(), 3, "{made:?}");
        assert_eq!(made[0].0, ObjectKind::ImageView);
        assert_eq!(
            (made[1].0, made[2].0),
            (ObjectKind::Semaphore, ObjectKind::Swapchain)
        );
        assert_eq!(made[2].1, recreated);
        assert_eq!(made[0].1, made[1].1);
        assert!(made[0].1 >= 2 * recreated, "{made:?}");
        assert_eq!(
            live_presentation(ctx),
            expected_presentation(&swapchain, IN_FLIGHT as u64)
        );
        assert_eq!(frames.next, FRAMES);
        assert_eq!(
            frames.presented + frames.suboptimal + frames.out_of_date,
            FRAMES
        );
        let counts = ctx.validation_counts();
        assert_eq!(
            counts.total(),
            0,
            "after rendering: {counts}:\n{}",
            ctx.validation().messages().join("\n")
        );

        suspend_and_resume(ctx, &mut swapchain, &mut frames, window);
        assert_eq!(
            live_presentation(ctx),
            expected_presentation(&swapchain, IN_FLIGHT as u64)
        );
        frames.destroy();
        drop(swapchain);
        assert_eq!(live_presentation(ctx), [1, 0, 0, 0], "the surface alone");
        drop(surface);
        assert_eq!(live_presentation(ctx), [0; 4]);
    });
}

/// Renders [`FRAMES`] frames, resizing the window before frame [`RESIZE_AT`]; recreates
/// the swapchain on resize events and on out-of-date or suboptimal results. Returns the
/// extent after the resize (and checks rendering went on with it).
fn render_with_resize(
    event_loop: &mut EventLoop<()>,
    app: &mut App,
    ctx: &Context,
    swapchain: &mut Swapchain,
    frames: &mut Frames,
    window: &Window,
) -> vk::Extent2D {
    let start = Instant::now();
    let mut resize_requested_at = None;
    let mut resized_extent = None;
    let created_before = swapchain.created_count();
    while frames.next < FRAMES {
        app.pump(event_loop);
        if frames.next == RESIZE_AT && resize_requested_at.is_none() {
            // Every frame so far showed the same picture: whichever the screen holds now
            // is one of them.
            check_window("before the resize", frames, window, INITIAL, BEFORE);
            // X11 applies the size asynchronously: a Resized event follows.
            let _ = window.request_inner_size(RESIZED);
            resize_requested_at = Some(Instant::now());
        }
        if let Some(size) = app.resized.take() {
            if extent_of(size) != swapchain.extent() {
                swapchain
                    .recreate(extent_of(size))
                    .expect("recreate on resize");
            }
        }
        if resize_requested_at.is_some()
            && resized_extent.is_none()
            && swapchain.extent() == extent_of(RESIZED)
        {
            println!(
                "    resized to {}x{} before frame {}",
                RESIZED.width, RESIZED.height, frames.next
            );
            resized_extent = Some(swapchain.extent());
        }
        // The triangle changes colour once the swapchain has the new size.
        let triangle = if resized_extent.is_some() {
            AFTER
        } else {
            BEFORE
        };
        let content = Content {
            clear: CLEAR,
            triangle: Some(triangle),
        };
        if frames.draw(ctx, swapchain, content) {
            swapchain
                .recreate(extent_of(window.inner_size()))
                .expect("recreate");
        }
        if let (Some(at), None) = (resize_requested_at, resized_extent) {
            assert!(
                at.elapsed() < WINDOW_TIMEOUT,
                "the window was not resized within {WINDOW_TIMEOUT:?}"
            );
        }
    }
    println!(
        "    {FRAMES} frames in {:.1} s: {} presented, {} suboptimal, {} out of date at \
         present, {} at acquire; {} swapchains recreated",
        start.elapsed().as_secs_f64(),
        frames.presented,
        frames.suboptimal,
        frames.out_of_date,
        frames.stale_acquires,
        swapchain.created_count() - created_before
    );
    let extent = resized_extent.expect("the resize reached the swapchain before the last frame");
    assert_eq!(swapchain.extent(), extent, "no further size change");
    check_window("after the resize", frames, window, RESIZED, AFTER);
    extent
}

/// A simulated minimise: a zero extent creates nothing and is no error; a later recreate
/// with the window's size brings the images back and frames render again. (A real
/// minimise on X11 does not give a zero extent: the window manager unmaps the window,
/// lavapipe's surface keeps its size and presents succeed; samples/tests/window_cli.rs
/// minimises a window through a window manager.)
fn suspend_and_resume(
    ctx: &Context,
    swapchain: &mut Swapchain,
    frames: &mut Frames,
    window: &Window,
) {
    let created = swapchain.created_count();
    swapchain
        .recreate(vk::Extent2D {
            width: 0,
            height: 0,
        })
        .expect("zero-extent recreate");
    assert!(swapchain.is_suspended());
    assert_eq!(swapchain.image_count(), 0);
    assert_eq!(
        live_presentation(ctx),
        [1, 0, 0, IN_FLIGHT as u64],
        "suspended: the surface alone (and the frames' acquire semaphores)"
    );
    assert_eq!(swapchain.raw(), vk::SwapchainKHR::null());
    assert_eq!(swapchain.extent(), vk::Extent2D::default());
    assert_eq!(swapchain.created_count(), created, "nothing was created");
    let next = frames.next;
    let resumed = Content {
        clear: CLEAR,
        triangle: Some(RESUMED),
    };
    assert!(
        frames.draw(ctx, swapchain, resumed),
        "a suspended swapchain asks to be recreated"
    );
    assert_eq!(frames.next, next, "and nothing was submitted");

    swapchain
        .recreate(extent_of(window.inner_size()))
        .expect("recreate after suspension");
    assert!(!swapchain.is_suspended());
    assert_eq!(swapchain.extent(), extent_of(RESIZED));
    for _ in 0..10 {
        if frames.draw(ctx, swapchain, resumed) {
            swapchain
                .recreate(extent_of(window.inner_size()))
                .expect("recreate");
        }
    }
    println!(
        "    simulated minimise (zero extent): suspended without a swapchain; resumed and \
         rendered 10 frames"
    );
    // The new colour on the screen: frames after the suspension were presented.
    check_window(
        "after the simulated minimise",
        frames,
        window,
        RESIZED,
        RESUMED,
    );
}

/// Each mode is used if the surface supports it, else FIFO with a note naming it (on
/// lavapipe's X11 path all three are supported; unit tests in the engine cover the
/// fallback itself).
fn present_mode_fallback(event_loop: &mut EventLoop<()>, _: &mut App, window: &Arc<Window>) {
    let ctx = presenting_context(event_loop, "window present modes");
    validated(ctx, |ctx| {
        let surface = Surface::new(ctx, window.clone()).expect("surface");
        for mode in PresentMode::ALL {
            let mut swapchain = Swapchain::new(ctx, &surface, extent_of(window.inner_size()), mode)
                .expect("swapchain");
            assert_eq!(swapchain.requested_present_mode(), mode);
            match swapchain.fallback_note() {
                None => {
                    assert_eq!(swapchain.present_mode(), mode);
                    println!("    {mode}: supported");
                }
                Some(note) => {
                    assert_eq!(swapchain.present_mode(), PresentMode::Fifo);
                    assert!(
                        note.contains(mode.name()) && note.contains("using fifo"),
                        "{note}"
                    );
                    println!("    {mode}: {note}");
                }
            }
            let mut frames = Frames::new(ctx, swapchain.format());
            for i in 0..5 {
                let content = Content {
                    clear: colour(i),
                    triangle: None,
                };
                if frames.draw(ctx, &mut swapchain, content) {
                    swapchain
                        .recreate(extent_of(window.inner_size()))
                        .expect("recreate");
                }
            }
            frames.destroy();
        }
        assert!("vsync".parse::<PresentMode>().is_err());
    });
}
