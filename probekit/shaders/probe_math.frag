#version 450
// Shader-math probe, fragment stage: pixel (x, y) evaluates item y * width + x.
#include "probe_ops.glsl"

layout(location = 0) out vec4 o0;
layout(location = 1) out vec4 o1;

void main() {
    uint i = uint(gl_FragCoord.y) * pc.width + uint(gl_FragCoord.x);
    probe_ops(i, o0, o1);
}
