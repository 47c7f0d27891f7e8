#version 450
// Agreement harness, flat variant: the provoking (first) vertex's colour, with no
// interpolation, so the output is exact whatever the triangle's perspective.
layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_color;
layout(location = 0) flat out vec4 v_color;

void main() {
    gl_Position = in_position;
    v_color = in_color;
}
