//! The probe kit's shaders, compiled from `probekit/shaders/` at build time and embedded
//! as typed [`Shader`](engine::shaders::Shader) constants: the agreement harness's stages
//! ([`AGREE_VERT`], ...), the probe harness's ([`PROBE_FULLSCREEN_VERT`],
//! [`PROBE_MATH_FRAG`], ...), and the stages both the integration tests and the driver
//! report or the samples use ([`PROBE_CUBE_FRAG`], [`PROBE_TEX_FRAG`], [`FULLSCREEN_VERT`]),
//! which live here because both depend on this crate. [`ALL`] lists every stage,
//! [`SOURCES`] holds every file's GLSL (includes too: `probe_ops.glsl`).

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
