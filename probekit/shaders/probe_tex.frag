#version 450
// Texture-sampling probe. Mode 0: pixel (x, y) samples at uvs[y * width + x].xy with
// implicit derivatives (random uvs: only meaningful for single-level textures).
// Mode 1: uv = gl_FragCoord.xy * scale + offset, a smooth mapping whose implicit
// derivatives select the mip level.
layout(std430, set = 0, binding = 0) readonly buffer Uvs { vec4 uvs[]; };
layout(set = 0, binding = 1) uniform sampler2D tex;

layout(push_constant) uniform Push {
    uint mode;
    uint width;
    uint pad0;
    uint pad1;
    vec2 scale;
    vec2 offset;
} pc;

layout(location = 0) out vec4 o0;

void main() {
    vec2 uv;
    if (pc.mode == 0u) {
        uint i = uint(gl_FragCoord.y) * pc.width + uint(gl_FragCoord.x);
        uv = uvs[i].xy;
    } else {
        uv = gl_FragCoord.xy * pc.scale + pc.offset;
    }
    o0 = texture(tex, uv);
}
