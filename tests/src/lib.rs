//! Shared helpers for the integration tests and the `agreement` binary.
//!
//! The helpers the driver report shares (probes, drawers, scenes, cases, skips) live in
//! `probekit` and are re-exported here under their old paths, so the tests keep
//! `integration::probe::...` and friends. [`shaders`] holds the tests' own GLSL
//! (`tests/shaders/`) as typed constants.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod agree;
pub mod bench;
pub mod compare;
pub mod cpu;
pub mod fixtures;
pub mod gltf_scene;
pub mod shaders;

pub use probekit::{cases, lavapipe, probe, refdraw, scene, skip};

use engine::{Context, ContextDesc};

/// Runs `f` like [`with_validated_context`], on lavapipe whatever `ENGINE_DEVICE` says,
/// and panics unless the driver really is lavapipe (by driver ID and driver name): for
/// tests whose expected values were measured on it.
pub fn with_lavapipe_context<T>(name: &str, f: impl FnOnce(&Context) -> T) -> T {
    with_context(ContextDesc::for_lavapipe_tests(name), name, |ctx| {
        let info = ctx.info();
        assert!(
            info.is_lavapipe() && info.driver.starts_with("llvmpipe"),
            "{name}: expected lavapipe, got {} [{}] ({:?})",
            info.name,
            info.driver,
            info.driver_id
        );
        f(ctx)
    })
}

/// Runs `f` with a validation-enabled context (synchronization validation on), destroys
/// the context, and panics if the layer reported any error or warning, including leak
/// reports made during destruction, or if any object the engine counts
/// ([`engine::ObjectKind`]) is still alive once the context is gone. Panics with the
/// Debian package names if Vulkan or the layer is missing.
pub fn with_validated_context<T>(name: &str, f: impl FnOnce(&Context) -> T) -> T {
    with_context(ContextDesc::for_tests(name), name, f)
}

fn with_context<T>(desc: ContextDesc, name: &str, f: impl FnOnce(&Context) -> T) -> T {
    let ctx = Context::new(&desc).unwrap_or_else(|e| {
        panic!("{name}: {e} (tests need the Debian packages mesa-vulkan-drivers and vulkan-validationlayers)")
    });
    let counter = ctx.validation();
    // Keeps the device until the counts are read: they are the device owner's.
    let shared = ctx.shared().clone();
    let value = f(&ctx);
    drop(ctx);
    let objects = shared.object_counts();
    drop(shared);
    let counts = counter.counts();
    assert_eq!(
        counts.total(),
        0,
        "{name}: {counts}:\n{}",
        counter.messages().join("\n")
    );
    assert_no_live_objects(name, &objects);
    value
}

/// Panics, naming each kind and how many, unless `counts` has no live object of any
/// [`engine::ObjectKind`] (descriptor sets included).
pub fn assert_no_live_objects(what: &str, counts: &engine::ObjectCounts) {
    let live = counts.live_by_kind();
    assert!(
        live.is_empty(),
        "{what}: objects alive after the context was dropped: {}",
        engine::context::format_kinds(&live)
    );
}
