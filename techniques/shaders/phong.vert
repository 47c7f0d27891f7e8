#version 450
// Phong pass, vertex stage. Twin: shading/src/phong.rs `vertex` (line for line).
#include "phong.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec4 in_tangent;
layout(location = 3) in vec2 in_uv0;
layout(location = 4) in vec2 in_uv1;
layout(location = 5) in vec4 in_color;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec4 v_tangent;
layout(location = 3) out vec4 v_uv;     // xy: set 0, zw: set 1
layout(location = 4) out vec4 v_color;

void main() {
    vec4 world = draw.model * vec4(in_position, 1.0);
    gl_Position = frame.view_proj * world;
    v_world = world.xyz;
    v_normal = mat3(draw.normal) * in_normal;
    v_tangent = vec4(mat3(draw.model) * in_tangent.xyz, in_tangent.w);
    v_uv = vec4(in_uv0, in_uv1);
    v_color = in_color;
}
