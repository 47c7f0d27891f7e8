#version 450
// The Phong pass with a point light's cube shadow map (see phong_main.glsl, phong_fx.glsl).
#define FX_SHADOW_CUBE
#include "phong_main.glsl"
