#version 450
// Copies every sample of a 4x multisampled colour and depth attachment into storage
// buffers, because transfer commands cannot read multisampled images one sample at a
// time. Output index = (y * width + x) * samples + sample.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = 0) uniform sampler2DMS color_ms;
layout(binding = 1) uniform sampler2DMS depth_ms;
layout(std430, binding = 2) writeonly buffer ColorOut { uint color_out[]; };
layout(std430, binding = 3) writeonly buffer DepthOut { float depth_out[]; };

layout(push_constant) uniform Push {
    uvec2 size;
    uint samples;
    // Bit 0: colour present, bit 1: depth present. Absent ones are bound to a stand-in
    // (every binding must be written on lavapipe 22.3.6) and never read.
    uint flags;
} pc;

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (any(greaterThanEqual(p, pc.size))) {
        return;
    }
    uint base = (p.y * pc.size.x + p.x) * pc.samples;
    for (uint s = 0; s < pc.samples; s++) {
        if ((pc.flags & 1u) != 0u) {
            // Unorm8 samples decode to k/255 exactly, so packing re-encodes k exactly.
            color_out[base + s] = packUnorm4x8(texelFetch(color_ms, ivec2(p), int(s)));
        }
        if ((pc.flags & 2u) != 0u) {
            depth_out[base + s] = texelFetch(depth_ms, ivec2(p), int(s)).r;
        }
    }
}
