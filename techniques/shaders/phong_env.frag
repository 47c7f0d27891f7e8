#version 450
// The Phong pass with reflections of a dynamic environment cube map (see phong_main.glsl, phong_fx.glsl).
#define FX_ENV
#include "phong_main.glsl"
