#version 450
// One flat colour per draw (push constant). Under RECTANGULAR_SMOOTH lines the driver
// multiplies the alpha by the pixel's coverage, which alpha blending then stores.
layout(push_constant) uniform Push {
    vec4 color;
} pc;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = pc.color;
}
