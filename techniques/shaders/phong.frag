#version 450
// The Phong pass without effects (see phong_main.glsl).
#include "phong_main.glsl"
