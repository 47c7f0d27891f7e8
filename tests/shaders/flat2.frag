#version 450
// flat.frag with two colour outputs: the same colour to both attachments (blend tests).
layout(push_constant) uniform Push {
    vec4 positions[3];
    vec4 color;
} pc;
layout(location = 0) out vec4 out0;
layout(location = 1) out vec4 out1;

void main() {
    out0 = pc.color;
    out1 = pc.color;
}
