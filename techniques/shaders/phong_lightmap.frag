#version 450
// The Phong pass with baked light maps on static objects (see phong_main.glsl, phong_fx.glsl).
#define FX_LIGHTMAP
#include "phong_main.glsl"
