// Shared definitions of the learner samples' shaders. Included with `#include "common.glsl"`.
#ifndef COMMON_GLSL
#define COMMON_GLSL

const float PI = 3.14159265358979;

// Colours in shaders are linear; render targets are *_SRGB where the output is an image
// for people, so the hardware applies the sRGB transfer function on store.
vec3 srgb_to_linear(vec3 c) {
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

#endif
