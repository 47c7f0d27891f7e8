#version 450
// The learner samples (lines, polygon_fill, antialiasing) convert their pixel
// coordinates to clip space on the CPU, so that what the driver is given is exactly
// what the textbook algorithm was given; this shader only passes them through.
layout(location = 0) in vec2 position;

void main() {
    gl_Position = vec4(position, 0.0, 1.0);
}
