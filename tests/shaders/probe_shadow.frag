#version 450
// Shadow-sampling probe (tests/tests/shadow_sampling.rs): pixel (x, y) takes query
// q[y * width + x] = (u, v, ref) and samples the same depth image through four comparison
// samplers (differing in compare op, filter or address mode), one result per channel,
// so the test can compare lavapipe's `texture(sampler2DShadow, ...)` with
// `reference::shadow` value for value.
layout(std430, set = 0, binding = 0) readonly buffer Queries { vec4 q[]; };
layout(set = 0, binding = 1) uniform sampler2DShadow s0;
layout(set = 0, binding = 2) uniform sampler2DShadow s1;
layout(set = 0, binding = 3) uniform sampler2DShadow s2;
layout(set = 0, binding = 4) uniform sampler2DShadow s3;

layout(push_constant) uniform Push {
    uint width;
    uint pad0;
    uint pad1;
    uint pad2;
} pc;

layout(location = 0) out vec4 o0;

void main() {
    uint i = uint(gl_FragCoord.y) * pc.width + uint(gl_FragCoord.x);
    vec3 c = q[i].xyz;
    o0 = vec4(texture(s0, c), texture(s1, c), texture(s2, c), texture(s3, c));
}
