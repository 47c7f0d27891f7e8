//! The learner samples' shaders, compiled from `samples/shaders/` at build time and
//! embedded as typed [`Shader`](engine::shaders::Shader) constants ([`TRIANGLE_VERT`],
//! [`LEARN_POS_VERT`], [`LEARN_COLOR_FRAG`], [`COMPOSE_INSETS_FRAG`]; includes:
//! `common.glsl`). [`ALL`] lists every stage, [`SOURCES`] holds every file's GLSL.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
