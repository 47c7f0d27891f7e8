#version 450
// Agreement harness, flat variant (see agree_flat.vert).
layout(location = 0) flat in vec4 v_color;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = v_color;
}
