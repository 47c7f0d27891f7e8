#version 450
// Mirror spheres, fragment stage: reflect the view ray about the normal and look the
// reflected direction up in the environment, either the sky cube map (by the world
// direction itself) or the sphere map (by the direction in eye space, OpenGL's
// GL_SPHERE_MAP formula with t flipped for Vulkan's t = 0 at the image's first row).
// Rust twin, line for line: shading/src/envmap.rs `fragment`.
#include "envmap.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;

layout(location = 0) out vec4 out_color;

void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(frame.camera_pos.xyz - v_world);  // towards the eye
    vec3 r = reflect(-v, n);                             // world space
    vec3 c;
    if (pc.mode.x == ENV_CUBE) {
        c = texture(sky_cube, r).rgb;
    } else {
        // Eye space of the current camera: x right, y up, the eye looking along -z.
        vec3 e = mat3(pc.view) * r;
        // m = 2 |R + (0, 0, 1)|: the ball's normal at the texel is (R + (0,0,1)) / (m/2).
        float m = 2.0 * length(vec3(e.xy, e.z + 1.0));
        // R = (0, 0, -1), straight away from the eye, has no texel (m = 0): guard it.
        vec2 uv = vec2(e.x, -e.y) / max(m, 1e-6) + 0.5;
        c = texture(sphere_map, uv).rgb;
    }
    out_color = vec4(c, 1.0);
}
