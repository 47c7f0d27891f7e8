// Interface of the Phong pass (phong.vert, phong.frag, rtt screen): the frame's uniform
// block, the per-draw push constants and the per-material set. The Rust side of every
// block is in shading/src/uniforms.rs (std140; field for field).
#ifndef PHONG_GLSL
#define PHONG_GLSL

const uint MAX_LIGHTS = 8u;
const uint LIGHT_DIRECTIONAL = 0u;
const uint LIGHT_POINT = 1u;
const uint LIGHT_SPOT = 2u;

struct Light {
    vec4 position;   // xyz: world position (point, spot); w: kind as a float
    vec4 direction;  // xyz: unit direction the light travels (directional, spot); w: range (0: none)
    vec4 color;      // rgb: colour x intensity
    vec4 cone;       // x: cos(outer cone), y: 1 / (cos(inner) - cos(outer))
};

layout(set = 0, binding = 0, std140) uniform Frame {
    mat4 view_proj;
    vec4 camera_pos;  // xyz: eye in world space
    vec4 ambient;     // rgb: ambient light
    uvec4 counts;     // x: lights in use
    Light lights[MAX_LIGHTS];
} frame;

layout(push_constant, std430) uniform Draw {
    mat4 model;       // world from object
    mat4 normal;      // inverse transpose of model (upper 3x3 used)
} draw;

layout(set = 1, binding = 0, std140) uniform Material {
    vec4 diffuse;     // Material::phong: diffuse reflectance, alpha
    vec4 params;      // x: specular, y: shininess, z: normal scale, w: alpha cutoff (0: none)
    vec4 emissive;    // rgb; a: reflectivity (FX_ENV)
    uvec4 flags;      // x: base texture on, y: normal map on, z: base uv set, w: normal uv set
    uvec4 options;    // x: unlit (KHR_materials_unlit: the base colour is the output), y: light mapped (FX_LIGHTMAP)
} material;

layout(set = 1, binding = 1) uniform sampler2D base_color_map;  // sRGB
layout(set = 1, binding = 2) uniform sampler2D normal_map;      // linear, OpenGL green (+Y = +bitangent)

#endif
