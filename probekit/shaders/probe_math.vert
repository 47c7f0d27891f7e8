#version 450
// Shader-math probe, vertex stage: vertex i evaluates item i and draws a one-pixel point
// on pixel (i % width, i / width) carrying the results as flat varyings.
#include "probe_ops.glsl"

layout(location = 0) flat out vec4 o0;
layout(location = 1) flat out vec4 o1;

void main() {
    uint i = uint(gl_VertexIndex);
    probe_ops(i, o0, o1);
    vec2 p = (vec2(float(i % pc.width), float(i / pc.width)) + 0.5)
        / vec2(float(pc.width), float(pc.height));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
