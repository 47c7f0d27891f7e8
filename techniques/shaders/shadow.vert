#version 450
// Shadow passes, vertex stage (depth only: no fragment stage, colour writes off). The
// light's clip-from-object matrix is multiplied on the CPU, once per draw, so the twin
// (shading/src/fx.rs `shadow_vertex`) sees the very same matrix.
layout(location = 0) in vec3 in_position;

layout(push_constant, std430) uniform ShadowDraw {
    mat4 clip_from_object;
} draw;

void main() {
    gl_Position = draw.clip_from_object * vec4(in_position, 1.0);
}
