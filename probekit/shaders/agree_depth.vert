#version 450
// Agreement harness, depth-only variant: position only, no varyings.
layout(location = 0) in vec4 in_position;

void main() {
    gl_Position = in_position;
}
