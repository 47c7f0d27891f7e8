#version 450
// The msaa sample's compose pass: two images side by side, each with an inset that
// magnifies a crop of it (nearest, by an integer factor) inside a one-pixel white frame.
// Texel fetches only, so the pass moves texels and filters nothing.
// Twin: samples/src/bin/msaa.rs `compose_soft` (line for line).
layout(set = 0, binding = 0) uniform sampler2D left_image;
layout(set = 0, binding = 1) uniform sampler2D right_image;

layout(push_constant, std430) uniform Compose {
    ivec4 half_size;  // xy: size of each image (the output is 2x as wide)
    ivec4 crop;       // xy: crop origin in the image; z: zoom factor
    ivec4 inset;      // xy: inset origin in each half; zw: inset size
} pc;

layout(location = 0) out vec4 out_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    bool right = p.x >= pc.half_size.x;
    ivec2 local = ivec2(right ? p.x - pc.half_size.x : p.x, p.y);
    ivec2 from = local - pc.inset.xy;
    bool inside = all(greaterThanEqual(from, ivec2(0))) && all(lessThan(from, pc.inset.zw));
    bool frame = all(greaterThanEqual(from, ivec2(-1))) && all(lessThan(from, pc.inset.zw + 1)) && !inside;
    ivec2 src = inside ? pc.crop.xy + from / pc.crop.z : local;
    vec4 c = right ? texelFetch(right_image, src, 0) : texelFetch(left_image, src, 0);
    out_color = frame ? vec4(1.0) : c;
}
