#version 450
// Samples a cube map along the six axis directions: pixel x of a 6x1 target reads face x
// (+X, -X, +Y, -Y, +Z, -Z), so a test can check that the view is a cube view.
layout(set = 0, binding = 0) uniform samplerCube cube;
layout(location = 0) out vec4 out_color;

const vec3 DIRS[6] = vec3[6](
    vec3(1.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0),
    vec3(0.0, 1.0, 0.0), vec3(0.0, -1.0, 0.0),
    vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0));

void main() {
    out_color = texture(cube, DIRS[int(gl_FragCoord.x)]);
}
