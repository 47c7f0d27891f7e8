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

use engine::swapchain::{self, Acquire, PresentMode, PresentOutcome, Surface, Swapchain};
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
            "fifo_swapchain_renders_resizes_and_suspends",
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
            skip(&format!("window test {name}"), reason);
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
/// while suspended), a view and a semaphore per image.
fn expected_presentation(swapchain: &Swapchain) -> [u64; 4] {
    let n = swapchain.image_count() as u64;
    [1, u64::from(!swapchain.is_suspended()), n, n]
}

// ---------------------------------------------------------------------------------------
// Frames.

/// What one frame in flight owns.
struct FrameSlot {
    cmd: vk::CommandBuffer,
    /// Signalled when this slot's previous submission finished; created signalled.
    fence: vk::Fence,
    /// Signalled by acquire, waited by the submission.
    image_available: vk::Semaphore,
}

/// The frames in flight, and how the run went.
struct Frames {
    slots: Vec<FrameSlot>,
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
    fn new(ctx: &Context) -> Self {
        let device = ctx.device();
        let slots = (0..IN_FLIGHT)
            .map(|i| {
                let signalled =
                    vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED);
                // SAFETY: plain create infos; destroyed in `destroy`.
                let (fence, image_available) = unsafe {
                    (
                        device.create_fence(&signalled, None).expect("fence"),
                        device
                            .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
                            .expect("semaphore"),
                    )
                };
                ctx.set_name(fence, &format!("frame {i} fence"));
                ctx.set_name(image_available, &format!("frame {i} image available"));
                let cmd = ctx
                    .allocate_command_buffer(&format!("frame {i} commands"))
                    .expect("command buffer");
                FrameSlot {
                    cmd,
                    fence,
                    image_available,
                }
            })
            .collect();
        Self {
            slots,
            next: 0,
            presented: 0,
            suboptimal: 0,
            out_of_date: 0,
            stale_acquires: 0,
        }
    }

    /// Renders and presents one frame cleared to a colour that changes every frame.
    /// Returns whether the swapchain must be recreated (out of date or suboptimal), and
    /// counts what happened.
    fn draw(&mut self, ctx: &Context, swapchain: &mut Swapchain) -> bool {
        let slot = &self.slots[self.next % IN_FLIGHT];
        let device = ctx.device();
        let timeout = engine::context::FENCE_TIMEOUT.as_nanos() as u64;
        // SAFETY: our fence; waiting means the slot's command buffer and semaphore are free.
        unsafe { device.wait_for_fences(&[slot.fence], true, timeout) }.expect("frame fence");
        let image = match swapchain.acquire(slot.image_available).expect("acquire") {
            Acquire::Image(image) => image,
            Acquire::OutOfDate => {
                // Nothing was signalled and the fence stays signalled: the slot is reusable.
                self.stale_acquires += 1;
                return true;
            }
        };
        // Reset only once work will be submitted, or the next wait would never return.
        // SAFETY: the fence is signalled and not in use.
        unsafe { device.reset_fences(&[slot.fence]) }.expect("reset fence");
        record_clear(ctx, slot.cmd, image.image, colour(self.next));
        submit(ctx, slot, image.render_finished);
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

    fn destroy(self, ctx: &Context) {
        let device = ctx.device();
        // SAFETY: after the device is idle, no submission uses the slots' objects.
        unsafe {
            device.device_wait_idle().expect("device idle");
            for slot in self.slots {
                device.destroy_fence(slot.fence, None);
                device.destroy_semaphore(slot.image_available, None);
                ctx.free_command_buffer(slot.cmd);
            }
        }
    }
}

/// A colour that cycles through the hues, so a watched run visibly animates.
fn colour(frame: usize) -> [f32; 4] {
    let t = (frame % 120) as f32 / 120.0 * std::f32::consts::TAU;
    let channel = |phase: f32| 0.5 + 0.5 * (t + phase).cos();
    [channel(0.0), channel(2.1), channel(4.2), 1.0]
}

/// Records: UNDEFINED -> TRANSFER_DST, clear, TRANSFER_DST -> PRESENT_SRC.
fn record_clear(ctx: &Context, cmd: vk::CommandBuffer, image: vk::Image, rgba: [f32; 4]) {
    let device = ctx.device();
    let range = vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .level_count(1)
        .layer_count(1);
    // The first barrier's source stage is the stage the submission waits for the acquire
    // semaphore at, so the layout transition happens after the presentation engine let go
    // of the image. The old contents are not needed: UNDEFINED.
    let to_clear = vk::ImageMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::CLEAR)
        .dst_stage_mask(vk::PipelineStageFlags2::CLEAR)
        .dst_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::UNDEFINED)
        .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .image(image)
        .subresource_range(range);
    // Presentation needs no destination stage or access: the semaphore signal that
    // present waits on orders it after everything in this submission.
    let to_present = vk::ImageMemoryBarrier2::default()
        .src_stage_mask(vk::PipelineStageFlags2::CLEAR)
        .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
        .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
        .new_layout(vk::ImageLayout::PRESENT_SRC_KHR)
        .image(image)
        .subresource_range(range);
    let clear = vk::ClearColorValue { float32: rgba };
    // SAFETY: the slot's fence was waited on, so the command buffer is not pending; the
    // image was acquired and stays alive until the swapchain is recreated after idling.
    unsafe {
        device
            .begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
            .expect("begin");
        let barriers = [to_clear];
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&barriers),
        );
        device.cmd_clear_color_image(
            cmd,
            image,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &clear,
            &[range],
        );
        let barriers = [to_present];
        device.cmd_pipeline_barrier2(
            cmd,
            &vk::DependencyInfo::default().image_memory_barriers(&barriers),
        );
        device.end_command_buffer(cmd).expect("end");
    }
}

/// Submits the slot's commands: waits for the acquired image at the clear stage,
/// signals the image's "render finished" semaphore and the slot's fence.
fn submit(ctx: &Context, slot: &FrameSlot, render_finished: vk::Semaphore) {
    let waits = [vk::SemaphoreSubmitInfo::default()
        .semaphore(slot.image_available)
        .stage_mask(vk::PipelineStageFlags2::CLEAR)];
    let signals = [vk::SemaphoreSubmitInfo::default()
        .semaphore(render_finished)
        .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
    let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(slot.cmd)];
    let submit = [vk::SubmitInfo2::default()
        .wait_semaphore_infos(&waits)
        .command_buffer_infos(&cmds)
        .signal_semaphore_infos(&signals)];
    // SAFETY: the command buffer is executable, the fence unsignalled, the semaphores
    // belong to this device (the acquire semaphore has a pending signal).
    unsafe { ctx.device().queue_submit2(ctx.queue, &submit, slot.fence) }.expect("submit");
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
        assert_eq!(live_presentation(ctx), expected_presentation(&swapchain));
        let mut frames = Frames::new(ctx);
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
        let made = ctx.object_counts().created_since(&before_frames);
        println!(
            "    {recreated} recreations made: {}",
            engine::context::format_kinds(&made)
        );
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
        assert_eq!(live_presentation(ctx), expected_presentation(&swapchain));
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
        assert_eq!(live_presentation(ctx), expected_presentation(&swapchain));
        frames.destroy(ctx);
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
        if frames.draw(ctx, swapchain) {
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
    extent
}

/// A zero extent (what a minimised window reports; a virtual display has no window
/// manager to minimise it) creates nothing and is no error; a later recreate with the
/// window's size brings the images back and frames render again.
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
        [1, 0, 0, 0],
        "suspended: the surface alone"
    );
    assert_eq!(swapchain.raw(), vk::SwapchainKHR::null());
    assert_eq!(swapchain.extent(), vk::Extent2D::default());
    assert_eq!(swapchain.created_count(), created, "nothing was created");
    let next = frames.next;
    assert!(
        frames.draw(ctx, swapchain),
        "a suspended swapchain asks to be recreated"
    );
    assert_eq!(frames.next, next, "and nothing was submitted");

    swapchain
        .recreate(extent_of(window.inner_size()))
        .expect("recreate after suspension");
    assert!(!swapchain.is_suspended());
    assert_eq!(swapchain.extent(), extent_of(RESIZED));
    for _ in 0..10 {
        if frames.draw(ctx, swapchain) {
            swapchain
                .recreate(extent_of(window.inner_size()))
                .expect("recreate");
        }
    }
    println!("    zero extent: suspended without a swapchain; resumed and rendered 10 frames");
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
            let mut frames = Frames::new(ctx);
            for _ in 0..5 {
                if frames.draw(ctx, &mut swapchain) {
                    swapchain
                        .recreate(extent_of(window.inner_size()))
                        .expect("recreate");
                }
            }
            frames.destroy(ctx);
        }
        assert!("vsync".parse::<PresentMode>().is_err());
    });
}
