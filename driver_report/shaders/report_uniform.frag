#version 450
// The unwritten-binding probe: reads binding 0 only. The set's layout also has binding 1,
// a combined image sampler this shader does not declare, left unwritten (valid Vulkan:
// only a statically used descriptor must be valid).
layout(set = 0, binding = 0) uniform Colour {
    vec4 colour;
};
layout(location = 0) out vec4 out_colour;

void main() {
    out_colour = colour;
}
