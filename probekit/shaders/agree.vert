#version 450
// Agreement harness: clip-space position and RGBA colour straight from the vertex buffer,
// so lavapipe sees exactly the floats the reference rasteriser gets.
layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_color;
layout(location = 0) out vec4 v_color;

void main() {
    gl_Position = in_position;
    v_color = in_color;
}
