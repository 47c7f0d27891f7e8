#version 450
// Cube-sampling probe (tests/tests/cube_sampling.rs): pixel (x, y) samples the cube map
// along dirs[y * width + x].xyz, so the test can compare lavapipe's face and texel choice
// with `reference::texture::cube_texel_nearest_lavapipe` direction by direction.
layout(std430, set = 0, binding = 0) readonly buffer Dirs { vec4 dirs[]; };
layout(set = 0, binding = 1) uniform samplerCube cube;

layout(push_constant) uniform Push {
    uint width;
    uint pad0;
    uint pad1;
    uint pad2;
} pc;

layout(location = 0) out vec4 o0;

void main() {
    uint i = uint(gl_FragCoord.y) * pc.width + uint(gl_FragCoord.x);
    o0 = texture(cube, dirs[i].xyz);
}
