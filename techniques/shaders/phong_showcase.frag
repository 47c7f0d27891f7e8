#version 450
// The Phong pass with 2D and cube shadow maps and environment reflections (see phong_main.glsl, phong_fx.glsl).
#define FX_SHADOW_2D
#define FX_SHADOW_CUBE
#define FX_ENV
#include "phong_main.glsl"
