//! Typed errors of the engine.

use ash::vk;
use std::path::PathBuf;

/// Result alias used throughout the engine.
pub type Result<T, E = EngineError> = std::result::Result<T, E>;

/// Everything that can go wrong in the engine, each variant naming what was wrong.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// The Vulkan loader (`libvulkan.so.1`) could not be loaded.
    #[error(
        "no Vulkan loader found ({0}); install the Debian packages `libvulkan1` and `mesa-vulkan-drivers`"
    )]
    LoaderMissing(String),
    /// No physical device was found at all, or none supports what the engine needs.
    #[error("no usable Vulkan device: {reason}; install `mesa-vulkan-drivers` for the lavapipe CPU driver")]
    NoUsableDevice {
        /// Why each candidate was rejected.
        reason: String,
    },
    /// A device name filter matched nothing.
    #[error("no Vulkan device matches --device '{requested}' (available: {available})")]
    DeviceNotFound {
        /// The requested substring.
        requested: String,
        /// The names of the devices present.
        available: String,
    },
    /// The validation layer was required (tests) but is not installed.
    #[error(
        "validation layer VK_LAYER_KHRONOS_validation is not installed; install the Debian package `vulkan-validationlayers`"
    )]
    ValidationLayerMissing,
    /// A Vulkan call failed.
    #[error("{call} failed: {result:?}")]
    Vulkan {
        /// The Vulkan entry point.
        call: &'static str,
        /// The result code it returned.
        result: vk::Result,
    },
    /// Waiting on a fence took longer than allowed.
    #[error("GPU work '{what}' did not finish within {timeout_ms} ms")]
    Timeout {
        /// What was being waited on.
        what: String,
        /// The limit.
        timeout_ms: u64,
    },
    /// gpu-allocator could not allocate or free memory.
    #[error("memory allocation for '{name}' failed: {source}")]
    Allocation {
        /// Debug name of the resource.
        name: String,
        /// The allocator's error.
        #[source]
        source: gpu_allocator::AllocationError,
    },
    /// A GLSL shader failed to compile.
    #[error("{file}:{line}: shader compile error: {message}")]
    ShaderCompile {
        /// The shader file.
        file: String,
        /// The first line the compiler complained about (0 when unknown).
        line: u32,
        /// The compiler's message.
        message: String,
    },
    /// A shader source root was needed for a runtime compile but none was configured.
    #[error("no shader source root: set {0} to the folder holding the GLSL sources")]
    ShaderRootUnset(&'static str),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Encoding or decoding an image failed.
    #[error("{path}: image error: {message}")]
    Image {
        /// The path involved.
        path: PathBuf,
        /// The codec's message.
        message: String,
    },
    /// An argument given to the engine was out of range or inconsistent.
    #[error("invalid argument: {0}")]
    InvalidArgument(String),
    /// There is no display to open a window on (no X server to connect to).
    #[error("no display to open a window on: {0}")]
    NoDisplay(String),
    /// The context, device or surface cannot present to the window.
    #[error("cannot present to the window: {reason}")]
    SurfaceUnsupported {
        /// What is missing.
        reason: String,
    },
    /// The window system failed (a window's handles, the event loop).
    #[error("window system: {0}")]
    Window(String),
    /// The render graph rejected a declaration or failed to compile.
    #[error("render graph: {0}")]
    Graph(#[from] crate::graph::GraphError),
    /// A pass bound descriptors that do not match its pipeline's shaders, or declared a
    /// shader access it never bound ([`crate::binding`]).
    #[error("binding: {0}")]
    Bind(#[from] crate::binding::BindError),
    /// SPIR-V reflection failed ([`crate::reflect`]).
    #[error("{0}")]
    Reflect(#[from] crate::reflect::ReflectError),
}

impl EngineError {
    /// Convenience constructor for a failed Vulkan call.
    pub fn vk(call: &'static str) -> impl FnOnce(vk::Result) -> EngineError {
        move |result| EngineError::Vulkan { call, result }
    }
}
