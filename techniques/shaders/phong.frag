#version 450
// The Phong pass (see phong_main.glsl). The build compiles it once per variant of
// techniques/src/phong/variants.rs, each defining some of FX_SHADOW_2D, FX_SHADOW_CUBE,
// FX_ENV and FX_LIGHTMAP (phong_fx.glsl); `Effects` picks one.
#include "phong_main.glsl"
