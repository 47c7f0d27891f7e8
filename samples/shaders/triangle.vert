#version 450
// A colour-interpolated triangle from push-constant positions: no vertex buffer needed.
layout(push_constant) uniform Push {
    vec4 positions[3]; // clip space (the windowed viewer projects them on the CPU)
    vec4 colors[3];    // linear RGB
} pc;
layout(location = 0) out vec3 v_color;

void main() {
    gl_Position = pc.positions[gl_VertexIndex];
    v_color = pc.colors[gl_VertexIndex].rgb;
}
