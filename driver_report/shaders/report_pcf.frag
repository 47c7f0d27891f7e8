#version 450
// Driver report, PCF probe: samples a depth map through a LINEAR comparison sampler at
// uv = gl_FragCoord.xy * scale (a power of two: exact) against a reference depth that
// grows along x, and writes the result as grey.
layout(set = 0, binding = 0) uniform sampler2DShadow shadow_map;

layout(push_constant) uniform Push {
    vec2 scale;
    float ref_scale;
    float pad;
} pc;

layout(location = 0) out vec4 o0;

void main() {
    vec2 uv = gl_FragCoord.xy * pc.scale;
    float r = gl_FragCoord.x * pc.ref_scale;
    float s = texture(shadow_map, vec3(uv, r));
    o0 = vec4(s, s, s, 1.0);
}
