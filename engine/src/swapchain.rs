//! Presenting to windows: the display check, window surfaces, swapchains, present modes.
//!
//! The pieces, in the order an application meets them:
//! - [`create_event_loop`] (after [`check_display`]) opens the winit event loop, failing
//!   with [`EngineError::NoDisplay`] when there is no X server to talk to.
//! - [`crate::ContextDesc::with_display`] turns presentation on in the context.
//! - [`Surface`] wraps the `VkSurfaceKHR` of one winit window.
//! - [`Swapchain`] owns the swapchain, one view and one "render finished" semaphore per
//!   image, and is recreated on resize with [`Swapchain::recreate`].
//!
//! Ownership follows [`crate::resources`]: a surface holds the context's shared owner
//! and its window, a swapchain holds its surface, so drop order cannot destroy a parent
//! before its children, and the validation layer has no leak to report.
//!
//! A minimised window has a zero extent, and no swapchain can be created for it:
//! [`Swapchain::recreate`] then destroys the old one and creates nothing, and the caller
//! should stop rendering and wait for events (`ControlFlow::Wait`) until a resize to a
//! non-zero size arrives, instead of spinning on acquire.

use crate::context::{Context, ObjectKind, Shared, FENCE_TIMEOUT};
use crate::error::{EngineError, Result};
use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;
use winit::error::EventLoopError;
use winit::event_loop::EventLoop;
use winit::window::Window;

/// Checks that a window system is reachable from the environment this process was
/// started in: this build of winit speaks X11 only, so `DISPLAY` must be set.
///
/// Call it before creating a winit event loop: winit allows one creation attempt per
/// process, even a failed one. [`create_event_loop`] calls it for you.
pub fn check_display() -> Result<()> {
    let var = |name| std::env::var(name).ok();
    match display_problem(var("DISPLAY").as_deref(), var("WAYLAND_DISPLAY").as_deref()) {
        Some(problem) => Err(EngineError::NoDisplay(problem)),
        None => Ok(()),
    }
}

/// Why the values of `DISPLAY` and `WAYLAND_DISPLAY` leave no display for an X11-only
/// winit (empty values count as unset, as winit counts them), or `None` if there is one.
fn display_problem(display: Option<&str>, wayland: Option<&str>) -> Option<String> {
    let set = |v: Option<&str>| v.is_some_and(|v| !v.is_empty());
    if set(display) {
        None
    } else if set(wayland) {
        Some(
            "WAYLAND_DISPLAY is set but DISPLAY is not, and this build supports X11 only \
             (start XWayland, or run under `xvfb-run -a`)."
                .into(),
        )
    } else {
        Some(
            "neither DISPLAY nor WAYLAND_DISPLAY is set (run in a desktop session, or under \
             `xvfb-run -a`)."
                .into(),
        )
    }
}

/// Creates the winit event loop after [`check_display`]. Must be called on the main
/// thread, once per process (winit's rules).
///
/// Errors: [`EngineError::NoDisplay`] when `DISPLAY` is unset or its server cannot be
/// reached, [`EngineError::InvalidArgument`] on a second call.
pub fn create_event_loop() -> Result<EventLoop<()>> {
    check_display()?;
    EventLoop::new().map_err(|e| match e {
        EventLoopError::RecreationAttempt => EngineError::InvalidArgument(
            "a winit event loop was already created in this process, and winit allows one".into(),
        ),
        EventLoopError::Os(e) => {
            // winit's text is "os error at FILE:LINE: WHAT"; the location says nothing
            // to a user.
            let text = e.to_string();
            let what = text
                .split_once(": ")
                .map_or(text.as_str(), |(_, what)| what);
            let display = std::env::var("DISPLAY").unwrap_or_default();
            EngineError::NoDisplay(format!(
                "cannot connect to the X server at DISPLAY={display} ({what})."
            ))
        }
        EventLoopError::NotSupported(e) => EngineError::NoDisplay(format!("{e}.")),
        e => EngineError::Window(e.to_string()),
    })
}

/// The parts of a surface that swapchains keep alive.
struct SurfaceInner {
    shared: Arc<Shared>,
    loader: ash::khr::surface::Instance,
    raw: vk::SurfaceKHR,
    /// Held so the native window outlives the `VkSurfaceKHR` made from it.
    window: Arc<Window>,
}

impl Drop for SurfaceInner {
    fn drop(&mut self) {
        // SAFETY: the last swapchain made from this surface is gone (each holds an Arc of
        // this), and `shared` keeps the instance alive until after this call.
        unsafe { self.loader.destroy_surface(self.raw, None) };
        self.shared.count_destroyed(ObjectKind::Surface);
    }
}

/// The `VkSurfaceKHR` of one winit window, destroyed on drop (after every swapchain made
/// from it, which keep it alive).
pub struct Surface {
    inner: Arc<SurfaceInner>,
}

impl Surface {
    /// Creates the surface of `window` and checks that [`Context::queue`] can present to
    /// it. The context must have been created with [`crate::ContextDesc::display`] for
    /// the window's display; otherwise, and when the queue cannot present, this fails
    /// with [`EngineError::SurfaceUnsupported`].
    pub fn new(ctx: &Context, window: Arc<Window>) -> Result<Self> {
        let shared = ctx.shared().clone();
        let presentation = shared.presentation.as_ref().ok_or_else(no_presentation)?;
        let display = window
            .display_handle()
            .map_err(|e| EngineError::Window(format!("the window has no display handle ({e})")))?
            .as_raw();
        let window_handle = window
            .window_handle()
            .map_err(|e| EngineError::Window(format!("the window has no window handle ({e})")))?
            .as_raw();
        // Creating a surface through an extension that was not enabled would call a
        // missing function; refuse instead.
        let needed = ash_window::enumerate_required_extensions(display).map_err(|_| {
            EngineError::SurfaceUnsupported {
                reason: format!("Vulkan has no surface extension for this display ({display:?})"),
            }
        })?;
        for &ptr in needed {
            // SAFETY: ash-window returns pointers to ash's static, NUL-terminated names.
            let name = unsafe { std::ffi::CStr::from_ptr(ptr) };
            if !presentation.instance_extensions.contains(&name) {
                return Err(EngineError::SurfaceUnsupported {
                    reason: format!(
                        "the context was created for another display: {} is not enabled",
                        name.to_string_lossy()
                    ),
                });
            }
        }
        // SAFETY: the extensions for this display are enabled (checked above); `window`
        // is kept in the result, so the native window outlives the surface.
        let raw = unsafe {
            ash_window::create_surface(
                &shared.entry,
                &shared.instance,
                display,
                window_handle,
                None,
            )
        }
        .map_err(EngineError::vk("vkCreateSurfaceKHR"))?;
        shared.count_created(ObjectKind::Surface);
        let loader = presentation.surface.clone();
        let surface = Self {
            inner: Arc::new(SurfaceInner {
                loader,
                shared,
                raw,
                window,
            }),
        };
        if !ctx.queue_supports_present(&surface)? {
            return Err(EngineError::SurfaceUnsupported {
                reason: format!(
                    "queue family {} of {} cannot present to this window",
                    ctx.queue_family,
                    ctx.info().name
                ),
            });
        }
        Ok(surface)
    }

    /// The raw handle.
    pub fn raw(&self) -> vk::SurfaceKHR {
        self.inner.raw
    }

    /// The window this surface shows.
    pub fn window(&self) -> &Arc<Window> {
        &self.inner.window
    }

    /// Whether this surface was made with the context that owns `shared`.
    pub(crate) fn belongs_to(&self, shared: &Arc<Shared>) -> bool {
        Arc::ptr_eq(&self.inner.shared, shared)
    }
}

fn no_presentation() -> EngineError {
    EngineError::SurfaceUnsupported {
        reason: "the context was created without ContextDesc::display, so it has no surface \
                 extensions"
            .into(),
    }
}

/// How presented images reach the screen (`--present-mode fifo|mailbox|immediate`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PresentMode {
    /// Wait for vertical blank, queueing images: no tearing; always supported.
    #[default]
    Fifo,
    /// Wait for vertical blank, replacing the queued image: no tearing, low latency.
    Mailbox,
    /// Show at once: lowest latency, may tear.
    Immediate,
}

impl PresentMode {
    /// Every mode, in the order of the command-line help.
    pub const ALL: [PresentMode; 3] = [Self::Fifo, Self::Mailbox, Self::Immediate];

    /// The command-line spelling: `fifo`, `mailbox` or `immediate`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Fifo => "fifo",
            Self::Mailbox => "mailbox",
            Self::Immediate => "immediate",
        }
    }

    /// The Vulkan value.
    pub fn to_vk(self) -> vk::PresentModeKHR {
        match self {
            Self::Fifo => vk::PresentModeKHR::FIFO,
            Self::Mailbox => vk::PresentModeKHR::MAILBOX,
            Self::Immediate => vk::PresentModeKHR::IMMEDIATE,
        }
    }
}

impl fmt::Display for PresentMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PresentMode {
    type Err = EngineError;

    /// Parses `fifo`, `mailbox` or `immediate`, ignoring case.
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                EngineError::InvalidArgument(format!(
                    "unknown present mode '{s}' (expected fifo, mailbox or immediate)"
                ))
            })
    }
}

/// The mode to use for `requested` on a surface that supports `supported`: `requested`
/// itself when supported, else FIFO (which every surface supports) with a note saying so.
pub fn select_present_mode(
    requested: PresentMode,
    supported: &[vk::PresentModeKHR],
) -> (PresentMode, Option<String>) {
    if requested == PresentMode::Fifo || supported.contains(&requested.to_vk()) {
        return (requested, None);
    }
    let names: Vec<String> = supported
        .iter()
        .map(
            |&m| match PresentMode::ALL.into_iter().find(|p| p.to_vk() == m) {
                Some(p) => p.name().to_owned(),
                None => format!("{m:?}"),
            },
        )
        .collect();
    let note = format!(
        "present mode {requested} is not supported by this surface (supported: {}); using fifo",
        names.join(", ")
    );
    (PresentMode::Fifo, Some(note))
}

/// Whether `format` stores colour sRGB-encoded (the hardware encodes on write).
fn is_srgb(format: vk::Format) -> bool {
    matches!(
        format,
        vk::Format::B8G8R8A8_SRGB
            | vk::Format::R8G8B8A8_SRGB
            | vk::Format::A8B8G8R8_SRGB_PACK32
            | vk::Format::B8G8R8_SRGB
            | vk::Format::R8G8B8_SRGB
    )
}

/// `B8G8R8A8_SRGB` if offered, else the first sRGB format, else the first format.
fn choose_format(formats: &[vk::SurfaceFormatKHR]) -> Option<vk::SurfaceFormatKHR> {
    let nonlinear = |f: &&vk::SurfaceFormatKHR| f.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR;
    formats
        .iter()
        .filter(nonlinear)
        .find(|f| f.format == vk::Format::B8G8R8A8_SRGB)
        .or_else(|| formats.iter().filter(nonlinear).find(|f| is_srgb(f.format)))
        .or_else(|| formats.first())
        .copied()
}

/// The extent to create for a window of `wanted` pixels, or `None` for a zero extent (a
/// minimised window). Where the surface dictates its size (`currentExtent` set, as on
/// X11), that size wins: the swapchain must match it.
fn choose_extent(caps: &vk::SurfaceCapabilitiesKHR, wanted: vk::Extent2D) -> Option<vk::Extent2D> {
    let extent = if caps.current_extent.width != u32::MAX {
        caps.current_extent
    } else {
        vk::Extent2D {
            width: wanted
                .width
                .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
            height: wanted
                .height
                .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
        }
    };
    let zero = |e: vk::Extent2D| e.width == 0 || e.height == 0;
    (!zero(wanted) && !zero(extent)).then_some(extent)
}

/// One more image than the minimum (so acquire need not wait on the presentation
/// engine), within the maximum (0 means no maximum).
fn choose_image_count(caps: &vk::SurfaceCapabilitiesKHR) -> u32 {
    let wanted = caps.min_image_count + 1;
    if caps.max_image_count == 0 {
        wanted
    } else {
        wanted.min(caps.max_image_count)
    }
}

/// Opaque if the surface allows it, else whatever it supports first.
fn choose_composite_alpha(supported: vk::CompositeAlphaFlagsKHR) -> vk::CompositeAlphaFlagsKHR {
    [
        vk::CompositeAlphaFlagsKHR::OPAQUE,
        vk::CompositeAlphaFlagsKHR::INHERIT,
        vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
        vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
    ]
    .into_iter()
    .find(|&a| supported.contains(a))
    .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE)
}

/// Usage of swapchain images: rendered to, or cleared and copied into.
const IMAGE_USAGE: vk::ImageUsageFlags = vk::ImageUsageFlags::from_raw(
    vk::ImageUsageFlags::COLOR_ATTACHMENT.as_raw() | vk::ImageUsageFlags::TRANSFER_DST.as_raw(),
);

/// An image acquired with [`Swapchain::acquire`], to render and then present.
#[derive(Debug, Clone, Copy)]
pub struct AcquiredImage {
    /// Its index, for [`Swapchain::present`].
    pub index: u32,
    /// The image (owned by the swapchain).
    pub image: vk::Image,
    /// Its colour view.
    pub view: vk::ImageView,
    /// The swapchain's extent.
    pub extent: vk::Extent2D,
    /// The swapchain's format.
    pub format: vk::Format,
    /// Signal this in the submission that renders the image; present waits on it. One
    /// per image: by the time an image is acquired again, its previous present has
    /// finished waiting, so the semaphore is free to signal again.
    pub render_finished: vk::Semaphore,
    /// The swapchain still works but no longer matches the surface: present this image,
    /// then recreate.
    pub suboptimal: bool,
}

/// What [`Swapchain::acquire`] got.
#[derive(Debug, Clone, Copy)]
pub enum Acquire {
    /// An image to render.
    Image(AcquiredImage),
    /// The swapchain no longer matches the surface (or has no images, after a zero-extent
    /// recreate): nothing was acquired or signalled; recreate it.
    OutOfDate,
}

/// What [`Swapchain::present`] reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PresentOutcome {
    /// Queued for presentation.
    Presented,
    /// Queued, but the swapchain no longer matches the surface: recreate it.
    Suboptimal,
    /// Not shown: the swapchain no longer matches the surface; recreate it.
    OutOfDate,
}

/// One swapchain image with what the engine adds to it.
struct ChainImage {
    image: vk::Image,
    view: vk::ImageView,
    render_finished: vk::Semaphore,
}

/// One `VkSwapchainKHR` with its images' views and semaphores.
struct Chain {
    raw: vk::SwapchainKHR,
    images: Vec<ChainImage>,
}

impl Chain {
    /// Destroys the views, the semaphores, then the swapchain.
    ///
    /// # Safety
    /// Nothing may still use them: the device is idle.
    unsafe fn destroy(self, shared: &Shared, loader: &ash::khr::swapchain::Device) {
        // SAFETY: the caller guarantees that nothing uses these objects any more.
        unsafe {
            destroy_image_objects(shared, &self.images);
            loader.destroy_swapchain(self.raw, None);
        }
        shared.count_destroyed(ObjectKind::Swapchain);
    }
}

/// Destroys the views and semaphores the engine made for swapchain images.
///
/// # Safety
/// Nothing may still use them.
unsafe fn destroy_image_objects(shared: &Shared, images: &[ChainImage]) {
    for image in images {
        // SAFETY: the caller guarantees they are unused.
        unsafe {
            shared.device.destroy_image_view(image.view, None);
            shared.device.destroy_semaphore(image.render_finished, None);
        }
        shared.count_destroyed(ObjectKind::ImageView);
        shared.count_destroyed(ObjectKind::Semaphore);
    }
}

/// A swapchain for one [`Surface`]: images, one view and one "render finished" semaphore
/// per image. Destroyed on drop (views, semaphores, swapchain, then the surface if this
/// held its last reference).
pub struct Swapchain {
    shared: Arc<Shared>,
    loader: ash::khr::swapchain::Device,
    /// `None` while the extent is zero (a minimised window).
    chain: Option<Chain>,
    extent: vk::Extent2D,
    format: vk::SurfaceFormatKHR,
    requested: PresentMode,
    present_mode: PresentMode,
    note: Option<String>,
    created: u64,
    /// The images' usage: [`IMAGE_USAGE`], plus TRANSFER_SRC where the surface allows it
    /// (a screenshot copies from the image).
    usage: vk::ImageUsageFlags,
    /// Declared last: the surface must outlive the swapchain (fields drop in order, after
    /// `Drop::drop` destroyed the chain).
    surface: Arc<SurfaceInner>,
}

impl Swapchain {
    /// Whether `acquired` is an image of this swapchain as it is now (not of an older,
    /// recreated one).
    pub fn owns(&self, acquired: &AcquiredImage) -> bool {
        self.chain.as_ref().is_some_and(|c| {
            c.images
                .get(acquired.index as usize)
                .is_some_and(|i| i.image == acquired.image && i.view == acquired.view)
        })
    }

    /// Usage flags of the swapchain's images: colour attachment and transfer
    /// destination always, transfer source where the surface supports it (see
    /// [`Swapchain::can_copy_from`]).
    pub fn image_usage(&self) -> vk::ImageUsageFlags {
        self.usage
    }

    /// Whether the images can be copied from (a screenshot of the presented frame).
    pub fn can_copy_from(&self) -> bool {
        self.usage.contains(vk::ImageUsageFlags::TRANSFER_SRC)
    }

    /// Creates a swapchain of `extent` (use the window's inner size) presenting with
    /// `mode`, or FIFO when the surface does not support it (see
    /// [`Swapchain::fallback_note`]). A zero extent creates no images yet (see
    /// [`Swapchain::recreate`]).
    pub fn new(
        ctx: &Context,
        surface: &Surface,
        extent: vk::Extent2D,
        mode: PresentMode,
    ) -> Result<Self> {
        if !surface.belongs_to(ctx.shared()) {
            return Err(EngineError::InvalidArgument(
                "the surface was created with another context".into(),
            ));
        }
        let shared = ctx.shared().clone();
        let loader = shared
            .presentation
            .as_ref()
            .ok_or_else(no_presentation)?
            .swapchain
            .clone();
        let mut swapchain = Self {
            shared,
            loader,
            chain: None,
            extent: vk::Extent2D::default(),
            format: vk::SurfaceFormatKHR::default(),
            requested: mode,
            present_mode: PresentMode::Fifo,
            note: None,
            created: 0,
            usage: IMAGE_USAGE,
            surface: surface.inner.clone(),
        };
        swapchain.rebuild(extent)?;
        Ok(swapchain)
    }

    /// Replaces the swapchain by one of `extent` (on resize, or after
    /// [`Acquire::OutOfDate`] / [`PresentOutcome::OutOfDate`] / suboptimal results).
    /// Waits for the device to be idle first, so no image, view or semaphore of the old
    /// swapchain is still in use, and passes the old one as `oldSwapchain`.
    ///
    /// With a zero width or height (a minimised window), the old swapchain is destroyed
    /// and nothing is created: [`Swapchain::is_suspended`] is then true and
    /// [`Swapchain::acquire`] answers [`Acquire::OutOfDate`]. Do not loop on that: wait
    /// for window events (`ControlFlow::Wait`) until a non-zero resize, then recreate.
    pub fn recreate(&mut self, extent: vk::Extent2D) -> Result<()> {
        {
            let _queue = self.shared.lock_queue();
            // SAFETY: waiting has no preconditions; it makes destroying the old objects
            // valid. The queue lock keeps other threads' submissions out meanwhile.
            unsafe { self.shared.device.device_wait_idle() }
                .map_err(EngineError::vk("vkDeviceWaitIdle"))?;
        }
        self.rebuild(extent)
    }

    /// Creates the new chain, then destroys the old one. The device is idle, or the old
    /// chain is `None`.
    fn rebuild(&mut self, wanted: vk::Extent2D) -> Result<()> {
        let caps = self.capabilities()?;
        let Some(extent) = choose_extent(&caps, wanted) else {
            self.retire();
            return Ok(());
        };
        let (surface, physical) = (&self.surface, self.shared.physical);
        // SAFETY: queries on a live surface of this instance.
        let (formats, modes) = unsafe {
            (
                (surface.loader).get_physical_device_surface_formats(physical, surface.raw),
                (surface.loader).get_physical_device_surface_present_modes(physical, surface.raw),
            )
        };
        let formats = formats.map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceFormatsKHR"))?;
        let modes = modes.map_err(EngineError::vk("vkGetPhysicalDeviceSurfacePresentModesKHR"))?;
        let format = choose_format(&formats).ok_or_else(|| EngineError::SurfaceUnsupported {
            reason: "the surface reports no formats".into(),
        })?;
        if !caps.supported_usage_flags.contains(IMAGE_USAGE) {
            return Err(EngineError::SurfaceUnsupported {
                reason: format!(
                    "swapchain images cannot be colour attachments and transfer destinations \
                     (supported usage: {:?})",
                    caps.supported_usage_flags
                ),
            });
        }
        let usage = IMAGE_USAGE | (caps.supported_usage_flags & vk::ImageUsageFlags::TRANSFER_SRC);
        let (mode, note) = select_present_mode(self.requested, &modes);
        let old = self
            .chain
            .as_ref()
            .map_or(vk::SwapchainKHR::null(), |c| c.raw);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface.raw)
            .min_image_count(choose_image_count(&caps))
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(choose_composite_alpha(caps.supported_composite_alpha))
            .present_mode(mode.to_vk())
            .clipped(true)
            .old_swapchain(old);
        // SAFETY: valid create info for a live surface; `old` belongs to it.
        let created = unsafe { self.loader.create_swapchain(&info, None) };
        // The old swapchain is retired by the call even when it fails: destroy it either way.
        self.retire();
        let raw = created.map_err(EngineError::vk("vkCreateSwapchainKHR"))?;
        self.shared.count_created(ObjectKind::Swapchain);
        self.created += 1;
        self.usage = usage;
        self.shared
            .set_name(raw, &format!("swapchain #{}", self.created));
        let images = self.chain_images(raw, format.format).inspect_err(|_| {
            // SAFETY: just created and never used.
            unsafe { self.loader.destroy_swapchain(raw, None) };
            self.shared.count_destroyed(ObjectKind::Swapchain);
        })?;
        self.chain = Some(Chain { raw, images });
        self.extent = extent;
        self.format = format;
        self.present_mode = mode;
        self.note = note;
        Ok(())
    }

    /// The images of `raw` with a view and a semaphore each; on failure destroys the
    /// views and semaphores it made.
    fn chain_images(&self, raw: vk::SwapchainKHR, format: vk::Format) -> Result<Vec<ChainImage>> {
        // SAFETY: query on a live swapchain.
        let images = unsafe { self.loader.get_swapchain_images(raw) }
            .map_err(EngineError::vk("vkGetSwapchainImagesKHR"))?;
        let mut made = Vec::with_capacity(images.len());
        for (i, &image) in images.iter().enumerate() {
            match self.image_objects(i, image, format) {
                Ok(entry) => made.push(entry),
                Err(e) => {
                    // SAFETY: the objects made so far were never used.
                    unsafe { destroy_image_objects(&self.shared, &made) };
                    return Err(e);
                }
            }
        }
        Ok(made)
    }

    /// Names image `i` and creates its view and "render finished" semaphore.
    fn image_objects(&self, i: usize, image: vk::Image, format: vk::Format) -> Result<ChainImage> {
        let device = &self.shared.device;
        self.shared.set_name(image, &format!("swapchain image {i}"));
        let info = vk::ImageViewCreateInfo::default()
            .image(image)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(format)
            .subresource_range(COLOR_RANGE);
        // SAFETY: a swapchain image of this device, with a matching format.
        let view = unsafe { device.create_image_view(&info, None) }
            .map_err(EngineError::vk("vkCreateImageView"))?;
        self.shared.count_created(ObjectKind::ImageView);
        self.shared
            .set_name(view, &format!("swapchain image {i} view"));
        // SAFETY: default create info (a binary semaphore).
        let semaphore =
            unsafe { device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) };
        let render_finished = match semaphore {
            Ok(s) => s,
            Err(e) => {
                // SAFETY: the view was never used.
                unsafe { device.destroy_image_view(view, None) };
                self.shared.count_destroyed(ObjectKind::ImageView);
                return Err(EngineError::vk("vkCreateSemaphore")(e));
            }
        };
        self.shared.count_created(ObjectKind::Semaphore);
        self.shared.set_name(
            render_finished,
            &format!("swapchain image {i} render finished"),
        );
        Ok(ChainImage {
            image,
            view,
            render_finished,
        })
    }

    /// Destroys the current chain, if any, leaving a zero extent. Callers made the device
    /// idle (or never used it).
    fn retire(&mut self) {
        self.extent = vk::Extent2D::default();
        if let Some(chain) = self.chain.take() {
            // SAFETY: the device is idle (recreate waited, Drop waits), so nothing uses it.
            unsafe { chain.destroy(&self.shared, &self.loader) };
        }
    }

    fn capabilities(&self) -> Result<vk::SurfaceCapabilitiesKHR> {
        // SAFETY: query on a live surface of this instance.
        unsafe {
            self.surface
                .loader
                .get_physical_device_surface_capabilities(self.shared.physical, self.surface.raw)
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR"))
    }

    /// Acquires the next image, with `signal` (an unsignalled binary semaphore) signalled
    /// when it is ready: wait on it before writing the image. Returns
    /// [`Acquire::OutOfDate`] when the swapchain must be recreated (nothing is signalled
    /// then), and [`EngineError::Timeout`] if no image comes within 60 s.
    pub fn acquire(&mut self, signal: vk::Semaphore) -> Result<Acquire> {
        if signal == vk::Semaphore::null() {
            return Err(EngineError::InvalidArgument(
                "acquire needs a semaphore to signal".into(),
            ));
        }
        let Some(chain) = &self.chain else {
            return Ok(Acquire::OutOfDate);
        };
        let timeout = FENCE_TIMEOUT.as_nanos() as u64;
        // SAFETY: a live swapchain; the caller hands an unsignalled semaphore of this device.
        let result = unsafe {
            self.loader
                .acquire_next_image(chain.raw, timeout, signal, vk::Fence::null())
        };
        let (index, suboptimal) = match result {
            Ok(acquired) => acquired,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => return Ok(Acquire::OutOfDate),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => {
                return Err(EngineError::Timeout {
                    what: "vkAcquireNextImageKHR (no swapchain image became available)".into(),
                    timeout_ms: FENCE_TIMEOUT.as_millis() as u64,
                })
            }
            Err(e) => return Err(EngineError::vk("vkAcquireNextImageKHR")(e)),
        };
        let image = chain.images.get(index as usize).ok_or_else(|| {
            EngineError::InvalidArgument(format!("the driver acquired image {index}, out of range"))
        })?;
        Ok(Acquire::Image(AcquiredImage {
            index,
            image: image.image,
            view: image.view,
            extent: self.extent,
            format: self.format.format,
            render_finished: image.render_finished,
            suboptimal,
        }))
    }

    /// Queues image `index` for presentation on `queue` once `wait` (normally the
    /// image's [`AcquiredImage::render_finished`]) is signalled.
    pub fn present(
        &mut self,
        queue: vk::Queue,
        index: u32,
        wait: vk::Semaphore,
    ) -> Result<PresentOutcome> {
        let chain = self.chain.as_ref().ok_or_else(|| {
            EngineError::InvalidArgument(
                "present on a swapchain without images (recreated with a zero extent)".into(),
            )
        })?;
        if index as usize >= chain.images.len() {
            return Err(EngineError::InvalidArgument(format!(
                "present of image {index}, but the swapchain has {}",
                chain.images.len()
            )));
        }
        let waits = [wait];
        let waits: &[vk::Semaphore] = if wait == vk::Semaphore::null() {
            &[]
        } else {
            &waits
        };
        let swapchains = [chain.raw];
        let indices = [index];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        let _queue = self.shared.lock_queue();
        // SAFETY: the image index is in range; the caller acquired it and submitted the
        // work that signals `wait`; the queue lock is held.
        match unsafe { self.loader.queue_present(queue, &info) } {
            Ok(false) => Ok(PresentOutcome::Presented),
            Ok(true) => Ok(PresentOutcome::Suboptimal),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(PresentOutcome::OutOfDate),
            Err(e) => Err(EngineError::vk("vkQueuePresentKHR")(e)),
        }
    }

    /// The current extent (zero while suspended).
    pub fn extent(&self) -> vk::Extent2D {
        self.extent
    }

    /// The images' format.
    pub fn format(&self) -> vk::Format {
        self.format.format
    }

    /// The images' format with its colour space.
    pub fn surface_format(&self) -> vk::SurfaceFormatKHR {
        self.format
    }

    /// How many images the swapchain has (0 while suspended).
    pub fn image_count(&self) -> usize {
        self.chain.as_ref().map_or(0, |c| c.images.len())
    }

    /// The present mode in use: the requested one, or FIFO as a fallback.
    pub fn present_mode(&self) -> PresentMode {
        self.present_mode
    }

    /// The present mode asked for at creation.
    pub fn requested_present_mode(&self) -> PresentMode {
        self.requested
    }

    /// Why the present mode in use differs from the requested one, if it does.
    pub fn fallback_note(&self) -> Option<&str> {
        self.note.as_deref()
    }

    /// Whether there is no swapchain, after a zero-extent (minimised) create or recreate.
    pub fn is_suspended(&self) -> bool {
        self.chain.is_none()
    }

    /// The raw handle (null while suspended).
    pub fn raw(&self) -> vk::SwapchainKHR {
        self.chain
            .as_ref()
            .map_or(vk::SwapchainKHR::null(), |c| c.raw)
    }

    /// How many `VkSwapchainKHR` objects this wrapper has created, the first included.
    pub fn created_count(&self) -> u64 {
        self.created
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        {
            let _queue = self.shared.lock_queue();
            // SAFETY: waiting first means no submitted work or present still uses the
            // images, views or semaphores destroyed next.
            let _ = unsafe { self.shared.device.device_wait_idle() };
        }
        self.retire();
    }
}

/// The colour aspect, one mip, one layer: all of a swapchain image.
const COLOR_RANGE: vk::ImageSubresourceRange = vk::ImageSubresourceRange {
    aspect_mask: vk::ImageAspectFlags::COLOR,
    base_mip_level: 0,
    level_count: 1,
    base_array_layer: 0,
    layer_count: 1,
};

#[cfg(test)]
mod tests {
    use super::*;

    fn fmt(format: vk::Format) -> vk::SurfaceFormatKHR {
        vk::SurfaceFormatKHR {
            format,
            color_space: vk::ColorSpaceKHR::SRGB_NONLINEAR,
        }
    }

    #[test]
    fn present_modes_parse_case_insensitively_and_reject_others() {
        assert_eq!("fifo".parse::<PresentMode>().unwrap(), PresentMode::Fifo);
        assert_eq!(
            "Mailbox".parse::<PresentMode>().unwrap(),
            PresentMode::Mailbox
        );
        assert_eq!(
            " IMMEDIATE ".parse::<PresentMode>().unwrap(),
            PresentMode::Immediate
        );
        let e = "vsync".parse::<PresentMode>().unwrap_err().to_string();
        assert!(
            e.contains("'vsync'") && e.contains("fifo, mailbox or immediate"),
            "{e}"
        );
        for m in PresentMode::ALL {
            assert_eq!(m.to_string().parse::<PresentMode>().unwrap(), m);
        }
    }

    #[test]
    fn unsupported_present_mode_falls_back_to_fifo_with_a_note() {
        let supported = [vk::PresentModeKHR::FIFO, vk::PresentModeKHR::IMMEDIATE];
        assert_eq!(
            select_present_mode(PresentMode::Immediate, &supported),
            (PresentMode::Immediate, None)
        );
        let (mode, note) = select_present_mode(PresentMode::Mailbox, &supported);
        assert_eq!(mode, PresentMode::Fifo);
        let note = note.expect("a note");
        assert!(
            note.contains("mailbox") && note.contains("using fifo"),
            "{note}"
        );
        assert!(note.contains("fifo, immediate"), "{note}");
        assert_eq!(
            select_present_mode(PresentMode::Fifo, &[]),
            (PresentMode::Fifo, None)
        );
    }

    #[test]
    fn format_prefers_bgra_srgb_then_any_srgb_then_the_first() {
        use vk::Format as F;
        let pick = |fs: &[F]| choose_format(&fs.iter().map(|&f| fmt(f)).collect::<Vec<_>>());
        assert_eq!(
            pick(&[F::B8G8R8A8_UNORM, F::R8G8B8A8_SRGB, F::B8G8R8A8_SRGB])
                .unwrap()
                .format,
            F::B8G8R8A8_SRGB
        );
        assert_eq!(
            pick(&[F::B8G8R8A8_UNORM, F::R8G8B8A8_SRGB]).unwrap().format,
            F::R8G8B8A8_SRGB
        );
        assert_eq!(
            pick(&[F::A2B10G10R10_UNORM_PACK32, F::B8G8R8A8_UNORM])
                .unwrap()
                .format,
            F::A2B10G10R10_UNORM_PACK32
        );
        assert!(pick(&[]).is_none());
    }

    #[test]
    fn extent_follows_the_surface_and_zero_means_none() {
        let mut caps = vk::SurfaceCapabilitiesKHR {
            current_extent: vk::Extent2D {
                width: 300,
                height: 200,
            },
            min_image_extent: vk::Extent2D {
                width: 1,
                height: 1,
            },
            max_image_extent: vk::Extent2D {
                width: 4096,
                height: 4096,
            },
            ..Default::default()
        };
        let e = |width, height| vk::Extent2D { width, height };
        assert_eq!(choose_extent(&caps, e(640, 480)), Some(e(300, 200)));
        assert_eq!(choose_extent(&caps, e(0, 480)), None);
        caps.current_extent = e(u32::MAX, u32::MAX);
        assert_eq!(choose_extent(&caps, e(8000, 480)), Some(e(4096, 480)));
        caps.current_extent = e(0, 0);
        assert_eq!(choose_extent(&caps, e(640, 480)), None);
    }

    #[test]
    fn image_count_is_one_over_the_minimum_within_the_maximum() {
        let caps = |min_image_count, max_image_count| vk::SurfaceCapabilitiesKHR {
            min_image_count,
            max_image_count,
            ..Default::default()
        };
        assert_eq!(choose_image_count(&caps(2, 0)), 3);
        assert_eq!(choose_image_count(&caps(2, 8)), 3);
        assert_eq!(choose_image_count(&caps(3, 3)), 3);
    }

    #[test]
    fn missing_display_is_explained_in_one_sentence() {
        assert_eq!(display_problem(Some(":0"), None), None);
        let none = display_problem(None, None).unwrap();
        assert!(
            none.contains("neither DISPLAY nor WAYLAND_DISPLAY"),
            "{none}"
        );
        assert_eq!(display_problem(Some(""), Some("")), Some(none));
        let wayland = display_problem(None, Some("wayland-0")).unwrap();
        assert!(wayland.contains("X11 only"), "{wayland}");
        for text in [
            display_problem(None, None),
            display_problem(None, Some("w")),
        ] {
            let text = text.unwrap();
            assert_eq!(text.matches(". ").count(), 0, "one sentence: {text}");
            assert!(text.ends_with('.'), "{text}");
        }
    }
}
