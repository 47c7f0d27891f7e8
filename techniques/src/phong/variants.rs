//! The Phong fragment variants that are built: the one table both the build script
//! (included by path, so it compiles [`STAGE`] once per entry) and
//! `Effects::shader` read, so a combination exists in both or in neither.

/// The one fragment source of the Phong pass, in `techniques/shaders/`.
pub const STAGE: &str = "phong.frag";

/// The defines of every built variant of [`STAGE`], each in `Effects::defines` order
/// (`FX_SHADOW_2D`, `FX_SHADOW_CUBE`, `FX_ENV`, `FX_LIGHTMAP`). The first, no defines, is
/// the plain pass; the others are what the samples draw with.
pub const VARIANTS: &[&[&str]] = &[
    &[],
    &["FX_SHADOW_2D"],
    &["FX_SHADOW_CUBE"],
    &["FX_ENV"],
    &["FX_LIGHTMAP"],
    // The showcase's environment capture faces.
    &["FX_SHADOW_2D", "FX_SHADOW_CUBE"],
    // The showcase's main pass.
    &["FX_SHADOW_2D", "FX_SHADOW_CUBE", "FX_ENV"],
];
