//! The Vulkan context: instance, device choice, queue, command pool, allocator.
//!
//! Everything lives in one [`Shared`] value behind an `Arc`. Resources hold a clone of
//! that `Arc`, so the device and instance can only be destroyed after the last buffer or
//! image is gone: the validation layer has nothing left to report as leaked.
//!
//! Every Vulkan object the engine creates or frees is counted, by [`ObjectKind`]
//! ([`Context::object_counts`]): the tests assert that steady frames create none (but
//! the descriptor sets they allocate from recycled pools) and that nothing is left alive
//! at teardown.
//!
//! Presentation is opt-in: with [`ContextDesc::display`] set, the instance gets the
//! surface extensions that display needs and the device `VK_KHR_swapchain`, so
//! [`crate::swapchain`] can draw into windows.

use crate::error::{EngineError, Result};
use crate::validation::{self, ValidationCounts, ValidationState};
use ash::ext::debug_utils;
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use raw_window_handle::{HasDisplayHandle, RawDisplayHandle};
use std::ffi::{c_char, CStr, CString};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// Environment variable that selects a device by name substring in tests.
pub const DEVICE_ENV: &str = "ENGINE_DEVICE";

/// Environment variable that turns synchronization validation off in
/// [`ContextDesc::for_tests`] when set to `off` (to show which tests depend on it).
pub const SYNC_VALIDATION_ENV: &str = "ENGINE_SYNC_VALIDATION";

/// The device-name substring that selects lavapipe (its devices are "llvmpipe (...)").
pub const LAVAPIPE_DEVICE: &str = "llvmpipe";

/// How long the engine waits on a fence before reporting a timeout.
pub const FENCE_TIMEOUT: Duration = Duration::from_secs(60);

/// What to ask of the validation layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Validation {
    /// No layer.
    Off,
    /// Use the layer (with synchronization validation) if installed; say so once if not.
    IfAvailable,
    /// Fail with [`EngineError::ValidationLayerMissing`] if the layer is not installed.
    Required,
}

/// Options for [`Context::new`].
#[derive(Debug, Clone)]
pub struct ContextDesc {
    /// Application name given to the driver.
    pub app_name: String,
    /// Validation layer policy.
    pub validation: Validation,
    /// Case-insensitive substring of the device name to pick; `None` picks by type.
    pub device_name: Option<String>,
    /// Whether the layer also runs synchronization validation (hazard detection). On by
    /// default; tests turn it off only to show that the hazard test depends on it.
    pub sync_validation: bool,
    /// The window system's display, to present to windows on it. `None` (the default)
    /// makes a headless context: no surface extensions, no `VK_KHR_swapchain`.
    pub display: Option<RawDisplayHandle>,
}

impl Default for ContextDesc {
    fn default() -> Self {
        Self {
            app_name: "engine".into(),
            validation: Validation::Off,
            device_name: None,
            sync_validation: true,
            display: None,
        }
    }
}

impl ContextDesc {
    /// The settings tests use: validation required, device from [`DEVICE_ENV`],
    /// synchronization validation on unless [`SYNC_VALIDATION_ENV`] is `off`.
    pub fn for_tests(app_name: &str) -> Self {
        Self {
            app_name: app_name.into(),
            validation: Validation::Required,
            device_name: std::env::var(DEVICE_ENV).ok().filter(|s| !s.is_empty()),
            sync_validation: std::env::var(SYNC_VALIDATION_ENV).as_deref() != Ok("off"),
            display: None,
        }
    }

    /// These settings with presentation to windows of `display` (a winit event loop, for
    /// instance) enabled. Fails with [`EngineError::NoDisplay`] if it has no handle.
    pub fn with_display(self, display: &impl HasDisplayHandle) -> Result<Self> {
        let handle = display
            .display_handle()
            .map_err(|e| EngineError::NoDisplay(format!("the display has no handle ({e})")))?;
        Ok(Self {
            display: Some(handle.as_raw()),
            ..self
        })
    }

    /// [`ContextDesc::for_tests`] on lavapipe whatever [`DEVICE_ENV`] says: for tests
    /// whose expected values were measured on lavapipe (check [`DeviceInfo::is_lavapipe`]
    /// on the result: the name filter alone does not prove the driver).
    pub fn for_lavapipe_tests(app_name: &str) -> Self {
        Self {
            device_name: Some(LAVAPIPE_DEVICE.into()),
            ..Self::for_tests(app_name)
        }
    }
}

/// Facts about the chosen physical device.
#[derive(Debug, Clone)]
pub struct DeviceInfo {
    /// `deviceName`.
    pub name: String,
    /// Discrete, integrated, virtual or CPU.
    pub device_type: vk::PhysicalDeviceType,
    /// Driver name and info, e.g. "llvmpipe (Mesa 22.3.6 (LLVM 15.0.6))".
    pub driver: String,
    /// `driverID` (`VK_DRIVER_ID_MESA_LLVMPIPE` for lavapipe).
    pub driver_id: vk::DriverId,
    /// Supported Vulkan version.
    pub api_version: u32,
    /// Device limits (sample counts, timestamp period, ...).
    pub limits: vk::PhysicalDeviceLimits,
    /// Whether `VK_EXT_line_rasterization` is enabled (bresenham / smooth lines).
    pub line_rasterization: bool,
    /// Which of its modes the device supports (and the engine enabled); all false
    /// without the extension.
    pub line_modes: LineModes,
    /// Whether the queue supports timestamps.
    pub timestamps: bool,
    /// The core features the device supports (`vkGetPhysicalDeviceFeatures`).
    pub features: vk::PhysicalDeviceFeatures,
}

/// The `VK_EXT_line_rasterization` modes a device supports: SwiftShader, for one, has no
/// smooth lines.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LineModes {
    /// `rectangularLines`.
    pub rectangular: bool,
    /// `bresenhamLines`.
    pub bresenham: bool,
    /// `smoothLines`.
    pub smooth: bool,
}

impl LineModes {
    /// Whether `mode` is supported, and the feature's name for messages.
    pub fn supports(&self, mode: vk::LineRasterizationModeEXT) -> (bool, &'static str) {
        use vk::LineRasterizationModeEXT as M;
        match mode {
            M::RECTANGULAR => (self.rectangular, "rectangularLines"),
            M::BRESENHAM => (self.bresenham, "bresenhamLines"),
            M::RECTANGULAR_SMOOTH => (self.smooth, "smoothLines"),
            // DEFAULT needs no feature.
            _ => (true, "none"),
        }
    }
}

impl DeviceInfo {
    /// Whether this is Mesa's lavapipe (by driver ID, not by name).
    pub fn is_lavapipe(&self) -> bool {
        self.driver_id == vk::DriverId::MESA_LLVMPIPE
    }
}

/// The owned Vulkan objects shared by the context and every resource.
pub struct Shared {
    pub(crate) entry: ash::Entry,
    pub(crate) instance: ash::Instance,
    messenger: Option<(debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    pub(crate) debug: Option<debug_utils::Device>,
    pub(crate) physical: vk::PhysicalDevice,
    pub(crate) device: ash::Device,
    allocator: ManuallyDrop<Mutex<Allocator>>,
    validation: Arc<ValidationState>,
    /// Vulkan objects and device memory the engine created (see [`ObjectCounts`]).
    counters: Counters,
    /// Serial of the newest submission, and the newest one known to have finished: while
    /// they differ, GPU work may still use any object, so dropping one waits first.
    submitted: AtomicU64,
    completed: AtomicU64,
    /// `VkQueue` needs external synchronisation: every submit, present and queue wait on
    /// the context's queue holds this lock, so they are safe from several threads.
    queue_lock: Mutex<()>,
    /// Present only when the context was created with a display.
    pub(crate) presentation: Option<Presentation>,
}

/// The kinds of Vulkan object the engine counts in [`ObjectCounts`].
///
/// Every `vkCreate*` and `vkAllocate*` the engine makes, and every matching destroy or
/// free, is counted under one of these, for the life of a [`Context`]. Not counted:
/// - the objects that live exactly as long as the context's shared owner and are made
///   once by [`Context::new`]: the instance, the device, the debug messenger and the
///   allocator itself (their destruction is the last thing that happens, after nothing
///   is left to read the counts);
/// - swapchain images, which the swapchain owns (their views are counted);
/// - device memory blocks that `gpu-allocator` makes inside
///   [`ObjectKind::Allocation`]s (the allocations are counted, with their bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ObjectKind {
    /// `VkBuffer`.
    Buffer,
    /// `VkImage` (not swapchain images).
    Image,
    /// `VkImageView`: default views, subviews, the renderer's views, swapchain image views.
    ImageView,
    /// A device memory allocation from the allocator (a sub-allocation or dedicated
    /// `vkAllocateMemory`), for a buffer, an image or a render graph heap.
    Allocation,
    /// `VkSampler`.
    Sampler,
    /// `VkDescriptorSetLayout`.
    DescriptorSetLayout,
    /// `VkDescriptorPool`.
    DescriptorPool,
    /// `VkDescriptorSet`: allocated from a pool, freed when its pool is reset or
    /// destroyed. Not part of [`ObjectCounts::objects_created`] (see there).
    DescriptorSet,
    /// `VkShaderModule` (made and destroyed while a pipeline is created).
    ShaderModule,
    /// `VkPipelineLayout`.
    PipelineLayout,
    /// `VkPipeline`, graphics or compute.
    Pipeline,
    /// `VkCommandPool`: the context's and each renderer frame slot's.
    CommandPool,
    /// `VkCommandBuffer`, freed one by one or with its pool.
    CommandBuffer,
    /// `VkFence`.
    Fence,
    /// `VkSemaphore`, the swapchain's "render finished" semaphores included.
    Semaphore,
    /// `VkQueryPool` (the renderer's timestamps).
    QueryPool,
    /// `VkSurfaceKHR`.
    Surface,
    /// `VkSwapchainKHR`.
    Swapchain,
}

/// How many [`ObjectKind`]s there are.
const KINDS: usize = 18;

impl ObjectKind {
    /// Every kind, in declaration order.
    pub const ALL: [ObjectKind; KINDS] = [
        Self::Buffer,
        Self::Image,
        Self::ImageView,
        Self::Allocation,
        Self::Sampler,
        Self::DescriptorSetLayout,
        Self::DescriptorPool,
        Self::DescriptorSet,
        Self::ShaderModule,
        Self::PipelineLayout,
        Self::Pipeline,
        Self::CommandPool,
        Self::CommandBuffer,
        Self::Fence,
        Self::Semaphore,
        Self::QueryPool,
        Self::Surface,
        Self::Swapchain,
    ];

    /// A short lower-case name, as the samples print it (`image view`, `pipeline`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Buffer => "buffer",
            Self::Image => "image",
            Self::ImageView => "image view",
            Self::Allocation => "allocation",
            Self::Sampler => "sampler",
            Self::DescriptorSetLayout => "descriptor set layout",
            Self::DescriptorPool => "descriptor pool",
            Self::DescriptorSet => "descriptor set",
            Self::ShaderModule => "shader module",
            Self::PipelineLayout => "pipeline layout",
            Self::Pipeline => "pipeline",
            Self::CommandPool => "command pool",
            Self::CommandBuffer => "command buffer",
            Self::Fence => "fence",
            Self::Semaphore => "semaphore",
            Self::QueryPool => "query pool",
            Self::Surface => "surface",
            Self::Swapchain => "swapchain",
        }
    }

    /// Whether [`ObjectCounts::objects_created`] and [`ObjectCounts::objects_destroyed`]
    /// include this kind: every kind but [`ObjectKind::DescriptorSet`].
    pub fn in_totals(self) -> bool {
        self != Self::DescriptorSet
    }
}

impl std::fmt::Display for ObjectKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Counts of what the engine created and destroyed, per [`ObjectKind`], for leak and
/// per-frame-allocation checks. Take one before and one after a stretch of frames:
/// [`ObjectCounts::created_since`] says what those frames created, kind by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ObjectCounts {
    /// Objects created so far, every kind but descriptor sets. A frame's descriptor sets
    /// are allocated from its slot's pools on every frame by design and freed together
    /// by `vkResetDescriptorPool` when the slot is reused; a new pool (counted) is
    /// needed only when they outgrow the old ones. Their own count is
    /// [`ObjectCounts::created`]`(`[`ObjectKind::DescriptorSet`]`)`.
    pub objects_created: u64,
    /// Of those, destroyed so far.
    pub objects_destroyed: u64,
    /// Device memory allocated so far, in bytes (blocks and dedicated allocations).
    pub bytes_allocated: u64,
    created: [u64; KINDS],
    destroyed: [u64; KINDS],
}

impl ObjectCounts {
    /// Objects alive now (every kind but descriptor sets; see [`ObjectCounts::live_of`]).
    pub fn live(&self) -> u64 {
        self.objects_created.saturating_sub(self.objects_destroyed)
    }

    /// Objects of `kind` created so far.
    pub fn created(&self, kind: ObjectKind) -> u64 {
        self.created[kind as usize]
    }

    /// Objects of `kind` destroyed (or freed) so far.
    pub fn destroyed(&self, kind: ObjectKind) -> u64 {
        self.destroyed[kind as usize]
    }

    /// Objects of `kind` alive now.
    pub fn live_of(&self, kind: ObjectKind) -> u64 {
        self.created(kind).saturating_sub(self.destroyed(kind))
    }

    /// The kinds with objects alive now and how many, in [`ObjectKind::ALL`] order
    /// (descriptor sets included).
    pub fn live_by_kind(&self) -> Vec<(ObjectKind, u64)> {
        ObjectKind::ALL
            .into_iter()
            .map(|k| (k, self.live_of(k)))
            .filter(|&(_, n)| n > 0)
            .collect()
    }

    /// The kinds created since `earlier` (counts of the same context) and how many of
    /// each, in [`ObjectKind::ALL`] order, descriptor sets included; empty if nothing was.
    pub fn created_since(&self, earlier: &ObjectCounts) -> Vec<(ObjectKind, u64)> {
        ObjectKind::ALL
            .into_iter()
            .map(|k| (k, self.created(k).saturating_sub(earlier.created(k))))
            .filter(|&(_, n)| n > 0)
            .collect()
    }

    /// Of the objects counted in the totals (every kind but descriptor sets), how many
    /// were created since `earlier`.
    pub fn objects_created_since(&self, earlier: &ObjectCounts) -> u64 {
        self.objects_created.saturating_sub(earlier.objects_created)
    }
}

/// `kind n, kind n, ...` for a by-kind list, or `none` for an empty one.
pub fn format_kinds(kinds: &[(ObjectKind, u64)]) -> String {
    if kinds.is_empty() {
        return "none".into();
    }
    kinds
        .iter()
        .map(|(k, n)| format!("{k} {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[derive(Default)]
struct Counters {
    created: [AtomicU64; KINDS],
    destroyed: [AtomicU64; KINDS],
    bytes: AtomicU64,
}

impl Counters {
    fn snapshot(&self) -> ObjectCounts {
        let load = |a: &[AtomicU64; KINDS]| a.each_ref().map(|c| c.load(Ordering::Relaxed));
        let (created, destroyed) = (load(&self.created), load(&self.destroyed));
        let total = |v: &[u64; KINDS]| {
            ObjectKind::ALL
                .iter()
                .filter(|k| k.in_totals())
                .map(|&k| v[k as usize])
                .sum()
        };
        ObjectCounts {
            objects_created: total(&created),
            objects_destroyed: total(&destroyed),
            bytes_allocated: self.bytes.load(Ordering::Relaxed),
            created,
            destroyed,
        }
    }
}

/// What a context created with [`ContextDesc::display`] adds: the enabled surface
/// extensions and their function tables.
pub(crate) struct Presentation {
    /// The instance extensions enabled for the display (`VK_KHR_surface` and the
    /// platform's), so surfaces for other window systems can be refused, not crash.
    pub(crate) instance_extensions: Vec<&'static CStr>,
    pub(crate) surface: ash::khr::surface::Instance,
    pub(crate) swapchain: ash::khr::swapchain::Device,
}

impl Shared {
    /// Records that `n` objects of `kind` were created.
    pub(crate) fn count_created_n(&self, kind: ObjectKind, n: u64) {
        self.counters.created[kind as usize].fetch_add(n, Ordering::Relaxed);
    }

    /// Records that an object of `kind` was created.
    pub(crate) fn count_created(&self, kind: ObjectKind) {
        self.count_created_n(kind, 1);
    }

    /// Records a device memory allocation of `bytes`.
    pub(crate) fn count_allocated(&self, bytes: u64) {
        self.count_created(ObjectKind::Allocation);
        self.counters.bytes.fetch_add(bytes, Ordering::Relaxed);
    }

    /// Records that `n` objects of `kind` were destroyed (or freed).
    pub(crate) fn count_destroyed_n(&self, kind: ObjectKind, n: u64) {
        self.counters.destroyed[kind as usize].fetch_add(n, Ordering::Relaxed);
    }

    /// Records that an object of `kind` was destroyed (or freed).
    pub(crate) fn count_destroyed(&self, kind: ObjectKind) {
        self.count_destroyed_n(kind, 1);
    }

    /// What the engine has created and destroyed so far.
    pub fn object_counts(&self) -> ObjectCounts {
        self.counters.snapshot()
    }

    /// Takes the queue lock (see the field's docs). Poisoning is ignored: the guarded
    /// state is the queue itself, which a panic elsewhere does not corrupt.
    pub(crate) fn lock_queue(&self) -> MutexGuard<'_, ()> {
        self.queue_lock.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// A new submission serial; call before submitting work that may outlive the call.
    pub(crate) fn next_submission(&self) -> u64 {
        self.submitted.fetch_add(1, Ordering::AcqRel) + 1
    }

    /// Records that the submission `serial` (and every earlier one) has finished.
    pub(crate) fn mark_completed(&self, serial: u64) {
        self.completed.fetch_max(serial, Ordering::AcqRel);
    }

    /// Waits for the device to go idle if a submission may still be running. Every owning
    /// wrapper calls this before destroying its object, so dropping an object that an
    /// in-flight frame uses is safe (it stalls instead of racing the GPU).
    pub(crate) fn wait_if_in_flight(&self) {
        let submitted = self.submitted.load(Ordering::Acquire);
        if self.completed.load(Ordering::Acquire) < submitted {
            let _queue = self.lock_queue();
            // SAFETY: waiting has no preconditions; the queue lock keeps other threads'
            // submissions out while the device drains.
            let _ = unsafe { self.device.device_wait_idle() };
            self.mark_completed(submitted);
        }
    }

    /// The logical device.
    pub fn device(&self) -> &ash::Device {
        &self.device
    }

    /// Locks the allocator. A poisoned lock still holds a consistent allocator (allocation
    /// calls do not panic midway), so poisoning is ignored.
    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Gives `handle` a debug name, shown by validation messages and RenderDoc.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(debug) = &self.debug else { return };
        let Ok(name) = CString::new(name) else { return };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device; naming has no other effect.
        let _ = unsafe { debug.set_debug_utils_object_name(&info) };
    }

    /// Opens a debug label region in `cmd`.
    pub fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let Some(debug) = &self.debug else { return };
        let Ok(name) = CString::new(name) else { return };
        let label = vk::DebugUtilsLabelEXT::default().label_name(&name);
        // SAFETY: cmd is in the recording state (caller contract of every record function).
        unsafe { debug.cmd_begin_debug_utils_label(cmd, &label) };
    }

    /// Closes the innermost debug label region in `cmd`.
    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(debug) = &self.debug {
            // SAFETY: paired with begin_label on the same recording command buffer.
            unsafe { debug.cmd_end_debug_utils_label(cmd) };
        }
    }
}

impl Drop for Shared {
    fn drop(&mut self) {
        // SAFETY: this is the last reference: every resource and the context are gone, so
        // nothing uses the allocator, device or instance any more. Order: allocator (frees
        // its device memory), device, messenger, instance.
        unsafe {
            let _ = self.device.device_wait_idle();
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.messenger.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
        let _ = &self.validation; // the messenger is gone; the counters may now go too
    }
}

/// The engine's Vulkan context. See the module docs for ownership.
pub struct Context {
    shared: Arc<Shared>,
    info: DeviceInfo,
    /// The graphics + compute + transfer queue.
    pub queue: vk::Queue,
    /// Family index of [`Context::queue`].
    pub queue_family: u32,
    /// Command pools need external synchronisation: allocation and freeing lock it.
    command_pool: Mutex<ContextPool>,
    validation_enabled: bool,
    validation_layer_version: Option<String>,
}

fn cstr_array(bytes: &[c_char]) -> String {
    // SAFETY: Vulkan fixed-size name arrays are NUL-terminated within their length.
    unsafe { CStr::from_ptr(bytes.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn type_rank(t: vk::PhysicalDeviceType) -> u32 {
    match t {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

impl Context {
    /// Creates the instance, picks a device and creates everything the engine needs.
    pub fn new(desc: &ContextDesc) -> Result<Self> {
        // SAFETY: loading the system loader library; its initialisation has no preconditions.
        let entry =
            unsafe { ash::Entry::load() }.map_err(|e| EngineError::LoaderMissing(e.to_string()))?;
        let validation = ValidationState::new();

        // SAFETY: plain enumeration queries on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .map_err(EngineError::vk("vkEnumerateInstanceLayerProperties"))?;
        let layer_version = layers
            .iter()
            .find(|l| l.layer_name_as_c_str() == Ok(validation::LAYER_NAME))
            .map(|l| {
                let v = l.spec_version;
                format!(
                    "{}.{}.{}",
                    vk::api_version_major(v),
                    vk::api_version_minor(v),
                    vk::api_version_patch(v)
                )
            });
        let have_layer = layer_version.is_some();
        let use_layer = match desc.validation {
            Validation::Off => false,
            Validation::IfAvailable if !have_layer => {
                eprintln!("note: validation layer not installed (package vulkan-validationlayers); running without it");
                false
            }
            Validation::IfAvailable => true,
            Validation::Required if !have_layer => return Err(EngineError::ValidationLayerMissing),
            Validation::Required => true,
        };

        // SAFETY: enumeration query.
        let inst_exts = unsafe { entry.enumerate_instance_extension_properties(None) }
            .map_err(EngineError::vk("vkEnumerateInstanceExtensionProperties"))?;
        let has_debug_utils = inst_exts
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(debug_utils::NAME));
        let mut extensions: Vec<*const c_char> = Vec::new();
        if has_debug_utils {
            extensions.push(debug_utils::NAME.as_ptr());
        }
        let surface_extensions = match desc.display {
            Some(display) => Self::surface_extensions(display, &inst_exts)?,
            None => Vec::new(),
        };
        extensions.extend(surface_extensions.iter().map(|e| e.as_ptr()));
        let mut layer_names: Vec<*const c_char> = Vec::new();
        if use_layer {
            layer_names.push(validation::LAYER_NAME.as_ptr());
            extensions.push(ash::ext::validation_features::NAME.as_ptr());
        }

        let app_name = CString::new(desc.app_name.as_str())
            .map_err(|_| EngineError::InvalidArgument("application name contains NUL".into()))?;
        let app = vk::ApplicationInfo::default()
            .application_name(&app_name)
            .engine_name(c"engine")
            .api_version(vk::API_VERSION_1_3);
        let enabled_features: &[vk::ValidationFeatureEnableEXT] = if desc.sync_validation {
            &[vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION]
        } else {
            &[]
        };
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(enabled_features);
        let user_data = Arc::as_ptr(&validation) as *mut std::ffi::c_void;
        let messenger_info = || {
            vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                        | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                        | vk::DebugUtilsMessageSeverityFlagsEXT::INFO,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(validation::debug_callback))
                .user_data(user_data)
        };
        // A second copy chained into instance creation, so messages from vkCreateInstance
        // and vkDestroyInstance are counted too (the chain gives it a pNext).
        let mut instance_messenger_info = messenger_info();
        let mut create = vk::InstanceCreateInfo::default()
            .application_info(&app)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&extensions);
        if use_layer {
            create = create
                .push_next(&mut features)
                .push_next(&mut instance_messenger_info);
        }
        // SAFETY: every pointer in `create` refers to locals alive for this call.
        let instance = unsafe { entry.create_instance(&create, None) }.map_err(|e| match e {
            // The loader found no driver (ICD) at all.
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => EngineError::NoUsableDevice {
                reason: "the Vulkan loader found no driver supporting Vulkan 1.3".into(),
            },
            e => EngineError::vk("vkCreateInstance")(e),
        })?;

        let messenger = if has_debug_utils && use_layer {
            let loader = debug_utils::Instance::new(&entry, &instance);
            // SAFETY: valid create info; user_data outlives the messenger (held by Shared).
            match unsafe { loader.create_debug_utils_messenger(&messenger_info(), None) } {
                Ok(m) => Some((loader, m)),
                Err(e) => {
                    // SAFETY: nothing else was created from this instance yet.
                    unsafe { instance.destroy_instance(None) };
                    return Err(EngineError::vk("vkCreateDebugUtilsMessengerEXT")(e));
                }
            }
        } else {
            None
        };

        // From here on, clean up the instance (and messenger) on any error.
        let destroy_instance =
            |instance: &ash::Instance,
             messenger: Option<(debug_utils::Instance, vk::DebugUtilsMessengerEXT)>| {
                // SAFETY: no device was created; these are the only children of the instance.
                unsafe {
                    if let Some((loader, m)) = messenger {
                        loader.destroy_debug_utils_messenger(m, None);
                    }
                    instance.destroy_instance(None);
                }
            };

        let present = desc.display.is_some();
        let picked = match Self::pick_device(&instance, desc.device_name.as_deref(), present) {
            Ok(p) => p,
            Err(e) => {
                destroy_instance(&instance, messenger);
                return Err(e);
            }
        };
        let (physical, queue_family, line_raster) = picked;

        match Self::create_device(&instance, physical, queue_family, line_raster, present) {
            Ok((device, line_modes)) => {
                let debug = has_debug_utils.then(|| debug_utils::Device::new(&instance, &device));
                let presentation = present.then(|| Presentation {
                    instance_extensions: surface_extensions,
                    surface: ash::khr::surface::Instance::new(&entry, &instance),
                    swapchain: ash::khr::swapchain::Device::new(&instance, &device),
                });
                let allocator = Allocator::new(&AllocatorCreateDesc {
                    instance: instance.clone(),
                    device: device.clone(),
                    physical_device: physical,
                    debug_settings: Default::default(),
                    buffer_device_address: false,
                    allocation_sizes: Default::default(),
                });
                let allocator = match allocator {
                    Ok(a) => a,
                    Err(source) => {
                        // SAFETY: the device has no children yet.
                        unsafe { device.destroy_device(None) };
                        destroy_instance(&instance, messenger);
                        return Err(EngineError::Allocation {
                            name: "allocator".into(),
                            source,
                        });
                    }
                };
                let shared = Arc::new(Shared {
                    entry,
                    instance,
                    messenger,
                    debug,
                    physical,
                    device,
                    allocator: ManuallyDrop::new(Mutex::new(allocator)),
                    validation,
                    counters: Counters::default(),
                    submitted: AtomicU64::new(0),
                    completed: AtomicU64::new(0),
                    queue_lock: Mutex::new(()),
                    presentation,
                });
                Self::finish(shared, queue_family, (line_raster, line_modes), use_layer).map(
                    |mut ctx| {
                        ctx.validation_layer_version = layer_version.filter(|_| use_layer);
                        ctx
                    },
                )
            }
            Err(e) => {
                destroy_instance(&instance, messenger);
                Err(e)
            }
        }
    }

    fn finish(
        shared: Arc<Shared>,
        queue_family: u32,
        (line_raster, line_modes): (bool, LineModes),
        validation_enabled: bool,
    ) -> Result<Self> {
        let device = &shared.device;
        // SAFETY: queue 0 of a family we created the device with.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(
                vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER
                    | vk::CommandPoolCreateFlags::TRANSIENT,
            );
        // SAFETY: valid create info for this device. On error `shared` drops and cleans up.
        let command_pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(EngineError::vk("vkCreateCommandPool"))?;
        shared.count_created(ObjectKind::CommandPool);
        let instance = &shared.instance;
        // SAFETY: property queries on a valid physical device.
        let (props, driver, timestamps) = unsafe {
            let mut driver = vk::PhysicalDeviceDriverProperties::default();
            let mut props2 = vk::PhysicalDeviceProperties2::default().push_next(&mut driver);
            instance.get_physical_device_properties2(shared.physical, &mut props2);
            let props = props2.properties;
            let families = instance.get_physical_device_queue_family_properties(shared.physical);
            let ts = families[queue_family as usize].timestamp_valid_bits > 0;
            let name = driver
                .driver_name_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let mut dinfo = driver
                .driver_info_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            // SwiftShader leaves driverInfo empty; its driverVersion is Vulkan-encoded.
            if dinfo.is_empty() {
                let v = props.driver_version;
                dinfo = format!(
                    "version {}.{}.{}",
                    vk::api_version_major(v),
                    vk::api_version_minor(v),
                    vk::api_version_patch(v)
                );
            }
            (props, (format!("{name} ({dinfo})"), driver.driver_id), ts)
        };
        let (driver, driver_id) = driver;
        // SAFETY: a pure query on the chosen physical device.
        let features = unsafe { instance.get_physical_device_features(shared.physical) };
        let info = DeviceInfo {
            features,
            name: cstr_array(&props.device_name),
            device_type: props.device_type,
            driver,
            driver_id,
            api_version: props.api_version,
            limits: props.limits,
            line_rasterization: line_raster,
            line_modes,
            timestamps,
        };
        shared.set_name(queue, "main queue");
        shared.set_name(command_pool, "main command pool");
        Ok(Self {
            shared,
            info,
            queue,
            queue_family,
            command_pool: Mutex::new(ContextPool {
                raw: command_pool,
                outstanding: 0,
            }),
            validation_enabled,
            validation_layer_version: None,
        })
    }

    /// The instance extensions `display` needs (`VK_KHR_surface` and the platform's),
    /// checked against what the loader offers.
    fn surface_extensions(
        display: RawDisplayHandle,
        available: &[vk::ExtensionProperties],
    ) -> Result<Vec<&'static CStr>> {
        let required = ash_window::enumerate_required_extensions(display).map_err(|_| {
            EngineError::SurfaceUnsupported {
                reason: format!("Vulkan has no surface extension for this display ({display:?})"),
            }
        })?;
        required
            .iter()
            .map(|&ptr| {
                // SAFETY: ash-window returns pointers to ash's static, NUL-terminated names.
                let name: &'static CStr = unsafe { CStr::from_ptr(ptr) };
                let offered = available
                    .iter()
                    .any(|e| e.extension_name_as_c_str() == Ok(name));
                if offered {
                    Ok(name)
                } else {
                    Err(EngineError::SurfaceUnsupported {
                        reason: format!(
                            "the Vulkan loader does not offer the instance extension {}",
                            name.to_string_lossy()
                        ),
                    })
                }
            })
            .collect()
    }

    /// Lists devices, filters by name, ranks discrete > integrated > virtual > CPU.
    /// With `present`, devices without `VK_KHR_swapchain` are rejected.
    fn pick_device(
        instance: &ash::Instance,
        wanted: Option<&str>,
        present: bool,
    ) -> Result<(vk::PhysicalDevice, u32, bool)> {
        // SAFETY: enumeration on a valid instance.
        let devices = unsafe { instance.enumerate_physical_devices() }
            .map_err(EngineError::vk("vkEnumeratePhysicalDevices"))?;
        let mut rejected = Vec::new();
        let mut names = Vec::new();
        let mut candidates = Vec::new();
        for pd in devices {
            // SAFETY: queries on a physical device enumerated above.
            let props = unsafe { instance.get_physical_device_properties(pd) };
            let name = cstr_array(&props.device_name);
            names.push(name.clone());
            if let Some(w) = wanted {
                if !name.to_lowercase().contains(&w.to_lowercase()) {
                    continue;
                }
            }
            if props.api_version < vk::API_VERSION_1_3 {
                rejected.push(format!(
                    "{name}: Vulkan {}.{} < 1.3",
                    vk::api_version_major(props.api_version),
                    vk::api_version_minor(props.api_version)
                ));
                continue;
            }
            let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
            let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
            // SAFETY: feature query with a correctly chained struct.
            unsafe { instance.get_physical_device_features2(pd, &mut f2) };
            if f13.dynamic_rendering == vk::FALSE || f13.synchronization2 == vk::FALSE {
                rejected.push(format!("{name}: no dynamic rendering or synchronization2"));
                continue;
            }
            // SAFETY: query on a valid physical device.
            let families = unsafe { instance.get_physical_device_queue_family_properties(pd) };
            let Some(family) = families.iter().position(|f| {
                f.queue_flags
                    .contains(vk::QueueFlags::GRAPHICS | vk::QueueFlags::COMPUTE)
            }) else {
                rejected.push(format!("{name}: no graphics+compute queue"));
                continue;
            };
            // SAFETY: enumeration query.
            let exts =
                unsafe { instance.enumerate_device_extension_properties(pd) }.unwrap_or_default();
            let has = |wanted: &CStr| {
                exts.iter()
                    .any(|e| e.extension_name_as_c_str() == Ok(wanted))
            };
            if present && !has(ash::khr::swapchain::NAME) {
                rejected.push(format!(
                    "{name}: no VK_KHR_swapchain, so it cannot present to a window"
                ));
                continue;
            }
            let line = has(ash::ext::line_rasterization::NAME);
            candidates.push((type_rank(props.device_type), pd, family as u32, line));
        }
        // Stable sort keeps enumeration order among equals.
        candidates.sort_by_key(|c| c.0);
        match (candidates.first(), wanted) {
            (Some(&(_, pd, fam, line)), _) => Ok((pd, fam, line)),
            (None, Some(w)) if rejected.is_empty() => Err(EngineError::DeviceNotFound {
                requested: w.to_owned(),
                available: if names.is_empty() {
                    "none".into()
                } else {
                    names.join(", ")
                },
            }),
            (None, _) => Err(EngineError::NoUsableDevice {
                reason: if rejected.is_empty() {
                    "no Vulkan devices present".into()
                } else {
                    rejected.join("; ")
                },
            }),
        }
    }

    fn create_device(
        instance: &ash::Instance,
        pd: vk::PhysicalDevice,
        family: u32,
        line_raster: bool,
        present: bool,
    ) -> Result<(ash::Device, LineModes)> {
        let priorities = [1.0f32];
        let queues = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(family)
            .queue_priorities(&priorities)];
        // SAFETY: feature query.
        let supported = unsafe { instance.get_physical_device_features(pd) };
        // Enable the optional core features the samples use when the device has them.
        let core = vk::PhysicalDeviceFeatures::default()
            .sample_rate_shading(supported.sample_rate_shading == vk::TRUE)
            .fill_mode_non_solid(supported.fill_mode_non_solid == vk::TRUE)
            .depth_clamp(supported.depth_clamp == vk::TRUE)
            .depth_bias_clamp(supported.depth_bias_clamp == vk::TRUE)
            .wide_lines(supported.wide_lines == vk::TRUE)
            .sampler_anisotropy(supported.sampler_anisotropy == vk::TRUE)
            .image_cube_array(supported.image_cube_array == vk::TRUE)
            .independent_blend(supported.independent_blend == vk::TRUE);
        let mut f13_supported = vk::PhysicalDeviceVulkan13Features::default();
        let mut q = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13_supported);
        // SAFETY: feature query with a correctly chained struct.
        unsafe { instance.get_physical_device_features2(pd, &mut q) };
        // maintenance4: SPIR-V 1.6 from shaderc uses LocalSizeId, and it relaxes interface
        // matching (a vertex output a fragment shader does not read).
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default()
            .dynamic_rendering(true)
            .synchronization2(true)
            .maintenance4(f13_supported.maintenance4 == vk::TRUE);
        let mut f12 = vk::PhysicalDeviceVulkan12Features::default().host_query_reset(true);
        let mut line_supported = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default();
        if line_raster {
            let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut line_supported);
            // SAFETY: feature query with a correctly chained struct.
            unsafe { instance.get_physical_device_features2(pd, &mut f2) };
        }
        let mut line_features = vk::PhysicalDeviceLineRasterizationFeaturesEXT::default()
            .rectangular_lines(line_supported.rectangular_lines == vk::TRUE)
            .bresenham_lines(line_supported.bresenham_lines == vk::TRUE)
            .smooth_lines(line_supported.smooth_lines == vk::TRUE);
        let mut exts: Vec<*const c_char> = Vec::new();
        if line_raster {
            exts.push(ash::ext::line_rasterization::NAME.as_ptr());
        }
        if present {
            exts.push(ash::khr::swapchain::NAME.as_ptr());
        }
        let mut f2 = vk::PhysicalDeviceFeatures2::default()
            .features(core)
            .push_next(&mut f13)
            .push_next(&mut f12);
        if line_raster {
            f2 = f2.push_next(&mut line_features);
        }
        let create = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queues)
            .enabled_extension_names(&exts)
            .push_next(&mut f2);
        let modes = LineModes {
            rectangular: line_raster && line_supported.rectangular_lines == vk::TRUE,
            bresenham: line_raster && line_supported.bresenham_lines == vk::TRUE,
            smooth: line_raster && line_supported.smooth_lines == vk::TRUE,
        };
        // SAFETY: all chained structs are locals alive for this call.
        unsafe { instance.create_device(pd, &create, None) }
            .map(|d| (d, modes))
            .map_err(EngineError::vk("vkCreateDevice"))
    }

    /// The shared owner of the device, for resources.
    pub fn shared(&self) -> &Arc<Shared> {
        &self.shared
    }

    /// The logical device.
    pub fn device(&self) -> &ash::Device {
        &self.shared.device
    }

    /// The instance.
    pub fn instance(&self) -> &ash::Instance {
        &self.shared.instance
    }

    /// The chosen physical device.
    pub fn physical_device(&self) -> vk::PhysicalDevice {
        self.shared.physical
    }

    /// Facts about the chosen device.
    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    /// The names of every physical device the instance sees (Vulkan 1.3 or not), in
    /// enumeration order: what a `device_name` filter can choose from.
    pub fn physical_device_names(&self) -> Vec<String> {
        let instance = &self.shared.instance;
        // SAFETY: enumeration and property queries on the context's live instance.
        let devices = unsafe { instance.enumerate_physical_devices() }.unwrap_or_default();
        devices
            .into_iter()
            // SAFETY: a pure query on a physical device enumerated above.
            .map(|pd| {
                cstr_array(&unsafe { instance.get_physical_device_properties(pd) }.device_name)
            })
            .collect()
    }

    /// Whether the context was created with [`ContextDesc::display`], so it can present.
    pub fn presentation_enabled(&self) -> bool {
        self.shared.presentation.is_some()
    }

    /// Whether [`Context::queue`] can present to `surface`. A context without
    /// presentation ([`ContextDesc::display`] unset) answers
    /// [`EngineError::SurfaceUnsupported`].
    pub fn queue_supports_present(&self, surface: &crate::swapchain::Surface) -> Result<bool> {
        let presentation =
            self.shared
                .presentation
                .as_ref()
                .ok_or_else(|| EngineError::SurfaceUnsupported {
                    reason: "the context was created without ContextDesc::display".into(),
                })?;
        if !surface.belongs_to(&self.shared) {
            return Err(EngineError::InvalidArgument(
                "the surface was created with another context".into(),
            ));
        }
        // SAFETY: the surface belongs to this instance (checked above) and is alive.
        unsafe {
            presentation.surface.get_physical_device_surface_support(
                self.shared.physical,
                self.queue_family,
                surface.raw(),
            )
        }
        .map_err(EngineError::vk("vkGetPhysicalDeviceSurfaceSupportKHR"))
    }

    /// Whether the validation layer is active.
    pub fn validation_enabled(&self) -> bool {
        self.validation_enabled
    }

    /// The active validation layer's version (its `specVersion`, e.g. `1.3.239`), or
    /// `None` when validation is off.
    pub fn validation_layer_version(&self) -> Option<&str> {
        self.validation_layer_version.as_deref()
    }

    /// The validation counters; keep a clone to read them after the context is dropped
    /// (leak reports arrive during destruction).
    pub fn validation(&self) -> Arc<ValidationState> {
        self.shared.validation.clone()
    }

    /// Current validation counts.
    pub fn validation_counts(&self) -> ValidationCounts {
        self.shared.validation.counts()
    }

    /// Gives `handle` a debug name.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        self.shared.set_name(handle, name)
    }

    /// Allocates a primary command buffer from the context's pool. Command buffers share
    /// their pool's external synchronisation: record it while no other thread uses this
    /// context's pool (as [`Context::submit_and_wait`] does, holding the pool's lock), or
    /// give each recording thread its own [`crate::renderer::Renderer`].
    pub fn allocate_command_buffer(&self, name: &str) -> Result<vk::CommandBuffer> {
        self.allocate_in(&mut self.lock_pool(), name)
    }

    fn allocate_in(&self, pool: &mut ContextPool, name: &str) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool.raw)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device; its lock is held.
        let cmd = unsafe { self.device().allocate_command_buffers(&info) }
            .map_err(EngineError::vk("vkAllocateCommandBuffers"))?[0];
        self.shared.count_created(ObjectKind::CommandBuffer);
        pool.outstanding += 1;
        self.set_name(cmd, name);
        Ok(cmd)
    }

    /// Frees a command buffer allocated by [`Context::allocate_command_buffer`].
    pub fn free_command_buffer(&self, cmd: vk::CommandBuffer) {
        self.free_in(&mut self.lock_pool(), cmd);
    }

    fn free_in(&self, pool: &mut ContextPool, cmd: vk::CommandBuffer) {
        // SAFETY: cmd came from this pool and is not pending (callers wait on its fence);
        // the pool's lock is held by the caller.
        unsafe { self.device().free_command_buffers(pool.raw, &[cmd]) };
        // Freeing a null handle does nothing (valid usage), so it is not counted.
        if cmd != vk::CommandBuffer::null() && pool.outstanding > 0 {
            pool.outstanding -= 1;
            self.shared.count_destroyed(ObjectKind::CommandBuffer);
        }
    }

    fn lock_pool(&self) -> MutexGuard<'_, ContextPool> {
        self.command_pool.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// What the engine has created and destroyed so far (objects and device memory), per
    /// [`ObjectKind`]: every `vkCreate*` and `vkAllocate*` it makes and their destroys and
    /// frees, the context's own command pool included (so a new context has one live
    /// object, and none are left once it and everything made with it are dropped).
    pub fn object_counts(&self) -> ObjectCounts {
        self.shared.object_counts()
    }

    /// Records commands with `record`, submits them and waits (with [`FENCE_TIMEOUT`]).
    /// The region is wrapped in a debug label named `name`. Safe from several threads:
    /// the pool's lock is held from allocation to free (recording included, since a
    /// command buffer shares its pool's synchronisation), so calls from several threads
    /// run one after another.
    pub fn submit_and_wait<T>(
        &self,
        name: &str,
        record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
    ) -> Result<T> {
        let device = self.device();
        let mut pool = self.lock_pool();
        let cmd = self.allocate_in(&mut pool, name)?;
        let result = (|| {
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            // SAFETY: freshly allocated command buffer in the initial state.
            unsafe { device.begin_command_buffer(cmd, &begin) }
                .map_err(EngineError::vk("vkBeginCommandBuffer"))?;
            self.shared.begin_label(cmd, name);
            let value = record(cmd);
            self.shared.end_label(cmd);
            // SAFETY: ending the recording we began above.
            unsafe { device.end_command_buffer(cmd) }
                .map_err(EngineError::vk("vkEndCommandBuffer"))?;
            let value = value?;
            let fence = Fence::new(self, name)?;
            let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmd_infos)];
            let serial = self.shared.next_submission();
            {
                let _queue = self.shared.lock_queue();
                // SAFETY: the command buffer is executable; the fence is unsignalled; the
                // queue lock is held.
                unsafe { device.queue_submit2(self.queue, &submit, fence.raw) }
                    .map_err(EngineError::vk("vkQueueSubmit2"))?;
            }
            if let Err(e) = fence.wait(name) {
                let _queue = self.shared.lock_queue();
                // SAFETY: the fence and command buffer must not be destroyed while pending.
                let _ = unsafe { device.queue_wait_idle(self.queue) };
                return Err(e);
            }
            // Only this submission is known to be done, not later ones of other threads.
            if self.shared.submitted.load(Ordering::Acquire) == serial {
                self.shared.mark_completed(serial);
            }
            Ok(value)
        })();
        self.free_in(&mut pool, cmd);
        result
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: wait for all work, then destroy the pool (which frees its command buffers).
        unsafe {
            let _ = self.shared.device.device_wait_idle();
            let pool = self.lock_pool();
            self.shared.device.destroy_command_pool(pool.raw, None);
            self.shared
                .count_destroyed_n(ObjectKind::CommandBuffer, pool.outstanding);
            self.shared.count_destroyed(ObjectKind::CommandPool);
        }
    }
}

/// The context's command pool and how many of its command buffers are not freed yet
/// (destroying the pool frees those: they are counted destroyed then).
struct ContextPool {
    raw: vk::CommandPool,
    outstanding: u64,
}

/// An owned fence.
pub struct Fence<'a> {
    ctx: &'a Context,
    /// The raw handle.
    pub raw: vk::Fence,
}

impl<'a> Fence<'a> {
    /// Creates an unsignalled fence.
    pub fn new(ctx: &'a Context, name: &str) -> Result<Self> {
        // SAFETY: default create info.
        let raw = unsafe {
            ctx.device()
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .map_err(EngineError::vk("vkCreateFence"))?;
        ctx.shared.count_created(ObjectKind::Fence);
        ctx.set_name(raw, name);
        Ok(Self { ctx, raw })
    }

    /// Waits with [`FENCE_TIMEOUT`].
    pub fn wait(&self, what: &str) -> Result<()> {
        let ns = FENCE_TIMEOUT.as_nanos() as u64;
        // SAFETY: waiting on our own fence.
        match unsafe { self.ctx.device().wait_for_fences(&[self.raw], true, ns) } {
            Ok(()) => Ok(()),
            Err(vk::Result::TIMEOUT) => Err(EngineError::Timeout {
                what: what.into(),
                timeout_ms: FENCE_TIMEOUT.as_millis() as u64,
            }),
            Err(e) => Err(EngineError::vk("vkWaitForFences")(e)),
        }
    }
}

impl Drop for Fence<'_> {
    fn drop(&mut self) {
        // SAFETY: callers wait (or idle the queue) before dropping a submitted fence.
        unsafe { self.ctx.device().destroy_fence(self.raw, None) };
        self.ctx.shared.count_destroyed(ObjectKind::Fence);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_has_its_own_slot_and_name() {
        for (i, k) in ObjectKind::ALL.into_iter().enumerate() {
            assert_eq!(k as usize, i, "{k:?} is out of order in ObjectKind::ALL");
        }
        let mut names: Vec<_> = ObjectKind::ALL.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), KINDS);
        assert_eq!(ObjectKind::ImageView.to_string(), "image view");
    }

    #[test]
    fn totals_leave_out_descriptor_sets_and_by_kind_lists_keep_them() {
        let counters = Counters::default();
        let bump = |a: &[AtomicU64; KINDS], k: ObjectKind, n: u64| {
            a[k as usize].fetch_add(n, Ordering::Relaxed);
        };
        bump(&counters.created, ObjectKind::Sampler, 2);
        bump(&counters.created, ObjectKind::DescriptorSet, 5);
        bump(&counters.destroyed, ObjectKind::DescriptorSet, 5);
        let before = counters.snapshot();
        assert_eq!((before.objects_created, before.objects_destroyed), (2, 0));
        assert_eq!(before.live_by_kind(), [(ObjectKind::Sampler, 2)]);
        assert_eq!(before.live(), 2);
        bump(&counters.created, ObjectKind::Pipeline, 1);
        bump(&counters.created, ObjectKind::DescriptorSet, 3);
        bump(&counters.destroyed, ObjectKind::Sampler, 2);
        let after = counters.snapshot();
        assert_eq!(
            after.created_since(&before),
            [(ObjectKind::DescriptorSet, 3), (ObjectKind::Pipeline, 1)]
        );
        assert_eq!(after.objects_created_since(&before), 1);
        assert_eq!(
            after.live_by_kind(),
            [(ObjectKind::DescriptorSet, 3), (ObjectKind::Pipeline, 1)]
        );
        assert_eq!(after.live(), 1);
        assert_eq!(
            format_kinds(&after.created_since(&before)),
            "descriptor set 3, pipeline 1"
        );
        assert_eq!(format_kinds(&before.created_since(&before)), "none");
    }
}
