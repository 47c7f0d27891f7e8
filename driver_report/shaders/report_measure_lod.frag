#version 450
// driver_report `measure/mipmap-bits`: pixel (x, y) samples the centre of the texture with
// the explicit level of detail lods[y * width + x].x (textureLod, so no derivatives are
// involved). o0 = the filtered texel.
layout(std430, set = 0, binding = 0) readonly buffer Lods { vec4 lods[]; };
layout(set = 0, binding = 1) uniform sampler2D tex;

layout(push_constant) uniform Push {
    uint width;
    uint pad0;
    uint pad1;
    uint pad2;
} pc;

layout(location = 0) out vec4 o0;

void main() {
    uint i = uint(gl_FragCoord.y) * pc.width + uint(gl_FragCoord.x);
    o0 = textureLod(tex, vec2(0.5), lods[i].x);
}
