//! Shared helpers for the integration tests and the `agreement` binary.

#![warn(missing_docs)]

pub mod agree;
pub mod bench;
pub mod cases;
pub mod compare;
pub mod gltf_scene;
pub mod lavapipe;
pub mod refdraw;
pub mod scene;

use engine::{Context, ContextDesc};

/// Runs `f` with a validation-enabled context (synchronization validation on), destroys
/// the context, and panics if the layer reported any error or warning, including leak
/// reports made during destruction. Panics with the Debian package names if Vulkan or
/// the layer is missing.
pub fn with_validated_context<T>(name: &str, f: impl FnOnce(&Context) -> T) -> T {
    let ctx = Context::new(&ContextDesc::for_tests(name)).unwrap_or_else(|e| {
        panic!("{name}: {e} (tests need the Debian packages mesa-vulkan-drivers and vulkan-validationlayers)")
    });
    let counter = ctx.validation();
    let value = f(&ctx);
    drop(ctx);
    let counts = counter.counts();
    assert_eq!(
        counts.total(),
        0,
        "{name}: {counts}:\n{}",
        counter.messages().join("\n")
    );
    value
}
