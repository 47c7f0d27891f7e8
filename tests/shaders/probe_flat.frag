#version 450
// Writes the vertex probe's flat varyings unchanged (see probe_math.vert).
layout(location = 0) flat in vec4 i0;
layout(location = 1) flat in vec4 i1;
layout(location = 0) out vec4 o0;
layout(location = 1) out vec4 o1;

void main() {
    o0 = i0;
    o1 = i1;
}
