#version 450
// A checkerboard of `cell`-pixel squares alternating between two colours.
layout(push_constant) uniform Push {
    vec4 a;
    vec4 b;
    float cell;
} pc;
layout(location = 0) in vec2 v_uv;
layout(location = 0) out vec4 out_color;

void main() {
    ivec2 c = ivec2(floor(gl_FragCoord.xy / pc.cell));
    out_color = ((c.x + c.y) & 1) == 0 ? pc.a : pc.b;
}
