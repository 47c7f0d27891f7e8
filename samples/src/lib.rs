//! What the samples share beyond [`app`], [`techniques`] and
//! [`engine::scene::procedural`]: X11 window capture for the window tests ([`x11`]) and
//! the learner samples' push constants and shaders ([`shaders`], from `samples/shaders/`).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod shaders;
pub mod x11;

/// Push constants of `learn_color.frag` (one RGBA colour), shared by the learner samples.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ColorPush {
    /// Linear RGBA.
    pub color: [f32; 4],
}
