//! Validation-layer messages: routed through `log`, counted.
//!
//! The Khronos layer calls the messenger callback on its own threads; the counters are atomics
//! so the callback needs no lock. Samples print [`ValidationCounts`] as their last line;
//! tests fail on any error or warning.

use ash::vk;
use std::ffi::CStr;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

/// Name of the Khronos validation layer.
pub const LAYER_NAME: &CStr = c"VK_LAYER_KHRONOS_validation";

/// Shared, thread-safe counters of validation messages.
#[derive(Debug, Default)]
pub struct ValidationState {
    errors: AtomicU64,
    warnings: AtomicU64,
    /// The first few error and warning messages, kept so tests can print them.
    recent: Mutex<Vec<String>>,
}

/// A snapshot of the counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ValidationCounts {
    /// Messages of severity ERROR.
    pub errors: u64,
    /// Messages of severity WARNING.
    pub warnings: u64,
}

impl ValidationCounts {
    /// Errors plus warnings.
    pub fn total(&self) -> u64 {
        self.errors + self.warnings
    }
}

impl fmt::Display for ValidationCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "validation: {} errors, {} warnings",
            self.errors, self.warnings
        )
    }
}

/// How many messages [`ValidationState::messages`] keeps.
const KEEP_MESSAGES: usize = 32;

impl ValidationState {
    /// Creates zeroed counters.
    pub fn new() -> Arc<Self> {
        Arc::new(Self::default())
    }

    /// The current counts.
    pub fn counts(&self) -> ValidationCounts {
        ValidationCounts {
            errors: self.errors.load(Ordering::SeqCst),
            warnings: self.warnings.load(Ordering::SeqCst),
        }
    }

    /// The first error and warning messages received (at most 32).
    pub fn messages(&self) -> Vec<String> {
        self.recent.lock().map(|m| m.clone()).unwrap_or_default()
    }

    fn record(&self, severity: vk::DebugUtilsMessageSeverityFlagsEXT, text: &str) {
        let counter = if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            &self.errors
        } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
            &self.warnings
        } else {
            return;
        };
        counter.fetch_add(1, Ordering::SeqCst);
        if let Ok(mut recent) = self.recent.lock() {
            if recent.len() < KEEP_MESSAGES {
                recent.push(text.to_owned());
            }
        }
    }
}

/// The messenger callback. `user_data` points at the [`ValidationState`] that the context
/// keeps alive for longer than the messenger.
///
/// # Safety
/// Called by the Vulkan loader with valid pointers, per `PFN_vkDebugUtilsMessengerCallbackEXT`.
pub(crate) unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut std::ffi::c_void,
) -> vk::Bool32 {
    if data.is_null() {
        return vk::FALSE;
    }
    // SAFETY: the loader passes a valid callback-data struct for the duration of the call.
    let data = unsafe { &*data };
    let text = if data.p_message.is_null() {
        String::from("(no message)")
    } else {
        // SAFETY: p_message is a NUL-terminated string owned by the layer for this call.
        unsafe { CStr::from_ptr(data.p_message) }
            .to_string_lossy()
            .into_owned()
    };
    let line = format!("[{kind:?}] {text}");
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        log::error!(target: "vulkan", "{line}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING) {
        log::warn!(target: "vulkan", "{line}");
    } else if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::INFO) {
        log::debug!(target: "vulkan", "{line}");
    } else {
        log::trace!(target: "vulkan", "{line}");
    }
    if !user_data.is_null() {
        // SAFETY: user_data is `Arc::as_ptr` of a ValidationState that outlives the messenger.
        let state = unsafe { &*(user_data as *const ValidationState) };
        state.record(severity, &line);
    }
    vk::FALSE
}
