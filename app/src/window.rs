//! The windowed viewer behind every drawing sample's `--window`: a winit 0.30 window, a
//! swapchain, an orbit camera (drag or A/D to rotate, wheel or W/S to zoom), P to pause,
//! F12 to write a screenshot PNG, Esc to quit, and the frame time in the title. It opens
//! on the headless image's view. Each frame imports the acquired swapchain image into
//! the sample's graph, renders through the same [`Renderer`] as headless runs and
//! presents.
//!
//! Resizing recreates the swapchain; so do `VK_ERROR_OUT_OF_DATE_KHR` and
//! `VK_SUBOPTIMAL_KHR`. A zero-extent window has no swapchain: the loop then sleeps until
//! the next window event instead of spinning.
//!
//! A window the window manager minimised is not zero-extent on X11: the window manager
//! unmaps it, winit 0.30 reports no event for that, and lavapipe's X11 surface keeps
//! reporting the window's size and presents `VK_SUCCESS` to the invisible window. So
//! before each frame the loop asks winit whether the window is minimised (EWMH
//! `_NET_WM_STATE_HIDDEN`, which the window manager sets), and while it is, renders
//! nothing and sleeps; the restore maps the window again, and the `Occluded(false)` event
//! that follows wakes the loop. (A window manager that restores a window without
//! clearing `_NET_WM_STATE_HIDDEN` leaves the loop paused: jwm does so when a client maps
//! the window itself, as `xdotool windowmap` does, but not on `_NET_ACTIVE_WINDOW`, the
//! taskbar's restore.)

use crate::frames::{FrameArgs, FrameLoop};
use crate::CommonArgs;
use engine::executor::Graph;
use engine::graph::{AccessType, ImageHandle, ResourceState};
use engine::renderer::{FrameSync, Renderer, ACQUIRE_WAIT_STAGE};
use engine::swapchain::{self, Acquire, PresentMode, PresentOutcome, Surface, Swapchain};
use engine::sync::Semaphore;
use engine::{glam, vk, Context};
use std::io::BufRead as _;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow};
use winit::keyboard::{Key, NamedKey};
use winit::raw_window_handle::{HasWindowHandle as _, RawWindowHandle};
use winit::window::{Window, WindowId};

/// Window options.
#[derive(Debug, Clone, clap::Args)]
pub struct WindowArgs {
    /// Render into a window (needs a display) instead of writing a PNG; with --frames N,
    /// close after N frames.
    #[arg(long)]
    pub window: bool,
    /// fifo, mailbox or immediate; an unsupported mode falls back to fifo, with a note.
    #[arg(long, value_name = "MODE", default_value = "fifo", value_parser = parse_present_mode)]
    pub present_mode: PresentMode,
    /// Test aid: before frame N, resize the window to WxH (`N:WxH`).
    #[arg(long, value_name = "N:WxH", hide = true, value_parser = parse_resize)]
    pub resize_at: Option<(u64, u32, u32)>,
    /// Start with the camera of the headless image (what `--out` renders at the same
    /// size): the default. The first drag, wheel turn or WASD key switches to the orbit
    /// camera. Kept so that scripts naming it still run.
    #[arg(long, conflicts_with = "orbit_view")]
    pub headless_view: bool,
    /// Start with the orbit camera's default view instead of the headless image's.
    #[arg(long)]
    pub orbit_view: bool,
    /// Where F12 writes its screenshots (`SAMPLE-frameN.png`, N the frame's index from
    /// 0).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub screenshot_dir: std::path::PathBuf,
    /// Test aid: take a screenshot of frame N (from 0) as F12 does.
    #[arg(long, value_name = "N", hide = true)]
    pub screenshot_at: Option<u64>,
    /// Test aid: before frame N, stop rendering, print `hold: before frame N, window
    /// 0xID, WxH` and go on after a line on standard input (or its end). Repeatable.
    #[arg(long, value_name = "N", hide = true)]
    pub hold_at: Vec<u64>,
    /// Test aid: before frame N, simulate a minimise: a zero-extent swapchain for
    /// 500 ms (a real minimise on X11 keeps the extent; see the module docs).
    #[arg(long, value_name = "N", hide = true)]
    pub simulate_minimise_at: Option<u64>,
}

fn parse_resize(s: &str) -> Result<(u64, u32, u32), String> {
    let err = || format!("{s:?}: expected N:WxH, e.g. 100:400x288");
    let (n, size) = s.split_once(':').ok_or_else(err)?;
    let (w, h) = size.split_once('x').ok_or_else(err)?;
    match (n.parse(), w.parse(), h.parse()) {
        (Ok(n), Ok(w), Ok(h)) if w > 0 && h > 0 => Ok((n, w, h)),
        _ => Err(err()),
    }
}

/// The X11 window id of `window` (what `xwd -id` and `xdotool` take).
fn x11_window_id(window: &Window) -> anyhow::Result<u64> {
    match window.window_handle()?.as_raw() {
        RawWindowHandle::Xlib(h) => Ok(h.window),
        RawWindowHandle::Xcb(h) => Ok(u64::from(h.window.get())),
        other => anyhow::bail!("not an X11 window: {other:?}"),
    }
}

/// CPU time used since `cpu0` (a [`cpu_time`] reading), as "N ms" or "n/a".
fn cpu_since(cpu0: Option<std::time::Duration>) -> String {
    match (cpu0, cpu_time()) {
        (Some(a), Some(b)) => format!("{} ms", b.saturating_sub(a).as_millis()),
        _ => "n/a".into(),
    }
}

/// CPU time this process has used (user + system), from `/proc/self/stat`.
fn cpu_time() -> Option<std::time::Duration> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: u64 = f.get(11)?.parse::<u64>().ok()? + f.get(12)?.parse::<u64>().ok()?;
    // Linux reports clock ticks of 1/100 s (USER_HZ) on every architecture we run on.
    Some(std::time::Duration::from_millis(ticks * 10))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default camera shows the world as the headless frames do: world x right,
    /// world -y up (Vulkan clip space is y-down), the origin in the centre.
    #[test]
    fn default_camera_keeps_the_headless_orientation() {
        let m = OrbitCamera::default().view_proj(1.0);
        let ndc = |p: glam::Vec3| {
            let c = m * p.extend(1.0);
            (c.x / c.w, c.y / c.w)
        };
        let (cx, cy) = ndc(glam::Vec3::ZERO);
        assert!(cx.abs() < 1e-6 && cy.abs() < 1e-6);
        let (rx, _) = ndc(glam::Vec3::X);
        assert!(rx > 0.1, "world +x is to the right: {rx}");
        let (_, ty) = ndc(glam::Vec3::NEG_Y);
        assert!(ty < -0.1, "world -y is at the top (negative clip y): {ty}");
    }

    #[test]
    fn drag_and_zoom_stay_in_range() {
        let mut c = OrbitCamera::default();
        c.drag(0.0, 1e6);
        assert!(c.pitch <= 89f32.to_radians());
        c.zoom(1e3);
        assert_eq!(c.distance, 0.5);
        c.zoom(-1e3);
        assert_eq!(c.distance, 50.0);
    }
}

fn parse_present_mode(s: &str) -> Result<PresentMode, String> {
    s.parse().map_err(|e: engine::EngineError| e.to_string())
}

/// A camera on a sphere around the origin, looking at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// Rotation about the vertical axis, radians.
    pub yaw: f32,
    /// Elevation, radians (kept inside ±89°).
    pub pitch: f32,
    /// Distance from the origin.
    pub distance: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            yaw: 0.0,
            pitch: 0.0,
            distance: 2.5,
        }
    }
}

impl OrbitCamera {
    /// Where the camera is, in world space.
    pub fn eye(&self) -> glam::Vec3 {
        glam::Vec3::new(
            self.distance * self.pitch.cos() * self.yaw.sin(),
            -self.distance * self.pitch.sin(),
            -self.distance * self.pitch.cos() * self.yaw.cos(),
        )
    }

    /// Rotates by a mouse drag of `(dx, dy)` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw += dx * 0.01;
        let limit = 89f32.to_radians();
        self.pitch = (self.pitch + dy * 0.01).clamp(-limit, limit);
    }

    /// Zooms by `steps` wheel notches (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(0.5, 50.0);
    }

    /// Projection times view, for a viewport of `aspect` (width / height), with Vulkan's
    /// clip conventions (y down, depth 0..1).
    pub fn view_proj(&self, aspect: f32) -> glam::Mat4 {
        let eye = self.eye();
        // World -y is up on screen, as in Vulkan's clip space (y down); glam's projection
        // maps view +y to clip +y, so flip it to land at the top of the image.
        let view = glam::Mat4::look_at_rh(eye, glam::Vec3::ZERO, glam::Vec3::NEG_Y);
        let proj = glam::Mat4::perspective_rh(45f32.to_radians(), aspect.max(1e-3), 0.05, 100.0);
        glam::Mat4::from_scale(glam::Vec3::new(1.0, -1.0, 1.0)) * proj * view
    }
}

/// What a sample draws in its window.
pub trait WindowScene {
    /// Declares one frame's passes into `graph`, drawing into `target` (the acquired
    /// swapchain image, `extent` pixels) as seen from `camera`, or from the headless
    /// image's camera when `None` (`--headless-view`, before the first drag).
    fn frame<'a>(
        &'a self,
        graph: &mut Graph<'a>,
        target: ImageHandle,
        extent: vk::Extent2D,
        camera: Option<&OrbitCamera>,
    ) -> anyhow::Result<()>;
}

/// Runs `sample` in a window: opens it (exit status 2 with one sentence when there is no
/// display), creates the context for it, builds the scene with `make` for the
/// swapchain's format, and renders until Esc, closing, or `--frames N` frames.
pub fn run_window<S: WindowScene>(
    sample: &str,
    common: &CommonArgs,
    window: &WindowArgs,
    frames: &FrameArgs,
    make: impl FnOnce(&Context, vk::Format) -> anyhow::Result<S>,
) -> ExitCode {
    let event_loop = match swapchain::check_display().and_then(|()| swapchain::create_event_loop())
    {
        Ok(l) => l,
        Err(e) => return crate::finish(Err(e.into()), None),
    };
    let stdin_closed = Arc::new(AtomicBool::new(false));
    if !window.hold_at.is_empty() {
        // Each line on standard input releases one hold; its end releases them all.
        let proxy = event_loop.create_proxy();
        let closed = stdin_closed.clone();
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                if line.is_err() || proxy.send_event(()).is_err() {
                    break;
                }
            }
            closed.store(true, Ordering::SeqCst);
            let _ = proxy.send_event(());
        });
    }
    let ctx = match common
        .context_desc(sample)
        .with_display(&event_loop)
        .and_then(|desc| Context::new(&desc))
    {
        Ok(ctx) => ctx,
        Err(e) => return crate::finish(Err(e.into()), None),
    };
    crate::print_device(&ctx);
    let counter = ctx.validation();
    let enabled = ctx.validation_enabled();
    let result = {
        let mut app = App {
            ctx: &ctx,
            sample: sample.to_owned(),
            present_mode: window.present_mode,
            frames: frames.clone(),
            size: (common.width, common.height),
            headless_view: !window.orbit_view,
            screenshot_dir: window.screenshot_dir.clone(),
            screenshot_at: window.screenshot_at,
            shoot: false,
            paused: false,
            resize_at: window.resize_at,
            simulate_minimise_at: window.simulate_minimise_at,
            suspended_since: None,
            hold_at: window.hold_at.clone(),
            holding: false,
            stdin_closed,
            minimised_since: None,
            presented: 0,
            limit: (frames.frames > 1 || frames.bench.is_some()).then(|| FrameLoop::new(frames)),
            make: Some(make),
            state: None,
            result: Ok(()),
        };
        let run = event_loop.run_app(&mut app);
        if let Some(v) = &app.state {
            let e = v.swapchain.extent();
            println!(
                "window: {} frames presented, swapchain created {} times, last extent {}x{}",
                app.presented,
                v.swapchain.created_count(),
                e.width,
                e.height
            );
        }
        let state = app.state.take();
        let finished = match (state, app.result) {
            (Some(mut s), Ok(())) => s.finish(&ctx),
            (_, r) => r,
        };
        run.map_err(anyhow::Error::from).and(finished)
    };
    drop(ctx);
    crate::finish(result, enabled.then(|| counter.counts()))
}

struct App<'c, S, F> {
    ctx: &'c Context,
    sample: String,
    present_mode: PresentMode,
    frames: FrameArgs,
    /// Counts frames (and gathers `--bench` figures) when a frame count was given.
    limit: Option<FrameLoop>,
    make: Option<F>,
    state: Option<Viewer<S>>,
    result: anyhow::Result<()>,
    /// The window's size at creation (`--width`, `--height`).
    size: (u32, u32),
    headless_view: bool,
    /// Where screenshots go, the frame a test asks one before, and whether F12 asked.
    screenshot_dir: std::path::PathBuf,
    screenshot_at: Option<u64>,
    shoot: bool,
    /// P: no frames are rendered until P again.
    paused: bool,
    resize_at: Option<(u64, u32, u32)>,
    simulate_minimise_at: Option<u64>,
    /// While a simulated minimise lasts: when it began and the CPU time then.
    suspended_since: Option<(Instant, Option<std::time::Duration>)>,
    /// Frames to hold before (`--hold-at`), whether a hold is on, and whether standard
    /// input ended (then nothing holds).
    hold_at: Vec<u64>,
    holding: bool,
    stdin_closed: Arc<AtomicBool>,
    /// While the window manager has the window minimised: since when, the CPU time then.
    minimised_since: Option<(Instant, Option<std::time::Duration>)>,
    presented: u64,
}

/// Everything that lives as long as the window. Field order is drop order: the renderer
/// (waits for its frames) before the semaphores, the swapchain and the surface.
struct Viewer<S> {
    renderer: Renderer,
    /// The host buffer a screenshot is copied into (kept for the next one).
    shot: Option<engine::resources::Buffer>,
    scene: S,
    acquire: Vec<Semaphore>,
    swapchain: Swapchain,
    window: Arc<Window>,
    camera: OrbitCamera,
    /// Whether frames still use the headless image's camera (`--headless-view`).
    headless: bool,
    drag_from: Option<(f64, f64)>,
    dragging: bool,
    frame_loop: FrameLoop,
    counted: bool,
    title_at: Instant,
    frame_ms: f64,
}

impl<S> Viewer<S> {
    fn finish(&mut self, ctx: &Context) -> anyhow::Result<()> {
        if self.counted {
            self.frame_loop.finish(ctx, &mut self.renderer)?;
        } else {
            self.renderer.wait_idle()?;
        }
        Ok(())
    }
}

impl<'c, S: WindowScene, F: FnOnce(&Context, vk::Format) -> anyhow::Result<S>> App<'c, S, F> {
    /// A key other than Esc: W/S zoom in and out, A/D orbit left and right (as a drag
    /// does), P pauses and resumes, F12 takes a screenshot of the next frame.
    fn key(&mut self, key: &Key) {
        let Some(v) = self.state.as_mut() else {
            return;
        };
        let mut moved = true;
        match key {
            Key::Named(NamedKey::F12) => {
                self.shoot = true;
                moved = false;
            }
            Key::Character(c) => match c.to_lowercase().as_str() {
                "w" => v.camera.zoom(1.0),
                "s" => v.camera.zoom(-1.0),
                "a" => v.camera.drag(-20.0, 0.0),
                "d" => v.camera.drag(20.0, 0.0),
                "p" => {
                    self.paused = !self.paused;
                    println!(
                        "window: {} at frame {}",
                        if self.paused { "paused" } else { "resumed" },
                        self.presented
                    );
                    moved = false;
                }
                _ => return,
            },
            _ => return,
        }
        if moved {
            v.headless = false;
        }
        if !self.paused || self.shoot {
            v.window.request_redraw();
        }
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> anyhow::Result<()> {
        let attrs = Window::default_attributes()
            .with_title(self.sample.clone())
            .with_inner_size(winit::dpi::PhysicalSize::new(self.size.0, self.size.1));
        let window = Arc::new(event_loop.create_window(attrs)?);
        let surface = Surface::new(self.ctx, window.clone())?;
        let size = window.inner_size();
        let extent = vk::Extent2D {
            width: size.width,
            height: size.height,
        };
        let swapchain = Swapchain::new(self.ctx, &surface, extent, self.present_mode)?;
        if let Some(note) = swapchain.fallback_note() {
            eprintln!("note: {note}");
        }
        let make = self
            .make
            .take()
            .ok_or_else(|| anyhow::anyhow!("scene built twice"))?;
        let scene = make(self.ctx, swapchain.format())?;
        let renderer = Renderer::new(self.ctx, self.frames.renderer_desc())?;
        let acquire = (0..renderer.frames_in_flight())
            .map(|i| Semaphore::new(self.ctx, &format!("acquire {i}")))
            .collect::<engine::Result<Vec<_>>>()?;
        let counted = self.limit.is_some();
        self.state = Some(Viewer {
            renderer,
            shot: None,
            scene,
            acquire,
            swapchain,
            window,
            camera: OrbitCamera::default(),
            headless: self.headless_view,
            drag_from: None,
            dragging: false,
            frame_loop: self
                .limit
                .take()
                .unwrap_or_else(|| FrameLoop::new(&self.frames)),
            counted,
            title_at: Instant::now(),
            frame_ms: 0.0,
        });
        Ok(())
    }

    /// One frame: acquire, record the scene into the swapchain image, submit, present.
    /// Returns whether the loop should stop (the frame count was reached).
    fn redraw(&mut self) -> anyhow::Result<bool> {
        let ctx = self.ctx;
        let Some(v) = self.state.as_mut() else {
            return Ok(false);
        };
        if self.holding {
            return Ok(false);
        }
        if let Some(i) = self.hold_at.iter().position(|&n| n == self.presented) {
            self.hold_at.swap_remove(i);
            if !self.stdin_closed.load(Ordering::SeqCst) {
                // Every frame's commands have run (and were handed to the presentation
                // engine) before the line goes out.
                v.renderer.wait_idle()?;
                let e = v.swapchain.extent();
                println!(
                    "hold: before frame {}, window {:#x}, {}x{}",
                    self.presented,
                    x11_window_id(&v.window)?,
                    e.width,
                    e.height
                );
                self.holding = true;
                return Ok(false);
            }
        }
        if v.counted && v.frame_loop.done() {
            return Ok(true);
        }
        // A real minimise (see the module docs): render nothing until restored.
        if v.window.is_minimized() == Some(true) {
            if self.minimised_since.is_none() {
                println!(
                    "window: minimised by the window manager before frame {}: rendering paused",
                    self.presented
                );
                self.minimised_since = Some((Instant::now(), cpu_time()));
            }
            return Ok(false);
        }
        if let Some((since, cpu0)) = self.minimised_since.take() {
            println!(
                "window: restored after {} ms minimised (cpu {}): rendering resumed at frame {}",
                since.elapsed().as_millis(),
                cpu_since(cpu0),
                self.presented
            );
        }
        if self.resize_at.is_some_and(|(n, _, _)| n == self.presented) {
            let (_, w, h) = self.resize_at.take().unwrap_or_default();
            let _ = v
                .window
                .request_inner_size(winit::dpi::PhysicalSize::new(w, h));
        }
        if self.simulate_minimise_at == Some(self.presented) {
            self.simulate_minimise_at = None;
            v.swapchain.recreate(vk::Extent2D::default())?;
            self.suspended_since = Some((Instant::now(), cpu_time()));
        }
        if v.swapchain.is_suspended() {
            return Ok(false); // minimised: wait for a resize event
        }
        // Paused: nothing is rendered, unless F12 asks for one frame.
        if self.paused && !self.shoot {
            return Ok(false);
        }
        let started = Instant::now();
        let slot = v.renderer.wait_next_slot()?;
        let sem = v.acquire[slot].raw;
        let image = match v.swapchain.acquire(sem)? {
            Acquire::Image(i) => i,
            Acquire::OutOfDate => {
                recreate(v)?;
                return Ok(false);
            }
        };
        if v.counted {
            v.frame_loop.next_frame(ctx);
        }
        // A screenshot copies the finished frame into a host buffer before it is
        // presented; the graph derives the barriers to and from the copy.
        let mut shoot =
            std::mem::take(&mut self.shoot) || self.screenshot_at == Some(self.presented);
        if shoot && !v.swapchain.can_copy_from() {
            println!("screenshot: not taken: this surface's images cannot be copied from");
            shoot = false;
        }
        let bytes = 4 * u64::from(image.extent.width) * u64::from(image.extent.height);
        if shoot && v.shot.as_ref().is_none_or(|b| b.size != bytes) {
            v.shot = None; // dropping waits for the frames that used it
            let usage = vk::BufferUsageFlags::TRANSFER_DST;
            v.shot = Some(engine::readback::host_buffer(
                ctx,
                "screenshot",
                bytes,
                usage,
            )?);
        }
        let mut graph = Graph::new();
        let target = graph.import_swapchain_image("swapchain", &v.swapchain, &image)?;
        let camera = (!v.headless).then_some(&v.camera);
        v.scene.frame(&mut graph, target, image.extent, camera)?;
        if let (true, Some(buffer)) = (shoot, v.shot.as_ref()) {
            let host = graph.import_buffer("screenshot", buffer, ResourceState::UNDEFINED);
            let last = graph.latest(target);
            let mut pass = graph.add_pass("screenshot");
            pass.read(last, AccessType::TransferSrc)?;
            pass.write_buffer(host, AccessType::TransferDst)?;
            // The host reads the buffer after the frame, which the graph cannot see.
            pass.side_effect();
            pass.record(move |cmd| cmd.copy_image_to_buffer(last, host.into(), 0));
        }
        let sync = FrameSync {
            wait: vec![(sem, ACQUIRE_WAIT_STAGE)],
            signal: vec![image.render_finished],
        };
        v.frame_loop
            .render_with(ctx, &mut v.renderer, graph, &sync)?;
        let outcome = v
            .swapchain
            .present(ctx.queue, image.index, image.render_finished)?;
        self.presented += 1;
        if shoot {
            v.renderer.wait_idle()?;
            // Named by the frame's index, as `--hold-at` counts.
            let path = self.screenshot_dir.join(format!(
                "{}-frame{}.png",
                self.sample,
                self.presented - 1
            ));
            let bgra = v
                .shot
                .as_ref()
                .and_then(|b| b.mapped())
                .ok_or_else(|| anyhow::anyhow!("the screenshot buffer is not mapped"))?;
            let e = image.extent;
            write_screenshot(&path, bgra, e.width, e.height, v.swapchain.format())?;
            println!(
                "screenshot: wrote {} ({}x{})",
                path.display(),
                e.width,
                e.height
            );
        }
        if image.suboptimal || outcome != PresentOutcome::Presented {
            recreate(v)?;
        }
        v.frame_ms = 0.9 * v.frame_ms + 0.1 * started.elapsed().as_secs_f64() * 1e3;
        if v.title_at.elapsed().as_secs_f64() > 0.25 {
            v.window
                .set_title(&format!("{} — {:.2} ms/frame", self.sample, v.frame_ms));
            v.title_at = Instant::now();
        }
        // A hold before the frame after the last one still holds.
        let hold_next = self.hold_at.contains(&self.presented);
        Ok(v.counted && v.frame_loop.done() && !hold_next)
    }
}

/// Writes a screenshot: `bytes` are the swapchain image's texels (BGRA or RGBA, 8 bits),
/// written as an RGBA PNG through [`crate::save_png`] (which never leaves a half-written
/// file).
fn write_screenshot(
    path: &std::path::Path,
    bytes: &[u8],
    width: u32,
    height: u32,
    format: vk::Format,
) -> anyhow::Result<()> {
    let bgra = matches!(
        format,
        vk::Format::B8G8R8A8_SRGB | vk::Format::B8G8R8A8_UNORM
    );
    let rgba: Vec<u8> = bytes
        .chunks_exact(4)
        .flat_map(|p| {
            if bgra {
                [p[2], p[1], p[0], p[3]]
            } else {
                [p[0], p[1], p[2], p[3]]
            }
        })
        .collect();
    crate::save_png(path, width, height, &rgba)
}

/// Recreates the swapchain at the window's current size (nothing at a zero size).
fn recreate<S>(v: &mut Viewer<S>) -> anyhow::Result<()> {
    let size = v.window.inner_size();
    v.swapchain.recreate(vk::Extent2D {
        width: size.width,
        height: size.height,
    })?;
    Ok(())
}

impl<S: WindowScene, F: FnOnce(&Context, vk::Format) -> anyhow::Result<S>> ApplicationHandler
    for App<'_, S, F>
{
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.state.is_some() {
            return;
        }
        if let Err(e) = self.open(event_loop) {
            self.result = Err(e);
            event_loop.exit();
            return;
        }
        event_loop.set_control_flow(ControlFlow::Wait);
        if let Some(v) = &self.state {
            v.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        // A simulated minimise: sleep in the event loop (no redraws) for 500 ms, then
        // report the CPU time it used and restore the swapchain.
        let Some((since, cpu0)) = self.suspended_since else {
            return;
        };
        let until = since + std::time::Duration::from_millis(500);
        if Instant::now() < until {
            event_loop.set_control_flow(ControlFlow::WaitUntil(until));
            return;
        }
        self.suspended_since = None;
        event_loop.set_control_flow(ControlFlow::Wait);
        println!(
            "simulated minimise (zero extent) for {} ms: cpu {}",
            since.elapsed().as_millis(),
            cpu_since(cpu0)
        );
        if let Some(v) = self.state.as_mut() {
            if let Err(e) = recreate(v) {
                self.result = Err(e);
                event_loop.exit();
                return;
            }
            v.window.request_redraw();
        }
    }

    /// A line on standard input (or its end): releases a `--hold-at` hold.
    fn user_event(&mut self, _: &ActiveEventLoop, (): ()) {
        if self.holding {
            self.holding = false;
            if let Some(v) = &self.state {
                v.window.request_redraw();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let outcome: anyhow::Result<bool> = match &event {
            WindowEvent::CloseRequested => Ok(true),
            WindowEvent::KeyboardInput { event: key, .. }
                if key.state == ElementState::Pressed
                    && key.logical_key == Key::Named(NamedKey::Escape) =>
            {
                Ok(true)
            }
            WindowEvent::KeyboardInput { event: key, .. } if key.state == ElementState::Pressed => {
                self.key(&key.logical_key);
                Ok(false)
            }
            WindowEvent::Resized(_) => match self.state.as_mut() {
                Some(v) => recreate(v).map(|()| {
                    v.window.request_redraw();
                    false
                }),
                None => Ok(false),
            },
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                if let Some(v) = self.state.as_mut() {
                    v.dragging = *state == ElementState::Pressed;
                    v.drag_from = None;
                }
                Ok(false)
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let Some(v) = self.state.as_mut().filter(|v| v.dragging) {
                    if let Some((x, y)) = v.drag_from {
                        v.camera
                            .drag((position.x - x) as f32, (position.y - y) as f32);
                        v.headless = false;
                    }
                    v.drag_from = Some((position.x, position.y));
                }
                Ok(false)
            }
            WindowEvent::MouseWheel { delta, .. } => {
                if let Some(v) = self.state.as_mut() {
                    let steps = match delta {
                        MouseScrollDelta::LineDelta(_, y) => *y,
                        MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                    };
                    v.camera.zoom(steps);
                    v.headless = false;
                }
                Ok(false)
            }
            // A restored window is mapped again, which winit reports as visible.
            WindowEvent::Occluded(false) | WindowEvent::Focused(true) => {
                if let Some(v) = self
                    .state
                    .as_ref()
                    .filter(|_| self.minimised_since.is_some())
                {
                    v.window.request_redraw();
                }
                Ok(false)
            }
            WindowEvent::RedrawRequested => self.redraw().inspect(|&stop| {
                let idle = self.holding || self.minimised_since.is_some() || self.paused;
                if !stop && !idle {
                    if let Some(v) = self.state.as_ref().filter(|v| !v.swapchain.is_suspended()) {
                        v.window.request_redraw();
                    }
                }
            }),
            _ => Ok(false),
        };
        match outcome {
            Ok(false) => {}
            Ok(true) => event_loop.exit(),
            Err(e) => {
                self.result = Err(e);
                event_loop.exit();
            }
        }
    }
}
