//! Owning synchronisation objects (the fences the engine waits on live in
//! [`crate::context`]).

use crate::context::{Context, ObjectKind, Shared};
use crate::error::{EngineError, Result};
use ash::vk;
use std::sync::Arc;

/// A binary semaphore, destroyed on drop (after any in-flight work that may use it).
pub struct Semaphore {
    shared: Arc<Shared>,
    /// The raw handle.
    pub raw: vk::Semaphore,
}

impl Semaphore {
    /// Creates a binary semaphore named `name`.
    pub fn new(ctx: &Context, name: &str) -> Result<Self> {
        let shared = ctx.shared().clone();
        // SAFETY: default create info; destroyed in Drop.
        let raw = unsafe {
            shared
                .device
                .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
        }
        .map_err(EngineError::vk("vkCreateSemaphore"))?;
        shared.count_created(ObjectKind::Semaphore);
        shared.set_name(raw, name);
        Ok(Self { shared, raw })
    }
}

impl Drop for Semaphore {
    fn drop(&mut self) {
        self.shared.wait_if_in_flight();
        // SAFETY: no submitted work is pending (waited above), so nothing waits on or
        // signals the semaphore.
        unsafe { self.shared.device.destroy_semaphore(self.raw, None) };
        self.shared.count_destroyed(ObjectKind::Semaphore);
    }
}
