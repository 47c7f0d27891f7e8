#version 450
// Samples the input texture and writes its complement: a pass that reads another's output.
layout(set = 0, binding = 0) uniform sampler2D src;
layout(location = 0) in vec2 v_uv;
layout(location = 0) out vec4 out_color;

void main() {
    vec4 c = texture(src, v_uv);
    out_color = vec4(1.0 - c.rgb, 1.0);
}
