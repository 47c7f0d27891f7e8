//! The probe kit: helpers shared by the integration tests (`tests/`, crate `integration`)
//! and the driver report (`driver_report/`), so the report needs no test crate.
//!
//! It owns:
//! - [`probe`]: the shader probe harness (one W x H frame of a probe shader pair into float
//!   attachments, every pixel read back) and texture uploads for it;
//! - [`lavapipe`] and [`refdraw`]: the Vulkan and software-reference drawers of the
//!   agreement harness, both returning the same [`scene::Frame`];
//! - [`scene`]: the backend-neutral triangles, draw configurations and frames;
//! - [`cases`]: the named, seeded triangle cases;
//! - [`shaders`]: the stages the harnesses and their users share, compiled from
//!   `probekit/shaders/` into typed constants;
//! - [`skip`]: counting skipped checks through `ENGINE_SKIP_LOG`.
//!
//! Nothing here panics on a failure: every fallible helper returns a `Result`, so a test
//! can `unwrap` while the report records the error as a finding and goes on.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cases;
pub mod lavapipe;
pub mod probe;
pub mod refdraw;
pub mod scene;
pub mod shaders;
pub mod skip;
