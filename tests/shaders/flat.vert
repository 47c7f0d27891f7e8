#version 450
// Three clip-space positions (with depth) and one colour from push constants.
layout(push_constant) uniform Push {
    vec4 positions[3];
    vec4 color;
} pc;

void main() {
    gl_Position = vec4(pc.positions[gl_VertexIndex].xyz, 1.0);
}
