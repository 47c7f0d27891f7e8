//! The integration tests' own shaders, compiled from `tests/shaders/` at build time and
//! embedded as typed [`Shader`](engine::shaders::Shader) constants ([`CHECKER_FRAG`],
//! [`FLAT_VERT`], ...). Stages shared with the driver report come from
//! [`probekit::shaders`], the window test's triangle from `samples::shaders`.
//! [`ALL`] lists every stage, [`SOURCES`] holds every file's GLSL.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
