//! The Vulkan context: instance, device choice, queue, command pool, allocator.
//!
//! Everything lives in one [`Shared`] value behind an `Arc`. Resources hold a clone of
//! that `Arc`, so the device and instance can only be destroyed after the last buffer or
//! image is gone: the validation layer has nothing left to report as leaked.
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
    /// Whether the queue supports timestamps.
    pub timestamps: bool,
    /// The core features the device supports (`vkGetPhysicalDeviceFeatures`).
    pub features: vk::PhysicalDeviceFeatures,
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

/// Counts of what the engine created, for leak and per-frame-allocation checks.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ObjectCounts {
    /// Vulkan objects created so far (images, buffers, views, memory, pools, sync objects,
    /// pipelines, samplers, layouts, ...).
    pub objects_created: u64,
    /// Of those, destroyed so far.
    pub objects_destroyed: u64,
    /// Device memory allocated so far, in bytes (blocks and dedicated allocations).
    pub bytes_allocated: u64,
}

impl ObjectCounts {
    /// Objects alive now.
    pub fn live(&self) -> u64 {
        self.objects_created.saturating_sub(self.objects_destroyed)
    }
}

#[derive(Default)]
struct Counters {
    created: AtomicU64,
    destroyed: AtomicU64,
    bytes: AtomicU64,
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
    /// Records that an object was created (and `bytes` of device memory allocated).
    pub(crate) fn count_created(&self, bytes: u64) {
        self.counters.created.fetch_add(1, Ordering::Relaxed);
        self.counters.bytes.fetch_add(bytes, Ordering::Relaxed);
    }

    /// Records that an object was destroyed.
    pub(crate) fn count_destroyed(&self) {
        self.counters.destroyed.fetch_add(1, Ordering::Relaxed);
    }

    /// What the engine has created and destroyed so far.
    pub fn object_counts(&self) -> ObjectCounts {
        ObjectCounts {
            objects_created: self.counters.created.load(Ordering::Relaxed),
            objects_destroyed: self.counters.destroyed.load(Ordering::Relaxed),
            bytes_allocated: self.counters.bytes.load(Ordering::Relaxed),
        }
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
    command_pool: Mutex<vk::CommandPool>,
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
            Ok(device) => {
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
                Self::finish(shared, queue_family, line_raster, use_layer).map(|mut ctx| {
                    ctx.validation_layer_version = layer_version.filter(|_| use_layer);
                    ctx
                })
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
        line_raster: bool,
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
            let dinfo = driver
                .driver_info_as_c_str()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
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
            timestamps,
        };
        shared.set_name(queue, "main queue");
        shared.set_name(command_pool, "main command pool");
        Ok(Self {
            shared,
            info,
            queue,
            queue_family,
            command_pool: Mutex::new(command_pool),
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
    ) -> Result<ash::Device> {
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
        // SAFETY: all chained structs are locals alive for this call.
        unsafe { instance.create_device(pd, &create, None) }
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
        self.allocate_in(&self.lock_pool(), name)
    }

    fn allocate_in(&self, pool: &vk::CommandPool, name: &str) -> Result<vk::CommandBuffer> {
        let info = vk::CommandBufferAllocateInfo::default()
            .command_pool(*pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool belongs to this device; its lock is held.
        let cmd = unsafe { self.device().allocate_command_buffers(&info) }
            .map_err(EngineError::vk("vkAllocateCommandBuffers"))?[0];
        self.set_name(cmd, name);
        Ok(cmd)
    }

    /// Frees a command buffer allocated by [`Context::allocate_command_buffer`].
    pub fn free_command_buffer(&self, cmd: vk::CommandBuffer) {
        self.free_in(&self.lock_pool(), cmd);
    }

    fn free_in(&self, pool: &vk::CommandPool, cmd: vk::CommandBuffer) {
        // SAFETY: cmd came from this pool and is not pending (callers wait on its fence);
        // the pool's lock is held by the caller.
        unsafe { self.device().free_command_buffers(*pool, &[cmd]) };
    }

    fn lock_pool(&self) -> MutexGuard<'_, vk::CommandPool> {
        self.command_pool.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// What the engine has created and destroyed so far (objects and device memory).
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
        let pool = self.lock_pool();
        let cmd = self.allocate_in(&pool, name)?;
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
        self.free_in(&pool, cmd);
        result
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        // SAFETY: wait for all work, then destroy the pool (which frees its command buffers).
        unsafe {
            let _ = self.shared.device.device_wait_idle();
            let pool = *self.lock_pool();
            self.shared.device.destroy_command_pool(pool, None);
        }
    }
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
    }
}
