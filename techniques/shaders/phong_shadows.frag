#version 450
// The Phong pass with 2D and cube shadow maps, no reflections: the showcase's environment
// capture faces (see phong_main.glsl, phong_fx.glsl).
#define FX_SHADOW_2D
#define FX_SHADOW_CUBE
#include "phong_main.glsl"
