//! What the samples share beyond [`app`]: procedural scenes (re-exported from [`engine::scene::procedural`]), X11 window
//! capture for the window tests ([`x11`]) and the learner samples' push constants.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

/// Procedural scenes live in the engine ([`engine::scene::procedural`]); re-exported
/// under their old path for the samples and tests.
pub use engine::scene::procedural;
pub mod x11;

/// Push constants of `learn_color.frag` (one RGBA colour), shared by the learner samples.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ColorPush {
    /// Linear RGBA.
    pub color: [f32; 4],
}
