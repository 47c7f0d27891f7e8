#version 450
// Copies texels of a sampled image into a storage buffer as packed RGBA8, one per invocation.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D src;
layout(set = 0, binding = 1, std430) writeonly buffer Dst { uint texels[]; } dst;

void main() {
    ivec2 size = textureSize(src, 0);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (p.x >= size.x || p.y >= size.y) return;
    dst.texels[p.y * size.x + p.x] = packUnorm4x8(texelFetch(src, p, 0));
}
