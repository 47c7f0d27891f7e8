#version 450
// Mirror spheres, vertex stage: a unit sphere mesh scaled and moved to `pc.sphere`; the
// world position and the (unit sphere's) normal go to the fragment stage. Rust twin,
// line for line: shading/src/envmap.rs `vertex`.
#include "envmap.glsl"

// The engine's interleaved vertex (scene::Vertex): only its position and normal are
// bound (the pipeline keeps locations 0 and 1 of its vertex layout).
layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_normal;

void main() {
    vec3 world = pc.sphere.xyz + pc.sphere.w * in_position;
    gl_Position = frame.view_proj * vec4(world, 1.0);
    v_world = world;
    v_normal = in_normal;
}
