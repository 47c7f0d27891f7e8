// Interface of the mirror-sphere pass (envmap.vert, envmap.frag): the scene pass's frame
// block (only its first two members are read), the per-draw push constants and the two
// environments. Rust side: shading/src/envmap.rs (`EnvPush`) and shading/src/uniforms.rs
// (`FrameData`, std140, of which this block is a prefix).
#ifndef ENVMAP_GLSL
#define ENVMAP_GLSL

const uint ENV_CUBE = 0u;    // reflect through the sky cube map
const uint ENV_SPHERE = 1u;  // reflect through the sphere map

layout(set = 0, binding = 0, std140) uniform Frame {
    mat4 view_proj;   // clip from world
    vec4 camera_pos;  // xyz: eye in world space
} frame;

layout(set = 0, binding = 1) uniform samplerCube sky_cube;  // sRGB, NEAREST
layout(set = 0, binding = 2) uniform sampler2D sphere_map;  // sRGB, NEAREST (--linear: LINEAR), one level

layout(push_constant, std430) uniform EnvPush {
    mat4 view;    // view from world of the current camera (the upper 3x3 is used)
    vec4 sphere;  // xyz: centre in world space, w: radius
    uvec4 mode;   // x: ENV_CUBE or ENV_SPHERE
} pc;

#endif
