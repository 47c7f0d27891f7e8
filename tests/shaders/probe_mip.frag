#version 450
// Mipmapped texture probe: uv of a plane in perspective computed from gl_FragCoord
// (no buffer loads, so helper lanes see the same uvs and implicit derivatives are the
// differences of neighbouring pixels' uvs). o0 = texture(tex, uv), o1 = uv.
layout(set = 0, binding = 0) uniform sampler2D tex;

layout(push_constant) uniform Push {
    vec4 a;
    vec4 b;
    vec4 g;
} pc;

layout(location = 0) out vec4 o0;
layout(location = 1) out vec4 o1;

void main() {
    vec2 p = gl_FragCoord.xy;
    float q = 1.0 + pc.g.x * p.x + pc.g.y * p.y;
    vec2 uv = vec2(pc.a.x * p.x + pc.a.y * p.y + pc.a.z, pc.b.x * p.x + pc.b.y * p.y + pc.b.z) / q;
    o0 = texture(tex, uv);
    o1 = vec4(uv, 0.0, 0.0);
}
