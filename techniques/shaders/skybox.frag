#version 450
// Sky box fragment stage: the world-space view direction through this pixel, from the
// inverse of (projection * view rotation), looks the sky up in a cube map (NEAREST: the
// texel choice is reproduced exactly by the reference, see `reference::texture::
// cube_face_lavapipe`). Rust twin, line for line: `shading::skybox::fragment`.
layout(set = 0, binding = 0) uniform samplerCube sky;

layout(push_constant) uniform SkyPush {
    mat4 inv_view_proj;  // world direction from clip, rotation only (no translation)
    vec4 ndc_scale;      // xy = 2 / viewport size
} pc;

layout(location = 0) out vec4 out_color;

void main() {
    // Pixel centre to normalised device coordinates (Vulkan: y down, the projection
    // carries the flip, so its inverse undoes it).
    vec2 ndc = gl_FragCoord.xy * pc.ndc_scale.xy - 1.0;
    // A point on the far plane; w > 0 for every point in front of the eye, so xyz
    // points the right way without the divide (the cube lookup ignores length).
    vec4 dir = pc.inv_view_proj * vec4(ndc, 1.0, 1.0);
    out_color = vec4(texture(sky, dir.xyz).rgb, 1.0);
}
