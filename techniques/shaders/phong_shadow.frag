#version 450
// The Phong pass with a spot or directional light's 2D shadow map (PCF) (see phong_main.glsl, phong_fx.glsl).
#define FX_SHADOW_2D
#include "phong_main.glsl"
